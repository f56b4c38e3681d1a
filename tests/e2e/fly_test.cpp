// `fms fly` end to end: every mission in missions/ compiles and flies with the NMPC in the
// simulator and lands where it should; two vehicles crossing head-on keep the safety distance;
// a corrupted .vclb is rejected with the verifier's message and nothing flies.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <ostream>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/tool_run.h"

#include "bytecode/bytecode.h"
#include "compiler/compiler.h"
#include "profile/vehicle_profile.h"

namespace {

namespace fs = std::filesystem;

const std::string kFms = std::string(FMS_BINARY_DIR) + "/runtime/fms/fms";
const std::string kSource = FMS_SOURCE_DIR;

using fms::testing::slurp;
using fms::testing::ToolRun;

std::string temp_path(const std::string& name) {
  return fms::testing::temp_path("fms_e2e", name);
}

ToolRun fms(const std::string& args) {
  return fms::testing::run_tool(kFms + " " + args, "fms_e2e");
}

// Where each mission must end: on the ground at (x, y), within tol metres. The circuit, the
// survey, the patrol, the zig-zag and the demo all close their loop at the origin. So do the
// relative mission's offsets: a rel leg after a pass-by turn is an offset from the pass-by's
// waypoint, after a stop-over from where the vehicle stopped (within the acceptance radius).
struct Expect {
  const char* mission;
  double x, y, tol;
};
void PrintTo(const Expect& e, std::ostream* os) {
  *os << e.mission;
}

class Missions : public ::testing::TestWithParam<Expect> {};

TEST_P(Missions, FliesToCompletionAndLandsWhereItShould) {
  const Expect e = GetParam();
  const std::string svg = temp_path("flight.svg");
  const ToolRun r = fms("fly " + kSource + "/missions/" + e.mission + " --json --svg " + svg);
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["completed"].get<bool>());
  ASSERT_EQ(j["vehicles"].size(), 1u);
  const auto& v = j["vehicles"][0];
  EXPECT_TRUE(v["completed"].get<bool>());
  EXPECT_TRUE(v["failsafe"].is_null());
  ASSERT_FALSE(v["modes"].empty());
  for (const auto& m : v["modes"]) {
    EXPECT_EQ(m["status"], "done") << m.dump();
    // The NMPC keeps within a metre of every reference these missions produce.
    EXPECT_LT(m["max_err_m"].get<double>(), 1.0) << m.dump();
    EXPECT_GE(m["t_end"].get<double>(), m["t_start"].get<double>());
    EXPECT_GT(m["line"].get<int>(), 0);
  }
  EXPECT_EQ(v["modes"].front()["command"], "TakeoffTo");
  EXPECT_EQ(v["modes"].back()["command"], "Land");
  const auto& f = v["final"];
  // On the ground at rest: the simulator reports contact and the vehicle is still (landed),
  // resting on the ground surface (the simulator's contact tolerance is 1 mm), not hovering
  // above it.
  EXPECT_TRUE(f["landed"].get<bool>());
  EXPECT_NEAR(f["x"].get<double>(), e.x, e.tol);
  EXPECT_NEAR(f["y"].get<double>(), e.y, e.tol);
  EXPECT_NEAR(f["z"].get<double>(), 0.0, 1e-3);
  EXPECT_GT(j["flight_time_s"].get<double>(), 10.0);
  // Issue 13's targets, calm air, default profile: every waypoint passed within the pass radius
  // (the planned turn passes within pass_radius_m - 0.5 m, the tracker stays within 0.5 m of
  // it), the path never farther than pass_radius_m + 0.5 m from the waypoint polyline.
  const double pass_radius = fms::profile::VehicleProfile{}.pass_radius_m;
  for (const auto& w : v["path"]["waypoints"]) {
    ASSERT_FALSE(w["closest_m"].is_null()) << w.dump();
    EXPECT_LE(w["closest_m"].get<double>(), pass_radius) << w.dump();
  }
  EXPECT_LE(v["path"]["max_cross_track_m"].get<double>(), pass_radius + 0.5);
  // So the verdict: completed, within both tolerances.
  EXPECT_EQ(j["outcome"], "completed");
  EXPECT_EQ(v["outcome"], "completed");
  EXPECT_TRUE(v["deviation"].is_null());

