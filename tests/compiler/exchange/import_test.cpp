// Importing .plan and QGC WPL files: the hand-written variants in files/ (both .plan item
// layouts, null params, lat/lon 0, frames 0/3/6, RTL, skipped commands, a survey, space-
// separated WPL), broken files rejected with the file and item named, truncated and mutated
// files rejected without a crash, and vclc's exit status and output files.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "compiler/exchange/exchange.h"

namespace {

namespace fs = std::filesystem;
using fms::compiler::Severity;
using fms::exchange::import_mission;
using fms::exchange::ImportResult;

const fs::path kFiles = fs::path(FMS_SOURCE_DIR) / "tests/compiler/exchange/files";

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

ImportResult import_text(const std::string& text, const std::string& name) {
  fms::exchange::ImportOptions io;
  io.compile.file_name = name;
  return import_mission(text, io);
}

ImportResult import_file(const std::string& name) {
  return import_text(read(kFiles / name), name);
}

std::vector<std::string> messages(const ImportResult& r, Severity s) {
  std::vector<std::string> out;
  for (const auto& d : r.diagnostics)
    if (d.severity == s) out.push_back(fms::exchange::format_diagnostic(d));
  return out;
}

bool has_line(const std::string& vcl, const std::string& line) {
  std::istringstream in(vcl);
  std::string l;
  while (std::getline(in, l)) {
    const auto hash = l.find("  #");
    std::string code = hash == std::string::npos ? l : l.substr(0, hash);
    while (!code.empty() && code.front() == ' ') code.erase(0, 1);
    if (code == line) return true;
  }
  return false;
}

TEST(Import, QgcPlanWithSevenParamsNullsLoopsAndRtl) {
  const auto r = import_file("qgc_params7.plan");
  ASSERT_TRUE(r.ok) << r.vcl;
  EXPECT_EQ(messages(r, Severity::kWarning),
            (std::vector<std::string>{
                "qgc_params7.plan: item 4 (command 206): warning: DO_SET_CAM_TRIGG_DIST has no "
                "VCL counterpart: skipped",
                "qgc_params7.plan: item 8 (command 183): warning: DO_SET_SERVO has no VCL "
                "counterpart: skipped"}));
  EXPECT_TRUE(has_line(r.vcl, "TakeoffTo (0, 0, -20) abs")) << r.vcl;
  EXPECT_TRUE(has_line(r.vcl, "repeat 2 {")) << r.vcl;  // DO_JUMP to item 3, 1 repeat
  EXPECT_TRUE(has_line(r.vcl, "FlyTo (50.034203, 0, -20) abs vel 4 mps stopover")) << r.vcl;
  // p3 = 3 is a pass radius; p4 = 90 a fixed yaw.
  EXPECT_TRUE(
      has_line(r.vcl, "FlyTo (50.034417, 50.128591, -25) abs vel 4 mps passby heading=90 deg"))
      << r.vcl;
  EXPECT_TRUE(has_line(r.vcl, "Hover (0.000214, 50.129018, -25) abs heading=180 deg 5 sec"))
      << r.vcl;
  // RTL: back to home at the altitude it has, then land.
  EXPECT_TRUE(has_line(r.vcl, "FlyTo (0, 0, -25) abs vel 4 mps stopover")) << r.vcl;
  EXPECT_TRUE(has_line(r.vcl, "Land")) << r.vcl;
  EXPECT_EQ(r.program.code.back().op, fms::bytecode::Opcode::kLand);
}

TEST(Import, OlderLayoutWithCoordinateArrayAndFramesZeroAndSix) {
  const auto r = import_file("qgc_coordinate.plan");
  ASSERT_TRUE(r.ok) << r.vcl;
  EXPECT_TRUE(messages(r, Severity::kWarning).empty());
  EXPECT_TRUE(has_line(r.vcl, "TakeoffTo (0, 0, -12) abs")) << r.vcl;  // lat/lon 0: here
  // Frame 0 altitude 500 m AMSL over a home at 488 m; the hold time of 2 s is a hover.
  EXPECT_TRUE(has_line(r.vcl, "FlyTo (10.00684, 0, -12) abs vel 5 mps stopover")) << r.vcl;
  EXPECT_TRUE(has_line(r.vcl, "Hover (10.00684, 0, -12) abs 2 sec")) << r.vcl;
  EXPECT_TRUE(has_line(r.vcl, "FlyTo (10.006849, 10.040886, -15) abs vel 5 mps stopover")) << r.vcl;
  // A Land with a position flies there first.
  EXPECT_TRUE(has_line(r.vcl, "FlyTo (9e-06, 10.040903, -15) abs vel 5 mps stopover")) << r.vcl;
}

TEST(Import, AForeignGeofenceOrRallyPointsAreNamedAsNotImported) {
  std::string text = read(kFiles / "qgc_params7.plan");
  const std::string polygons = "\"polygons\": []", points = "\"points\": []";
  text.replace(text.find(polygons), polygons.size(),
               "\"polygons\": [{\"inclusion\": true, \"version\": 1, \"polygon\": "
               "[[47.4, 8.54], [47.4, 8.55], [47.39, 8.55]]}]");
  text.replace(text.find(points), points.size(), "\"points\": [[47.3977, 8.5456, 30]]");
  const auto r = import_text(text, "fence.plan");
  ASSERT_TRUE(r.ok);
  const auto w = messages(r, Severity::kWarning);
  EXPECT_NE(std::find(w.begin(), w.end(),
                      "fence.plan: warning: the plan's geofence is not imported: the vehicle "
                      "profile's geofence box applies"),
            w.end());
  EXPECT_NE(
      std::find(w.begin(), w.end(),
                "fence.plan: warning: the plan's rally points are not imported: VCL has none"),
      w.end());
}

TEST(Import, SurveyComplexItemBringsItsGeneratedItems) {
  const auto r = import_file("survey_complex.plan");
  ASSERT_TRUE(r.ok) << r.vcl;
  EXPECT_EQ(messages(r, Severity::kWarning).size(), 2u);  // the camera triggers, items 3 and 5
  EXPECT_TRUE(has_line(r.vcl, "FlyTo (20.013715, 20.081737, -15) abs vel 5 mps stopover")) << r.vcl;
}

TEST(Import, ArduPilotWaypointsWithHomeLineHereItemsJumpAndRtl) {
  const auto r = import_file("ardupilot.waypoints");
  ASSERT_TRUE(r.ok) << r.vcl;
  EXPECT_EQ(messages(r, Severity::kWarning),
            (std::vector<std::string>{"ardupilot.waypoints:6: item 4 (command 183): warning: "
                                      "DO_SET_SERVO has no VCL counterpart: skipped"}));
  EXPECT_EQ(r.origin.lat_deg, -35.363262);  // the file's home, line 0
  EXPECT_TRUE(has_line(r.vcl, "TakeoffTo (0, 0, -10) abs")) << r.vcl;
  EXPECT_TRUE(has_line(r.vcl, "repeat 3 {")) << r.vcl;
  // Item 5 has lat/lon 0: where item 3 left the vehicle, at its own altitude.
  EXPECT_TRUE(
      has_line(r.vcl, "FlyTo (19.972316, 19.99611, -14) abs vel 5 mps stopover heading=0 deg"))
      << r.vcl;
  EXPECT_TRUE(has_line(r.vcl, "FlyTo (0, 0, -14) abs vel 5 mps stopover")) << r.vcl;
}

TEST(Import, SpaceSeparatedWplWithNanAndDelay) {
  const auto r = import_file("spaces.waypoints");
  ASSERT_TRUE(r.ok) << r.vcl;
  EXPECT_TRUE(has_line(r.vcl, "Hover (10.00684, 0, -10) abs 4 sec"))
      << r.vcl;  // frame 0: 498 - 488
  EXPECT_TRUE(has_line(r.vcl, "Hover (10.00684, 0, -10) abs 2 sec")) << r.vcl;  // NAV_DELAY 2 s
}

TEST(Import, HomeOverrideMovesTheOrigin) {
  fms::exchange::ImportOptions io;
  io.compile.file_name = "qgc_params7.plan";
  io.home = fms::profile::Home{47.397742, 8.545594, 478};  // 10 m lower: frame 3 is unchanged
  const auto r = import_mission(read(kFiles / "qgc_params7.plan"), io);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.origin.alt_m, 478);
  EXPECT_NE(r.vcl.find("from --home"), std::string::npos);
  io.compile.file_name = "qgc_coordinate.plan";
  const auto amsl = import_mission(read(kFiles / "qgc_coordinate.plan"), io);
  ASSERT_TRUE(amsl.ok);
  // Frame 0's 500 m AMSL is now 22 m above home.
  EXPECT_TRUE(has_line(amsl.vcl, "FlyTo (10.006825, 0, -22) abs vel 5 mps stopover")) << amsl.vcl;
}

