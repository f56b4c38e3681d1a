// Runs a libFuzzer target's LLVMFuzzerTestOneInput on a fixed corpus in every test run, so
// the harness and its oracles build and hold with the regular compiler too (the fuzzers
// themselves need clang, -DFMS_FUZZ=ON). A broken oracle aborts, which fails the test.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "../seed_missions.h"
#include "compiler/compiler.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

void run(const std::string& bytes) {
  LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
}

}  // namespace

// Every seed whole and cut at every 7th byte: the compile target's seeds as text, the load
// target's as the bytecode the compiler makes of them (rejected seeds give no bytecode).
TEST(FuzzReplay, SeedsAndTheirPrefixesKeepTheTargetsOracles) {
  const auto seeds = seed_missions();
  ASSERT_GE(seeds.size(), 5u);
  std::size_t inputs = 0;
  for (const std::string& source : seeds) {
    std::string input = source;
#ifdef FMS_REPLAY_BYTECODE
    const auto compiled = fms::compiler::compile(source, {});
    if (!compiled.ok) continue;
    const auto bytes = fms::bytecode::encode(compiled.program);
    input.assign(bytes.begin(), bytes.end());
#endif
    for (std::size_t cut = 0; cut < input.size(); cut += 7, ++inputs) run(input.substr(0, cut));
    run(input);
    ++inputs;
  }
  EXPECT_GT(inputs, 100u);
}