  const std::string picture = slurp(svg);
  EXPECT_NE(picture.find("<svg"), std::string::npos);
  EXPECT_NE(picture.find("</svg>"), std::string::npos);
  EXPECT_NE(picture.find("TakeoffTo"), std::string::npos);  // waypoints are labelled
  fs::remove(svg);
}

INSTANTIATE_TEST_SUITE_P(
    AllMissions, Missions,
    ::testing::Values(Expect{"demo.vcl", 0, 0, 0.5}, Expect{"survey.vcl", 0, 0, 0.5},
                      Expect{"circuit.vcl", 0, 0, 0.5}, Expect{"relative.vcl", 0, 0, 0.5},
                      Expect{"patrol.vcl", 0, 0, 0.5}, Expect{"zigzag.vcl", 0, 0, 0.5}),
    [](const auto& param_info) {
      std::string n = param_info.param.mission;
      return n.substr(0, n.find('.'));
    });

TEST(Missions, EveryMissionInTheFolderIsCovered) {
  std::vector<std::string> found;
  for (const auto& entry : fs::directory_iterator(kSource + "/missions")) {
    if (entry.path().extension() == ".vcl") found.push_back(entry.path().filename().string());
  }
  for (const std::string& m : found) {
    EXPECT_TRUE(m == "demo.vcl" || m == "survey.vcl" || m == "circuit.vcl" || m == "relative.vcl" ||
                m == "patrol.vcl" || m == "zigzag.vcl")
        << m << " has no end-to-end flight in tests/e2e/fly_test.cpp";
  }
}

