// The .plan files we write, checked against a schema written from QGroundControl's file-format
// documentation (docs/en/qgc-dev-guide/file_formats/plan.md) and the stricter rules MAVSDK's
// importer (mission_raw/mission_import.cpp) applies: exact version numbers, geoFence and
// rallyPoints present, every SimpleItem with command, autoContinue, frame and 7 params.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "compiler/compiler.h"
#include "compiler/exchange/exchange.h"

namespace {

using nlohmann::json;

bool integer(const json& j) {
  return j.is_number_integer() ||
         (j.is_number_float() && std::floor(j.get<double>()) == j.get<double>());
}

bool lat_lon(const json& lat, const json& lon) {
  return lat.is_number() && lon.is_number() && std::fabs(lat.get<double>()) <= 90 &&
         std::fabs(lon.get<double>()) <= 180;
}

// Every way the plan breaks the schema; empty when it conforms.
std::vector<std::string> schema_violations(const json& plan) {
  std::vector<std::string> v;
  auto need = [&](bool ok, const std::string& what) {
    if (!ok) v.push_back(what);
    return ok;
  };
  if (!need(plan.is_object(), "the plan is an object")) return v;
  for (const char* key :
       {"fileType", "version", "groundStation", "mission", "geoFence", "rallyPoints"})
    need(plan.contains(key),
         std::string("has '") + key + "'");  // MAVSDK needs geoFence, rallyPoints
  if (!v.empty()) return v;
  need(plan["fileType"] == "Plan", "fileType is \"Plan\"");
  need(integer(plan["version"]) && plan["version"] == 1, "version is 1");
  need(plan["groundStation"].is_string(), "groundStation is a string");

  const json& m = plan["mission"];
  if (!need(m.is_object(), "mission is an object")) return v;
  for (const char* key : {"version", "firmwareType", "vehicleType", "cruiseSpeed", "hoverSpeed",
                          "items", "plannedHomePosition", "globalPlanAltitudeMode"})
    need(m.contains(key), std::string("mission has '") + key + "'");
  if (!v.empty()) return v;
  need(integer(m["version"]) && m["version"] == 2, "mission.version is 2");
  need(integer(m["firmwareType"]), "firmwareType is a MAV_AUTOPILOT");
  need(integer(m["vehicleType"]), "vehicleType is a MAV_TYPE");
  need(m["cruiseSpeed"].is_number() && m["cruiseSpeed"].get<double>() > 0, "cruiseSpeed > 0");
  need(m["hoverSpeed"].is_number() && m["hoverSpeed"].get<double>() > 0, "hoverSpeed > 0");
  need(integer(m["globalPlanAltitudeMode"]), "globalPlanAltitudeMode is an integer");
  const json& home = m["plannedHomePosition"];
  need(home.is_array() && home.size() == 3 && lat_lon(home[0], home[1]) && home[2].is_number(),
       "plannedHomePosition is [lat, lon, alt]");
  const json& items = m["items"];
  if (!need(items.is_array() && !items.empty(), "items is a non-empty array")) return v;
  std::vector<int> ids;
  for (std::size_t i = 0; i < items.size(); ++i) {
    const json& it = items[i];
    const std::string at = "items[" + std::to_string(i) + "] ";
    if (!need(it.is_object(), at + "is an object")) continue;
    need(it.value("type", "") == "SimpleItem", at + "type is SimpleItem");
    need(it.contains("command") && integer(it["command"]) && it["command"].get<double>() >= 0 &&
             it["command"].get<double>() <= 65535,
         at + "command is a MAV_CMD");
    need(it.contains("autoContinue") && it["autoContinue"].is_boolean(),
         at + "autoContinue is a bool");
    need(it.contains("frame") && integer(it["frame"]), at + "frame is a MAV_FRAME");
    // QGroundControl numbers doJumpId from 1.
    need(it.contains("doJumpId") && integer(it["doJumpId"]) && it["doJumpId"] == i + 1,
         at + "doJumpId is its number");
    if (!need(it.contains("params") && it["params"].is_array() && it["params"].size() == 7,
              at + "params holds 7 values"))
      continue;
    for (const json& p : it["params"])
      need(p.is_number() || p.is_null(), at + "params are numbers or null");
    if (it["frame"] == 3)
      need(lat_lon(it["params"][4], it["params"][5]) && it["params"][6].is_number(),
           at + "a frame-3 item has latitude, longitude and altitude");
    if (it["command"] == 177) {
      const json& target = it["params"][0];
      need(integer(target) && target.get<double>() >= 1 &&
               target.get<double>() <= static_cast<double>(i),
           at + "DO_JUMP jumps back to an earlier item");
      need(integer(it["params"][1]) && it["params"][1].get<double>() >= 0,
           at + "DO_JUMP repeats a whole number of times");
    }
  }

  const json& fence = plan["geoFence"];
  if (need(fence.is_object(), "geoFence is an object")) {
    need(fence.contains("version") && fence["version"] == 2, "geoFence.version is 2");
    need(fence.contains("circles") && fence["circles"].is_array(), "geoFence.circles is an array");
    if (need(fence.contains("polygons") && fence["polygons"].is_array(),
             "geoFence.polygons is an array")) {
      for (const json& poly : fence["polygons"]) {
        need(poly.contains("version") && poly["version"] == 1, "a fence polygon has version 1");
        need(poly.contains("inclusion") && poly["inclusion"].is_boolean(),
             "a fence polygon says inclusion");
        if (!need(poly.contains("polygon") && poly["polygon"].is_array() &&
                      poly["polygon"].size() >= 3,
                  "a fence polygon has 3 or more vertices"))
          continue;
        double area2 = 0;  // shoelace in (lon east, lat north): negative is clockwise
        const json& pts = poly["polygon"];
        for (std::size_t k = 0; k < pts.size(); ++k) {
          const json& a = pts[k];
          const json& b = pts[(k + 1) % pts.size()];
          if (!need(a.is_array() && a.size() == 2 && lat_lon(a[0], a[1]), "a vertex is [lat, lon]"))
            break;
          area2 +=
              a[1].get<double>() * b[0].get<double>() - b[1].get<double>() * a[0].get<double>();
        }
        need(area2 < 0, "the fence polygon winds clockwise");
      }
    }
  }
  const json& rally = plan["rallyPoints"];
  if (need(rally.is_object(), "rallyPoints is an object")) {
    need(rally.contains("version") && rally["version"] == 2, "rallyPoints.version is 2");
    need(rally.contains("points") && rally["points"].is_array(), "rallyPoints.points is an array");
  }
  return v;
}

std::string read(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(PlanSchema, EveryExportedMissionConforms) {
  int checked = 0;
  for (const auto& e :
       std::filesystem::directory_iterator(std::filesystem::path(FMS_SOURCE_DIR) / "missions")) {
    if (e.path().extension() != ".vcl") continue;
    SCOPED_TRACE(e.path().filename().string());
    const auto c = fms::compiler::compile(read(e.path()), {});
    ASSERT_TRUE(c.ok);
    const auto out = fms::exchange::export_mission(c.program, fms::exchange::Format::kPlan, {});
    ASSERT_TRUE(out) << out.error().text();
    const json plan = json::parse(out->text);
    for (const std::string& why : schema_violations(plan)) ADD_FAILURE() << why;
    // The profile's geofence box is the one inclusion polygon.
    EXPECT_EQ(plan["geoFence"]["polygons"].size(), 1u);
    EXPECT_EQ(plan["mission"]["vehicleType"], 4);
    ++checked;
  }
  EXPECT_GE(checked, 5);
}

TEST(PlanSchema, TheCheckRejectsWhatStrictReadersReject) {
  const auto c = fms::compiler::compile("TakeoffTo (0,0,-10) abs\nLand\n", {});
  ASSERT_TRUE(c.ok);
  const json good =
      json::parse(fms::exchange::export_mission(c.program, fms::exchange::Format::kPlan, {})->text);
  ASSERT_TRUE(schema_violations(good).empty());
  auto broken = [&](auto mutate) {
    json p = good;
    mutate(p);
    return !schema_violations(p).empty();
  };
  EXPECT_TRUE(broken([](json& p) { p.erase("rallyPoints"); }));
  EXPECT_TRUE(broken([](json& p) { p.erase("geoFence"); }));
  EXPECT_TRUE(broken([](json& p) { p["version"] = 2; }));
  EXPECT_TRUE(broken([](json& p) { p["mission"]["version"] = 1; }));
  EXPECT_TRUE(broken([](json& p) { p["mission"]["items"][0].erase("autoContinue"); }));
  EXPECT_TRUE(broken([](json& p) { p["mission"]["items"][0]["params"].erase(6); }));
  EXPECT_TRUE(broken([](json& p) { p["mission"]["items"][0]["params"][0] = "x"; }));
  EXPECT_TRUE(broken([](json& p) { p["mission"]["items"][1]["doJumpId"] = 7; }));
  EXPECT_TRUE(broken([](json& p) {
    auto& poly = p["geoFence"]["polygons"][0]["polygon"];
    std::reverse(poly.begin(), poly.end());  // counter-clockwise
  }));
  EXPECT_TRUE(broken([](json& p) { p["geoFence"]["version"] = 1; }));
}

}  // namespace
