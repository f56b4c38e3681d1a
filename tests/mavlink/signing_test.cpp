// MAVLink 2 message signing (runtime/mavlink/signing.h, docs/mavlink.md "Signing"): a signed
// frame worked out by hand from the specification, malformed and foreign signatures, replays,
// the one-minute window for a new stream, and what each mode does with each kind of frame.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "mavlink/frame.h"
#include "mavlink/signing.h"

namespace fms::mavlink {
namespace {

using Bytes = std::vector<std::uint8_t>;

// docs/mavlink.md, "A frame built by hand": a HEARTBEAT of system 1, component 1, sequence 0.
const Bytes kHeartbeat = {0xfd, 0x09, 0x00, 0x00, 0x00, 0x01, 0x01, 0x00, 0x00, 0x00, 0x04,
                          0x00, 0x00, 0x00, 0x04, 0x00, 0x11, 0x03, 0x03, 0xff, 0x31};

// The same frame signed as the specification says, worked out apart from this code (Python's
// hashlib and an X.25 of its own; node-mavlink's MavLinkProtocolV2.sign gives the same bytes):
// key 00 01 .. 1f, link id 1, timestamp 1 000 000 000 000 (0xe8d4a51000, some 116 days after
// 2015-01-01).
//   incompat flags 0x01, so the checksum changes: X.25 of bytes 1..18 and CRC_EXTRA 50 = 0xc918
//   signature = SHA-256(key + the 21 bytes through the checksum + 01 + 00 10 a5 d4 e8 00)[0..6)
const Bytes kSignedHeartbeat = {0xfd, 0x09, 0x01, 0x00, 0x00, 0x01, 0x01, 0x00, 0x00,
                                0x00,  // header, flag 0x01
                                0x04, 0x00, 0x00, 0x00, 0x04, 0x00, 0x11, 0x03, 0x03,  // payload
                                0x18, 0xc9,                                            // checksum
                                0x01,                                                  // link id
                                0x00, 0x10, 0xa5, 0xd4, 0xe8, 0x00,                    // timestamp
                                0x3e, 0xf7, 0x24, 0x6d, 0x33, 0xa4};                   // signature
constexpr std::uint64_t kVectorTimestamp = 1'000'000'000'000;
constexpr std::uint8_t kVectorLink = 1;

SigningKey vector_key() {
  SigningKey k{};
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = static_cast<std::uint8_t>(i);
  return k;
}

Frame parse_one(const Bytes& bytes) {
  Parser p;
  const std::vector<Frame> frames = p.feed(bytes);
  EXPECT_EQ(frames.size(), 1u);
  return frames.empty() ? Frame{} : frames[0];
}

// A signed HEARTBEAT of (sysid, compid) under `key`.
Bytes signed_heartbeat(const SigningKey& key, std::uint8_t link_id, std::uint64_t timestamp,
                       std::uint8_t sysid = 1, std::uint8_t compid = 1) {
  Bytes plain = kHeartbeat;
  plain[5] = sysid;
  plain[6] = compid;
  Crc crc;  // the unsigned checksum of the changed ids; sign_frame recomputes it with the flag
  crc.add(std::span<const std::uint8_t>(plain).subspan(1, 18));
  crc.add(find_message(Heartbeat::kId)->crc_extra);
  plain[19] = static_cast<std::uint8_t>(crc.value() & 0xFF);
  plain[20] = static_cast<std::uint8_t>(crc.value() >> 8);
  auto out = sign_frame(plain, key, link_id, timestamp);
  EXPECT_TRUE(out) << out.error().text();
  return out ? *out : Bytes{};
}

struct FixedClock {
  std::uint64_t now = kVectorTimestamp;
  Signing::Clock fn() {
    return [this] { return now; };
  }
};

TEST(MavlinkSigning, SignsTheFrameWorkedOutByHand) {
  auto out = sign_frame(kHeartbeat, vector_key(), kVectorLink, kVectorTimestamp);
  ASSERT_TRUE(out) << out.error().text();
  EXPECT_EQ(*out, kSignedHeartbeat);
}

TEST(MavlinkSigning, TheParserKeepsTheSignatureAndTheCheckAcceptsIt) {
  const Frame f = parse_one(kSignedHeartbeat);
  EXPECT_TRUE(f.is_signed());
  EXPECT_EQ(f.checksum, 0xc918);
  const Signature s = read_signature(f);
  EXPECT_EQ(s.link_id, kVectorLink);
  EXPECT_EQ(s.timestamp, kVectorTimestamp);
  EXPECT_EQ(s.value, (SignatureValue{0x3e, 0xf7, 0x24, 0x6d, 0x33, 0xa4}));
  EXPECT_EQ(signed_bytes(f), Bytes(kSignedHeartbeat.begin(), kSignedHeartbeat.begin() + 21));
  FixedClock clock;
  Signing signing(SigningMode::kRequire, vector_key(), 0, clock.fn());
  EXPECT_EQ(signing.incoming(f), Verdict::kSigned);
  EXPECT_EQ(signing.stats().signed_accepted, 1u);
}

TEST(MavlinkSigning, KeysFromPassphrasesAreSha256AsGroundStationsMakeThem) {
  // sha256sum of "0123456789abcdef" four times (64 characters), by coreutils.
  const SigningKey expected = {0xa8, 0xae, 0x6e, 0x6e, 0xe9, 0x29, 0xab, 0xea, 0x3a, 0xfc, 0xfc,
                               0x52, 0x58, 0xc8, 0xcc, 0xd6, 0xf8, 0x52, 0x73, 0xe0, 0xd4, 0x62,
                               0x6d, 0x26, 0xc7, 0x27, 0x9f, 0x32, 0x50, 0xf7, 0x7c, 0x8e};
  std::string text;
  for (int i = 0; i < 4; ++i) text += "0123456789abcdef";
  EXPECT_EQ(signing_key_from_passphrase(text), expected);
  // The link key whose file reads 0123456789abcdef... has that text as its passphrase.
  link::Key link_key{};
  for (std::size_t i = 0; i < link_key.size(); ++i)
    link_key[i] = static_cast<std::uint8_t>(0x01 + 0x22 * (i % 8));
  EXPECT_EQ(signing_key_for(link_key), expected);
  // It is not the link key itself.
  EXPECT_NE(std::vector<std::uint8_t>(expected.begin(), expected.end()),
            std::vector<std::uint8_t>(link_key.begin(), link_key.end()));
}

TEST(MavlinkSigning, ModesParseByName) {
  EXPECT_EQ(*parse_signing_mode("off"), SigningMode::kOff);
  EXPECT_EQ(*parse_signing_mode("sign"), SigningMode::kSign);
  EXPECT_EQ(*parse_signing_mode("require"), SigningMode::kRequire);
  const auto bad = parse_signing_mode("on");
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().text(), "'on': expected off, sign or require");
  for (SigningMode m : {SigningMode::kOff, SigningMode::kSign, SigningMode::kRequire})
    EXPECT_EQ(*parse_signing_mode(signing_mode_name(m)), m);
}

TEST(MavlinkSigning, EveryAlteredSignatureByteAndAnotherKeyAreBadSignatures) {
  for (std::size_t i = 21; i < kSignedHeartbeat.size(); ++i) {
    Bytes b = kSignedHeartbeat;
    b[i] ^= 0x01;  // link id, timestamp or signature: the checksum does not cover them
    FixedClock clock;
    Signing signing(SigningMode::kRequire, vector_key(), 0, clock.fn());
    EXPECT_EQ(signing.incoming(parse_one(b)), Verdict::kBadSignature) << "byte " << i;
    EXPECT_EQ(signing.stats().refused_bad_signature, 1u);
    EXPECT_EQ(signing.streams(), 0u);  // a refused frame starts no stream
  }
  // A payload altered and its checksum made good again: the signature still catches it.
  Bytes b = kSignedHeartbeat;
  b[10] = 0x05;  // custom_mode 5
  Crc crc;
  crc.add(std::span<const std::uint8_t>(b).subspan(1, 18));
  crc.add(find_message(Heartbeat::kId)->crc_extra);
  b[19] = static_cast<std::uint8_t>(crc.value() & 0xFF);
  b[20] = static_cast<std::uint8_t>(crc.value() >> 8);
  FixedClock clock;
  Signing signing(SigningMode::kSign, vector_key(), 0, clock.fn());
  EXPECT_EQ(signing.incoming(parse_one(b)), Verdict::kBadSignature);
  // Another key.
  SigningKey other = vector_key();
  other[31] ^= 0x80;
  Signing foreign(SigningMode::kRequire, other, 0, clock.fn());
  EXPECT_EQ(foreign.incoming(parse_one(kSignedHeartbeat)), Verdict::kBadSignature);
}

TEST(MavlinkSigning, AShortSignatureIsAFrameNotYetWhole) {
  Parser p;
  const Bytes cut(kSignedHeartbeat.begin(), kSignedHeartbeat.end() - 1);
  EXPECT_TRUE(p.feed(cut).empty());
  EXPECT_EQ(p.buffered(), cut.size());
  EXPECT_EQ(p.feed(Bytes{kSignedHeartbeat.back()}).size(), 1u);
}

TEST(MavlinkSigning, SignFrameRefusesWhatIsNotOneUnsignedMavlink2Frame) {
  const SigningKey key = vector_key();
  const Bytes v1 = {0xfe, 0x09, 0x00, 0x01, 0x01, 0x00, 0x04, 0x00, 0x00,
                    0x00, 0x04, 0x00, 0x11, 0x03, 0x03, 0x65, 0xf2};
  EXPECT_EQ(sign_frame(v1, key, 0, 1).error().text(), "cannot sign: not a MAVLink 2 frame");
  EXPECT_EQ(sign_frame(kSignedHeartbeat, key, 0, 1).error().text(),
            "cannot sign: 34 bytes, not one frame of 9 payload bytes");
  Bytes flagged = kHeartbeat;
  flagged[2] = 0x01;
  EXPECT_EQ(sign_frame(flagged, key, 0, 1).error().text(),
            "cannot sign: the frame has incompat flags set already");
  EXPECT_EQ(sign_frame(kHeartbeat, key, 0, kTimestampMax + 1).error().text(),
            "cannot sign: the timestamp is over 48 bits");
  Bytes unknown = kHeartbeat;
  unknown[7] = 0xfe;
  EXPECT_EQ(sign_frame(unknown, key, 0, 1).error().text(), "cannot sign: message 254 is not known");
  EXPECT_FALSE(sign_frame(Bytes(kHeartbeat.begin(), kHeartbeat.end() - 1), key, 0, 1));
}

TEST(MavlinkSigning, AReplayedOrEarlierTimestampOfAStreamIsRefused) {
  const SigningKey key = vector_key();
  FixedClock clock;
  Signing signing(SigningMode::kRequire, key, 0, clock.fn());
  const std::uint64_t t = kVectorTimestamp;
  EXPECT_EQ(signing.incoming(parse_one(signed_heartbeat(key, 1, t))), Verdict::kSigned);
  // The very same frame again.
  EXPECT_EQ(signing.incoming(parse_one(signed_heartbeat(key, 1, t))), Verdict::kReplayed);
  // An earlier one of the same stream, though well inside the minute.
  EXPECT_EQ(signing.incoming(parse_one(signed_heartbeat(key, 1, t - 1))), Verdict::kReplayed);
  EXPECT_EQ(signing.incoming(parse_one(signed_heartbeat(key, 1, t + 1))), Verdict::kSigned);
  // Streams are (system, component, link id): the same timestamp on another is its first.
  EXPECT_EQ(signing.incoming(parse_one(signed_heartbeat(key, 2, t))), Verdict::kSigned);
  EXPECT_EQ(signing.incoming(parse_one(signed_heartbeat(key, 1, t, 255, 190))), Verdict::kSigned);
  EXPECT_EQ(signing.incoming(parse_one(signed_heartbeat(key, 1, t, 255, 191))), Verdict::kSigned);
  EXPECT_EQ(signing.streams(), 4u);
  EXPECT_EQ(signing.stats().refused_replayed, 2u);
  EXPECT_EQ(signing.stats().signed_accepted, 5u);
}

TEST(MavlinkSigning, ANewStreamMayBeAtMostOneMinuteBehind) {
  const SigningKey key = vector_key();
  FixedClock clock;
  Signing signing(SigningMode::kRequire, key, 0, clock.fn());
  const std::uint64_t now = clock.now;
  EXPECT_EQ(signing.incoming(parse_one(signed_heartbeat(key, 1, now - kTimestampWindow - 1))),
            Verdict::kTooOld);
  EXPECT_EQ(signing.streams(), 0u);
  EXPECT_EQ(signing.incoming(parse_one(signed_heartbeat(key, 1, now - kTimestampWindow))),
            Verdict::kSigned);
  // A stream accepted once is still refused once it falls more than a minute behind.
  clock.now += 2 * kTimestampWindow;
  EXPECT_EQ(signing.incoming(parse_one(signed_heartbeat(key, 1, now + 1))), Verdict::kTooOld);
  EXPECT_EQ(signing.stats().refused_replayed, 2u);
  // A frame from ahead of our clock moves the local timestamp on: a new stream is then judged
  // against it, and what we sign comes after it.
  const std::uint64_t ahead = clock.now + 10 * kTimestampWindow;
  EXPECT_EQ(signing.incoming(parse_one(signed_heartbeat(key, 7, ahead))), Verdict::kSigned);
  EXPECT_EQ(signing.timestamp(), ahead);
  EXPECT_EQ(signing.incoming(parse_one(signed_heartbeat(key, 8, clock.now))), Verdict::kTooOld);
  const Frame sent = parse_one(signing.outgoing(kHeartbeat));
  EXPECT_EQ(read_signature(sent).timestamp, ahead + 1);
}

TEST(MavlinkSigning, OutgoingTimestampsFollowTheClockAndAlwaysIncrease) {
  const SigningKey key = vector_key();
  FixedClock clock;
  Signing signing(SigningMode::kSign, key, 3, clock.fn());
  std::uint64_t last = 0;
  for (int i = 0; i < 5; ++i) {  // a clock that does not move: one more each frame
    const Frame f = parse_one(signing.outgoing(kHeartbeat));
    ASSERT_TRUE(f.is_signed());
    const Signature s = read_signature(f);
    EXPECT_EQ(s.link_id, 3);
    EXPECT_EQ(s.timestamp, kVectorTimestamp + static_cast<std::uint64_t>(i));
    EXPECT_GT(s.timestamp, last);
    last = s.timestamp;
  }
  clock.now += 1000;
  EXPECT_EQ(read_signature(parse_one(signing.outgoing(kHeartbeat))).timestamp, clock.now);
  clock.now -= 5000;  // a clock set back: still after the last
  EXPECT_EQ(read_signature(parse_one(signing.outgoing(kHeartbeat))).timestamp,
            kVectorTimestamp + 1001);
  // What one endpoint signs, another with the same key accepts, once each.
  Signing peer(SigningMode::kRequire, key, 0, clock.fn());
  const Bytes frame = signing.outgoing(kHeartbeat);
  EXPECT_EQ(peer.incoming(parse_one(frame)), Verdict::kSigned);
  EXPECT_EQ(peer.incoming(parse_one(frame)), Verdict::kReplayed);
  EXPECT_EQ(signing.stats().frames_signed, 8u);
}

TEST(MavlinkSigning, EachModeTakesAndRefusesWhatItSays) {
  const SigningKey key = vector_key();
  const Bytes v1 = {0xfe, 0x09, 0x00, 0x01, 0x01, 0x00, 0x04, 0x00, 0x00,
                    0x00, 0x04, 0x00, 0x11, 0x03, 0x03, 0x65, 0xf2};
  FixedClock clock;
  Signing off(SigningMode::kOff, key, 0, clock.fn());
  EXPECT_EQ(off.outgoing(kHeartbeat), kHeartbeat);
  EXPECT_EQ(off.incoming(parse_one(kHeartbeat)), Verdict::kUnsigned);
  EXPECT_EQ(off.incoming(parse_one(v1)), Verdict::kUnsigned);
  EXPECT_EQ(off.incoming(parse_one(kSignedHeartbeat)), Verdict::kRefusedSigned);
  EXPECT_EQ(off.stats().refused_signed, 1u);
  EXPECT_EQ(off.stats().frames_signed, 0u);

  Signing sign(SigningMode::kSign, key, 0, clock.fn());
  EXPECT_TRUE(parse_one(sign.outgoing(kHeartbeat)).is_signed());
  EXPECT_EQ(sign.incoming(parse_one(kHeartbeat)), Verdict::kUnsigned);
  EXPECT_EQ(sign.incoming(parse_one(v1)), Verdict::kUnsigned);
  EXPECT_EQ(sign.incoming(parse_one(kSignedHeartbeat)), Verdict::kSigned);
  Bytes bad = kSignedHeartbeat;
  bad.back() ^= 0xff;
  EXPECT_EQ(sign.incoming(parse_one(bad)), Verdict::kBadSignature);  // checked when present
  EXPECT_EQ(sign.stats().unsigned_accepted, 2u);

  Signing require(SigningMode::kRequire, key, 0, clock.fn());
  EXPECT_EQ(require.incoming(parse_one(kHeartbeat)), Verdict::kRefusedUnsigned);
  EXPECT_EQ(require.incoming(parse_one(v1)), Verdict::kRefusedUnsigned);  // v1 cannot be signed
  EXPECT_EQ(require.incoming(parse_one(kSignedHeartbeat)), Verdict::kSigned);
  EXPECT_EQ(require.stats().refused_unsigned, 2u);
  EXPECT_FALSE(accepted(Verdict::kRefusedUnsigned));
  EXPECT_TRUE(accepted(Verdict::kSigned));
  EXPECT_EQ(describe(Verdict::kRefusedUnsigned), "unsigned while signing is required");
}

TEST(MavlinkSigning, TheClockCountsTenMicrosecondsSince2015) {
  const std::uint64_t t = signing_timestamp_now();
  // 2026-01-01 00:00 UTC is 4018 days after 2015-01-01: some 3.47e13 units; and below 48 bits.
  EXPECT_GT(t, std::uint64_t{4018} * 86400 * 100000);
  EXPECT_LT(t, kTimestampMax);
}

}  // namespace
}  // namespace fms::mavlink
