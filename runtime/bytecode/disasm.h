// The disassembler: the human view of a program, and its JSON view (docs/bytecode.md).
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "bytecode/bytecode.h"

namespace fms::bytecode {

// Appends one instruction's line ("   3  [12]  FlyTo  (10.000, 0.000, -10.000) abs ...").
void disassemble_instruction(const Program& program, std::uint32_t index, std::string& out);
std::string disassemble(const Program& program);

nlohmann::json instruction_json(const Instruction& instruction);
nlohmann::json program_json(const Program& program);  // {"source", "instructions": [...]}

}  // namespace fms::bytecode
