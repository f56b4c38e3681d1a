// The vehicle profile loader: defaults, overrides, and malformed files.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "profile/vehicle_profile.h"

using fms::profile::parse_profile;

TEST(Profile, EmptyObjectGivesDefaults) {
  const auto r = parse_profile("{}", "p.json");
  ASSERT_TRUE(r) << r.error().text();
  EXPECT_DOUBLE_EQ(r->max_speed_mps, fms::profile::VehicleProfile{}.max_speed_mps);
}

TEST(Profile, OverridesAndGeofence) {
  const auto r =
      parse_profile(R"({"name": "x", "max_speed_mps": 7, "geofence": {"x_max_m": 50}})", "p.json");
  ASSERT_TRUE(r) << r.error().text();
  EXPECT_EQ(r->name, "x");
  EXPECT_DOUBLE_EQ(r->max_speed_mps, 7);
  EXPECT_DOUBLE_EQ(r->geofence.x_max_m, 50);
}

TEST(Profile, WindLimit) {
  EXPECT_DOUBLE_EQ(fms::profile::VehicleProfile{}.max_wind_mps, 10.0);
  const auto r = parse_profile(R"({"max_wind_mps": 14})", "p.json");
  ASSERT_TRUE(r) << r.error().text();
  EXPECT_DOUBLE_EQ(r->max_wind_mps, 14);
  for (const char* bad : {R"({"max_wind_mps": -1})", R"({"max_wind_mps": 0})",
                          R"({"max_wind_mps": "strong"})", R"({"max_wind_mps": 500})"}) {
    const auto b = parse_profile(bad, "p.json");
    ASSERT_FALSE(b) << bad;
    EXPECT_NE(b.error().text().find("max_wind_mps"), std::string::npos) << b.error().text();
  }
}

TEST(Profile, MinimumTurnRadius) {
  fms::profile::VehicleProfile p;
  p.max_bank_deg = 45;
  EXPECT_NEAR(p.min_turn_radius_m(10), 100 / fms::profile::kGravityMps2, 1e-9);
}

TEST(Profile, LegSpeedKeepsTheClimbAndDescentRates) {
  const fms::profile::VehicleProfile p;             // climb 1.5 m/s, descent 1.0 m/s
  EXPECT_DOUBLE_EQ(p.leg_speed_mps(0, 5), 5);       // level: as commanded
  EXPECT_DOUBLE_EQ(p.leg_speed_mps(-1, 5), 1.5);    // straight up
  EXPECT_DOUBLE_EQ(p.leg_speed_mps(1, 5), 1.0);     // straight down
  EXPECT_DOUBLE_EQ(p.leg_speed_mps(-0.5, 5), 3.0);  // 30 deg climb: 1.5 / 0.5
  EXPECT_DOUBLE_EQ(p.leg_speed_mps(-0.2, 5), 5);    // shallow: 1 m/s vertical
}

TEST(Profile, EntryBlendTimeUsesItsShareOfTheAcceleration) {
  fms::profile::VehicleProfile p;
  p.max_accel_mps2 = 2.0;
  EXPECT_DOUBLE_EQ(p.entry_blend_s(4), 10);   // 4 * 4 / (0.8 * 2)
  EXPECT_DOUBLE_EQ(p.entry_blend_s(0.1), 1);  // never shorter than a second
}

TEST(Profile, MalformedFilesAreRejectedWithTheReason) {
  auto bad = [](const char* text, const char* want) {
    const auto r = parse_profile(text, "p.json");
    ASSERT_FALSE(r) << text;
    EXPECT_NE(r.error().text().find(want), std::string::npos) << r.error().text();
  };
  bad("{", "p.json:1:");
  bad("[]", "must be a JSON object");
  bad(R"({"max_sped_mps": 3})", "unknown key 'max_sped_mps'");
  bad(R"({"max_speed_mps": "fast"})", "must be a number");
  bad(R"({"max_speed_mps": -1})", "out of range");
  bad(R"({"floor_m": 50, "ceiling_m": 10})", "floor_m must be below ceiling_m");
  bad(R"({"geofence": {"x_min_m": 5, "x_max_m": 1}})", "geofence box is empty");
  bad(R"({"geofence": {"z": 5}})", "unknown key 'geofence.z'");
  bad(R"({"cruise_speed_mps": 9, "max_speed_mps": 8})", "cruise_speed_mps exceeds max_speed_mps");
}

