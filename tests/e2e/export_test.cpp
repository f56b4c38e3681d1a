// `fms fly --svg --geojson --kml` end to end: a QGroundControl plan with its own home (Delft,
// not the profile's Zurich) flown with the NMPC; the exports put the track and the plan's
// items at the plan's latitudes and longitudes, lon before lat, and the picture labels the
// waypoints with the plan's item numbers.
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/tool_run.h"

namespace {

namespace fs = std::filesystem;

const std::string kFms = std::string(FMS_BINARY_DIR) + "/runtime/fms/fms";

using fms::testing::slurp;
using fms::testing::ToolRun;

std::string temp_path(const std::string& name) {
  return fms::testing::temp_path("fms_export", name);
}

ToolRun fms(const std::string& args) {
  return fms::testing::run_tool(kFms + " " + args, "fms_export");
}

// Take off at home, 20 m north, 20 m east, land: items 1..4.
const char* const kPlan = R"({
  "fileType": "Plan", "groundStation": "QGroundControl", "version": 1,
  "mission": {
    "version": 2, "firmwareType": 3, "vehicleType": 2, "cruiseSpeed": 5, "hoverSpeed": 3,
    "plannedHomePosition": [52.0, 4.37, 0],
    "items": [
      {"type": "SimpleItem", "autoContinue": true, "command": 22, "frame": 3,
       "params": [0, 0, 0, null, 52.0, 4.37, 10], "doJumpId": 1},
      {"type": "SimpleItem", "autoContinue": true, "command": 16, "frame": 3,
       "params": [0, 0, 0, null, 52.00018, 4.37, 10], "doJumpId": 2},
      {"type": "SimpleItem", "autoContinue": true, "command": 16, "frame": 3,
       "params": [0, 0, 0, null, 52.00018, 4.3703, 10], "doJumpId": 3},
      {"type": "SimpleItem", "autoContinue": true, "command": 21, "frame": 3,
       "params": [0, 0, 0, null, 52.00018, 4.3703, 0], "doJumpId": 4}
    ]
  }
})";

TEST(FlyExports, APlanFlownLandsInItsOwnPlaceInTheGeoJsonKmlAndPicture) {
  const std::string plan = temp_path("delft.plan");
  std::ofstream(plan) << kPlan;
  const std::string svg = temp_path("flight.svg"), geojson = temp_path("flight.geojson"),
                    kml = temp_path("flight.kml");
  const ToolRun r =
      fms("fly " + plan + " --quiet --svg " + svg + " --geojson " + geojson + " --kml " + kml);
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("wrote " + geojson), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wrote " + kml), std::string::npos) << r.out;

  const nlohmann::json j = nlohmann::json::parse(slurp(geojson));
  EXPECT_EQ(j["type"], "FeatureCollection");
  const nlohmann::json& features = j["features"];
  ASSERT_GE(features.size(), 6u);  // the track, four goals, the end
  const nlohmann::json& track = features[0];
  EXPECT_EQ(track["geometry"]["type"], "LineString");
  const nlohmann::json& points = track["geometry"]["coordinates"];
  ASSERT_GT(points.size(), 100u);
  // It starts on the ground at the plan's home: [lon, lat, alt].
  EXPECT_NEAR(points[0][0].get<double>(), 4.37, 2e-6);
  EXPECT_NEAR(points[0][1].get<double>(), 52.0, 2e-6);
  EXPECT_NEAR(points[0][2].get<double>(), 0.0, 0.5);
  for (const nlohmann::json& p : points) {
    ASSERT_EQ(p.size(), 3u);
    EXPECT_NEAR(p[0].get<double>(), 4.37015, 0.0003) << p;    // 20 m east at most
    EXPECT_NEAR(p[1].get<double>(), 52.00009, 0.00012) << p;  // 20 m north at most
  }
  // The goals carry the plan's items; item 3 is flown to within a metre (1e-5 degrees).
  int items = 0;
  bool landed = false;
  for (const nlohmann::json& f : features) {
    const nlohmann::json& p = f["properties"];
    if (p["kind"] == "waypoint") {
      ++items;
      EXPECT_TRUE(p.contains("item")) << p;
      if (p["name"] == "item 3 FlyTo") {
        EXPECT_NEAR(f["geometry"]["coordinates"][0].get<double>(), 4.3703, 1e-6);
        EXPECT_NEAR(f["geometry"]["coordinates"][1].get<double>(), 52.00018, 1e-6);
        EXPECT_NEAR(f["geometry"]["coordinates"][2].get<double>(), 10.0, 1e-6);
      }
    }
    landed = landed || p["kind"] == "landed";
  }
  EXPECT_EQ(items, 4);
  EXPECT_TRUE(landed);

  const std::string k = slurp(kml);
  EXPECT_NE(k.find("<kml xmlns=\"http://www.opengis.net/kml/2.2\">"), std::string::npos);
  EXPECT_NE(k.find("<LineString><altitudeMode>absolute</altitudeMode>"), std::string::npos);
  EXPECT_NE(k.find("<name>item 3 FlyTo</name>"), std::string::npos);

  const std::string picture = slurp(svg);
  EXPECT_NE(picture.find(">item 2 FlyTo</text>"), std::string::npos);
  EXPECT_NE(picture.find("id=\"geofence\""), std::string::npos);
  for (const std::string& f : {plan, svg, geojson, kml}) fs::remove(f);
}

TEST(FlyExports, AMissingValueIsAUsageErrorAndTheHelpNamesTheOptions) {
  const ToolRun bare = fms("fly " + std::string(FMS_SOURCE_DIR) + "/missions/demo.vcl --geojson");
  EXPECT_EQ(bare.status, 2);
  EXPECT_NE(bare.err.find("--geojson needs a value"), std::string::npos) << bare.err;
  const std::string help = fms("fly --help").out;
  EXPECT_NE(help.find("--geojson OUT"), std::string::npos);
  EXPECT_NE(help.find("--kml OUT"), std::string::npos);
}

}  // namespace
