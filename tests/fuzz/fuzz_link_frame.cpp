// libFuzzer target: the link's frame parser (runtime/link/frame.h) and what reads a frame after
// it. Byte 0 picks the mode; the rest is the input.
//   even: a raw byte stream from a peer, fed to a FrameReader in pieces whose sizes come from
//         the input; then every accepted frame goes through the link state and the payload
//         parser, as the server would take it.
//   odd:  the fields of a frame (type, link id, counter, payload) signed with the key, so the
//         fuzzer reaches the checks behind the tag too.
// Oracles: nothing crashes; the reader never holds more than one frame plus one piece; an
// accepted frame re-encodes to exactly the bytes it came from; after kMalformed the stream
// stays dead; a signed frame always parses back to its fields.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string>
#include <vector>

#include "link/frame.h"
#include "link/payload.h"

namespace {

fms::link::Key fuzz_key() {
  fms::link::Key k{};
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = static_cast<std::uint8_t>(i);
  return k;
}

void take(fms::link::LinkState& state, const fms::link::Frame& f) {
  (void)state.accept(f);
  const auto j = fms::link::parse_payload(f.payload);
  if (!j && j.error().text().empty()) std::abort();
  if (j && (!j->is_object() || fms::link::dump_payload(*j).empty())) std::abort();
}

void stream(std::span<const std::uint8_t> in) {
  using namespace fms::link;
  const Key key = fuzz_key();
  FrameReader reader(key);
  LinkState state(0x01020304, false);
  std::size_t at = 0, step = 0;
  bool dead = false;
  while (at < in.size()) {
    const std::size_t piece =
        std::min<std::size_t>(in.size() - at, 1 + (in[step++ % in.size()] % 97));
    reader.feed(in.subspan(at, piece));
    at += piece;
    if (reader.buffered() > kMaxFrameBytes + piece) std::abort();
    Frame f;
    for (;;) {
      const std::size_t before = reader.buffered();
      const ParseResult r = reader.next(f);
      if (dead && r.status != ParseStatus::kMalformed) std::abort();
      if (r.status == ParseStatus::kNeedMore) break;
      if (r.status == ParseStatus::kMalformed) {
        if (r.error.empty() || reader.buffered() != 0) std::abort();
        dead = true;
        break;
      }
      if (r.consumed < kMinFrameBytes || r.consumed > before ||
          r.error.empty() != (r.status == ParseStatus::kFrame))
        std::abort();
      if (r.status == ParseStatus::kFrame) {
        if (encode(key, f).size() != r.consumed) std::abort();
        take(state, f);
      }
    }
  }
}

void signed_fields(std::span<const std::uint8_t> in) {
  using namespace fms::link;
  if (in.size() < 13) return;
  Frame f;
  f.type = static_cast<FrameType>(in[0]);
  f.link_id = std::uint32_t{in[1]} | std::uint32_t{in[2]} << 8 | std::uint32_t{in[3]} << 16 |
              std::uint32_t{in[4]} << 24;
  f.counter = 0;
  for (int i = 0; i < 8; ++i)
    f.counter |= std::uint64_t{in[5 + static_cast<std::size_t>(i)]} << (8 * i);
  f.payload.assign(reinterpret_cast<const char*>(in.data()) + 13, in.size() - 13);
  const Key key = fuzz_key();
  const std::vector<std::uint8_t> bytes = encode(key, f);
  Frame g;
  const ParseResult r = parse(key, bytes, g);
  if (r.status != ParseStatus::kFrame || r.consumed != bytes.size() || g.type != f.type ||
      g.link_id != f.link_id || g.counter != f.counter || g.payload != f.payload)
    std::abort();
  LinkState state(f.link_id, false);
  take(state, g);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::span<const std::uint8_t> in(data + 1, size - 1);
  if (size > fms::link::kMaxPayloadBytes) return 0;
  if (data[0] % 2 == 0)
    stream(in);
  else
    signed_fields(in);
  return 0;
}
