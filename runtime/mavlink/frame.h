// MAVLink frames on the wire (docs/mavlink.md, "Frames"): the MAVLink 2 frame the door sends and
// receives, the MAVLink 1 frame it accepts, the X.25 (CRC-16/MCRF4XX) checksum with each
// message's CRC_EXTRA, and a streaming parser that finds frames in any byte stream.
//
//   MAVLink 2: FD len incompat compat seq sysid compid msgid(3, LE) payload(len) crc(2, LE)
//              [signature(13) when incompat & 0x01]
//   MAVLink 1: FE len seq sysid compid msgid(1) payload(len) crc(2, LE)
//   crc: X.25 over every byte after the magic up to the payload's end, then CRC_EXTRA.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "mavlink/messages.h"

namespace fms::mavlink {

inline constexpr std::uint8_t kMagicV2 = 0xFD;
inline constexpr std::uint8_t kMagicV1 = 0xFE;
inline constexpr std::size_t kHeaderV2 = 10;  // magic to msgid
inline constexpr std::size_t kHeaderV1 = 6;
inline constexpr std::size_t kSignatureLength = 13;
inline constexpr std::uint8_t kIncompatSigned = 0x01;

// CRC-16/MCRF4XX as MAVLink uses it (the "X.25" of the specification): initial 0xFFFF,
// reflected polynomial 0x1021, no final XOR.
class Crc {
 public:
  void add(std::uint8_t byte);
  void add(std::span<const std::uint8_t> bytes);
  void add(std::string_view text);
  std::uint16_t value() const { return crc_; }

 private:
  std::uint16_t crc_ = 0xFFFF;
};

struct Frame {
  int version = 2;  // 1 or 2
  std::uint8_t incompat_flags = 0, compat_flags = 0;
  std::uint8_t seq = 0, sysid = 0, compid = 0;
  std::uint32_t msgid = 0;
  std::vector<std::uint8_t> payload;  // as received (zero-extend with unpack)
  std::uint16_t checksum = 0;         // as received (it checked)
  // When is_signed(): the 13 bytes after the checksum, as received and not yet checked (link
  // id, timestamp, signature: mavlink/signing.h reads and checks them).
  std::array<std::uint8_t, kSignatureLength> signature{};
  bool is_signed() const { return (incompat_flags & kIncompatSigned) != 0; }
};

// A MAVLink 2 frame of `info`'s message: the payload's trailing zero bytes cut (the first byte
// always stays), the checksum with the message's CRC_EXTRA. Unsigned.
std::vector<std::uint8_t> encode_v2(const MessageInfo& info, std::span<const std::uint8_t> payload,
                                    std::uint8_t seq, std::uint8_t sysid, std::uint8_t compid);

template <class T>
std::vector<std::uint8_t> encode(const T& message, std::uint8_t seq, std::uint8_t sysid,
                                 std::uint8_t compid) {
  return encode_v2(*find_message(T::kId), pack(message), seq, sysid, compid);
}

struct ParserStats {
  std::uint64_t frames = 0;         // whole frames with a good checksum
  std::uint64_t v1_frames = 0;      // of which MAVLink 1
  std::uint64_t bad_crc = 0;        // a frame's checksum did not match
  std::uint64_t unknown_msgid = 0;  // a frame of a message not in messages.h (no CRC_EXTRA)
  std::uint64_t bad_length = 0;     // a payload longer than its message's definition
  std::uint64_t bad_flags = 0;      // MAVLink 2 incompat flags other than signing
  std::uint64_t skipped_bytes = 0;  // bytes that began no frame (garbage between frames)
};

// Feed it bytes as they arrive (any split, any garbage in between); it returns the frames that
// are whole and check, in order (a signed frame's checksum checked, its signature not: the
// endpoint's Signing does that). A bad checksum, an unknown message or a bad length costs one
// byte: the parser looks for the next magic after the one that failed, so a frame hidden behind
// a corrupted one is still found. A frame not yet whole waits for more bytes (at most one
// frame's worth, 280 bytes, is kept).
class Parser {
 public:
  std::vector<Frame> feed(std::span<const std::uint8_t> bytes);
  const ParserStats& stats() const { return stats_; }
  std::size_t buffered() const { return buffer_.size(); }

 private:
  // Tries a frame at buffer_[0] (a magic): 1 whole and good, 0 needs more bytes, -1 bad.
  int try_frame(Frame& out);
  std::vector<std::uint8_t> buffer_;
  ParserStats stats_;
};

}  // namespace fms::mavlink
