#include "console/service.h"
#include "model/model.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <future>
#include <numbers>
#include <optional>
#include <regex>
#include <stdexcept>

#include "bytecode/bytecode.h"
#include "compiler/compiler.h"
#include "compiler/diagnostics_json.h"
#include "compiler/loader/loader.h"
#include "console/failsafes.h"
#include "peg/flight.h"
#include "report/report.h"
#include "script/script_host.h"

#ifndef FMS_LUA_DIR
#define FMS_LUA_DIR "lua"
#endif

namespace fms::console {

using nlohmann::json;
namespace fs = fms::script;

struct HostService::Slot {
  std::optional<bytecode::Program> loaded;
  std::string loaded_file;
  std::size_t loaded_instructions = 0;
  std::unique_ptr<fs::PolicySlot> policy;
  std::unique_ptr<fs::RewardScript> reward;
  std::unique_ptr<fs::PriorScript> prior;
  // Where `rtl` flies: where the vehicle last took off from the ground, or was spawned.
  std::optional<Eigen::Vector2d> home;
};

namespace {

json fail(const std::string& why) {
  return {{"ok", false}, {"error", why}};
}

// The longest `wait SECONDS`: a day of simulated time.
constexpr double kMaxWaitS = 24 * 3600.0;
// A vehicle is spawned no closer than this to another (the NMPC's collision radius, 3 m).
constexpr double kSpawnClearanceM = 3.0;

std::string fixed(double v, int decimals = 1) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals,
                std::abs(v) < 0.5 * std::pow(10, -decimals) ? 0.0 : v);
  return buf;
}

// Height above the ground from a NED z: 0.0 - z, never -0.0 (which JSON prints as "-0.0" for a
// parked vehicle, whose z is +0.0).
double altitude_m(double z) {
  return 0.0 - z;
}

// A number an operator typed, in a message: fixed() when it is of a sane size, else %g.
std::string number(double v) {
  if (std::abs(v) < 1e6) return fixed(v);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// The fields of a request and the JSON type each must have (docs/link.md). A request with a
// field of the wrong type is refused naming the field, before anything reads it.
std::string bad_field(const json& request) {
  if (!request.is_object()) return "a request must be a JSON object";
  static const std::vector<std::pair<const char*, json::value_t>> kFields = {
      {"op", json::value_t::string},     {"vehicle", json::value_t::string},
      {"name", json::value_t::string},   {"file", json::value_t::string},
      {"vcl", json::value_t::string},    {"vclb_hex", json::value_t::string},
      {"text", json::value_t::string},   {"until", json::value_t::string},
      {"action", json::value_t::string}, {"seconds", json::value_t::number_float},
      {"at", json::value_t::array},      {"args", json::value_t::array}};
  for (const auto& [field, type] : kFields) {
    const auto it = request.find(field);
    if (it == request.end()) continue;
    const bool ok = type == json::value_t::number_float ? it->is_number() : it->type() == type;
    if (ok) continue;
    const char* want = type == json::value_t::string         ? "a string"
                       : type == json::value_t::number_float ? "a number"
                                                             : "an array";
    return "'" + std::string(field) + "' must be " + want + ", not " +
           (it->is_null() ? std::string("null") : std::string("a ") + it->type_name());
  }
  return {};
}

// The compiler's hint for vclc names an option of vclc's; at the console what applies is
// that the vehicle stands on the ground.
std::string console_hint(std::string message) {
  static const std::string kVclcHint =
      " (compile with --airborne for a vehicle already in the air)";
  if (const auto at = message.find(kVclcHint); at != std::string::npos)
    message.replace(at, kVclcHint.size(), " (the vehicle is on the ground: begin with TakeoffTo)");
  return message;
}

// Heading in whole degrees, 0..359 (359.7 is shown as 0, not 360).
double degrees(double rad) {
  double d = std::round(rad * 180.0 / std::numbers::pi);
  d = std::fmod(d, 360.0);
  if (d < 0) d += 360.0;
  return d == 0 ? 0.0 : d;
}

bool flying_state(vm::RunState s) {
  return s == vm::RunState::kRunning;
}

bool done_state(vm::RunState s) {
  return s == vm::RunState::kIdle || s == vm::RunState::kHolding || s == vm::RunState::kEmpty;
}

// The lost-link failsafe's name (the link's), beginning its messages.
const std::string kLostLink = link::kLostLinkFailsafe;

// VCL errors as one line (what the console prints) and in full (source line and caret).
json diagnostics_reply(const std::vector<compiler::Diagnostic>& diagnostics,
                       std::string_view source, const std::string& fallback) {
  std::string line, full;
  json list = json::array();
  std::size_t errors = 0;
  for (compiler::Diagnostic d : diagnostics) {
    if (d.severity != compiler::Severity::kError) continue;
    d.message = console_hint(std::move(d.message));
    ++errors;
    if (line.empty())
      line =
          d.col == 0
              ? compiler::format_diagnostic(d)  // the gate: "file: instruction ..."
                                                // the console prints "error: " before it: said once
              : d.file + ":" + std::to_string(d.line) + ":" + std::to_string(d.col) + ": " +
                    d.message;
    full += compiler::format_diagnostic(d, source) + "\n";
    list.push_back(compiler::diagnostic_json(d));  // the one schema (docs/vcl.md)
  }
  if (line.empty()) line = fallback.empty() ? "rejected" : fallback;
  if (errors > 1) line += " (and " + std::to_string(errors - 1) + " more)";
  json r = fail(line);
  r["diagnostics"] = list;
  if (!full.empty()) r["diagnostics_text"] = full;
  return r;
}

// A mission the loader refused: the first error as one line (what the console prints), all of
// them in full (source line and caret) for an interactive console.
json load_refusal(const loader::LoadedMission& m, const std::string& file) {
  if (compiler::error_count(m.diagnostics) > 0)
    return diagnostics_reply(m.diagnostics, m.source,
                             m.error.empty() ? file + ": rejected" : m.error);
  std::string line, full;
  std::size_t errors = 0;
  json list = json::array();
  for (const exchange::Diagnostic& d : m.import_diagnostics) {
    if (d.severity != compiler::Severity::kError) continue;
    if (errors++ == 0) line = exchange::format_diagnostic(d);
    full += exchange::format_diagnostic(d) + "\n";
    list.push_back(compiler::diagnostic_json(exchange::to_compiler(d)));
  }
  if (errors == 0) return fail(m.error.empty() ? file + ": rejected" : m.error);
  if (errors > 1) line += " (and " + std::to_string(errors - 1) + " more)";
  json r = fail(line);
  r["diagnostics"] = list;
  r["diagnostics_text"] = full;
  return r;
}

std::string from_hex(const std::string& hex, bool& ok) {
  std::string out;
  ok = hex.size() % 2 == 0;
  for (std::size_t i = 0; ok && i < hex.size(); i += 2) {
    const auto v = [](char c) {
      return c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
    };
    const int hi = v(hex[i]), lo = v(hex[i + 1]);
    if (hi < 0 || lo < 0) ok = false;
    out.push_back(static_cast<char>(hi << 4 | lo));
  }
  return out;
}

}  // namespace