// A mission that lands and takes off again from the ground: the second TakeoffTo starts from
// a vehicle resting on its skids (its reference pressed into the ground) and climbs as the
// first did; both Lands end on the ground at rest.
TEST(Missions, TakesOffAgainFromTheGroundAfterALanding) {
  const ToolRun r = fms("fly " + kSource + "/tests/e2e/two_hops.vcl --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["completed"].get<bool>());
  const auto& modes = j["vehicles"][0]["modes"];
  ASSERT_EQ(modes.size(), 6u);
  for (const auto& m : modes) {
    EXPECT_EQ(m["status"], "done") << m.dump();
    EXPECT_LT(m["max_err_m"].get<double>(), 1.0) << m.dump();
  }
  EXPECT_EQ(modes[3]["command"], "TakeoffTo");
  // The second climb took about as long as the first (5 m at the climb rate, then settling).
  const double first = modes[0]["t_end"].get<double>() - modes[0]["t_start"].get<double>();
  const double second = modes[3]["t_end"].get<double>() - modes[3]["t_start"].get<double>();
  EXPECT_NEAR(second, first, 1.0);
  const auto& f = j["vehicles"][0]["final"];
  EXPECT_TRUE(f["landed"].get<bool>());
  EXPECT_NEAR(f["x"].get<double>(), 0, 0.5);
  EXPECT_NEAR(f["y"].get<double>(), 0, 0.5);
  EXPECT_NEAR(f["z"].get<double>(), 0, 1e-3);
}

TEST(TwoVehicles, HeadOnCrossingKeepsTheSafetyDistance) {
  const std::string dir = kSource + "/tests/e2e/";
  const ToolRun r = fms("fly " + dir + "crossing_north.vcl " + dir + "crossing_south.vcl --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["completed"].get<bool>());
  // The NMPC's collision term keeps 3 m (its safety radius); the references pass through
  // each other at the origin.
  EXPECT_GE(j["min_separation_m"].get<double>(), 3.0);
  ASSERT_EQ(j["vehicles"].size(), 2u);
  // Each ends where the other began, back on its reference after the encounter.
  EXPECT_NEAR(j["vehicles"][0]["final"]["y"].get<double>(), 15, 0.5);
  EXPECT_NEAR(j["vehicles"][1]["final"]["y"].get<double>(), -15, 0.5);
  EXPECT_NEAR(j["vehicles"][0]["final"]["x"].get<double>(), 0, 0.5);
  EXPECT_NEAR(j["vehicles"][1]["final"]["x"].get<double>(), 0, 0.5);
}

// Issue 27: two vehicles, from (0, 0) and (10, 0), each sent to a stop-over at (30, 0). The
// collision term holds them apart, neither reaches the stop-over, and each FlyTo times out:
// the summary's failsafe, in the JSON and on stderr, names the vehicle that held it off (it
// said only 'FlyTo did not complete by its timeout').
TEST(TwoVehicles, AStopOverHeldOffByTheOtherSaysBy) {
  const std::string mission =
      "TakeoffTo (0, 0, -5) rel\nFlyTo (30, 0, -5) abs vel 3 mps stopover\nLand\n";
  const std::string a = temp_path("a.vcl"), b = temp_path("b.vcl");
  std::ofstream(a) << mission;
  std::ofstream(b) << mission;
  const std::string args = "fly " + a + " " + b + " --start 0,0 --start 10,0";
  const ToolRun r = fms(args + " --json");
  EXPECT_EQ(r.status, 1) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["vehicles"].size(), 2u);
  for (int i = 0; i < 2; ++i) {
    const auto& v = j["vehicles"][i];
    ASSERT_TRUE(v["failsafe"].is_string()) << v.dump();
    const std::string failsafe = v["failsafe"].get<std::string>();
    EXPECT_EQ(failsafe.rfind("mode timeout: FlyTo did not complete by its timeout: held ", 0), 0u)
        << failsafe;
    EXPECT_NE(
        failsafe.find(" m from its goal by the separation from vehicle " + (i == 0 ? b : a) + " ("),
        std::string::npos)
        << failsafe;
    EXPECT_EQ(v["modes"][1]["status"], "timeout");
  }
  const ToolRun text = fms(args + " --quiet");
  EXPECT_EQ(text.status, 1);
  EXPECT_NE(text.err.find("[0] " + a +
                          ": line 2: failsafe: mode timeout: FlyTo did not complete "
                          "by its timeout: held "),
            std::string::npos)
      << text.err;
  EXPECT_NE(text.err.find("by the separation from vehicle " + b + " ("), std::string::npos)
      << text.err;
}

TEST(Bytecode, CorruptedFileIsRejectedAndNothingFlies) {
  fms::compiler::CompileOptions options;
  options.file_name = "demo.vcl";
  const auto compiled = fms::compiler::compile(slurp(kSource + "/missions/demo.vcl"), options);
  ASSERT_TRUE(compiled.ok);
  std::vector<std::uint8_t> bytes = fms::bytecode::encode(compiled.program);
  bytes[bytes.size() / 2] ^= 0x5a;  // one flipped byte in the body: the checksum catches it
  const std::string path = temp_path("demo.vclb");
  {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  }
  const ToolRun r = fms("fly " + path);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find(path + ": bad bytecode ("), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("started"), std::string::npos) << r.out;
  fs::remove(path);

  // The intact file flies (the same loader path, not the compiler).
  const std::string good = temp_path("good.vclb");
  bytes[bytes.size() / 2] ^= 0x5a;
  {
    std::ofstream out(good, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  }
  const ToolRun ok = fms("fly " + good + " --quiet --max-time 12");
  // 12 s is not enough for the demo: it must stop, not complete, and say so.
  EXPECT_EQ(ok.status, 1) << ok.err;
  EXPECT_NE(ok.out.find("--max-time"), std::string::npos) << ok.out;
  fs::remove(good);
}

// Dynamic mode with the real tracker: pause, resume, a command inserted next and one appended
// behind the mission's Land (so it must take off again), compiled while flying.
TEST(Dynamic, PauseResumeInsertAppendWhileFlying) {
  const ToolRun r = fms("fly " + kSource +
                        "/missions/demo.vcl --json --at 14,pause --at 24,resume"
                        " --at '30,next:Hover (0, 0, -3) rel 2 sec'"
                        " --at '35,append:TakeoffTo (5, 5, -8) abs; Land'");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const auto& modes = j["vehicles"][0]["modes"];
  std::vector<std::string> got;
  for (const auto& m : modes) {
    EXPECT_EQ(m["status"], "done") << m.dump();
    got.push_back(m["command"].get<std::string>() + ":" + std::to_string(m["line"].get<int>()));
  }
  // demo.vcl lines 7-13, the Hover (line 1 of its fragment) after the FlyTo in progress at
  // 30 s (line 10), the appended TakeoffTo and Land (one line, ';') after the mission's Land.
  EXPECT_EQ(
      got, (std::vector<std::string>{"TakeoffTo:7", "Hover:8", "FlyTo:9", "FlyTo:10", "Hover:1",
                                     "MoveTo:11", "FlyTo:12", "Land:13", "TakeoffTo:1", "Land:1"}));
  // The paused FlyTo (line 9) took its 6.5 s plus the 10 s pause, and still finished.
  EXPECT_GT(modes[2]["t_end"].get<double>() - modes[2]["t_start"].get<double>(), 15.0);
  const auto& f = j["vehicles"][0]["final"];
  EXPECT_NEAR(f["x"].get<double>(), 5, 0.5);
  EXPECT_NEAR(f["y"].get<double>(), 5, 0.5);
  EXPECT_TRUE(f["landed"].get<bool>());
}

// A Land that cannot reach the ground is not landed: paused (holding) a second into the Land
// of the console's hop (take off 3 m, hover 1 s, Land from 4.1 s) and never resumed, the vehicle
// hovers above the ground until the time limit.
TEST(Dynamic, ALandHeldAboveTheGroundIsNotLanded) {
  const ToolRun r =
      fms("fly " + kSource + "/tests/runtime/console/hop.vcl --json --at 5,pause --max-time 20");
  EXPECT_EQ(r.status, 1) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["completed"].get<bool>());
  const auto& v = j["vehicles"][0];
  ASSERT_FALSE(v["modes"].empty());
  EXPECT_EQ(v["modes"].back()["command"], "Land");
  EXPECT_NE(v["modes"].back()["status"], "done");
  EXPECT_FALSE(v["final"]["landed"].get<bool>());
  EXPECT_LT(v["final"]["z"].get<double>(), -1.0);  // still in the air
}

