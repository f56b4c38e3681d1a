#include "mavlink/signing.h"

#include <openssl/crypto.h>
#include <openssl/evp.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>

#include "link/key.h"

namespace fms::mavlink {

namespace {

// SHA-256 of the pieces one after another (libcrypto's EVP digest).
std::array<std::uint8_t, 32> sha256(std::initializer_list<std::span<const std::uint8_t>> parts) {
  std::array<std::uint8_t, 32> out{};
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  bool ok = ctx && EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr) == 1;
  for (const auto& p : parts) ok = ok && EVP_DigestUpdate(ctx, p.data(), p.size()) == 1;
  unsigned int n = 0;
  ok = ok && EVP_DigestFinal_ex(ctx, out.data(), &n) == 1 && n == out.size();
  EVP_MD_CTX_free(ctx);
  if (!ok) throw std::runtime_error("SHA-256 failed in libcrypto");
  return out;
}

std::uint32_t stream_of(const Frame& f, std::uint8_t link_id) {
  return std::uint32_t{f.sysid} << 16 | std::uint32_t{f.compid} << 8 | link_id;
}

}  // namespace

std::uint64_t signing_timestamp_now() {
  const auto since_unix = std::chrono::duration_cast<std::chrono::microseconds>(
                              std::chrono::system_clock::now().time_since_epoch())
                              .count();
  const std::int64_t since_epoch = since_unix - kSigningEpochUnixS * 1'000'000;
  if (since_epoch <= 0) return 0;
  return std::min<std::uint64_t>(static_cast<std::uint64_t>(since_epoch) / 10, kTimestampMax);
}

Result<SigningMode> parse_signing_mode(std::string_view text) {
  if (text == "off") return SigningMode::kOff;
  if (text == "sign") return SigningMode::kSign;
  if (text == "require") return SigningMode::kRequire;
  return fail("'" + std::string(text) + "': expected off, sign or require");
}

std::string_view signing_mode_name(SigningMode mode) {
  switch (mode) {
    case SigningMode::kOff:
      return "off";
    case SigningMode::kSign:
      return "sign";
    case SigningMode::kRequire:
      return "require";
  }
  return "?";
}

SigningKey signing_key_from_passphrase(std::string_view passphrase) {
  return sha256(
      {std::span(reinterpret_cast<const std::uint8_t*>(passphrase.data()), passphrase.size())});
}

SigningKey signing_key_for(const link::Key& link_key) {
  std::string text = link::key_file_text(link_key);
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  const SigningKey key = signing_key_from_passphrase(text);
  OPENSSL_cleanse(text.data(), text.size());
  return key;
}

Signature read_signature(const Frame& frame) {
  Signature s;
  s.link_id = frame.signature[0];
  for (std::size_t i = 0; i < 6; ++i)
    s.timestamp |= std::uint64_t{frame.signature[1 + i]} << (8 * i);
  std::copy_n(frame.signature.begin() + 7, kSignatureValueLength, s.value.begin());
  return s;
}

std::vector<std::uint8_t> signed_bytes(const Frame& f) {
  std::vector<std::uint8_t> out(kHeaderV2 + f.payload.size() + 2);
  out[0] = kMagicV2;
  out[1] = static_cast<std::uint8_t>(f.payload.size());
  out[2] = f.incompat_flags;
  out[3] = f.compat_flags;
  out[4] = f.seq;
  out[5] = f.sysid;
  out[6] = f.compid;
  for (std::size_t i = 0; i < 3; ++i) out[7 + i] = static_cast<std::uint8_t>(f.msgid >> (8 * i));
  std::copy(f.payload.begin(), f.payload.end(), out.begin() + kHeaderV2);
  out[kHeaderV2 + f.payload.size()] = static_cast<std::uint8_t>(f.checksum & 0xFF);
  out[kHeaderV2 + f.payload.size() + 1] = static_cast<std::uint8_t>(f.checksum >> 8);
  return out;
}

SignatureValue compute_signature(const SigningKey& key, std::span<const std::uint8_t> frame,
                                 std::uint8_t link_id, std::uint64_t timestamp) {
  std::array<std::uint8_t, 7> tail{link_id};
  for (std::size_t i = 0; i < 6; ++i) tail[1 + i] = static_cast<std::uint8_t>(timestamp >> (8 * i));
  const auto digest = sha256({key, frame, tail});
  SignatureValue v{};
  std::copy_n(digest.begin(), v.size(), v.begin());
  return v;
}

