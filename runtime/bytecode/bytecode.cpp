#include "bytecode/bytecode.h"

#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <optional>
#include <utility>

#include "io/read_file.h"

namespace fms::bytecode {
namespace {

#define VCL_OPCODE_INFO(name, vcl_name, flag_mask, heading_modes, doc, ...)                 \
  OpcodeInfo{vcl_name,                                                                      \
             static_cast<std::uint8_t>(flag_mask),                                          \
             heading_modes,                                                                 \
             doc,                                                                           \
             static_cast<std::uint8_t>(std::initializer_list<Operand>{__VA_ARGS__}.size()), \
             {__VA_ARGS__}},
const OpcodeInfo kOpcodeInfo[] = {VCL_OPCODES(VCL_OPCODE_INFO)};
#undef VCL_OPCODE_INFO
static_assert(std::size(kOpcodeInfo) == kOpcodeCount);

bool is_integer_operand(Operand kind) {
  return kind == Operand::kCount || kind == Operand::kTarget;
}

// Little-endian writer.
class Writer {
 public:
  explicit Writer(std::vector<std::uint8_t>& out) : out_(out) {}
  void u8(std::uint8_t v) { out_.push_back(v); }
  void u16(std::uint16_t v) {
    for (int i = 0; i < 2; ++i) out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void f64(double v) {
    const auto bits = std::bit_cast<std::uint64_t>(v);
    for (int i = 0; i < 8; ++i) out_.push_back(static_cast<std::uint8_t>(bits >> (8 * i)));
  }
  void bytes(const void* data, std::size_t n) {
    if (n == 0) return;
    const std::size_t old = out_.size();
    out_.resize(old + n);
    std::memcpy(out_.data() + old, data, n);
  }

 private:
  std::vector<std::uint8_t>& out_;
};

// Every read of untrusted bytes goes through here; a short read sets failed() and yields 0.
class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}
  bool failed() const { return failed_; }
  std::size_t remaining() const { return bytes_.size() - pos_; }
  std::size_t position() const { return pos_; }
  bool take(std::size_t n, const std::uint8_t** data) {
    if (failed_ || remaining() < n) {
      failed_ = true;
      return false;
    }
    *data = bytes_.data() + pos_;
    pos_ += n;
    return true;
  }
  std::uint8_t u8() { return static_cast<std::uint8_t>(le(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(le(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4)); }
  double f64() { return std::bit_cast<double>(le(8)); }

 private:
  std::uint64_t le(std::size_t n) {
    const std::uint8_t* p = nullptr;
    if (!take(n, &p)) return 0;
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
    return v;
  }
  std::span<const std::uint8_t> bytes_;
  std::size_t pos_ = 0;
  bool failed_ = false;
};

std::string describe_operand_error(std::uint32_t index, const char* op_name, Operand kind,
                                   const char* why) {
  return "instruction " + std::to_string(index) + " (" + op_name + "): operand '" +
         operand_name(kind) + "' " + why;
}

// Why the value is out of range for its operand kind, or nullptr when it is fine.
const char* operand_range_error(Operand kind, double v, HeadingMode heading_mode) {
  if (!std::isfinite(v)) return "is not a finite number";
  switch (kind) {
    case Operand::kX:
    case Operand::kY:
    case Operand::kZ:
      return std::fabs(v) <= kMaxCoordinateM ? nullptr : "is out of range (|v| > 1e6 m)";
    case Operand::kHeading:
      if (heading_mode != HeadingMode::kFixed) return v == 0 ? nullptr : "must be 0 unless fixed";
      return (v > -std::numbers::pi && v <= std::numbers::pi) ? nullptr
                                                              : "is out of range (-pi, pi]";
    case Operand::kDuration:
      return (v > 0 && v <= kMaxDurationS) ? nullptr : "is out of range (0, 1e6] s";
    case Operand::kVel:
      return (v > 0 && v <= kMaxSpeedMps) ? nullptr : "is out of range (0, 150] m/s";
    case Operand::kTurn:
      return (v != 0 && std::fabs(v) <= kMaxTurnRad) ? nullptr
                                                     : "is out of range (0 < |v| <= 4 pi rad)";
    case Operand::kRadius:
      return (v > 0 && v <= kMaxRadiusM) ? nullptr : "is out of range (0, 1e5] m";
    case Operand::kCount:
      return v >= 1 ? nullptr : "must be at least 1";
    case Operand::kTarget:
      return nullptr;  // checked with the loop structure
  }
  return "has an unknown kind";
}

}  // namespace

const OpcodeInfo& info(Opcode op) {
  return kOpcodeInfo[static_cast<std::size_t>(op)];
}

const char* operand_name(Operand operand) {
  switch (operand) {
    case Operand::kX:
      return "x";
    case Operand::kY:
      return "y";
    case Operand::kZ:
      return "z";
    case Operand::kHeading:
      return "heading";
    case Operand::kDuration:
      return "duration";
    case Operand::kVel:
      return "vel";
    case Operand::kTurn:
      return "turn";
    case Operand::kRadius:
      return "radius";
    case Operand::kCount:
      return "count";
    case Operand::kTarget:
      return "target";
  }
  return "?";
}

bool is_flight(Opcode op) {
  return op != Opcode::kRepeat && op != Opcode::kNext;
}

double Instruction::operand(Operand kind) const {
  switch (kind) {
    case Operand::kX:
      return x;
    case Operand::kY:
      return y;
    case Operand::kZ:
      return z;
    case Operand::kHeading:
      return heading;
    case Operand::kDuration:
      return duration;
    case Operand::kVel:
      return vel;
    case Operand::kTurn:
      return turn;
    case Operand::kRadius:
      return radius;
    case Operand::kCount:
      return count;
    case Operand::kTarget:
      return target;
  }
  return 0;
}

void Instruction::set_operand(Operand kind, double value) {
  switch (kind) {
    case Operand::kX:
      x = value;
      break;
    case Operand::kY:
      y = value;
      break;
    case Operand::kZ:
      z = value;
      break;
    case Operand::kHeading:
      heading = value;
      break;
    case Operand::kDuration:
      duration = value;
      break;
    case Operand::kVel:
      vel = value;
      break;
    case Operand::kTurn:
      turn = value;
      break;
    case Operand::kRadius:
      radius = value;
      break;
    case Operand::kCount:
      count = static_cast<std::uint32_t>(value);
      break;
    case Operand::kTarget:
      target = static_cast<std::uint32_t>(value);
      break;
  }
}

std::uint8_t Instruction::flags() const {
  std::uint8_t f = 0;
  if (frame == Frame::kRel) f |= kFlagFrame;
  if (transit == Transit::kPassby) f |= kFlagPassby;
  f |= static_cast<std::uint8_t>(static_cast<std::uint8_t>(heading_mode) << kHeadingModeShift);
  return f;
}

std::uint32_t crc32(std::span<const std::uint8_t> bytes) {
  static const auto table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::uint8_t b : bytes) c = table[(c ^ b) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::vector<std::uint8_t> encode(const Program& program) {
  // The body is written in place after a header whose size and checksum are patched last.
  std::vector<std::uint8_t> out;
  out.reserve(kHeaderSize + 16 + program.source_name.size() + program.code.size() * 40);
  Writer w(out);
  w.bytes(kMagic.data(), kMagic.size());
  w.u16(kFormatVersion);
  w.u16(0);
  w.bytes(kSentinel.data(), kSentinel.size());
  w.u32(kByteOrderCheck);
  w.f64(kFloatCheck);
  w.u32(0);  // body size, patched below
  w.u32(0);  // body CRC-32, patched below
  const std::size_t name_len = std::min(program.source_name.size(), kMaxSourceNameBytes);
  w.u16(static_cast<std::uint16_t>(name_len));
  w.bytes(program.source_name.data(), name_len);
  w.u32(static_cast<std::uint32_t>(program.code.size()));
  for (const Instruction& ins : program.code) {
    const OpcodeInfo& oi = info(ins.op);
    w.u8(static_cast<std::uint8_t>(ins.op));
    w.u8(ins.flags());
    for (std::size_t k = 0; k < oi.operand_count; ++k) {
      if (is_integer_operand(oi.operands[k])) {
        w.u32(static_cast<std::uint32_t>(ins.operand(oi.operands[k])));
      } else {
        w.f64(ins.operand(oi.operands[k]));
      }
    }
  }
  for (const Instruction& ins : program.code) w.u32(ins.line);
  const std::span<const std::uint8_t> body(out.data() + kHeaderSize, out.size() - kHeaderSize);
  const auto patch_u32 = [&](std::size_t at, std::uint32_t v) {
    for (int i = 0; i < 4; ++i)
      out[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
  };
  const std::uint32_t crc = crc32(body);
  patch_u32(kHeaderSize - 8, static_cast<std::uint32_t>(body.size()));
  patch_u32(kHeaderSize - 4, crc);
  return out;
}

Result<> verify(const Program& program) {
  const std::size_t n = program.code.size();
  if (n > kMaxInstructions) return fail("too many instructions");
  std::vector<std::uint32_t> open_loops;  // indices of Repeat instructions
  for (std::uint32_t i = 0; i < n; ++i) {
    const Instruction& ins = program.code[i];
    if (static_cast<std::size_t>(ins.op) >= kOpcodeCount) {
      return fail("instruction " + std::to_string(i) + ": unknown opcode");
    }
    const OpcodeInfo& oi = info(ins.op);
    const std::uint8_t flags = ins.flags();
    if ((flags & ~(oi.flag_mask | kHeadingModeMask)) != 0) {
      return fail("instruction " + std::to_string(i) + " (" + oi.name + "): invalid flags");
    }
    if (static_cast<unsigned>(ins.heading_mode) > 2 ||
        !(oi.heading_modes & (1u << static_cast<unsigned>(ins.heading_mode)))) {
      return fail("instruction " + std::to_string(i) + " (" + oi.name + "): invalid heading mode");
    }
    for (std::size_t k = 0; k < oi.operand_count; ++k) {
      const Operand kind = oi.operands[k];
      if (const char* why = operand_range_error(kind, ins.operand(kind), ins.heading_mode)) {
        return fail(describe_operand_error(i, oi.name, kind, why));
      }
    }
    if (ins.line == 0) return fail("instruction " + std::to_string(i) + ": line table entry is 0");
    if (ins.op == Opcode::kRepeat) {
      if (open_loops.size() >= kMaxLoopDepth) {
        return fail("instruction " + std::to_string(i) + " (Repeat): loops nested deeper than 16");
      }
      if (ins.target <= i + 1 || ins.target > n) {
        return fail("instruction " + std::to_string(i) + " (Repeat): jump target " +
                    std::to_string(ins.target) + " is out of range");
      }
      open_loops.push_back(i);
    } else if (ins.op == Opcode::kNext) {
      if (open_loops.empty()) {
        return fail("instruction " + std::to_string(i) + " (Next): no loop to close");
      }
      const std::uint32_t head = open_loops.back();
      open_loops.pop_back();
      if (ins.target != head + 1) {
        return fail("instruction " + std::to_string(i) + " (Next): jump target " +
                    std::to_string(ins.target) + " is not its loop's body");
      }
      if (program.code[head].target != i + 1) {
        return fail("instruction " + std::to_string(head) + " (Repeat): jump target " +
                    std::to_string(program.code[head].target) + " is not past its Next");
      }
    }
  }
  if (!open_loops.empty()) {
    return fail("instruction " + std::to_string(open_loops.back()) +
                " (Repeat): loop is never closed");
  }
  return {};
}

bool looks_like_bytecode(std::span<const std::uint8_t> bytes) {
  return bytes.size() >= kMagic.size() &&
         std::memcmp(bytes.data(), kMagic.data(), kMagic.size()) == 0;
}

Result<Program> load(std::span<const std::uint8_t> bytes, std::string_view file_label) {
  Program program;
  auto reject = [&](const std::string& why) -> Result<Program> {
    return fail("bad bytecode (" + why + ")", Location{std::string(file_label)});
  };

  Reader h(bytes);
  const std::uint8_t* p = nullptr;
  if (!h.take(kMagic.size(), &p)) return reject("truncated header");
  if (std::memcmp(p, kMagic.data(), kMagic.size()) != 0)
    return reject("not a VCL bytecode file: bad magic");
  const std::uint16_t version = h.u16();
  const std::uint16_t reserved = h.u16();
  if (!h.take(kSentinel.size(), &p)) return reject("truncated header");
  if (h.failed()) return reject("truncated header");
  if (version != kFormatVersion) {
    return reject("format version " + std::to_string(version) + ", expected " +
                  std::to_string(kFormatVersion));
  }
  if (std::memcmp(p, kSentinel.data(), kSentinel.size()) != 0) {
    return reject("corrupted sentinel: the file was probably transferred in text mode");
  }
  if (reserved != 0) return reject("reserved header field is not 0");
  const std::uint32_t order = h.u32();
  const double float_check = h.f64();
  const std::uint32_t body_size = h.u32();
  const std::uint32_t body_crc = h.u32();
  if (h.failed()) return reject("truncated header");
  if (order != kByteOrderCheck) return reject("byte order mismatch");
  if (float_check != kFloatCheck) return reject("floating-point format mismatch");
  if (h.remaining() < body_size) {
    return reject("truncated: body is " + std::to_string(h.remaining()) + " bytes, header says " +
                  std::to_string(body_size));
  }
  if (h.remaining() > body_size) return reject("trailing bytes after the body");
  const std::uint8_t* body_data = nullptr;
  h.take(body_size, &body_data);
  const std::span<const std::uint8_t> body(body_data, body_size);
  if (crc32(body) != body_crc) return reject("checksum mismatch: the file is corrupted");

  Reader b(body);
  const std::uint16_t name_len = b.u16();
  if (name_len > kMaxSourceNameBytes) return reject("source name too long");
  if (!b.take(name_len, &p)) return reject("truncated source name");
  program.source_name.assign(reinterpret_cast<const char*>(p), name_len);
  const std::uint32_t count = b.u32();
  if (b.failed()) return reject("truncated instruction count");
  if (count > kMaxInstructions)
    return reject("instruction count " + std::to_string(count) + " exceeds the limit");
  // Each instruction needs at least 2 bytes plus its line entry: reject impossible counts
  // before allocating for them.
  if (static_cast<std::uint64_t>(count) * 6 > b.remaining())
    return reject("truncated instructions");
  std::vector<Instruction>& code = program.code;
  code.resize(count);
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::uint8_t op = b.u8();
    const std::uint8_t flags = b.u8();
    if (b.failed()) return reject("truncated at instruction " + std::to_string(i));
    if (op >= kOpcodeCount) {
      return reject("instruction " + std::to_string(i) + ": unknown opcode " + std::to_string(op));
    }
    Instruction& ins = code[i];
    ins.op = static_cast<Opcode>(op);
    const OpcodeInfo& oi = info(ins.op);
    if ((flags & ~(oi.flag_mask | kHeadingModeMask)) != 0) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02x", flags);
      return reject("instruction " + std::to_string(i) + " (" + oi.name + "): invalid flags " +
                    hex);
    }
    const unsigned mode = (flags & kHeadingModeMask) >> kHeadingModeShift;
    if (mode > 2)
      return reject("instruction " + std::to_string(i) + " (" + oi.name +
                    "): invalid heading mode");
    ins.frame = (flags & kFlagFrame) ? Frame::kRel : Frame::kAbs;
    ins.transit = (flags & kFlagPassby) ? Transit::kPassby : Transit::kStopover;
    ins.heading_mode = static_cast<HeadingMode>(mode);
    for (std::size_t k = 0; k < oi.operand_count; ++k) {
      const Operand kind = oi.operands[k];
      ins.set_operand(kind, is_integer_operand(kind) ? static_cast<double>(b.u32()) : b.f64());
    }
    if (b.failed()) return reject("truncated at instruction " + std::to_string(i));
  }
  for (std::uint32_t i = 0; i < count; ++i) code[i].line = b.u32();
  if (b.failed()) return reject("truncated line table");
  if (b.remaining() != 0) return reject("trailing bytes after the line table");
  if (const Result<> valid = verify(program); !valid) return reject(valid.error().message);
  return program;
}

Result<Program> load_file(const std::string& path) {
  // "cannot read PATH: No such file or directory", "... Is a directory": the path is in the text.
  const Result<std::string> file = io::read_file(path);
  if (!file) return fail(file.error());
  const std::vector<std::uint8_t> bytes(file->begin(), file->end());
  return load(bytes, path);
}

}  // namespace fms::bytecode