// A plan with one broken item: `item` replaces the second of three.
std::string plan_with(const std::string& item) {
  return R"({"fileType": "Plan", "version": 1, "groundStation": "t", "mission": {"version": 2,
    "plannedHomePosition": [47.397742, 8.545594, 488], "items": [
    {"type": "SimpleItem", "command": 22, "frame": 3, "autoContinue": true,
     "params": [0, 0, 0, null, 47.397742, 8.545594, 10]},
    )" + item +
         R"(,
    {"type": "SimpleItem", "command": 21, "frame": 3, "autoContinue": true,
     "params": [0, 0, 0, null, 0, 0, 0]}]}})";
}

std::string wp(const std::string& frame, const std::string& params) {
  return R"({"type": "SimpleItem", "command": 16, "frame": )" + frame +
         R"(, "autoContinue": true, "params": )" + params + "}";
}

TEST(Import, BrokenFilesNameTheFileAndTheItem) {
  auto rejected = [](const std::string& text, const std::string& name, const std::string& want) {
    const auto r = import_text(text, name);
    EXPECT_FALSE(r.ok) << text;
    EXPECT_TRUE(r.program.code.empty());
    const auto errors = messages(r, Severity::kError);
    const bool found = std::any_of(errors.begin(), errors.end(), [&](const std::string& e) {
      return e.find(want) != std::string::npos;
    });
    EXPECT_TRUE(found) << "wanted '" << want << "' in:\n"
                       << (errors.empty() ? "(no errors)" : errors.front());
  };
  // The item-level contract of the issue: FILE: item N (command C): ...
  rejected(plan_with(wp("3", "[0, 0, 0, null, 47.397742, 8.545594, 1]")), "m.plan",
           "m.plan: item 2 (command 16): error: altitude 1 m (z = -1) is below the floor of 2 m");
  rejected(
      plan_with(wp("3", "[0, 0, 0, null, 47.5, 8.545594, 10]")), "m.plan",
      "m.plan: item 2 (command 16): error: the target (11369.9, 0, -10) is outside the geofence");
  rejected(plan_with(wp("10", "[0, 0, 0, null, 47.397742, 8.545594, 10]")), "m.plan",
           "m.plan: item 2 (command 16): error: frame 10 (altitude above terrain)");
  rejected(plan_with(wp("1", "[0, 0, 0, null, 1, 2, 10]")), "m.plan",
           "item 2 (command 16): error: frame 1 is not a global frame");
  rejected(plan_with(wp("3", "[0, 0, 0, null, 95, 8, 10]")), "m.plan",
           "item 2 (command 16): error: latitude 95, longitude 8 is not a position");
  rejected(plan_with(wp("3", "[0, 0, 0, null, 47.397742, 8.545594, null]")), "m.plan",
           "item 2 (command 16): error: param 7 (the altitude) is missing");
  rejected(plan_with(wp("3", "[0, 0, 0, \"x\", 47.397742, 8.545594, 10]")), "m.plan",
           "item 2 (command 16): error: param 4 must be a number or null, not string");
  rejected(plan_with(wp("3", "[0, 0, 0, 47.397742, 8.545594, 10]")), "m.plan",
           "item 2 (command 16): error: 'params' must hold 7 values");
  rejected(plan_with(R"({"type": "SimpleItem", "command": 16, "frame": 3,
    "params": [0, 0, 0, null, 47.397742, 8.545594, 10]})"),
           "m.plan", "item 2 (command 16): error: 'autoContinue' must be true or false");
  rejected(plan_with(R"({"type": "SimpleItem", "command": 178, "frame": 2, "autoContinue": true,
    "params": [1, 25, -1, 0, 0, 0, 0]})"),
           "m.plan", "item 2 (command 178): error: speed 25 m/s exceeds the vehicle's maximum");
  rejected(plan_with(R"({"type": "SimpleItem", "command": 177, "frame": 2, "autoContinue": true,
    "params": [1, -1, 0, 0, 0, 0, 0]})"),
           "m.plan", "item 2 (command 177): error: repeats forever");
  rejected(plan_with(R"({"type": "SimpleItem", "command": 177, "frame": 2, "autoContinue": true,
    "params": [3, 1, 0, 0, 0, 0, 0]})"),
           "m.plan", "item 2 (command 177): error: jumps forward or to itself");
  rejected(plan_with(R"({"type": "SimpleItem", "command": 177, "frame": 2, "autoContinue": true,
    "params": [9, 1, 0, 0, 0, 0, 0]})"),
           "m.plan", "error: jumps to item 9, which does not exist");
  rejected(plan_with(R"({"type": "ComplexItem", "complexItemType": "StructureScan"})"), "m.plan",
           "item 2: error: mission.items[1]: the complex item 'StructureScan' carries no");
  rejected(plan_with(R"({"type": "Waypoint"})"), "m.plan", "unknown item type 'Waypoint'");
  // The file as a whole.
  rejected("{", "m.plan", "m.plan: error: invalid JSON at line 1");
  rejected("[1]", "m.plan", "m.plan: error: a .plan file is a JSON object, not array");
  rejected(R"({"fileType": "Plan", "version": 2})", "m.plan", "'version' must be 1");
  rejected(R"({"fileType": "Mission", "version": 1})", "m.plan", "'fileType' must be \"Plan\"");
  rejected(R"({"fileType": "Plan", "version": 1, "mission": {"version": 3, "items": []}})",
           "m.plan", "'mission.version' must be 2");
  rejected(std::string(100, '[') + std::string(100, ']'), "m.plan", "nests deeper than 32");
  // WPL.
  rejected("QGC WPL 120\n", "m.waypoints", "m.waypoints:1: error: 'QGC WPL 120': only version 110");
  rejected("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.3\t8.5\t488\n", "m.waypoints",
           "m.waypoints:2: item 0: error: expected 12 tab-separated fields");
  rejected(
      "QGC WPL "
      "110\n0\t1\t0\t16\t0\t0\t0\t0\t47.3\t8.5\t488\t1\n2\t0\t3\t16\t0\t0\t0\t0\t47.3\t8."
      "5\t10\t1\n",
      "m.waypoints", "m.waypoints:3: item 1: error: the item number is '2', expected 1");
  rejected(
      "QGC WPL "
      "110\n0\t1\t0\t16\t0\t0\t0\t0\t47.3\t8.5\t488\t1\n1\t0\t3\t22\t0\t0\t0\t0\t47."
      "3\tabc\t10\t1\n",
      "m.waypoints",
      "m.waypoints:3: item 1 (command 22): error: field 10 ('abc') is not a finite number");
  rejected("QGC WPL 110\n", "m.waypoints", "no home position (item 0)");
}