HostService::HostService(host::VehicleHost& host, ServiceOptions options)
    : host_(host), opt_(options), recorder_(std::make_unique<report::FlightRecorder>()) {
  host_.add_observer(this);
  worker_ = std::thread([this] { work(); });
  runner_ = std::jthread([this](std::stop_token stop) {
    host::RunOptions run;
    run.speed = opt_.speed;
    run.max_time_s = 1e12;
    run.stop_when_done = false;
    host_.run(run, stop);
  });
  // The vehicles given have joined the world once two ticks are done: from then on every
  // status is a flying vehicle's, not a placeholder.
  {
    std::unique_lock lock(mutex_);
    changed_.wait_for(lock, std::chrono::seconds(30), [this] { return ticks_.load() >= 2; });
  }
  // Their home is where they stand (one that has begun its take-off has set it already).
  for (std::size_t i = 0; i < host_.vehicle_count(); ++i) {
    const vm::Status st = host_.status(i);
    Slot& sl = slot(i);
    std::lock_guard lock(mutex_);
    if (!sl.home && -st.position.z() < 0.3) sl.home = st.position.head<2>();
  }
}

HostService::~HostService() {
  runner_.request_stop();
  if (runner_.joinable()) runner_.join();
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  if (worker_.joinable()) worker_.join();
  host_.remove_observer(this);
}

void HostService::on_event(const host::VehicleHost& host, std::size_t vehicle, const vm::Event& e) {
  {
    std::lock_guard lock(record_mutex_);
    recorder_->on_event(host, vehicle, e);
    Flight& f = flights_[vehicle];
    ++f.events;
    if (e.kind == vm::EventKind::kAborted) f.aborted = true;
  }
  // A take-off from the ground makes that spot the vehicle's home (rtl flies there).
  if (e.kind == vm::EventKind::kModeStarted && e.command == "TakeoffTo" &&
      host.on_ground(vehicle)) {
    const Eigen::Vector2d at = host.status(vehicle).position.head<2>();
    Slot& sl = slot(vehicle);
    std::lock_guard lock(mutex_);
    sl.home = at;
  }
  if (e.kind == vm::EventKind::kFailsafe) {
    // The vehicle is in a failsafe from now on (status says which, and what it does).
    const FailsafeInfo* f = failsafe_of_message(e.message);
    std::lock_guard lock(alert_mutex_);
    alerts_[vehicle] = {f ? f->name : "failsafe", e.t, e.message, f ? f->doing : "holding", {}, {}};
    if (e.message.find("the landing was refused") != std::string::npos) {
      alerts_[vehicle].failed = e.message;
      alerts_[vehicle].doing = "hovering (the landing was refused)";
    }
  }
  json j = event_json(vehicle, e);
  if (e.kind == vm::EventKind::kMissionComplete) {
    // A failsafe's landing has ended the mission: said so, not "mission complete".
    std::lock_guard lock(alert_mutex_);
    const auto it = alerts_.find(vehicle);
    const FailsafeInfo* f = it != alerts_.end() ? failsafe_named(it->second.name) : nullptr;
    if (f && f->lands && it->second.failed.empty()) {
      it->second.doing = "landed at " + fixed(e.t) + " s";
      it->second.land_at.reset();
      j["event"] = kFailsafeLanded;
      j["failsafe"] = f->name;
      j["text"] = "[" + host.name(vehicle) + "] " + fixed(e.t, 2) + " s  " + kFailsafeLanded +
                  " (" + f->name + "): the mission did not complete";
    }
  }
  std::function<void()> wake;
  {
    std::lock_guard lock(mutex_);
    events_.push_back(std::move(j));
    while (events_.size() > opt_.max_events) {
      events_.pop_front();
      ++events_dropped_;
    }
    wake = wake_;
  }
  if (wake) wake();
  changed_.notify_all();
}

void HostService::before_tick(host::VehicleHost& host, double t_s) {
  std::lock_guard lock(peg_mutex_);
  if (peg_) peg_->before_tick(host, t_s);
}

void HostService::on_tick(const host::TickSample& sample) {
  {
    std::lock_guard lock(record_mutex_);
    recorder_->on_tick(sample);
  }
  if (sample.truth) {
    const model::State& x = *sample.truth;
    std::lock_guard lock(attitude_mutex_);
    attitude_[sample.vehicle] = {x[model::kPhi], x[model::kTheta], x[model::kPsi],
                                 x[model::kP],   x[model::kQ],     x[model::kR]};
  }
  std::lock_guard lock(peg_mutex_);
  if (peg_) peg_->on_tick(sample);
}

void HostService::after_tick(const host::VehicleHost& host) {
  time_s_ = host.time_s();
  ++ticks_;
  changed_.notify_all();
}

json HostService::event_json(std::size_t vehicle, const vm::Event& e) const {
  const std::string name = host_.name(vehicle);
  const std::string what = vm::to_string(e.kind);
  std::string text = "[" + name + "] " + fixed(e.t, 2) + " s";
  if (e.line > 0) text += "  line " + std::to_string(e.line);
  if (!e.command.empty()) text += "  " + e.command;
  text += "  " + what;
  if (e.kind == vm::EventKind::kModeFinished) text += ", max error " + fixed(e.max_err_m, 2) + " m";
  if (!e.message.empty()) text += ": " + e.message;
  json j = {{"kind", "event"},      {"vehicle", name},
            {"event", what},        {"t", e.t},
            {"line", e.line},       {"command", e.command},
            {"message", e.message}, {"max_err_m", e.max_err_m},
            {"source", e.source},   {"text", text}};
  if (e.kind == vm::EventKind::kFailsafe) {
    const FailsafeInfo* f = failsafe_of_message(e.message);
    j["failsafe"] = f ? json(f->name) : json(nullptr);
  }
  return j;
}

// {"name", "owner", "since_t", "why", "doing", "failed", "land_in_s"} of the failsafe vehicle i
// is in, or null; `text` gets what status says of it.
json HostService::alert_json(std::size_t i, std::string& text) const {
  std::lock_guard lock(alert_mutex_);
  const auto it = alerts_.find(i);
  if (it == alerts_.end()) return nullptr;
  const Alert& a = it->second;
  const FailsafeInfo* f = failsafe_named(a.name);
  json j = {{"name", a.name},       {"owner", f ? json(f->owner) : json(nullptr)},
            {"since_t", a.since_t}, {"why", a.why},
            {"doing", a.doing},     {"failed", a.failed.empty() ? json(nullptr) : json(a.failed)},
            {"land_in_s", nullptr}};
  text = "; failsafe: " + a.name + " at " + fixed(a.since_t) + " s: " + a.doing;
  if (a.land_at) {
    const double left = std::max(
        0.0, std::chrono::duration<double>(*a.land_at - std::chrono::steady_clock::now()).count());
    j["land_in_s"] = left;
    text += ", landing in " + fixed(left, 0) + " s unless a console takes command";
  }
  if (!a.failed.empty()) text += " (" + a.failed + ")";
  return j;
}

