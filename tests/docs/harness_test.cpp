// The doc-example harness on two small docs of its own (fixtures/passing.md, whose examples
// all pass, and fixtures/failing.md, where each example fails in its own way), and its
// masking rule line by line: it can pass, and it can fail, saying where and how.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "doc_examples.h"

namespace fd = fms::docs;

namespace {

fd::Doc fixture(const std::string& name) {
  std::ifstream in(std::string(FMS_SOURCE_DIR) + "/tests/docs/fixtures/" + name);
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  return fd::parse_doc(text, name);
}

std::vector<std::string> run_all(const fd::Doc& doc) {
  fd::Setup setup;
  setup.source_dir = FMS_SOURCE_DIR;
  setup.binary_dir = FMS_BINARY_DIR;
  setup.timeout_s = 20;
  fd::make_scratch(setup, "harness_" + doc.file);
  std::map<std::string, fd::Outcome> cache;
  std::vector<std::string> failures;
  for (const fd::Example& ex : doc.examples)
    for (const std::string& f : fd::run_example(setup, ex, cache)) failures.push_back(f);
  fd::remove_scratch(setup);
  return failures;
}

bool has(const std::vector<std::string>& list, const std::string& a, const std::string& b = "") {
  for (const std::string& s : list)
    if (s.find(a) != std::string::npos && s.find(b) != std::string::npos) return true;
  return false;
}

std::string joined(const std::vector<std::string>& list) {
  std::string s;
  for (const std::string& l : list) s += l + "\n";
  return s;
}

}  // namespace

TEST(DocHarness, TheMaskingRule) {
  EXPECT_TRUE(fd::line_matches("took [..] s", "took 1.25 s", false));
  EXPECT_TRUE(fd::line_matches("[..] s", "took 1.25 s", false));
  EXPECT_TRUE(fd::line_matches("a [..] b [..] c", "a x b y c", false));
  EXPECT_FALSE(fd::line_matches("a [..] b [..] c", "a x c y b", false));
  EXPECT_FALSE(fd::line_matches("took [..] s", "took 1.25 ms!", false));
  EXPECT_FALSE(fd::line_matches("took 1.25 s", "took 1.26 s", false));
  EXPECT_TRUE(fd::line_matches("took 1.25 s", "took 1.26 s", true));  // mask-figures
  EXPECT_FALSE(fd::line_matches("took 1 s", "took 2 s", true));       // integers stay
  EXPECT_TRUE(fd::line_matches("trailing  ", "trailing", false));
  std::string diff;
  EXPECT_TRUE(fd::lines_match({"a", "...", "z"}, {"a", "b", "c", "z"}, false, diff));
  EXPECT_TRUE(fd::lines_match({"a", "...", "z"}, {"a", "z"}, false, diff));
  EXPECT_TRUE(fd::lines_match({"..."}, {}, false, diff));
  EXPECT_FALSE(fd::lines_match({"a", "...", "z"}, {"a", "b"}, false, diff));
  EXPECT_EQ(diff, "  a\n  ...\n- z\n");
  EXPECT_FALSE(fd::lines_match({"a", "b", "c"}, {"a", "x", "c"}, false, diff));
  EXPECT_EQ(diff, "  a\n- b\n+ x\n  c\n");
}

TEST(DocHarness, ADocWhoseExamplesPassPasses) {
  const fd::Doc doc = fixture("passing.md");
  EXPECT_TRUE(doc.problems.empty()) << joined(doc.problems);
  EXPECT_EQ(doc.examples.size(), 5u);
  EXPECT_EQ(doc.illustrations.size(), 1u);
  EXPECT_EQ(doc.usages.size(), 1u);
  const std::vector<std::string> failures = run_all(doc);
  EXPECT_TRUE(failures.empty()) << joined(failures);
}

TEST(DocHarness, EachFailingExampleSaysWhereWhatAndHow) {
  const fd::Doc doc = fixture("failing.md");
  // Found by reading: the unmarked shell blocks and the illustration with no reason.
  EXPECT_TRUE(has(doc.problems, "failing.md:19:", "indented block")) << joined(doc.problems);
  EXPECT_TRUE(has(doc.problems, "failing.md:21:", "unmarked block")) << joined(doc.problems);
  EXPECT_TRUE(has(doc.problems, "failing.md:25:", "says why")) << joined(doc.problems);
  EXPECT_EQ(doc.problems.size(), 3u) << joined(doc.problems);
  // Found by running.
  const std::vector<std::string> f = run_all(doc);
  EXPECT_EQ(f.size(), 4u) << joined(f);
  EXPECT_TRUE(has(f, "failing.md:4: `echo hello`", "- goodbye\n+ hello\n")) << joined(f);
  EXPECT_TRUE(has(f, "failing.md:9: `false`", "exit status 1, the doc says 0")) << joined(f);
  EXPECT_TRUE(has(f, "failing.md:13: `printf", "  b\n- c\n")) << joined(f);
  EXPECT_TRUE(has(f, "failing.md:30: `exit 3`", "exit status 3")) << joined(f);
}
