// Parties (docs/link.md, "Other doors"): commanders that come through another door than the
// link (a MAVLink ground station, a web-station session) share the link's one command authority.
// Their calls come from any thread; each is queued, made on the server's thread (where the
// state machine and the connections live) in the order they came, and answered from there.
#include <openssl/rand.h>

#include <algorithm>
#include <chrono>
#include <future>

#include "link/authority.h"
#include "link/connection.h"
#include "link/server.h"

namespace fms::link {

struct Server::PartyCall {
  enum class Kind : std::uint8_t { kOpen, kClose, kTake, kRelease };
  Kind kind;
  std::uint32_t party = 0;
  std::string label;  // kOpen
  std::promise<PartyAnswer> done;
};

std::uint32_t Server::new_id() {
  std::uint32_t id = 0;
  const auto used = [&](std::uint32_t x) {
    if (std::any_of(connections_.begin(), connections_.end(),
                    [x](const auto& c) { return c->link_id == x; }))
      return true;
    std::lock_guard lock(party_mutex_);
    return std::any_of(parties_.begin(), parties_.end(), [x](const Party& p) { return p.id == x; });
  };
  while (id == 0 || used(id))
    if (RAND_bytes(reinterpret_cast<unsigned char*>(&id), sizeof id) != 1) return 0;
  return id;
}

std::string Server::who(std::uint32_t id) const {
  {
    std::lock_guard lock(party_mutex_);
    for (const Party& p : parties_)
      if (p.id == id) return p.label;
  }
  return "link " + std::to_string(id);
}

std::string Server::log_name(std::uint32_t id) const {
  for (const auto& c : connections_)
    if (c->link_id == id) return c->name();
  return who(id);
}

void Server::publish_commander() {
  const std::uint32_t id = authority_->commander();
  const std::string label = id != 0 ? who(id) : std::string();
  std::lock_guard lock(party_mutex_);
  commander_id_ = id;
  commander_label_ = label;
}

Server::PartyAnswer Server::call_party(std::shared_ptr<PartyCall> call) {
  std::future<PartyAnswer> answer = call->done.get_future();
  {
    std::lock_guard lock(party_mutex_);
    if (parties_stopped_) return {0, "the server has stopped"};
    party_calls_.push_back(std::move(call));
  }
  wake();
  return answer.get();  // stop_parties() answers whatever the loop did not
}

std::uint32_t Server::open_party(const std::string& label) {
  auto call = std::make_shared<PartyCall>();
  call->kind = PartyCall::Kind::kOpen;
  call->label = label;
  return call_party(call).party;
}

void Server::close_party(std::uint32_t party) {
  auto call = std::make_shared<PartyCall>();
  call->kind = PartyCall::Kind::kClose;
  call->party = party;
  call_party(call);
}

std::string Server::take(std::uint32_t party) {
  auto call = std::make_shared<PartyCall>();
  call->kind = PartyCall::Kind::kTake;
  call->party = party;
  return call_party(call).text;
}

std::string Server::release(std::uint32_t party) {
  auto call = std::make_shared<PartyCall>();
  call->kind = PartyCall::Kind::kRelease;
  call->party = party;
  return call_party(call).text;
}

void Server::heard_from(std::uint32_t party) {
  const double t = now();
  std::lock_guard lock(party_mutex_);
  for (Party& p : parties_)
    if (p.id == party) p.last_heard = t;
}

bool Server::commands(std::uint32_t party) const {
  std::lock_guard lock(party_mutex_);
  return party != 0 && commander_id_ == party;
}

std::string Server::commander() const {
  std::lock_guard lock(party_mutex_);
  return commander_label_;
}

void Server::add_listener(Listener listener) {
  std::lock_guard lock(party_mutex_);
  listeners_.push_back(std::move(listener));
}

void Server::do_party_calls(double t) {
  std::vector<std::shared_ptr<PartyCall>> calls;
  {
    std::lock_guard lock(party_mutex_);
    calls.swap(party_calls_);
  }
  for (const std::shared_ptr<PartyCall>& call : calls) {
    const auto known = [&] {
      std::lock_guard lock(party_mutex_);
      return std::any_of(parties_.begin(), parties_.end(),
                         [&](const Party& p) { return p.id == call->party; });
    };
    PartyAnswer answer{call->party, ""};
    switch (call->kind) {
      case PartyCall::Kind::kOpen: {
        answer.party = new_id();
        if (answer.party == 0) {
          log("server: cannot draw an id for " + call->label + " (RAND_bytes failed)");
          answer.text = "cannot draw an id";
          break;
        }
        {
          std::lock_guard lock(party_mutex_);
          parties_.push_back({answer.party, call->label, t});
        }
        log("server: " + call->label + " joined the command authority (another door)");
        break;
      }
      case PartyCall::Kind::kClose: {
        if (!known()) break;
        const std::string name = who(call->party);
        on_authority({AuthorityEvent::Kind::kClosed, call->party, t}, name + ": closed");
        {
          std::lock_guard lock(party_mutex_);
          std::erase_if(parties_, [&](const Party& p) { return p.id == call->party; });
        }
        log("server: " + name + " left");
        break;
      }
      case PartyCall::Kind::kTake:
      case PartyCall::Kind::kRelease: {
        const std::string name = who(call->party);
        if (!known()) {
          answer.text = name + " is not a party of the command authority";
          break;
        }
        heard_from(call->party);
        const bool take = call->kind == PartyCall::Kind::kTake;
        const std::uint32_t before = authority_->commander();
        const AuthorityStep s = on_authority(
            {take ? AuthorityEvent::Kind::kTake : AuthorityEvent::Kind::kRelease, call->party, t});
        switch (s.transition) {
          case AuthorityTransition::kTook:
            answer.text = name + " took command authority";
            break;
          case AuthorityTransition::kTookOver:
            answer.text = name + " took command authority from " + who(before);
            break;
          case AuthorityTransition::kCalledOff:
            answer.text = name +
                          " took command authority; the failsafe landing is called off, the "
                          "vehicles hold";
            break;
          case AuthorityTransition::kAlreadyHeld:
            answer.text = name + " commands already";
            break;
          case AuthorityTransition::kReleased:
            answer.text = name + " released command authority; nobody commands";
            break;
          default:
            answer.text = name + " does not command" +
                          (before != 0 ? "; " + who(before) + " commands" : std::string());
            break;
        }
        break;
      }
    }
    call->done.set_value(std::move(answer));
  }
}

void Server::stop_parties() {
  std::vector<std::shared_ptr<PartyCall>> calls;
  {
    std::lock_guard lock(party_mutex_);
    parties_stopped_ = true;
    calls.swap(party_calls_);
    parties_.clear();
    commander_id_ = 0;
    commander_label_.clear();
  }
  for (const std::shared_ptr<PartyCall>& call : calls)
    call->done.set_value({0, "the server has stopped"});
}

}  // namespace fms::link
