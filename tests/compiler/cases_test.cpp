// Runs every mission in tests/compiler/cases/ and compares the diagnostics with the
// expectations written next to the offending lines (clox style):
//   FlyTo (1, 2) abs      # error@12: expected ','
// "KIND@COL: text" means a diagnostic of KIND at this line and column whose message contains
// text; COL may be EOF for the end of the file. A file without expectations must compile.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "compiler/compiler.h"

namespace fs = std::filesystem;
using fms::compiler::Diagnostic;

namespace {

struct Expectation {
  std::string severity;
  std::uint32_t line = 0, col = 0;
  std::string text;
};

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<Expectation> expectations(const std::string& source) {
  std::vector<Expectation> out;
  const std::regex re(R"(#\s*(error|warning)@(\d+|EOF):\s*(.*?)\s*(?=\s#\s*(?:error|warning)@|$))");
  std::istringstream in(source);
  std::string line;
  std::uint32_t n = 0;
  const auto eof_line =
      static_cast<std::uint32_t>(std::count(source.begin(), source.end(), '\n') + 1);
  while (std::getline(in, line)) {
    ++n;
    for (auto it = std::sregex_iterator(line.begin(), line.end(), re); it != std::sregex_iterator();
         ++it) {
      Expectation e;
      e.severity = (*it)[1];
      if ((*it)[2] == "EOF") {
        e.line = eof_line;
        e.col = 1;
      } else {
        e.line = n;
        e.col = static_cast<std::uint32_t>(std::stoul((*it)[2]));
      }
      e.text = (*it)[3];
      out.push_back(e);
    }
  }
  return out;
}

std::vector<fs::path> case_files() {
  std::vector<fs::path> files;
  for (const auto& entry :
       fs::directory_iterator(fs::path(FMS_SOURCE_DIR) / "tests/compiler/cases")) {
    if (entry.path().extension() == ".vcl") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

class CaseTest : public ::testing::TestWithParam<fs::path> {};

TEST_P(CaseTest, DiagnosticsMatchInlineExpectations) {
  const std::string source = read(GetParam());
  fms::compiler::CompileOptions options;
  options.file_name = GetParam().filename().string();
  const auto result = fms::compiler::compile(source, options);
  const auto expected = expectations(source);

  std::vector<bool> matched(result.diagnostics.size(), false);
  for (const Expectation& e : expected) {
    bool found = false;
    for (std::size_t i = 0; i < result.diagnostics.size(); ++i) {
      const Diagnostic& d = result.diagnostics[i];
      if (matched[i] || d.line != e.line || d.col != e.col) continue;
      if (fms::compiler::severity_name(d.severity) != e.severity) continue;
      if (d.message.find(e.text) == std::string::npos) continue;
      matched[i] = found = true;
      break;
    }
    EXPECT_TRUE(found) << options.file_name << ":" << e.line << ":" << e.col << ": expected "
                       << e.severity << " containing \"" << e.text << "\"";
  }
  for (std::size_t i = 0; i < result.diagnostics.size(); ++i) {
    const Diagnostic& d = result.diagnostics[i];
    EXPECT_TRUE(matched[i]) << "unexpected " << fms::compiler::severity_name(d.severity) << " at "
                            << d.file << ":" << d.line << ":" << d.col << ": " << d.message;
  }
  const bool expects_error = std::any_of(
      expected.begin(), expected.end(), [](const Expectation& e) { return e.severity == "error"; });
  EXPECT_EQ(result.ok, !expects_error);
  EXPECT_EQ(result.program.code.empty(), expects_error);
}

// An empty or missing folder instantiates no CaseTest at all, which GoogleTest reports as
// nothing: the cases this file was written for must be there.
TEST(Cases, TheFolderHoldsEveryCase) {
  std::set<std::string> stems;
  for (const fs::path& f : case_files()) stems.insert(f.stem().string());
  for (const char* want : {"all_options", "geofence_arcs", "geofence_corners", "geofence_faces",
                           "semantic_errors", "syntax_errors", "warnings"}) {
    EXPECT_TRUE(stems.count(want)) << "tests/compiler/cases/" << want << ".vcl is missing";
  }
  std::size_t with_errors = 0;
  for (const fs::path& f : case_files()) {
    const auto e = expectations(read(f));
    with_errors +=
        std::any_of(e.begin(), e.end(), [](const Expectation& x) { return x.severity == "error"; });
  }
  EXPECT_GE(with_errors, 4u) << "the cases must exercise the checks, not only clean missions";
}

INSTANTIATE_TEST_SUITE_P(Cases, CaseTest, ::testing::ValuesIn(case_files()),
                         [](const auto& param_info) { return param_info.param.stem().string(); });

}  // namespace
