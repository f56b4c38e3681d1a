// The one loader of every door (compiler/loader/loader.h): source, bytecode through the gate,
// QGroundControl imports, and the refusals.
#include <cstdlib>
#include <fstream>

#include <gtest/gtest.h>

#include "bytecode/bytecode.h"
#include "compiler/loader/loader.h"

namespace fms::loader {
namespace {

std::string write_file(const std::string& name, const std::string& bytes) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

TEST(LoadMission, CompilesSourceAndReportsDiagnostics) {
  const LoadedMission ok =
      load_mission(write_file("ok.vcl", "TakeoffTo (0, 0, -5) abs\nLand\n"), {});
  EXPECT_TRUE(ok.ok);
  EXPECT_TRUE(has_flight(ok.program));
  const LoadedMission bad = load_mission(write_file("bad.vcl", "FlyTo (0, 0) abs\n"), {});
  EXPECT_FALSE(bad.ok);
  ASSERT_FALSE(bad.diagnostics.empty());
  EXPECT_EQ(bad.diagnostics[0].line, 1u);
  const LoadedMission missing = load_mission(::testing::TempDir() + "no-such.vcl", {});
  EXPECT_FALSE(missing.ok);
  EXPECT_TRUE(missing.io_error);
}

TEST(LoadMission, DefaultStartIsBelowTheFirstAbsTakeoff) {
  const LoadedMission m =
      load_mission(write_file("start.vcl", "TakeoffTo (12, -3, -5) abs\nLand\n"), {});
  ASSERT_TRUE(m.ok);
  EXPECT_EQ(default_start(m.program), Eigen::Vector2d(12, -3));
}

TEST(LoadMission, AVclbIsAlwaysBytecodeAndPassesTheGate) {
  // Empty or with a damaged magic: rejected as bytecode, never compiled as VCL source.
  EXPECT_FALSE(load_mission(write_file("empty.vclb", ""), {}).ok);
  const LoadedMission damaged =
      load_mission(write_file("damaged.vclb", "TakeoffTo (0, 0, -5) abs\nLand\n"), {});
  EXPECT_FALSE(damaged.ok);
  EXPECT_NE(damaged.error.find("bad bytecode"), std::string::npos) << damaged.error;

  // Valid for the verifier, outside the envelope: 120 m/s against a 10 m/s profile.
  LoadedMission m = load_mission(
      write_file("fast.vcl", "TakeoffTo (0, 0, -5) abs\nFlyTo (20, 0, -5) abs vel 5 mps\nLand\n"),
      {});
  ASSERT_TRUE(m.ok);
  for (auto& ins : m.program.code) {
    if (ins.op == bytecode::Opcode::kFlyTo) ins.vel = 120;
  }
  const std::vector<std::uint8_t> bytes = bytecode::encode(m.program);
  const LoadedMission fast =
      load_mission(write_file("fast.vclb", std::string(bytes.begin(), bytes.end())), {});
  EXPECT_FALSE(fast.ok);
  ASSERT_FALSE(fast.diagnostics.empty());
  EXPECT_NE(compiler::format_diagnostic(fast.diagnostics[0]).find("instruction 1 (line 2, FlyTo)"),
            std::string::npos)
      << compiler::format_diagnostic(fast.diagnostics[0]);
}

TEST(LoadMission, AMissionWithNoFlightCommandIsRefused) {
  const LoadedMission m = load_mission(write_file("none.vcl", "# nothing to fly\n"), {});
  EXPECT_FALSE(m.ok);
  EXPECT_NE(m.error.find("no flight command"), std::string::npos) << m.error;
}

TEST(LoadMission, AQgcPlanIsImportedAndChecked) {
  const std::string plan = std::string(FMS_BINARY_DIR) + "/host_test_demo.plan";
  const std::string cmd = std::string(FMS_BINARY_DIR) + "/compiler/vclc " + FMS_SOURCE_DIR +
                          "/missions/demo.vcl --emit plan -o " + plan;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const LoadedMission m = load_mission(plan, {});
  ASSERT_TRUE(m.ok) << m.error;
  EXPECT_TRUE(has_flight(m.program));
  const LoadedMission broken =
      load_mission(write_file("broken.plan", "{\"fileType\": \"Plan\""), {});
  EXPECT_FALSE(broken.ok);
  EXPECT_FALSE(broken.formatted.empty());
}

}  // namespace
}  // namespace fms::loader
