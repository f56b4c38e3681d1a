// The console's command set executed on a vehicle host: what `fms repl` runs in-process and
// what `fms serve` puts behind the link. Requests and replies are JSON objects (docs/link.md);
// every reply carries "text", the one line the console prints.
//
// The host flies on a thread of its own (VehicleHost::run, real time x speed). A command that
// changes a vehicle answers once the host has applied it (two ticks after it was issued, seen
// by an observer), and `wait` answers when the vehicle is done, so a script never races the
// vehicles: `status` after `run` reports the mission running.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "console/console.h"
#include "host/host.h"
#include "link/server.h"
#include "result/result.h"

namespace fms::peg {
class FlightGame;
}  // namespace fms::peg

namespace fms::report {
class FlightRecorder;
}  // namespace fms::report

namespace fms::script {
class PolicySlot;
class RewardScript;
class PriorScript;
}  // namespace fms::script

namespace fms::console {

struct ServiceOptions {
  double speed = 1.0;  // real time x speed; 0: as fast as it computes
  // A `wait done` gives up after this much simulated time.
  double max_wait_s = 3600;
  std::size_t max_events = 10000;  // queued for take_events(); older ones are dropped
  std::string lua_dir;             // `peg start`'s default policy is here; empty: the build's lua/
  // How the lost-link failsafe lands vehicle i: empty, a Land replacing the rest of its
  // mission (host::VehicleHost::submit_vcl). A test puts one that fails here.
  std::function<host::CommandResult(std::size_t vehicle)> failsafe_land;
};

class HostService : public link::Service, private host::Observer {
 public:
  // Attaches to `host` (no other thread may be running it) and starts flying it.
  HostService(host::VehicleHost& host, ServiceOptions options);
  ~HostService() override;  // stops the host's run and the worker
  HostService(const HostService&) = delete;
  HostService& operator=(const HostService&) = delete;

  // link::Service
  void handle(const nlohmann::json& request, link::Respond respond) override;
  bool needs_authority(const std::string& op) const override;
  nlohmann::json snapshot() override;
  std::vector<nlohmann::json> take_events() override;
  // The lost-link failsafe (docs/link.md): pause what flies, then land what is airborne, or
  // call it off; each vehicle's failsafe is in its status and its events.
  link::FailsafeReport on_command_link_lost(const std::string& why, double land_after_s) override;
  link::FailsafeReport on_failsafe_timeout() override;
  void on_failsafe_called_off(const std::string& who) override;
  void set_wake(std::function<void()> wake) override;

  // The same, waiting for the reply (the in-process console).
  nlohmann::json call(const nlohmann::json& request);
  // Every "op" the service answers, in the order docs/link.md documents them (its test holds
  // the doc to this list); any other op is answered "unknown command 'OP'".
  static const std::vector<std::string>& ops();
  std::uint64_t ticks() const { return ticks_.load(); }
  // The pursuit-evasion game for a live display (the web station's status, docs/station.md,
  // "The game in the status"): the `peg` object of a peg_status reply plus the evader map
  // (`map`, null before the first reading), the grid's corner (`north_west_m`), each
  // pursuer's view (`views`, `view`) and whether the evader is in one (`seen`); null before
  // any game. Any thread (game_view.cpp).
  nlohmann::json game_view();

 private:
  struct Slot;  // what the service keeps per vehicle: the loaded mission, the scripts
  struct Waiter {
    std::function<bool()> ready;
    std::function<nlohmann::json()> reply;
    double give_up_at_s;  // simulated time
    std::string timeout_error;
    link::Respond respond;
  };

  // host::Observer, on the control thread: copy and hand on, nothing more (the pursuit-evasion
  // game, when one runs, gets its ticks here and issues its legs from before_tick).
  void before_tick(host::VehicleHost& host, double t_s) override;
  void on_event(const host::VehicleHost& host, std::size_t vehicle,
                const vm::Event& event) override;
  void on_tick(const host::TickSample& sample) override;
  void after_tick(const host::VehicleHost& host) override;
  nlohmann::json peg_reply(const std::string& prefix);

