// A bytecode writer for tests, written from docs/bytecode.md alone: it calls neither the
// compiler nor fms::bytecode's encoder (nor its CRC), so a crafted file is what a user following
// the documentation would write by hand.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace vclb_writer {

// The opcode numbers and operand orders of the doc's instruction table.
enum Op : std::uint8_t {
  kTakeoffTo = 0,
  kHover = 1,
  kFlyTo = 2,
  kMoveTo = 3,
  kBankToTurn = 4,
  kLand = 5,
  kRepeat = 6,
  kNext = 7
};

// Flags: bit 0 frame (rel), bits 1-2 heading mode (0 keep, 1 auto, 2 fixed), bit 3 passby.
inline constexpr std::uint8_t kRel = 1;
inline constexpr std::uint8_t kHeadingAuto = 1 << 1;
inline constexpr std::uint8_t kHeadingFixed = 2 << 1;
inline constexpr std::uint8_t kPassby = 1 << 3;

class Writer {
 public:
  explicit Writer(std::string source_name = "crafted.vcl") : name_(std::move(source_name)) {}

  Writer& takeoff_to(double x, double y, double z, std::uint32_t line, std::uint8_t flags = 0) {
    begin(kTakeoffTo, flags, line);
    f64(x), f64(y), f64(z);
    return *this;
  }
  Writer& hover(double x, double y, double z, double heading, double duration, std::uint32_t line,
                std::uint8_t flags = 0) {
    begin(kHover, flags, line);
    f64(x), f64(y), f64(z), f64(heading), f64(duration);
    return *this;
  }
  Writer& fly_to(double x, double y, double z, double vel, std::uint32_t line,
                 std::uint8_t flags = kHeadingAuto, double heading = 0) {
    begin(kFlyTo, flags, line);
    f64(x), f64(y), f64(z), f64(vel), f64(heading);
    return *this;
  }
  Writer& move_to(double x, double y, double z, double vel, std::uint32_t line,
                  std::uint8_t flags = 0, double heading = 0) {
    begin(kMoveTo, flags, line);
    f64(x), f64(y), f64(z), f64(vel), f64(heading);
    return *this;
  }
  Writer& bank_to_turn(double turn, double radius, double vel, std::uint32_t line) {
    begin(kBankToTurn, 0, line);
    f64(turn), f64(radius), f64(vel);
    return *this;
  }
  Writer& land(std::uint32_t line) {
    begin(kLand, 0, line);
    return *this;
  }
  // Repeat count target, where target is one past the matching Next: patched by next().
  Writer& repeat(std::uint32_t count, std::uint32_t line) {
    open_.push_back({count_, body_.size()});
    begin(kRepeat, 0, line);
    u32(count), u32(0);
    return *this;
  }
  // Next target, where target is the loop body (the instruction after the Repeat).
  Writer& next(std::uint32_t line) {
    const Open o = open_.back();
    open_.pop_back();
    begin(kNext, 0, line);
    u32(o.index + 1);
    const std::uint32_t after = count_;
    std::memcpy(&body_[o.offset + 2 + 4], le32(after).data(), 4);
    return *this;
  }

  // The whole file: header, then body (name, count, instructions, line table).
  std::vector<std::uint8_t> bytes() const {
    std::vector<std::uint8_t> body;
    const auto n = static_cast<std::uint16_t>(name_.size());
    body.push_back(static_cast<std::uint8_t>(n & 0xFF));
    body.push_back(static_cast<std::uint8_t>(n >> 8));
    body.insert(body.end(), name_.begin(), name_.end());
    append(body, le32(count_));
    body.insert(body.end(), body_.begin(), body_.end());
    for (std::uint32_t line : lines_) append(body, le32(line));

    std::vector<std::uint8_t> out = {0x1B, 'V', 'C', 'L', 1, 0, 0, 0, '\r', '\n', 0x1A, '\n'};
    append(out, le32(0x01020304));
    append(out, le64(bits(370.5)));
    append(out, le32(static_cast<std::uint32_t>(body.size())));
    append(out, le32(crc32(body)));
    out.insert(out.end(), body.begin(), body.end());
    return out;
  }

 private:
  struct Open {
    std::uint32_t index;
    std::size_t offset;
  };
  static std::vector<std::uint8_t> le32(std::uint32_t v) {
    return {static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8),
            static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 24)};
  }
  static std::vector<std::uint8_t> le64(std::uint64_t v) {
    std::vector<std::uint8_t> out;
    for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    return out;
  }
  static std::uint64_t bits(double d) {
    std::uint64_t u = 0;
    std::memcpy(&u, &d, sizeof u);
    return u;
  }
  static void append(std::vector<std::uint8_t>& to, const std::vector<std::uint8_t>& b) {
    to.insert(to.end(), b.begin(), b.end());
  }
  // CRC-32 as zlib computes it (IEEE 802.3, reflected, polynomial 0xEDB88320).
  static std::uint32_t crc32(const std::vector<std::uint8_t>& data) {
    std::uint32_t crc = 0xFFFFFFFFu;
    for (std::uint8_t b : data) {
      crc ^= b;
      for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return ~crc;
  }
  void begin(Op op, std::uint8_t flags, std::uint32_t line) {
    body_.push_back(op);
    body_.push_back(flags);
    lines_.push_back(line);
    ++count_;
  }
  void f64(double v) { append(body_, le64(bits(v))); }
  void u32(std::uint32_t v) { append(body_, le32(v)); }

  std::string name_;
  std::vector<std::uint8_t> body_;
  std::vector<std::uint32_t> lines_;
  std::vector<Open> open_;
  std::uint32_t count_ = 0;
};

}  // namespace vclb_writer
