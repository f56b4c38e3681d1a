#include "profile/vehicle_profile.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <utility>

#include <nlohmann/json.hpp>

#include "io/read_file.h"

namespace fms::profile {

double VehicleProfile::max_bank_rad() const {
  return max_bank_deg * std::numbers::pi / 180.0;
}

double VehicleProfile::min_turn_radius_m(double speed_mps) const {
  return speed_mps * speed_mps / (kGravityMps2 * std::tan(max_bank_rad()));
}

double VehicleProfile::default_radius_m(double speed_mps) const {
  return std::max(default_turn_radius_m, 1.25 * min_turn_radius_m(speed_mps));
}

double VehicleProfile::leg_speed_mps(double dir_z, double speed_mps) const {
  // NED: a negative z component climbs.
  const double rate = dir_z < 0 ? max_climb_rate_mps : max_descent_rate_mps;
  return std::abs(dir_z) * speed_mps > rate ? rate / std::abs(dir_z) : speed_mps;
}

double VehicleProfile::entry_blend_s(double e0_mps) const {
  return std::max(1.0, 4 * e0_mps / (0.8 * max_accel_mps2));
}

namespace {

struct Field {
  const char* key;
  double VehicleProfile::*member;
  double min_exclusive;
  double max_inclusive;
};

const Field kFields[] = {
    {"cruise_speed_mps", &VehicleProfile::cruise_speed_mps, 0, 150},
    {"max_speed_mps", &VehicleProfile::max_speed_mps, 0, 150},
    {"max_climb_rate_mps", &VehicleProfile::max_climb_rate_mps, 0, 50},
    {"max_descent_rate_mps", &VehicleProfile::max_descent_rate_mps, 0, 50},
    {"max_accel_mps2", &VehicleProfile::max_accel_mps2, 0, 50},
    {"max_bank_deg", &VehicleProfile::max_bank_deg, 0, 80},
    {"max_yaw_rate_deg_s", &VehicleProfile::max_yaw_rate_deg_s, 0, 720},
    {"floor_m", &VehicleProfile::floor_m, -1, 1e4},
    {"ceiling_m", &VehicleProfile::ceiling_m, 0, 1e4},
    {"acceptance_radius_m", &VehicleProfile::acceptance_radius_m, 0, 1e3},
    {"stop_speed_mps", &VehicleProfile::stop_speed_mps, 0, 10},
    {"pass_radius_m", &VehicleProfile::pass_radius_m, 0, 1e3},
    {"cross_track_tolerance_m", &VehicleProfile::cross_track_tolerance_m, 0, 1e3},
    {"default_turn_radius_m", &VehicleProfile::default_turn_radius_m, 0, 1e5},
    {"max_wind_mps", &VehicleProfile::max_wind_mps, 0, 100},
};

struct FenceField {
  const char* key;
  double Geofence::*member;
};

const FenceField kFenceFields[] = {
    {"x_min_m", &Geofence::x_min_m},
    {"x_max_m", &Geofence::x_max_m},
    {"y_min_m", &Geofence::y_min_m},
    {"y_max_m", &Geofence::y_max_m},
};

struct HomeField {
  const char* key;
  double Home::*member;
  double min_inclusive;
  double max_inclusive;
};

const HomeField kHomeFields[] = {
    {"lat_deg", &Home::lat_deg, -90, 90},
    {"lon_deg", &Home::lon_deg, -180, 180},
    {"alt_m", &Home::alt_m, -500, 1e4},
};

}  // namespace

Result<VehicleProfile> parse_profile(const std::string& json_text, const std::string& file_label) {
  auto fail = [&](const std::string& why) { return fms::fail(why, Location(file_label)); };
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::parse_error& e) {
    // nlohmann reports a byte offset; give the line and column a person can find.
    const std::size_t at = std::min<std::size_t>(e.byte, json_text.size());
    const std::size_t line =
        1 +
        std::count(json_text.begin(), json_text.begin() + static_cast<long>(at ? at - 1 : 0), '\n');
    const std::size_t line_start = json_text.rfind('\n', at ? at - 1 : 0);
    const std::size_t col = at - (line_start == std::string::npos ? 0 : line_start + 1);
    return fms::fail("invalid JSON",
                     Location(file_label, static_cast<std::uint32_t>(line),
                              static_cast<std::uint32_t>(std::max<std::size_t>(col, 1))));
  }
  if (!j.is_object()) return fail("a vehicle profile must be a JSON object");
  VehicleProfile p;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& key = it.key();
    if (key == "name") {
      if (!it->is_string()) return fail("'name' must be a string");
      p.name = it->get<std::string>();
      continue;
    }
    if (key == "geofence") {
      if (!it->is_object())
        return fail("'geofence' must be an object with x_min_m, x_max_m, y_min_m, y_max_m");
      for (auto g = it->begin(); g != it->end(); ++g) {
        const auto f = std::find_if(std::begin(kFenceFields), std::end(kFenceFields),
                                    [&](const FenceField& ff) { return g.key() == ff.key; });
        if (f == std::end(kFenceFields)) return fail("unknown key 'geofence." + g.key() + "'");
        if (!g->is_number() || !std::isfinite(g->get<double>())) {
          return fail("'geofence." + g.key() + "' must be a number (m)");
        }
        p.geofence.*(f->member) = g->get<double>();
      }
      continue;
    }
    if (key == "home") {
      if (!it->is_object()) return fail("'home' must be an object with lat_deg, lon_deg, alt_m");
      for (auto h = it->begin(); h != it->end(); ++h) {
        const auto f = std::find_if(std::begin(kHomeFields), std::end(kHomeFields),
                                    [&](const HomeField& hf) { return h.key() == hf.key; });
        if (f == std::end(kHomeFields)) return fail("unknown key 'home." + h.key() + "'");
        const double v = h->is_number() ? h->get<double>() : std::nan("");
        if (!std::isfinite(v) || v < f->min_inclusive || v > f->max_inclusive) {
          std::ostringstream os;
          os << "'home." << h.key() << "' must be a number in [" << f->min_inclusive << ", "
             << f->max_inclusive << "]";
          return fail(os.str());
        }
        p.home.*(f->member) = v;
      }
      continue;
    }
    const auto f = std::find_if(std::begin(kFields), std::end(kFields),
                                [&](const Field& ff) { return key == ff.key; });
    if (f == std::end(kFields)) return fail("unknown key '" + key + "'");
    if (!it->is_number()) return fail("'" + key + "' must be a number");
    const double v = it->get<double>();
    if (!std::isfinite(v) || v <= f->min_exclusive || v > f->max_inclusive) {
      std::ostringstream os;
      os << "'" << key << "' = " << v << " is out of range (" << f->min_exclusive << ", "
         << f->max_inclusive << "]";
      return fail(os.str());
    }
    p.*(f->member) = v;
  }
  if (!j.contains("cross_track_tolerance_m"))
    p.cross_track_tolerance_m = p.pass_radius_m + kCrossTrackAllowanceM;
  if (p.cruise_speed_mps > p.max_speed_mps) return fail("cruise_speed_mps exceeds max_speed_mps");
  if (p.floor_m >= p.ceiling_m) return fail("floor_m must be below ceiling_m");
  if (p.geofence.x_min_m >= p.geofence.x_max_m || p.geofence.y_min_m >= p.geofence.y_max_m) {
    return fail("the geofence box is empty (each min must be below its max)");
  }
  return p;
}

Result<VehicleProfile> load_profile(const std::string& path) {
  const Result<std::string> file = io::read_file(path);
  if (!file) return fail(file.error());  // "cannot read PATH: No such file or directory", ...
  return parse_profile(*file, path);
}

}  // namespace fms::profile
