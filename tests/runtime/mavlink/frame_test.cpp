// MAVLink framing (runtime/mavlink/frame.h): the frames written by hand in docs/mavlink.md,
// truncation, MAVLink 1 frames, and a parser fed garbage, bad checksums, unknown messages and
// frames split anywhere.
#include <gtest/gtest.h>

#include "mavlink/frame.h"

namespace fms::mavlink {
namespace {

using Bytes = std::vector<std::uint8_t>;

// docs/mavlink.md, "A frame built by hand": a HEARTBEAT of system 1, component 1, sequence 0.
const Bytes kHeartbeat = {0xfd, 0x09, 0x00, 0x00, 0x00, 0x01, 0x01, 0x00, 0x00, 0x00, 0x04,
                          0x00, 0x00, 0x00, 0x04, 0x00, 0x11, 0x03, 0x03, 0xff, 0x31};
// The same message as a MAVLink 1 frame.
const Bytes kHeartbeatV1 = {0xfe, 0x09, 0x00, 0x01, 0x01, 0x00, 0x04, 0x00, 0x00,
                            0x00, 0x04, 0x00, 0x11, 0x03, 0x03, 0x65, 0xf2};
// COMMAND_LONG NAV_LAND for system 1 from a ground station (255, 190), sequence 7: the
// confirmation byte (0) is the payload's last, so it is cut: 32 bytes, not 33.
Bytes land_command() {
  Bytes b = {0xfd, 0x20, 0x00, 0x00, 0x07, 0xff, 0xbe, 0x4c, 0x00, 0x00};
  b.insert(b.end(), 28, 0x00);
  b.insert(b.end(), {0x15, 0x00, 0x01, 0x01, 0xa8, 0x5a});
  return b;
}

Heartbeat doc_heartbeat() {
  Heartbeat h;
  h.type = kMavTypeHelicopter;
  h.autopilot = kMavAutopilotGeneric;
  h.base_mode = kModeFlagCustomModeEnabled | kModeFlagStabilizeEnabled;
  h.custom_mode = 4;
  h.system_status = static_cast<std::uint8_t>(MavState::kStandby);
  h.mavlink_version = kMavlinkVersion;
  return h;
}

TEST(MavlinkFrame, EncodesTheDocumentedHeartbeat) {
  EXPECT_EQ(encode(doc_heartbeat(), 0, 1, 1), kHeartbeat);
}

TEST(MavlinkFrame, TruncatesTrailingZerosButKeepsOneByte) {
  CommandLong c;
  c.target_system = 1;
  c.target_component = 1;
  c.command = kCmdNavLand;
  EXPECT_EQ(encode(c, 7, 255, 190), land_command());
  const Bytes empty = encode(ExtendedSysState{}, 0, 1, 1);
  EXPECT_EQ(empty[1], 1);  // an all-zero payload keeps its first byte
  EXPECT_EQ(empty.size(), kHeaderV2 + 1 + 2);
}

TEST(MavlinkParser, ReadsTheDocumentedFrames) {
  Parser p;
  Bytes stream = kHeartbeat;
  const Bytes land = land_command();
  stream.insert(stream.end(), land.begin(), land.end());
  stream.insert(stream.end(), kHeartbeatV1.begin(), kHeartbeatV1.end());
  const std::vector<Frame> frames = p.feed(stream);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].msgid, Heartbeat::kId);
  const auto h = unpack<Heartbeat>(frames[0].payload);
  EXPECT_EQ(h.type, kMavTypeHelicopter);
  EXPECT_EQ(h.custom_mode, 4u);
  EXPECT_EQ(frames[1].msgid, CommandLong::kId);
  EXPECT_EQ(frames[1].sysid, 255);
  EXPECT_EQ(frames[1].compid, 190);
  EXPECT_EQ(frames[1].seq, 7);
  const auto c = unpack<CommandLong>(frames[1].payload);  // 32 bytes, zero-extended
  EXPECT_EQ(c.command, kCmdNavLand);
  EXPECT_EQ(c.target_system, 1);
  EXPECT_EQ(c.confirmation, 0);
  EXPECT_EQ(frames[2].version, 1);
  EXPECT_EQ(unpack<Heartbeat>(frames[2].payload).system_status, 3);
  EXPECT_EQ(p.stats().frames, 3u);
  EXPECT_EQ(p.stats().v1_frames, 1u);
  EXPECT_EQ(p.stats().skipped_bytes, 0u);
}

TEST(MavlinkParser, ResyncsAfterGarbageBetweenFrames) {
  Parser p;
  Bytes stream = {0x00, 0x13, 0x37, 0xfd, 0x02};  // garbage, with a magic that begins nothing
  stream.insert(stream.end(), kHeartbeat.begin(), kHeartbeat.end());
  stream.insert(stream.end(), {0xaa, 0xbb});
  stream.insert(stream.end(), kHeartbeat.begin(), kHeartbeat.end());
  std::vector<Frame> frames = p.feed(stream);
  // The stray 0xfd 0x02 claims a 2-byte payload; it fails its checksum and the parser moves on.
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(p.stats().frames, 2u);
  EXPECT_GE(p.stats().skipped_bytes, 5u);
}

TEST(MavlinkParser, CountsABadChecksumAndFindsTheNextFrame) {
  Parser p;
  Bytes bad = kHeartbeat;
  bad[12] ^= 0x01;  // one payload bit flipped
  Bytes stream = bad;
  stream.insert(stream.end(), kHeartbeat.begin(), kHeartbeat.end());
  const std::vector<Frame> frames = p.feed(stream);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(p.stats().bad_crc, 1u);
  EXPECT_EQ(frames[0].payload, Bytes(kHeartbeat.begin() + 10, kHeartbeat.end() - 2));
}

