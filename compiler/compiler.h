// The VCL compiler library: source text -> diagnostics + verified bytecode. Used by vclc, by
// fms fly (which compiles .vcl on the fly) and by dynamic mode (VCL streamed in while flying).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "bytecode/bytecode.h"
#include "profile/vehicle_profile.h"

namespace fms::compiler {

enum class Severity { kError, kWarning, kNote };

// One finding, from any door: VCL source, an imported .plan / .waypoints file, the gate on
// bytecode, a dynamic-mode fragment. `where()` names its place as a person reads it, and
// diagnostics_json (compiler/diagnostics_json.h) writes it in the one schema of docs/vcl.md.
struct Diagnostic {
  std::string file;  // the file, or the fragment's name (fragment_name)
  std::uint32_t line =
      0;  // 1-based line of the file's text (or the instruction's, for the gate); 0: none
  std::uint32_t col =
      0;  // 1-based, in characters; 0: none (the gate, an import, the file as a whole)
  Severity severity = Severity::kError;
  std::string message;
  // Where a line number alone would mislead:
  int item = -1;          // a mission item of an imported file (QGroundControl's numbering, home 0)
  int command = -1;       // that item's MAV_CMD, -1 when unknown
  int instruction = -1;   // the gate's: the instruction's index, as the disassembly numbers it
  bool fragment = false;  // `file` names a dynamic-mode fragment, not a file
};

// The place of a diagnostic as a person reads it: "line 7", "item 2 (command 16)" (a .plan
// item), "line 12, item 2 (command 16)" (a .waypoints item), "instruction 3 (line 7)" (the
// gate; "(item 2)" for a program imported from a .plan), "fragment 1 at t=30 s, line 1", or ""
// for the file as a whole.
std::string where(const Diagnostic& d);

// ---- what a program's line table counts ---------------------------------------------------
//
// A program's source name (bytecode::Program::source_name, and so vm::Event::source) says what
// the numbers in its line table are: the lines of a VCL file or fragment, or, for a program
// imported from a QGroundControl .plan or QGC WPL file (named so: .plan, .waypoints, .wpl), the
// mission item each instruction came from (the importer writes item numbers, not the lines of
// the VCL it generated). A fragment is named where it came from, "fragment 1 at t=30 s".

// True when `source_name` names an imported mission, whose line table holds mission items.
bool numbers_items(std::string_view source_name);
// The name a door gives the n-th dynamic-mode fragment (1-based) submitted at t_s seconds:
// "fragment 1 at t=30 s".
std::string fragment_name(std::size_t number, double t_s);
// How to name line `line` of program `source` for a person: "line 7", "item 2"; when `source`
// is not `mission` (the vehicle's mission: a fragment, a failsafe's Land) the source is named
// too: "fragment 1 at t=30 s, line 1". An empty mission means: source is the mission.
std::string line_label(std::string_view source, std::uint32_t line, std::string_view mission = {});

// Where the mission starts; dynamic mode compiles against the vehicle's current state.
struct StartState {
  double x = 0, y = 0, z = 0;  // NED m
  double heading = 0;          // rad
  bool airborne = false;       // if false, the first flight command must be TakeoffTo
  // If false (and not airborne), the vehicle is taken to stand on the ground below the
  // mission's first TakeoffTo target when abs, at the origin when rel.
  bool position_given = false;
  // Dynamic mode, a fragment that starts at once: the vehicle's velocity (NED m/s). Its first
  // leg then swings out as after a pass-by, and is checked against the geofence so.
  double vx = 0, vy = 0, vz = 0;
};

// Where a program's vehicle stands when nothing says otherwise (not airborne, no position
// given): on the ground below its first flight command when that is an abs TakeoffTo, else at
// the origin. The compiler's path check, the gate and every door that flies (the loader's
// default_start) take this one rule.
StartState default_start(const fms::bytecode::Program& program);

struct CompileOptions {
  std::string file_name = "<input>";
  fms::profile::VehicleProfile profile;
  StartState start;
  // A fragment (dynamic mode: commands appended to a mission in flight) skips the
  // end-of-mission checks such as "never lands".
  bool fragment = false;
  unsigned threads = 0;  // front-end worker threads; 0 = hardware concurrency (at most 2)
};

struct CompileResult {
  bool ok = false;  // no errors; warnings allowed
  fms::bytecode::Program program;
  std::vector<Diagnostic> diagnostics;
  std::size_t error_count() const;
  std::size_t warning_count() const;
};

CompileResult compile(std::string_view source, const CompileOptions& options);

// "file:line:col: error: message", then the source line and a caret under the column. A
// diagnostic of the gate (col 0) reads "file: instruction 3 (line 7, FlyTo): message".
std::string format_diagnostic(const Diagnostic& d, std::string_view source = {});
const char* severity_name(Severity s);

// ---- the gate before flight --------------------------------------------------------------
//
// Checks a program against the vehicle that will fly it, whatever made the program (this
// compiler, a .vclb file, an upload, the planner): the bytecode verifier first, then the same
// envelope and structure rules that compile() applies to source (envelope.cpp, the one
// definition): speed, altitude band (floor and ceiling), turn radius, TakeoffTo first, only
// TakeoffTo after Land, the start and abs targets inside the geofence, then the path (every leg,
// turn, arc, swing and braking, every lap of every loop) on the reference the flight modes fly
// (reference_check.cpp). start is where the vehicle is now (airborne or on the ground, its velocity
// for a fragment that replaces the rest of a mission). A fragment skips the end-of-mission
// warnings. Each diagnostic has file = file_name, line = the instruction's source line from the
// line table (0 if none), col = 0, and a message "instruction 3 (line 7, FlyTo): ..." (index as in
// the disassembly). Any error means: do not fly it.
std::vector<Diagnostic> check_program(const fms::bytecode::Program& program,
                                      const fms::profile::VehicleProfile& profile,
                                      const StartState& start, const std::string& file_name,
                                      bool fragment = false);
std::size_t error_count(const std::vector<Diagnostic>& diagnostics);

// The VCL keywords as a mission writes them ("TakeoffTo", "abs", "heading", "knots", ...), in the
// order of the compiler's one keyword table (frontend/keywords.cpp); the console completes them.
std::vector<std::string> keywords();

// Empty if the ANTLR runtime loaded at run time is the version the front end was written
// against (checked once, at the first call); else why compile() refuses every source.
const std::string& antlr_runtime_problem();

}  // namespace fms::compiler