TEST(Dynamic, AbortHoversThenLandsOnCommandButIsNotACompletion) {
  const ToolRun r = fms("fly " + kSource +
                        "/tests/e2e/crossing_north.vcl --json --at 10,abort --at 14,append:Land");
  EXPECT_EQ(r.status, 1) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["completed"].get<bool>());
  const auto& modes = j["vehicles"][0]["modes"];
  ASSERT_EQ(modes.size(), 3u);
  EXPECT_EQ(modes[1]["status"], "preempted");
  EXPECT_NEAR(modes[1]["t_end"].get<double>(), 10, 0.06);
  EXPECT_EQ(modes[2]["command"], "Land");
  EXPECT_EQ(modes[2]["status"], "done");
  // It stopped short of the FlyTo's goal (0, 15): aborted about 2.3 s into a 3 m/s leg.
  EXPECT_LT(j["vehicles"][0]["final"]["y"].get<double>(), 0);
  EXPECT_TRUE(j["vehicles"][0]["final"]["landed"].get<bool>());
}

// A fragment is named as the console names one: its number and time, not "--at 3".
TEST(Dynamic, ARejectedFragmentIsNamedByItsNumberAndTime) {
  const ToolRun r = fms("fly " + kSource +
                        "/tests/e2e/crossing_north.vcl --json --at '3,append:FlyTo (1, 2) abs'");
  EXPECT_NE(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("fragment 1 at t=3 s:1:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("fms fly: fragment 1 at t=3 s: rejected, 1 error(s)"), std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("--at 3"), std::string::npos) << r.err;
}

// Replacing the rest while flying: the leg in progress is cut short where the vehicle is, the
// fragment flies from there (compiled against the vehicle's state, its velocity included), and
// a replaced plan flown to its end is a completed flight.
TEST(Dynamic, ReplaceCutsTheLegShortAndFliesTheFragment) {
  const ToolRun r =
      fms("fly " + kSource +
          "/missions/demo.vcl --json --at '14,replace:Hover (0, 0, 0) rel 1 sec; Land'");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["completed"].get<bool>());
  const auto& v = j["vehicles"][0];
  EXPECT_TRUE(v["failsafe"].is_null());
  std::vector<std::string> got;
  for (const auto& m : v["modes"])
    got.push_back(m["command"].get<std::string>() + ":" + std::to_string(m["line"].get<int>()) +
                  ":" + m["status"].get<std::string>());
  EXPECT_EQ(got, (std::vector<std::string>{"TakeoffTo:7:done", "Hover:8:done", "FlyTo:9:preempted",
                                           "Hover:1:done", "Land:1:done"}));
  ASSERT_EQ(v["modes"].size(), 5u);
  EXPECT_NEAR(v["modes"][2]["t_end"].get<double>(), 14, 0.06);
  EXPECT_NEAR(v["modes"][3]["t_start"].get<double>(), 14, 0.06);
  // It landed part way along the FlyTo from HOME to (20, 0): not at either end.
  const auto& f = v["final"];
  EXPECT_TRUE(f["landed"].get<bool>());
  EXPECT_GT(f["x"].get<double>(), 2.0);
  EXPECT_LT(f["x"].get<double>(), 18.0);
  EXPECT_NEAR(f["y"].get<double>(), 0, 0.5);
}

// A flight that ends in a failsafe: a wind far beyond what the helicopter can fly in (30 m/s)
// makes the tracker fall back until the failsafe takes over. Exit 1, the JSON names the
// failsafe, and the text report prints it on stderr with the mission and the line.
TEST(Failsafe, AFlightEndedByAFailsafeExitsOneAndSaysWhy) {
  const std::string mission = kSource + "/missions/demo.vcl";
  const ToolRun r = fms("fly " + mission + " --wind 30,0 --json");
  EXPECT_EQ(r.status, 1) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["completed"].get<bool>());
  EXPECT_FALSE(j["timed_out"].get<bool>());
  const auto& v = j["vehicles"][0];
  EXPECT_FALSE(v["completed"].get<bool>());
  ASSERT_TRUE(v["failsafe"].is_string()) << v.dump();
  EXPECT_FALSE(v["failsafe"].get<std::string>().empty());
  ASSERT_FALSE(v["modes"].empty());
  EXPECT_NE(v["modes"].back()["status"], "done");

  const ToolRun text = fms("fly " + mission + " --wind 30,0 --quiet");
  EXPECT_EQ(text.status, 1);
  EXPECT_NE(text.err.find(mission + ": line "), std::string::npos) << text.err;
  EXPECT_NE(text.err.find(": failsafe: " + v["failsafe"].get<std::string>()), std::string::npos)
      << text.err;
  EXPECT_NE(text.out.find("NOT completed"), std::string::npos) << text.out;
}

