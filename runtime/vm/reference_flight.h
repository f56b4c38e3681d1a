// The reference a program asks for, flown without the NMPC (ARCHITECTURE.md, "Reference"): the
// sequencer runs the program's flight modes, tick by tick at the control step, on a vehicle
// that is exactly where its reference puts it (perfect tracking; the ground stops it at z = 0).
// The compiler's fence and envelope check and `fms plan` sample this one reference, so what they
// say is what the flight modes will fly: no second model of the modes exists to disagree.
#pragma once

#include <cstdint>
#include <functional>

#include <Eigen/Core>

#include "bytecode/bytecode.h"
#include "flight/mode.h"
#include "profile/vehicle_profile.h"
#include "vm/events.h"

namespace fms::vm {

struct ReferenceOptions {
  profile::VehicleProfile profile;
  double step_s = 0.05;  // the host's control tick (nmpc::NmpcConfig::step_s)
  // Simulated flight time after which the flight stops (a repeat of a million laps): the
  // result says it was cut short.
  double max_time_s = 4 * 3600.0;
  // false: an envelope breach is told in the sample and the mission flies on (every breach of
  // a program is found); true: it ends the flight in its failsafe, as it would in the air.
  bool stop_at_envelope_breach = true;
};

// One tick of the reference: where the vehicle is told to be at t, and which instruction asked.
struct ReferenceSample {
  double t = 0;
  flight::Kinematics vehicle;  // the state this tick saw (the reference one tick earlier)
  flight::Setpoint setpoint;   // the reference at t, after the tick
  bool on_ground = false;
  bool in_mission = false;  // a mission mode is in charge (false: holding, before or after)
  std::uint32_t pc = 0, line = 0;
  bytecode::Opcode op = bytecode::Opcode::kLand;
  // With stop_at_envelope_breach false: the envelope failsafe this tick would have entered.
  Failsafe breach = Failsafe::kNone;
};

struct ReferenceResult {
  bool completed = false;  // every instruction finished, no failsafe
  bool cut_short = false;  // max_time_s reached first
  double duration_s = 0;   // until the mission was complete (or the flight stopped)
  std::uint64_t ticks = 0;
  Failsafe failsafe = Failsafe::kNone;  // the first one, if any
  std::string failsafe_message;
};

// Flies `program` (verified first: an invalid one returns its complaint in failsafe_message with
// failsafe kModeFailed and no sample) from `start`, calling on_sample once per tick (optional)
// and on_event for every sequencer event (optional). Stops when the mission is complete, at the
// first failsafe, or at max_time_s.
ReferenceResult fly_reference(const bytecode::Program& program, const flight::Kinematics& start,
                              const ReferenceOptions& options,
                              const std::function<void(const ReferenceSample&)>& on_sample = {},
                              const std::function<void(const Event&)>& on_event = {});

}  // namespace fms::vm