std::string HostService::failsafe_failure(std::size_t vehicle) const {
  std::lock_guard lock(alert_mutex_);
  const auto it = alerts_.find(vehicle);
  if (it == alerts_.end() || it->second.failed.empty()) return {};
  return "the " + it->second.name + " failsafe could not act (" + it->second.failed + "); " +
         it->second.doing;
}

void HostService::clear_alert(std::size_t vehicle) {
  std::lock_guard lock(alert_mutex_);
  alerts_.erase(vehicle);
}

void HostService::failsafe_event(std::size_t i, const std::string& event,
                                 const std::string& message) {
  const vm::Status st = host_.status(i);
  vm::Event e;
  e.kind = vm::EventKind::kFailsafe;
  e.t = time_s_.load();
  e.source = "<failsafe>";
  e.line = st.line;
  e.command = st.command;
  e.message = message;
  if (event == vm::to_string(vm::EventKind::kFailsafe)) {
    // The flight's record has it as the host's own failsafes: its verdict is "failsafe".
    std::lock_guard lock(record_mutex_);
    recorder_->record_event(i, host_.name(i), e, st.position);
    ++flights_[i].events;
  }
  json j = event_json(i, e);
  j["event"] = event;
  j["text"] = "[" + host_.name(i) + "] " + fixed(e.t, 2) + " s  " + event + ": " + message;
  std::function<void()> wake;
  {
    std::lock_guard lock(mutex_);
    events_.push_back(std::move(j));
    while (events_.size() > opt_.max_events) {
      events_.pop_front();
      ++events_dropped_;
    }
    wake = wake_;
  }
  if (wake) wake();
  changed_.notify_all();
}

json HostService::status_json(std::size_t i) const {
  const vm::Status s = host_.status(i);
  const std::string name = host_.name(i);
  const std::string state = vm::to_string(s.state);
  json j = {{"ok", true},
            {"vehicle", name},
            {"state", state},
            {"mode", s.mode},
            {"command", s.command},
            {"line", s.line},
            {"progress", s.progress},
            {"t", s.t},
            {"position", {s.position.x(), s.position.y(), s.position.z()}},
            {"velocity", {s.velocity.x(), s.velocity.y(), s.velocity.z()}},
            {"altitude_m", altitude_m(s.position.z())},
            {"heading_deg", degrees(s.heading)},
            {"queued", s.queued_instructions}};
  {
    // Roll, pitch and yaw (deg) and the body rates p, q, r (deg/s) at the last tick.
    std::lock_guard lock(attitude_mutex_);
    if (const auto it = attitude_.find(i); it != attitude_.end()) {
      const std::array<double, 6>& a = it->second;
      // Signed, not wrapped as a heading is: a roll of -2 deg is -2, not 358.
      const auto deg = [](double rad) { return rad * 180.0 / std::numbers::pi; };
      j["attitude_deg"] = {deg(a[0]), deg(a[1]), deg(a[2])};
      j["rates_dps"] = {deg(a[3]), deg(a[4]), deg(a[5])};
    }
  }
  std::string failsafe_text;
  json alert = alert_json(i, failsafe_text);
  j["failsafe"] = alert.is_null() ? json("none") : alert["name"];
  j["failsafe_state"] = std::move(alert);
  std::string text = name + ": " + state;
  if (*s.mode) text += " " + std::string(s.mode);
  if (*s.command && s.line > 0)
    text += " (" + std::string(s.command) + " " +
            compiler::line_label(s.source ? *s.source : "", s.line) + ", " +
            std::to_string(static_cast<int>(s.progress * 100 + 0.5)) + "%)";
  text += ", N " + fixed(s.position.x()) + " E " + fixed(s.position.y()) + " alt " +
          fixed(altitude_m(s.position.z())) + " m, heading " + fixed(degrees(s.heading), 0) +
          " deg, " + std::to_string(s.queued_instructions) + " queued";
  text += ", t " + fixed(s.t) + " s" + failsafe_text;
  if (json verdict = verdict_json(i, s); !verdict.is_null()) {
    text += "; verdict: " + verdict["text"].get<std::string>();
    j["verdict"] = std::move(verdict);
  }
  j["text"] = text;
  return j;
}

// Once the vehicle is done (idle, or holding after an abort or a failsafe, nothing queued), the
// verdict on what it flew since its last `run`: {"outcome", "deviation", "worst_waypoint",
// "cross_track", "text"}; null while it flies or before it has flown a mode.
json HostService::verdict_json(std::size_t i, const vm::Status& s) const {
  if (!done_state(s.state) || s.queued_instructions != 0) return nullptr;
  std::lock_guard lock(record_mutex_);
  const std::vector<report::VehicleRecord>& records = recorder_->vehicles();
  if (i >= records.size() || records[i].modes.empty()) return nullptr;
  Flight& f = flights_[i];
  if (f.judged != f.events || f.verdict.is_null()) {
    const report::VehicleRecord& v = records[i];
    json path = report::judge_path(v, host_.profile(i));
    const bool failsafe = !v.failsafe.empty();
    const bool completed = s.state == vm::RunState::kIdle && !failsafe && !f.aborted;
    const std::string outcome =
        report::flight_outcome(completed, true, failsafe, path["deviated"].get<bool>());
    const bool deviated = outcome == "deviated";
    f.verdict = {{"outcome", outcome},
                 {"deviation", deviated ? path["deviation"] : json(nullptr)},
                 {"worst_waypoint", path["worst_waypoint"]},
                 {"cross_track", path["cross_track"]},
                 {"text", outcome + ": " +
                              (deviated ? path["deviation"].get<std::string>()
                                        : report::describe_path(path))}};
    f.judged = f.events;
  }
  return f.verdict;
}

const std::vector<std::string>& HostService::ops() {
  static const std::vector<std::string> kOps = [] {
    std::vector<std::string> ops;
    for (const RequestInfo& r : request_table())
      if (info(r.command).door == Door::kService) ops.emplace_back(r.op);
    return ops;
  }();
  return kOps;
}

bool HostService::needs_authority(const std::string& op) const {
  return console::needs_authority(op);
}

json HostService::snapshot() {
  json vehicles = json::array();
  for (std::size_t i = 0; i < host_.vehicle_count(); ++i) vehicles.push_back(status_json(i));
  for (json& v : vehicles) v.erase("ok");
  return {{"kind", "status"}, {"t", time_s_.load()}, {"vehicles", vehicles}};
}

std::vector<json> HostService::take_events() {
  std::lock_guard lock(mutex_);
  std::vector<json> out(std::make_move_iterator(events_.begin()),
                        std::make_move_iterator(events_.end()));
  events_.clear();
  return out;
}

void HostService::set_wake(std::function<void()> wake) {
  std::lock_guard lock(mutex_);
  wake_ = std::move(wake);
}