// Issue 15, the lean closed-loop part (scripts/wind-sweep.sh runs every mission and seed):
// the demo in 10 m/s with 2 m/s gusts completes and lands within 0.5 m of its landing point;
// in 14 m/s with 3 m/s gusts it is never lost (completes, or a failsafe lands it, never below
// the ground, never crashed).
TEST(Wind, DemoInTenPlusTwoCompletesAndLandsOnItsPoint) {
  const ToolRun r = fms("fly " + kSource + "/missions/demo.vcl --wind 10,0,2 --json");
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  const auto j = nlohmann::json::parse(r.out);
  const auto& v = j["vehicles"][0];
  EXPECT_TRUE(v["completed"].get<bool>());
  EXPECT_TRUE(v["failsafe"].is_null());
  EXPECT_TRUE(v["final"]["landed"].get<bool>());
  EXPECT_NEAR(v["final"]["x"].get<double>(), 0.0, 0.5);
  EXPECT_NEAR(v["final"]["y"].get<double>(), 0.0, 0.5);
  // 12 m/s of steady wind plus gusts is above the default profile's 10 m/s: warned.
  EXPECT_NE(r.err.find("warning: the wind"), std::string::npos) << r.err;
}

TEST(Wind, FourteenPlusThreeIsNeverLost) {
  const ToolRun r = fms("fly " + kSource + "/missions/demo.vcl --wind 14,3,3 --seed 2 --json");
  const auto j = nlohmann::json::parse(r.out);
  const auto& v = j["vehicles"][0];
  const auto& f = v["final"];
  // Down: on the ground or at Land's touchdown height (Land completes there; in gusts the
  // vehicle may still be moving, which the summary's "landed" does not count), not below.
  EXPECT_GE(f["z"].get<double>(), -0.2) << v.dump();
  EXPECT_LE(f["z"].get<double>(), 0.01) << v.dump();
  if (!v["completed"].get<bool>()) {
    ASSERT_TRUE(v["failsafe"].is_string());
    EXPECT_EQ(v["failsafe"].get<std::string>().find("crashed"), std::string::npos) << v.dump();
    EXPECT_EQ(r.status, 1);
  }
}

