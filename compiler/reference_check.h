// The envelope on the path: the program flown on the flight modes' own reference
// (vm/reference_flight.h: the sequencer and the modes, without the NMPC), every tick checked by
// the sequencer's own failsafes (geofence, ceiling, floor, speed, a mode that does not end). So
// what the compiler and the gate accept is what the flight modes fly, turns, swings and braking
// included: the two cannot disagree, by construction. Internal to the compiler library; the
// compiler (lower.cpp) and the gate (gate.cpp) both run it.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "bytecode/bytecode.h"
#include "compiler/compiler.h"
#include "profile/vehicle_profile.h"

namespace fms::compiler {

// Simulated flight after which the check stops (a loop of a million laps); beyond it only the
// envelope's point rules hold, and the compiler says so.
inline constexpr double kReferenceBudgetS = 4 * 3600.0;

struct ReferenceFinding {
  std::size_t pc = 0;  // the instruction in charge when the reference broke the envelope
  std::string message;
};

struct ReferenceCheck {
  // One per breach (a run of ticks outside the envelope), at most one per instruction, in the
  // order flown; a mode that does not end stops the flight there.
  std::vector<ReferenceFinding> errors;
  bool checked = false;    // false: the start is unknown (airborne, no position)
  bool cut_short = false;  // flew past kReferenceBudgetS unbroken
  double flight_s = 0;     // the reference's duration, as far as it was flown
};

// The program must already be verified (bytecode::verify).
ReferenceCheck check_reference(const bytecode::Program& program,
                               const profile::VehicleProfile& profile, const StartState& start);

// The sentence a cut-short check adds as a warning.
std::string reference_cut_short_message();

}  // namespace fms::compiler