// The lost-link failsafe (docs/link.md, "Lost command link: the failsafe"), lost_link in
// console/failsafes.h: every vehicle flying a mission pauses; every one in the air is in the
// failsafe, which lands it unless a console takes command first.
link::FailsafeReport HostService::on_command_link_lost(const std::string& why,
                                                       double land_after_s) {
  const auto land_at =
      std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::nanoseconds>(
                                             std::chrono::duration<double>(land_after_s));
  for (std::size_t i = 0; i < host_.vehicle_count(); ++i) {
    const vm::Status s = host_.status(i);
    const bool flying = flying_state(s.state);
    if (!flying && -s.position.z() < 0.3) continue;  // on the ground, nothing to fly
    if (flying) host_.pause(i);
    {
      std::lock_guard lock(alert_mutex_);
      alerts_[i] = {kLostLink, time_s_.load(), "command link lost: " + why, "hovering",
                    {},        land_at};
    }
    failsafe_event(i, vm::to_string(vm::EventKind::kFailsafe),
                   kLostLink + ": command link lost (" + why + "): hovering; landing in " +
                       fixed(land_after_s, 0) + " s unless a console takes command");
  }
  return {};
}

link::FailsafeReport HostService::on_failsafe_timeout() {
  std::string failures;  // "uav1: why; uav2: why"
  for (std::size_t i = 0; i < host_.vehicle_count(); ++i) {
    const vm::Status s = host_.status(i);
    if (-s.position.z() < 0.3) continue;  // on the ground already
    // The rest of the mission (suspended by the pause) gives way to a Land, flown at once.
    const host::CommandResult cr =
        opt_.failsafe_land ? opt_.failsafe_land(i)
                           : host_.submit_vcl(i, "Land", vm::Placement::kReplaceRest, "<failsafe>");
    const std::string error = cr.ok ? std::string() : cr.error.empty() ? "refused" : cr.error;
    {
      std::lock_guard lock(alert_mutex_);
      Alert& a = alerts_[i];
      if (a.name.empty()) a = {kLostLink, time_s_.load(), "command link lost", "", {}, {}};
      a.land_at.reset();
      a.doing = cr.ok ? "landing" : "hovering";
      if (!cr.ok) a.failed = "the landing failed: " + error;
    }
    if (!cr.ok) {
      // The failsafe cannot act: said so, in the status, the events and the server's report.
      failures += (failures.empty() ? "" : "; ") + host_.name(i) + ": " + error;
      failsafe_event(
          i, kFailsafeFailed,
          kLostLink + ": no console took command, and the landing failed: " + error + "; hovering");
      continue;
    }
    if (s.state == vm::RunState::kPaused) host_.resume(i);
    failsafe_event(i, kFailsafeLanding, kLostLink + ": no console took command: landing");
  }
  if (!failures.empty()) return fms::fail(failures);
  return {};
}

void HostService::on_failsafe_called_off(const std::string& who) {
  std::vector<std::size_t> called_off;
  {
    std::lock_guard lock(alert_mutex_);
    for (auto it = alerts_.begin(); it != alerts_.end();) {
      if (it->second.name == kLostLink && it->second.land_at) {
        called_off.push_back(it->first);
        it = alerts_.erase(it);
      } else {
        ++it;
      }
    }
  }
  for (const std::size_t i : called_off)
    failsafe_event(i, kFailsafeCalledOff,
                   kLostLink + ": " + who + "; holding" +
                       (host_.status(i).state == vm::RunState::kPaused
                            ? std::string(" (paused: 'resume' continues)")
                            : std::string()));
}

Result<std::size_t> HostService::vehicle_index(const json& request) const {
  const std::string name = request.value("vehicle", std::string());
  if (name.empty()) return fms::fail("no vehicle given");
  const std::optional<std::size_t> i = host_.find(name);
  if (!i) return fms::fail("no vehicle '" + name + "'");
  return *i;
}

HostService::Slot& HostService::slot(std::size_t vehicle) {
  std::lock_guard lock(mutex_);
  auto& s = slots_[vehicle];
  if (!s) s = std::make_unique<Slot>();
  return *s;
}

void HostService::answer_when_applied(std::function<json()> reply, link::Respond respond) {
  // A command is applied at the start of the vehicle's next tick; the tick in progress when
  // it was issued may have begun before it. Two completed ticks later it has been applied.
  const std::uint64_t applied_at = ticks_.load() + 2;
  wait_for([this, applied_at] { return ticks_.load() >= applied_at; }, std::move(reply), 60,
           "the host did not apply the command within 60 s", std::move(respond));
}

void HostService::wait_for(std::function<bool()> ready, std::function<json()> reply, double limit_s,
                           std::string timeout_error, link::Respond respond) {
  {
    std::lock_guard lock(mutex_);
    waiters_.push_back({std::move(ready), std::move(reply), time_s_.load() + limit_s,
                        std::move(timeout_error), std::move(respond)});
  }
  changed_.notify_all();
}

void HostService::work() {
  std::unique_lock lock(mutex_);
  while (!stopping_) {
    changed_.wait_for(lock, std::chrono::milliseconds(50));
    std::vector<Waiter> due;
    for (auto it = waiters_.begin(); it != waiters_.end();) {
      if (it->ready() || time_s_.load() >= it->give_up_at_s) {
        due.push_back(std::move(*it));
        it = waiters_.erase(it);
      } else {
        ++it;
      }
    }
    if (due.empty()) continue;
    lock.unlock();
    for (Waiter& w : due) w.respond(w.ready() ? w.reply() : fail(w.timeout_error));
    lock.lock();
  }
  for (Waiter& w : waiters_) w.respond(fail("the vehicle host stopped"));
  waiters_.clear();
}

void HostService::handle(const json& request, link::Respond respond) {
  json r;
  try {
    if (const std::string bad = bad_field(request); !bad.empty()) {
      const std::string op =
          request.is_object() && request.contains("op") && request["op"].is_string()
              ? request["op"].get<std::string>() + ": "
              : std::string();
      respond(fail(op + bad));
      return;
    }
    r = dispatch(request, respond);
  } catch (const std::exception& e) {
    r = fail(std::string("internal error: ") + e.what());
  }
  if (!r.is_null()) respond(std::move(r));
}

json HostService::call(const json& request) {
  auto promise = std::make_shared<std::promise<json>>();
  std::future<json> reply = promise->get_future();
  handle(request, [promise](json j) { promise->set_value(std::move(j)); });
  return reply.get();
}

// --- the requests: one handler each (console/commands.h) ----------------------------------------

struct HostService::Call {
  const json& request;
  link::Respond& respond;
  std::size_t i = 0;  // the vehicle, for a request that targets one
  std::string name;   // its name
};

// Returns the reply, or null when `respond` was handed on to answer later.
json HostService::dispatch(const json& request, link::Respond& respond) {
  const std::string op = request.value("op", std::string());
  // An op answered here is in the command table (and documented in docs/link.md).
  const RequestInfo* r = find_request(op);
  if (!r) return fail("unknown command '" + op + "'");
  Call call{request, respond, 0, {}};
  if (r->target == Target::kVehicle) {
    const Result<std::size_t> i = vehicle_index(request);
    if (!i) return fail(i.error().text());
    call.i = *i;
    call.name = host_.name(call.i);
  }
  using Handler = json (HostService::*)(Call&);
  static constexpr Handler kHandlers[] = {
#define FMS_SERVICE_HANDLER(op, ...) &HostService::serve_##op,
      FMS_CONSOLE_REQUESTS(FMS_SERVICE_HANDLER)
#undef FMS_SERVICE_HANDLER
  };
  return (this->*kHandlers[static_cast<std::size_t>(r->request)])(call);
}

