#include "vm/events.h"

namespace fms::vm {

const char* to_string(EventKind k) {
  switch (k) {
    case EventKind::kModeStarted:
      return "started";
    case EventKind::kModeFinished:
      return "done";
    case EventKind::kModeFailed:
      return "failed";
    case EventKind::kModeTimedOut:
      return "timeout";
    case EventKind::kModePreempted:
      return "preempted";
    case EventKind::kFailsafe:
      return "failsafe";
    case EventKind::kPaused:
      return "paused";
    case EventKind::kResumed:
      return "resumed";
    case EventKind::kAborted:
      return "aborted";
    case EventKind::kCommandsQueued:
      return "queued";
    case EventKind::kMissionComplete:
      return "mission complete";
  }
  return "?";
}

const char* to_string(RunState s) {
  switch (s) {
    case RunState::kEmpty:
      return "empty";
    case RunState::kRunning:
      return "running";
    case RunState::kPaused:
      return "paused";
    case RunState::kHolding:
      return "holding";
    case RunState::kIdle:
      return "idle";
  }
  return "?";
}

const char* to_string(Failsafe f) {
  switch (f) {
    case Failsafe::kNone:
      return "none";
    case Failsafe::kModeTimeout:
      return "mode timeout";
    case Failsafe::kModeFailed:
      return "mode failed";
    case Failsafe::kGeofence:
      return "geofence breach";
    case Failsafe::kAltitudeFloor:
      return "altitude floor breach";
    case Failsafe::kOverspeed:
      return "overspeed";
  }
  return "?";
}

}  // namespace fms::vm
