// libFuzzer target: the MAVLink frame parser (runtime/mavlink/frame.h) and message signing
// (runtime/mavlink/signing.h), as the endpoint takes frames from a ground station. Byte 0 picks
// the mode; the rest is the input.
//   even: a raw byte stream fed to a Parser in pieces whose sizes come from the input; every
//         frame it returns goes through Signing in each mode (off, sign, require), as the
//         endpoint checks them before the door sees them.
//   odd:  the fields of a frame (message, ids, payload, link id, timestamp) encoded and signed
//         with the key, so the fuzzer reaches the checks behind the signature: the signed frame,
//         between garbage from the input, must parse back to its fields and verify once; its
//         replay, an earlier timestamp and any altered signature byte must be refused.
// Oracles: nothing crashes; the parser never holds more than one frame plus one piece; its
// frame count is the frames it returned; every returned frame rebuilt from its fields parses
// back to the same frame; a frame no key signed is never taken as signed; every verdict is
// counted once.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <vector>

#include "mavlink/frame.h"
#include "mavlink/messages.h"
#include "mavlink/signing.h"

namespace {

using namespace fms::mavlink;
using Bytes = std::vector<std::uint8_t>;

constexpr std::size_t kMaxFrame = kHeaderV2 + 255 + 2 + kSignatureLength;
constexpr std::uint64_t kNow = 1'000'000'000'000;  // the fuzz endpoint's clock

SigningKey fuzz_key() {
  SigningKey k{};
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = static_cast<std::uint8_t>(i);
  return k;
}

Signing::Clock fixed_clock() {
  return [] { return kNow; };
}

// The frame's bytes rebuilt from its fields (MAVLink 1 or 2, with its signature).
Bytes rebuild(const Frame& f) {
  if (f.version == 2) {
    Bytes b = signed_bytes(f);
    if (f.is_signed()) b.insert(b.end(), f.signature.begin(), f.signature.end());
    return b;
  }
  Bytes b = {kMagicV1, static_cast<std::uint8_t>(f.payload.size()), f.seq, f.sysid,
             f.compid, static_cast<std::uint8_t>(f.msgid)};
  b.insert(b.end(), f.payload.begin(), f.payload.end());
  b.push_back(static_cast<std::uint8_t>(f.checksum & 0xFF));
  b.push_back(static_cast<std::uint8_t>(f.checksum >> 8));
  return b;
}

bool same(const Frame& a, const Frame& b) {
  return a.version == b.version && a.incompat_flags == b.incompat_flags &&
         a.compat_flags == b.compat_flags && a.seq == b.seq && a.sysid == b.sysid &&
         a.compid == b.compid && a.msgid == b.msgid && a.payload == b.payload &&
         a.checksum == b.checksum && (!a.is_signed() || a.signature == b.signature);
}

std::uint64_t counted(const SigningStats& s) {
  return s.signed_accepted + s.unsigned_accepted + s.refused_unsigned + s.refused_signed +
         s.refused_bad_signature + s.refused_replayed;
}

void stream(std::span<const std::uint8_t> in) {
  Parser parser;
  Signing off(SigningMode::kOff, fuzz_key(), 0, fixed_clock());
  Signing sign(SigningMode::kSign, fuzz_key(), 0, fixed_clock());
  Signing require(SigningMode::kRequire, fuzz_key(), 0, fixed_clock());
  std::uint64_t frames = 0;
  std::size_t at = 0, step = 0;
  while (at < in.size()) {
    const std::size_t piece =
        std::min<std::size_t>(in.size() - at, 1 + (in[step++ % in.size()] % 61));
    const std::vector<Frame> got = parser.feed(in.subspan(at, piece));
    at += piece;
    if (parser.buffered() > kMaxFrame + piece) std::abort();
    for (const Frame& f : got) {
      ++frames;
      const MessageInfo* info = find_message(f.msgid);
      if (!info || f.payload.size() > info->max_length) std::abort();
      if (f.incompat_flags & ~kIncompatSigned) std::abort();
      Parser again;
      const std::vector<Frame> back = again.feed(rebuild(f));
      if (back.size() != 1 || !same(back[0], f)) std::abort();
      const Verdict v_off = off.incoming(f), v_sign = sign.incoming(f),
                    v_require = require.incoming(f);
      if (f.is_signed() != (v_off == Verdict::kRefusedSigned)) std::abort();
      if (!f.is_signed() &&
          (v_sign != Verdict::kUnsigned || v_require != Verdict::kRefusedUnsigned))
        std::abort();
      // A signed frame from the input verifies only if it carries the key's own signature.
      if (f.is_signed() && (v_sign == Verdict::kSigned || v_require == Verdict::kSigned)) {
        const Signature s = read_signature(f);
        if (compute_signature(fuzz_key(), signed_bytes(f), s.link_id, s.timestamp) != s.value)
          std::abort();
      }
    }
  }
  if (parser.stats().frames != frames) std::abort();
  if (counted(off.stats()) != frames || counted(sign.stats()) != frames ||
      counted(require.stats()) != frames)
    std::abort();
}

void signed_fields(std::span<const std::uint8_t> in) {
  if (in.size() < 14) return;
  const std::vector<MessageInfo>& table = message_table();
  const MessageInfo& info = table[in[0] % table.size()];
  const std::uint8_t seq = in[1], sysid = in[2], compid = in[3], link_id = in[4];
  std::uint64_t timestamp = 0;
  for (std::size_t i = 0; i < 6; ++i) timestamp |= std::uint64_t{in[5 + i]} << (8 * i);
  const std::size_t garbage = in[11] % 8, tamper = in[12];
  const std::span<const std::uint8_t> rest = in.subspan(13);
  const std::span<const std::uint8_t> payload = rest.first(std::min(rest.size(), info.max_length));
  const Bytes plain = encode_v2(info, payload, seq, sysid, compid);
  auto signed_frame = sign_frame(plain, fuzz_key(), link_id, timestamp);
  if (!signed_frame) std::abort();  // every encoded frame of a known message can be signed
  const Bytes& sf = *signed_frame;
  if (sf.size() != plain.size() + kSignatureLength || sf[2] != kIncompatSigned) std::abort();

  // Between garbage (the input's own bytes, which may hold magics), it parses back.
  Bytes wire(rest.begin(),
             rest.begin() + static_cast<std::ptrdiff_t>(std::min(garbage, rest.size())));
  const std::size_t lead = wire.size();
  wire.insert(wire.end(), sf.begin(), sf.end());
  Parser parser;
  std::vector<Frame> got = parser.feed(wire);
  const Frame* mine = nullptr;
  for (const Frame& f : got)
    if (f.is_signed() && rebuild(f) == sf) mine = &f;
  // Garbage before the frame may begin a longer frame that swallows it; alone, it always parses.
  if (!mine) {
    if (lead == 0) std::abort();
    Parser alone;
    got = alone.feed(sf);
    if (got.size() != 1 || rebuild(got[0]) != sf) std::abort();
    mine = &got[0];
  }
  const Frame f = *mine;
  if (f.sysid != sysid || f.compid != compid || f.seq != seq || f.msgid != info.id) std::abort();
  const Signature s = read_signature(f);
  if (s.link_id != link_id || s.timestamp != timestamp) std::abort();

  // Verified once, by a receiver whose clock is the frame's own time; then replays are refused.
  const std::uint64_t clock_now = std::min(timestamp, kTimestampMax);
  Signing require(SigningMode::kRequire, fuzz_key(), 0, [clock_now] { return clock_now; });
  if (require.incoming(f) != Verdict::kSigned) std::abort();
  if (require.incoming(f) != Verdict::kReplayed) std::abort();
  if (timestamp > 0) {
    auto earlier = sign_frame(plain, fuzz_key(), link_id, timestamp - 1);
    Parser p;
    const std::vector<Frame> e = p.feed(*earlier);
    if (e.size() != 1 || require.incoming(e[0]) != Verdict::kReplayed) std::abort();
  }
  // Any altered byte of the 13 is a bad signature (the checksum does not cover them).
  Frame altered = f;
  altered.signature[tamper % kSignatureLength] ^= static_cast<std::uint8_t>(1 + (tamper >> 4));
  Signing fresh(SigningMode::kSign, fuzz_key(), 0, [clock_now] { return clock_now; });
  if (fresh.incoming(altered) != Verdict::kBadSignature) std::abort();
  // Another key never verifies it.
  SigningKey other = fuzz_key();
  other[tamper % other.size()] ^= 0x01;
  Signing foreign(SigningMode::kRequire, other, 0, [clock_now] { return clock_now; });
  if (foreign.incoming(f) != Verdict::kBadSignature) std::abort();
  // What an endpoint signs, a peer with the key accepts.
  Signing sender(SigningMode::kSign, fuzz_key(), link_id, [clock_now] { return clock_now; });
  Parser p;
  const std::vector<Frame> out = p.feed(sender.outgoing(plain));
  if (out.size() != 1 ||
      Signing(SigningMode::kRequire, fuzz_key(), 0, fixed_clock()).incoming(out[0]) ==
          Verdict::kBadSignature)
    std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0 || size > 4096) return 0;
  const std::span<const std::uint8_t> in(data + 1, size - 1);
  if (data[0] % 2 == 0)
    stream(in);
  else
    signed_fields(in);
  return 0;
}