// The status reply of vehicle i, its text saying first what was done: "uav1: paused -- ...".
std::function<json()> HostService::status_reply(std::size_t i, std::string prefix) {
  return [this, i, prefix] {
    json j = status_json(i);
    const std::string text = j["text"];
    const std::string own = j["vehicle"].get<std::string>() + ": ";
    j["text"] = prefix + " -- " + (text.starts_with(own) ? text.substr(own.size()) : text);
    return j;
  };
}

// Answers with the vehicle's status once the command issued has been applied.
json HostService::applied(Call& c, const std::string& what) {
  answer_when_applied(status_reply(c.i, c.name + ": " + what), std::move(c.respond));
  return nullptr;
}

json HostService::serve_vehicles(Call&) {
  json list = json::array();
  std::string text;
  for (std::size_t i = 0; i < host_.vehicle_count(); ++i) {
    const vm::Status s = host_.status(i);
    list.push_back({{"name", host_.name(i)}, {"state", vm::to_string(s.state)}, {"mode", s.mode}});
    text += (text.empty() ? "" : "; ") + host_.name(i) + " " + vm::to_string(s.state) +
            (*s.mode ? " " + std::string(s.mode) : "");
  }
  return {{"ok", true}, {"vehicles", list}, {"text", text.empty() ? "no vehicles" : text}};
}

json HostService::serve_spawn(Call& c) {
  const std::string name = c.request.value("name", std::string());
  static const std::regex kName("[A-Za-z][A-Za-z0-9_-]{0,31}");
  if (!std::regex_match(name, kName))
    return fail("spawn: '" + name +
                "' is not a vehicle name (a letter, then letters, digits, _ or -; at most 32)");
  if (host_.find(name)) return fail("spawn: there is a vehicle '" + name + "' already");
  host::VehicleSpec spec;
  spec.name = name;
  const json at = c.request.value("at", json::array({0.0, 0.0}));
  if (!at.is_array() || at.size() != 2 || !at[0].is_number() || !at[1].is_number())
    return fail("spawn: 'at' must be [north, east]");
  spec.start = {at[0].get<double>(), at[1].get<double>()};
  const std::string where = number(spec.start.x()) + "," + number(spec.start.y());
  // On the ground inside the fence, and clear of every other vehicle.
  const profile::Geofence& fence = spec.profile.geofence;
  if (!spec.start.allFinite() || spec.start.x() < fence.x_min_m || spec.start.x() > fence.x_max_m ||
      spec.start.y() < fence.y_min_m || spec.start.y() > fence.y_max_m)
    return fail("spawn: " + where + " is outside the geofence (north " + number(fence.x_min_m) +
                " to " + number(fence.x_max_m) + " m, east " + number(fence.y_min_m) + " to " +
                number(fence.y_max_m) + " m)");
  for (std::size_t j = 0; j < host_.vehicle_count(); ++j) {
    const Eigen::Vector3d other = host_.status(j).position;
    const double d = (other - Eigen::Vector3d(spec.start.x(), spec.start.y(), 0.0)).norm();
    if (d < kSpawnClearanceM)
      return fail("spawn: " + where + " is " + fixed(d) + " m from " + host_.name(j) +
                  "; a vehicle is spawned at least " + fixed(kSpawnClearanceM) +
                  " m from the others");
  }
  const Eigen::Vector2d home = spec.start;
  const Result<std::size_t> added = host_.add_vehicle(std::move(spec));
  if (!added) return fail("spawn: " + added.error().text());
  const std::size_t index = *added;
  {
    Slot& sl = slot(index);
    std::lock_guard lock(mutex_);
    sl.home = home;
  }
  answer_when_applied(
      [name, where] {
        return json{{"ok", true},
                    {"vehicle", name},
                    {"text", "spawned " + name + " on the ground at " + where}};
      },
      std::move(c.respond));
  return nullptr;
}

json HostService::serve_status(Call& c) {
  return status_json(c.i);
}

std::optional<Eigen::Vector2d> HostService::home_of(std::size_t i) {
  std::lock_guard lock(mutex_);
  const auto it = slots_.find(i);
  if (it == slots_.end() || !it->second) return std::nullopt;
  return it->second->home;
}

json HostService::serve_home(Call& c) {
  const std::optional<Eigen::Vector2d> home = home_of(c.i);
  if (!home) return fail(c.name + ": no home yet (it is set where the vehicle takes off)");
  return {{"ok", true},
          {"vehicle", c.name},
          {"home", {home->x(), home->y()}},
          {"text", c.name + ": home N " + fixed(home->x()) + " E " + fixed(home->y())}};
}

// Return to launch: a stop-over FlyTo home at the cruise speed and the altitude flown now (at
// least the floor), then Land; it replaces the rest of the mission, through the gate.
json HostService::serve_rtl(Call& c) {
  const std::optional<Eigen::Vector2d> home = home_of(c.i);
  if (!home) return fail(c.name + ": no home yet (it is set where the vehicle takes off)");
  const std::string where = "N " + fixed(home->x()) + " E " + fixed(home->y());
  const vm::Status st = host_.status(c.i);
  if (-st.position.z() < 0.3)
    return fail(c.name + ": on the ground ('rtl' brings a vehicle in the air home)");
  const double z = std::min(st.position.z(), -host_.profile(c.i).floor_m);
  char text[160];
  if ((st.position.head<2>() - *home).norm() < 1.0)
    std::snprintf(text, sizeof text, "Land");
  else
    std::snprintf(text, sizeof text, "FlyTo (%.3f, %.3f, %.3f) abs stopover; Land", home->x(),
                  home->y(), z);
  const host::CommandResult cr = host_.submit_vcl(c.i, text, vm::Placement::kReplaceRest, "<rtl>");
  if (!cr.ok) return diagnostics_reply(cr.diagnostics, text, c.name + ": " + cr.error);
  clear_alert(c.i);  // the operator has the vehicle again: out of its failsafe
  if (st.state == vm::RunState::kPaused) host_.resume(c.i);
  return applied(c, "returning home to " + where + ", then landing");
}

json HostService::serve_load(Call& c) {
  const json& request = c.request;
  const std::string file = request.value("file", std::string("<console>"));
  if (!request.contains("vcl") && !request.contains("vclb_hex"))
    return fail(
        "load: the request carries no mission: give 'vcl' (the file's text) or "
        "'vclb_hex' (its bytes in hex)");
  // The file's contents, read by the console where the operator is: the server opens no path.
  // Either field carries any kind of file; the loader tells what it is.
  std::string contents;
  if (request.contains("vclb_hex")) {
    bool ok = false;
    contents = from_hex(request.value("vclb_hex", std::string()), ok);
    if (!ok) return fail(file + ": vclb_hex is not hex");
  } else {
    contents = request.value("vcl", std::string());
  }
  // The loader of every door (compiler/loader): the file's kind from its name and its bytes,
  // its checks against the vehicle's profile and its state now, the same refusals.
  loader::LoadOptions options(host_.profile(c.i));
  const vm::Status s = host_.status(c.i);
  options.start.x = s.position.x();
  options.start.y = s.position.y();
  options.start.z = s.position.z();
  options.start.heading = s.heading;
  options.start.airborne = -s.position.z() > 0.3;
  options.start.position_given = true;
  loader::LoadedMission loaded = loader::load_mission(file, contents, options);
  if (!loaded.ok) return load_refusal(loaded, file);
  bytecode::Program program = std::move(loaded.program);
  Slot& sl = slot(c.i);
  const std::size_t n = program.code.size();
  sl.loaded = std::move(program);
  sl.loaded_file = file;
  sl.loaded_instructions = n;
  return {{"ok", true},
          {"vehicle", c.name},
          {"file", file},
          {"instructions", n},
          {"text", c.name + ": loaded " + file + " (" + std::to_string(n) +
                       " instructions); 'run' flies it"}};
}

