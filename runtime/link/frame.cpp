#include "link/frame.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <stdexcept>

namespace fms::link {

namespace {

std::uint32_t read_u32(const std::uint8_t* p) {
  return std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 | std::uint32_t{p[2]} << 16 |
         std::uint32_t{p[3]} << 24;
}

std::uint64_t read_u64(const std::uint8_t* p) {
  return std::uint64_t{read_u32(p)} | std::uint64_t{read_u32(p + 4)} << 32;
}

void put_le(std::vector<std::uint8_t>& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

}  // namespace

bool is_known(std::uint8_t type) {
  switch (static_cast<FrameType>(type)) {
    case FrameType::kCommand:
    case FrameType::kHello:
    case FrameType::kReply:
    case FrameType::kTelemetry:
      return true;
  }
  return false;
}

const char* to_string(FrameType t) {
  switch (t) {
    case FrameType::kCommand:
      return "command";
    case FrameType::kHello:
      return "hello";
    case FrameType::kReply:
      return "reply";
    case FrameType::kTelemetry:
      return "telemetry";
  }
  return "unknown";
}

Tag hmac(const Key& key, std::span<const std::uint8_t> bytes) {
  Tag tag{};
  unsigned int len = 0;
  if (!HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), bytes.data(), bytes.size(),
            tag.data(), &len) ||
      len != tag.size())
    throw std::runtime_error("HMAC-SHA256 failed in libcrypto");
  return tag;
}

std::vector<std::uint8_t> encode(const Key& key, const Frame& frame) {
  if (frame.payload.size() > kMaxPayloadBytes)
    throw std::length_error("link frame payload of " + std::to_string(frame.payload.size()) +
                            " bytes exceeds the limit of " + std::to_string(kMaxPayloadBytes));
  std::vector<std::uint8_t> out;
  out.reserve(kMinFrameBytes + frame.payload.size());
  put_le(out, kMinFrameBytes - kLengthBytes + frame.payload.size(), 4);
  out.push_back(kVersion);
  out.push_back(static_cast<std::uint8_t>(frame.type));
  put_le(out, 0, 2);
  put_le(out, frame.link_id, 4);
  put_le(out, frame.counter, 8);
  out.insert(out.end(), frame.payload.begin(), frame.payload.end());
  const Tag tag = hmac(key, out);
  out.insert(out.end(), tag.begin(), tag.end());
  return out;
}

ParseResult parse(const Key& key, std::span<const std::uint8_t> bytes, Frame& frame) {
  ParseResult r;
  if (bytes.size() < kLengthBytes) return r;
  // The limit is checked on the length field alone, before anything is buffered for it.
  const std::uint64_t length = read_u32(bytes.data());
  if (length < kMinFrameBytes - kLengthBytes || length > kMaxFrameBytes - kLengthBytes) {
    r.status = ParseStatus::kMalformed;
    r.error = "frame length " + std::to_string(length) + " outside " +
              std::to_string(kMinFrameBytes - kLengthBytes) + ".." +
              std::to_string(kMaxFrameBytes - kLengthBytes);
    return r;
  }
  if (bytes.size() >= 6 && bytes[4] != kVersion) {
    r.status = ParseStatus::kMalformed;
    r.error = "unknown frame version " + std::to_string(bytes[4]) + " (this side speaks " +
              std::to_string(kVersion) + ")";
    return r;
  }
  if (bytes.size() >= 8 && (bytes[6] != 0 || bytes[7] != 0)) {
    r.status = ParseStatus::kMalformed;
    r.error = "frame flags must be 0";
    return r;
  }
  const std::size_t total = kLengthBytes + static_cast<std::size_t>(length);
  if (bytes.size() < total) return r;

  const std::size_t signed_bytes = total - kTagBytes;
  const Tag expected = hmac(key, bytes.first(signed_bytes));
  r.consumed = total;
  if (CRYPTO_memcmp(expected.data(), bytes.data() + signed_bytes, kTagBytes) != 0) {
    r.status = ParseStatus::kBadTag;
    r.error = "tag does not verify (wrong key or altered frame)";
    return r;
  }
  frame.type = static_cast<FrameType>(bytes[5]);
  frame.link_id = read_u32(bytes.data() + 8);
  frame.counter = read_u64(bytes.data() + 12);
  frame.payload.assign(reinterpret_cast<const char*>(bytes.data()) + kHeaderBytes,
                       signed_bytes - kHeaderBytes);
  r.status = ParseStatus::kFrame;
  return r;
}

void FrameReader::feed(std::span<const std::uint8_t> bytes) {
  if (!dead_.empty()) return;
  // Drop what was consumed before growing, so the buffer holds one frame plus one feed.
  if (start_ > 0) {
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(start_));
    start_ = 0;
  }
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
}

ParseResult FrameReader::next(Frame& frame) {
  if (!dead_.empty()) return {ParseStatus::kMalformed, 0, dead_};
  ParseResult r = parse(key_, std::span(buffer_).subspan(start_), frame);
  if (r.status == ParseStatus::kMalformed) {
    dead_ = r.error;
    buffer_.clear();
    buffer_.shrink_to_fit();
    start_ = 0;
    return r;
  }
  start_ += r.consumed;
  if (start_ == buffer_.size()) {
    buffer_.clear();
    start_ = 0;
  }
  return r;
}

std::string LinkState::accept(const Frame& frame) {
  const auto type = static_cast<std::uint8_t>(frame.type);
  if (!is_known(type)) return "unknown frame type " + std::to_string(type);
  const bool from_server = (type & kFromServer) != 0;
  if (from_server != peer_is_server_)
    return std::string("a ") + to_string(frame.type) + " frame cannot come from the " +
           (peer_is_server_ ? "server" : "console");
  if (frame.link_id != link_id_)
    return "frame for link " + std::to_string(frame.link_id) + " on link " +
           std::to_string(link_id_);
  if (frame.counter <= last_counter_)
    return "stale or replayed counter " + std::to_string(frame.counter) + " (last accepted " +
           std::to_string(last_counter_) + ")";
  last_counter_ = frame.counter;
  return {};
}

std::string to_hex(std::span<const std::uint8_t> bytes) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  out.reserve(bytes.size() * 2);
  for (std::uint8_t b : bytes) {
    out.push_back(digits[b >> 4]);
    out.push_back(digits[b & 15]);
  }
  return out;
}

}  // namespace fms::link
