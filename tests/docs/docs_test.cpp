// README.md and docs/*.md run: every ```console and ```sh example of each doc (one CTest entry
// per doc, DocExamples/Docs.Run/NAME, so the docs run side by side), in the doc's order, in a
// scratch directory of its own, against the tools of this build; an example whose commands
// fail or print other lines than the doc shows fails, naming the doc's file:line, the command
// and the difference. DocExamples.Census lists what every doc holds: the examples run and the
// illustrations with the reason each is not run.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "doc_examples.h"

namespace fd = fms::docs;
namespace fs = std::filesystem;

namespace {

// README.md and docs/*.md, relative to the source directory.
std::vector<std::string> doc_files() {
  std::vector<std::string> out = {"README.md"};
  for (const auto& e : fs::directory_iterator(FMS_SOURCE_DIR "/docs"))
    if (e.path().extension() == ".md") out.push_back("docs/" + e.path().filename().string());
  std::sort(out.begin() + 1, out.end());
  return out;
}

fd::Doc read_doc(const std::string& name) {
  std::ifstream in(std::string(FMS_SOURCE_DIR) + "/" + name);
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  return fd::parse_doc(text, name);
}

class DocExamples : public ::testing::TestWithParam<std::string> {};

TEST_P(DocExamples, Run) {
  const fd::Doc doc = read_doc(GetParam());
  for (const std::string& p : doc.problems) ADD_FAILURE() << p;
  if (doc.examples.empty()) {
    std::cout << doc.file << ": no examples to run\n";
    return;
  }
  fd::Setup setup;
  setup.source_dir = FMS_SOURCE_DIR;
  setup.binary_dir = FMS_BINARY_DIR;
  setup.tools = {{"fms", FMS_EXE}, {"vclc", VCLC_EXE}};
  fd::make_scratch(setup, GetParam());
  // A console session names files as the reader runs them: from the scratch directory.
  const fs::path before = fs::current_path();
  fs::current_path(setup.scratch);
  std::map<std::string, fd::Outcome> cache;
  std::size_t commands = 0;
  for (const fd::Example& ex : doc.examples) {
    commands += ex.commands.size();
    for (const std::string& f : fd::run_example(setup, ex, cache)) ADD_FAILURE() << f;
  }
  fs::current_path(before);
  fd::remove_scratch(setup);
  std::cout << doc.file << ": " << doc.examples.size() << " examples run (" << commands
            << " commands), " << doc.illustrations.size() << " illustrations not run\n";
}

std::string test_name(const ::testing::TestParamInfo<std::string>& info) {
  std::string s = info.param;
  if (s.starts_with("docs/")) s = s.substr(5);
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return s;
}

INSTANTIATE_TEST_SUITE_P(Docs, DocExamples, ::testing::ValuesIn(doc_files()), test_name);

// What the docs hold, without running anything: examples, illustrations (with why), usage
// synopses, and the blocks LinkDoc checks; a doc's problems fail its Run as well.
TEST(DocExamplesCensus, EveryDocsExamplesAndIllustrations) {
  std::size_t examples = 0, illustrations = 0, usages = 0, linkdoc = 0;
  for (const std::string& name : doc_files()) {
    const fd::Doc doc = read_doc(name);
    examples += doc.examples.size();
    illustrations += doc.illustrations.size();
    usages += doc.usages.size();
    linkdoc += static_cast<std::size_t>(doc.other_checked);
    std::cout << name << ": " << doc.examples.size() << " examples, " << doc.illustrations.size()
              << " illustrations, " << doc.usages.size() << " usage synopses\n";
    for (const fd::Block& b : doc.illustrations)
      std::cout << "  illustration " << b.file << ":" << b.line << ": " << b.reason << "\n";
  }
  std::cout << "in all: " << examples << " examples run, " << illustrations << " illustrations, "
            << usages << " usage synopses; " << linkdoc
            << " ```json link-* blocks checked by LinkDoc (console_doc_test)\n";
  EXPECT_GT(examples, 0u);
  // Illustrations are few: most examples run.
  EXPECT_LT(illustrations * 2, examples) << "an illustration for every two examples run";
}

// Every ```usage synopsis against the --help its command prints (the rule: README.md, "Examples
// in the docs run"; check_usages in doc_examples.h), and every fms and vclc command has one.
TEST(DocUsage, EverySynopsisMatchesTheGeneratedHelp) {
  std::vector<fd::Doc> docs;
  for (const std::string& name : doc_files()) docs.push_back(read_doc(name));
  fd::Setup setup;
  setup.source_dir = FMS_SOURCE_DIR;
  setup.binary_dir = FMS_BINARY_DIR;
  setup.tools = {{"fms", FMS_EXE}, {"vclc", VCLC_EXE}};
  setup.timeout_s = 20;
  fd::make_scratch(setup, "usage");
  const fd::HelpSource help = [&](const std::string& command) -> std::optional<std::string> {
    const fd::Outcome o = fd::run_shell(setup, command + " --help");
    if (o.output.find("usage:") == std::string::npos) return std::nullopt;
    return o.output;
  };
  const fd::UsageReport r = fd::check_usages(docs, {"fms", "vclc"}, help);
  fd::remove_scratch(setup);
  for (const std::string& f : r.failures) ADD_FAILURE() << f;
  std::cout << r.blocks << " ```usage blocks, " << r.synopses << " synopses of "
            << r.commands.size() << " commands checked against their --help\n";
  EXPECT_GE(r.commands.size(), 10u);  // vclc and fms's nine commands
}

}  // namespace
