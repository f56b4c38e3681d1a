// Command authority (docs/link.md): one commanding link at a time, taken (attach as commander,
// take) and released, lost (closed or silent), and the lost-link failsafe it starts, which a
// console taking command calls off and which lands the vehicles once its time is up.
#include <cstdio>
#include <stdexcept>

#include "link/connection.h"
#include "link/server.h"

namespace fms::link {

namespace {

constexpr const char* kLostLink = kLostLinkFailsafe;

}  // namespace

// `c` takes command authority (`how`: "took"), from whoever held it; a pending failsafe landing
// is called off.
void Server::become_commander(Connection& c, const char* how) {
  Connection* previous = commander_;
  commander_ = &c;
  std::string text = "link " + std::to_string(c.link_id) + " " + how + " command authority";
  if (previous && previous != &c) text += " from link " + std::to_string(previous->link_id);
  std::string line = "server: " + c.name() + " " + how + " command authority";
  if (previous && previous != &c) line += " from " + previous->name();
  const bool called_off = lost_at_ >= 0;
  if (called_off) {
    line += "; the failsafe landing is called off, vehicles hold";
    text += "; the failsafe landing is called off, the vehicles hold";
  }
  lost_at_ = -1;
  log(line);
  broadcast({{"kind", "authority"},
             {"commander", c.link_id},
             {"previous", previous ? nlohmann::json(previous->link_id) : nlohmann::json()},
             {"why", how},
             {"text", "authority: " + text}});
  if (called_off) {
    const std::string who = "link " + std::to_string(c.link_id) + " took command";
    try {
      service_.on_failsafe_called_off(who);
    } catch (const std::exception& e) {
      log(std::string("server: calling the failsafe off failed inside the service: ") + e.what());
    }
    broadcast({{"kind", "failsafe"},
               {"failsafe", kLostLink},
               {"action", "called off"},
               {"why", who},
               {"ok", true},
               {"text", std::string("failsafe: ") + kLostLink + ": called off: " + who +
                            "; the vehicles hold until 'resume'"}});
  }
}

void Server::release_command(Connection& c) {
  if (commander_ != &c) return;
  commander_ = nullptr;
  log("server: " + c.name() + " released command authority");
  broadcast({{"kind", "authority"},
             {"commander", nullptr},
             {"previous", c.link_id},
             {"why", "released"},
             {"text", "authority: link " + std::to_string(c.link_id) +
                          " released command authority; no console commands"}});
}

// The commander is gone: every link is told (authority), the failsafe begins (the service
// pauses what flies), and what the service could or could not do goes out with it.
void Server::lose_commander(const std::string& why, double t) {
  const std::uint32_t previous = commander_ ? commander_->link_id : 0;
  commander_ = nullptr;
  lost_at_ = t;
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
             {"text", "authority: the command link of link " + std::to_string(previous) +
                          " was lost (" + why + "); no console commands"}});
  FailsafeReport report;
  try {
    report = service_.on_command_link_lost(why, opt_.failsafe_land_after_s);
  } catch (const std::exception& e) {
    report = {false, std::string("the service failed: ") + e.what()};
  }
  if (!report.ok) log("server: failsafe: the vehicles could not all be held: " + report.text);
  nlohmann::json j = {{"kind", "failsafe"},
                      {"failsafe", kLostLink},
                      {"action", "hover"},
                      {"why", "command link lost: " + why},
                      {"land_in_s", opt_.failsafe_land_after_s},
                      {"ok", report.ok}};
  std::string text = std::string("failsafe: ") + kLostLink + ": command link lost (" + why +
                     "): the vehicles hover; they land in " + land_in +
                     " unless a console takes command";
  if (!report.ok) {
    j["error"] = report.text;
    text += "; FAILED: " + report.text;
  }
  j["text"] = text;
  broadcast(j);
}

// The commander silent too long is lost; the failsafe's time up, the vehicles land.
void Server::check_authority(double t) {
  if (commander_ && t - commander_->last_frame_at > opt_.command_silence_s) {
    Connection* c = commander_;
    lose_commander(c->name() + ": silent for more than " + seconds(opt_.command_silence_s), t);
  }
  if (lost_at_ >= 0 && t - lost_at_ >= opt_.failsafe_land_after_s) {
    lost_at_ = -1;
    log("server: failsafe: no console took command: vehicles land");
    {
      std::lock_guard lock(stats_mutex_);
      ++stats_.failsafe_lands;
    }
    FailsafeReport report;
    try {
      report = service_.on_failsafe_timeout();
    } catch (const std::exception& e) {
      report = {false, std::string("the service failed: ") + e.what()};
    }
    // A landing that did not happen is said so, to the log and to every link.
    if (!report.ok) log("server: failsafe: the landing failed: " + report.text);
    nlohmann::json j = {{"kind", "failsafe"},
                        {"failsafe", kLostLink},
                        {"action", "land"},
                        {"why", "no console took command"},
                        {"ok", report.ok}};
    std::string text =
        std::string("failsafe: ") + kLostLink + ": no console took command: the vehicles land";
    if (!report.ok) {
      j["error"] = report.text;
      text = std::string("failsafe: ") + kLostLink +
             ": no console took command: the landing FAILED: " + report.text;
    }
    j["text"] = text;
    broadcast(j);
  }
}

}  // namespace fms::link
