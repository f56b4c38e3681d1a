// Command authority as a state machine (docs/link.md, "Command authority"), private to
// fms_link: which link commands, and the lost-link failsafe that follows a commander's loss.
// It knows links by their ids and time as the server's clock; what a transition does (the log
// lines, the telemetry, the service's failsafe calls) is the server's (authority.cpp).
//
//   state    what holds                                   leaves by
//   kFree    nobody commands; no failsafe pending          kTook
//   kHeld    link `commander()` commands                   kTookOver, kReleased, kLostClosed,
//                                                          kLostSilent
//   kLost    nobody commands; the failsafe has the         kCalledOff, kLanded
//            vehicles hover since `lost_at()`
//
// Every event has a named outcome in every state, the ones that change nothing included
// (kAttachRefused, kAlreadyHeld, kNotHolder, kNothingDue): step() is the one transition
// function, and to_string() names each outcome.
#pragma once

#include <cstdint>

namespace fms::link {

enum class AuthorityState : std::uint8_t { kFree, kHeld, kLost };

struct AuthorityEvent {
  enum class Kind : std::uint8_t {
    kAttachAsCommander,  // link attaches with "role":"command"
    kTake,               // link sends take
    kRelease,            // link sends release
    kClosed,             // link's connection is closed (for whatever reason)
    kTick,               // time passes: the commander's silence, the failsafe's time
  };
  Kind kind;
  std::uint32_t link = 0;              // the link the event comes from (kTick: none)
  double now = 0;                      // the server's clock, s
  double commander_last_frame_at = 0;  // kTick in kHeld: when the commander's last frame came
};

enum class AuthorityTransition : std::uint8_t {
  // Moves.
  kTook,        // kFree -> kHeld: attach as commander, or take
  kTookOver,    // kHeld -> kHeld: take by another link, which now commands
  kCalledOff,   // kLost -> kHeld: attach as commander, or take: the failsafe landing is off
  kReleased,    // kHeld -> kFree: release by the commander; no failsafe follows
  kLostClosed,  // kHeld -> kLost: the commander's connection closed; the failsafe begins
  kLostSilent,  // kHeld -> kLost: no frame from the commander for command_silence_s
  kLanded,      // kLost -> kFree: failsafe_land_after_s passed: the vehicles land
  // Refusals and events that change nothing.
  kAttachRefused,  // kHeld: attach as commander by another link: it gets telemetry only
  kAlreadyHeld,    // kHeld: attach as commander, or take, by the commander
  kNotHolder,      // release or close by a link that does not command (any state)
  kNothingDue,     // tick: the commander is not silent too long, the failsafe's time not up
};
const char* to_string(AuthorityState state);
const char* to_string(AuthorityTransition transition);

// What step() did: the transition, the states either side and the commander before it (0: none).
struct AuthorityStep {
  AuthorityTransition transition;
  AuthorityState from, to;
  std::uint32_t previous = 0;
};

class Authority {
 public:
  // The commander is lost after command_silence_s without a frame; the vehicles land
  // failsafe_land_after_s after a loss unless a link takes command.
  Authority(double command_silence_s, double failsafe_land_after_s)
      : silence_s_(command_silence_s), land_after_s_(failsafe_land_after_s) {}

  // The one transition function.
  AuthorityStep step(const AuthorityEvent& event);

  AuthorityState state() const { return state_; }
  std::uint32_t commander() const { return commander_; }  // 0 unless kHeld
  bool commands(std::uint32_t link) const {
    return state_ == AuthorityState::kHeld && commander_ == link;
  }
  double lost_at() const { return lost_at_; }  // < 0 unless kLost

 private:
  // Into `to` with `commander` (0: none); into kLost from elsewhere, the failsafe begins `now`.
  AuthorityStep go(AuthorityTransition t, AuthorityState to, std::uint32_t commander, double now);

  double silence_s_, land_after_s_;
  AuthorityState state_ = AuthorityState::kFree;
  std::uint32_t commander_ = 0;
  double lost_at_ = -1;
};

}  // namespace fms::link
