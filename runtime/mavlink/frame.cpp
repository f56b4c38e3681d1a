#include "mavlink/frame.h"

#include <algorithm>

namespace fms::mavlink {

void Crc::add(std::uint8_t byte) {
  std::uint8_t t = byte ^ static_cast<std::uint8_t>(crc_ & 0xFF);
  t ^= static_cast<std::uint8_t>(t << 4);
  crc_ = static_cast<std::uint16_t>((crc_ >> 8) ^ (t << 8) ^ (t << 3) ^ (t >> 4));
}

void Crc::add(std::span<const std::uint8_t> bytes) {
  for (std::uint8_t b : bytes) add(b);
}

void Crc::add(std::string_view text) {
  for (char c : text) add(static_cast<std::uint8_t>(c));
}

std::vector<std::uint8_t> encode_v2(const MessageInfo& info, std::span<const std::uint8_t> payload,
                                    std::uint8_t seq, std::uint8_t sysid, std::uint8_t compid) {
  std::size_t len = std::min(payload.size(), info.max_length);
  while (len > 1 && payload[len - 1] == 0) --len;  // MAVLink 2 payload truncation
  std::vector<std::uint8_t> out = {kMagicV2,
                                   static_cast<std::uint8_t>(len),
                                   0,
                                   0,
                                   seq,
                                   sysid,
                                   compid,
                                   static_cast<std::uint8_t>(info.id & 0xFF),
                                   static_cast<std::uint8_t>((info.id >> 8) & 0xFF),
                                   static_cast<std::uint8_t>((info.id >> 16) & 0xFF)};
  out.insert(out.end(), payload.begin(), payload.begin() + static_cast<std::ptrdiff_t>(len));
  Crc crc;
  crc.add(std::span<const std::uint8_t>(out).subspan(1));
  crc.add(info.crc_extra);
  out.push_back(static_cast<std::uint8_t>(crc.value() & 0xFF));
  out.push_back(static_cast<std::uint8_t>(crc.value() >> 8));
  return out;
}

int Parser::try_frame(Frame& out) {
  const bool v2 = buffer_[0] == kMagicV2;
  const std::size_t header = v2 ? kHeaderV2 : kHeaderV1;
  if (buffer_.size() < header) return 0;
  const std::size_t len = buffer_[1];
  Frame f;
  f.version = v2 ? 2 : 1;
  if (v2) {
    f.incompat_flags = buffer_[2];
    f.compat_flags = buffer_[3];
    f.seq = buffer_[4];
    f.sysid = buffer_[5];
    f.compid = buffer_[6];
    f.msgid = buffer_[7] | (buffer_[8] << 8) | (static_cast<std::uint32_t>(buffer_[9]) << 16);
    if (f.incompat_flags & ~kIncompatSigned) {
      ++stats_.bad_flags;  // a flag this implementation does not understand: drop, as specified
      return -1;
    }
  } else {
    f.seq = buffer_[2];
    f.sysid = buffer_[3];
    f.compid = buffer_[4];
    f.msgid = buffer_[5];
  }
  const std::size_t total = header + len + 2 + (f.is_signed() ? kSignatureLength : 0);
  if (buffer_.size() < total) return 0;
  const MessageInfo* info = find_message(f.msgid);
  if (!info) {
    ++stats_.unknown_msgid;
    return -1;
  }
  if (len > info->max_length) {
    ++stats_.bad_length;
    return -1;
  }
  Crc crc;
  crc.add(std::span<const std::uint8_t>(buffer_).subspan(1, header - 1 + len));
  crc.add(info->crc_extra);
  const std::uint16_t got =
      static_cast<std::uint16_t>(buffer_[header + len] | (buffer_[header + len + 1] << 8));
  if (got != crc.value()) {
    ++stats_.bad_crc;
    return -1;
  }
  f.payload.assign(buffer_.begin() + static_cast<std::ptrdiff_t>(header),
                   buffer_.begin() + static_cast<std::ptrdiff_t>(header + len));
  f.checksum = got;
  if (f.is_signed())
    std::copy_n(buffer_.begin() + static_cast<std::ptrdiff_t>(header + len + 2), kSignatureLength,
                f.signature.begin());
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(total));
  ++stats_.frames;
  if (!v2) ++stats_.v1_frames;
  out = std::move(f);
  return 1;
}

std::vector<Frame> Parser::feed(std::span<const std::uint8_t> bytes) {
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
  std::vector<Frame> frames;
  while (!buffer_.empty()) {
    const auto magic = std::find_if(buffer_.begin(), buffer_.end(),
                                    [](std::uint8_t b) { return b == kMagicV2 || b == kMagicV1; });
    stats_.skipped_bytes += static_cast<std::uint64_t>(magic - buffer_.begin());
    buffer_.erase(buffer_.begin(), magic);
    if (buffer_.empty()) break;
    Frame f;
    const int r = try_frame(f);
    if (r == 0) break;  // wait for the rest
    if (r > 0) {
      frames.push_back(std::move(f));
    } else {
      buffer_.erase(buffer_.begin());  // resynchronise after the magic that failed
      ++stats_.skipped_bytes;
    }
  }
  return frames;
}

}  // namespace fms::mavlink
