#include "mavlink/door.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "compiler/exchange/exchange.h"
#include "compiler/loader/loader.h"
#include "console/commands.h"

namespace fms::mavlink {

using nlohmann::json;

namespace {

constexpr double kSnapshotPeriodS = 0.1;     // the service's snapshot is read ten times a second
constexpr double kHomePeriodS = 2;           // a vehicle's home is asked for every 2 s
constexpr double kAirborneM = 0.3;           // above this altitude a vehicle is in the air
constexpr float kForceDisarm = 21196;        // COMPONENT_ARM_DISARM param2: force
constexpr std::size_t kMaxItemWarnings = 5;  // an upload's warnings said as STATUSTEXT
constexpr double kPi = 3.14159265358979323846;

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
    case 16:
      return "NAV_WAYPOINT";
    case 19:
      return "NAV_LOITER_TIME";
    case 93:
      return "NAV_DELAY";
    case kCmdDoJump:
      return "DO_JUMP";
    case 178:
      return "DO_CHANGE_SPEED";
    case kCmdDoPauseContinue:
      return "DO_PAUSE_CONTINUE";
    case kCmdMissionStart:
      return "MISSION_START";
    case kCmdComponentArmDisarm:
      return "COMPONENT_ARM_DISARM";
    case kCmdSetMessageInterval:
      return "SET_MESSAGE_INTERVAL";
    case kCmdRequestMessage:
      return "REQUEST_MESSAGE";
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

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

template <class T>
T clamp_to(double v) {
  const double lo = static_cast<double>(std::numeric_limits<T>::min());
  const double hi = static_cast<double>(std::numeric_limits<T>::max());
  return static_cast<T>(std::clamp(std::isfinite(v) ? std::round(v) : 0.0, lo, hi));
}

// A service event or a server notice (Server::add_listener) as a STATUSTEXT's severity.
MavSeverity severity_of(const json& telemetry) {
  const std::string kind = text_of(telemetry, "kind"), event = text_of(telemetry, "event");
  if (kind == "failsafe")
    return text_of(telemetry, "action") == "called off" ? MavSeverity::kNotice
                                                        : MavSeverity::kCritical;
  if (kind == "authority") return MavSeverity::kNotice;
  if (event.starts_with("failsafe"))
    return event == "failsafe called off" || event == "failsafe landed" ? MavSeverity::kNotice
                                                                        : MavSeverity::kCritical;
  if (event == "failed" || event == "timeout") return MavSeverity::kError;
  if (event == "aborted" || event == "preempted") return MavSeverity::kWarning;
  if (event == "mission complete" || event == "paused" || event == "resumed")
    return MavSeverity::kNotice;
  return MavSeverity::kInfo;
}

}  // namespace

struct Door::Vehicle {
  std::uint8_t seq = 0;
  bool armed = false;  // COMPONENT_ARM_DISARM's flag (the host has no arming of its own)
  bool was_in_air = false;
  bool seen = false;  // its status has been read once (events are changes from then on)
  std::string state, mode, failsafe, verdict;
  double next_heartbeat = 0, next_sys_status = 0, next_ext_state = 0, next_home = 0,
         next_global = 0, next_local = 0, next_hud = 0, next_attitude = 0, next_mission_current = 0,
         next_home_ask = 0;
  std::unique_ptr<MissionProtocol> mission;
  // The mission protocol's view of the flight: whether the vehicle flies the mission uploaded
  // here (MISSION_START accepted since), the mission line (= item seq + 1) last seen, whether
  // its end was reported, and whether the mission was cleared (MISSION_START is then refused).
  bool flying_upload = false, reached_end = false, cleared = false;
  // The items of the accepted upload: MISSION_CURRENT and MISSION_ITEM_REACHED number them as
  // uploaded (the program's line table holds them), though a download gives the export.
  std::size_t uploaded = 0;
  std::uint32_t line = 0;
  std::uint16_t current_seq = 0;
};

bool Door::stream_of(std::uint32_t id, double Rates::*& rate, double Vehicle::*& next) {
  struct Stream {
    std::uint32_t id;
    double Rates::*rate;
    double Vehicle::*next;
  };
  static constexpr Stream kStreams[] = {
      {Heartbeat::kId, &Rates::heartbeat_hz, &Vehicle::next_heartbeat},
      {SysStatus::kId, &Rates::sys_status_hz, &Vehicle::next_sys_status},
      {ExtendedSysState::kId, &Rates::extended_sys_state_hz, &Vehicle::next_ext_state},
      {HomePosition::kId, &Rates::home_position_hz, &Vehicle::next_home},
      {GlobalPositionInt::kId, &Rates::global_position_hz, &Vehicle::next_global},
      {LocalPositionNed::kId, &Rates::local_position_hz, &Vehicle::next_local},
      {VfrHud::kId, &Rates::vfr_hud_hz, &Vehicle::next_hud},
      {Attitude::kId, &Rates::attitude_hz, &Vehicle::next_attitude},
      {MissionCurrent::kId, &Rates::mission_current_hz, &Vehicle::next_mission_current},
  };
  for (const Stream& s : kStreams)
    if (s.id == id) {
      rate = s.rate;
      next = s.next;
      return true;
    }
  return false;
}

struct Door::Replies {
  struct Ack {
    Command command;
    std::size_t vehicle;
    bool ok;
    std::string error;
  };
  struct Check {  // an upload's `load` reply
    std::size_t vehicle;
    json reply;
    std::string plan;
    std::vector<PlanItem> items;
    json status;  // the vehicle's when it was sent
  };
  std::mutex mutex;
  std::vector<Ack> acks;
  std::vector<Check> checks;
  std::vector<json> events;           // from the link server's listener
  std::function<void()> wake;         // cleared when the door goes
  std::map<std::size_t, json> homes;  // vehicle -> [north, east], from its `home` reply
};

Door::Door(link::Service& service, const EndpointOptions& options, Send send,
           std::function<void()> wake)
    : service_(service),
      opt_(options),
      send_(std::move(send)),
      wake_(std::move(wake)),
      frame_(options.home.lat_deg, options.home.lon_deg, options.home.alt_m),
      replies_(std::make_shared<Replies>()),
      rates_(options.rates) {
  replies_->wake = wake_;
  if (opt_.authority) {
    // The server's notices and the service's events, on the server's thread: queued for tick.
    std::weak_ptr<Replies> weak = replies_;
    opt_.authority->add_listener([weak](const json& telemetry) {
      if (auto r = weak.lock()) {
        std::lock_guard lock(r->mutex);
        r->events.push_back(telemetry);
        if (r->wake) r->wake();
      }
    });
  }
}

Door::~Door() {
  {
    std::lock_guard lock(replies_->mutex);
    replies_->wake = nullptr;
  }
  if (opt_.authority)
    for (const auto& [peer, party] : parties_) opt_.authority->close_party(party);
}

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

bool Door::vehicle_for(std::uint8_t target_system, std::uint8_t target_component, std::size_t& i) {
  if (snapshot_.is_null()) snapshot_ = service_.snapshot().value("vehicles", json::array());
  const std::size_t count = std::min<std::size_t>(snapshot_.size(), 255 - opt_.first_system_id);
  i = target_system - static_cast<std::size_t>(opt_.first_system_id);
  if (target_system == 0 && count == 1) i = 0;  // broadcast to the one vehicle
  return i < count && (target_component == 0 || target_component == kMavCompIdAutopilot1);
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
  heard_from(f.sysid, f.compid);
  std::uint8_t target_system = 0, target_component = 0;
  if (mission_target(f, target_system, target_component)) {
    std::size_t i = 0;
    if (!vehicle_for(target_system, target_component, i)) {
      ++counts_.ignored_other;
      return;
    }
    if (f.msgid == MissionSetCurrent::kId)
      set_current(i, unpack<MissionSetCurrent>(f.payload));
    else
      mission(i).receive(f, now_);
    next_due_s_ = std::min(next_due_s_, mission(i).next_due_s());
    return;
  }
  Command c;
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
  std::size_t i = 0;
  if (!vehicle_for(target_system, target_component, i)) {
    ++counts_.ignored_other;
    return;
  }
  command(i, c);
}

void Door::heard_from(std::uint8_t sysid, std::uint8_t compid) {
  if (!opt_.authority) return;
  if (auto it = parties_.find({sysid, compid}); it != parties_.end())
    opt_.authority->heard_from(it->second);
}

std::string Door::authority_for(std::uint8_t sysid, std::uint8_t compid) {
  if (!opt_.authority) {
    if (!opt_.commander_elsewhere) return "";
    const std::string who = opt_.commander_elsewhere();
    return who.empty() ? "" : who + " (it must release command authority)";
  }
  // A ground station is a party of the one command authority (docs/link.md): it takes command
  // when nobody commands, and is refused while another party or a console commands.
  std::uint32_t& party = parties_[{sysid, compid}];
  const std::string label = "mavlink " + std::to_string(sysid) + "/" + std::to_string(compid);
  if (party == 0) party = opt_.authority->open_party(label);
  if (party == 0) return "the link server has stopped";
  opt_.authority->heard_from(party);
  if (opt_.authority->commands(party)) return "";
  if (const std::string who = opt_.authority->commander(); !who.empty())
    return who + " commands (it must release command authority)";
  const std::string answer = opt_.authority->take(party);
  if (opt_.log) opt_.log("mavlink: " + label + ": " + answer);
  return opt_.authority->commands(party) ? "" : answer;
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
    case kCmdSetMessageInterval:
    case kCmdRequestMessage: {
      const double id = c.param[0];
      double Rates::*rate = nullptr;
      double Vehicle::*next = nullptr;
      if (!(std::isfinite(id) && id >= 0 && id == std::floor(id) && id < 1e7 &&
            stream_of(static_cast<std::uint32_t>(id), rate, next)))
        return refuse(MavResult::kDenied,
                      "param1: message " + number_text(id) + " is not one this vehicle streams");
      if (c.id == kCmdRequestMessage) {
        vehicle(i).*next = -1;  // once, at the next tick
      } else {
        const double us = c.param[1];
        if (!std::isfinite(us) || us < -1)
          return refuse(MavResult::kDenied,
                        "param2 (the interval, us) must be -1 (off), 0 (default) or above 0");
        rates_.*rate = us == -1 ? 0 : us == 0 ? opt_.rates.*rate : 1e6 / us;
        for (auto& v : vehicles_) v.get()->*next = 0;  // at the new rate from the next tick
      }
      next_due_s_ = now_;
      return ack(c, sysid(i), MavResult::kAccepted);
    }
    default:
      ++counts_.unsupported;
      ack(c, sysid(i), MavResult::kUnsupported);
      return;
  }
  request["vehicle"] = name;
  const std::string the_op = request["op"];
  if (service_.needs_authority(the_op)) {
    if (const std::string why = authority_for(c.from_sysid, c.from_compid); !why.empty())
      return refuse(MavResult::kNotInControl, why);
  }
  if (c.id == kCmdMissionStart) {
    Vehicle& v = vehicle(i);
    if (v.cleared)
      return refuse(MavResult::kDenied, "no mission: it was cleared (MISSION_CLEAR_ALL)");
    v.flying_upload = v.uploaded > 0;
    v.reached_end = false;
    v.line = 0;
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
  // With the link server's listener the service's events and the server's notices come from
  // there (tick); the snapshot then gives only the verdict, which is no event.
  const bool diffs = opt_.authority == nullptr;
  if (v.seen && diffs) {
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
  }
  if (v.seen && verdict != v.verdict && !verdict.empty())
    status_text(sysid(i), MavSeverity::kNotice, name + ": mission over: " + verdict);
  v.seen = true;
  v.state = state;
  v.mode = mode;
  v.failsafe = failsafe;
  v.verdict = verdict;
}

void Door::telemetry(std::size_t i, const json& status, double now) {
  Vehicle& v = vehicle(i);
  const Rates& r = rates_;
  auto due = [now](double& next, double hz) {
    if (next < 0) {  // asked for once (REQUEST_MESSAGE)
      next = hz > 0 ? now + 1 / hz : 0;
      return true;
    }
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
  if (const json& att = status.value("attitude_deg", json()),
      rates = status.value("rates_dps", json());
      att.is_array() && att.size() == 3 && rates.is_array() && rates.size() == 3 &&
      due(v.next_attitude, r.attitude_hz)) {
    constexpr double kRad = 3.14159265358979323846 / 180.0;
    Attitude m;
    m.time_boot_ms = time_ms;
    m.roll = static_cast<float>(number(att[0]) * kRad);
    m.pitch = static_cast<float>(number(att[1]) * kRad);
    m.yaw = static_cast<float>(std::remainder(number(att[2]) * kRad, 2 * 3.14159265358979323846));
    m.rollspeed = static_cast<float>(number(rates[0]) * kRad);
    m.pitchspeed = static_cast<float>(number(rates[1]) * kRad);
    m.yawspeed = static_cast<float>(number(rates[2]) * kRad);
    emit(i, m);
  }
  mission_telemetry(i, status, now, due(v.next_mission_current, r.mission_current_hz));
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

// ---- the mission protocol ---------------------------------------------------------------

MissionProtocol& Door::mission(std::size_t i) {
  Vehicle& v = vehicle(i);
  if (v.mission) return *v.mission;
  MissionProtocol::Hooks hooks;
  hooks.send = [this, i](const MissionProtocol::Outgoing& m) {
    std::visit([this, i](const auto& message) { emit(i, message); }, m);
  };
  hooks.may_change = [this](const Peer& p) {
    // An upload or a clear is the console's `load`: it needs command authority as `load` does.
    return service_.needs_authority(op(console::Request::load)) ? authority_for(p.sysid, p.compid)
                                                                : std::string();
  };
  hooks.check = [this, i](const Peer& p, const std::vector<PlanItem>& items) {
    check_upload(i, p, items);
  };
  hooks.cleared = [this, i](const Peer& p) {
    Vehicle& cv = vehicle(i);
    cv.cleared = true;
    cv.flying_upload = false;
    cv.uploaded = 0;
    status_text(sysid(i), MavSeverity::kInfo,
                text_of(snapshot_[i], "vehicle") + ": mission cleared by " + p.label() +
                    " (a flight in progress goes on; MISSION_START is refused until an upload)");
  };
  hooks.warn = [this, i](const std::string& text) {
    status_text(sysid(i), MavSeverity::kWarning, text_of(snapshot_[i], "vehicle") + ": " + text);
  };
  v.mission = std::make_unique<MissionProtocol>(std::move(hooks));
  return *v.mission;
}

// The upload as the console's `load` of a .plan (the one loader, compiler/loader: the import,
// the compiler's checks and the gate, against the vehicle's state now).
void Door::check_upload(std::size_t i, const Peer& from, const std::vector<PlanItem>& items) {
  const std::string name = text_of(snapshot_[i], "vehicle");
  const std::string plan = plan_text(items);
  json request = {{"op", op(console::Request::load)},
                  {"vehicle", name},
                  {"file", name + "-mavlink.plan"},
                  {"vcl", plan}};
  if (opt_.log)
    opt_.log("mavlink: system " + std::to_string(from.sysid) + ": mission upload of " +
             std::to_string(items.size()) + " items -> load " + name + "-mavlink.plan");
  std::weak_ptr<Replies> replies = replies_;
  json status = snapshot_[i];
  service_.handle(request, [replies, i, plan, items, status](json reply) {
    auto r = replies.lock();
    if (!r) return;
    std::lock_guard lock(r->mutex);
    r->checks.push_back({i, std::move(reply), plan, items, status});
    if (r->wake) r->wake();
  });
}

std::vector<PlanItem> Door::exported_items(std::size_t i, const std::string& plan,
                                           const std::vector<PlanItem>& items, const json& status) {
  const std::string name = text_of(status, "vehicle");
  profile::VehicleProfile profile = opt_.profile;
  profile.home = opt_.home;
  loader::LoadOptions options(profile);
  const json& p = status.value("position", json::array({0, 0, 0}));
  options.start.x = number(p[0]);
  options.start.y = number(p[1]);
  options.start.z = number(p[2]);
  options.start.heading = number(status.value("heading_deg", json())) * kPi / 180;
  options.start.airborne = number(status.value("altitude_m", json())) > kAirborneM;
  options.start.position_given = true;
  const loader::LoadedMission loaded = loader::load_mission(name + "-mavlink.plan", plan, options);
  std::string why;
  if (loaded.ok) {
    exchange::ExportOptions eo;
    eo.profile = profile;
    eo.start = options.start;
    const auto exported = exchange::export_mission(loaded.program, exchange::Format::kPlan, eo);
    if (exported) {
      auto out = plan_items(exported->text);
      if (out) {
        // Warnings the loader has about the items (a command skipped, a yaw ignored), each
        // naming its item by sequence number.
        std::size_t said = 0;
        for (const exchange::Diagnostic& d : loaded.import_diagnostics) {
          if (d.severity != compiler::Severity::kWarning || said++ >= kMaxItemWarnings) continue;
          status_text(sysid(i), MavSeverity::kWarning,
                      name + ": mission item " +
                          (d.item >= 1 ? std::to_string(d.item - 1) : std::string("-")) + ": " +
                          d.message);
        }
        return *std::move(out);
      }
      why = out.error().message;
    } else {
      why = exported.error().message;
    }
  } else {
    why = loaded.error.empty() ? "the door's load failed" : loaded.error;
  }
  if (opt_.log)
    opt_.log("mavlink: " + name + ": the loaded mission does not export (" + why +
             "); a download gives the items as uploaded");
  return items;
}

void Door::upload_checked(std::size_t i, const json& reply, const std::string& plan,
                          const std::vector<PlanItem>& items, const json& status) {
  MissionProtocol& m = mission(i);
  Vehicle& v = vehicle(i);
  const std::string name = text_of(status, "vehicle");
  if (reply.value("ok", false)) {
    v.cleared = false;
    v.flying_upload = false;  // MISSION_START flies it
    v.uploaded = items.size();
    v.current_seq = 0;
    m.checked(MavMissionResult::kAccepted, exported_items(i, plan, items, status));
    status_text(sysid(i), MavSeverity::kInfo,
                name + ": mission of " + std::to_string(items.size()) +
                    " items loaded; MISSION_START flies it");
    return;
  }
  // The first error that names an item gives the result and the item; else MAV_MISSION_ERROR.
  MavMissionResult result = MavMissionResult::kError;
  std::string text = text_of(reply, "error");
  if (reply.contains("diagnostics") && reply["diagnostics"].is_array()) {
    for (const json& d : reply["diagnostics"]) {
      if (text_of(d, "severity") != "error") continue;
      const std::string message = text_of(d, "message");
      if (d.contains("item") && d["item"].is_number_integer() && d["item"].get<int>() >= 1) {
        const int seq = d["item"].get<int>() - 1;
        const std::uint16_t command = static_cast<std::size_t>(seq) < items.size()
                                          ? items[static_cast<std::size_t>(seq)].command
                                          : 0;
        result = mission_result_for(message);
        text = "item " + std::to_string(seq) + " (" + command_name(command) + "): " + message;
        break;
      }
      if (text.empty()) text = message;
    }
  }
  m.checked(result);
  status_text(sysid(i), MavSeverity::kWarning,
              name + ": mission refused (" + mission_result_name(result) + "): " + text);
}

void Door::set_current(std::size_t i, const MissionSetCurrent& m) {
  Vehicle& v = vehicle(i);
  const std::size_t total = v.uploaded;
  const std::string name = text_of(snapshot_[i], "vehicle");
  if (m.seq >= total) {
    status_text(sysid(i), MavSeverity::kWarning,
                name + ": MISSION_SET_CURRENT " + std::to_string(m.seq) +
                    " refused: the mission has " + std::to_string(total) + " items");
  } else if (m.seq != v.current_seq) {
    // The sequencer flies a verified program from its start; it cannot be moved to an item.
    status_text(sysid(i), MavSeverity::kWarning,
                name + ": MISSION_SET_CURRENT " + std::to_string(m.seq) +
                    " refused: a mission is flown from its first item (upload one that begins "
                    "there)");
  }
  v.next_mission_current = -1;  // MISSION_CURRENT at the next tick, changed or not
  next_due_s_ = now_;
}

// MISSION_CURRENT (the item flown, from the mission line when the vehicle flies the uploaded
// mission, whose line table holds the items) and MISSION_ITEM_REACHED for each item passed.
void Door::mission_telemetry(std::size_t i, const json& status, double, bool due) {
  Vehicle& v = vehicle(i);
  MissionProtocol& m = mission(i);
  const std::size_t total = v.uploaded;
  const std::string state = text_of(status, "state");
  const auto line = static_cast<std::uint32_t>(number(status.value("line", json())));
  const bool flying = v.flying_upload && total > 0;
  std::uint16_t seq = v.current_seq;
  // The line is an item of the upload only while an instruction of an imported program flies:
  // the status then labels it "item N" (compiler::line_label); a dynamic fragment's (NAV_LAND's
  // <land>, a console's vcl) is "line N" of its own.
  const bool of_item =
      text_of(status, "text").find(" item " + std::to_string(line) + ",") != std::string::npos;
  if (flying && line >= 1 && of_item) {
    seq = static_cast<std::uint16_t>(std::min<std::size_t>(line - 1, total - 1));
    // Every item before the one flown now was reached (a short one may fall between snapshots).
    for (std::uint32_t passed = std::max<std::uint32_t>(v.line, 1);
         passed < line && passed <= total; ++passed) {
      MissionItemReached r;
      r.seq = static_cast<std::uint16_t>(passed - 1);
      emit(i, r);
    }
    v.line = std::max(v.line, line);
  }
  const bool over = flying && state == "idle" && v.line >= 1;
  if (over && !v.reached_end) {
    v.reached_end = true;
    MissionItemReached r;
    r.seq = static_cast<std::uint16_t>(std::min<std::size_t>(v.line, total) - 1);
    emit(i, r);
    seq = static_cast<std::uint16_t>(total);  // on the last item, sequence == total
  }
  if (over) seq = static_cast<std::uint16_t>(total);
  const bool changed = seq != v.current_seq;
  v.current_seq = seq;
  if (!due && !changed) return;
  MissionCurrent c;
  c.seq = seq;
  c.total = total == 0 ? UINT16_MAX : static_cast<std::uint16_t>(total);
  MissionState ms = MissionState::kNotStarted;
  if (total == 0)
    ms = MissionState::kNoMission;
  else if (over)
    ms = MissionState::kComplete;
  else if (flying && state == "running")
    ms = MissionState::kActive;
  else if (flying && (state == "paused" || state == "holding"))
    ms = MissionState::kPaused;
  c.mission_state = static_cast<std::uint8_t>(ms);
  c.mission_mode = flying && state == "running" ? 1 : 2;
  c.mission_id = m.mission_id();
  emit(i, c);
}

void Door::tick(double now) {
  now_ = now;
  std::vector<Replies::Ack> acks;
  std::vector<Replies::Check> checks;
  std::vector<json> notices;
  {
    std::lock_guard lock(replies_->mutex);
    acks.swap(replies_->acks);
    checks.swap(replies_->checks);
    notices.swap(replies_->events);
  }
  for (const Replies::Check& c : checks)
    upload_checked(c.vehicle, c.reply, c.plan, c.items, c.status);
  for (const json& e : notices) {
    if (text_of(e, "kind") == "status") continue;
    const std::string text = text_of(e, "text");
    if (text.empty()) continue;
    const std::string about = text_of(e, "vehicle");
    const std::size_t count = std::min<std::size_t>(snapshot_.is_array() ? snapshot_.size() : 0,
                                                    255 - opt_.first_system_id);
    for (std::size_t i = 0; i < count; ++i)
      if (about.empty() || text_of(snapshot_[i], "vehicle") == about)
        status_text(sysid(i), severity_of(e), text);
  }
  for (std::size_t i = 0; i < vehicles_.size(); ++i)
    if (vehicles_[i]->mission) vehicles_[i]->mission->tick(now);
  for (const Replies::Ack& a : acks) {
    ack(a.command, sysid(a.vehicle), a.ok ? MavResult::kAccepted : MavResult::kDenied);
    if (!a.ok)
      status_text(sysid(a.vehicle), MavSeverity::kWarning,
                  command_name(a.command.id) + " refused: " + a.error);
  }
  double next = std::numeric_limits<double>::infinity();
  for (const auto& v : vehicles_)
    if (v->mission) next = std::min(next, v->mission->next_due_s());
  if (now < next_due_s_) {
    next_due_s_ = std::min(next_due_s_, next);
    return;
  }
  next_due_s_ = std::min(now + kSnapshotPeriodS, next);
  snapshot_ = service_.snapshot().value("vehicles", json::array());
  const std::size_t count = std::min<std::size_t>(snapshot_.size(), 255 - opt_.first_system_id);
  for (std::size_t i = 0; i < count; ++i) {
    events(i, snapshot_[i]);
    telemetry(i, snapshot_[i], now);
  }
}

}  // namespace fms::mavlink
