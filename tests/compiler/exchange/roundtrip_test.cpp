// Every mission in missions/ exported to .plan and to QGC WPL, imported again: the program flies
// the same path (straight legs to the micrometre; BankToTurn arcs as waypoints on the arc, at
// most 30 deg apart with segments within 0.5 m of it), and exporting the imported program gives
// the same items again.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include <nlohmann/json.hpp>

#include "compiler/compiler.h"
#include "compiler/exchange/exchange.h"
#include "path_oracle.h"

namespace {

using fms::exchange::Format;
using oracle::Step;

constexpr double kPi = std::numbers::pi;

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::filesystem::path> missions() {
  std::vector<std::filesystem::path> out;
  for (const auto& e :
       std::filesystem::directory_iterator(std::filesystem::path(FMS_SOURCE_DIR) / "missions"))
    if (e.path().extension() == ".vcl") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

double wrap(double a) {
  a = std::remainder(a, 2 * kPi);
  return a <= -kPi ? a + 2 * kPi : a;
}

void expect_same_path(const std::vector<Step>& orig, const std::vector<Step>& back) {
  std::size_t j = 0;
  for (std::size_t i = 0; i < orig.size(); ++i) {
    const Step& s = orig[i];
    SCOPED_TRACE("original step " + std::to_string(i));
    if (s.kind == Step::Kind::kArc) {
      const double side = s.sweep > 0 ? 1 : -1;
      double swept = 0, previous = 0;
      int samples = 0;
      while (true) {
        ASSERT_LT(j, back.size()) << "the arc's waypoints run out";
        const Step& b = back[j++];
        EXPECT_EQ(b.kind, Step::Kind::kPass);
        EXPECT_NEAR(b.vel, s.vel, 1e-9);
        EXPECT_NEAR(b.z, s.z, 1e-6);
        EXPECT_NEAR(std::hypot(b.x - s.cx, b.y - s.cy), s.radius, 1e-6) << "off the arc";
        const double angle = side * (std::atan2(b.y - s.cy, b.x - s.cx) - s.phi0);
        double step = std::remainder(angle - previous, 2 * kPi);  // steps are under 180 deg
        if (step < 0) step += 2 * kPi;
        previous = angle;
        EXPECT_GT(step, 0);
        EXPECT_LE(step, fms::exchange::kArcMaxStepDeg * kPi / 180 + 1e-6);
        EXPECT_LE(s.radius * (1 - std::cos(step / 2)), fms::exchange::kArcSagittaM + 1e-6);
        swept += step;
        ++samples;
        if (std::hypot(b.x - s.x, b.y - s.y) < 1e-6 && swept > std::fabs(s.sweep) - 1e-6) break;
        ASSERT_LT(swept, std::fabs(s.sweep) + 1e-6) << "sampled past the arc's end";
      }
      EXPECT_GE(samples, static_cast<int>(std::ceil(std::fabs(s.sweep) / (kPi / 6) - 1e-9)));
      continue;
    }
    ASSERT_LT(j, back.size()) << "the imported path is shorter";
    const Step& b = back[j++];
    EXPECT_EQ(b.kind, s.kind);
    EXPECT_NEAR(b.x, s.x, 1e-6);
    EXPECT_NEAR(b.y, s.y, 1e-6);
    EXPECT_NEAR(b.z, s.z, 1e-6);
    EXPECT_FALSE(b.move_to);  // MoveTo comes back as FlyTo stopover with its heading
    if (s.kind == Step::Kind::kStop || s.kind == Step::Kind::kPass) {
      EXPECT_NEAR(b.vel, s.vel, 1e-9);
    }
    if (s.kind == Step::Kind::kHover) {
      EXPECT_NEAR(b.duration, s.duration, 1e-9);
    }
    if (s.fixed_heading) {
      EXPECT_TRUE(b.fixed_heading);
      EXPECT_NEAR(wrap(b.heading - s.heading), 0, 1e-9);
    } else if (s.move_to) {
      EXPECT_TRUE(b.fixed_heading) << "MoveTo's kept heading is written out";
    } else {
      EXPECT_FALSE(b.fixed_heading);
    }
  }
  EXPECT_EQ(j, back.size()) << "the imported path is longer";
}

// The items of two exports, compared value by value (degrees to 1e-10, i.e. 0.01 mm).
void expect_same_items(const std::string& a, const std::string& b, Format f) {
  std::vector<std::vector<double>> ra, rb;
  auto rows = [f](const std::string& text) {
    std::vector<std::vector<double>> out;
    if (f == Format::kPlan) {
      const nlohmann::json plan = nlohmann::json::parse(text);
      for (const auto& it : plan["mission"]["items"]) {
        std::vector<double> r{it["command"].get<double>(), it["frame"].get<double>()};
        for (const auto& p : it["params"]) r.push_back(p.is_null() ? NAN : p.get<double>());
        out.push_back(r);
      }
    } else {
      std::istringstream in(text);
      std::string line;
      std::getline(in, line);
      while (std::getline(in, line)) {
        std::istringstream fields(line);
        std::vector<double> r;
        std::string field;
        while (std::getline(fields, field, '\t')) r.push_back(std::stod(field));
        out.push_back(r);
      }
    }
    return out;
  };
  ra = rows(a);
  rb = rows(b);
  ASSERT_EQ(ra.size(), rb.size());
  for (std::size_t i = 0; i < ra.size(); ++i) {
    ASSERT_EQ(ra[i].size(), rb[i].size());
    for (std::size_t k = 0; k < ra[i].size(); ++k) {
      if (std::isnan(ra[i][k])) {
        EXPECT_TRUE(std::isnan(rb[i][k])) << "item row " << i << " field " << k;
      } else {
        EXPECT_NEAR(ra[i][k], rb[i][k], 1e-10) << "item row " << i << " field " << k;
      }
    }
  }
}

class RoundTrip : public ::testing::TestWithParam<Format> {};

TEST_P(RoundTrip, EveryMissionFliesTheSamePathAndExportsTheSameItems) {
  const Format format = GetParam();
  const fms::profile::VehicleProfile profile;
  ASSERT_GE(missions().size(), 5u);
  for (const auto& path : missions()) {
    SCOPED_TRACE(path.filename().string());
    fms::compiler::CompileOptions co;
    co.file_name = path.string();
    const auto compiled = fms::compiler::compile(read(path), co);
    ASSERT_TRUE(compiled.ok);
    fms::exchange::ExportOptions eo;
    const auto exported = fms::exchange::export_mission(compiled.program, format, eo);
    ASSERT_TRUE(exported) << exported.error().text();

    fms::exchange::ImportOptions io;
    io.compile.file_name =
        path.stem().string() + (format == Format::kPlan ? ".plan" : ".waypoints");
    const auto imported = fms::exchange::import_mission(exported->text, io);
    // Not even a warning: our own .plan's fence is the profile's box.
    for (const auto& d : imported.diagnostics) ADD_FAILURE() << fms::exchange::format_diagnostic(d);
    ASSERT_TRUE(imported.ok) << imported.vcl;
    expect_same_path(oracle::flatten(compiled.program, profile),
                     oracle::flatten(imported.program, profile));

    const auto again = fms::exchange::export_mission(imported.program, format, eo);
    ASSERT_TRUE(again) << again.error().text();
    expect_same_items(exported->text, again->text, format);
  }
}

INSTANTIATE_TEST_SUITE_P(Formats, RoundTrip, ::testing::Values(Format::kPlan, Format::kWpl),
                         [](const auto& param_info) {
                           return fms::exchange::format_name(param_info.param);
                         });

TEST(RoundTrip, RepeatsBecomeDoJumpsAndDriftingLapsAreWrittenOut) {
  auto items = [](const char* vcl) {
    fms::compiler::CompileOptions co;
    const auto c = fms::compiler::compile(vcl, co);
    EXPECT_TRUE(c.ok);
    const auto e = fms::exchange::export_mission(c.program, Format::kPlan, {});
    EXPECT_TRUE(e) << e.error().text();
    std::vector<int> commands;
    const nlohmann::json plan = nlohmann::json::parse(e ? e->text : std::string("{}"));
    for (const auto& it : plan["mission"]["items"]) commands.push_back(it["command"].get<int>());
    return commands;
  };
  // Same laps: the body once, then DO_JUMP.
  EXPECT_EQ(
      items("TakeoffTo (0,0,-10) abs\nrepeat 4 { FlyTo (10,0,-10) abs; FlyTo (0,0,-10) abs }\n"
            "Land\n"),
      (std::vector<int>{22, 178, 16, 16, 177, 21}));
  // A rel lap that drifts north 5 m each time: written out lap by lap.
  EXPECT_EQ(items("TakeoffTo (0,0,-10) abs\nrepeat 3 { FlyTo (5,0,0) rel }\nLand\n"),
            (std::vector<int>{22, 178, 16, 16, 16, 21}));
  // A repeat holding a repeat: the outer laps written out, each with its own inner DO_JUMP
  // (autopilots count a DO_JUMP's repeats once per mission).
  EXPECT_EQ(items("TakeoffTo (0,0,-10) abs\nrepeat 2 { repeat 3 { FlyTo (5,0,-10) abs; "
                  "FlyTo (0,0,-10) abs }\nHover (0,0,-10) abs 1 sec }\nLand\n"),
            (std::vector<int>{22, 178, 16, 16, 177, 19, 178, 16, 16, 177, 19, 21}));
}

TEST(RoundTrip, AnEmptyMissionIsNotExported) {
  const auto c = fms::compiler::compile("# nothing\n", {});
  ASSERT_TRUE(c.ok);
  const auto e = fms::exchange::export_mission(c.program, Format::kPlan, {});
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().text(), "the mission has no flight commands: nothing to export");
}

TEST(RoundTrip, RelCommandsNeedAKnownStart) {
  fms::compiler::CompileOptions co;
  co.start.airborne = true;
  const auto c = fms::compiler::compile("FlyTo (5,0,0) rel\nFlyTo (5,0,-10) abs\nLand\n", co);
  ASSERT_TRUE(c.ok);
  fms::exchange::ExportOptions eo;
  eo.start = co.start;
  const auto e = fms::exchange::export_mission(c.program, Format::kWpl, eo);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().text().find(
                "FlyTo at line 1 is rel, and the vehicle starts airborne at an unknown"),
            std::string::npos)
      << e.error().text();
  // Given the start, it exports.
  eo.start.position_given = true;
  eo.start.z = -10;
  EXPECT_TRUE(fms::exchange::export_mission(c.program, Format::kWpl, eo));
}

