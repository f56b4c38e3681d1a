// One diagnostic for one mistake (docs/vcl.md, "One mistake, one diagnostic"): the cascades that
// need a start or a door the case files (tests/compiler/cases/cascade_*.vcl) cannot give.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "compiler/compiler.h"
#include "io/read_file.h"

namespace {

namespace fs = std::filesystem;
using fms::compiler::Diagnostic;
using fms::compiler::Severity;

std::vector<fs::path> missions() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(fs::path(FMS_SOURCE_DIR) / "missions"))
    if (e.path().extension() == ".vcl") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::string text_of(const fs::path& p) {
  const fms::Result<std::string> f = fms::io::read_file(p.string());
  EXPECT_TRUE(f) << f.error().text();
  return f.value_or("");
}

std::vector<std::string> errors(const std::vector<Diagnostic>& ds) {
  std::vector<std::string> out;
  for (const Diagnostic& d : ds)
    if (d.severity == Severity::kError) out.push_back(d.message);
  return out;
}

fms::compiler::StartState on_ground_at(double x, double y) {
  fms::compiler::StartState s;
  s.x = x;
  s.y = y;
  s.position_given = true;
  return s;
}

// `fms fly MISSION --start 600,0`: the start outside the fence is the one mistake, whatever the
// mission, from the compiler and from the gate (a .vclb flown from there).
TEST(OneMistake, AStartOutsideTheGeofenceIsOneErrorNotOnePerLeg) {
  ASSERT_FALSE(missions().empty());
  for (const fs::path& m : missions()) {
    fms::compiler::CompileOptions o;
    o.file_name = m.filename().string();
    const fms::compiler::CompileResult ok = fms::compiler::compile(text_of(m), o);
    ASSERT_TRUE(ok.ok) << m;
    o.start = on_ground_at(600, 0);
    const auto compiled = errors(fms::compiler::compile(text_of(m), o).diagnostics);
    ASSERT_EQ(compiled.size(), 1u) << m << ": " << ::testing::PrintToString(compiled);
    EXPECT_NE(compiled[0].find("the vehicle starts at (600, 0, 0), outside the geofence"),
              std::string::npos)
        << compiled[0];
    const auto gated =
        errors(fms::compiler::check_program(ok.program, o.profile, o.start, "m.vclb", false));
    ASSERT_EQ(gated.size(), 1u) << m << ": " << ::testing::PrintToString(gated);
    EXPECT_NE(gated[0].find("outside the geofence"), std::string::npos) << gated[0];
  }
}

// The gate flies bytecode with the envelope the compiler uses: a target it refuses is no place
// to check the next rel leg from either.
TEST(OneMistake, TheGateDoesNotQuoteARefusedTargetAgain) {
  fms::compiler::CompileOptions o;
  o.file_name = "m.vcl";
  const auto compiled = fms::compiler::compile(
      "TakeoffTo (0, 0, -10) abs\nFlyTo (20, 20, -10) abs\nFlyTo (0, 0, -1) rel\nLand\n", o);
  ASSERT_TRUE(compiled.ok);
  fms::bytecode::Program p = compiled.program;
  p.code[1].z = 10;  // what the compiler would have refused: z points down
  const auto gated =
      errors(fms::compiler::check_program(p, o.profile, fms::compiler::default_start(p), "m.vclb"));
  ASSERT_EQ(gated.size(), 1u) << ::testing::PrintToString(gated);
  EXPECT_NE(gated[0].find("instruction 1 (line 2, FlyTo): altitude -10 m (z = 10)"),
            std::string::npos)
      << gated[0];
}

}  // namespace