  // The request's handler, from the command table (console/commands.h).
  nlohmann::json dispatch(const nlohmann::json& request, link::Respond& respond);
  // One handler per request of the command table, the vehicle of one that targets a vehicle
  // found first: the reply, or null when the call's `respond` was handed on to answer later.
  struct Call;
#define FMS_SERVICE_HANDLER(op, ...) nlohmann::json serve_##op(Call& call);
  FMS_CONSOLE_REQUESTS(FMS_SERVICE_HANDLER)
#undef FMS_SERVICE_HANDLER
  // What the handlers share: vehicle i's status reply, its text beginning with `prefix`; the
  // status answered once the command is applied; where rtl flies; vcl, insert and replace.
  std::function<nlohmann::json()> status_reply(std::size_t i, std::string prefix);
  nlohmann::json applied(Call& call, const std::string& what);
  std::optional<Eigen::Vector2d> home_of(std::size_t vehicle);
  nlohmann::json queue_fragment(Call& call, vm::Placement placement, const std::string& how);
  // Answers with reply() once the commands issued so far have been applied.
  void answer_when_applied(std::function<nlohmann::json()> reply, link::Respond respond);
  void wait_for(std::function<bool()> ready, std::function<nlohmann::json()> reply, double limit_s,
                std::string timeout_error, link::Respond respond);
  void work();
  // The vehicle the request names, or why not (none named, no such vehicle).
  Result<std::size_t> vehicle_index(const nlohmann::json& request) const;
  Slot& slot(std::size_t vehicle);
  nlohmann::json status_json(std::size_t vehicle) const;
  nlohmann::json event_json(std::size_t vehicle, const vm::Event& e) const;
  // The failsafe a vehicle is in (console/failsafes.h names them), from the moment it trips
  // until the operator commands that vehicle again (run, resume, land, ...) or, for the
  // lost-link failsafe, a console takes command.
  struct Alert {
    std::string name;    // a console/failsafes.h name
    double since_t = 0;  // simulated s
    std::string why;
    std::string doing;   // what the vehicle does: "hovering", "landing", "landed at 40.1 s", ...
    std::string failed;  // the failsafe could not act: why (empty: it did)
    std::optional<std::chrono::steady_clock::time_point> land_at;  // lost link: the landing
  };
  // An event of the service's own about vehicle i's failsafe (the lost-link failsafe): to the
  // events, the flight's record (its verdict) and the log, as the host's are.
  void failsafe_event(std::size_t vehicle, const std::string& event, const std::string& message);
  void clear_alert(std::size_t vehicle);
  // Why vehicle i's failsafe could not act, with what it does instead; empty if it could (or
  // it is in none).
  std::string failsafe_failure(std::size_t vehicle) const;
  nlohmann::json alert_json(std::size_t vehicle, std::string& text) const;

  host::VehicleHost& host_;
  ServiceOptions opt_;
  std::atomic<std::uint64_t> ticks_{0};
  std::atomic<double> time_s_{0};

  std::mutex mutex_;  // guards everything below
  std::condition_variable changed_;
  std::deque<nlohmann::json> events_;
  std::uint64_t events_dropped_ = 0;
  std::function<void()> wake_;
  std::vector<Waiter> waiters_;
  std::map<std::size_t, std::unique_ptr<Slot>> slots_;
  bool stopping_ = false;

  // The verdict on each vehicle's mission (docs/operator-guide.md, "The verdict"): what it
  // flew since its last `run` (or since it joined), recorded on the control thread and judged
  // when a status is asked for once it is done, again only after new events.
  struct Flight {
    bool aborted = false;      // an abort since the record began
    std::uint64_t events = 0;  // since the record began
    std::uint64_t judged = 0;  // `events` when `verdict` was judged (0: never)
    nlohmann::json verdict;
  };
  nlohmann::json verdict_json(std::size_t vehicle, const vm::Status& status) const;
  mutable std::mutex record_mutex_;  // guards recorder_ and flights_
  std::unique_ptr<report::FlightRecorder> recorder_;
  mutable std::map<std::size_t, Flight> flights_;
  // Each vehicle's attitude at its last tick (roll, pitch, yaw, rad; body rates p, q, r,
  // rad/s), kept by on_tick on the control thread for status readers on other threads.
  mutable std::mutex attitude_mutex_;
  std::map<std::size_t, std::array<double, 6>> attitude_;

  mutable std::mutex alert_mutex_;  // guards alerts_
  std::map<std::size_t, Alert> alerts_;

  std::mutex peg_mutex_;  // guards peg_; held by the control thread while the game ticks
  std::unique_ptr<peg::FlightGame> peg_;

  std::thread worker_;
  std::jthread runner_;
};

// The in-process backend of the console: the service called directly, its telemetry
// (events at once, a status snapshot ten times a second) delivered as the server would.
std::unique_ptr<Backend> local_backend(HostService& service);

}  // namespace fms::console
