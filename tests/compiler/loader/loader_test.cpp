// The one loader of every door (compiler/loader/loader.h): source, bytecode through the gate,
// QGroundControl imports, and the refusals.
#include <cstdlib>
#include <fstream>

#include <gtest/gtest.h>

#include "bytecode/bytecode.h"
#include "compiler/loader/loader.h"
#include "support/mission_files.h"

namespace fms::loader {
namespace {

std::string write_file(const std::string& name, const std::string& bytes) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

TEST(LoadMission, CompilesSourceAndReportsDiagnostics) {
  const LoadedMission ok =
      load_mission_file(write_file("ok.vcl", "TakeoffTo (0, 0, -5) abs\nLand\n"), {});
  EXPECT_TRUE(ok.ok);
  EXPECT_TRUE(has_flight(ok.program));
  const LoadedMission bad = load_mission_file(write_file("bad.vcl", "FlyTo (0, 0) abs\n"), {});
  EXPECT_FALSE(bad.ok);
  ASSERT_FALSE(bad.diagnostics.empty());
  EXPECT_EQ(bad.diagnostics[0].line, 1u);
  const LoadedMission missing = load_mission_file(::testing::TempDir() + "no-such.vcl", {});
  EXPECT_FALSE(missing.ok);
  EXPECT_TRUE(missing.io_error);
}

// `vclc DIR` printed "internal error: basic_filebuf::underflow" and `fms fly DIR` "basic_filebuf::
// underflow error reading the file": the reason is the operating system's, in the loader's error.
TEST(LoadMission, AFileThatCannotBeReadSaysWhy) {
  const std::string missing = ::testing::TempDir() + "no-such.vcl";
  const LoadedMission m = load_mission_file(missing, {});
  EXPECT_TRUE(m.io_error);
  EXPECT_EQ(m.error, "cannot read " + missing + ": No such file or directory");
  const std::string dir = FMS_SOURCE_DIR "/missions";
  const LoadedMission d = load_mission_file(dir, {});
  EXPECT_FALSE(d.ok);
  EXPECT_TRUE(d.io_error);
  EXPECT_EQ(d.error, "cannot read " + dir + ": Is a directory");
}

TEST(LoadMission, DefaultStartIsBelowTheFirstAbsTakeoff) {
  const LoadedMission m =
      load_mission_file(write_file("start.vcl", "TakeoffTo (12, -3, -5) abs\nLand\n"), {});
  ASSERT_TRUE(m.ok);
  EXPECT_EQ(default_start(m.program), Eigen::Vector2d(12, -3));
}

TEST(LoadMission, AVclbIsAlwaysBytecodeAndPassesTheGate) {
  // Empty or with a damaged magic: rejected as bytecode, never compiled as VCL source.
  EXPECT_FALSE(load_mission_file(write_file("empty.vclb", ""), {}).ok);
  const LoadedMission damaged =
      load_mission_file(write_file("damaged.vclb", "TakeoffTo (0, 0, -5) abs\nLand\n"), {});
  EXPECT_FALSE(damaged.ok);
  EXPECT_NE(damaged.error.find("bad bytecode"), std::string::npos) << damaged.error;

  // Valid for the verifier, outside the envelope: 120 m/s against a 10 m/s profile.
  LoadedMission m = load_mission_file(
      write_file("fast.vcl", "TakeoffTo (0, 0, -5) abs\nFlyTo (20, 0, -5) abs vel 5 mps\nLand\n"),
      {});
  ASSERT_TRUE(m.ok);
  for (auto& ins : m.program.code) {
    if (ins.op == bytecode::Opcode::kFlyTo) ins.vel = 120;
  }
  const std::vector<std::uint8_t> bytes = bytecode::encode(m.program);
  const LoadedMission fast =
      load_mission_file(write_file("fast.vclb", std::string(bytes.begin(), bytes.end())), {});
  EXPECT_FALSE(fast.ok);
  ASSERT_FALSE(fast.diagnostics.empty());
  EXPECT_NE(compiler::format_diagnostic(fast.diagnostics[0]).find("instruction 1 (line 2, FlyTo)"),
            std::string::npos)
      << compiler::format_diagnostic(fast.diagnostics[0]);
}

TEST(LoadMission, AMissionWithNoFlightCommandIsRefused) {
  const LoadedMission m = load_mission_file(write_file("none.vcl", "# nothing to fly\n"), {});
  EXPECT_FALSE(m.ok);
  EXPECT_NE(m.error.find("no flight command"), std::string::npos) << m.error;
}

TEST(LoadMission, AQgcPlanIsImportedAndChecked) {
  const std::string plan = std::string(FMS_BINARY_DIR) + "/host_test_demo.plan";
  const std::string cmd = std::string(FMS_BINARY_DIR) + "/compiler/vclc " + FMS_SOURCE_DIR +
                          "/missions/demo.vcl --emit plan -o " + plan;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const LoadedMission m = load_mission_file(plan, {});
  ASSERT_TRUE(m.ok) << m.error;
  EXPECT_TRUE(has_flight(m.program));
  const LoadedMission broken =
      load_mission_file(write_file("broken.plan", "{\"fileType\": \"Plan\""), {});
  EXPECT_FALSE(broken.ok);
  EXPECT_FALSE(broken.import_diagnostics.empty());
}

// The table every door is tested with (tests/support/mission_files.h), fed to the function: what
// it loads and what it refuses, and why, named after the file.
TEST(LoadMission, TheTableOfFiles) {
  for (const testing::MissionFile& f : testing::mission_files()) {
    const LoadedMission m = load_mission(f.name, f.contents, {});
    std::string said;
    for (const std::string& line : m.messages(false)) said += line + "\n";
    EXPECT_EQ(m.ok, f.ok) << f.name << ": " << said;
    if (f.ok) {
      EXPECT_EQ(m.program.code.size(), f.instructions) << f.name;
    } else {
      EXPECT_NE(said.find(f.message[0] == ':' ? f.name + f.message : f.message), std::string::npos)
          << f.name << ": " << said;
      EXPECT_NE(said.find(f.name), std::string::npos) << f.name << ": " << said;
    }
    // Read from a file, the same.
    const LoadedMission from_file = load_mission_file(write_file(f.name, f.contents), {});
    EXPECT_EQ(from_file.ok, f.ok) << f.name;
    EXPECT_EQ(from_file.program.code.size(), m.program.code.size()) << f.name;
    // Not gated (vclc --disasm), a program refused only by the gate is read.
    LoadOptions ungated;
    ungated.gate = false;
    EXPECT_EQ(load_mission(f.name, f.contents, ungated).ok, f.ok || f.gate_only) << f.name;
  }
}

// The kind: a .vclb name or the magic is bytecode; then a .plan or WPL by content, then by
// extension; else VCL source.
TEST(LoadMission, TheKindIsTheNameAndTheContent) {
  const std::string magic = "\x1bVCL";
  EXPECT_EQ(detect_kind("a.vclb", "TakeoffTo (0, 0, -3) abs"), Kind::kBytecode);
  EXPECT_EQ(detect_kind("a.vclb", ""), Kind::kBytecode);
  EXPECT_EQ(detect_kind("a.vcl", magic + "rest"), Kind::kBytecode);
  EXPECT_EQ(detect_kind("a.vcl", "{\"fileType\": \"Plan\"}"), Kind::kPlan);
  EXPECT_EQ(detect_kind("a.plan", "not json"), Kind::kPlan);
  EXPECT_EQ(detect_kind("a.txt", "QGC WPL 110\n"), Kind::kWpl);
  EXPECT_EQ(detect_kind("a.waypoints", ""), Kind::kWpl);
  EXPECT_EQ(detect_kind("a.vcl", "TakeoffTo (0, 0, -3) abs"), Kind::kVcl);
  EXPECT_EQ(detect_kind("a.vcl", ""), Kind::kVcl);
}

}  // namespace
}  // namespace fms::loader
