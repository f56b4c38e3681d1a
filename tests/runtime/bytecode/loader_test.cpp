// The loader trusts nothing: each way a file can be wrong has its own clear message.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "bytecode.h"
#include "disasm.h"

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
  const LoadResult r = load(b, "f.vclb");
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.error.rfind("f.vclb: bad bytecode (", 0), 0u) << r.error;
  return r.error;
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
  ASSERT_EQ(verify(p), "");
  const LoadResult r = load(encode(p), "f.vclb");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.program.source_name, "sample.vcl");
  ASSERT_EQ(r.program.code.size(), 5u);
  EXPECT_EQ(r.program.code[2].heading_mode, HeadingMode::kFixed);
  EXPECT_DOUBLE_EQ(r.program.code[2].heading, 0.5);
  EXPECT_EQ(r.program.code[4].line, 4u);
  EXPECT_EQ(disassemble(r.program), disassemble(p));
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