// The warning before take-off, only when the configured wind (steady plus gusts) is above the
// profile's max_wind_mps; --estimator off is accepted (the comparison), a bad value is not.
TEST(Wind, WarnsBeforeTakeoffOnlyAboveTheProfileLimit) {
  const std::string demo = kSource + "/missions/demo.vcl --max-time 0.5 --json";
  const ToolRun above = fms("fly " + demo + " --wind 8,6,0.5");  // 10 + 0.5 > 10
  EXPECT_NE(above.err.find("warning: the wind (steady 10.0 m/s plus gusts 0.5 m/s"),
            std::string::npos)
      << above.err;
  const ToolRun below = fms("fly " + demo + " --wind 6,0,3");  // 9 <= 10
  EXPECT_EQ(below.err.find("warning"), std::string::npos) << below.err;
  const std::string profile = temp_path("windy.json");
  std::ofstream(profile) << R"({"max_wind_mps": 15})";
  const ToolRun allowed = fms("fly " + demo + " --wind 12,0,2 --vehicle " + profile);
  EXPECT_EQ(allowed.err.find("warning"), std::string::npos) << allowed.err;
  fs::remove(profile);
  const ToolRun off = fms("fly " + demo + " --estimator off");
  EXPECT_EQ(off.status, 1) << off.err;  // stopped by --max-time, but flown
  EXPECT_EQ(fms("fly " + demo + " --estimator maybe").status, 2);
}

// --realtime paces the flight by the wall clock: it never runs ahead of it. (A loaded machine
// can only make it slower, so this bound cannot flake.)
TEST(Realtime, TheFlightKeepsToTheWallClock) {
  const ToolRun r = fms("fly " + kSource + "/missions/demo.vcl --realtime --max-time 4 --json");
  EXPECT_EQ(r.status, 1) << r.err;  // stopped by --max-time
  const auto j = nlohmann::json::parse(r.out);
  const double flown = j["flight_time_s"].get<double>();
  EXPECT_GE(flown, 1.0);
  EXPECT_GE(j["wall_time_s"].get<double>(), flown);
  EXPECT_LE(j["realtime_factor"].get<double>(), 1.0);
}

