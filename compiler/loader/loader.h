// The one mission loader of every door: `vclc` (--check, --disasm, compiling, --emit), `fms fly`,
// `fms serve --mission`, and the console's `load`, in-process and over the link. Each door reads
// the file where the operator is (the console sends its contents over the link) and hands the
// name and the bytes here; what the bytes are, and what is refused, is decided once, here.
//
//   kind:     a `.vclb` name or the bytecode magic at the start: bytecode, whatever else the
//             bytes look like (a damaged one is bad bytecode, never VCL source); else a
//             QGroundControl `.plan` or `QGC WPL 110` file, by its content then its extension
//             (exchange::detect_format); else VCL source.
//   bytecode: the verifier (`FILE: bad bytecode (why)`: an empty file, a damaged magic, ...),
//             then the gate (compiler::check_program: the envelope and structure the compiler
//             checks source against) for the vehicle and its start.
//   .plan / WPL: imported (exchange::import_mission) and compiled with the same checks.
//   VCL:      compiled (compiler::compile) against the vehicle's profile and start.
//   then:     a program with no flight command (an empty file, comments only) is refused:
//             `FILE: no flight command: nothing to fly`.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "bytecode/bytecode.h"
#include "compiler/compiler.h"
#include "compiler/exchange/exchange.h"
#include "profile/vehicle_profile.h"

namespace fms::loader {

enum class Kind { kVcl, kBytecode, kPlan, kWpl };
const char* kind_name(Kind kind);  // "VCL source", "bytecode", ".plan", "QGC WPL"
Kind detect_kind(std::string_view name, std::string_view contents);

struct LoadOptions {
  LoadOptions() = default;
  explicit LoadOptions(profile::VehicleProfile vehicle) : profile(std::move(vehicle)) {}

  profile::VehicleProfile profile;
  // Where the vehicle is. By default (position not given, not airborne) it stands on the ground
  // below the mission's first abs TakeoffTo, or at the origin (default_start); the console gives
  // its vehicle's state now, `vclc --airborne` a vehicle already flying.
  compiler::StartState start;
  // An import's local origin (vclc --home); default: the file's own home, else the profile's.
  std::optional<profile::Home> home;
  // false: bytecode is verified but not gated, so that `vclc --disasm` shows a program the
  // gate refuses. Every door that flies or checks gates.
  bool gate = true;
};

struct LoadedMission {
  bool ok = false;
  bool io_error = false;  // the file could not be read (exit status 2, not 1)
  Kind kind = Kind::kVcl;
  bytecode::Program program;
  std::vector<compiler::Diagnostic> diagnostics;         // the compiler's or the gate's
  std::vector<exchange::Diagnostic> import_diagnostics;  // an import's, by item
  std::string source;    // VCL source, for formatting `diagnostics` (empty otherwise)
  std::string vcl;       // an import's VCL translation
  profile::Home origin;  // an import's local origin
  std::string error;     // a one-line reason when !ok, besides any diagnostics

  // Every diagnostic as the compiler's, in order: the compiler's or the gate's, then an
  // import's (with its item): what compiler::diagnostics_json writes in the one schema.
  std::vector<compiler::Diagnostic> all_diagnostics() const;
  std::size_t error_count() const;  // error diagnostics, plus one for `error`
  std::size_t warning_count() const;
  // Everything to tell the operator, errors and warnings in order, one entry each: a compiler
  // diagnostic with its source line and caret (when with_source), an import's, then `error`.
  // No entry ends with a newline.
  std::vector<std::string> messages(bool with_source = true) const;
};

// The one loader: `name` is the file's name (for the kind and in every message), `contents`
// its bytes.
LoadedMission load_mission(const std::string& name, std::string_view contents,
                           const LoadOptions& options);
// Reads the file at `path` (io::read_file; io_error and the reason in `error` if it cannot: "cannot
// read PATH: No such file or directory", "... Permission denied", "... Is a directory"), then
// load_mission.
LoadedMission load_mission_file(const std::string& path, const LoadOptions& options);

// Where a mission's vehicle starts by default: on the ground below its first flight command
// when that is an abs TakeoffTo, else at the origin.
Eigen::Vector2d default_start(const bytecode::Program& program);

// True when the program has at least one flight instruction.
bool has_flight(const bytecode::Program& program);

}  // namespace fms::loader
