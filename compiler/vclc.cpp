// vclc: the VCL compiler tool. See `vclc --help` and docs/vcl.md.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "bytecode/disasm.h"
#include "cli/cli.h"
#include "compiler/compiler.h"
#include "compiler/diagnostics_json.h"
#include "compiler/exchange/exchange.h"
#include "compiler/loader/loader.h"
#include "io/read_file.h"

namespace {

using fms::cli::kExitOk;
using fms::cli::kExitRejected;
using fms::cli::kExitUsage;
constexpr std::size_t kMaxPrintedDiagnostics = 50;

constexpr const char* kModes =
    "Compiles a Vehicle Control Language mission into verified bytecode (MISSION.vclb beside "
    "it, or -o OUT), checks it (--check: diagnostics only; a .vclb is checked by the gate "
    "before flight against the vehicle, docs/vehicle-profile.md), prints its instructions "
    "(--disasm, a mission or a bytecode file), writes it as a QGroundControl .plan or QGC WPL "
    "110 file (--emit plan|wpl), or prints an imported .plan/.waypoints file as VCL (--emit vcl; "
    "docs/mission-exchange.md). MISSION may be a .vcl, .vclb, .plan or .waypoints file. Exit "
    "status: 0 compiled (warnings allowed), 1 mission rejected, 2 usage or I/O error.";

struct Args {
  enum class Mode { kCompile, kCheck, kDisasm } mode = Mode::kCompile;
  std::string input;
  std::string output;
  std::string vehicle;
  bool airborne = false;
  bool json = false;
  std::string emit;  // "", "plan", "wpl", "vcl"
  std::optional<fms::profile::Home> home;
};

// "LAT,LON,ALT" in degrees, degrees, metres AMSL.
std::optional<fms::profile::Home> parse_home(const std::string& text) {
  if (text.empty()) return std::nullopt;
  fms::profile::Home h;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%lf,%lf,%lf%c", &h.lat_deg, &h.lon_deg, &h.alt_m, &tail) != 3)
    return std::nullopt;
  if (!std::isfinite(h.lat_deg) || !std::isfinite(h.lon_deg) || !std::isfinite(h.alt_m) ||
      std::fabs(h.lat_deg) > 90 || std::fabs(h.lon_deg) > 180 || std::fabs(h.alt_m) > 1e4)
    return std::nullopt;
  return h;
}

// Writes through a temporary file and a rename, so a failed write never leaves half a file;
// "-" is standard output.
bool write_file_atomically(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  if (fms::cli::is_stdout(path)) {
    std::fwrite(bytes.data(), 1, bytes.size(), stdout);
    return std::fflush(stdout) == 0;
  }
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return false;
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      std::filesystem::remove(tmp);
      return false;
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) std::filesystem::remove(tmp, ec);
  return !ec;
}

// The command line, declared: `a` is filled by the parse.
void declare(CLI::App& app, Args& a, std::string& home) {
  app.add_option("MISSION", a.input, "a .vcl, .vclb, .plan or .waypoints file")
      ->required()
      ->type_name("");
  app.add_option("-o", a.output,
                 "output file, - for standard output (default: the mission's name with .vclb, "
                 ".plan or .waypoints)")
      ->type_name("OUT");
  app.add_option("--vehicle", a.vehicle,
                 "vehicle profile (JSON, docs/vehicle-profile.md; default: the built-in small "
                 "helicopter)")
      ->type_name("FILE");
  app.add_flag("--airborne", a.airborne,
               "the vehicle is already flying: the mission need not start with TakeoffTo");
  app.add_flag_callback(
      "--check", [&a] { a.mode = Args::Mode::kCheck; }, "report diagnostics only, write nothing");
  app.add_flag_callback(
      "--disasm", [&a] { a.mode = Args::Mode::kDisasm; },
      "print the instructions of a mission or a bytecode file");
  app.add_flag("--json", a.json, "one JSON object on stdout (with --check or --disasm)");
  app.add_option("--emit", a.emit,
                 "write the mission as a QGroundControl .plan (plan), a QGC WPL 110 file (wpl), "
                 "or print an imported .plan/.waypoints file as VCL (vcl)")
      ->type_name("plan|wpl|vcl")
      ->check(fms::cli::one_of({"plan", "wpl", "vcl"}));
  app.add_option("--home", home,
                 "the local frame's origin (degrees, degrees, m AMSL); default: the vehicle "
                 "profile's home (imports: the file's own home first)")
      ->type_name("LAT,LON,ALT")
      ->check(CLI::Validator(
          [](std::string& text) {
            return parse_home(text) ? std::string()
                                    : "'" + text + "' is not LAT,LON,ALT (degrees, degrees, m)";
          },
          ""));
}