// The verdict's cross-track tolerance: 5 m by default, pass_radius_m + 2 m when a file sets
// the pass radius alone (a wider planned turn strays farther from the polyline), as given
// otherwise, even below the pass radius (a stop-over mission flies no turns); a positive
// number of metres.
TEST(Profile, CrossTrackToleranceDefaultsToThePassRadiusPlusTwoMetres) {
  EXPECT_DOUBLE_EQ(fms::profile::VehicleProfile{}.cross_track_tolerance_m, 5.0);
  EXPECT_DOUBLE_EQ(
      fms::profile::VehicleProfile{}.pass_radius_m + fms::profile::kCrossTrackAllowanceM, 5.0);
  auto r = parse_profile("{}", "p.json");
  ASSERT_TRUE(r) << r.error().text();
  EXPECT_DOUBLE_EQ(r->cross_track_tolerance_m, 5.0);
  r = parse_profile(R"({"pass_radius_m": 8})", "p.json");
  ASSERT_TRUE(r) << r.error().text();
  EXPECT_DOUBLE_EQ(r->cross_track_tolerance_m, 10.0);
  r = parse_profile(R"({"pass_radius_m": 8, "cross_track_tolerance_m": 0.25})", "p.json");
  ASSERT_TRUE(r) << r.error().text();
  EXPECT_DOUBLE_EQ(r->cross_track_tolerance_m, 0.25);
  EXPECT_DOUBLE_EQ(r->pass_radius_m, 8.0);
  for (const char* bad :
       {R"({"cross_track_tolerance_m": 0})", R"({"cross_track_tolerance_m": -1})",
        R"({"cross_track_tolerance_m": "wide"})", R"({"cross_track_tolerance_m": 5000})"}) {
    const auto b = parse_profile(bad, "p.json");
    ASSERT_FALSE(b) << bad;
    EXPECT_NE(b.error().text().find("cross_track_tolerance_m"), std::string::npos)
        << b.error().text();
  }
}

TEST(Profile, MissingFileIsAnIoError) {
  const auto r = fms::profile::load_profile("/nonexistent/profile.json");
  ASSERT_FALSE(r);
  EXPECT_TRUE(r.error().io());
  EXPECT_EQ(r.error().text(), "cannot read /nonexistent/profile.json: No such file or directory");
}

TEST(Profile, ADirectoryIsAnIoErrorThatSaysWhy) {
  // Before io::read_file the loader gave no reason ("DIR: cannot open vehicle profile").
  const std::string dir = ::testing::TempDir();
  const auto r = fms::profile::load_profile(dir);
  ASSERT_FALSE(r);
  EXPECT_TRUE(r.error().io());
  EXPECT_EQ(r.error().text(), "cannot read " + dir + ": Is a directory");
}

