// The one table of VCL bytecode instructions. Everything about an opcode comes from here: the
// enum, its name, its operands, its flags, the verifier's rules and the disassembler's layout.
// Adding an instruction is one line (and a VM case).
//
// VCL_OPCODE(Enum, "Name", flag mask, heading modes, "what it does", operands...)
//   flag mask      which of kFlagFrame / kFlagPassby may be set (see bytecode.h)
//   heading modes  which heading modes (kKeep, kAuto, kFixed) are valid, as a bit set
//   operands       in encoding order; each names an Operand kind below
#pragma once

#include <cstddef>
#include <cstdint>

namespace fms::bytecode {

// Every operand kind: its encoding and the range the verifier accepts.
enum class Operand : std::uint8_t {
  kX,         // f64 m, north (abs) or north offset (rel); |v| <= kMaxCoordinateM
  kY,         // f64 m, east
  kZ,         // f64 m, down (altitude is -z)
  kHeading,   // f64 rad in (-pi, pi] when the heading mode is fixed, else exactly 0
  kDuration,  // f64 s, 0 < v <= kMaxDurationS
  kVel,       // f64 m/s, 0 < v <= kMaxSpeedMps
  kTurn,      // f64 rad, 0 < |v| <= kMaxTurnRad; positive turns right (clockwise seen from above)
  kRadius,    // f64 m, 0 < v <= kMaxRadiusM
  kCount,     // u32 repeat count, >= 1
  kTarget,    // u32 instruction index; the verifier checks loop structure
};

inline constexpr std::size_t kMaxOperands = 5;

#define VCL_HEADING_MODES(keep, automatic, fixed) \
  static_cast<std::uint8_t>((keep ? 1u : 0u) | (automatic ? 2u : 0u) | (fixed ? 4u : 0u))

// clang-format off
#define VCL_OPCODES(OP)                                                                        \
  OP(kTakeoffTo,  "TakeoffTo",  kFlagFrame,               VCL_HEADING_MODES(1, 0, 0),        \
     "climb from the ground to (x,y,z), then hold",                                           \
     Operand::kX, Operand::kY, Operand::kZ)                                                   \
  OP(kHover,      "Hover",      kFlagFrame,               VCL_HEADING_MODES(1, 0, 1),        \
     "hold (x,y,z) for duration s, heading kept or fixed",                                    \
     Operand::kX, Operand::kY, Operand::kZ, Operand::kHeading, Operand::kDuration)            \
  OP(kFlyTo,      "FlyTo",      kFlagFrame | kFlagPassby, VCL_HEADING_MODES(0, 1, 1),        \
     "cruise to (x,y,z) at vel; stop there (stopover) or pass by",                            \
     Operand::kX, Operand::kY, Operand::kZ, Operand::kVel, Operand::kHeading)                 \
  OP(kMoveTo,     "MoveTo",     kFlagFrame,               VCL_HEADING_MODES(1, 1, 1),        \
     "move to (x,y,z) at vel and stop, heading constant throughout",                          \
     Operand::kX, Operand::kY, Operand::kZ, Operand::kVel, Operand::kHeading)                 \
  OP(kBankToTurn, "BankToTurn", 0,                        VCL_HEADING_MODES(1, 0, 0),        \
     "turn heading by turn rad along an arc of radius m at vel, level",                      \
     Operand::kTurn, Operand::kRadius, Operand::kVel)                                         \
  OP(kLand,       "Land",       0,                        VCL_HEADING_MODES(1, 0, 0),        \
     "descend to the ground and stop")                                                        \
  OP(kRepeat,     "Repeat",     0,                        VCL_HEADING_MODES(1, 0, 0),        \
     "push a loop counter = count; target = the instruction after the matching Next",        \
     Operand::kCount, Operand::kTarget)                                                       \
  OP(kNext,       "Next",       0,                        VCL_HEADING_MODES(1, 0, 0),        \
     "if --counter > 0 then pc = target (the loop body) else pop the counter",               \
     Operand::kTarget)
// clang-format on

}  // namespace fms::bytecode
