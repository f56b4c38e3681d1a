// The one diagnostics schema (compiler/diagnostics_json.h, docs/vcl.md "Diagnostics as JSON"):
// one diagnostic from each door, built for real, against the example the doc shows; and the
// names of places where a line number would mislead (an item, an instruction, a fragment).
#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>

#include "bytecode/bytecode.h"
#include "compiler/compiler.h"
#include "compiler/diagnostics_json.h"
#include "compiler/loader/loader.h"
#include "io/read_file.h"

namespace fms {
namespace {

std::string read(const std::string& path) {
  const Result<std::string> f = io::read_file(path);
  EXPECT_TRUE(f) << f.error().text();
  return f.value_or("");
}

// The block of docs/vcl.md marked ```json diagnostics-example.
nlohmann::json doc_example() {
  const std::string doc = read(FMS_SOURCE_DIR "/docs/vcl.md");
  const std::string open = "```json diagnostics-example\n";
  const std::size_t begin = doc.find(open);
  if (begin == std::string::npos) return nullptr;
  const std::size_t end = doc.find("\n```", begin + open.size());
  return nlohmann::json::parse(doc.substr(begin + open.size(), end - begin - open.size()));
}

const char* kDemo = "TakeoffTo (0, 0, -10) abs\nFlyTo (20, 0, -10) abs vel 30 mps\nLand\n";

// The four doors of the doc's example, each one diagnostic.
std::vector<compiler::Diagnostic> one_from_each_door() {
  std::vector<compiler::Diagnostic> out;
  // VCL source.
  const loader::LoadedMission source = loader::load_mission("demo.vcl", kDemo, {});
  EXPECT_EQ(source.error_count(), 1u);
  for (const auto& d : source.all_diagnostics()) out.push_back(d);
  // A .plan item: a take-off to 130 m, above the default ceiling of 120 m.
  std::string text = read(FMS_SOURCE_DIR "/tests/compiler/exchange/files/qgc_coordinate.plan");
  const std::size_t at = text.find("[0, 0, 12]");
  EXPECT_NE(at, std::string::npos);
  text.replace(at, 10, "[0, 0, 130]");
  const loader::LoadedMission plan = loader::load_mission("survey.plan", text, {});
  EXPECT_EQ(plan.error_count(), 1u);
  for (const auto& d : plan.all_diagnostics()) out.push_back(d);
  // A .vclb through the gate: the same speed, in bytecode.
  const loader::LoadedMission slow = loader::load_mission(
      "demo.vcl", "TakeoffTo (0, 0, -10) abs\nFlyTo (20, 0, -10) abs\nLand\n", {});
  EXPECT_TRUE(slow.ok);
  bytecode::Program fast = slow.program;
  fast.code[1].vel = 30;
  const std::vector<std::uint8_t> bytes = bytecode::encode(fast);
  const loader::LoadedMission gated =
      loader::load_mission("demo.vclb", std::string(bytes.begin(), bytes.end()), {});
  EXPECT_EQ(gated.error_count(), 1u);
  for (const auto& d : gated.all_diagnostics()) out.push_back(d);
  // A fragment flown at 30 s on a vehicle standing on the ground.
  compiler::CompileOptions fragment;
  fragment.file_name = compiler::fragment_name(1, 30);
  fragment.fragment = true;
  fragment.start.position_given = true;
  const compiler::CompileResult f = compiler::compile("FlyTo (10, 0, -10) abs", fragment);
  EXPECT_EQ(f.error_count(), 1u);
  for (const auto& d : f.diagnostics) out.push_back(d);
  return out;
}

TEST(Diagnostics, TheSchemaIsTheDocs) {
  const nlohmann::json expected = doc_example();
  ASSERT_TRUE(expected.is_array()) << "docs/vcl.md has no ```json diagnostics-example block";
  const nlohmann::json got = compiler::diagnostics_json(one_from_each_door());
  EXPECT_EQ(got, expected) << got.dump(2);
}

// Hand-written from the doc's table: every key, always; 0 and null where there is none.
TEST(Diagnostics, EveryKeyIsAlwaysThere) {
  compiler::Diagnostic whole{"m.plan", 0, 0, compiler::Severity::kWarning, "rally points"};
  EXPECT_EQ(compiler::diagnostic_json(whole),
            nlohmann::json::parse(R"({"file": "m.plan", "line": 0, "col": 0,
              "severity": "warning", "message": "rally points", "where": "",
              "item": null, "instruction": null})"));
  compiler::Diagnostic wpl{"m.waypoints", 4, 0, compiler::Severity::kError, "frame 10"};
  wpl.item = 2;
  wpl.command = 16;
  EXPECT_EQ(compiler::diagnostic_json(wpl)["where"], "line 4, item 2 (command 16)");
  EXPECT_EQ(compiler::diagnostic_json(wpl)["item"], 2);
}

// Flights of an imported .plan named their modes by the generated VCL's lines (L4 was item 2):
// the imported program's line table holds the items, and its source name says so.
TEST(Diagnostics, AnImportedProgramsLineTableHoldsItsItems) {
  const loader::LoadedMission m = loader::load_mission_file(
      FMS_SOURCE_DIR "/tests/compiler/exchange/files/qgc_coordinate.plan", {});
  ASSERT_TRUE(m.ok) << m.error;
  std::vector<std::uint32_t> lines;
  for (const bytecode::Instruction& ins : m.program.code) lines.push_back(ins.line);
  // TakeoffTo (item 1), FlyTo and its hold (item 2), FlyTo (3), FlyTo and Land (4).
  EXPECT_EQ(lines, (std::vector<std::uint32_t>{1, 2, 2, 3, 4, 4}));
  EXPECT_TRUE(compiler::numbers_items(m.program.source_name));
  EXPECT_EQ(compiler::line_label(m.program.source_name, 2), "item 2");
  // The gate names an imported program's instruction by its item too.
  bytecode::Program fast = m.program;
  fast.code[1].vel = 30;
  const auto gated =
      compiler::check_program(fast, {}, compiler::default_start(fast), "survey.vclb");
  ASSERT_FALSE(gated.empty());
  EXPECT_EQ(gated[0].message.rfind("instruction 1 (item 2, FlyTo): ", 0), 0u) << gated[0].message;
  EXPECT_EQ(compiler::where(gated[0]), "instruction 1 (item 2)");
}

// Item 2 of the plan becomes a FlyTo and its hold: above a 10 m ceiling, that is one finding at
// item 2, not two (it was said twice).
TEST(Diagnostics, AnItemFlownAsTwoCommandsIsOneFinding) {
  loader::LoadOptions low;
  low.profile.ceiling_m = 10;
  const loader::LoadedMission m = loader::load_mission_file(
      FMS_SOURCE_DIR "/tests/compiler/exchange/files/qgc_coordinate.plan", low);
  std::vector<int> items;
  for (const compiler::Diagnostic& d : m.all_diagnostics()) items.push_back(d.item);
  // Items 1 and 2 at 12 m, 3 and the approach to 4's landing at 15 m.
  EXPECT_EQ(items, (std::vector<int>{1, 2, 3, 4}));
}

// --at fragments all showed as "line 1", which reads as the mission's line 1.
TEST(Diagnostics, AFragmentIsNamedWithItsLine) {
  EXPECT_EQ(compiler::fragment_name(1, 30), "fragment 1 at t=30 s");
  EXPECT_EQ(compiler::fragment_name(2, 12.5), "fragment 2 at t=12.5 s");
  const std::string mission = "missions/demo.vcl";
  EXPECT_EQ(compiler::line_label(mission, 7, mission), "line 7");
  EXPECT_EQ(compiler::line_label("fragment 1 at t=30 s", 1, mission),
            "fragment 1 at t=30 s, line 1");
  EXPECT_EQ(compiler::line_label("m.plan", 2, "m.plan"), "item 2");
  EXPECT_EQ(compiler::line_label("demo.vcl", 3), "line 3");
}

}  // namespace
}  // namespace fms
