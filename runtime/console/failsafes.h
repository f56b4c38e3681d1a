// The failsafes, one row each: the name `status` and the events give it, who owns it, what
// trips it and what the vehicle then does. The one list of them (docs/operator-guide.md,
// "Failsafes at the console", and docs/link.md document it); the console's service maps the
// sequencer's, the host's and the link's failsafes to these names.
#pragma once

#include <array>
#include <string_view>

#include "link/server.h"
#include "vm/events.h"

namespace fms::console {

struct FailsafeInfo {
  const char* name;     // in status ("failsafe": NAME) and events ("failsafe": NAME)
  const char* owner;    // "vm" (the sequencer), "host" (the vehicle host), "link" (fms serve)
  const char* trigger;  // what trips it
  const char* doing;    // what the vehicle does once it has tripped, as status says it
  bool lands;       // it ends in a landing (its end is "failsafe landed", not "mission complete")
  vm::Failsafe vm;  // the sequencer's failsafe it is (kNone for the others)
  // How its event message begins when that is not "NAME: " (the host's crash), else "". The
  // sequencer's begin with its own name for them (vm::to_string).
  const char* prefix;
};

inline constexpr std::array<FailsafeInfo, 9> kFailsafes = {{
    {"mode_timeout", "vm", "a mode ran past its timeout (1.5 x its planned duration + 10 s)",
     "hovering", false, vm::Failsafe::kModeTimeout, ""},
    {"mode_failed", "vm", "a mode reported failure", "hovering", false, vm::Failsafe::kModeFailed,
     ""},
    {"tracker_fallback", "host", "no solved plan for 20 control steps (1 s) in a row",
     "landing under the fallback controller", true, vm::Failsafe::kNone, ""},
    {"geofence", "vm", "outside the geofence or above the ceiling", "holding inside the fence",
     false, vm::Failsafe::kGeofence, ""},
    {"altitude_floor", "vm", "below the floor outside take-off and landing",
     "holding above the floor", false, vm::Failsafe::kAltitudeFloor, ""},
    {"overspeed", "vm", "persistently faster than the profile's maximum speed", "hovering", false,
     vm::Failsafe::kOverspeed, ""},
    {"wind", "host", "the averaged estimated wind above the vehicle's limit for 3 s", "landing",
     true, vm::Failsafe::kNone, ""},
    {"crash", "host", "ground contact faster than 1.5 m/s", "stopped (crashed)", false,
     vm::Failsafe::kNone, "crashed into the ground"},
    {link::kLostLinkFailsafe, "link",
     "the commanding console's link lost (closed without 'release', or silent for 3 s)", "hovering",
     true, vm::Failsafe::kNone, ""},
}};

inline const FailsafeInfo* failsafe_named(std::string_view name) {
  for (const FailsafeInfo& f : kFailsafes)
    if (name == f.name) return &f;
  return nullptr;
}

// The failsafe a failsafe event's message is about: the sequencer's by its own name for it
// (vm::to_string), which begins the message it gives; the others' by "NAME: " or their prefix.
inline const FailsafeInfo* failsafe_of_message(std::string_view message) {
  for (const FailsafeInfo& f : kFailsafes) {
    if (f.vm != vm::Failsafe::kNone) {
      if (message.starts_with(std::string_view(vm::to_string(f.vm)))) return &f;
    } else if (*f.prefix ? message.starts_with(f.prefix)
                         : message.starts_with(f.name) &&
                               message.substr(std::string_view(f.name).size()).starts_with(": ")) {
      return &f;
    }
  }
  return nullptr;
}

// The events of a failsafe after the one that trips it (vm::EventKind::kFailsafe), the
// service's own (docs/link.md, "Telemetry"): the lost-link failsafe lands the vehicle, could not
// act, is called off; a failsafe's landing is over (instead of the vm's "mission complete").
inline constexpr const char* kFailsafeLanding = "failsafe landing";
inline constexpr const char* kFailsafeFailed = "failsafe failed";
inline constexpr const char* kFailsafeCalledOff = "failsafe called off";
inline constexpr const char* kFailsafeLanded = "failsafe landed";

inline const FailsafeInfo* failsafe_of(vm::Failsafe f) {
  for (const FailsafeInfo& row : kFailsafes)
    if (row.vm == f && f != vm::Failsafe::kNone) return &row;
  return nullptr;
}

}  // namespace fms::console