json HostService::serve_run(Call& c) {
  Slot& sl = slot(c.i);
  if (!sl.loaded) return fail(c.name + ": nothing loaded ('load FILE' first)");
  {
    // The verdict judges this mission alone: its record starts now.
    std::lock_guard lock(record_mutex_);
    recorder_->clear(c.i);
    flights_[c.i] = Flight{};
  }
  const host::CommandResult cr = host_.load(c.i, *sl.loaded);
  if (!cr.ok) return fail(c.name + ": " + cr.error);
  clear_alert(c.i);
  return applied(c, "running " + sl.loaded_file);
}

json HostService::serve_pause(Call& c) {
  const vm::RunState state = host_.status(c.i).state;
  if (state != vm::RunState::kRunning)
    return fail(c.name + ": not flying a mission (it is " + vm::to_string(state) + ")");
  host_.pause(c.i);
  clear_alert(c.i);
  return applied(c, "paused");
}

json HostService::serve_resume(Call& c) {
  const vm::RunState state = host_.status(c.i).state;
  if (state != vm::RunState::kPaused)
    return fail(c.name + ": not paused (it is " + vm::to_string(state) + ")");
  host_.resume(c.i);
  clear_alert(c.i);
  return applied(c, "resumed");
}

json HostService::serve_abort(Call& c) {
  host_.abort(c.i);
  clear_alert(c.i);
  return applied(c, "aborted");
}

json HostService::serve_land(Call& c) {
  const vm::Status s = host_.status(c.i);
  if (-s.position.z() < 0.3) return fail(c.name + ": on the ground already");
  const host::CommandResult cr =
      host_.submit_vcl(c.i, "Land", vm::Placement::kReplaceRest, "<land>");
  if (!cr.ok) return diagnostics_reply(cr.diagnostics, "Land", c.name + ": " + cr.error);
  clear_alert(c.i);
  if (s.state == vm::RunState::kPaused) host_.resume(c.i);
  return applied(c, "landing");
}

// vcl, insert, replace: dynamic VCL, compiled against the vehicle's state now.
json HostService::queue_fragment(Call& c, vm::Placement placement, const std::string& how) {
  const std::string op = c.request.value("op", std::string());
  const std::string text = c.request.value("text", std::string());
  {
    // A fragment with no command (`vcl ;`, a comment) would queue nothing: said so, not
    // answered as queued.
    compiler::CompileOptions probe;
    probe.file_name = "<" + op + ">";
    probe.fragment = true;
    probe.start.airborne = true;
    probe.threads = 1;
    const compiler::CompileResult pr = compiler::compile(text, probe);
    if (pr.ok && pr.program.code.empty())
      return fail(c.name + ": nothing to queue: '" + text + "' holds no flight command");
  }
  const host::CommandResult cr = host_.submit_vcl(c.i, text, placement, "<" + op + ">");
  if (!cr.ok) return diagnostics_reply(cr.diagnostics, text, c.name + ": " + cr.error);
  clear_alert(c.i);
  return applied(c, how);
}

json HostService::serve_vcl(Call& c) {
  return queue_fragment(c, vm::Placement::kAppend, "appended");
}

json HostService::serve_insert(Call& c) {
  return queue_fragment(c, vm::Placement::kInsertNext, "inserted next");
}

json HostService::serve_replace(Call& c) {
  return queue_fragment(c, vm::Placement::kReplaceRest, "replaced the rest");
}

json HostService::serve_wait(Call& c) {
  const std::size_t i = c.i;
  if (c.request.contains("seconds")) {
    const double s = c.request.value("seconds", 0.0);
    if (!(s > 0)) return fail("wait: SECONDS must be positive");
    if (s > kMaxWaitS)
      return fail("wait: at most " + fixed(kMaxWaitS, 0) +
                  " s (24 h) of simulated time at once, not " + number(s) +
                  " s ('wait done' waits until the mission is over)");
    const double until = time_s_.load() + s;
    wait_for([this, until] { return time_s_.load() >= until; },
             status_reply(i, c.name + ": waited " + fixed(s) + " s"), s + 1,
             "wait: the host stopped", std::move(c.respond));
    return nullptr;
  }
  if (c.request.value("until", std::string()) != "done")
    return fail("wait: give 'done' or SECONDS");
  // Done: the mission has run out (idle), or an abort or failsafe holds the vehicle, and
  // nothing is queued. A failsafe that could not act ends the wait too, as a failure: the
  // vehicle will not get done by itself (a script stops there, exit status 1).
  const std::string name = c.name;
  wait_for(
      [this, i] {
        const vm::Status s = host_.status(i);
        return (done_state(s.state) && s.queued_instructions == 0) || !failsafe_failure(i).empty();
      },
      [this, i, name, done = status_reply(i, name + ": done")] {
        const std::string failure = failsafe_failure(i);
        return failure.empty() ? done() : fail(name + ": not done: " + failure);
      },
      opt_.max_wait_s, c.name + ": not done after " + fixed(opt_.max_wait_s, 0) + " s of waiting",
      std::move(c.respond));
  return nullptr;
}

namespace {

// A script's fms.vcl text is compiled and checked as a fragment; nothing acts on a policy until
// a planner runs it.
fs::HostHooks script_hooks() {
  fs::HostHooks hooks;
  hooks.vcl_check = [](std::string_view text) {
    compiler::CompileOptions options;
    options.file_name = "fms.vcl";
    options.start.airborne = true;
    options.fragment = true;
    options.threads = 1;
    const compiler::CompileResult r = compiler::compile(text, options);
    for (const compiler::Diagnostic& d : r.diagnostics)
      if (d.severity == compiler::Severity::kError)
        throw std::runtime_error(std::to_string(d.line) + ":" + std::to_string(d.col) +
                                 ": error: " + d.message);
  };
  return hooks;
}

fs::Source script_source(const json& request) {
  return {request.value("file", std::string("<console>")), request.value("text", std::string())};
}

// reward and prior: the script loaded into `into`, or the script's error.
template <class Script>
json load_script(std::unique_ptr<Script>& into, const json& request, const std::string& vehicle,
                 const std::string& kind) {
  const fs::Source source = script_source(request);
  Result<std::unique_ptr<Script>> loaded = Script::load(source, {}, {}, script_hooks());
  if (!loaded) return fail(loaded.error().text());
  into = std::move(*loaded);
  return {{"ok", true},
          {"vehicle", vehicle},
          {kind, into->name()},
          {"text", vehicle + ": " + kind + " '" + into->name() + "' from " + source.file}};
}

}  // namespace