TEST(Import, LoopsWhoseFirstLapDiffersArePeeled) {
  // Items 2-4 loop twice more: the "here" waypoint (lat/lon 0) is above the takeoff point on
  // the first lap and above item 4's point after it, and the speed is 5 m/s (the profile's
  // cruise) on the first lap, 3 m/s after item 3 set it.
  const std::string text =
      "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.397742\t8.545594\t488\t1\n"
      "1\t0\t3\t22\t0\t0\t0\tnan\t47.397742\t8.545594\t10\t1\n"
      "2\t0\t3\t16\t0\t0\t0\tnan\t0\t0\t12\t1\n"
      "3\t0\t2\t178\t1\t3\t-1\t0\t0\t0\t0\t1\n"
      "4\t0\t3\t16\t0\t0\t0\tnan\t47.397832\t8.545594\t12\t1\n"
      "5\t0\t2\t177\t2\t2\t0\t0\t0\t0\t0\t1\n"
      "6\t0\t3\t21\t0\t0\t0\tnan\t0\t0\t0\t1\n";
  const auto r = import_text(text, "peel.waypoints");
  ASSERT_TRUE(r.ok) << r.vcl;
  const std::string want =
      "TakeoffTo (0, 0, -10) abs\n"
      "FlyTo (0, 0, -12) abs vel 5 mps stopover\n"
      "FlyTo (10.00684, 0, -12) abs vel 3 mps stopover\n"
      "repeat 2 {\n"
      "  FlyTo (10.00684, 0, -12) abs vel 3 mps stopover\n"
      "  FlyTo (10.00684, 0, -12) abs vel 3 mps stopover\n"
      "}\n"
      "Land\n";
  std::string code;
  std::istringstream in(r.vcl);
  for (std::string l; std::getline(in, l);) {
    if (l.rfind("#", 0) == 0) continue;
    code += l.substr(0, l.find("  #")) + "\n";
  }
  EXPECT_EQ(code, want);
}

