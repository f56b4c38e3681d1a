#include "compiler/loader/loader.h"

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <string_view>

#include "compiler/exchange/exchange.h"

namespace fms::loader {

namespace {

bool ends_with(const std::string& s, std::string_view suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

LoadedMission load_mission(const std::string& path, const profile::VehicleProfile& profile,
                           const std::optional<Eigen::Vector2d>& start) {
  LoadedMission m;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    m.io_error = true;
    m.error = "cannot read " + path;
    return m;
  }
  m.source.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  compiler::CompileOptions options;
  options.file_name = path;
  options.profile = profile;
  if (start) {
    options.start.x = start->x();
    options.start.y = start->y();
    options.start.position_given = true;
  }
  const exchange::Format format = exchange::detect_format(path, m.source);
  if (ends_with(path, ".vclb")) {
    // The name says bytecode: never compiled as source, however damaged its magic.
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(m.source.data());
    bytecode::LoadResult r = bytecode::load({bytes, m.source.size()}, path);
    if (!r.ok) {
      m.error = r.error;
      return m;
    }
    m.program = std::move(r.program);
    // The gate: the envelope the compiler checks source against, on the bytecode.
    compiler::StartState s = options.start;
    if (!start) {
      const Eigen::Vector2d below = default_start(m.program);
      s.x = below.x();
      s.y = below.y();
      s.position_given = true;
    }
    m.diagnostics = compiler::check_program(m.program, profile, s, path);
    m.source.clear();  // gate diagnostics point at instructions, not at source text
    if (compiler::error_count(m.diagnostics) > 0) return m;
  } else if (format == exchange::Format::kPlan || format == exchange::Format::kWpl) {
    exchange::ImportOptions io;
    io.compile = options;
    exchange::ImportResult r = exchange::import_mission(m.source, io);
    for (const exchange::Diagnostic& d : r.diagnostics) {
      m.formatted.push_back(exchange::format_diagnostic(d));
    }
    if (!r.ok) return m;
    m.program = std::move(r.program);
  } else {
    compiler::CompileResult r = compiler::compile(m.source, options);
    m.diagnostics = std::move(r.diagnostics);
    if (!r.ok) return m;
    m.program = std::move(r.program);
  }
  if (!has_flight(m.program)) {
    m.error = path + ": no flight command: nothing to fly";
    return m;
  }
  m.ok = true;
  return m;
}

Eigen::Vector2d default_start(const bytecode::Program& program) {
  for (const bytecode::Instruction& ins : program.code) {
    if (!bytecode::is_flight(ins.op)) continue;
    if (ins.op == bytecode::Opcode::kTakeoffTo && ins.frame == bytecode::Frame::kAbs) {
      return {ins.x, ins.y};
    }
    break;
  }
  return Eigen::Vector2d::Zero();
}

bool has_flight(const bytecode::Program& program) {
  return std::any_of(program.code.begin(), program.code.end(),
                     [](const bytecode::Instruction& i) { return bytecode::is_flight(i.op); });
}

}  // namespace fms::loader