Result<std::vector<std::uint8_t>> sign_frame(std::span<const std::uint8_t> frame,
                                             const SigningKey& key, std::uint8_t link_id,
                                             std::uint64_t timestamp) {
  if (frame.size() < kHeaderV2 + 2 || frame[0] != kMagicV2)
    return fail("cannot sign: not a MAVLink 2 frame");
  if (frame.size() != kHeaderV2 + frame[1] + 2)
    return fail("cannot sign: " + std::to_string(frame.size()) + " bytes, not one frame of " +
                std::to_string(frame[1]) + " payload bytes");
  if (frame[2] != 0) return fail("cannot sign: the frame has incompat flags set already");
  if (timestamp > kTimestampMax) return fail("cannot sign: the timestamp is over 48 bits");
  const std::uint32_t msgid = frame[7] | (frame[8] << 8) | (std::uint32_t{frame[9]} << 16);
  const MessageInfo* info = find_message(msgid);
  if (!info) return fail("cannot sign: message " + std::to_string(msgid) + " is not known");
  std::vector<std::uint8_t> out(frame.begin(), frame.end());
  out[2] = kIncompatSigned;
  const std::size_t crc_at = kHeaderV2 + frame[1];
  Crc crc;
  crc.add(std::span<const std::uint8_t>(out).subspan(1, crc_at - 1));
  crc.add(info->crc_extra);
  out[crc_at] = static_cast<std::uint8_t>(crc.value() & 0xFF);
  out[crc_at + 1] = static_cast<std::uint8_t>(crc.value() >> 8);
  const SignatureValue value = compute_signature(key, out, link_id, timestamp);
  out.push_back(link_id);
  for (std::size_t i = 0; i < 6; ++i)
    out.push_back(static_cast<std::uint8_t>(timestamp >> (8 * i)));
  out.insert(out.end(), value.begin(), value.end());
  return out;
}

bool accepted(Verdict v) {
  return v == Verdict::kSigned || v == Verdict::kUnsigned;
}

std::string_view describe(Verdict v) {
  switch (v) {
    case Verdict::kSigned:
      return "signed, verified";
    case Verdict::kUnsigned:
      return "unsigned, accepted";
    case Verdict::kRefusedUnsigned:
      return "unsigned while signing is required";
    case Verdict::kRefusedSigned:
      return "signed while signing is off (it cannot be checked)";
    case Verdict::kBadSignature:
      return "bad signature (another key, or altered)";
    case Verdict::kReplayed:
      return "replayed: its timestamp is not after the last one from its stream";
    case Verdict::kTooOld:
      return "too old: its timestamp is more than a minute behind ours";
  }
  return "?";
}

Signing::Signing(SigningMode mode, const SigningKey& key, std::uint8_t link_id, Clock clock)
    : mode_(mode), key_(key), link_id_(link_id), clock_(std::move(clock)) {}

std::uint64_t Signing::local_now() {
  return std::max(clock_ ? std::min(clock_(), kTimestampMax) : 0, timestamp_);
}

std::vector<std::uint8_t> Signing::outgoing(std::vector<std::uint8_t> frame) {
  if (mode_ == SigningMode::kOff) return frame;
  // The next timestamp: at least one more than the last used or accepted (the rule for a
  // burst faster than the clock's 10 us), never past 48 bits.
  const std::uint64_t next = std::max(clock_ ? std::min(clock_(), kTimestampMax) : 0,
                                      std::min(timestamp_ + 1, kTimestampMax));
  auto out = sign_frame(frame, key_, link_id_, next);
  if (!out) throw std::logic_error("mavlink: " + out.error().text());
  timestamp_ = next;
  ++stats_.frames_signed;
  return std::move(*out);
}

Verdict Signing::incoming(const Frame& f) {
  Verdict v = Verdict::kUnsigned;
  if (!f.is_signed()) {
    v = mode_ == SigningMode::kRequire ? Verdict::kRefusedUnsigned : Verdict::kUnsigned;
  } else if (mode_ == SigningMode::kOff) {
    v = Verdict::kRefusedSigned;
  } else {
    const Signature s = read_signature(f);
    const SignatureValue want = compute_signature(key_, signed_bytes(f), s.link_id, s.timestamp);
    const auto stream = streams_.find(stream_of(f, s.link_id));
    if (CRYPTO_memcmp(want.data(), s.value.data(), want.size()) != 0)
      v = Verdict::kBadSignature;
    else if (stream != streams_.end() && s.timestamp <= stream->second)
      v = Verdict::kReplayed;
    else if (s.timestamp + kTimestampWindow < local_now())
      v = Verdict::kTooOld;
    else
      v = Verdict::kSigned;
    if (v == Verdict::kSigned) {
      streams_[stream_of(f, s.link_id)] = s.timestamp;
      timestamp_ = std::max(timestamp_, s.timestamp);
    }
  }
  switch (v) {
    case Verdict::kSigned:
      ++stats_.signed_accepted;
      break;
    case Verdict::kUnsigned:
      ++stats_.unsigned_accepted;
      break;
    case Verdict::kRefusedUnsigned:
      ++stats_.refused_unsigned;
      break;
    case Verdict::kRefusedSigned:
      ++stats_.refused_signed;
      break;
    case Verdict::kBadSignature:
      ++stats_.refused_bad_signature;
      break;
    case Verdict::kReplayed:
    case Verdict::kTooOld:
      ++stats_.refused_replayed;
      break;
  }
  return v;
}

}  // namespace fms::mavlink
