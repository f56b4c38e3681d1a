// Export: verified bytecode -> MAVLink mission items -> .plan / QGC WPL text.
//
// The program is flown on paper as the compiler flies it (compiler/compiler.cpp): rel targets
// are resolved from where the vehicle is when the command starts, BankToTurn arcs start tangent
// to the course (the heading when still), MoveTo's kept heading is written out. Each command
// becomes the items of docs/mission-exchange.md; every position is written in frame 3
// (relative altitude) around the profile's home. A repeat whose laps give the same items
// becomes its body and a DO_JUMP; a repeat that holds repeats, or whose laps differ (rel
// offsets that drift), is written out lap by lap, because autopilots count a DO_JUMP's repeats
// once per mission, not once per pass of an enclosing loop.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <sstream>

#include <nlohmann/json.hpp>

#include "compiler/exchange/exchange.h"
#include "compiler/exchange/geodetic.h"
#include "compiler/exchange/items.h"

namespace fms::exchange {
namespace detail {

const char* command_name(int command) {
  switch (command) {
    case kNavWaypoint:
      return "NAV_WAYPOINT";
    case kNavLoiterUnlim:
      return "NAV_LOITER_UNLIM";
    case kNavLoiterTurns:
      return "NAV_LOITER_TURNS";
    case kNavLoiterTime:
      return "NAV_LOITER_TIME";
    case kNavReturnToLaunch:
      return "NAV_RETURN_TO_LAUNCH";
    case kNavLand:
      return "NAV_LAND";
    case kNavTakeoff:
      return "NAV_TAKEOFF";
    case kNavDelay:
      return "NAV_DELAY";
    case kDoJump:
      return "DO_JUMP";
    case kDoChangeSpeed:
      return "DO_CHANGE_SPEED";
    case 112:
      return "CONDITION_DELAY";
    case 115:
      return "CONDITION_YAW";
    case 183:
      return "DO_SET_SERVO";
    case 201:
      return "DO_SET_ROI";
    case 203:
      return "DO_DIGICAM_CONTROL";
    case 205:
      return "DO_MOUNT_CONTROL";
    case 206:
      return "DO_SET_CAM_TRIGG_DIST";
    case 530:
      return "SET_CAMERA_MODE";
    case 1000:
      return "DO_GIMBAL_MANAGER_PITCHYAW";
    case 2000:
      return "IMAGE_START_CAPTURE";
    case 2001:
      return "IMAGE_STOP_CAPTURE";
    case 2500:
      return "VIDEO_START_CAPTURE";
    case 2501:
      return "VIDEO_STOP_CAPTURE";
    default:
      return "";
  }
}

std::string shortest(double v) {
  if (std::isnan(v)) return "nan";
  if (v == 0) v = 0;  // no "-0"
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace detail

namespace {

using bytecode::Frame;
using bytecode::HeadingMode;
using bytecode::Instruction;
using bytecode::Opcode;
using bytecode::Transit;
using detail::Item;
using detail::kNaN;

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = 180.0 / kPi;
constexpr std::uint64_t kSimulationBudget = 20'000'000;

double wrap_angle(double a) {
  a = std::remainder(a, 2 * kPi);
  return a <= -kPi ? a + 2 * kPi : a;
}

// The vehicle on paper between two instructions, and the speed the items have set so far.
struct Paper {
  double x = 0, y = 0, z = 0;
  double heading = 0;
  double vx = 0, vy = 0;
  bool airborne = false;
  bool position_known = false;
  double speed = kNaN;  // NaN: no DO_CHANGE_SPEED in force that we know of

  bool same_place(const Paper& o) const {
    auto eq = [](double a, double b) { return std::fabs(a - b) <= 1e-9; };
    return eq(x, o.x) && eq(y, o.y) && eq(z, o.z) && eq(heading, o.heading) && eq(vx, o.vx) &&
           eq(vy, o.vy) && airborne == o.airborne && position_known == o.position_known;
  }
};

struct OutItem {
  Item item;
  std::size_t jump_back = 0;  // DO_JUMP: how many items back its target is
};

bool same_items(const std::vector<OutItem>& a, const std::vector<OutItem>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Item &p = a[i].item, &q = b[i].item;
    if (p.command != q.command || p.frame != q.frame || a[i].jump_back != b[i].jump_back)
      return false;
    for (std::size_t k = 0; k < 7; ++k) {
      const double u = p.params[k], v = q.params[k];
      if (std::isnan(u) != std::isnan(v)) return false;
      if (!std::isnan(u) && std::fabs(u - v) > 1e-9 * std::max(1.0, std::fabs(u))) return false;
    }
  }
  return true;
}

// Degrees to 12 decimals (0.1 micrometre): the last bits of the conversion are noise, and
// 47.397742 reads better than 47.39774199999999.
LatLon rounded(LatLon ll) {
  auto r = [](double d) { return std::round(d * 1e12) / 1e12; };
  return {r(ll.lat_deg), r(ll.lon_deg)};
}

class Exporter {
 public:
  Exporter(const bytecode::Program& program, const ExportOptions& options)
      : code_(program.code), opt_(options), geo_(options.profile.home) {
    const compiler::StartState& s = options.start;
    state_.x = s.x;
    state_.y = s.y;
    state_.z = s.z;
    state_.heading = s.heading;
    state_.airborne = s.airborne;
    if (s.airborne) {
      state_.vx = s.vx;
      state_.vy = s.vy;
    }
    state_.position_known = s.position_given || !s.airborne;
  }

  bool run(std::vector<OutItem>& out) { return emit(0, code_.size(), out); }
  const std::string& error() const { return error_; }

 private:
  bool fail(std::string why) {
    if (error_.empty()) error_ = std::move(why);
    return false;
  }

  bool grew_too_big(const std::vector<OutItem>& out) {
    if (out.size() <= kMaxItems) return false;
    return fail("the mission needs more than " + std::to_string(kMaxItems) +
                " mission items (repeats written out lap by lap; see docs/mission-exchange.md)");
  }

  // Emits the items of instructions [begin, end), which holds whole loops only.
  bool emit(std::size_t begin, std::size_t end, std::vector<OutItem>& out) {
    for (std::size_t pc = begin; pc < end;) {
      const Instruction& ins = code_[pc];
      if (ins.op == Opcode::kRepeat) {
        const std::size_t body_end = ins.target - 1;  // the matching Next
        if (!loop(pc + 1, body_end, ins.count, out)) return false;
        pc = ins.target;
        continue;
      }
      if (++simulated_ > kSimulationBudget)
        return fail("the repeats fly more than 20000000 commands; too long to export");
      if (!flight(ins, out)) return false;
      if (grew_too_big(out)) return false;
      ++pc;
    }
    return true;
  }

  bool loop(std::size_t begin, std::size_t end, std::uint32_t count, std::vector<OutItem>& out) {
    const bool nested = std::any_of(code_.begin() + static_cast<long>(begin),
                                    code_.begin() + static_cast<long>(end),
                                    [](const Instruction& i) { return i.op == Opcode::kRepeat; });
    const Paper before = state_;
    if (!nested && count > 1) {
      // Every lap starts by setting its own speed, so that the laps' items can be the same.
      std::vector<OutItem> first;
      state_.speed = kNaN;
      if (!emit(begin, end, first)) return false;
      bool same = true;
      Paper lap_start = before;
      for (std::uint32_t lap = 2; lap <= count && same; ++lap) {
        if (state_.same_place(lap_start)) break;  // a fixed point: every later lap is this one
        lap_start = state_;
        std::vector<OutItem> again;
        state_.speed = kNaN;
        if (!emit(begin, end, again)) return false;
        same = same_items(first, again);
      }
      if (same) {
        const std::size_t n = first.size();
        out.insert(out.end(), first.begin(), first.end());
        OutItem jump;
        jump.item.command = detail::kDoJump;
        jump.item.frame = detail::kFrameMission;
        jump.item.params = {0, static_cast<double>(count - 1), 0, 0, 0, 0, 0};
        jump.jump_back = n;
        out.push_back(jump);
        return !grew_too_big(out);
      }
      state_ = before;
    }
    for (std::uint32_t lap = 0; lap < count; ++lap) {
      if (!emit(begin, end, out)) return false;
    }
    return true;
  }

  void change_speed(double v, std::vector<OutItem>& out) {
    if (!std::isnan(state_.speed) && std::fabs(state_.speed - v) <= 1e-12) return;
    OutItem o;
    o.item.command = detail::kDoChangeSpeed;
    o.item.frame = detail::kFrameMission;
    // speed type 1 (ground speed), the speed, throttle -1 (unchanged), absolute.
    o.item.params = {1, v, -1, 0, 0, 0, 0};
    out.push_back(o);
    state_.speed = v;
  }

  void position_item(int command, std::array<double, 4> p, double x, double y, double z,
                     std::vector<OutItem>& out) {
    const LatLon ll = rounded(geo_.to_geodetic(x, y));
    OutItem o;
    o.item.command = command;
    o.item.frame = detail::kFrameGlobalRelativeAlt;
    o.item.params = {p[0], p[1], p[2], p[3], ll.lat_deg, ll.lon_deg, z == 0 ? 0.0 : -z};
    out.push_back(o);
  }

  bool target_of(const Instruction& ins, double& x, double& y, double& z) {
    if (ins.frame == Frame::kAbs) {
      x = ins.x;
      y = ins.y;
      z = ins.z;
      return true;
    }
    if (!state_.position_known)
      return fail(std::string(bytecode::info(ins.op).name) + " at line " +
                  std::to_string(ins.line) +
                  " is rel, and the vehicle starts airborne at an unknown position: nothing to "
                  "anchor it to");
    x = state_.x + ins.x;
    y = state_.y + ins.y;
    z = state_.z + ins.z;
    return true;
  }

  bool flight(const Instruction& ins, std::vector<OutItem>& out) {
    const auto& p = opt_.profile;
    double x = 0, y = 0, z = 0;
    switch (ins.op) {
      case Opcode::kTakeoffTo:
        if (!state_.airborne && !state_.position_known && ins.frame == Frame::kAbs) {
          state_.x = ins.x;
          state_.y = ins.y;
          state_.z = 0;
        }
        if (!state_.airborne) state_.position_known = true;  // on the ground where it stands
        if (!target_of(ins, x, y, z)) return false;
        position_item(detail::kNavTakeoff, {0, 0, 0, kNaN}, x, y, z, out);
        settle(x, y, z);
        state_.airborne = true;
        return true;
      case Opcode::kHover: {
        if (!target_of(ins, x, y, z)) return false;
        const bool fixed = ins.heading_mode == HeadingMode::kFixed;
        // PX4 reads LOITER_TIME's param 4 as the yaw for rotary wings; param 2 > 0 holds it.
        position_item(detail::kNavLoiterTime,
                      {ins.duration, fixed ? 1.0 : 0.0, 0, fixed ? ins.heading * kDeg : kNaN}, x, y,
                      z, out);
        if (fixed) state_.heading = ins.heading;
        settle(x, y, z);
        return true;
      }
      case Opcode::kFlyTo: {
        if (!target_of(ins, x, y, z)) return false;
        change_speed(ins.vel, out);
        const bool passby = ins.transit == Transit::kPassby;
        const bool fixed = ins.heading_mode == HeadingMode::kFixed;
        position_item(detail::kNavWaypoint,
                      {0, passby ? p.pass_radius_m : p.acceptance_radius_m,
                       passby ? p.pass_radius_m : 0, fixed ? ins.heading * kDeg : kNaN},
                      x, y, z, out);
        const double dx = x - state_.x, dy = y - state_.y, dz = z - state_.z;
        if (fixed) {
          state_.heading = ins.heading;
        } else if (std::hypot(dx, dy) > 1e-6) {
          state_.heading = std::atan2(dy, dx);
        }
        const double length = std::sqrt(dx * dx + dy * dy + dz * dz);
        settle(x, y, z);
        if (passby && length > 1e-9) {
          const double v = p.leg_speed_mps(dz / length, ins.vel);
          state_.vx = dx / length * v;
          state_.vy = dy / length * v;
        }
        return true;
      }
      case Opcode::kMoveTo: {
        if (!target_of(ins, x, y, z)) return false;
        change_speed(ins.vel, out);
        double heading = state_.heading;  // kKeep
        if (ins.heading_mode == HeadingMode::kFixed) {
          heading = ins.heading;
        } else if (ins.heading_mode == HeadingMode::kAuto &&
                   std::hypot(x - state_.x, y - state_.y) > 1.0) {
          heading = std::atan2(y - state_.y, x - state_.x);  // runtime/flight/move_to.cpp
        }
        position_item(detail::kNavWaypoint, {0, p.acceptance_radius_m, 0, heading * kDeg}, x, y, z,
                      out);
        state_.heading = heading;
        settle(x, y, z);
        return true;
      }
      case Opcode::kBankToTurn:
      case Opcode::kLand:
        if (!state_.position_known)
          return fail(std::string(bytecode::info(ins.op).name) + " at line " +
                      std::to_string(ins.line) +
                      " starts where the vehicle is, and it starts airborne at an unknown "
                      "position: nothing to anchor it to");
        break;
      default:
        break;
    }
    switch (ins.op) {
      case Opcode::kBankToTurn:
        bank_to_turn(ins, out);
        return true;
      case Opcode::kLand:
        // Where the Land starts; the vehicle brakes and descends from there.
        position_item(detail::kNavLand, {0, 0, 0, kNaN}, state_.x, state_.y, 0, out);
        settle(state_.x, state_.y, 0);
        state_.airborne = false;
        return true;
      default:
        break;
    }
    return true;
  }

  void settle(double x, double y, double z) {
    state_.position_known = true;
    state_.x = x;
    state_.y = y;
    state_.z = z;
    state_.vx = state_.vy = 0;
  }

  // The arc as the compiler and runtime/flight/bank_to_turn.cpp fly it, sampled at equal angles.
  void bank_to_turn(const Instruction& ins, std::vector<OutItem>& out) {
    change_speed(ins.vel, out);
    const double side = ins.turn > 0 ? 1.0 : -1.0;
    const double psi =
        std::hypot(state_.vx, state_.vy) > 0.5 ? std::atan2(state_.vy, state_.vx) : state_.heading;
    const double cx = state_.x - side * ins.radius * std::sin(psi);
    const double cy = state_.y + side * ins.radius * std::cos(psi);
    const double phi0 = std::atan2(state_.y - cy, state_.x - cx);
    const double sweep = std::fabs(ins.turn);
    double step = kArcMaxStepDeg / kDeg;
    if (kArcSagittaM < ins.radius)
      step = std::min(step, 2 * std::acos(1 - kArcSagittaM / ins.radius));
    const int n = std::max(1, static_cast<int>(std::ceil(sweep / step - 1e-9)));
    double ex = state_.x, ey = state_.y;
    for (int k = 1; k <= n; ++k) {
      const double phi = phi0 + side * sweep * k / n;
      ex = cx + ins.radius * std::cos(phi);
      ey = cy + ins.radius * std::sin(phi);
      const auto& p = opt_.profile;
      position_item(detail::kNavWaypoint, {0, p.pass_radius_m, p.pass_radius_m, kNaN}, ex, ey,
                    state_.z, out);
    }
    state_.x = ex;
    state_.y = ey;
    state_.heading = wrap_angle(psi + ins.turn);
    state_.vx = ins.vel * std::cos(state_.heading);
    state_.vy = ins.vel * std::sin(state_.heading);
  }

  const std::vector<Instruction>& code_;
  const ExportOptions& opt_;
  GeodeticFrame geo_;
  Paper state_;
  std::uint64_t simulated_ = 0;
  std::string error_;
};

nlohmann::json param_json(double v) {
  if (std::isnan(v)) return nullptr;  // QGroundControl writes NaN as null
  return v == 0 ? 0.0 : v;
}

std::string plan_text(const std::vector<Item>& items, const ExportOptions& opt) {
  using nlohmann::json;
  const profile::VehicleProfile& p = opt.profile;
  const GeodeticFrame geo(p.home);
  json fence_polygon = json::array();
  // Clockwise seen from above (north up), as QGroundControl's format asks: NW, NE, SE, SW.
  const auto& g = p.geofence;
  for (const auto& [x, y] : {std::pair{g.x_max_m, g.y_min_m}, std::pair{g.x_max_m, g.y_max_m},
                             std::pair{g.x_min_m, g.y_max_m}, std::pair{g.x_min_m, g.y_min_m}}) {
    const LatLon ll = rounded(geo.to_geodetic(x, y));
    fence_polygon.push_back({ll.lat_deg, ll.lon_deg});
  }
  json jitems = json::array();
  for (const Item& it : items) {
    json params = json::array();
    for (double v : it.params) params.push_back(param_json(v));
    jitems.push_back({{"autoContinue", true},
                      {"command", it.command},
                      {"doJumpId", it.number},
                      {"frame", it.frame},
                      {"params", params},
                      {"type", "SimpleItem"}});
  }
  const json plan = {
      {"fileType", "Plan"},
      {"geoFence",
       {{"circles", json::array()},
        {"polygons",
         json::array({{{"inclusion", true}, {"polygon", fence_polygon}, {"version", 1}}})},
        {"version", 2}}},
      {"groundStation", "fms vclc"},
      {"mission",
       {{"cruiseSpeed", p.cruise_speed_mps},
        {"firmwareType", 12},  // MAV_AUTOPILOT_PX4: whose reading of the params we follow
        {"globalPlanAltitudeMode", 1},
        {"hoverSpeed", p.cruise_speed_mps},
        {"items", jitems},
        {"plannedHomePosition", {p.home.lat_deg, p.home.lon_deg, p.home.alt_m}},
        {"vehicleType", 4},  // MAV_TYPE_HELICOPTER
        {"version", 2}}},
      {"rallyPoints", {{"points", json::array()}, {"version", 2}}},
      {"version", 1}};
  return plan.dump(4) + "\n";
}

std::string wpl_text(const std::vector<Item>& items, const ExportOptions& opt) {
  using detail::shortest;
  std::string out = "QGC WPL 110\n";
  const profile::Home& h = opt.profile.home;
  // Line 0 is the home position, AMSL (frame 0), as ArduPilot and QGroundControl write it.
  out += "0\t1\t0\t16\t0\t0\t0\t0\t" + shortest(h.lat_deg) + "\t" + shortest(h.lon_deg) + "\t" +
         shortest(h.alt_m) + "\t1\n";
  for (const Item& it : items) {
    out += std::to_string(it.number) + "\t0\t" + std::to_string(it.frame) + "\t" +
           std::to_string(it.command);
    for (double v : it.params) out += "\t" + shortest(v);
    out += "\t1\n";
  }
  return out;
}

}  // namespace

Result<ExportedMission> export_mission(const bytecode::Program& program, Format format,
                                       const ExportOptions& options) {
  if (format != Format::kPlan && format != Format::kWpl)
    return fail("export writes .plan or QGC WPL files only");
  if (const auto v = bytecode::verify(program); !v)
    return fail("the program does not verify: " + v.error().message);
  if (std::none_of(program.code.begin(), program.code.end(),
                   [](const Instruction& i) { return bytecode::is_flight(i.op); })) {
    // QGroundControl's format wants at least one mission item.
    return fail("the mission has no flight commands: nothing to export");
  }
  Exporter exporter(program, options);
  std::vector<OutItem> out;
  if (!exporter.run(out)) return fail(exporter.error());
  std::vector<Item> items;
  items.reserve(out.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    Item it = out[i].item;
    it.number = static_cast<int>(i + 1);  // home is item 0
    if (it.command == detail::kDoJump) it.params[0] = static_cast<double>(i + 1 - out[i].jump_back);
    items.push_back(it);
  }
  ExportedMission exported;
  exported.items = items.size();
  exported.text = format == Format::kPlan ? plan_text(items, options) : wpl_text(items, options);
  return exported;
}

Format detect_format(std::string_view path, std::string_view text) {
  std::size_t i = 0;
  if (text.substr(0, 3) == "\xEF\xBB\xBF") i = 3;  // a UTF-8 byte-order mark
  if (text.substr(i, 7) == "QGC WPL") return Format::kWpl;
  while (i < text.size() &&
         (text[i] == ' ' || text[i] == '\t' || text[i] == '\r' || text[i] == '\n'))
    ++i;
  if (i < text.size() && text[i] == '{') return Format::kPlan;
  auto ends_with = [&](std::string_view ext) {
    return path.size() >= ext.size() && path.substr(path.size() - ext.size()) == ext;
  };
  if (ends_with(".plan")) return Format::kPlan;
  if (ends_with(".waypoints") || ends_with(".wpl")) return Format::kWpl;
  return Format::kVcl;
}

const char* format_name(Format f) {
  switch (f) {
    case Format::kVcl:
      return "vcl";
    case Format::kPlan:
      return "plan";
    case Format::kWpl:
      return "wpl";
  }
  return "vcl";
}

}  // namespace fms::exchange
