// Command authority (docs/link.md): the state machine (authority.h) and what the server does on
// each of its transitions: one commanding link at a time, taken (attach as commander, take) and
// released, lost (closed or silent), and the lost-link failsafe it starts, which a console
// taking command calls off and which lands the vehicles once its time is up.
#include "link/authority.h"

#include <cstdio>
#include <limits>
#include <stdexcept>

#include "link/connection.h"
#include "link/server.h"

namespace fms::link {

namespace {

constexpr const char* kLostLink = kLostLinkFailsafe;

// What the service says it did about the failsafe (`ask` calls it); an exception from it is a
// failure said so, never lost.
template <class Ask>
FailsafeReport service_report(Ask&& ask) {
  try {
    return ask();
  } catch (const std::exception& e) {
    return fail(std::string("the service failed: ") + e.what());
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The state machine

const char* to_string(AuthorityState state) {
  switch (state) {
    case AuthorityState::kFree:
      return "free";
    case AuthorityState::kHeld:
      return "held";
    case AuthorityState::kLost:
      return "lost";
  }
  return "?";
}

const char* to_string(AuthorityTransition transition) {
  switch (transition) {
    case AuthorityTransition::kTook:
      return "took";
    case AuthorityTransition::kTookOver:
      return "took over";
    case AuthorityTransition::kCalledOff:
      return "called off";
    case AuthorityTransition::kReleased:
      return "released";
    case AuthorityTransition::kLostClosed:
      return "lost (closed)";
    case AuthorityTransition::kLostSilent:
      return "lost (silent)";
    case AuthorityTransition::kLanded:
      return "landed";
    case AuthorityTransition::kAttachRefused:
      return "attach refused";
    case AuthorityTransition::kAlreadyHeld:
      return "already held";
    case AuthorityTransition::kNotHolder:
      return "not the holder";
    case AuthorityTransition::kNothingDue:
      return "nothing due";
  }
  return "?";
}

AuthorityStep Authority::go(AuthorityTransition t, AuthorityState to, std::uint32_t commander,
                            double now) {
  const AuthorityStep s{t, state_, to, commander_};
  state_ = to;
  commander_ = commander;
  lost_at_ = to == AuthorityState::kLost ? (s.from == AuthorityState::kLost ? lost_at_ : now) : -1;
  return s;
}

AuthorityStep Authority::step(const AuthorityEvent& e) {
  using K = AuthorityEvent::Kind;
  using S = AuthorityState;
  using T = AuthorityTransition;
  const auto stay = [&](T t) { return go(t, state_, commander_, e.now); };
  switch (state_) {
    case S::kFree:
      switch (e.kind) {
        case K::kAttachAsCommander:
        case K::kTake:
          return go(T::kTook, S::kHeld, e.link, e.now);
        case K::kRelease:
        case K::kClosed:
          return stay(T::kNotHolder);
        case K::kTick:
          return stay(T::kNothingDue);
      }
      break;
    case S::kHeld: {
      const bool holder = e.link == commander_;
      switch (e.kind) {
        case K::kAttachAsCommander:
          return stay(holder ? T::kAlreadyHeld : T::kAttachRefused);
        case K::kTake:
          return holder ? stay(T::kAlreadyHeld) : go(T::kTookOver, S::kHeld, e.link, e.now);
        case K::kRelease:
          return holder ? go(T::kReleased, S::kFree, 0, e.now) : stay(T::kNotHolder);
        case K::kClosed:
          return holder ? go(T::kLostClosed, S::kLost, 0, e.now) : stay(T::kNotHolder);
        case K::kTick:
          return e.now - e.commander_last_frame_at > silence_s_
                     ? go(T::kLostSilent, S::kLost, 0, e.now)
                     : stay(T::kNothingDue);
      }
      break;
    }
    case S::kLost:
      switch (e.kind) {
        case K::kAttachAsCommander:
        case K::kTake:
          return go(T::kCalledOff, S::kHeld, e.link, e.now);
        case K::kRelease:
        case K::kClosed:
          return stay(T::kNotHolder);
        case K::kTick:
          return e.now - lost_at_ >= land_after_s_ ? go(T::kLanded, S::kFree, 0, e.now)
                                                   : stay(T::kNothingDue);
      }
      break;
  }
  throw std::logic_error("Authority::step: an event outside the table");
}

// ---------------------------------------------------------------------------------------------
// What the server does on each transition

Server::Connection* Server::connection(std::uint32_t link_id) {
  for (auto& c : connections_)
    if (c->link_id == link_id) return c.get();
  return nullptr;
}

bool Server::commands(const Connection& c) const {
  return authority_->commands(c.link_id);
}

AuthorityStep Server::on_authority(const AuthorityEvent& event, const std::string& why) {
  const AuthorityStep s = authority_->step(event);
  switch (s.transition) {
    case AuthorityTransition::kTook:
    case AuthorityTransition::kTookOver:
    case AuthorityTransition::kCalledOff:
      took_command(event.link, s.transition == AuthorityTransition::kTookOver ? s.previous : 0,
                   s.transition == AuthorityTransition::kCalledOff);
      break;
    case AuthorityTransition::kReleased:
      released_command(s.previous);
      break;
    case AuthorityTransition::kLostClosed:
      lost_command(s.previous, why);
      break;
    case AuthorityTransition::kLostSilent:
      lost_command(s.previous, log_name(s.previous) + ": silent for more than " +
                                   seconds(opt_.command_silence_s));
      break;
    case AuthorityTransition::kLanded:
      failsafe_time_up();
      break;
    case AuthorityTransition::kAttachRefused:
    case AuthorityTransition::kAlreadyHeld:
    case AuthorityTransition::kNotHolder:
    case AuthorityTransition::kNothingDue:
      break;
  }
  publish_commander();
  return s;
}

// `id` (a link or a party) took command authority (from `previous`, if another held it: 0
// none); `called_off`: a pending failsafe landing is called off.
void Server::took_command(std::uint32_t id, std::uint32_t previous, bool called_off) {
  const char* how = "took";
  std::string text = who(id) + " " + how + " command authority";
  if (previous != 0) text += " from " + who(previous);
  std::string line = "server: " + log_name(id) + " " + how + " command authority";
  if (previous != 0) line += " from " + log_name(previous);
  if (called_off) {
    line += "; the failsafe landing is called off, vehicles hold";
    text += "; the failsafe landing is called off, the vehicles hold";
  }
  log(line);
  broadcast({{"kind", "authority"},
             {"commander", id},
             {"commander_name", who(id)},
             {"previous", previous != 0 ? nlohmann::json(previous) : nlohmann::json()},
             {"why", how},
             {"text", "authority: " + text}});
  if (called_off) {
    const std::string by = who(id) + " took command";
    try {
      service_.on_failsafe_called_off(by);
    } catch (const std::exception& e) {
      log(std::string("server: calling the failsafe off failed inside the service: ") + e.what());
    }
    broadcast({{"kind", "failsafe"},
               {"failsafe", kLostLink},
               {"action", "called off"},
               {"why", by},
               {"ok", true},
               {"text", std::string("failsafe: ") + kLostLink + ": called off: " + by +
                            "; the vehicles hold until 'resume'"}});
  }
}

void Server::released_command(std::uint32_t id) {
  log("server: " + log_name(id) + " released command authority");
  broadcast({{"kind", "authority"},
             {"commander", nullptr},
             {"previous", id},
             {"why", "released"},
             {"text", "authority: " + who(id) + " released command authority; nobody commands"}});
}

// The commander (link `previous`) is gone: every link is told (authority), the failsafe begins
// (the service pauses what flies), and what the service could or could not do goes out with it.
void Server::lost_command(std::uint32_t previous, const std::string& why) {
  const std::string land_in = seconds(opt_.failsafe_land_after_s);
  log("server: command link lost (" + why + "): failsafe: vehicles hover; they land in " +
      std::to_string(static_cast<int>(opt_.failsafe_land_after_s)) +
      " s unless a console takes command");
  {
    std::lock_guard lock(stats_mutex_);
    ++stats_.links_lost;
  }
  broadcast({{"kind", "authority"},
             {"commander", nullptr},
             {"previous", previous},
             {"why", "lost"},
             {"text", "authority: the command link of " + who(previous) + " was lost (" + why +
                          "); nobody commands"}});
  const FailsafeReport report = service_report(
      [&] { return service_.on_command_link_lost(why, opt_.failsafe_land_after_s); });
  if (!report)
    log("server: failsafe: the vehicles could not all be held: " + report.error().message);
  nlohmann::json j = {{"kind", "failsafe"},
                      {"failsafe", kLostLink},
                      {"action", "hover"},
                      {"why", "command link lost: " + why},
                      {"land_in_s", opt_.failsafe_land_after_s},
                      {"ok", report.has_value()}};
  std::string text = std::string("failsafe: ") + kLostLink + ": command link lost (" + why +
                     "): the vehicles hover; they land in " + land_in +
                     " unless a console takes command";
  if (!report) {
    j["error"] = report.error().message;
    text += "; FAILED: " + report.error().message;
  }
  j["text"] = text;
  broadcast(j);
}

// No console took command in the failsafe's time: the vehicles land.
void Server::failsafe_time_up() {
  log("server: failsafe: no console took command: vehicles land");
  {
    std::lock_guard lock(stats_mutex_);
    ++stats_.failsafe_lands;
  }
  const FailsafeReport report = service_report([&] { return service_.on_failsafe_timeout(); });
  // A landing that did not happen is said so, to the log and to every link.
  if (!report) log("server: failsafe: the landing failed: " + report.error().message);
  nlohmann::json j = {{"kind", "failsafe"},
                      {"failsafe", kLostLink},
                      {"action", "land"},
                      {"why", "no console took command"},
                      {"ok", report.has_value()}};
  std::string text =
      std::string("failsafe: ") + kLostLink + ": no console took command: the vehicles land";
  if (!report) {
    j["error"] = report.error().message;
    text = std::string("failsafe: ") + kLostLink +
           ": no console took command: the landing FAILED: " + report.error().message;
  }
  j["text"] = text;
  broadcast(j);
}

// Time passes: the commander silent too long is lost; the failsafe's time up, the vehicles land
// (both in one call when the failsafe's time is 0, as before).
void Server::check_authority(double t) {
  for (;;) {
    const std::uint32_t id = authority_->commander();
    double last = -std::numeric_limits<double>::infinity();
    if (const Connection* c = connection(id)) {
      last = c->last_frame_at;
    } else {
      std::lock_guard lock(party_mutex_);
      for (const Party& p : parties_)
        if (p.id == id) last = p.last_heard;
    }
    const AuthorityState before = authority_->state();
    on_authority({AuthorityEvent::Kind::kTick, 0, t, last});
    if (authority_->state() == before) return;
  }
}

}  // namespace fms::link