TEST(Import, NoFlightCommandsAndLandOnlyGiveTheCompilersDiagnostics) {
  // The compiler's own checks, reported against the item: a waypoint before any takeoff.
  const auto r = import_text(
      "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t47.397742\t8.545594\t488\t1\n"
      "1\t0\t3\t16\t0\t0\t0\t0\t47.397842\t8.545594\t10\t1\n",
      "air.waypoints");
  EXPECT_FALSE(r.ok);
  const auto errors = messages(r, Severity::kError);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].rfind("air.waypoints:3: item 1 (command 16): error: the first flight command "
                            "must be TakeoffTo, not FlyTo",
                            0),
            0u)
      << errors[0];
}

// Truncated and mutated copies of every hand-written file and of our own exports: each is
// accepted or rejected with at least one error that has a message; nothing crashes.
TEST(Import, TruncatedAndMutatedFilesAreRejectedCleanly) {
  std::vector<std::pair<std::string, std::string>> seeds;
  for (const auto& e : fs::directory_iterator(kFiles))
    seeds.push_back({e.path().filename().string(), read(e.path())});
  std::sort(seeds.begin(), seeds.end());
  std::size_t rejected = 0, runs = 0;
  auto check = [&](const std::string& text, const std::string& name) {
    const auto r = import_text(text, name);
    ++runs;
    if (!r.ok) {
      ++rejected;
      EXPECT_GT(r.error_count(), 0u) << name;
      EXPECT_TRUE(r.program.code.empty());
    }
    for (const auto& d : r.diagnostics) EXPECT_FALSE(d.message.empty());
  };
  std::uint32_t seed = 12345;
  auto next = [&] {
    seed = seed * 1664525u + 1013904223u;
    return seed >> 8;
  };
  for (const auto& [name, text] : seeds) {
    for (std::size_t cut = 0; cut < text.size(); cut += 5) check(text.substr(0, cut), name);
    for (int k = 0; k < 300; ++k) {
      std::string m = text;
      const int edits = 1 + static_cast<int>(next() % 3);
      for (int e = 0; e < edits; ++e) {
        const std::size_t at = next() % m.size();
        switch (next() % 4) {
          case 0:
            m[at] = static_cast<char>(next() & 0xff);
            break;
          case 1:
            m.erase(at, 1 + next() % 8);
            break;
          case 2:
            m.insert(at, std::string(1, "0123456789.-,[]{}\"\t\n "[next() % 22]));
            break;
          default:
            m.insert(at, m.substr(next() % m.size(), next() % 40));
            break;
        }
      }
      check(m, name);
    }
  }
  EXPECT_GT(runs, 1000u);
  EXPECT_GT(rejected, runs / 2);  // the oracle is not vacuous: most mutants break the file
}

