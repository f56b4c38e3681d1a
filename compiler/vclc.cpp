// vclc: the VCL compiler tool. See `vclc --help` and docs/vcl.md.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compiler.h"
#include "disasm.h"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitRejected = 1;
constexpr int kExitUsage = 2;
constexpr std::size_t kMaxPrintedDiagnostics = 50;

const char* kUsage =
    "usage: vclc MISSION.vcl [-o OUT.vclb] [--vehicle FILE] [--airborne]\n"
    "       vclc --check MISSION.vcl|FILE.vclb [--vehicle FILE] [--airborne] [--json]\n"
    "       vclc --disasm FILE.vcl|FILE.vclb [--vehicle FILE] [--airborne] [--json]\n"
    "\n"
    "Compiles a Vehicle Control Language mission into verified bytecode.\n"
    "  -o OUT.vclb      output file (default: the mission's name with .vclb)\n"
    "  --vehicle FILE   vehicle profile (JSON, see docs/vehicle-profile.md); default: built-in\n"
    "                   small helicopter\n"
    "  --airborne       the vehicle is already flying: the mission need not start with TakeoffTo\n"
    "  --check          report diagnostics only, write nothing; a .vclb file is checked by the\n"
    "                   gate before flight against the vehicle (docs/vehicle-profile.md)\n"
    "  --disasm         print the instructions of a mission or a bytecode file\n"
    "  --json           one JSON object on stdout (with --check or --disasm)\n"
    "exit status: 0 compiled (warnings allowed), 1 mission rejected, 2 usage or I/O error\n";

struct Args {
  enum class Mode { kCompile, kCheck, kDisasm } mode = Mode::kCompile;
  std::string input;
  std::string output;
  std::string vehicle;
  bool airborne = false;
  bool json = false;
};

bool read_file(const std::string& path, std::string& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  out.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return !in.bad();
}

// Writes through a temporary file and a rename, so a failed write never leaves half a file.
bool write_file_atomically(const std::string& path, const std::vector<std::uint8_t>& bytes) {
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

nlohmann::json diagnostics_json(const std::vector<fms::compiler::Diagnostic>& ds) {
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& d : ds) {
    arr.push_back({{"file", d.file},
                   {"line", d.line},
                   {"col", d.col},
                   {"severity", fms::compiler::severity_name(d.severity)},
                   {"message", d.message}});
  }
  return arr;
}

void print_diagnostics(const fms::compiler::CompileResult& r, const std::string& source) {
  std::size_t printed = 0;
  for (const auto& d : r.diagnostics) {
    if (printed++ == kMaxPrintedDiagnostics) {
      std::fprintf(stderr, "... %zu more diagnostics not shown\n",
                   r.diagnostics.size() - kMaxPrintedDiagnostics);
      break;
    }
    std::fputs(fms::compiler::format_diagnostic(d, source).c_str(), stderr);
  }
  const std::size_t errors = r.error_count(), warnings = r.warning_count();
  if (errors + warnings > 0) {
    std::fprintf(stderr, "%zu error%s, %zu warning%s\n", errors, errors == 1 ? "" : "s", warnings,
                 warnings == 1 ? "" : "s");
  }
}

int parse_args(int argc, char** argv, Args& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&](const char* flag) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "vclc: %s needs a value\n", flag);
        return nullptr;
      }
      return argv[++i];
    };
    if (arg == "-h" || arg == "--help") {
      std::fputs(kUsage, stdout);
      return -1;
    } else if (arg == "--check") {
      a.mode = Args::Mode::kCheck;
    } else if (arg == "--disasm") {
      a.mode = Args::Mode::kDisasm;
    } else if (arg == "--json") {
      a.json = true;
    } else if (arg == "--airborne") {
      a.airborne = true;
    } else if (arg == "-o" || arg == "--vehicle") {
      const char* v = value(arg.c_str());
      if (!v) return kExitUsage;
      (arg == "-o" ? a.output : a.vehicle) = v;
    } else if (!arg.empty() && arg[0] == '-' && arg != "-") {
      std::fprintf(stderr, "vclc: unknown option '%s'\n%s", arg.c_str(), kUsage);
      return kExitUsage;
    } else if (a.input.empty()) {
      a.input = arg;
    } else {
      std::fprintf(stderr, "vclc: one mission at a time ('%s' and '%s')\n", a.input.c_str(),
                   arg.c_str());
      return kExitUsage;
    }
  }
  if (a.input.empty()) {
    std::fputs(kUsage, stderr);
    return kExitUsage;
  }
  if (a.json && a.mode == Args::Mode::kCompile) {
    std::fprintf(stderr, "vclc: --json goes with --check or --disasm\n");
    return kExitUsage;
  }
  if (!a.output.empty() && a.mode != Args::Mode::kCompile) {
    std::fprintf(stderr, "vclc: -o goes with compiling, not --check or --disasm\n");
    return kExitUsage;
  }
  return kExitOk;
}

