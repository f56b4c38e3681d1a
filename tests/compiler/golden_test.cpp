// Golden disassembly of every mission in missions/: the disassembler is the test oracle for
// the compiler. Regenerate with FMS_UPDATE_GOLDEN=1 after an intended change, and review.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "bytecode/disasm.h"
#include "compiler/compiler.h"

namespace fs = std::filesystem;

namespace {

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<fs::path> missions() {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(fs::path(FMS_SOURCE_DIR) / "missions")) {
    if (e.path().extension() == ".vcl") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

class GoldenTest : public ::testing::TestWithParam<fs::path> {};

TEST_P(GoldenTest, DisassemblyMatchesGolden) {
  fms::compiler::CompileOptions options;
  options.file_name = "missions/" + GetParam().filename().string();
  const auto result = fms::compiler::compile(read(GetParam()), options);
  ASSERT_TRUE(result.ok) << "missions must compile cleanly";
  for (const auto& d : result.diagnostics)
    ADD_FAILURE() << "missions compile without warnings: " << d.message;

  // Through the encoder and the loader, so the golden file covers the round trip.
  const auto loaded = fms::bytecode::load(fms::bytecode::encode(result.program), options.file_name);
  ASSERT_TRUE(loaded) << loaded.error().text();
  const std::string text =
      fms::bytecode::disassemble(*loaded) + fms::bytecode::program_json(*loaded).dump(1) + "\n";

  const fs::path golden =
      fs::path(FMS_SOURCE_DIR) / "tests/compiler/golden" / (GetParam().stem().string() + ".disasm");
  const bool exists = fs::exists(golden);
  const bool same = exists && text == read(golden);
  // Updating never passes silently: a rewritten file fails this run, so that a leaked
  // FMS_UPDATE_GOLDEN cannot turn a changed disassembly into a pass.
  if (!same && std::getenv("FMS_UPDATE_GOLDEN")) {
    std::ofstream(golden, std::ios::binary) << text;
    FAIL() << "golden file rewritten: " << golden << "; review it, then run without "
           << "FMS_UPDATE_GOLDEN";
  }
  ASSERT_TRUE(exists) << "missing golden file " << golden << " (run with FMS_UPDATE_GOLDEN=1)";
  EXPECT_EQ(text, read(golden));
}

INSTANTIATE_TEST_SUITE_P(Missions, GoldenTest, ::testing::ValuesIn(missions()),
                         [](const auto& param_info) { return param_info.param.stem().string(); });

// Each golden file belongs to a mission: a mission renamed or removed leaves no stale file
// that nothing compares.
TEST(Missions, EveryGoldenFileHasItsMission) {
  std::set<std::string> stems;
  for (const fs::path& m : missions()) stems.insert(m.stem().string());
  std::size_t goldens = 0;
  for (const auto& e : fs::directory_iterator(fs::path(FMS_SOURCE_DIR) / "tests/compiler/golden")) {
    ++goldens;
    EXPECT_TRUE(stems.count(e.path().stem().string()))
        << e.path() << " has no mission in missions/";
  }
  EXPECT_EQ(goldens, missions().size());
}

TEST(Missions, AtLeastFiveAndTogetherUseEveryCommand) {
  std::set<std::string> commands;
  for (const fs::path& m : missions()) {
    const auto r = fms::compiler::compile(read(m), {});
    for (const auto& ins : r.program.code) commands.insert(fms::bytecode::info(ins.op).name);
  }
  EXPECT_GE(missions().size(), 5u);
  for (const char* c : {"TakeoffTo", "Hover", "FlyTo", "MoveTo", "BankToTurn", "Land", "Repeat"}) {
    EXPECT_TRUE(commands.count(c)) << c << " is flown by no mission in missions/";
  }
}

}  // namespace
