// A few thousand mutated missions and bytecode files: each must be cleanly accepted or
// rejected (no crash, no exception, a rejection always explained). The libFuzzer targets in
// fuzz/ explore further; this keeps a deterministic sample in every test run.
#include <gtest/gtest.h>

#include <random>

#include "../seed_missions.h"
#include "compiler/compiler.h"

namespace {

const char* const kTokens[] = {
    "FlyTo",      "(",    ")",     ",",        "abs", "rel",  "vel",   "mps",    "{",        "}",
    "repeat",     "\n",   ";",     "-",        "*",   "/",    "1e308", "0",      "heading=", "deg",
    "BankToTurn", "Land", "const", "waypoint", "#",   "\xc3", "\x00",  "9999999"};

std::string mutate(std::string s, std::mt19937& rng) {
  std::uniform_int_distribution<int> kind(0, 4);
  const int edits = 1 + static_cast<int>(rng() % 4);
  for (int e = 0; e < edits && !s.empty(); ++e) {
    const std::size_t at = rng() % s.size();
    switch (kind(rng)) {
      case 0:
        s.erase(at, 1 + rng() % 8);
        break;
      case 1:
        s.insert(at, kTokens[rng() % std::size(kTokens)]);
        break;
      case 2:
        s[at] = static_cast<char>(rng() & 0xFF);
        break;
      case 3:
        s.insert(at, s.substr(rng() % s.size(), rng() % 40));
        break;
      default:
        s.resize(at);
        break;
    }
  }
  return s;
}

TEST(Mutation, CompilerAcceptsOrRejectsCleanly) {
  std::mt19937 rng(20021213);
  const auto base = seed_missions();
  ASSERT_FALSE(base.empty());
  int rejected = 0;
  for (int i = 0; i < 3000; ++i) {
    const std::string src = mutate(base[static_cast<std::size_t>(i) % base.size()], rng);
    fms::compiler::CompileOptions o;
    o.file_name = "mutant.vcl";
    o.threads = 1;
    fms::compiler::CompileResult r;
    ASSERT_NO_THROW(r = fms::compiler::compile(src, o)) << src;
    if (!r.ok) {
      ++rejected;
      ASSERT_GT(r.error_count(), 0u);
      for (const auto& d : r.diagnostics) {
        ASSERT_FALSE(d.message.empty());
        ASSERT_GE(d.line, 1u);
        ASSERT_GE(d.col, 1u);
        ASSERT_NO_THROW((void)fms::compiler::format_diagnostic(d, src));
      }
    } else {
      ASSERT_TRUE(fms::bytecode::verify(r.program));
    }
  }
  EXPECT_GT(rejected, 1000);  // the mutator really produces bad missions
}

TEST(Mutation, LoaderAcceptsOrRejectsCleanly) {
  std::mt19937 rng(1234);
  std::vector<std::vector<std::uint8_t>> base;
  for (const auto& src : seed_missions()) {
    const auto r = fms::compiler::compile(src, {});
    if (r.ok) base.push_back(fms::bytecode::encode(r.program));
  }
  ASSERT_FALSE(base.empty());
  int rejected = 0;
  for (int i = 0; i < 3000; ++i) {
    std::vector<std::uint8_t> bytes = base[static_cast<std::size_t>(i) % base.size()];
    const int edits = 1 + static_cast<int>(rng() % 3);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = rng() % bytes.size();
      switch (rng() % 3) {
        case 0:
          bytes[at] = static_cast<std::uint8_t>(rng());
          break;
        case 1:
          bytes.resize(at);
          break;
        default:
          bytes.insert(bytes.begin() + static_cast<long>(at), static_cast<std::uint8_t>(rng()));
          break;
      }
      if (bytes.empty()) break;
    }
    // Half the mutants get a repaired checksum, so the verifier behind it is exercised too.
    if (i % 2 == 0 && bytes.size() > fms::bytecode::kHeaderSize) {
      const std::span<const std::uint8_t> body(bytes.data() + fms::bytecode::kHeaderSize,
                                               bytes.size() - fms::bytecode::kHeaderSize);
      const std::uint32_t crc = fms::bytecode::crc32(body);
      for (int k = 0; k < 4; ++k)
        bytes[28 + static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(crc >> (8 * k));
    }
    fms::Result<fms::bytecode::Program> r;
    ASSERT_NO_THROW(r = fms::bytecode::load(bytes, "mutant.vclb"));
    if (!r) {
      ++rejected;
      ASSERT_EQ(r.error().text().rfind("mutant.vclb: bad bytecode (", 0), 0u) << r.error().text();
    } else {
      ASSERT_TRUE(fms::bytecode::verify(*r));
    }
  }
  EXPECT_GT(rejected, 1000);
}

}  // namespace