// A pass-by corner is flown as the planned turn of flight/corner.h, and the compiler checks the
// very reference the modes fly against the geofence (compiler/reference_check.cpp): exact to
// the tracking error, so a fence 0.5 m beyond the flown path is accepted and one 0.5 m inside it
// rejected. The U-turn reverses 2.5 m short of its waypoint, so a fence between the two is
// accepted too. Land after a pass-by brakes from the pass-by's speed, from where the pass-by
// hands over (up to the pass radius, 3 m, short of the waypoint).
TEST(Geofence, CompilerCheckOfAPassByCornerIsExact) {
  struct Corner {
    const char* after;  // what follows FlyTo (40, 0, -10) abs vel 5 mps passby
    double below_m;     // a fence this far inside the flown path is rejected
    double above_m;     // and one this far outside accepted
  };
  for (const Corner c : {Corner{"FlyTo (40, 40, -10) abs\n", 0.5, 0.5},  // 90 deg
                         Corner{"FlyTo (0, 0, -10) abs\n", 0.5, 0.5},    // U-turn
                         Corner{"FlyTo (10, 15, -10) abs\n", 0.5, 0.5},  // 150 deg
                         Corner{"", 0.1, 3.5}}) {                        // straight into Land
    const std::string mission = std::string("TakeoffTo (0, 0, -10) abs\n") +
                                "FlyTo (40, 0, -10) abs vel 5 mps passby\n" + c.after + "Land\n";
    const std::string path = temp_path("corner.vcl");
    const std::string log = temp_path("corner.csv");
    std::ofstream(path) << mission;
    const ToolRun r = fms("fly " + path + " --quiet --log " + log);
    ASSERT_EQ(r.status, 0) << r.err << mission;
    std::ifstream in(log);
    std::string line;
    std::getline(in, line);
    ASSERT_EQ(line.rfind("t,vehicle,x,", 0), 0u) << line;
    double flown_max_x = -1e9;
    while (std::getline(in, line)) {
      const std::size_t a = line.find(',', line.find(',') + 1) + 1;
      flown_max_x = std::max(flown_max_x, std::stod(line.substr(a, line.find(',', a) - a)));
    }
    ASSERT_GT(flown_max_x, 37.0) << mission;

    fms::compiler::CompileOptions tight;
    tight.profile.geofence.x_max_m = flown_max_x - c.below_m;
    const auto rejected = fms::compiler::compile(mission, tight);
    EXPECT_FALSE(rejected.ok) << mission << "flown to x = " << flown_max_x;
    fms::compiler::CompileOptions roomy;
    roomy.profile.geofence.x_max_m = flown_max_x + c.above_m;
    const auto accepted = fms::compiler::compile(mission, roomy);
    EXPECT_TRUE(accepted.ok) << mission << "flown to x = " << flown_max_x << ": "
                             << (accepted.diagnostics.empty() ? ""
                                                              : accepted.diagnostics[0].message);
    fs::remove(path);
    fs::remove(log);
  }
}

