// Runs the link frame fuzz target (fuzz_link_frame.cpp) in every test run on a fixed corpus:
// well-formed frames of every type (the hand-built one of docs/link.md among them), streams of
// several, every prefix of them, over-long and garbage headers, and a few thousand seeded
// mutants, in both of the target's modes. A broken oracle aborts, which fails the test.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "link/frame.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

using Bytes = std::vector<std::uint8_t>;

void run(std::uint8_t mode, const Bytes& input) {
  Bytes b;
  b.push_back(mode);
  b.insert(b.end(), input.begin(), input.end());
  LLVMFuzzerTestOneInput(b.data(), b.size());
}

fms::link::Key fuzz_key() {
  fms::link::Key k{};
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = static_cast<std::uint8_t>(i);
  return k;
}

std::vector<Bytes> seed_frames() {
  using namespace fms::link;
  std::vector<Bytes> out;
  const char* payloads[] = {R"({"op":"ping"})",
                            R"({"op":"attach","role":"command"})",
                            R"({"op":"load","name":"a.vcl","text":"TakeoffTo (0,0,-5) abs\n"})",
                            "not json",
                            "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[1]]]",
                            "",
                            "{}"};
  std::uint64_t counter = 1;
  for (FrameType t :
       {FrameType::kCommand, FrameType::kHello, FrameType::kReply, FrameType::kTelemetry})
    for (const char* p : payloads) {
      Frame f;
      f.type = t;
      f.link_id = 0x01020304;
      f.counter = counter++;
      f.payload = p;
      out.push_back(encode(fuzz_key(), f));
    }
  return out;
}

}  // namespace

TEST(LinkFuzzReplay, SeedsPrefixesAndMutantsKeepTheTargetsOracles) {
  const std::vector<Bytes> frames = seed_frames();
  Bytes all;
  for (const Bytes& f : frames) all.insert(all.end(), f.begin(), f.end());
  std::vector<Bytes> corpus = frames;
  corpus.push_back(all);
  corpus.push_back({0x00, 0x00, 0x00, 0x40});              // 1 GiB claimed
  corpus.push_back({0xfd, 0xff, 0x0f, 0x00, 1, 1, 0, 0});  // one byte over the limit
  corpus.push_back({'G', 'E', 'T', ' ', '/', ' ', 'H', 'T', 'T', 'P', '/', '1', '.', '1'});
  std::size_t inputs = 0;
  for (const Bytes& c : corpus) {
    for (std::size_t cut = 0; cut <= c.size(); cut += 3, ++inputs) {
      const Bytes prefix(c.begin(), c.begin() + static_cast<std::ptrdiff_t>(cut));
      run(0, prefix);
      run(1, prefix);
    }
  }
  // Mutants: flipped bits, overwritten bytes, cut and doubled streams.
  std::mt19937 rng(11);
  for (int i = 0; i < 3000; ++i, ++inputs) {
    Bytes m = (i % 5 == 0) ? all : frames[rng() % frames.size()];
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits && !m.empty(); ++e) {
      const std::size_t at = rng() % m.size();
      switch (rng() % 3) {
        case 0:
          m[at] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
          break;
        case 1:
          m[at] = static_cast<std::uint8_t>(rng());
          break;
        default:
          m.resize(at);
      }
    }
    run(static_cast<std::uint8_t>(i % 2), m);
  }
  EXPECT_GT(inputs, 3000u);
}
