// MAVLink 2 message signing (mavlink.io, "Message Signing"; docs/mavlink.md, "Signing"): a signed
// frame has incompat flag 0x01 set (inside its checksum) and 13 bytes after the checksum:
//
//   link id (1) | timestamp (6, LE: 10 us units since 2015-01-01 00:00 UTC) | signature (6)
//   signature = first 6 bytes of SHA-256(key(32) + frame from the magic through the checksum
//                                        + link id + timestamp)
//
// The key is 32 bytes; `fms serve` derives it from the link key (signing_key_for). Signing holds
// one endpoint's state: the timestamp it signs with and, for every (system, component, link id)
// stream it has accepted a signed frame from, that stream's last timestamp.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <span>
#include <string_view>
#include <vector>

#include "link/frame.h"
#include "mavlink/frame.h"
#include "result/result.h"

namespace fms::mavlink {

inline constexpr std::size_t kSigningKeyLength = 32;
using SigningKey = std::array<std::uint8_t, kSigningKeyLength>;
inline constexpr std::size_t kSignatureValueLength = 6;
using SignatureValue = std::array<std::uint8_t, kSignatureValueLength>;

inline constexpr std::int64_t kSigningEpochUnixS = 1420070400;  // 2015-01-01 00:00:00 UTC
inline constexpr std::uint64_t kTimestampMax = (std::uint64_t{1} << 48) - 1;
// How far behind the local timestamp a signed frame may be (one minute in 10 us units).
inline constexpr std::uint64_t kTimestampWindow = 6'000'000;

// Now, from the system clock, in the timestamp's units (0 before 2015).
std::uint64_t signing_timestamp_now();

// off: nothing signed, a signed frame refused (it cannot be checked without signing on);
// sign: every frame sent signed, signed frames checked, unsigned ones still accepted;
// require: as sign, and every unsigned frame refused.
enum class SigningMode : std::uint8_t { kOff, kSign, kRequire };
Result<SigningMode> parse_signing_mode(std::string_view text);  // "off", "sign", "require"
std::string_view signing_mode_name(SigningMode mode);

// SHA-256 of the passphrase's bytes: how MAVProxy (`signing key PASSPHRASE`), QGroundControl and
// node-mavlink (MavLinkPacketSignature.key) make a key from the text typed in.
SigningKey signing_key_from_passphrase(std::string_view passphrase);
// The MAVLink key of a link key: signing_key_from_passphrase of the 64 lower-case hex digits the
// key file holds (link::key_file_text without its newline), so that a ground station given that
// text as its passphrase signs with the same key, and the link key itself is never used twice.
SigningKey signing_key_for(const link::Key& link_key);

struct Signature {
  std::uint8_t link_id = 0;
  std::uint64_t timestamp = 0;
  SignatureValue value{};
};
Signature read_signature(const Frame& frame);  // its 13 bytes; meaningful when is_signed()

// The bytes a signature covers before its link id and timestamp: the frame as received from
// the magic through the checksum.
std::vector<std::uint8_t> signed_bytes(const Frame& frame);

// sha256_48(key + frame + link id + timestamp(6, LE)); `frame` from the magic through the
// checksum, its incompat flag 0x01 already set.
SignatureValue compute_signature(const SigningKey& key, std::span<const std::uint8_t> frame,
                                 std::uint8_t link_id, std::uint64_t timestamp);

// An unsigned MAVLink 2 frame of a known message (encode_v2's output) signed: flag 0x01 set, the
// checksum recomputed over it with the message's CRC_EXTRA, the 13 bytes appended. Refused: a
// frame that is not exactly one whole unsigned MAVLink 2 frame, or a timestamp over 48 bits.
Result<std::vector<std::uint8_t>> sign_frame(std::span<const std::uint8_t> frame,
                                             const SigningKey& key, std::uint8_t link_id,
                                             std::uint64_t timestamp);

// What incoming() decided.
enum class Verdict : std::uint8_t {
  kSigned,           // signed, the signature verified, the timestamp new: take it
  kUnsigned,         // unsigned, accepted (mode off or sign)
  kRefusedUnsigned,  // unsigned while signing is required
  kRefusedSigned,    // signed while signing is off: it cannot be checked
  kBadSignature,     // the signature does not verify (another key, or altered)
  kReplayed,         // not after the last timestamp accepted from its stream
  kTooOld,           // more than a minute behind the local timestamp
};
bool accepted(Verdict v);
std::string_view describe(Verdict v);  // e.g. "bad signature (another key, or altered)"

struct SigningStats {
  std::uint64_t frames_signed = 0;      // frames sent signed
  std::uint64_t signed_accepted = 0;    // signed frames that verified
  std::uint64_t unsigned_accepted = 0;  // unsigned frames taken (mode off or sign)
  std::uint64_t refused_unsigned = 0;
  std::uint64_t refused_signed = 0;  // mode off
  std::uint64_t refused_bad_signature = 0;
  std::uint64_t refused_replayed = 0;  // kReplayed and kTooOld
};

class Signing {
 public:
  using Clock = std::function<std::uint64_t()>;  // now, in timestamp units
  Signing(SigningMode mode, const SigningKey& key, std::uint8_t link_id = 0,
          Clock clock = signing_timestamp_now);

  SigningMode mode() const { return mode_; }
  // Mode off: the frame as it is. Otherwise the frame signed with the next timestamp: the
  // larger of the clock and one more than the last timestamp used or accepted. A frame that
  // cannot be signed (not one unsigned MAVLink 2 frame of a known message) is a logic error.
  std::vector<std::uint8_t> outgoing(std::vector<std::uint8_t> frame);
  // Checks a frame the parser accepted, by the rules of the specification: the signature first
  // (nothing in it is believed before), then its stream's last timestamp, or for a stream not
  // seen yet the one-minute window. An accepted signed frame's timestamp becomes its stream's
  // last and, if larger, the local timestamp.
  Verdict incoming(const Frame& frame);
  // The timestamp the next signed frame would carry at least (the clock may move it on).
  std::uint64_t timestamp() const { return timestamp_; }
  const SigningStats& stats() const { return stats_; }
  std::size_t streams() const { return streams_.size(); }

 private:
  std::uint64_t local_now();  // max(clock, timestamp_)
  SigningMode mode_;
  SigningKey key_;
  std::uint8_t link_id_;
  Clock clock_;
  std::uint64_t timestamp_ = 0;
  std::map<std::uint32_t, std::uint64_t> streams_;  // sysid << 16 | compid << 8 | link id
  SigningStats stats_;
};

}  // namespace fms::mavlink