// The verdict through the binary (issue 25). The demo flown as planned is completed, exit 0,
// and the text report prints both figures; the same flight judged with a cross-track
// tolerance of 0.1 m (the demo's pass-by turn alone cuts its corner by about 0.8 m, and the
// tracker's own error is of that order) has deviated: exit 1, a line naming the worst point
// and its mission line, and the JSON's outcome and figures.
TEST(Verdict, TheDemoIsCompletedAndPrintsBothFigures) {
  const std::string demo = kSource + "/missions/demo.vcl";
  const ToolRun r = fms("fly " + demo + " --quiet");
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  EXPECT_NE(r.out.find(demo + ": completed; final"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\n  path: worst waypoint miss "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(", tolerance 3 m; worst cross-track "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(", tolerance 5 m\n"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("deviated"), std::string::npos) << r.out;
}

TEST(Verdict, ATightCrossTrackToleranceMakesTheDemoDeviateWithExitOne) {
  const std::string demo = kSource + "/missions/demo.vcl";
  const std::string profile = temp_path("tight.json");
  std::ofstream(profile) << R"({"cross_track_tolerance_m": 0.1})";
  const ToolRun r = fms("fly " + demo + " --json --vehicle " + profile);
  EXPECT_EQ(r.status, 1) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["completed"].get<bool>());  // the mission ran to its end ...
  EXPECT_EQ(j["outcome"], "deviated");      // ... off its plan
  const auto& v = j["vehicles"][0];
  EXPECT_EQ(v["outcome"], "deviated");
  EXPECT_TRUE(v["failsafe"].is_null());
  const auto& c = v["path"]["cross_track"];
  EXPECT_GT(c["max_m"].get<double>(), 0.1);
  EXPECT_DOUBLE_EQ(c["tolerance_m"].get<double>(), 0.1);
  EXPECT_FALSE(c["within"].get<bool>());
  ASSERT_TRUE(c["line"].is_number()) << c.dump();
  const int line = c["line"].get<int>();
  EXPECT_GE(line, 7);  // a flight command of demo.vcl (lines 7-13)
  EXPECT_LE(line, 13);
  // The waypoints are still within the pass radius: only the cross-track deviated.
  EXPECT_TRUE(v["path"]["worst_waypoint"]["within"].get<bool>());
  EXPECT_LE(v["path"]["worst_waypoint"]["miss_m"].get<double>(), 3.0);
  ASSERT_TRUE(v["deviation"].is_string()) << v.dump();
  const std::string why = v["deviation"];
  EXPECT_EQ(why.rfind("cross-track ", 0), 0u) << why;
  EXPECT_NE(why.find(" during line " + std::to_string(line) + " (tolerance 0.1 m)"),
            std::string::npos)
      << why;

  const ToolRun text = fms("fly " + demo + " --quiet --vehicle " + profile);
  EXPECT_EQ(text.status, 1) << text.err;
  EXPECT_NE(text.out.find(demo + ": deviated; final"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("\ndeviated: " + why + "\n"), std::string::npos) << text.out;
  fs::remove(profile);
}

// The lawn-mower survey of issue 25 (pass-by corners at 6 m/s on 10 m side legs). Whether it
// deviates depends on the corner planner; whatever it flies, the verdict must agree with its
// own figures, name the worst of them, and set the exit status.
TEST(Verdict, TheLawnMowerSurveyIsJudgedByItsOwnFigures) {
  const ToolRun r = fms("fly " + kSource + "/tests/e2e/lawnmower.vcl --json");
  const auto j = nlohmann::json::parse(r.out);
  const auto& v = j["vehicles"][0];
  ASSERT_TRUE(v["completed"].get<bool>()) << r.err;
  const auto& path = v["path"];
  double worst = 0;
  int worst_line = 0;
  for (const auto& w : path["waypoints"]) {
    if (w["closest_m"].is_number() && w["closest_m"].get<double>() > worst) {
      worst = w["closest_m"].get<double>();
      worst_line = w["line"].get<int>();
    }
  }
  EXPECT_DOUBLE_EQ(path["worst_waypoint"]["miss_m"].get<double>(), worst);
  EXPECT_EQ(path["worst_waypoint"]["line"], worst_line);
  const double cross = path["max_cross_track_m"].get<double>();
  EXPECT_DOUBLE_EQ(path["cross_track"]["max_m"].get<double>(), cross);
  const bool missed = worst > 3.0, strayed = cross > 5.0;
  ::testing::Test::RecordProperty("worst_waypoint_miss_m", std::to_string(worst));
  ::testing::Test::RecordProperty("max_cross_track_m", std::to_string(cross));
  if (missed || strayed) {
    EXPECT_EQ(r.status, 1);
    EXPECT_EQ(v["outcome"], "deviated");
    const std::string why = v["deviation"];
    if (missed) {
      EXPECT_NE(why.find("(line " + std::to_string(worst_line) + ") missed by "), std::string::npos)
          << why;
    }
    if (strayed) {
      EXPECT_NE(why.find("cross-track "), std::string::npos) << why;
    }
  } else {
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(v["outcome"], "completed");
  }
}

TEST(Usage, BadArgumentsExitTwo) {
  EXPECT_EQ(fms("fly").status, 2);
  EXPECT_EQ(fms("fly " + kSource + "/missions/demo.vcl --seed x").status, 2);
  EXPECT_EQ(fms("fly /nonexistent/mission.vcl").status, 2);
  EXPECT_EQ(fms("fly " + kSource + "/missions/demo.vcl --at 3,jump").status, 2);
  EXPECT_EQ(fms("fly " + kSource + "/missions/demo.vcl --at 3,1:pause").status, 2);
  const std::string dir = kSource + "/tests/e2e/";
  EXPECT_EQ(
      fms("fly " + dir + "crossing_north.vcl " + dir + "crossing_south.vcl --start 1,2").status, 2);
}

TEST(Rejected, MissionWithErrorsPrintsDiagnosticsAndDoesNotFly) {
  const std::string path = temp_path("bad.vcl");
  {
    std::ofstream out(path);
    out << "TakeoffTo (0, 0, -10) abs\nFlyTo (10, 0, -10) abs vel 3\nLand\n";
  }
  const ToolRun r = fms("fly " + path);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find(path + ":2:"), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find("started"), std::string::npos);
  fs::remove(path);
}

}  // namespace
