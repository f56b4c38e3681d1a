// Runs the exchange fuzz target (fuzz_exchange.cpp) in every test run on its seeds: the
// hand-written .plan / .waypoints files and every mission in missions/ exported to both
// formats, each whole and cut at every 7th byte. A broken oracle aborts, failing the test.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../seed_missions.h"
#include "compiler/compiler.h"
#include "compiler/exchange/exchange.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

TEST(FuzzReplay, ExchangeSeedsAndTheirPrefixesKeepTheTargetsOracles) {
  std::vector<std::string> seeds;
  const auto files = std::filesystem::path(FMS_SOURCE_DIR) / "tests/compiler/exchange/files";
  for (const auto& e : std::filesystem::directory_iterator(files)) {
    std::ifstream in(e.path(), std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    seeds.push_back(s.str());
  }
  for (const std::string& source : seed_missions()) {
    const auto c = fms::compiler::compile(source, {});
    if (!c.ok) continue;
    for (const auto f : {fms::exchange::Format::kPlan, fms::exchange::Format::kWpl}) {
      const auto out = fms::exchange::export_mission(c.program, f, {});
      if (out) seeds.push_back(out->text);
    }
  }
  std::sort(seeds.begin(), seeds.end());
  ASSERT_GE(seeds.size(), 15u);
  std::size_t inputs = 0;
  for (const std::string& s : seeds) {
    for (std::size_t cut = 0; cut < s.size(); cut += 7, ++inputs)
      LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(s.data()), cut);
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
    ++inputs;
  }
  EXPECT_GT(inputs, 1000u);
}