int run(int argc, char** argv) {
  Args a;
  if (int rc = parse_args(argc, argv, a); rc != kExitOk) return rc < 0 ? kExitOk : rc;

  std::string source;
  if (!read_file(a.input, source)) {
    std::fprintf(stderr, "vclc: %s: cannot read file: %s\n", a.input.c_str(), std::strerror(errno));
    return kExitUsage;
  }
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(source.data());
  const std::span<const std::uint8_t> byte_span(bytes, source.size());

  if (a.mode == Args::Mode::kDisasm && fms::bytecode::looks_like_bytecode(byte_span)) {
    const fms::bytecode::LoadResult loaded = fms::bytecode::load(byte_span, a.input);
    if (!loaded.ok) {
      if (a.json) {
        std::cout << nlohmann::json{{"error", loaded.error}}.dump(2) << "\n";
      }
      std::fprintf(stderr, "vclc: %s\n", loaded.error.c_str());
      return kExitRejected;
    }
    if (a.json) {
      std::cout << fms::bytecode::program_json(loaded.program).dump(2) << "\n";
    } else {
      std::fputs(fms::bytecode::disassemble(loaded.program).c_str(), stdout);
    }
    return kExitOk;
  }

  fms::compiler::CompileOptions options;
  options.file_name = a.input;
  options.start.airborne = a.airborne;
  if (!a.vehicle.empty()) {
    const fms::profile::ProfileResult p = fms::profile::load_profile(a.vehicle);
    if (!p.ok) {
      std::fprintf(stderr, "vclc: %s\n", p.error.c_str());
      return p.io_error ? kExitUsage : kExitRejected;
    }
    options.profile = p.profile;
  }
  fms::compiler::CompileResult r;
  if (a.mode == Args::Mode::kCheck && fms::bytecode::looks_like_bytecode(byte_span)) {
    // Bytecode is checked by the gate before flight: the same envelope, placed at instructions.
    fms::bytecode::LoadResult loaded = fms::bytecode::load(byte_span, a.input);
    if (!loaded.ok) {
      if (a.json) std::cout << nlohmann::json{{"error", loaded.error}}.dump(2) << "\n";
      std::fprintf(stderr, "vclc: %s\n", loaded.error.c_str());
      return kExitRejected;
    }
    r.diagnostics =
        fms::compiler::check_program(loaded.program, options.profile, options.start, a.input);
    r.ok = r.error_count() == 0;
    r.program = std::move(loaded.program);
  } else {
    r = fms::compiler::compile(source, options);
  }

  if (a.json) {
    nlohmann::json out = {{"ok", r.ok},
                          {"errors", r.error_count()},
                          {"warnings", r.warning_count()},
                          {"diagnostics", diagnostics_json(r.diagnostics)}};
    if (a.mode == Args::Mode::kDisasm && r.ok) {
      const nlohmann::json prog = fms::bytecode::program_json(r.program);
      out["source"] = prog["source"];
      out["instructions"] = prog["instructions"];
    }
    std::cout << out.dump(2) << "\n";
  } else {
    print_diagnostics(r, source);
  }
  if (!r.ok) return kExitRejected;

  switch (a.mode) {
    case Args::Mode::kCheck:
      if (!a.json)
        std::printf("%s: ok, %zu instructions\n", a.input.c_str(), r.program.code.size());
      return kExitOk;
    case Args::Mode::kDisasm:
      if (!a.json) std::fputs(fms::bytecode::disassemble(r.program).c_str(), stdout);
      return kExitOk;
    case Args::Mode::kCompile:
      break;
  }
  std::string out_path = a.output;
  if (out_path.empty()) {
    std::filesystem::path p(a.input);
    p.replace_extension(".vclb");
    out_path = p.string();
    if (out_path == a.input) out_path += ".vclb";
  }
  const std::vector<std::uint8_t> encoded = fms::bytecode::encode(r.program);
  if (!write_file_atomically(out_path, encoded)) {
    std::fprintf(stderr, "vclc: %s: cannot write file: %s\n", out_path.c_str(),
                 std::strerror(errno));
    return kExitUsage;
  }
  std::printf("%s: %zu instructions, %zu bytes -> %s\n", a.input.c_str(), r.program.code.size(),
              encoded.size(), out_path.c_str());
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "vclc: out of memory\n");
    return kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vclc: internal error: %s\n", e.what());
    return kExitUsage;
  }
}
