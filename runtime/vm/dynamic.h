// Dynamic VCL (paper Section 3.3): text arriving while the vehicle flies is compiled with the
// same compiler and checks as a mission, against the vehicle's current state (position, heading,
// airborne or not), and only then queued. Bytecode fragments (an upload, the planner) pass the
// same gate (compiler::check_program) against the same state before they are queued. A fragment
// that fails changes nothing.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "compiler/compiler.h"
#include "vm/sequencer.h"

namespace fms::vm {

struct DynamicResult {
  bool ok = false;
  std::vector<compiler::Diagnostic> diagnostics;  // errors and warnings, as vclc reports them
  std::string error;                              // a one-line summary when !ok
};

// Height above the ground below which a vehicle counts as landed for the compiler's
// "first command must be TakeoffTo" rule.
inline constexpr double kAirborneAboveM = 0.3;

// Where a fragment placed so would start: the vehicle's position and heading now, airborne or
// not after what it is placed behind, its velocity if it replaces the rest.
compiler::StartState fragment_start(const Status& now, Placement placement);

DynamicResult submit_vcl(Sequencer& sequencer, std::string_view source, Placement placement,
                         const profile::VehicleProfile& profile,
                         const std::string& name = "<dynamic>");

// A bytecode fragment: the gate against the vehicle's state, then the queue.
DynamicResult submit(Sequencer& sequencer, bytecode::Program fragment, Placement placement,
                     const profile::VehicleProfile& profile, const std::string& name = "<dynamic>");

}  // namespace fms::vm