json HostService::serve_policy(Call& c) {
  Slot& sl = slot(c.i);
  const std::string& name = c.name;
  const std::string action = c.request.value("action", std::string());
  if (!sl.policy) sl.policy = std::make_unique<fs::PolicySlot>(fs::Limits{}, script_hooks());
  const std::string running = sl.policy->running_name();
  if (action == "load" || action == "swap") {
    if (action == "load" && !running.empty())
      return fail(name + ": policy '" + running + "' is running ('policy swap FILE' replaces it)");
    if (action == "swap" && running.empty())
      return fail(name + ": no policy is running ('policy load FILE' first)");
    if (const Result<> swapped = sl.policy->swap(script_source(c.request)); !swapped)
      return fail(swapped.error().text());
  } else if (action == "rollback") {
    if (!sl.policy->rollback()) return fail(name + ": no previous policy to roll back to");
  } else if (action != "show") {
    return fail("policy: unknown action '" + action + "'");
  }
  const std::string now = sl.policy->running_name(), before = sl.policy->previous_name();
  std::string text = name + ": policy " + (now.empty() ? "none" : "'" + now + "'");
  if (!before.empty()) text += ", previous '" + before + "'";
  text += ", generation " + std::to_string(sl.policy->generation());
  if (action == "show") {
    text += "; reward " + (sl.reward ? "'" + sl.reward->name() + "'" : std::string("none"));
    text += ", prior " + (sl.prior ? "'" + sl.prior->name() + "'" : std::string("none"));
  }
  return {{"ok", true},
          {"vehicle", name},
          {"policy", now.empty() ? json() : json(now)},
          {"previous", before.empty() ? json() : json(before)},
          {"generation", sl.policy->generation()},
          {"reward", sl.reward ? json(sl.reward->name()) : json()},
          {"prior", sl.prior ? json(sl.prior->name()) : json()},
          {"text", text}};
}

json HostService::serve_reward(Call& c) {
  return load_script(slot(c.i).reward, c.request, c.name, "reward");
}

json HostService::serve_prior(Call& c) {
  return load_script(slot(c.i).prior, c.request, c.name, "prior");
}

// take and release are the link's (its server answers them); in this process no link is in
// between, and this console always commands.
json HostService::serve_take(Call&) {
  return {{"ok", true}, {"commander", true}, {"text", "in-process: this console always commands"}};
}

json HostService::serve_release(Call& c) {
  return serve_take(c);
}

// --- the pursuit-evasion game (runtime/peg/flight.h) -------------------------------------------

namespace {

// Each pursuer decides with its vehicle's own policy slot when that runs a policy (so `policy
// swap` and `policy rollback` act at the next decision), else with the game's --policy.
class SlotDecider : public peg::Decider {
 public:
  SlotDecider(std::unique_ptr<peg::Decider> fallback, std::vector<fs::PolicySlot*> slots)
      : fallback_(std::move(fallback)), slots_(std::move(slots)) {}
  void start() override { fallback_->start(); }
  peg::Action decide(const peg::PlannerView& view, const peg::Uniform01& uniform) override {
    fs::PolicySlot* slot = slots_.at(static_cast<std::size_t>(view.acting_pursuer));
    if (slot && !slot->running_name().empty()) return slot->act(view, uniform).action;
    return fallback_->decide(view, uniform);
  }
  bool reward(int n, int t, std::span<double> out) override { return fallback_->reward(n, t, out); }

 private:
  std::unique_ptr<peg::Decider> fallback_;
  std::vector<fs::PolicySlot*> slots_;
};

}  // namespace

json HostService::peg_reply(const std::string& prefix) {
  std::lock_guard lock(peg_mutex_);
  if (!peg_)
    return {{"ok", true}, {"peg", json()}, {"text", prefix + "no game ('peg start' begins one)"}};
  json j = {{"ok", true}, {"peg", peg::flight_json(*peg_)}};
  j["text"] = prefix + peg::flight_text(*peg_);
  return j;
}

json HostService::serve_peg_status(Call&) {
  return peg_reply("peg: ");
}

// Until the game is over.
json HostService::serve_peg_wait(Call& c) {
  {
    std::lock_guard lock(peg_mutex_);
    if (!peg_) return fail("peg: no game ('peg start' begins one)");
  }
  wait_for(
      [this] {
        std::lock_guard lock(peg_mutex_);
        return !peg_ || peg_->finished();
      },
      [this] { return peg_reply("peg: "); }, opt_.max_wait_s,
      "peg: the game is not over after " + fixed(opt_.max_wait_s, 0) + " s of waiting",
      std::move(c.respond));
  return nullptr;
}

json HostService::serve_peg_stop(Call& c) {
  {
    std::lock_guard lock(peg_mutex_);
    if (!peg_ || peg_->finished()) return fail("peg: no game is running");
    peg_->stop(host_, "stopped by the operator");
  }
  answer_when_applied([this] { return peg_reply("peg: "); }, std::move(c.respond));
  return nullptr;
}

