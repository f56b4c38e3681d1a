// The loader trusts nothing: each way a file can be wrong has its own clear message.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "bytecode/bytecode.h"
#include "bytecode/disasm.h"

using namespace fms::bytecode;

namespace {

Program sample() {
  Program p;
  p.source_name = "sample.vcl";
  Instruction t;
  t.op = Opcode::kTakeoffTo;
  t.z = -10;
  t.line = 1;
  Instruction rep;
  rep.op = Opcode::kRepeat;
  rep.count = 2;
  rep.target = 4;
  rep.line = 2;
  Instruction h;
  h.op = Opcode::kHover;
  h.z = -10;
  h.duration = 1;
  h.heading_mode = HeadingMode::kFixed;
  h.heading = 0.5;
  h.line = 3;
  Instruction next;
  next.op = Opcode::kNext;
  next.target = 2;
  next.line = 2;
  Instruction land;
  land.op = Opcode::kLand;
  land.line = 4;
  p.code = {t, rep, h, next, land};
  return p;
}

std::vector<std::uint8_t> with_crc(std::vector<std::uint8_t> b) {
  const std::uint32_t crc =
      crc32(std::span<const std::uint8_t>(b.data() + kHeaderSize, b.size() - kHeaderSize));
  for (int k = 0; k < 4; ++k)
    b[28 + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(crc >> (8 * k));
  return b;
}

std::string why(const std::vector<std::uint8_t>& b) {
  const fms::Result<Program> r = load(b, "f.vclb");
  EXPECT_FALSE(r);
  if (r) return "";
  EXPECT_EQ(r.error().text().rfind("f.vclb: bad bytecode (", 0), 0u) << r.error().text();
  return r.error().text();
}

// The verifier's verdict as text: "" when the program is valid, else why not.
std::string verdict(const Program& p) {
  const fms::Result<> v = verify(p);
  return v ? "" : v.error().message;
}

// Offset of instruction i's first byte (opcode) in the encoded sample.
std::size_t instruction_offset(const Program& p, std::size_t i) {
  std::size_t at = kHeaderSize + 2 + p.source_name.size() + 4;
  for (std::size_t k = 0; k < i; ++k) {
    const OpcodeInfo& oi = info(p.code[k].op);
    at += 2;
    for (std::size_t o = 0; o < oi.operand_count; ++o) {
      at += (oi.operands[o] == Operand::kCount || oi.operands[o] == Operand::kTarget) ? 4 : 8;
    }
  }
  return at;
}

TEST(Loader, RoundTrip) {
  const Program p = sample();
  ASSERT_EQ(verdict(p), "");
  const fms::Result<Program> r = load(encode(p), "f.vclb");
  ASSERT_TRUE(r) << r.error().text();
  EXPECT_EQ(r->source_name, "sample.vcl");
  ASSERT_EQ(r->code.size(), 5u);
  EXPECT_EQ(r->code[2].heading_mode, HeadingMode::kFixed);
  EXPECT_DOUBLE_EQ(r->code[2].heading, 0.5);
  EXPECT_EQ(r->code[4].line, 4u);
  EXPECT_EQ(disassemble(*r), disassemble(p));
}

// The loader's errors are fms::Error: located at the file, a rejection or an I/O failure.
TEST(Loader, ErrorsSayWhichFileAndWhetherItWasReadAtAll) {
  std::vector<std::uint8_t> b = encode(sample());
  b[0] = 'X';
  const fms::Result<Program> bad = load(b, "f.vclb");
  ASSERT_FALSE(bad);
  ASSERT_TRUE(bad.error().where.has_value());
  EXPECT_EQ(bad.error().where->file, "f.vclb");
  EXPECT_EQ(bad.error().message, "bad bytecode (not a VCL bytecode file: bad magic)");
  EXPECT_FALSE(bad.error().io());
  const fms::Result<Program> missing = load_file("/nonexistent-dir/m.vclb");
  ASSERT_FALSE(missing);
  EXPECT_TRUE(missing.error().io());
  EXPECT_EQ(missing.error().text(),
            "cannot read /nonexistent-dir/m.vclb: No such file or directory");
}

TEST(Loader, ADirectoryIsAnIoErrorThatSaysWhy) {
  // Before io::read_file the loader gave no reason ("cannot open file").
  const std::string dir = ::testing::TempDir();
  const fms::Result<Program> d = load_file(dir);
  ASSERT_FALSE(d);
  EXPECT_TRUE(d.error().io());
  EXPECT_EQ(d.error().text(), "cannot read " + dir + ": Is a directory");
}

TEST(Loader, Truncated) {
  const auto b = encode(sample());
  EXPECT_NE(why({b.begin(), b.begin() + 10}).find("truncated header"), std::string::npos);
  EXPECT_NE(why({b.begin(), b.end() - 3}).find("truncated"), std::string::npos);
  EXPECT_NE(why({}).find("truncated"), std::string::npos);
}

TEST(Loader, BadMagic) {
  auto b = encode(sample());
  b[1] = 'X';
  EXPECT_NE(why(b).find("bad magic"), std::string::npos);
}

TEST(Loader, BadVersion) {
  auto b = encode(sample());
  b[4] = 9;
  EXPECT_NE(why(b).find("format version 9, expected 1"), std::string::npos);
}

TEST(Loader, NewlineMangling) {
  auto b = encode(sample());
  b.erase(b.begin() + 8);  // CRLF -> LF, as a text-mode transfer would do
  EXPECT_NE(why(b).find("text mode"), std::string::npos);
}

TEST(Loader, BadChecksum) {
  auto b = encode(sample());
  b.back() ^= 1;
  EXPECT_NE(why(b).find("checksum mismatch"), std::string::npos);
}

TEST(Loader, UnknownOpcode) {
  const Program p = sample();
  auto b = encode(p);
  b[instruction_offset(p, 4)] = 200;
  EXPECT_NE(why(with_crc(b)).find("instruction 4: unknown opcode 200"), std::string::npos);
}

TEST(Loader, OutOfRangeOperand) {
  Program p = sample();
  p.code[2].duration = -1;
  EXPECT_NE(why(with_crc(encode(p))).find("operand 'duration' is out of range"), std::string::npos);
  p = sample();
  p.code[2].heading = 7;
  EXPECT_NE(why(with_crc(encode(p))).find("operand 'heading' is out of range"), std::string::npos);
}

TEST(Loader, NaNOperand) {
  Program p = sample();
  p.code[0].x = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(why(encode(p)).find("operand 'x' is not a finite number"), std::string::npos);
  p.code[0].x = std::numeric_limits<double>::infinity();
  EXPECT_NE(why(encode(p)).find("not a finite number"), std::string::npos);
}

TEST(Loader, BadJump) {
  Program p = sample();
  p.code[3].target = 0;
  EXPECT_NE(why(encode(p)).find("(Next): jump target 0 is not its loop's body"), std::string::npos);
  p = sample();
  p.code[1].target = 99;
  EXPECT_NE(why(encode(p)).find("(Repeat): jump target 99 is out of range"), std::string::npos);
  p = sample();
  p.code.erase(p.code.begin() + 3);  // the Next
  p.code[1].target = 3;
  EXPECT_NE(why(encode(p)).find("never closed"), std::string::npos);
}

TEST(Loader, BadFlagsAndEnums) {
  const Program p = sample();
  auto b = encode(p);
  b[instruction_offset(p, 0) + 1] = 0x80;  // a flag TakeoffTo does not have
  EXPECT_NE(why(with_crc(b)).find("invalid flags"), std::string::npos);
  b = encode(p);
  b[instruction_offset(p, 0) + 1] = 3 << kHeadingModeShift;
  EXPECT_NE(why(with_crc(b)).find("invalid heading mode"), std::string::npos);
}

TEST(Loader, ZeroRepeatCountAndLine) {
  Program p = sample();
  p.code[1].count = 0;
  EXPECT_NE(why(encode(p)).find("'count' must be at least 1"), std::string::npos);
  p = sample();
  p.code[4].line = 0;
  EXPECT_NE(why(encode(p)).find("line table"), std::string::npos);
}

// The header's format checks: release builds rely on them (and on the loop rules below) once
// the VM's asserts are compiled out. The header is outside the CRC, so no checksum hides them.
TEST(Loader, ReservedFieldByteOrderAndFloatFormat) {
  auto b = encode(sample());
  b[6] = 1;
  EXPECT_NE(why(b).find("reserved header field is not 0"), std::string::npos);
  b = encode(sample());
  b[7] = 0x80;
  EXPECT_NE(why(b).find("reserved header field is not 0"), std::string::npos);
  b = encode(sample());
  std::swap(b[12], b[15]);  // 0x01020304 written big-endian first and last byte
  std::swap(b[13], b[14]);
  EXPECT_NE(why(b).find("byte order mismatch"), std::string::npos);
  b = encode(sample());
  b[16] ^= 1;  // 370.5 with its lowest mantissa bit flipped
  EXPECT_NE(why(b).find("floating-point format mismatch"), std::string::npos);
  b = encode(sample());
  std::reverse(b.begin() + 16, b.begin() + 24);  // the double in the other byte order
  EXPECT_NE(why(b).find("floating-point format mismatch"), std::string::npos);
}

// Loop structure, as the verifier sees a decoded program (verify() is what load() runs).
Instruction op(Opcode o, std::uint32_t target = 0, std::uint32_t count = 0) {
  Instruction ins;
  ins.op = o;
  ins.target = target;
  ins.count = count;
  ins.line = 1;
  return ins;
}
Instruction hover() {
  Instruction h = op(Opcode::kHover);
  h.duration = 1;
  return h;
}

// depth Repeats, one Hover, depth Nexts, each pair well formed.
Program nest(std::size_t depth) {
  Program p;
  p.source_name = "nest.vcl";
  const auto d = static_cast<std::uint32_t>(depth);
  for (std::uint32_t k = 0; k < d; ++k) p.code.push_back(op(Opcode::kRepeat, 2 * d + 1 - k, 2));
  p.code.push_back(hover());
  for (std::uint32_t k = 0; k < d; ++k) p.code.push_back(op(Opcode::kNext, d - k));
  return p;
}

TEST(Verifier, LoopsNestSixteenDeepButNotSeventeen) {
  EXPECT_EQ(verdict(nest(1)), "");
  EXPECT_EQ(verdict(nest(kMaxLoopDepth)), "");
  const std::string deep = verdict(nest(kMaxLoopDepth + 1));
  EXPECT_NE(deep.find("instruction 16 (Repeat): loops nested deeper than 16"), std::string::npos)
      << deep;
  // Through the loader too.
  const fms::Result<Program> r = load(encode(nest(kMaxLoopDepth + 1)), "n.vclb");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message,
            "bad bytecode (instruction 16 (Repeat): loops nested deeper than 16)");
  EXPECT_TRUE(load(encode(nest(kMaxLoopDepth)), "n.vclb"));
}

TEST(Verifier, StrayNextIsRejected) {
  Program p;
  p.code = {hover(), op(Opcode::kNext, 0)};
  EXPECT_NE(verdict(p).find("instruction 1 (Next): no loop to close"), std::string::npos)
      << verdict(p);
  // A Next after its loop was already closed is as stray.
  p.code = {op(Opcode::kRepeat, 3, 2), hover(), op(Opcode::kNext, 1), op(Opcode::kNext, 1)};
  EXPECT_NE(verdict(p).find("instruction 3 (Next): no loop to close"), std::string::npos)
      << verdict(p);
}

TEST(Verifier, RepeatMustJumpJustPastItsNext) {
  Program p;
  // Repeat 0 .. Next 2; Land 3, Hover 4. Target 3 is right; 4 skips the Land; 2 is the Next.
  p.code = {op(Opcode::kRepeat, 3, 2), hover(), op(Opcode::kNext, 1), op(Opcode::kLand), hover()};
  EXPECT_EQ(verdict(p), "");
  p.code[0].target = 4;
  EXPECT_NE(verdict(p).find("instruction 0 (Repeat): jump target 4 is not past its Next"),
            std::string::npos)
      << verdict(p);
  p.code[0].target = 5;
  EXPECT_NE(verdict(p).find("instruction 0 (Repeat): jump target 5 is not past its Next"),
            std::string::npos)
      << verdict(p);
  p.code[0].target = 2;
  EXPECT_NE(verdict(p).find("instruction 0 (Repeat): jump target 2 is not past its Next"),
            std::string::npos)
      << verdict(p);
  p.code[0].target = 1;  // its own body: would loop on the Repeat itself
  EXPECT_NE(verdict(p).find("instruction 0 (Repeat): jump target 1 is out of range"),
            std::string::npos)
      << verdict(p);
}

TEST(Verifier, EmptyLoopBodyIsValid) {
  // Repeat 3 { } compiles to a Repeat and its Next side by side; the sequencer runs it
  // without taking a tick (tests/runtime/vm).
  Program p;
  p.code = {op(Opcode::kRepeat, 2, 3), op(Opcode::kNext, 1), op(Opcode::kLand)};
  EXPECT_EQ(verdict(p), "");
  EXPECT_TRUE(load(encode(p), "e.vclb"));
  // The Next of an empty body must still point at its (empty) body, not at the Repeat.
  p.code[1].target = 0;
  EXPECT_NE(verdict(p).find("(Next): jump target 0 is not its loop's body"), std::string::npos)
      << verdict(p);
}

TEST(Loader, TrailingBytes) {
  auto b = encode(sample());
  b.push_back(0);
  EXPECT_NE(why(b).find("trailing bytes"), std::string::npos);
}

TEST(Loader, ImpossibleInstructionCountDoesNotAllocate) {
  const Program p = sample();
  auto b = encode(p);
  const std::size_t count_at = kHeaderSize + 2 + p.source_name.size();
  for (int k = 0; k < 4; ++k) b[count_at + static_cast<std::size_t>(k)] = 0xFF;
  EXPECT_NE(why(with_crc(b)).find("exceeds the limit"), std::string::npos);
}

TEST(Crc32, KnownValue) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(s.data()),
                                                s.size())),
            0xCBF43926u);
}

TEST(OpcodeTable, EveryOpcodeHasANameAndOperandsWithinLimits) {
  for (std::size_t i = 0; i < kOpcodeCount; ++i) {
    const OpcodeInfo& oi = info(static_cast<Opcode>(i));
    EXPECT_NE(std::string(oi.name), "");
    EXPECT_LE(oi.operand_count, kMaxOperands);
  }
  EXPECT_STREQ(info(Opcode::kBankToTurn).name, "BankToTurn");
}

}  // namespace
