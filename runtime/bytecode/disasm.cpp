#include "bytecode/disasm.h"

#include <cinttypes>
#include <cstdarg>
#include <cstdio>
#include <numbers>

namespace fms::bytecode {
namespace {

const char* frame_name(Frame f) {
  return f == Frame::kRel ? "rel" : "abs";
}
const char* heading_mode_name(HeadingMode m) {
  switch (m) {
    case HeadingMode::kKeep:
      return "keep";
    case HeadingMode::kAuto:
      return "auto";
    case HeadingMode::kFixed:
      return "fixed";
  }
  return "?";
}
const char* transit_name(Transit t) {
  return t == Transit::kPassby ? "passby" : "stopover";
}

bool has_operand(const OpcodeInfo& oi, Operand kind) {
  for (std::size_t k = 0; k < oi.operand_count; ++k) {
    if (oi.operands[k] == kind) return true;
  }
  return false;
}

__attribute__((format(printf, 2, 3))) void appendf(std::string& out, const char* fmt, ...) {
  char buf[160];
  va_list args;
  va_start(args, fmt);
  const int n = std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  if (n > 0) out.append(buf, std::min<std::size_t>(static_cast<std::size_t>(n), sizeof buf - 1));
}

}  // namespace

void disassemble_instruction(const Program& program, std::uint32_t index, std::string& out) {
  const Instruction& ins = program.code[index];
  const OpcodeInfo& oi = info(ins.op);
  appendf(out, "%5" PRIu32 "  [%" PRIu32 "]\t%-10s", index, ins.line, oi.name);
  if (has_operand(oi, Operand::kX)) {
    appendf(out, " (%.3f, %.3f, %.3f) %s", ins.x, ins.y, ins.z, frame_name(ins.frame));
  }
  if (has_operand(oi, Operand::kTurn)) {
    appendf(out, " turn %.4f rad (%.1f deg)", ins.turn, ins.turn * 180 / std::numbers::pi);
  }
  if (has_operand(oi, Operand::kRadius)) appendf(out, " radius %.3f m", ins.radius);
  if (has_operand(oi, Operand::kVel)) appendf(out, " vel %.3f m/s", ins.vel);
  if (ins.op == Opcode::kFlyTo) appendf(out, " %s", transit_name(ins.transit));
  if (has_operand(oi, Operand::kHeading)) {
    if (ins.heading_mode == HeadingMode::kFixed) {
      appendf(out, " heading %.4f rad (%.1f deg)", ins.heading,
              ins.heading * 180 / std::numbers::pi);
    } else {
      appendf(out, " heading %s", heading_mode_name(ins.heading_mode));
    }
  }
  if (has_operand(oi, Operand::kDuration)) appendf(out, " for %.3f s", ins.duration);
  if (ins.op == Opcode::kRepeat)
    appendf(out, " %" PRIu32 " times, exit -> %" PRIu32, ins.count, ins.target);
  if (ins.op == Opcode::kNext) appendf(out, " -> %" PRIu32, ins.target);
  out += '\n';
}

std::string disassemble(const Program& program) {
  std::string out;
  appendf(out, "; %s: %zu instructions, bytecode format %u\n", program.source_name.c_str(),
          program.code.size(), static_cast<unsigned>(kFormatVersion));
  appendf(out, "; index [line] instruction operands (SI units, NED frame)\n");
  for (std::uint32_t i = 0; i < program.code.size(); ++i) disassemble_instruction(program, i, out);
  return out;
}

nlohmann::json instruction_json(const Instruction& ins) {
  const OpcodeInfo& oi = info(ins.op);
  nlohmann::json j;
  j["line"] = ins.line;
  j["command"] = oi.name;
  if (has_operand(oi, Operand::kX)) j["frame"] = frame_name(ins.frame);
  if (ins.op == Opcode::kFlyTo) j["transit"] = transit_name(ins.transit);
  for (std::size_t k = 0; k < oi.operand_count; ++k) {
    const Operand kind = oi.operands[k];
    if (kind == Operand::kHeading) {
      j["heading_mode"] = heading_mode_name(ins.heading_mode);
      j["heading"] = ins.heading_mode == HeadingMode::kFixed ? nlohmann::json(ins.heading)
                                                             : nlohmann::json(nullptr);
    } else if (kind == Operand::kCount || kind == Operand::kTarget) {
      j[operand_name(kind)] = static_cast<std::uint32_t>(ins.operand(kind));
    } else {
      j[operand_name(kind)] = ins.operand(kind);
    }
  }
  return j;
}

nlohmann::json program_json(const Program& program) {
  nlohmann::json instructions = nlohmann::json::array();
  for (const Instruction& ins : program.code) instructions.push_back(instruction_json(ins));
  return {{"source", program.source_name},
          {"format_version", kFormatVersion},
          {"instructions", std::move(instructions)}};
}

}  // namespace fms::bytecode
