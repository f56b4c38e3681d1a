// Mission exchange with the ground-station ecosystem: QGroundControl `.plan` (JSON) and
// `QGC WPL 110` (text) files, in and out, anchored at a geodetic home (docs/mission-exchange.md).
//
//   export: verified bytecode -> MAVLink mission items (flown on paper, rel resolved, arcs
//           sampled) -> .plan / .waypoints text
//   import: .plan / .waypoints text -> mission items -> VCL text -> the VCL compiler (the same
//           checks, the same bytecode as a .vcl mission); diagnostics name the file and item,
//           and the program's line table holds the item of each instruction.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "bytecode/bytecode.h"
#include "compiler/compiler.h"
#include "profile/vehicle_profile.h"
#include "result/result.h"

namespace fms::exchange {

enum class Format { kVcl, kPlan, kWpl };

// The file's format from its content (a `QGC WPL` first line, a JSON object), else from its
// extension (.plan, .waypoints, .wpl); kVcl for everything else.
Format detect_format(std::string_view path, std::string_view text);
const char* format_name(Format f);  // "vcl", "plan", "wpl"

// One finding about an imported file. `item` is the mission item number as QGroundControl
// shows it (home 0, the first item 1); `line` is the text line for WPL files (0 otherwise).
struct Diagnostic {
  std::string file;
  std::uint32_t line = 0;
  int item = -1;     // -1: about the file, not one item
  int command = -1;  // the item's MAV_CMD, -1 when unknown
  compiler::Severity severity = compiler::Severity::kError;
  std::string message;
};

// "FILE: item 7 (command 16): error: message", "FILE:12: item 7 (command 16): ..." for WPL,
// "FILE: error: message" for the file as a whole.
std::string format_diagnostic(const Diagnostic& d);
// The same finding as the compiler's diagnostic (item and command kept, col 0), for the one
// diagnostics schema (compiler/diagnostics_json.h).
compiler::Diagnostic to_compiler(const Diagnostic& d);

struct ImportOptions {
  // The profile, start state and file name the generated VCL is compiled with. file_name is the
  // imported file's name (diagnostics name it).
  compiler::CompileOptions compile;
  // The local frame's origin: this if given, else the file's own home (.plan
  // plannedHomePosition, WPL item 0), else compile.profile.home.
  std::optional<profile::Home> home;
};

struct ImportResult {
  bool ok = false;  // no errors; warnings allowed
  bytecode::Program program;
  std::string vcl;  // the equivalent VCL (also when the compile failed, if it got that far)
  profile::Home origin;
  std::vector<Diagnostic> diagnostics;
  std::size_t error_count() const;
  std::size_t warning_count() const;
};

// The one entry point for loaders (vclc, fms fly): a .plan or QGC WPL file's text to a verified
// program. The format is detected from the text (detect_format with the file name).
ImportResult import_mission(std::string_view text, const ImportOptions& options);

struct ExportOptions {
  profile::VehicleProfile profile;  // home, geofence, radii, cruise speed
  compiler::StartState start;       // as the program was compiled with
};

struct ExportedMission {
  std::string text;       // the file's contents
  std::size_t items = 0;  // mission items written (without home)
};

// Bytecode to a file of the given format (kPlan or kWpl). The program must be verified.
Result<ExportedMission> export_mission(const bytecode::Program& program, Format format,
                                       const ExportOptions& options);

// Arcs are sampled at equal angles of at most this much, fewer where the chord's sagitta stays
// within kArcSagittaM: every sampled waypoint lies on the arc, the segments within that of it.
inline constexpr double kArcMaxStepDeg = 30.0;
inline constexpr double kArcSagittaM = 0.5;
// The largest mission a file may hold (MAVLink numbers items with a uint16).
inline constexpr std::size_t kMaxItems = 65535;

}  // namespace fms::exchange
