// The vehicle server's side of the link: a TCP listener (POSIX sockets, one poll loop on its
// own thread) that authenticates every frame, lets one console command at a time, sends every
// authenticated console the telemetry, and triggers the lost-link failsafe. What it serves is
// behind Service, so tests can put a fake behind it.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "link/frame.h"
#include "result/result.h"

namespace fms::link {

class Authority;  // command authority's state machine (authority.h, private to fms_link)
struct AuthorityEvent;
struct AuthorityStep;

// How a service answers one request: with the reply object, {"ok": true, ...} or
// {"ok": false, "error": "..."}, exactly once, from any thread, at once or later (a request
// that waits for the vehicles must not hold up the server's thread).
using Respond = std::function<void(nlohmann::json reply)>;

// The lost-link failsafe's name, in the failsafe telemetry and in the vehicles' status and
// events (console/failsafes.h lists it with the other failsafes).
inline constexpr const char* kLostLinkFailsafe = "lost_link";

// What the service did about a failsafe: success when every vehicle it applies to did what the
// failsafe does; else the error says which could not and why. The server logs it and sends it in
// the failsafe telemetry (docs/link.md), so a failsafe that cannot act is never silent.
using FailsafeReport = Result<>;

// What the server serves. handle/snapshot/take_events/failsafe run on the server's thread.
class Service {
 public:
  virtual ~Service() = default;
  // One request from an authenticated console (an object with "op").
  virtual void handle(const nlohmann::json& request, Respond respond) = 0;
  // Whether `op` changes anything (then only the commanding console may send it).
  virtual bool needs_authority(const std::string& op) const = 0;
  // The status of everything served, sent as telemetry every telemetry period.
  virtual nlohmann::json snapshot() = 0;
  // Events since the last call, oldest first, sent as telemetry at once.
  virtual std::vector<nlohmann::json> take_events() = 0;
  // The commanding console's link was lost (closed without a release, or silent too long);
  // unless a console takes command within land_after_s, on_failsafe_timeout follows.
  virtual FailsafeReport on_command_link_lost(const std::string& why, double land_after_s) = 0;
  // No console took command in the failsafe's time after a lost link.
  virtual FailsafeReport on_failsafe_timeout() = 0;
  // A console took command before the failsafe's time was up: the landing is called off.
  virtual void on_failsafe_called_off(const std::string& who) { (void)who; }
  // The server hands over a function the service may call from any thread when it has events,
  // so that they go out at once rather than at the next telemetry period.
  virtual void set_wake(std::function<void()> wake) { (void)wake; }
};

// Admission (docs/link.md, "Admission and timeouts"): a connection is pending from accept until
// its first accepted frame, then an authenticated link. The two are counted apart, so
// connections without the key can never take the slots of links with it.
struct ServerOptions {
  std::string bind = "127.0.0.1";
  std::uint16_t port = 0;  // 0: any free port; port() tells which
  Key key{};
  double telemetry_period_s = 0.1;    // status snapshots at 10 Hz
  double command_silence_s = 3;       // the commander is lost after this long without a frame
  double failsafe_land_after_s = 30;  // hover this long after a lost link, then land
  // Pending connections: at most max_pending at once (at least 1); one more drops the oldest,
  // so a new connection always gets its hello. Each must authenticate within auth_timeout_s.
  std::size_t max_pending = 32;
  double auth_timeout_s = 5;
  // Authenticated links: at most max_connections; while that many are open, new connections
  // are closed at once. Each is closed after idle_timeout_s without an accepted frame (the
  // console pings every second).
  std::size_t max_connections = 128;
  double idle_timeout_s = 30;
  // Every connection: a frame whose first byte has arrived must be whole within this.
  double partial_frame_timeout_s = 10;
  std::size_t max_queued_bytes = 4u << 20;  // per connection: telemetry is skipped beyond it
  int max_refusals = 8;                     // refused frames before a connection is closed
  // Where the server's log lines go (refusals, connections, authority, failsafes).
  std::function<void(const std::string&)> log;
};

struct ServerStats {
  std::uint64_t accepted = 0;              // connections accepted
  std::uint64_t turned_away = 0;           // closed: max_connections authenticated links open
  std::uint64_t pending_dropped = 0;       // oldest pending closed to make room (max_pending)
  std::uint64_t authenticated = 0;         // connections that sent an accepted frame
  std::uint64_t commands = 0;              // requests handed to the service
  std::uint64_t refused = 0;               // frames refused (any reason)
  std::uint64_t closed_malformed = 0;      // connections closed on an unreadable stream
  std::uint64_t closed_hello_timeout = 0;  // pending, not authenticated within auth_timeout_s
  std::uint64_t closed_idle = 0;           // authenticated, no frame for idle_timeout_s
  std::uint64_t closed_partial_frame = 0;  // a frame not whole within partial_frame_timeout_s
  std::uint64_t telemetry_frames = 0;      // telemetry frames queued, all connections together
  std::uint64_t telemetry_skipped = 0;     // not queued to a connection that was not reading
  std::uint64_t links_lost = 0;            // lost-link failsafes triggered
  std::uint64_t failsafe_lands = 0;        // of which ran out of time and landed
  std::size_t connections = 0;             // open now, pending ones included
  std::size_t pending = 0;                 // of which not authenticated yet
  bool has_commander = false;
};

class Server {
 public:
  // Binds and listens (throws std::runtime_error naming the address on failure); serving
  // starts on the server's thread at once.
  Server(Service& service, ServerOptions options);
  ~Server();  // stop()
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  std::uint16_t port() const { return port_; }
  // Stops serving and closes every connection; idempotent.
  void stop();
  ServerStats stats() const;
  // Wakes the poll loop (any thread, async-signal-safe).
  void wake();

