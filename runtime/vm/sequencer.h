// The sequencer VM (paper Section 3.3): fetches one flight instruction, runs its flight mode
// until the mode reports done, failed or timed out, then fetches the next. Control flow
// (Repeat/Next) runs without taking a tick. Batch mode loads a whole mission; dynamic mode
// queues verified fragments while flying (append, insert as next, replace the rest), and
// pause / resume / abort. Failsafes (mode timeout, mode failure, geofence or ceiling breach,
// altitude floor breach, persistent overspeed) put the vehicle into hover and say why. The
// persistent tracker fallback is the vehicle host's failsafe (host::HostConfig), not this one's.
//
// Threads: tick(), reference() and report_tracker() belong to the control thread. submit(),
// pause(), resume(), abort(), status() and take_events() may be called from any thread: commands
// are queued under a mutex and applied at the start of the next tick, the status snapshot is
// copied under its own mutex.
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bytecode/bytecode.h"
#include "flight/mode.h"
#include "profile/vehicle_profile.h"
#include "result/result.h"
#include "tracker/tracker.h"
#include "vm/events.h"

namespace fms::vm {

enum class Placement {
  kAppend,       // after everything queued
  kInsertNext,   // right after the mode in progress
  kReplaceRest,  // drop everything queued and cut the mode in progress short
};

using ModeFactory = std::function<std::unique_ptr<flight::Mode>(const bytecode::Instruction&,
                                                                const profile::VehicleProfile&)>;

struct SequencerOptions {
  profile::VehicleProfile profile;
  // A mode's timeout: timeout_factor x its nominal duration + timeout_margin_s.
  double timeout_factor = 1.5;
  double timeout_margin_s = 10.0;
  // The envelope in flight (the gate checked the program against it before it flew): below
  // profile.floor_m by more than this margin outside TakeoffTo and Land, and faster than
  // overspeed_factor x profile.max_speed_mps for overspeed_persist_s, trigger failsafes.
  double floor_margin_m = 0.5;
  double overspeed_factor = 1.1;
  double overspeed_persist_s = 1.0;
  // Control-flow instructions allowed in one tick before the fetch yields to the next tick
  // (a crafted nest of empty loops must not stall the control loop).
  std::uint32_t max_control_steps_per_tick = 4096;
  ModeFactory make_mode = flight::make_mode;  // tests inject failing modes here
  // When set, an envelope breach (fence, ceiling, floor, speed) is told here and the mission
  // flies on instead of entering the failsafe: the reference check (vm/reference_flight.h)
  // finds every breach of a program, not only the first.
  std::function<void(Failsafe, const std::string&)> observe_envelope;
  // Asked, when the running mode times out or fails, for a cause the sequencer cannot see
  // (the host: another vehicle whose separation holds this one off the mode's goal): a clause
  // that the message continues with after ": " ("FlyTo did not complete by its timeout: held
  // ..."), or empty. Control thread.
  std::function<std::string(const Eigen::Vector3d& goal)> explain_unfinished;
};

class Sequencer {
 public:
  explicit Sequencer(SequencerOptions options = {});
  ~Sequencer();
  Sequencer(const Sequencer&) = delete;
  Sequencer& operator=(const Sequencer&) = delete;

  // Batch mode: the mission, replacing anything loaded or queued. Fails with the verifier's
  // complaint (and changes nothing) if the program is not valid bytecode.
  Result<> load(bytecode::Program program);

  // One control tick at time t with the vehicle's (observed) state: applies queued commands,
  // checks failsafes and the running mode's completion, fetches and starts the next mode.
  void tick(const flight::Kinematics& now, double t);
  // The reference over the horizon: out[k] = y_d(t + k dt), from the mode now in charge.
  void reference(double t, double dt, std::span<flight::Setpoint> out) const;
  // The tracker's statistics for the tick just flown (for the status).
  void report_tracker(const tracker::TrackerStats& stats, double t);

