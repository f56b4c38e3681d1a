// The console-to-vehicle link's frame: one header owns the wire format; docs/link.md describes
// the same format for people, so that a frame can be built by hand.
//
// Every integer little-endian:
//
//   offset  size  field
//   ------  ----  -------------------------------------------------------------------
//        0     4  u32 length L: the bytes that follow this field (16 + payload + 32)
//        4     1  u8  version (kVersion)
//        5     1  u8  type (FrameType; bit 7 set: sent by the server)
//        6     2  u16 flags, 0
//        8     4  u32 link id: chosen by the server for each connection, in its hello
//       12     8  u64 counter: increases with every frame one side sends on a link
//       20     n  payload: UTF-8 JSON text (payload.h), n = L - 48
//   20 + n    32  tag: HMAC-SHA256(key, bytes 0 .. 20 + n), the whole frame before it
//
// The receiver checks the length against kMaxFrameBytes from the first four bytes, before it
// buffers anything more; then version and flags; then the tag, in constant time; only then
// does it look at the type, the link id, the counter and, last, the payload.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace fms::link {

inline constexpr std::uint8_t kVersion = 1;
inline constexpr std::size_t kKeyBytes = 32;
inline constexpr std::size_t kTagBytes = 32;
inline constexpr std::size_t kLengthBytes = 4;
inline constexpr std::size_t kHeaderBytes = 20;                          // length field included
inline constexpr std::size_t kMinFrameBytes = kHeaderBytes + kTagBytes;  // empty payload
// The largest frame, all fields included: room for a mission of some 20 000 lines.
inline constexpr std::size_t kMaxFrameBytes = 1u << 20;
inline constexpr std::size_t kMaxPayloadBytes = kMaxFrameBytes - kMinFrameBytes;

inline constexpr std::uint8_t kFromServer = 0x80;

enum class FrameType : std::uint8_t {
  kCommand = 0x01,    // console -> server: one request (docs/link.md)
  kHello = 0x81,      // server -> console, first frame of a link: announces the link id
  kReply = 0x82,      // server -> console: the answer to one command, or a refusal
  kTelemetry = 0x83,  // server -> console: status snapshots and events
};
bool is_known(std::uint8_t type);
const char* to_string(FrameType t);

using Key = std::array<std::uint8_t, kKeyBytes>;
using Tag = std::array<std::uint8_t, kTagBytes>;

struct Frame {
  FrameType type = FrameType::kCommand;
  std::uint32_t link_id = 0;
  std::uint64_t counter = 0;
  std::string payload;
};

// HMAC-SHA256 (OpenSSL libcrypto) of `bytes` under `key`.
Tag hmac(const Key& key, std::span<const std::uint8_t> bytes);

// The frame's bytes, tag included. The payload must not exceed kMaxPayloadBytes (throws
// std::length_error otherwise: a sender's bug, never a peer's input).
std::vector<std::uint8_t> encode(const Key& key, const Frame& frame);

enum class ParseStatus {
  kNeedMore,   // a frame has begun but not all of it is here yet
  kFrame,      // `frame` holds an authenticated frame; `consumed` bytes were used
  kBadTag,     // a well-formed frame whose tag does not verify; `consumed` bytes skipped
  kMalformed,  // the stream cannot be read on (length out of range, unknown version/flags)
};

struct ParseResult {
  ParseStatus status = ParseStatus::kNeedMore;
  std::size_t consumed = 0;
  std::string error;  // why, for kBadTag and kMalformed
};

// Reads one frame from the start of `bytes` and authenticates it with `key`. Nothing past
// the length field is trusted until the tag has verified: a kFrame result's type may still be
// one this side does not accept (the caller checks direction, link id and counter).
ParseResult parse(const Key& key, std::span<const std::uint8_t> bytes, Frame& frame);

// A byte stream cut into frames: bytes arrive in any pieces, frames come out whole. Holds at
// most one frame's worth of bytes plus what the last feed() brought.
class FrameReader {
 public:
  explicit FrameReader(const Key& key) : key_(key) {}
  void feed(std::span<const std::uint8_t> bytes);
  // The next frame, a refusal, or kNeedMore. After kMalformed the stream is dead: every later
  // call returns kMalformed again.
  ParseResult next(Frame& frame);
  std::size_t buffered() const { return buffer_.size() - start_; }
  bool mid_frame() const { return buffered() > 0; }

 private:
  Key key_;
  std::vector<std::uint8_t> buffer_;
  std::size_t start_ = 0;
  std::string dead_;
};

// What one side remembers of a link to refuse frames that are not for it, stale or replayed.
class LinkState {
 public:
  LinkState() = default;
  LinkState(std::uint32_t link_id, bool peer_is_server)
      : link_id_(link_id), peer_is_server_(peer_is_server) {}
  // Empty if the frame is acceptable (and then remembers its counter), else the reason.
  std::string accept(const Frame& frame);
  std::uint32_t link_id() const { return link_id_; }
  std::uint64_t last_counter() const { return last_counter_; }

 private:
  std::uint32_t link_id_ = 0;
  bool peer_is_server_ = false;
  std::uint64_t last_counter_ = 0;
};

// Lower-case hex of bytes, for logs and docs.
std::string to_hex(std::span<const std::uint8_t> bytes);

}  // namespace fms::link
