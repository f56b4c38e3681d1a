// What the sequencer tells the world: events as they happen, and a status snapshot.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "tracker/tracker.h"

namespace fms::vm {

enum class EventKind {
  kModeStarted,
  kModeFinished,   // the mode's completion test passed
  kModeFailed,     // the mode reported failure (then a failsafe)
  kModeTimedOut,   // the mode ran past its timeout (then a failsafe)
  kModePreempted,  // cut short by a replace-the-rest command or an abort
  kFailsafe,       // the vehicle was put into hover; message says why
  kPaused,
  kResumed,
  kAborted,
  kCommandsQueued,   // a dynamic-mode fragment was accepted
  kMissionComplete,  // no instruction left; holding
};
const char* to_string(EventKind k);

struct Event {
  EventKind kind = EventKind::kModeStarted;
  double t = 0;            // s
  std::string source;      // the program the instruction belongs to (mission file or fragment)
  std::uint32_t pc = 0;    // its index in that program
  std::uint32_t line = 0;  // its source line (0 when not about an instruction)
  std::string command;     // "FlyTo", ... (empty when not about an instruction)
  std::string message;
  double max_err_m = 0;  // largest |position - reference| while the mode ran (mode ends)
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();  // the mode's goal (mode events)
};

enum class RunState {
  kEmpty,    // nothing loaded yet
  kRunning,  // flying the program
  kPaused,   // holding; resume continues the suspended mode
  kHolding,  // after an abort or a failsafe: holding, waiting for commands
  kIdle,     // the program is finished: holding, waiting for commands
};
const char* to_string(RunState s);

enum class Failsafe {
  kNone,
  kModeTimeout,
  kModeFailed,
  kGeofence,       // outside the fence or above the ceiling
  kAltitudeFloor,  // below the profile's floor outside take-off and landing
  kOverspeed,      // persistently faster than the profile's maximum speed
};
const char* to_string(Failsafe f);

// A copy of the sequencer's state, cheap to take from any thread (no heap).
struct Status {
  double t = 0;
  std::uint64_t ticks = 0;
  RunState state = RunState::kEmpty;
  const char* mode = "";     // the mode producing the reference ("Hold" while paused/holding)
  const char* command = "";  // the mission instruction in progress, if any
  std::uint32_t pc = 0;
  std::uint32_t line = 0;
  // The program that instruction came from (bytecode::Program::source_name), which says what
  // `line` counts: an imported mission's line table holds items (compiler::line_label). Shared,
  // so that copying a status (each tick, on the host's watch) allocates nothing; null: none yet.
  std::shared_ptr<const std::string> source;
  double progress = 0;  // of the mission mode, 0..1
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  double heading = 0;
  tracker::TrackerStats tracker;
  Failsafe last_failsafe = Failsafe::kNone;
  std::uint32_t queued_instructions = 0;  // not yet fetched
  // Where the vehicle will be for a command queued now (dynamic mode compiles against it): on
  // the ground once the mode in progress is over (it is a Land, or nothing runs and the vehicle
  // stands on the ground), and once everything queued has run.
  bool on_ground_after_current = true;
  bool on_ground_after_queue = true;
};

}  // namespace fms::vm
