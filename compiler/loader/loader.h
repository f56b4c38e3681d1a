// The one loader of every front end (vclc, fms fly, fms serve, the console and the link).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bytecode/bytecode.h"
#include "compiler/compiler.h"
#include "profile/vehicle_profile.h"

namespace fms::loader {

// Loads a mission for a vehicle with `profile`, led by the file's name: a `.vclb` is always
// read as bytecode, verified, and passed through the gate (compiler::check_program: the
// envelope and structure the compiler checks source against); a QGroundControl `.plan` or
// `QGC WPL 110` file is imported; anything else is compiled as VCL source (with `start` as the
// vehicle's position when given). A program with no flight command is refused. Diagnostics are
// returned, not printed.
struct LoadedMission {
  bool ok = false;
  bool io_error = false;  // the file could not be read (exit status 2, not 1)
  bytecode::Program program;
  std::vector<compiler::Diagnostic> diagnostics;  // format with `source`
  std::vector<std::string> formatted;             // diagnostics already formatted (imports)
  std::string source;                             // the text, for formatting diagnostics
  std::string error;  // a one-line reason when !ok, besides any diagnostics
};
LoadedMission load_mission(const std::string& path, const profile::VehicleProfile& profile,
                           const std::optional<Eigen::Vector2d>& start = std::nullopt);

// Where a mission's vehicle starts by default: on the ground below its first flight command
// when that is an abs TakeoffTo, else at the origin.
Eigen::Vector2d default_start(const bytecode::Program& program);

// True when the program has at least one flight instruction.
bool has_flight(const bytecode::Program& program);

}  // namespace fms::loader
