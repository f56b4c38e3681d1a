// End to end: the real vclc binary on the real missions, its exit codes and JSON.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "io/read_file.h"
#include "vclb_writer.h"

namespace fs = std::filesystem;

namespace {

struct ToolRun {
  int status = -1;
  std::string out;
};

ToolRun vclc(const std::string& args) {
  const std::string cmd = std::string(VCLC_PATH) + " " + args + " 2>/dev/null";
  ToolRun r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  for (std::size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) r.out.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

std::string src(const std::string& rel) {
  return std::string(FMS_SOURCE_DIR) + "/" + rel;
}

fs::path tmp_dir() {
  fs::path d = fs::temp_directory_path() / ("vclc_cli_" + std::to_string(getpid()));
  fs::create_directories(d);
  return d;
}

TEST(Vclc, CompilesEveryMissionAndDisassemblesTheBytecode) {
  const fs::path dir = tmp_dir();
  for (const auto& e : fs::directory_iterator(src("missions"))) {
    if (e.path().extension() != ".vcl") continue;
    const fs::path out = dir / (e.path().stem().string() + ".vclb");
    ASSERT_EQ(vclc(e.path().string() + " -o " + out.string()).status, 0) << e.path();
    const ToolRun dis = vclc("--disasm --json " + out.string());
    ASSERT_EQ(dis.status, 0);
    const auto j = nlohmann::json::parse(dis.out);
    ASSERT_FALSE(j["instructions"].empty());
    for (const auto& ins : j["instructions"]) {
      EXPECT_TRUE(ins.contains("line"));
      EXPECT_TRUE(ins.contains("command"));
    }
    // The disassembly of the source and of its bytecode agree.
    const auto from_source =
        nlohmann::json::parse(vclc("--disasm --json " + e.path().string()).out);
    EXPECT_EQ(from_source["instructions"], j["instructions"]);
  }
  fs::remove_all(dir);
}

TEST(Vclc, CheckJsonReportsDiagnosticsAndExitsOne) {
  const ToolRun r = vclc("--check --json " + src("tests/compiler/cases/syntax_errors.vcl"));
  EXPECT_EQ(r.status, 1);
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_GT(j["diagnostics"].size(), 10u);
  const auto& d = j["diagnostics"][0];
  EXPECT_EQ(d["line"], 3);
  EXPECT_EQ(d["col"], 22);
  EXPECT_EQ(d["severity"], "error");
  EXPECT_NE(d["file"].get<std::string>().find("syntax_errors.vcl"), std::string::npos);
}

TEST(Vclc, DisasmJsonHasTheDocumentedKeys) {
  const auto j = nlohmann::json::parse(vclc("--disasm --json " + src("missions/demo.vcl")).out);
  const auto& hover = j["instructions"][1];
  EXPECT_EQ(hover["command"], "Hover");
  EXPECT_EQ(hover["frame"], "abs");
  EXPECT_EQ(hover["heading_mode"], "fixed");
  EXPECT_NEAR(hover["heading"].get<double>(), 1.5707963, 1e-6);
  EXPECT_DOUBLE_EQ(hover["duration"].get<double>(), 3.0);
  const auto& fly = j["instructions"][2];
  EXPECT_EQ(fly["command"], "FlyTo");
  EXPECT_EQ(fly["transit"], "passby");
  EXPECT_TRUE(fly["heading"].is_null());
  EXPECT_DOUBLE_EQ(fly["vel"].get<double>(), 4.0);
}

TEST(Vclc, ExitCodes) {
  EXPECT_EQ(vclc("--check " + src("missions/demo.vcl")).status, 0);
  EXPECT_EQ(vclc("--check " + src("tests/compiler/cases/semantic_errors.vcl")).status, 1);
  EXPECT_EQ(vclc("--check /nonexistent/mission.vcl").status, 2);
  EXPECT_EQ(vclc("--bogus").status, 2);
  EXPECT_EQ(vclc("").status, 2);
  EXPECT_EQ(vclc("--check --vehicle /nonexistent.json " + src("missions/demo.vcl")).status, 2);
}

TEST(Vclc, RejectsCorruptedBytecodeWithTheVerifiersMessage) {
  const fs::path dir = tmp_dir();
  const fs::path out = dir / "demo.vclb";
  ASSERT_EQ(vclc(src("missions/demo.vcl") + " -o " + out.string()).status, 0);
  std::fstream f(out, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(40);
  f.put('\x7f');
  f.close();
  const ToolRun r = vclc("--disasm --json " + out.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(nlohmann::json::parse(r.out)["error"].get<std::string>().find(
                "bad bytecode (checksum mismatch"),
            std::string::npos);
  fs::remove_all(dir);
}

TEST(Vclc, VehicleProfileChangesTheVerdict) {
  const fs::path dir = tmp_dir();
  const fs::path profile = dir / "slow.json";
  std::ofstream(profile) << R"({"name": "slow", "max_speed_mps": 3, "cruise_speed_mps": 2})";
  EXPECT_EQ(vclc("--check --vehicle " + profile.string() + " " + src("missions/demo.vcl")).status,
            1);
  std::ofstream(profile) << R"({"max_speed_mps": 3,)";
  EXPECT_EQ(vclc("--check --vehicle " + profile.string() + " " + src("missions/demo.vcl")).status,
            1);
  fs::remove_all(dir);
}

// A bytecode file written by hand from docs/bytecode.md: valid for the verifier, refused by the
// gate (vclc --check on a .vclb), with the instruction and its line.
TEST(Vclc, CheckRunsTheGateOnABytecodeFile) {
  const fs::path dir = tmp_dir();
  vclb_writer::Writer w("crafted.vcl");
  w.takeoff_to(0, 0, -10, 1).fly_to(20, 0, 30, 5, 2).land(3);
  const fs::path file = dir / "underground.vclb";
  {
    const std::vector<std::uint8_t> bytes = w.bytes();
    std::ofstream out(file, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  }
  ASSERT_EQ(vclc("--disasm " + file.string()).status, 0);  // the verifier accepts it
  const ToolRun r = vclc("--check --json " + file.string());
  EXPECT_EQ(r.status, 1);
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["ok"].get<bool>());
  ASSERT_EQ(j["errors"], 1);
  const std::string m = j["diagnostics"][0]["message"];
  EXPECT_EQ(m.rfind("instruction 1 (line 2, FlyTo): altitude -30 m (z = 30) is below the floor", 0),
            0u)
      << m;
  EXPECT_EQ(j["diagnostics"][0]["line"], 2);

  vclb_writer::Writer ok("fine.vcl");
  ok.takeoff_to(0, 0, -10, 1).land(2);
  const fs::path fine = dir / "fine.vclb";
  {
    const std::vector<std::uint8_t> bytes = ok.bytes();
    std::ofstream out(fine, std::ios::binary);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  }
  EXPECT_EQ(vclc("--check " + fine.string()).status, 0);
}

// vclc --json wrote an import's diagnostics with no col, line 0 and its own keys (item,
// command): every door's diagnostics are the one schema now (docs/vcl.md, "Diagnostics as JSON").
TEST(Vclc, JsonDiagnosticsOfEveryDoorHaveTheOneSchema) {
  const fs::path dir = tmp_dir();
  const fs::path plan = dir / "high.plan";
  {
    std::string text =
        fms::io::read_file(src("tests/compiler/exchange/files/qgc_coordinate.plan")).value();
    text.replace(text.find("[0, 0, 12]"), 10, "[0, 0, 130]");
    std::ofstream(plan, std::ios::binary) << text;
  }
  const fs::path vcl = dir / "fast.vcl";
  std::ofstream(vcl) << "TakeoffTo (0, 0, -10) abs\nFlyTo (20, 0, -10) abs vel 30 mps\nLand\n";
  const std::vector<std::string> keys = {"col",  "file",    "instruction", "item",
                                         "line", "message", "severity",    "where"};
  for (const fs::path& f : {plan, vcl}) {
    const ToolRun r = vclc("--check --json " + f.string());
    EXPECT_EQ(r.status, 1) << f;
    const auto j = nlohmann::json::parse(r.out);
    ASSERT_EQ(j["diagnostics"].size(), 1u) << r.out;
    std::vector<std::string> got;
    for (const auto& [k, v] : j["diagnostics"][0].items()) got.push_back(k);
    EXPECT_EQ(got, keys) << r.out;
  }
  const auto p = nlohmann::json::parse(vclc("--check --json " + plan.string()).out);
  EXPECT_EQ(p["diagnostics"][0]["item"], 1);
  EXPECT_EQ(p["diagnostics"][0]["where"], "item 1 (command 22)");
  EXPECT_EQ(p["diagnostics"][0]["col"], 0);
}

// A directory is a file that cannot be read, said with the reason (it was "internal error:
// basic_filebuf::underflow error reading the file: Is a directory").
TEST(Vclc, ADirectoryCannotBeReadAndSaysWhy) {
  const fs::path dir = tmp_dir();
  const std::string cmd = std::string(VCLC_PATH) + " " + dir.string() + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  ToolRun r;
  char buf[4096];
  for (std::size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) r.out.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("vclc: cannot read " + dir.string() + ": Is a directory"), std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("internal error"), std::string::npos) << r.out;
  fs::remove_all(dir);
}

// -o - writes standard output, not a file named '-' (which it used to create).
TEST(Vclc, DashIsStandardOutput) {
  const fs::path dir = tmp_dir();
  const std::string cd = "cd " + dir.string() + " && ";
  const std::string demo = src("missions/demo.vcl");
  const std::string cmd = cd + VCLC_PATH + " " + demo + " -o - 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string bytes;
  char buf[4096];
  for (std::size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) bytes.append(buf, n);
  ASSERT_EQ(pclose(p), 0);
  EXPECT_FALSE(fs::exists(dir / "-"));
  const fs::path file = dir / "demo.vclb";
  ASSERT_EQ(vclc(demo + " -o " + file.string()).status, 0);
  std::ifstream in(file, std::ios::binary);
  const std::string written((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(bytes, written);
  const ToolRun plan = vclc(demo + " --emit plan -o -");
  EXPECT_EQ(plan.status, 0);
  EXPECT_TRUE(nlohmann::json::parse(plan.out).contains("mission")) << plan.out;
  EXPECT_FALSE(fs::exists(dir / "-"));
  fs::remove_all(dir);
}

// --disasm --json of a bytecode file carries ok and diagnostics, as --check's does.
TEST(Vclc, DisasmJsonOfBytecodeHasOkAndDiagnostics) {
  const fs::path dir = tmp_dir();
  const fs::path out = dir / "demo.vclb";
  ASSERT_EQ(vclc(src("missions/demo.vcl") + " -o " + out.string()).status, 0);
  const auto j = nlohmann::json::parse(vclc("--disasm " + out.string() + " --json").out);
  EXPECT_TRUE(j["ok"].get<bool>());
  EXPECT_TRUE(j["diagnostics"].is_array());
  EXPECT_FALSE(j["instructions"].empty());
  fs::remove_all(dir);
}

}  // namespace