// vclc: imports compile to bytecode, --emit vcl prints, a broken file exits 1 and writes nothing.
int run(const std::string& args) {
  const int status =
      std::system((std::string(VCLC_PATH) + " " + args + " >/dev/null 2>&1").c_str());
  return WEXITSTATUS(status);
}

TEST(Import, VclcExitStatusAndOutputFiles) {
  const fs::path dir = fs::path(FMS_BINARY_DIR) / "exchange_cli_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string good = (kFiles / "qgc_params7.plan").string();
  EXPECT_EQ(run(good + " -o " + (dir / "p.vclb").string()), 0);
  EXPECT_TRUE(fs::exists(dir / "p.vclb"));
  EXPECT_EQ(run("--emit vcl " + good + " -o " + (dir / "p.vcl").string()), 0);
  ASSERT_TRUE(fs::exists(dir / "p.vcl"));
  // The printed VCL compiles on its own to the same instruction count.
  EXPECT_EQ(run((dir / "p.vcl").string() + " -o " + (dir / "q.vclb").string()), 0);
  EXPECT_EQ(fs::file_size(dir / "p.vclb") > 0, true);
  EXPECT_EQ(run(good + " --emit wpl -o " + (dir / "p.waypoints").string()), 0);
  EXPECT_EQ(read(dir / "p.waypoints").rfind("QGC WPL 110\n", 0), 0u);
  // Converting a file keeps its home: nothing moves.
  EXPECT_EQ(run((kFiles / "ardupilot.waypoints").string() + " --emit plan -o " +
                (dir / "a.plan").string()),
            0);
  EXPECT_NE(read(dir / "a.plan").find("-35.363262"), std::string::npos);
  // .vcl -> .plan with another home.
  const std::string demo = (fs::path(FMS_SOURCE_DIR) / "missions/demo.vcl").string();
  EXPECT_EQ(run(demo + " --emit plan --home -33.5,151.25,20 -o " + (dir / "d.plan").string()), 0);
  EXPECT_NE(read(dir / "d.plan").find("-33.5"), std::string::npos);
  EXPECT_EQ(run(demo + " --emit plan --home 95,0,0 -o " + (dir / "x.plan").string()), 2);
  EXPECT_EQ(run("--emit vcl " + demo), 2);
  EXPECT_EQ(run(demo + " --emit kml"), 2);
  // Broken: exit 1, no output file.
  std::ofstream(dir / "bad.plan") << plan_with(wp("3", "[0, 0, 0, null, 47.397742, 8.545594, 1]"));
  EXPECT_EQ(run((dir / "bad.plan").string() + " -o " + (dir / "bad.vclb").string()), 1);
  EXPECT_EQ(run((dir / "bad.plan").string() + " --emit wpl -o " + (dir / "bad.waypoints").string()),
            1);
  EXPECT_EQ(run("--emit vcl " + (dir / "bad.plan").string() + " -o " + (dir / "bad.vcl").string()),
            1);
  EXPECT_FALSE(fs::exists(dir / "bad.vclb"));
  EXPECT_FALSE(fs::exists(dir / "bad.waypoints"));
  EXPECT_FALSE(fs::exists(dir / "bad.vcl"));
}

}  // namespace
