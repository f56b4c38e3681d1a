// Corners that fit, flown with the NMPC by the real tools (issue 25): the lawn-mower survey
// whose short side legs used to send the reference 64 m off its field is accepted by
// `vclc --check` with a fence 10 m around the field and flown within it, on its rows; and a
// sample of the generated missions of the reference property test
// (tests/runtime/vm/reference_flight_test.cpp, same seed) flies to completion within the
// verdict's tolerances. `fms plan` gives the same path without the NMPC.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/generated_missions.h"
#include "support/tool_run.h"

namespace {

const std::string kBin = FMS_BINARY_DIR;
const std::string kSource = FMS_SOURCE_DIR;
const std::string kMower = kSource + "/tests/e2e/lawnmower.vcl";
const std::string kFence = kSource + "/tests/e2e/lawnmower_fence.json";

fms::testing::ToolRun run(const std::string& args) {
  return fms::testing::run_tool(args, "fms_corners");
}

TEST(Corners, TheLawnMowerSurveyIsCheckedAndFlownInsideItsFence) {
  const auto check = run(kBin + "/compiler/vclc --check " + kMower + " --vehicle " + kFence);
  EXPECT_EQ(check.status, 0) << check.out << check.err;

  const auto r = run(kBin + "/runtime/fms/fms fly " + kMower + " --vehicle " + kFence + " --json");
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["outcome"], "completed") << r.out;
  const nlohmann::json& v = j["vehicles"][0];
  EXPECT_TRUE(v["failsafe"].is_null()) << v.dump();
  // On its rows: within the pass radius (3 m) of the plan, and every corner passed within it.
  EXPECT_LE(v["path"]["max_cross_track_m"].get<double>(), 3.0) << v["path"].dump();
  for (const auto& w : v["path"]["waypoints"]) {
    ASSERT_FALSE(w["closest_m"].is_null()) << w.dump();
    EXPECT_LE(w["closest_m"].get<double>(), 3.0) << w.dump();
  }
}

TEST(Corners, PlanGivesTheLawnMowersPathWithoutTheNmpc) {
  const auto r = run(kBin + "/runtime/fms/fms plan " + kMower + " --vehicle " + kFence + " --json");
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["completed"].get<bool>());
  EXPECT_EQ(j["modes"].size(), 11u);  // TakeoffTo, nine FlyTo, Land
  EXPECT_EQ(j["modes"][0]["command"], "TakeoffTo");
  EXPECT_EQ(j["modes"][0]["line"], 5);
  EXPECT_EQ(j["modes"][10]["command"], "Land");
  // 5 rows of 60 m and 4 side legs of 10 m, less what the corners cut (11.6 m), plus 10 m up
  // and 10 m down.
  EXPECT_NEAR(j["distance_m"].get<double>(), 350.0, 5.0);
  EXPECT_GT(j["duration_s"].get<double>(), 60.0);
  EXPECT_LT(j["wall_time_s"].get<double>(), 5.0);  // a sanity bound, not the speed target
}

// The generated missions of the property test, flown with the NMPC: the first few that fit
// the default fence with room to spare.
TEST(Corners, GeneratedMissionsFlyWithinTheVerdictsTolerances) {
  const std::uint64_t seed = 20261219;  // the property test's default seed
  const fms::profile::VehicleProfile profile;
  const auto missions = fms::testing::generate_missions(seed, 200, profile);
  int flown = 0;
  for (std::size_t n = 0; n < missions.size() && flown < 4; ++n) {
    if (missions[n].extent_m() > 300) continue;
    ++flown;
    const std::string file =
        fms::testing::temp_path("fms_corners", "mission" + std::to_string(n) + ".vcl");
    std::ofstream(file) << missions[n].vcl();
    const auto r = run(kBin + "/runtime/fms/fms fly " + file + " --json");
    std::filesystem::remove(file);
    EXPECT_EQ(r.status, 0) << "seed " << seed << ", mission " << n << ":\n"
                           << missions[n].vcl() << r.err;
    if (r.out.empty()) continue;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["outcome"], "completed") << "seed " << seed << ", mission " << n << ":\n"
                                         << missions[n].vcl() << j["vehicles"][0]["path"].dump();
    const nlohmann::json& path = j["vehicles"][0]["path"];
    std::printf(
        "generated mission %zu: worst waypoint miss %.2f m, worst cross-track %.2f m\n", n,
        path["worst_waypoint"].is_object() ? path["worst_waypoint"]["miss_m"].get<double>() : 0.0,
        path["max_cross_track_m"].get<double>());
  }
  EXPECT_EQ(flown, 4);
}

}  // namespace