TEST(RoundTrip, NestedDoJumpsCountOncePerMission) {
  // Items 2-3 loop twice more inside a loop over items 2-5 run twice more: the inner DO_JUMP
  // is spent on the first outer pass, so the inner legs fly 3 + 1 + 1 times.
  const std::string plan = R"({"fileType": "Plan", "version": 1, "groundStation": "t",
    "mission": {"version": 2, "plannedHomePosition": [47.397742, 8.545594, 488], "items": [
      {"type": "SimpleItem", "command": 22, "frame": 3, "autoContinue": true,
       "params": [0, 0, 0, null, 47.397742, 8.545594, 10]},
      {"type": "SimpleItem", "command": 16, "frame": 3, "autoContinue": true,
       "params": [0, 0, 0, null, 47.397832, 8.545594, 10]},
      {"type": "SimpleItem", "command": 16, "frame": 3, "autoContinue": true,
       "params": [0, 0, 0, null, 47.397742, 8.545594, 10]},
      {"type": "SimpleItem", "command": 177, "frame": 2, "autoContinue": true,
       "params": [2, 2, 0, 0, 0, 0, 0]},
      {"type": "SimpleItem", "command": 19, "frame": 3, "autoContinue": true,
       "params": [1, 0, 0, null, 0, 0, 10]},
      {"type": "SimpleItem", "command": 177, "frame": 2, "autoContinue": true,
       "params": [2, 2, 0, 0, 0, 0, 0]},
      {"type": "SimpleItem", "command": 21, "frame": 3, "autoContinue": true,
       "params": [0, 0, 0, null, 0, 0, 0]}]}})";
  fms::exchange::ImportOptions io;
  io.compile.file_name = "nested.plan";
  const auto r = fms::exchange::import_mission(plan, io);
  ASSERT_TRUE(r.ok) << r.vcl;
  const auto steps = oracle::flatten(r.program, {});
  int north = 0, hovers = 0;
  for (const auto& s : steps) {
    if (s.kind == Step::Kind::kStop && s.x > 5) ++north;
    if (s.kind == Step::Kind::kHover) ++hovers;
  }
  EXPECT_EQ(north, 5);
  EXPECT_EQ(hovers, 3);
}

}  // namespace
