// Runs the MAVLink frame fuzz target (fuzz_mavlink_frame.cpp) in every test run on its seed
// corpus, tests/fuzz/mavlink_corpus/ (the one libFuzzer starts from too): the frames written by
// hand in docs/mavlink.md ("Frames": the HEARTBEAT, the COMMAND_LONG NAV_LAND, the HEARTBEAT as
// MAVLink 1), the signed HEARTBEAT of tests/mavlink/signing_test.cpp, a stream of them behind
// garbage, and inputs of the signing mode. Every seed, every prefix of it, both modes, and a few
// thousand seeded mutants; a broken oracle aborts, which fails the test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

using Bytes = std::vector<std::uint8_t>;

std::vector<Bytes> corpus() {
  std::vector<Bytes> out;
  const std::filesystem::path dir =
      std::filesystem::path(FMS_SOURCE_DIR) / "tests/fuzz/mavlink_corpus";
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    std::ifstream in(entry.path(), std::ios::binary);
    out.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  return out;
}

void run(const Bytes& b) {
  LLVMFuzzerTestOneInput(b.data(), b.size());
}

}  // namespace

TEST(MavlinkFuzzReplay, TheSeedCorpusHoldsTheDocumentedFrames) {
  const std::vector<Bytes> seeds = corpus();
  ASSERT_GE(seeds.size(), 7u);
  // docs/mavlink.md's HEARTBEAT, behind the stream mode's byte.
  const Bytes heartbeat = {0x00, 0xfd, 0x09, 0x00, 0x00, 0x00, 0x01, 0x01, 0x00, 0x00, 0x00,
                           0x04, 0x00, 0x00, 0x00, 0x04, 0x00, 0x11, 0x03, 0x03, 0xff, 0x31};
  EXPECT_NE(std::find(seeds.begin(), seeds.end(), heartbeat), seeds.end());
}

TEST(MavlinkFuzzReplay, SeedsPrefixesAndMutantsKeepTheTargetsOracles) {
  const std::vector<Bytes> seeds = corpus();
  std::size_t inputs = 0;
  for (const Bytes& seed : seeds) {
    for (std::size_t cut = 1; cut <= seed.size(); ++cut, inputs += 2) {
      Bytes prefix(seed.begin(), seed.begin() + static_cast<std::ptrdiff_t>(cut));
      run(prefix);
      prefix[0] ^= 0x01;  // the other mode on the same bytes
      run(prefix);
    }
  }
  // Mutants: flipped bits, overwritten bytes, cut, and seeds run together.
  std::mt19937 rng(29);
  for (int i = 0; i < 4000; ++i, ++inputs) {
    Bytes m = seeds[rng() % seeds.size()];
    if (i % 7 == 0) {
      const Bytes& more = seeds[rng() % seeds.size()];
      m.insert(m.end(), more.begin() + 1, more.end());
    }
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits && m.size() > 1; ++e) {
      const std::size_t at = 1 + rng() % (m.size() - 1);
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
    run(m);
  }
  EXPECT_GT(inputs, 4000u);
}