// What only the whole line can tell.
void check_args(Args& a, const std::string& home) {
  a.home = parse_home(home);
  if (a.json && a.mode == Args::Mode::kCompile)
    fms::cli::usage_error("--json", "goes with --check or --disasm");
  if (!a.emit.empty() && a.mode != Args::Mode::kCompile)
    fms::cli::usage_error("--emit", "goes with compiling, not --check or --disasm");
  if (!a.output.empty() && a.mode != Args::Mode::kCompile)
    fms::cli::usage_error("-o", "goes with compiling, not --check or --disasm");
}

std::string default_output(const std::string& input, const char* extension) {
  std::filesystem::path p(input);
  p.replace_extension(extension);
  std::string out = p.string();
  return out == input ? out + extension : out;
}

bool write_text(const std::string& path, const std::string& text) {
  return write_file_atomically(path, std::vector<std::uint8_t>(text.begin(), text.end()));
}

// --emit plan / wpl: the program as mission items around the profile's (or --home) home.
int emit_exchange(const Args& a, const fms::bytecode::Program& program,
                  const fms::compiler::CompileOptions& options) {
  const bool plan = a.emit == "plan";
  fms::exchange::ExportOptions eo;
  eo.profile = options.profile;
  eo.start = options.start;
  const auto out = fms::exchange::export_mission(
      program, plan ? fms::exchange::Format::kPlan : fms::exchange::Format::kWpl, eo);
  if (!out) {
    std::fprintf(stderr, "vclc: %s: cannot export: %s\n", a.input.c_str(),
                 out.error().message.c_str());
    return kExitRejected;
  }
  const std::string path =
      a.output.empty() ? default_output(a.input, plan ? ".plan" : ".waypoints") : a.output;
  if (!write_text(path, out->text)) {
    std::fprintf(stderr, "vclc: %s: cannot write file: %s\n", path.c_str(), std::strerror(errno));
    return kExitUsage;
  }
  // With -o - the file is standard output, and what was written is said on stderr.
  std::fprintf(fms::cli::is_stdout(path) ? stderr : stdout, "%s: %zu mission items -> %s\n",
               a.input.c_str(), out->items, path.c_str());
  return kExitOk;
}

// The loader's findings (fms::loader: the one loader of every door). With --json, one object on
// stdout: {"ok", "errors", "warnings", "diagnostics"} (an import's with its item and command),
// plus "error" for a refusal that is no diagnostic (bad bytecode, nothing to fly). Otherwise on
// stderr: each diagnostic as the compiler prints it (source line and caret), the refusal, and
// the counts.
void report(const Args& a, const fms::loader::LoadedMission& m,
            const fms::bytecode::Program* disassembled) {
  if (a.json) {
    // The one schema (docs/vcl.md, "Diagnostics as JSON"), an import's with its item.
    nlohmann::json out = {{"ok", m.ok},
                          {"errors", m.error_count()},
                          {"warnings", m.warning_count()},
                          {"diagnostics", fms::compiler::diagnostics_json(m.all_diagnostics())}};
    if (!m.error.empty()) out["error"] = m.error;
    if (disassembled) out.update(fms::bytecode::program_json(*disassembled));
    std::cout << out.dump(2) << "\n";
    return;
  }
  const std::vector<std::string> lines = m.messages();
  const std::size_t diagnostics = lines.size() - (m.error.empty() ? 0 : 1);
  for (std::size_t i = 0; i < diagnostics; ++i) {
    if (i == kMaxPrintedDiagnostics) {
      std::fprintf(stderr, "... %zu more diagnostics not shown\n",
                   diagnostics - kMaxPrintedDiagnostics);
      break;
    }
    std::fprintf(stderr, "%s\n", lines[i].c_str());
  }
  if (!m.error.empty()) std::fprintf(stderr, "vclc: %s\n", m.error.c_str());
  if (diagnostics > 0) {
    const std::size_t errors = m.error_count(), warnings = m.warning_count();
    std::fprintf(stderr, "%zu error%s, %zu warning%s\n", errors, errors == 1 ? "" : "s", warnings,
                 warnings == 1 ? "" : "s");
  }
}

