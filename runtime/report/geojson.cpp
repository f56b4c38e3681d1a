// --geojson and --kml: the flown tracks, mode goals, failsafe and end points in latitude and
// longitude, for GIS tools (QGIS, geojson.io, Google Earth). Both are built from one list of
// features, so the two files always say the same.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "io/write_file.h"
#include "report/geodetic.h"
#include "report/report.h"
#include "report/svg_draw.h"

namespace fms::report {

namespace {

struct GeoFeature {
  std::size_t vehicle = 0;
  std::string name;
  std::vector<GeoPoint> points;  // a track, or the one point of a Point
  bool line = false;
  nlohmann::json properties;
};

// The nearest double to v rounded to 1 / per_unit, so that it prints as the short decimal.
double round_to(double v, double per_unit) {
  return std::round(v * per_unit) / per_unit + 0.0;
}

const nlohmann::json& vehicle_summary(const nlohmann::json& summary, std::size_t i) {
  static const nlohmann::json kNone = nlohmann::json::object();
  if (!summary.is_object() || !summary.contains("vehicles")) return kNone;
  const nlohmann::json& v = summary["vehicles"];
  return v.is_array() && i < v.size() ? v[i] : kNone;
}

std::vector<GeoFeature> geo_features(const FlightRecorder& recorder, const nlohmann::json& summary,
                                     const FlightContext& context) {
  std::vector<GeoFeature> out;
  const std::vector<VehicleRecord>& vehicles = recorder.vehicles();
  for (std::size_t i = 0; i < vehicles.size(); ++i) {
    const VehicleRecord& v = vehicles[i];
    const MissionSource source = context.mission(i);
    const GeoFrame frame(source.origin);
    const nlohmann::json& vs = vehicle_summary(summary, i);
    const std::string mission = source.file.empty() ? v.name : source.file;
    const std::string colour = vehicle_colour(i);
    const auto base = [&](const std::string& kind, const std::string& name) {
      return nlohmann::json{{"name", name}, {"kind", kind}, {"vehicle", i}, {"mission", mission}};
    };
    const auto line_properties = [&](nlohmann::json& p, std::uint32_t line,
                                     const std::string& src) {
      p["line"] = line;
      if (!src.empty() && src != source.file) p["source"] = src;  // a fragment, the failsafe
      // An imported mission's line table holds its items.
      if (source.imported && (src.empty() || src == source.file)) p["item"] = line;
    };
    if (!v.track.empty()) {
      // At most kGeoTrackHz points a second, and always the last one.
      GeoFeature track;
      track.vehicle = i;
      track.line = true;
      track.name = mission;
      nlohmann::json times = nlohmann::json::array();
      double last_t = -1e300;
      for (std::size_t k = 0; k < v.track.size(); ++k) {
        const TrackPoint& p = v.track[k];
        const bool final = k + 1 == v.track.size();
        if (!final && p.t - last_t < 1.0 / kGeoTrackHz - 1e-9) continue;
        last_t = p.t;
        track.points.push_back(frame.to_geodetic(p.flown));
        times.push_back(round_to(p.t, 1e3));
      }
      track.properties = base("track", mission);
      track.properties["completed"] = vs.value("completed", false);
      track.properties["failsafe"] =
          v.failsafe.empty() ? nlohmann::json(nullptr) : nlohmann::json(v.failsafe);
      track.properties["t_start_s"] = round_to(v.track.front().t, 1e3);
      track.properties["t_end_s"] = round_to(v.track.back().t, 1e3);
      track.properties["times_s"] = std::move(times);
      track.properties["stroke"] = colour;
      track.properties["stroke-width"] = 3;
      out.push_back(std::move(track));
    }
    for (const ModeRecord& m : v.modes) {
      GeoFeature f;
      f.vehicle = i;
      f.name = source.line_label(m.line, m.source) + " " + m.command;
      f.points.push_back(frame.to_geodetic(m.goal));
      f.properties = base("waypoint", f.name);
      line_properties(f.properties, m.line, m.source);
      f.properties["command"] = m.command;
      f.properties["status"] = m.status;
      f.properties["time_s"] = round_to(m.t_start, 1e3);
      f.properties["t_end_s"] =
          m.t_end < 0 ? nlohmann::json(nullptr) : nlohmann::json(round_to(m.t_end, 1e3));
      f.properties["marker-color"] = m.status == "done" ? colour : std::string(kFailColour);
      f.properties["marker-size"] = "small";
      out.push_back(std::move(f));
    }
    if (v.failsafe_t_s >= 0) {
      GeoFeature f;
      f.vehicle = i;
      f.name = "failsafe: " + v.failsafe;
      f.points.push_back(frame.to_geodetic(v.failsafe_at));
      f.properties = base("failsafe", f.name);
      f.properties["reason"] = v.failsafe;
      f.properties["time_s"] = round_to(v.failsafe_t_s, 1e3);
      line_properties(f.properties, v.failsafe_line, {});
      f.properties["marker-color"] = kFailColour;
      out.push_back(std::move(f));
    }
    if (!v.track.empty()) {
      const bool landed = vs.contains("final") && vs["final"].value("landed", false);
      GeoFeature f;
      f.vehicle = i;
      f.name = landed ? "landed" : "end";
      f.points.push_back(frame.to_geodetic(v.track.back().flown));
      f.properties = base(f.name, f.name);
      f.properties["time_s"] = round_to(v.track.back().t, 1e3);
      f.properties["marker-color"] = colour;
      out.push_back(std::move(f));
    }
  }
  return out;
}

nlohmann::json position(const GeoPoint& p) {
  // 1e-7 degrees is about a centimetre.
  return {round_to(p.lon_deg, 1e7), round_to(p.lat_deg, 1e7), round_to(p.alt_m, 1e2)};
}

// KML colours are aabbggrr.
std::string kml_colour(const std::string& rgb) {
  if (rgb.size() != 7) return "ff000000";
  return "ff" + rgb.substr(5, 2) + rgb.substr(3, 2) + rgb.substr(1, 2);
}

std::string kml_position(const GeoPoint& p) {
  char b[96];
  std::snprintf(b, sizeof b, "%.7f,%.7f,%.2f", p.lon_deg, p.lat_deg, p.alt_m);
  return b;
}

}  // namespace

nlohmann::json flight_geojson(const FlightRecorder& recorder, const nlohmann::json& summary,
                              const FlightContext& context) {
  nlohmann::json features = nlohmann::json::array();
  for (GeoFeature& f : geo_features(recorder, summary, context)) {
    nlohmann::json geometry;
    if (f.line) {
      nlohmann::json coordinates = nlohmann::json::array();
      for (const GeoPoint& p : f.points) coordinates.push_back(position(p));
      geometry = {{"type", "LineString"}, {"coordinates", std::move(coordinates)}};
    } else {
      geometry = {{"type", "Point"}, {"coordinates", position(f.points.front())}};
    }
    features.push_back({{"type", "Feature"},
                        {"geometry", std::move(geometry)},
                        {"properties", std::move(f.properties)}});
  }
  return {{"type", "FeatureCollection"}, {"features", std::move(features)}};
}

std::string flight_kml(const FlightRecorder& recorder, const nlohmann::json& summary,
                       const FlightContext& context) {
  const std::vector<GeoFeature> features = geo_features(recorder, summary, context);
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n<Document>\n<name>fms fly</name>\n"
    << "<Style id=\"fail\"><IconStyle><color>" << kml_colour(kFailColour)
    << "</color></IconStyle></Style>\n";
  for (std::size_t i = 0; i < recorder.vehicles().size(); ++i) {
    const std::string c = kml_colour(vehicle_colour(i));
    o << "<Style id=\"vehicle" << i << "\"><LineStyle><color>" << c
      << "</color><width>3</width></LineStyle><IconStyle><color>" << c
      << "</color><scale>0.8</scale></IconStyle></Style>\n";
  }
  std::size_t open = static_cast<std::size_t>(-1);
  for (const GeoFeature& f : features) {
    if (f.vehicle != open) {
      if (open != static_cast<std::size_t>(-1)) o << "</Folder>\n";
      open = f.vehicle;
      o << "<Folder><name>" << xml_escape(f.properties.value("mission", std::string()))
        << "</name>\n";
    }
    const std::string kind = f.properties.value("kind", std::string());
    const bool fail = kind == "failsafe" || f.properties.value("status", "done") != "done";
    o << "<Placemark><name>" << xml_escape(f.name) << "</name>";
    // The properties, one per line, as the description a viewer shows.
    std::string description;
    for (const auto& [key, value] : f.properties.items()) {
      if (key == "times_s" || key == "stroke" || key == "stroke-width" ||
          key.rfind("marker-", 0) == 0)
        continue;
      description +=
          key + ": " + (value.is_string() ? value.get<std::string>() : value.dump()) + "\n";
    }
    o << "<description>" << xml_escape(description) << "</description>";
    o << "<styleUrl>#"
      << (fail && !f.line ? std::string("fail") : "vehicle" + std::to_string(f.vehicle))
      << "</styleUrl>";
    if (f.line) {
      o << "<LineString><altitudeMode>absolute</altitudeMode><coordinates>\n";
      for (const GeoPoint& p : f.points) o << kml_position(p) << '\n';
      o << "</coordinates></LineString>";
    } else {
      o << "<Point><altitudeMode>absolute</altitudeMode><coordinates>"
        << kml_position(f.points.front()) << "</coordinates></Point>";
    }
    o << "</Placemark>\n";
  }
  if (open != static_cast<std::size_t>(-1)) o << "</Folder>\n";
  o << "</Document>\n</kml>\n";
  return o.str();
}

Result<> write_geojson(const std::string& path, const FlightRecorder& recorder,
                       const nlohmann::json& summary, const FlightContext& context) {
  const nlohmann::json j = flight_geojson(recorder, summary, context);
  // One feature per line: readable, and far smaller than one number per line.
  std::string text = "{\"type\": \"FeatureCollection\", \"features\": [\n";
  const nlohmann::json& features = j["features"];
  for (std::size_t k = 0; k < features.size(); ++k) {
    text += features[k].dump();
    text += k + 1 < features.size() ? ",\n" : "\n";
  }
  text += "]}\n";
  return io::write_file(path, text);
}

Result<> write_kml(const std::string& path, const FlightRecorder& recorder,
                   const nlohmann::json& summary, const FlightContext& context) {
  return io::write_file(path, flight_kml(recorder, summary, context));
}

}  // namespace fms::report
