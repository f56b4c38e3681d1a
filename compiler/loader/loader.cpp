#include "compiler/loader/loader.h"

#include <algorithm>
#include <cstdint>

#include "io/read_file.h"

namespace fms::loader {

const char* kind_name(Kind kind) {
  switch (kind) {
    case Kind::kVcl:
      return "VCL source";
    case Kind::kBytecode:
      return "bytecode";
    case Kind::kPlan:
      return ".plan";
    case Kind::kWpl:
      return "QGC WPL";
  }
  return "VCL source";
}

Kind detect_kind(std::string_view name, std::string_view contents) {
  const auto* bytes = reinterpret_cast<const std::uint8_t*>(contents.data());
  if (name.ends_with(".vclb") || bytecode::looks_like_bytecode({bytes, contents.size()}))
    return Kind::kBytecode;
  switch (exchange::detect_format(name, contents)) {
    case exchange::Format::kPlan:
      return Kind::kPlan;
    case exchange::Format::kWpl:
      return Kind::kWpl;
    case exchange::Format::kVcl:
      break;
  }
  return Kind::kVcl;
}

std::vector<compiler::Diagnostic> LoadedMission::all_diagnostics() const {
  std::vector<compiler::Diagnostic> out = diagnostics;
  for (const exchange::Diagnostic& d : import_diagnostics) out.push_back(exchange::to_compiler(d));
  return out;
}

std::size_t LoadedMission::error_count() const {
  std::size_t n = compiler::error_count(diagnostics) + (error.empty() ? 0 : 1);
  for (const exchange::Diagnostic& d : import_diagnostics)
    if (d.severity == compiler::Severity::kError) ++n;
  return n;
}

std::size_t LoadedMission::warning_count() const {
  std::size_t n = 0;
  for (const compiler::Diagnostic& d : diagnostics)
    if (d.severity == compiler::Severity::kWarning) ++n;
  for (const exchange::Diagnostic& d : import_diagnostics)
    if (d.severity == compiler::Severity::kWarning) ++n;
  return n;
}

std::vector<std::string> LoadedMission::messages(bool with_source) const {
  std::vector<std::string> out;
  for (const compiler::Diagnostic& d : diagnostics) {
    std::string m = compiler::format_diagnostic(d, with_source ? source : std::string_view());
    while (!m.empty() && m.back() == '\n') m.pop_back();
    out.push_back(std::move(m));
  }
  for (const exchange::Diagnostic& d : import_diagnostics)
    out.push_back(exchange::format_diagnostic(d));
  if (!error.empty()) out.push_back(error);
  return out;
}

LoadedMission load_mission(const std::string& name, std::string_view contents,
                           const LoadOptions& options) {
  LoadedMission m;
  m.kind = detect_kind(name, contents);
  compiler::CompileOptions compile;
  compile.file_name = name;
  compile.profile = options.profile;
  compile.start = options.start;
  switch (m.kind) {
    case Kind::kBytecode: {
      // Never compiled as source, however damaged its magic.
      const auto* bytes = reinterpret_cast<const std::uint8_t*>(contents.data());
      auto r = bytecode::load({bytes, contents.size()}, name);
      if (!r) {
        m.error = r.error().text();
        return m;
      }
      m.program = std::move(*r);
      if (options.gate) {
        // The gate: the envelope the compiler checks source against, on the bytecode, from
        // where the vehicle will stand.
        compiler::StartState s = options.start;
        if (!s.position_given && !s.airborne) {
          const Eigen::Vector2d below = default_start(m.program);
          s.x = below.x();
          s.y = below.y();
          s.position_given = true;
        }
        m.diagnostics = compiler::check_program(m.program, options.profile, s, name);
        if (compiler::error_count(m.diagnostics) > 0) return m;
      }
      break;
    }
    case Kind::kPlan:
    case Kind::kWpl: {
      exchange::ImportOptions io;
      io.compile = compile;
      io.home = options.home;
      exchange::ImportResult r = exchange::import_mission(contents, io);
      m.import_diagnostics = std::move(r.diagnostics);
      m.vcl = std::move(r.vcl);
      m.origin = r.origin;
      if (!r.ok) return m;
      m.program = std::move(r.program);
      break;
    }
    case Kind::kVcl: {
      m.source.assign(contents);
      compiler::CompileResult r = compiler::compile(contents, compile);
      m.diagnostics = std::move(r.diagnostics);
      if (!r.ok) return m;
      m.program = std::move(r.program);
      break;
    }
  }
  if (!has_flight(m.program)) {
    m.error = name + ": no flight command: nothing to fly";
    return m;
  }
  m.ok = true;
  return m;
}

LoadedMission load_mission_file(const std::string& path, const LoadOptions& options) {
  const Result<std::string> file = io::read_file(path);
  if (!file) {
    LoadedMission m;
    m.io_error = true;
    m.error = file.error().message;  // "cannot read PATH: Is a directory", ...
    return m;
  }
  return load_mission(path, *file, options);
}

Eigen::Vector2d default_start(const bytecode::Program& program) {
  const compiler::StartState s = compiler::default_start(program);
  return {s.x, s.y};
}

bool has_flight(const bytecode::Program& program) {
  return std::any_of(program.code.begin(), program.code.end(),
                     [](const bytecode::Instruction& i) { return bytecode::is_flight(i.op); });
}

}  // namespace fms::loader