  // Dynamic mode, any thread. submit() verifies the fragment first; an invalid one changes
  // nothing and fails with why.
  Result<> submit(bytecode::Program fragment, Placement placement);
  void pause();
  void resume();
  void abort();

  Status status() const;
  std::vector<Event> take_events();

  // Control thread: the program is finished (or ended by a failsafe/abort) and nothing is queued.
  bool finished() const;
  // Finished because every instruction completed, without failsafe or abort.
  bool completed() const { return state_ == RunState::kIdle && !ended_abnormally_; }
  RunState state() const { return state_; }

 private:
  struct Frame {
    std::string source;
    std::vector<bytecode::Instruction> code;
    std::uint32_t pc = 0;
    std::vector<std::uint32_t> loops;  // counters of the open Repeat loops, innermost last
  };
  struct Request {
    enum Kind { kSubmit, kPause, kResume, kAbort } kind;
    Placement placement = Placement::kAppend;
    std::shared_ptr<Frame> frame;
  };
  // What the running mission mode came from, for events and the status.
  struct Current {
    std::string source;
    std::uint32_t pc = 0, line = 0;
    const char* command = "";
    double deadline = 0, max_err_m = 0;
    bytecode::Opcode op = bytecode::Opcode::kLand;
  };

  void apply(Request& request);
  bool step();  // fetches and executes one instruction; false when there is nothing to run
  void start_mode(const Frame& frame, std::uint32_t pc, const bytecode::Instruction& ins);
  void end_mode(EventKind kind, const std::string& message);
  // "COMMAND WHAT", continued by options_.explain_unfinished's cause when it has one.
  std::string unfinished(const char* what) const;
  void enter_failsafe(Failsafe why, const std::string& message);
  // The envelope failsafes (fence, ceiling, floor, speed) for the state seen this tick: the
  // one to enter and why, or kNone.
  Failsafe envelope_breach(const flight::Kinematics& now, double t, std::string& why);
  void hold(std::unique_ptr<flight::Mode> mode);
  void emit(EventKind kind, const std::string& message = {});
  void publish();
  const flight::Mode* in_charge() const;
  std::uint32_t queued() const;
  // The last flight instruction not yet fetched, if any (cached: the queue changes rarely).
  const bytecode::Instruction* last_queued_flight();
  // Lookahead: the flight instruction step() would start after the running mode (following
  // Repeat/Next without changing anything), or nullptr. Told to the running mode.
  const bytecode::Instruction* peek_next_flight() const;
  void tell_next();

  SequencerOptions options_;
  // Control-thread state.
  std::deque<Frame> frames_;
  std::unique_ptr<flight::Mode> active_;  // the mission mode (suspended while paused)
  std::unique_ptr<flight::Mode> hold_;    // flown when not running
  Current current_;
  // Lookahead: the queue changed since the running mode was last told its successor; the
  // hand-over of the mode just done, which the next mode starts from (same tick only).
  bool next_changed_ = false;
  std::optional<flight::Handover> handover_;
  RunState state_ = RunState::kEmpty;
  bool ended_abnormally_ = false;
  bool gap_hold_ = false;
  bool queue_changed_ = true;
  const bytecode::Instruction* last_queued_flight_ =
      nullptr;  // hold_ is bridging two modes the fetch budget kept apart
  Failsafe last_failsafe_ = Failsafe::kNone;
  double overspeed_since_ = -1;
  tracker::TrackerStats tracker_;
  flight::Kinematics now_;
  double t_ = 0;
  std::uint64_t ticks_ = 0;

  // Shared with other threads.
  std::atomic<bool> has_requests_{false};
  std::mutex request_mutex_;
  std::vector<Request> requests_;
  mutable std::mutex status_mutex_;
  Status status_;
  std::mutex event_mutex_;
  std::vector<Event> events_;
};

}  // namespace fms::vm