int run(Args& a) {
  const fms::Result<std::string> file = fms::io::read_file(a.input);
  if (!file) {  // "cannot read DIR: Is a directory"
    std::fprintf(stderr, "vclc: %s\n", file.error().text().c_str());
    return kExitUsage;
  }
  const std::string& contents = *file;
  fms::loader::LoadOptions lo;
  lo.start.airborne = a.airborne;
  lo.home = a.home;
  if (!a.vehicle.empty()) {
    fms::Result<fms::profile::VehicleProfile> p = fms::profile::load_profile(a.vehicle);
    if (!p) {
      std::fprintf(stderr, "vclc: %s\n", p.error().text().c_str());
      return p.error().io() ? kExitUsage : kExitRejected;
    }
    lo.profile = std::move(*p);
  }
  if (a.home) lo.profile.home = *a.home;
  const fms::loader::Kind kind = fms::loader::detect_kind(a.input, contents);
  const bool imported = kind == fms::loader::Kind::kPlan || kind == fms::loader::Kind::kWpl;
  if (a.emit == "vcl" && !imported) {
    std::fprintf(stderr, "vclc: --emit vcl converts a .plan or QGC WPL file; %s is %s already\n",
                 a.input.c_str(), fms::loader::kind_name(kind));
    return kExitUsage;
  }
  if (a.mode == Args::Mode::kCompile && a.emit.empty() && kind == fms::loader::Kind::kBytecode) {
    std::fprintf(stderr,
                 "vclc: %s is bytecode already (--check, --disasm and --emit plan|wpl read it)\n",
                 a.input.c_str());
    return kExitUsage;
  }
  // --disasm shows what a bytecode file holds even when the gate would refuse it; everything
  // else is checked as it would fly.
  lo.gate = a.mode != Args::Mode::kDisasm;
  const fms::loader::LoadedMission m = fms::loader::load_mission(a.input, contents, lo);
  report(a, m, m.ok && a.mode == Args::Mode::kDisasm ? &m.program : nullptr);
  if (!m.ok) return kExitRejected;

  switch (a.mode) {
    case Args::Mode::kCheck:
      if (!a.json)
        std::printf("%s: ok, %zu instructions\n", a.input.c_str(), m.program.code.size());
      return kExitOk;
    case Args::Mode::kDisasm:
      if (!a.json) std::fputs(fms::bytecode::disassemble(m.program).c_str(), stdout);
      return kExitOk;
    case Args::Mode::kCompile:
      break;
  }
  if (a.emit == "vcl") {
    if (a.output.empty()) {
      std::fputs(m.vcl.c_str(), stdout);
    } else if (!write_text(a.output, m.vcl)) {
      std::fprintf(stderr, "vclc: %s: cannot write file: %s\n", a.output.c_str(),
                   std::strerror(errno));
      return kExitUsage;
    }
    return kExitOk;
  }
  if (!a.emit.empty()) {
    fms::compiler::CompileOptions options;
    options.profile = lo.profile;
    options.start = lo.start;
    // An import is written around the origin it was read with, so that no coordinate moves.
    if (imported) options.profile.home = m.origin;
    return emit_exchange(a, m.program, options);
  }
  const std::string out_path = a.output.empty() ? default_output(a.input, ".vclb") : a.output;
  const std::vector<std::uint8_t> encoded = fms::bytecode::encode(m.program);
  if (!write_file_atomically(out_path, encoded)) {
    std::fprintf(stderr, "vclc: %s: cannot write file: %s\n", out_path.c_str(),
                 std::strerror(errno));
    return kExitUsage;
  }
  std::fprintf(fms::cli::is_stdout(out_path) ? stderr : stdout,
               "%s: %zu instructions, %zu bytes -> %s\n", a.input.c_str(), m.program.code.size(),
               encoded.size(), out_path.c_str());
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args = fms::cli::arguments(argc, argv);
  try {
    CLI::App app{"the VCL compiler", "vclc"};
    fms::cli::style(app, kModes);
    Args a;
    std::string home;
    declare(app, a, home);
    return fms::cli::run(app, args, [&] {
      check_args(a, home);
      return run(a);
    });
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "vclc: out of memory\n");
    fms::cli::print_json_error(args, "vclc", "out of memory", "error");
    return kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vclc: internal error: %s\n", e.what());
    fms::cli::print_json_error(args, "vclc", std::string("internal error: ") + e.what(), "error");
    return kExitUsage;
  }
}