// peg_start {args: [game flags]}. The pursuers are the host's first vehicles; missing ones are
// spawned on the start cells the seed draws. The game flies its legs from the host's control
// thread (before_tick).
json HostService::serve_peg_start(Call& call) {
  const json& request = call.request;
  {
    std::lock_guard lock(peg_mutex_);
    if (peg_ && !peg_->finished()) return fail("peg: a game is running ('peg stop' ends it)");
  }
  std::vector<std::string> args;
  for (const json& a : request.value("args", json::array())) {
    if (!a.is_string()) return fail("peg start: the arguments must be strings");
    args.push_back(a.get<std::string>());
  }
  // The files the flags name (--policy, --params, --reward, --prior), read by the console where
  // the operator is: {"policy": {"file": NAME, "text": TEXT}, ...}. The server opens no path a
  // request names; a flag whose file was not sent is refused.
  peg::FlagFiles files;
  const json sent = request.value("files", json::object());
  if (!sent.is_object()) return fail("peg start: 'files' must be an object");
  for (const auto& [kind, f] : sent.items()) {
    if (!f.is_object() || !f.contains("file") || !f["file"].is_string() || !f.contains("text") ||
        !f["text"].is_string())
      return fail("peg start: files." + kind + " must be {\"file\": NAME, \"text\": TEXT}");
    files[kind] = {f["file"].get<std::string>(), f["text"].get<std::string>()};
  }
  peg::FlightArgs fa;
  std::unique_ptr<peg::FlightGame> game;
  std::string spawned;
  std::vector<std::size_t> vehicles;
  std::string own_policies;
  std::string other_game;
  try {
    fa = peg::parse_flight_args(args, opt_.lua_dir.empty() ? FMS_LUA_DIR : opt_.lua_dir, false,
                                &files);
    const peg::GameConfig& g = fa.settings.game;
    if (fa.params_text)
      other_game = peg::param_text_game_differences(fa.params_file, *fa.params_text, g);
    const std::vector<double> prior = peg::script_prior(fa.scripts, g.grid);
    const peg::DeciderFactory factory = peg::script_factory(fa.scripts);
    const auto k = static_cast<std::size_t>(g.pursuers);
    for (std::size_t i = 0; i < std::min(k, host_.vehicle_count()); ++i) vehicles.push_back(i);
    // Where the missing pursuers stand: their start cells as the seed draws them.
    const std::vector<peg::Cell> start = peg::FlightGame::start_cells(g, fa.settings.seed, prior);
    // A spawned pursuer stands on its drawn start cell, or the nearest cell no pursuer is on.
    std::vector<peg::Cell> taken;
    for (const std::size_t v : vehicles)
      taken.push_back(peg::cell_below(fa.settings, host_.status(v).position.head<2>()));
    const auto is_taken = [&](peg::Cell c) {
      return std::find(taken.begin(), taken.end(), c) != taken.end();
    };
    for (std::size_t p = vehicles.size(); p < k; ++p) {
      peg::Cell cell = start[p];
      for (int r = 1; is_taken(cell) && r < g.grid; ++r)
        for (int dy = -r; dy <= r && is_taken(cell); ++dy)
          for (int dx = -r; dx <= r && is_taken(cell); ++dx) {
            const peg::Cell c{start[p].x + dx, start[p].y + dy};
            if (c.x >= 1 && c.y >= 1 && c.x <= g.grid && c.y <= g.grid && !is_taken(c)) cell = c;
          }
      taken.push_back(cell);
      std::string name;
      for (std::size_t n = host_.vehicle_count() + 1; name.empty() || host_.find(name); ++n)
        name = "uav" + std::to_string(n);
      host::VehicleSpec spec;
      spec.name = name;
      spec.start = peg::cell_centre(fa.settings, cell);
      const Eigen::Vector2d at = spec.start;
      const Result<std::size_t> added = host_.add_vehicle(std::move(spec));
      if (!added) return fail("peg start: " + added.error().text());
      vehicles.push_back(*added);
      spawned +=
          (spawned.empty() ? "" : ", ") + name + " at " + fixed(at.x()) + "," + fixed(at.y());
    }
    std::vector<fs::PolicySlot*> slots;
    for (const std::size_t v : vehicles) {
      fs::PolicySlot* own = slot(v).policy.get();
      slots.push_back(own && !own->running_name().empty() ? own : nullptr);
      if (slots.back())
        own_policies += (own_policies.empty() ? "; " : ", ") + host_.name(v) +
                        " flies its policy '" + own->running_name() + "'";
    }
    game = std::make_unique<peg::FlightGame>(
        fa.settings, std::make_unique<SlotDecider>(factory(), std::move(slots)), vehicles, prior);
  } catch (const peg::FlightUsageError& e) {
    return fail(std::string("peg start: ") + e.what() + " ('help peg' lists the flags)");
  } catch (const fs::ScriptError& e) {
    return fail("peg start: " + e.location());
  } catch (const std::exception& e) {
    return fail(std::string("peg start: ") + e.what());
  }
  const peg::GameConfig& g = fa.settings.game;
  std::string text = "peg: started a " + std::to_string(g.grid) + "x" + std::to_string(g.grid) +
                     " game of " + fixed(g.cell) + " m cells at " + fixed(fa.settings.altitude_m) +
                     " m, policy " +
                     std::filesystem::path(fa.scripts.policy_file).filename().string() + ", seed " +
                     std::to_string(fa.settings.seed) + ", pursuers";
  for (std::size_t p = 0; p < vehicles.size(); ++p)
    text += (p ? ", " : " ") + host_.name(vehicles[p]);
  if (!spawned.empty()) text += " (spawned " + spawned + ")";
  text += own_policies;
  if (!other_game.empty())
    text += "; warning: " + std::filesystem::path(fa.params_file).filename().string() +
            " was searched on another game: " + other_game;
  {
    std::lock_guard lock(peg_mutex_);
    peg_ = std::move(game);
  }
  answer_when_applied(
      [text] {
        return json{{"ok", true}, {"text", text}};
      },
      std::move(call.respond));
  return nullptr;
}

// --- the in-process backend ----------------------------------------------------------------

namespace {

class LocalBackend : public Backend {
 public:
  explicit LocalBackend(HostService& service) : service_(service) {
    service_.set_wake([this] {
      std::lock_guard lock(mutex_);
      woken_ = true;
      cv_.notify_all();
    });
    pump_ = std::jthread([this](std::stop_token stop) { pump(stop); });
  }
  ~LocalBackend() override {
    pump_.request_stop();
    cv_.notify_all();
    pump_.join();
    service_.set_wake({});
  }
  nlohmann::json call(const nlohmann::json& request) override {
    json r = service_.call(request);
    // Events the command caused reach the telemetry handler before the next prompt.
    deliver_events();
    return r;
  }
  nlohmann::json call_cancellable(const nlohmann::json& request,
                                  const std::function<bool()>& cancelled) override {
    // The reply goes to a promise both sides own: one given up is answered into the void.
    auto promise = std::make_shared<std::promise<json>>();
    std::future<json> reply = promise->get_future();
    service_.handle(request, [promise](json j) { promise->set_value(std::move(j)); });
    while (reply.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready)
      if (cancelled()) return {{"ok", false}, {"cancelled", true}, {"error", "cancelled"}};
    json r = reply.get();
    deliver_events();
    return r;
  }
  void set_telemetry(std::function<void(const nlohmann::json&)> handler) override {
    std::lock_guard lock(handler_mutex_);
    handler_ = std::move(handler);
  }
  std::string where() const override { return "in-process"; }
  void close() override {}

 private:
  void deliver(const json& j) {
    std::lock_guard lock(handler_mutex_);
    if (handler_) handler_(j);
  }
  void deliver_events() {
    std::lock_guard lock(deliver_mutex_);
    for (json& e : service_.take_events()) {
      e["seq"] = ++seq_;
      deliver(e);
    }
  }
  void pump(std::stop_token stop) {
    auto next = std::chrono::steady_clock::now();
    while (!stop.stop_requested()) {
      {
        std::unique_lock lock(mutex_);
        cv_.wait_until(lock, next, [&] { return woken_ || stop.stop_requested(); });
        woken_ = false;
      }
      deliver_events();
      if (std::chrono::steady_clock::now() >= next) {
        next += std::chrono::milliseconds(100);
        json s = service_.snapshot();
        std::lock_guard lock(deliver_mutex_);
        s["seq"] = ++seq_;
        deliver(s);
      }
    }
  }
  HostService& service_;
  std::mutex mutex_, handler_mutex_, deliver_mutex_;
  std::condition_variable cv_;
  bool woken_ = false;
  std::uint64_t seq_ = 0;
  std::function<void(const nlohmann::json&)> handler_;
  std::jthread pump_;
};

}  // namespace

std::unique_ptr<Backend> local_backend(HostService& service) {
  return std::make_unique<LocalBackend>(service);
}

}  // namespace fms::console
