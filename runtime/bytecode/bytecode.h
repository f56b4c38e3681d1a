// VCL bytecode: the only thing that passes from the compiler to the sequencer VM.
// docs/bytecode.md describes the same format for people; this header is its owner.
//
// File layout, every integer and float little-endian:
//
//   offset size  field
//   ------ ----  --------------------------------------------------------------
//        0    4  magic "\x1bVCL"
//        4    2  format version (kFormatVersion)
//        6    2  reserved, 0
//        8    4  sentinel "\r\n\x1a\n": detects CRLF translation and ^Z truncation
//       12    4  u32 0x01020304: byte order check
//       16    8  f64 370.5: floating-point format check
//       24    4  u32 body size in bytes
//       28    4  u32 CRC-32 (IEEE 802.3) of the body
//       32    -  body:
//                  u16 source name length, then the name (UTF-8)
//                  u32 instruction count n
//                  n instructions: u8 opcode, u8 flags, operands (f64, or u32 for
//                    kCount/kTarget) in the order opcodes.h lists them
//                  n x u32: source line of each instruction (the line table)
//
// Flags byte: bit 0 frame (0 abs, 1 rel), bits 1-2 heading mode (0 keep, 1 auto, 2 fixed),
// bit 3 transit (0 stopover, 1 passby). Operands are SI: m, m/s, rad, s; NED frame.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "result/result.h"

namespace fms::bytecode {

inline constexpr std::array<std::uint8_t, 4> kMagic = {0x1b, 'V', 'C', 'L'};
inline constexpr std::uint16_t kFormatVersion = 1;
inline constexpr std::array<std::uint8_t, 4> kSentinel = {'\r', '\n', 0x1a, '\n'};
inline constexpr std::uint32_t kByteOrderCheck = 0x01020304;
inline constexpr double kFloatCheck = 370.5;
inline constexpr std::size_t kHeaderSize = 32;

inline constexpr std::uint8_t kFlagFrame = 1u << 0;
inline constexpr std::uint8_t kHeadingModeShift = 1;
inline constexpr std::uint8_t kHeadingModeMask = 3u << kHeadingModeShift;
inline constexpr std::uint8_t kFlagPassby = 1u << 3;

// Limits the verifier enforces; the compiler never emits anything outside them.
inline constexpr double kMaxCoordinateM = 1.0e6;
inline constexpr double kMaxDurationS = 1.0e6;
inline constexpr double kMaxSpeedMps = 150.0;
inline constexpr double kMaxTurnRad = 4 * 3.14159265358979323846;
inline constexpr double kMaxRadiusM = 1.0e5;
inline constexpr std::uint32_t kMaxInstructions = 1u << 24;
inline constexpr std::size_t kMaxSourceNameBytes = 4096;
inline constexpr std::size_t kMaxLoopDepth = 16;

}  // namespace fms::bytecode

#include "bytecode/opcodes.h"

namespace fms::bytecode {

#define VCL_OPCODE_ENUM(name, ...) name,
enum class Opcode : std::uint8_t { VCL_OPCODES(VCL_OPCODE_ENUM) };
#undef VCL_OPCODE_ENUM

#define VCL_OPCODE_COUNT(...) +1
inline constexpr std::size_t kOpcodeCount = 0 VCL_OPCODES(VCL_OPCODE_COUNT);
#undef VCL_OPCODE_COUNT

enum class Frame : std::uint8_t { kAbs, kRel };
enum class HeadingMode : std::uint8_t { kKeep, kAuto, kFixed };
enum class Transit : std::uint8_t { kStopover, kPassby };

// What the table says about one opcode.
struct OpcodeInfo {
  const char* name;            // the VCL command name for flight instructions
  std::uint8_t flag_mask;      // flags that may be set, besides the heading mode bits
  std::uint8_t heading_modes;  // bit (1 << HeadingMode) set for each valid mode
  const char* doc;
  std::uint8_t operand_count;
  std::array<Operand, kMaxOperands> operands;
};

const OpcodeInfo& info(Opcode op);
const char* operand_name(Operand operand);  // the JSON key: "x", "vel", "target", ...
bool is_flight(Opcode op);                  // everything but the control-flow instructions

// One decoded instruction. Fields an opcode does not use are zero.
struct Instruction {
  Opcode op = Opcode::kLand;
  Frame frame = Frame::kAbs;
  HeadingMode heading_mode = HeadingMode::kKeep;
  Transit transit = Transit::kStopover;
  double x = 0, y = 0, z = 0;  // m
  double heading = 0;          // rad, meaningful when heading_mode == kFixed
  double duration = 0;         // s
  double vel = 0;              // m/s
  double turn = 0;             // rad
  double radius = 0;           // m
  std::uint32_t count = 0;
  std::uint32_t target = 0;
  std::uint32_t line = 0;  // source line, 1-based

  double operand(Operand kind) const;
  void set_operand(Operand kind, double value);
  std::uint8_t flags() const;
};

struct Program {
  std::string source_name;
  std::vector<Instruction> code;
};

// Serialises a program. The program must satisfy verify(); the compiler guarantees it.
std::vector<std::uint8_t> encode(const Program& program);

// Checks a decoded program's semantics (operand ranges, flags, loop structure): nothing when
// valid, else an error whose message says why not ("instruction 3 (Next): no loop to close").
Result<> verify(const Program& program);

// Decodes and verifies untrusted bytes: the program, or an error located at the file
// (error().where->file is file_label) whose message is "bad bytecode (<why>)", so that
// error().text() reads "<file>: bad bytecode (<why>)". Nothing of a rejected file is returned.
Result<Program> load(std::span<const std::uint8_t> bytes, std::string_view file_label);
// load() of a file's bytes; a file that cannot be read at all is an ErrorKind::kIo error
// ("<path>: cannot open file"), not a verdict on its bytes.
Result<Program> load_file(const std::string& path);

// True when the bytes start with the bytecode magic (used to tell .vclb from .vcl).
bool looks_like_bytecode(std::span<const std::uint8_t> bytes);

std::uint32_t crc32(std::span<const std::uint8_t> bytes);

}  // namespace fms::bytecode
