// `fms peg fly` end to end: the real binary flies the game with the NMPC on a small grid
// (--json keys, the SVG), keeps two pursuers sent to one cell apart, refuses a grid beyond the
// geofence with exit 1, and its usage errors.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/tool_run.h"

namespace {

namespace fs = std::filesystem;

const std::string kFms = std::string(FMS_BINARY_DIR) + "/runtime/fms/fms";

using fms::testing::slurp;
using fms::testing::ToolRun;

std::string temp_path(const std::string& name) {
  return fms::testing::temp_path("fms_pegfly", name);
}

ToolRun fms(const std::string& args) {
  return fms::testing::run_tool(kFms + " " + args, "fms_pegfly");
}

TEST(PegFly, FliesASmallGameWithTheNmpcAndDrawsIt) {
  const std::string svg = temp_path("game.svg");
  const ToolRun r = fms("peg fly --grid 4 --max-steps 3 --seed 1 --json --svg " + svg);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  for (const char* key : {"result", "captured", "step", "time_flown_s", "takeoff_s",
                          "min_separation_m", "pursuers", "evader", "captured_by", "late_legs",
                          "message", "grid", "cell_m", "seed", "max_steps", "svg"})
    EXPECT_TRUE(j.contains(key)) << key;
  const std::string result = j["result"];
  EXPECT_TRUE(result == "captured" || result == "capped") << result;
  EXPECT_GE(j["step"].get<int>(), 1);
  EXPECT_LE(j["step"].get<int>(), 3);
  EXPECT_GT(j["time_flown_s"].get<double>(), 0.0);
  ASSERT_EQ(j["pursuers"].size(), 2u);
  // The avoidance term keeps the two helicopters apart (the NMPC's safety distance is 3 m).
  EXPECT_GT(j["min_separation_m"].get<double>(), 2.5);
  EXPECT_GT(
      j["pursuers"][0]["distance_m"].get<double>() + j["pursuers"][1]["distance_m"].get<double>(),
      5.0);
  const std::string text = slurp(svg);
  EXPECT_NE(text.find("<svg"), std::string::npos);
  EXPECT_NE(text.find("id=\"track1\""), std::string::npos);
  EXPECT_NE(text.find("id=\"track2\""), std::string::npos);
  EXPECT_NE(text.find("id=\"evader\""), std::string::npos);
  EXPECT_NE(text.find("id=\"map\""), std::string::npos);
  fs::remove(svg);
}

// Both pursuers are sent to the centre cell: the NMPC's avoidance term (on with two vehicles)
// keeps them apart, beyond its 3 m safety distance, and both still count as arrived.
TEST(PegFly, TwoPursuersSentToOneCellAreKeptApart) {
  const ToolRun r = fms("peg fly --grid 3 --policy " + std::string(FMS_SOURCE_DIR) +
                        "/tests/e2e/peg_converge.lua --evader-stay 1 --capture 0.5 --view 0 "
                        "--max-steps 2 --seed 1 --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["result"], "capped");
  EXPECT_EQ(j["pursuers"][0]["target"], nlohmann::json::array({2, 2}));
  EXPECT_EQ(j["pursuers"][1]["target"], nlohmann::json::array({2, 2}));
  EXPECT_GT(j["min_separation_m"].get<double>(), 3.0);
  EXPECT_EQ(j["late_legs"], 0);
}

TEST(PegFly, AGridBeyondTheGeofenceIsRefusedByTheGate) {
  const ToolRun r = fms("peg fly --grid 2 --cell 20 --view 1 --centre 0,520 --max-steps 2 --json");
  EXPECT_EQ(r.status, 1) << r.out << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["result"], "refused");
  EXPECT_NE(j["message"].get<std::string>().find("outside the geofence"), std::string::npos)
      << j["message"];
  EXPECT_EQ(j["step"], 0);
}

TEST(PegFly, AnswersHelpAndRefusesBadFlags) {
  const ToolRun help = fms("peg fly --help");
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("usage: fms peg fly"), std::string::npos);
  EXPECT_NE(help.out.find("--step-period"), std::string::npos);
  const ToolRun bad = fms("peg fly --grid 1");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("--grid must be in 2..1000"), std::string::npos) << bad.err;
  EXPECT_EQ(fms("peg fly --frob").status, 2);
  const ToolRun missing = fms("peg fly --policy /nonexistent/policy.lua");
  EXPECT_NE(missing.status, 0);
  EXPECT_NE(missing.err.find("/nonexistent/policy.lua"), std::string::npos) << missing.err;
}

}  // namespace