TEST(Profile, DocumentedExampleIsExactlyTheDefaults) {
  const std::string path = std::string(FMS_SOURCE_DIR) + "/docs/vehicle-profile.json";
  const auto r = fms::profile::load_profile(path);
  ASSERT_TRUE(r) << r.error().text();
  const fms::profile::VehicleProfile d;
  const fms::profile::VehicleProfile& p = *r;
  // Every field, so that a default changed on one side only is caught.
  EXPECT_EQ(p.name, d.name);
  EXPECT_DOUBLE_EQ(p.cruise_speed_mps, d.cruise_speed_mps);
  EXPECT_DOUBLE_EQ(p.max_speed_mps, d.max_speed_mps);
  EXPECT_DOUBLE_EQ(p.max_climb_rate_mps, d.max_climb_rate_mps);
  EXPECT_DOUBLE_EQ(p.max_descent_rate_mps, d.max_descent_rate_mps);
  EXPECT_DOUBLE_EQ(p.max_accel_mps2, d.max_accel_mps2);
  EXPECT_DOUBLE_EQ(p.max_bank_deg, d.max_bank_deg);
  EXPECT_DOUBLE_EQ(p.max_yaw_rate_deg_s, d.max_yaw_rate_deg_s);
  EXPECT_DOUBLE_EQ(p.floor_m, d.floor_m);
  EXPECT_DOUBLE_EQ(p.ceiling_m, d.ceiling_m);
  EXPECT_DOUBLE_EQ(p.acceptance_radius_m, d.acceptance_radius_m);
  EXPECT_DOUBLE_EQ(p.stop_speed_mps, d.stop_speed_mps);
  EXPECT_DOUBLE_EQ(p.pass_radius_m, d.pass_radius_m);
  EXPECT_DOUBLE_EQ(p.cross_track_tolerance_m, d.cross_track_tolerance_m);
  EXPECT_DOUBLE_EQ(p.default_turn_radius_m, d.default_turn_radius_m);
  EXPECT_DOUBLE_EQ(p.geofence.x_min_m, d.geofence.x_min_m);
  EXPECT_DOUBLE_EQ(p.geofence.x_max_m, d.geofence.x_max_m);
  EXPECT_DOUBLE_EQ(p.geofence.y_min_m, d.geofence.y_min_m);
  EXPECT_DOUBLE_EQ(p.geofence.y_max_m, d.geofence.y_max_m);
  EXPECT_DOUBLE_EQ(p.home.lat_deg, d.home.lat_deg);
  EXPECT_DOUBLE_EQ(p.home.lon_deg, d.home.lon_deg);
  EXPECT_DOUBLE_EQ(p.home.alt_m, d.home.alt_m);
  EXPECT_DOUBLE_EQ(p.max_wind_mps, d.max_wind_mps);
}

// The documented example spells out every field: each key it lists is one the loader accepts,
// and there are as many as VehicleProfile has fields (16, the fence's 4 sides and the home's 3
// coordinates).
TEST(Profile, DocumentedExampleListsEveryKey) {
  const auto text = [] {
    std::ifstream in(std::string(FMS_SOURCE_DIR) + "/docs/vehicle-profile.json");
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }();
  const auto j = nlohmann::json::parse(text);
  ASSERT_TRUE(j.is_object());
  std::size_t keys = 0;
  for (auto it = j.begin(); it != j.end(); ++it) {
    nlohmann::json one = nlohmann::json::object();
    one[it.key()] = it.value();
    const auto r = parse_profile(one.dump(), "one.json");
    EXPECT_TRUE(r) << it.key() << ": " << r.error().text();
    keys += it->is_object() ? it->size() : 1;
  }
  EXPECT_EQ(keys, 23u) << "a profile field was added or removed: update "
                          "docs/vehicle-profile.json and DocumentedExampleIsExactlyTheDefaults";
}

TEST(Profile, HomePositionIsReadAndChecked) {
  const auto r =
      parse_profile(R"({"home": {"lat_deg": -33.5, "lon_deg": 151.25, "alt_m": 20}})", "p.json");
  ASSERT_TRUE(r) << r.error().text();
  EXPECT_DOUBLE_EQ(r->home.lat_deg, -33.5);
  EXPECT_DOUBLE_EQ(r->home.lon_deg, 151.25);
  EXPECT_DOUBLE_EQ(r->home.alt_m, 20);
  auto bad = [](const char* text, const char* want) {
    const auto b = parse_profile(text, "p.json");
    ASSERT_FALSE(b) << text;
    EXPECT_NE(b.error().text().find(want), std::string::npos) << b.error().text();
  };
  bad(R"({"home": [1, 2, 3]})", "'home' must be an object");
  bad(R"({"home": {"lat_deg": 91}})", "'home.lat_deg' must be a number in [-90, 90]");
  bad(R"({"home": {"lon_deg": "east"}})", "'home.lon_deg' must be a number");
  bad(R"({"home": {"alt": 3}})", "unknown key 'home.alt'");
}