TEST(MavlinkParser, AFrameHiddenInsideACorruptedOneIsFound) {
  // A frame whose length byte was damaged so that it swallows the next one.
  Parser p;
  Bytes stream = kHeartbeat;
  stream[1] = 0x0c;  // claims 12 payload bytes, more than a HEARTBEAT has: the next magic is tried
  stream.insert(stream.end(), kHeartbeat.begin(), kHeartbeat.end());
  EXPECT_EQ(p.feed(stream).size(), 1u);
  EXPECT_EQ(p.stats().bad_length, 1u);
  // A length within the definition but wrong: the checksum fails, the next magic is tried.
  Parser q;
  stream = kHeartbeat;
  stream[1] = 0x08;
  stream.insert(stream.end(), kHeartbeat.begin(), kHeartbeat.end());
  EXPECT_EQ(q.feed(stream).size(), 1u);
  EXPECT_EQ(q.stats().bad_crc, 1u);
}

TEST(MavlinkParser, TruncatedFrameWaitsAndCompletes) {
  Parser p;
  for (std::size_t cut = 1; cut < kHeartbeat.size(); ++cut) {
    Parser q;
    EXPECT_TRUE(q.feed(std::span(kHeartbeat).first(cut)).empty()) << cut;
    EXPECT_EQ(q.feed(std::span(kHeartbeat).subspan(cut)).size(), 1u) << cut;
    EXPECT_EQ(q.stats().bad_crc, 0u);
  }
  // Byte by byte.
  std::size_t got = 0;
  for (std::uint8_t b : kHeartbeat) got += p.feed(std::span(&b, 1)).size();
  EXPECT_EQ(got, 1u);
}

TEST(MavlinkParser, UnknownMessageIsCountedAndSkipped) {
  // MESSAGE_INTERVAL (244) is not spoken: no CRC_EXTRA to check it with.
  Bytes unknown = {0xfd, 0x04, 0x00, 0x00, 0x00, 0xff, 0xbe, 244,
                   0x00, 0x00, 0x05, 0x00, 0x01, 0x01, 0x12, 0x34};
  Parser p;
  Bytes stream = unknown;
  stream.insert(stream.end(), kHeartbeat.begin(), kHeartbeat.end());
  const std::vector<Frame> frames = p.feed(stream);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].msgid, Heartbeat::kId);
  EXPECT_EQ(p.stats().unknown_msgid, 1u);
}

TEST(MavlinkParser, RefusesUnknownIncompatFlagsAndOverlongPayloads) {
  Parser p;
  Bytes flagged = kHeartbeat;
  flagged[2] = 0x02;  // an incompatibility flag nobody defined
  EXPECT_TRUE(p.feed(flagged).empty());
  EXPECT_EQ(p.stats().bad_flags, 1u);
  // A HEARTBEAT claiming 12 bytes (its definition has 9), with a checksum that would match.
  Bytes longer = {0xfd, 12, 0, 0, 0, 1, 1, 0, 0, 0};
  longer.insert(longer.end(), 12, 0x01);
  Crc crc;
  crc.add(std::span<const std::uint8_t>(longer).subspan(1));
  crc.add(find_message(Heartbeat::kId)->crc_extra);
  longer.push_back(static_cast<std::uint8_t>(crc.value() & 0xFF));
  longer.push_back(static_cast<std::uint8_t>(crc.value() >> 8));
  Parser q;
  EXPECT_TRUE(q.feed(longer).empty());
  EXPECT_EQ(q.stats().bad_length, 1u);
}

TEST(MavlinkParser, SignedFramesAreReadWithTheirSignatureLength) {
  Bytes signed_frame = kHeartbeat;
  signed_frame[2] = kIncompatSigned;
  // The checksum covers the flags: recompute it, then append 13 signature bytes. (pop_back,
  // not resize(size() - 2): GCC 12's -Warray-bounds sees a resize that could grow by 2^64 - 2
  // in the sanitizer build, FMS_SANITIZE=ON, and that build stopped there.)
  signed_frame.pop_back();
  signed_frame.pop_back();
  Crc crc;
  crc.add(std::span<const std::uint8_t>(signed_frame).subspan(1));
  crc.add(find_message(Heartbeat::kId)->crc_extra);
  signed_frame.push_back(static_cast<std::uint8_t>(crc.value() & 0xFF));
  signed_frame.push_back(static_cast<std::uint8_t>(crc.value() >> 8));
  signed_frame.insert(signed_frame.end(), kSignatureLength, 0x5a);
  Bytes stream = signed_frame;
  stream.insert(stream.end(), kHeartbeat.begin(), kHeartbeat.end());
  Parser p;
  const std::vector<Frame> frames = p.feed(stream);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_TRUE(frames[0].is_signed());
  EXPECT_FALSE(frames[1].is_signed());
}

TEST(MavlinkParser, NeverKeepsMoreThanOneFrame) {
  Parser p;
  Bytes noise(100000);
  for (std::size_t i = 0; i < noise.size(); ++i)
    noise[i] = static_cast<std::uint8_t>((i * 2654435761u) >> 13);
  p.feed(noise);
  EXPECT_LE(p.buffered(), kHeaderV2 + 255 + 2 + kSignatureLength);
}

}  // namespace
}  // namespace fms::mavlink
