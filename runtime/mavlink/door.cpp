#include "mavlink/door.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "console/commands.h"

namespace fms::mavlink {

using nlohmann::json;

namespace {

constexpr double kSnapshotPeriodS = 0.1;  // the service's snapshot is read ten times a second
constexpr double kHomePeriodS = 2;        // a vehicle's home is asked for every 2 s
constexpr double kAirborneM = 0.3;        // above this altitude a vehicle is in the air
constexpr float kForceDisarm = 21196;     // COMPONENT_ARM_DISARM param2: force

// HEARTBEAT.custom_mode: the vehicle's run state (vm::RunState's order, docs/mavlink.md).
constexpr const char* kStates[] = {"empty", "running", "paused", "holding", "idle"};

std::uint32_t state_code(const std::string& state) {
  for (std::uint32_t i = 0; i < std::size(kStates); ++i)
    if (state == kStates[i]) return i;
  return 0;
}

// The console request each handled MAV_CMD becomes (console/commands.h); named from the table,
// so a renamed request does not build here.
const char* op(console::Request r) {
  return console::info(r).op;
}

std::string command_name(std::uint16_t id) {
  switch (id) {
    case kCmdNavReturnToLaunch:
      return "NAV_RETURN_TO_LAUNCH";
    case kCmdNavLand:
      return "NAV_LAND";
    case kCmdNavTakeoff:
      return "NAV_TAKEOFF";
    case kCmdDoPauseContinue:
      return "DO_PAUSE_CONTINUE";
    case kCmdMissionStart:
      return "MISSION_START";
    case kCmdComponentArmDisarm:
      return "COMPONENT_ARM_DISARM";
    default:
      return "MAV_CMD " + std::to_string(id);
  }
}

double number(const json& j, double fallback = 0) {
  return j.is_number() ? j.get<double>() : fallback;
}

std::string text_of(const json& j, const char* key) {
  return j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : std::string();
}

template <class T>
T clamp_to(double v) {
  const double lo = static_cast<double>(std::numeric_limits<T>::min());
  const double hi = static_cast<double>(std::numeric_limits<T>::max());
  return static_cast<T>(std::clamp(std::isfinite(v) ? std::round(v) : 0.0, lo, hi));
}

}  // namespace

struct Door::Vehicle {
  std::uint8_t seq = 0;
  bool armed = false;  // COMPONENT_ARM_DISARM's flag (the host has no arming of its own)
  bool was_in_air = false;
  bool seen = false;  // its status has been read once (events are changes from then on)
  std::string state, mode, failsafe, verdict;
  double next_heartbeat = 0, next_sys_status = 0, next_ext_state = 0, next_home = 0,
         next_global = 0, next_local = 0, next_hud = 0, next_home_ask = 0;
};

struct Door::Replies {
  struct Ack {
    Command command;
    std::size_t vehicle;
    bool ok;
    std::string error;
  };
  std::mutex mutex;
  std::vector<Ack> acks;
  std::map<std::size_t, json> homes;  // vehicle -> [north, east], from its `home` reply
};

Door::Door(link::Service& service, const EndpointOptions& options, Send send,
           std::function<void()> wake)
    : service_(service),
      opt_(options),
      send_(std::move(send)),
      wake_(std::move(wake)),
      frame_(options.home.lat_deg, options.home.lon_deg, options.home.alt_m),
      replies_(std::make_shared<Replies>()) {}

Door::~Door() = default;

void Door::add_to(EndpointStats& stats) const {
  stats.commands += counts_.commands;
  stats.unsupported += counts_.unsupported;
  stats.refused_signed += counts_.refused_signed;
  stats.ignored_other += counts_.ignored_other;
  stats.frames_sent += counts_.frames_sent;
}

std::uint8_t Door::sysid(std::size_t vehicle) const {
  return static_cast<std::uint8_t>(opt_.first_system_id + vehicle);
}

Door::Vehicle& Door::vehicle(std::size_t i) {
  while (vehicles_.size() <= i) vehicles_.push_back(std::make_unique<Vehicle>());
  return *vehicles_[i];
}

template <class T>
void Door::emit(std::size_t vehicle_index, const T& message) {
  Vehicle& v = vehicle(vehicle_index);
  send_(encode(message, v.seq++, sysid(vehicle_index), kMavCompIdAutopilot1));
  ++counts_.frames_sent;
}

// STATUSTEXT: up to 50 bytes in one message (id 0); a longer text in chunks of 50 that share an
// id, the last one shorter (a NUL ends it), as common.xml describes the extension fields.
void Door::status_text(std::uint8_t system, MavSeverity severity, const std::string& text) {
  const std::size_t vehicle_index = system - opt_.first_system_id;
  StatusText m;
  m.severity = static_cast<std::uint8_t>(severity);
  if (text.size() <= m.text.size()) {
    std::memcpy(m.text.data(), text.data(), text.size());
    emit(vehicle_index, m);
    return;
  }
  if (++text_id_ == 0) ++text_id_;
  m.id = text_id_;
  for (std::size_t at = 0, chunk = 0; at <= text.size(); at += m.text.size(), ++chunk) {
    m.text.fill(0);
    const std::size_t n = std::min(m.text.size(), text.size() - at);
    std::memcpy(m.text.data(), text.data() + at, n);
    m.chunk_seq = static_cast<std::uint8_t>(chunk);
    emit(vehicle_index, m);
    if (n < m.text.size()) break;
  }
}

void Door::ack(const Command& c, std::uint8_t system, MavResult result) {
  CommandAck m;
  m.command = c.id;
  m.result = static_cast<std::uint8_t>(result);
  m.target_system = c.from_sysid;
  m.target_component = c.from_compid;
  emit(static_cast<std::size_t>(system - opt_.first_system_id), m);
}

void Door::receive(const Frame& f) {
  if (f.is_signed()) {
    // Signing is not implemented: a signed frame is refused rather than obeyed unverified.
    ++counts_.refused_signed;
    if (opt_.log && counts_.refused_signed <= 10)
      opt_.log("mavlink: refused a signed frame from system " + std::to_string(f.sysid) +
               " (message signing is not implemented)");
    return;
  }
  Command c;
  std::uint8_t target_system = 0, target_component = 0;
  if (f.msgid == CommandLong::kId) {
    const auto m = unpack<CommandLong>(f.payload);
    c.id = m.command;
    const float p[7] = {m.param1, m.param2, m.param3, m.param4, m.param5, m.param6, m.param7};
    std::copy(std::begin(p), std::end(p), c.param);
    target_system = m.target_system;
    target_component = m.target_component;
  } else if (f.msgid == CommandInt::kId) {
    const auto m = unpack<CommandInt>(f.payload);
    c.id = m.command;
    const float p[7] = {m.param1,
                        m.param2,
                        m.param3,
                        m.param4,
                        static_cast<float>(m.x * 1e-7),
                        static_cast<float>(m.y * 1e-7),
                        m.z};
    std::copy(std::begin(p), std::end(p), c.param);
    target_system = m.target_system;
    target_component = m.target_component;
  } else {
    if (f.msgid != Heartbeat::kId) ++counts_.ignored_other;  // a ground station's heartbeat
    return;
  }
  c.from_sysid = f.sysid;
  c.from_compid = f.compid;
  if (snapshot_.is_null()) snapshot_ = service_.snapshot().value("vehicles", json::array());
  const std::size_t count = std::min<std::size_t>(snapshot_.size(), 255 - opt_.first_system_id);
  std::size_t i = target_system - static_cast<std::size_t>(opt_.first_system_id);
  if (target_system == 0 && count == 1) i = 0;  // broadcast to the one vehicle
  if (i >= count || (target_component != 0 && target_component != kMavCompIdAutopilot1)) {
    ++counts_.ignored_other;
    return;
  }
  command(i, c);
}

// One command for vehicle i: translated into a console request and handed to the service, or
// answered here when it has no request (arming, a bad parameter, an unsupported command).
void Door::command(std::size_t i, const Command& c) {
  ++counts_.commands;
  const json& status = snapshot_[i];
  const std::string name = text_of(status, "vehicle");
  const double altitude = number(status.value("altitude_m", json()));
  const bool in_air = altitude >= kAirborneM;
  const std::string cmd = command_name(c.id);
  auto refuse = [&](MavResult result, const std::string& why) {
    ack(c, sysid(i), result);
    status_text(sysid(i), MavSeverity::kWarning, name + ": " + cmd + " refused: " + why);
  };
  json request;
  switch (c.id) {
    case kCmdNavLand:
      request = {{"op", op(console::Request::land)}};
      break;
    case kCmdNavReturnToLaunch:
      request = {{"op", op(console::Request::rtl)}};
      break;
    case kCmdMissionStart:
      request = {{"op", op(console::Request::run)}};
      break;
    case kCmdDoPauseContinue:
      if (c.param[0] == 0)
        request = {{"op", op(console::Request::pause)}};
      else if (c.param[0] == 1)
        request = {{"op", op(console::Request::resume)}};
      else
        return refuse(MavResult::kDenied, "param1 must be 0 (pause) or 1 (continue)");
      break;
    case kCmdNavTakeoff: {
      const double up = c.param[6];
      if (!std::isfinite(up) || up <= 0)
        return refuse(MavResult::kDenied, "param7 (altitude above home, m) must be above 0");
      const json& p = status.value("position", json::array({0, 0, 0}));
      double north = number(p[0]), east = number(p[1]);
      if (std::isfinite(c.param[4]) && std::isfinite(c.param[5]) &&
          (c.param[4] != 0 || c.param[5] != 0)) {
        double z = 0;
        frame_.Forward(c.param[4], c.param[5], opt_.home.alt_m, east, north, z);
      }
      char vcl[128];
      std::snprintf(vcl, sizeof vcl, "TakeoffTo (%.2f, %.2f, %.2f) abs", north, east, -up);
      request = {{"op", op(console::Request::vcl)}, {"text", vcl}};
      break;
    }
    case kCmdComponentArmDisarm: {
      Vehicle& v = vehicle(i);
      if (c.param[0] == 1) {
        v.armed = true;
      } else if (c.param[0] == 0) {
        if (in_air)
          return refuse(MavResult::kDenied,
                        std::string("in the air") + (c.param[1] == kForceDisarm
                                                         ? " (forced disarm is not supported)"
                                                         : "; land first"));
        v.armed = false;
      } else {
        return refuse(MavResult::kDenied, "param1 must be 0 (disarm) or 1 (arm)");
      }
      return ack(c, sysid(i), MavResult::kAccepted);
    }
    default:
      ++counts_.unsupported;
      ack(c, sysid(i), MavResult::kUnsupported);
      return;
  }
  request["vehicle"] = name;
  const std::string the_op = request["op"];
  if (service_.needs_authority(the_op) && opt_.commander_elsewhere) {
    if (const std::string who = opt_.commander_elsewhere(); !who.empty())
      return refuse(MavResult::kNotInControl, who + " (it must release command authority)");
  }
  if (opt_.log)
    opt_.log("mavlink: system " + std::to_string(c.from_sysid) + ": " + cmd + " -> " +
             request.dump());
  std::weak_ptr<Replies> replies = replies_;
  std::function<void()> wake = wake_;
  service_.handle(request, [replies, wake, c, i](json reply) {
    auto r = replies.lock();
    if (!r) return;
    {
      std::lock_guard lock(r->mutex);
      r->acks.push_back({c, i, reply.value("ok", false), text_of(reply, "error")});
    }
    if (wake) wake();
  });
}

void Door::events(std::size_t i, const json& status) {
  Vehicle& v = vehicle(i);
  const std::string name = text_of(status, "vehicle"), state = text_of(status, "state"),
                    mode = text_of(status, "mode"), failsafe = text_of(status, "failsafe");
  const std::string verdict =
      status.contains("verdict") ? text_of(status["verdict"], "text") : std::string();
  if (v.seen) {
    if (failsafe != v.failsafe) {
      if (failsafe != "none") {
        const json& fs = status.value("failsafe_state", json());
        status_text(sysid(i), MavSeverity::kCritical,
                    name + ": failsafe " + failsafe + ": " +
                        (fs.is_object() ? text_of(fs, "why") : std::string()));
      } else {
        status_text(sysid(i), MavSeverity::kNotice, name + ": failsafe " + v.failsafe + " over");
      }
    }
    if (state != v.state) status_text(sysid(i), MavSeverity::kInfo, name + ": " + state);
    if (mode != v.mode && !mode.empty())
      status_text(sysid(i), MavSeverity::kInfo, name + ": mode " + mode);
    if (verdict != v.verdict && !verdict.empty())
      status_text(sysid(i), MavSeverity::kNotice, name + ": mission over: " + verdict);
  }
  v.seen = true;
  v.state = state;
  v.mode = mode;
  v.failsafe = failsafe;
  v.verdict = verdict;
}

void Door::telemetry(std::size_t i, const json& status, double now) {
  Vehicle& v = vehicle(i);
  const Rates& r = opt_.rates;
  auto due = [now](double& next, double hz) {
    if (hz <= 0 || now < next) return false;
    next = now + 1 / hz;
    return true;
  };
  const json& p = status.value("position", json::array({0, 0, 0}));
  const json& u = status.value("velocity", json::array({0, 0, 0}));
  const double n = number(p[0]), e = number(p[1]), d = number(p[2]);
  const double vn = number(u[0]), ve = number(u[1]), vd = number(u[2]);
  const double altitude = number(status.value("altitude_m", json()));
  const double heading = number(status.value("heading_deg", json()));
  const auto time_ms = static_cast<std::uint32_t>(number(status.value("t", json())) * 1000);
  const std::string state = text_of(status, "state"), mode = text_of(status, "mode");
  const bool in_air = altitude >= kAirborneM;
  if (v.was_in_air && !in_air && state != "running") v.armed = false;  // landed: disarmed
  v.was_in_air = in_air;
  const bool armed = v.armed || in_air || state == "running";

  if (due(v.next_heartbeat, r.heartbeat_hz)) {
    Heartbeat m;
    m.type = kMavTypeHelicopter;
    m.autopilot = kMavAutopilotGeneric;
    m.base_mode = kModeFlagCustomModeEnabled | kModeFlagStabilizeEnabled;
    if (state == "running") m.base_mode |= kModeFlagAutoEnabled;
    if (state == "paused" || state == "holding") m.base_mode |= kModeFlagGuidedEnabled;
    if (armed) m.base_mode |= kModeFlagSafetyArmed;
    m.custom_mode = state_code(state);
    m.system_status =
        static_cast<std::uint8_t>(text_of(status, "failsafe") != "none" ? MavState::kCritical
                                  : in_air                              ? MavState::kActive
                                                                        : MavState::kStandby);
    m.mavlink_version = kMavlinkVersion;
    emit(i, m);
  }
  if (due(v.next_sys_status, r.sys_status_hz)) {
    SysStatus m;
    m.voltage_battery = UINT16_MAX;  // no battery is simulated: "not sent" by the definitions
    m.current_battery = -1;
    m.battery_remaining = -1;
    emit(i, m);
  }
  if (due(v.next_ext_state, r.extended_sys_state_hz)) {
    ExtendedSysState m;
    MavLandedState landed = in_air ? MavLandedState::kInAir : MavLandedState::kOnGround;
    if (mode == "TakeoffTo") landed = MavLandedState::kTakeoff;
    if (mode == "Land" && in_air) landed = MavLandedState::kLanding;
    m.landed_state = static_cast<std::uint8_t>(landed);
    emit(i, m);
  }
  if (due(v.next_global, r.global_position_hz)) {
    GlobalPositionInt m;
    double lat = 0, lon = 0, h = 0;
    frame_.Reverse(e, n, 0, lat, lon, h);
    m.time_boot_ms = time_ms;
    m.lat = clamp_to<std::int32_t>(lat * 1e7);
    m.lon = clamp_to<std::int32_t>(lon * 1e7);
    m.alt = clamp_to<std::int32_t>((opt_.home.alt_m + altitude) * 1000);
    m.relative_alt = clamp_to<std::int32_t>(altitude * 1000);
    m.vx = clamp_to<std::int16_t>(vn * 100);
    m.vy = clamp_to<std::int16_t>(ve * 100);
    m.vz = clamp_to<std::int16_t>(vd * 100);
    m.hdg = static_cast<std::uint16_t>(clamp_to<std::int32_t>(heading * 100) % 36000);
    emit(i, m);
  }
  if (due(v.next_local, r.local_position_hz)) {
    LocalPositionNed m;
    m.time_boot_ms = time_ms;
    m.x = static_cast<float>(n);
    m.y = static_cast<float>(e);
    m.z = static_cast<float>(d);
    m.vx = static_cast<float>(vn);
    m.vy = static_cast<float>(ve);
    m.vz = static_cast<float>(vd);
    emit(i, m);
  }
  if (due(v.next_hud, r.vfr_hud_hz)) {
    VfrHud m;
    m.groundspeed = static_cast<float>(std::hypot(vn, ve));
    m.airspeed = m.groundspeed;  // no air data is simulated (docs/mavlink.md)
    m.heading = clamp_to<std::int16_t>(heading);
    m.alt = static_cast<float>(opt_.home.alt_m + altitude);
    m.climb = static_cast<float>(-vd);
    emit(i, m);
  }
  json home;
  {
    std::lock_guard lock(replies_->mutex);
    if (auto it = replies_->homes.find(i); it != replies_->homes.end()) home = it->second;
  }
  if (home.is_array() && home.size() == 2 && due(v.next_home, r.home_position_hz)) {
    HomePosition m;
    double lat = 0, lon = 0, h = 0;
    frame_.Reverse(number(home[1]), number(home[0]), 0, lat, lon, h);
    m.latitude = clamp_to<std::int32_t>(lat * 1e7);
    m.longitude = clamp_to<std::int32_t>(lon * 1e7);
    m.altitude = clamp_to<std::int32_t>(opt_.home.alt_m * 1000);
    m.x = static_cast<float>(number(home[0]));
    m.y = static_cast<float>(number(home[1]));
    m.q = {1, 0, 0, 0};
    emit(i, m);
  }
  if (r.home_position_hz > 0 && now >= v.next_home_ask) {
    v.next_home_ask = now + kHomePeriodS;
    std::weak_ptr<Replies> replies = replies_;
    service_.handle({{"op", op(console::Request::home)}, {"vehicle", text_of(status, "vehicle")}},
                    [replies, i](json reply) {
                      if (auto rp = replies.lock()) {
                        std::lock_guard lock(rp->mutex);
                        if (reply.value("ok", false))
                          rp->homes[i] = reply.value("home", json());
                        else
                          rp->homes.erase(i);
                      }
                    });
  }
}

void Door::tick(double now) {
  std::vector<Replies::Ack> acks;
  {
    std::lock_guard lock(replies_->mutex);
    acks.swap(replies_->acks);
  }
  for (const Replies::Ack& a : acks) {
    ack(a.command, sysid(a.vehicle), a.ok ? MavResult::kAccepted : MavResult::kDenied);
    if (!a.ok)
      status_text(sysid(a.vehicle), MavSeverity::kWarning,
                  command_name(a.command.id) + " refused: " + a.error);
  }
  if (now < next_due_s_) return;
  next_due_s_ = now + kSnapshotPeriodS;
  snapshot_ = service_.snapshot().value("vehicles", json::array());
  const std::size_t count = std::min<std::size_t>(snapshot_.size(), 255 - opt_.first_system_id);
  for (std::size_t i = 0; i < count; ++i) {
    events(i, snapshot_[i]);
    telemetry(i, snapshot_[i], now);
  }
}

}  // namespace fms::mavlink