  // Parties (docs/link.md, "Other doors"): a commander from another door (a MAVLink ground
  // station, a web-station session) is one more party to the one command authority, beside the
  // links, with an id from the links' id space. `label` names it in log lines, telemetry and
  // refusals ("mavlink 255/190", "station session 2"). 0 once the server has stopped.
  std::uint32_t open_party(const std::string& label);
  // As a link closing: if it commanded, the lost-link failsafe begins.
  void close_party(std::uint32_t party);
  // As a link's `take` (it takes over from whoever commands) and `release`; the answer is the
  // text the log line says ("station session 2 took command authority from link 7").
  std::string take(std::uint32_t party);
  std::string release(std::uint32_t party);
  // A message came from the party: a commander silent for command_silence_s is lost, as a
  // silent link is.
  void heard_from(std::uint32_t party);
  bool commands(std::uint32_t party) const;
  // Who commands now: "" (nobody), "link N" or a party's label.
  std::string commander() const;
  // Every telemetry object broadcast to the links but the periodic status (the service's
  // events, authority changes, failsafe notices) also goes to each listener, in order, on the
  // server's thread: keep it short. Added at any time; kept until the server is destroyed.
  using Listener = std::function<void(const nlohmann::json& telemetry)>;
  void add_listener(Listener listener);

 private:
  struct Connection;
  void run();
  void accept_all(double now);
  void read_from(Connection& c, double now);
  void read_stream(Connection& c, double now);
  void drop_oldest_pending(const std::string& newcomer, double now);
  std::size_t open_count(bool authenticated) const;  // open connections of one kind
  void publish_counts();                             // the open counts into stats
  void handle_frame(Connection& c, const Frame& frame, double now);
  void refuse(Connection& c, std::uint64_t re, const std::string& why);
  void send(Connection& c, FrameType type, const nlohmann::json& payload);
  void send_text(Connection& c, FrameType type, const std::string& payload, bool droppable);
  // `to_listeners`: false for the periodic status only.
  void broadcast(const nlohmann::json& telemetry, bool to_listeners = true);
  void write_to(Connection& c);
  void close(Connection& c, const std::string& why);
  void reap_closed();  // drops closed connections and publishes the open counts
  void check_timers(double now);
  // Command authority (authority.cpp): every event goes through the state machine
  // (authority.h), and each transition does what on_authority says.
  Connection* connection(std::uint32_t link_id);  // the listed connection of this id, or null
  bool commands(const Connection& c) const;
  // "link N" or the party's label (log lines say more of a link: connection name()).
  std::string who(std::uint32_t id) const;
  std::string log_name(std::uint32_t id) const;
  AuthorityStep on_authority(const AuthorityEvent& event, const std::string& why = {});
  void took_command(std::uint32_t id, std::uint32_t previous, bool called_off);
  void released_command(std::uint32_t id);
  void lost_command(std::uint32_t previous, const std::string& why);
  void failsafe_time_up();
  void check_authority(double now);
  void log(const std::string& line);
  // Lines about connections that have not authenticated go through a budget per second, so
  // that a flood of connections cannot flood the log; what is left out is summed up.
  void log_about(const Connection& c, const std::string& line);
  void log_unauthenticated(const std::string& line);
  void roll_unauthenticated_log(double now);  // the summary, once the second is over
  double now() const;
  void send_replies();
  std::uint32_t new_id();  // unused by any link or party; 0 if no random bytes
  void do_party_calls(double now);
  void stop_parties();       // answers the calls left: the server has stopped
  void publish_commander();  // the commander into commander_id_ / commander_label_

  Service& service_;
  ServerOptions opt_;
  int listen_fd_ = -1;
  int wake_pipe_[2] = {-1, -1};
  std::uint16_t port_ = 0;
  std::vector<std::unique_ptr<Connection>> connections_;
  std::unique_ptr<Authority> authority_;  // who commands, and the lost-link failsafe's time
  double next_telemetry_ = 0;
  std::uint64_t telemetry_seq_ = 0;
  double unauth_log_since_ = 0;  // the second the budget counts
  int unauth_log_lines_ = 0;     // lines logged in it
  std::uint64_t unauth_log_left_out_ = 0;
  mutable std::mutex stats_mutex_;
  ServerStats stats_;
  struct Answer {
    std::uint32_t link_id;
    std::uint64_t re;
    nlohmann::json reply;
  };
  // Replies the service gave, from any thread; shared with the Respond functions, which may
  // outlive the server (they then drop their reply).
  struct Answers {
    std::mutex mutex;
    std::vector<Answer> list;
    int wake_fd = -1;  // -1 once the server has stopped
  };
  std::shared_ptr<Answers> answers_ = std::make_shared<Answers>();
  // Parties: their calls come from any thread and are made on the server's thread, in order.
  struct Party {
    std::uint32_t id;
    std::string label;
    double last_heard;
  };
  struct PartyCall;
  struct PartyAnswer {
    std::uint32_t party;
    std::string text;
  };
  // Queues a call for the server's thread and waits for its answer (never from that thread).
  PartyAnswer call_party(std::shared_ptr<PartyCall> call);
  mutable std::mutex party_mutex_;  // guards the members below
  std::vector<Party> parties_;      // open ones (last_heard is written by heard_from)
  std::vector<std::shared_ptr<PartyCall>> party_calls_;
  bool parties_stopped_ = false;
  std::vector<Listener> listeners_;
  std::uint32_t commander_id_ = 0;
  std::string commander_label_;
  std::atomic<bool> stopping_{false};
  std::thread thread_;
};

}  // namespace fms::link
