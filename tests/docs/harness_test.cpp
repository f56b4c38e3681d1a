// The doc-example harness on two small docs of its own (fixtures/passing.md, whose examples
// all pass, and fixtures/failing.md, where each example fails in its own way), and its
// masking rule line by line: it can pass, and it can fail, saying where and how.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <set>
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

// The usage check on a doc of its own against made-up --help texts: what matches passes, and
// each kind of staleness fails naming the doc's line.
TEST(DocHarness, UsageSynopsesAgainstTheHelp) {
  const std::map<std::string, std::string> helps = {
      {"tool",
       "usage: tool FILE --out F [options]\n\nwhat it does\n\noptions:\n"
       "  -h, --help            this text\n  --out F               where it goes\n"
       "  --flag                a flag, not --wrapped\n  --centre, --center N,E\n"
       "                        the centre --also-not-an-option\n\nmore text\n"},
      {"git",
       "usage: git COMMAND [options]\n\ncommands:\n  add       add files\n"
       "  log       show the log\n"},
      {"git add", "usage: git add [options]\n\noptions:\n  --all                 all\n"},
      {"git log", "usage: git log [options]\n\noptions:\n  --oneline             short\n"}};
  const fd::HelpSource help = [&](const std::string& c) -> std::optional<std::string> {
    const auto it = helps.find(c);
    if (it == helps.end()) return std::nullopt;
    return it->second;
  };
  const fd::Help h = fd::parse_help(helps.at("tool"));
  EXPECT_EQ(h.options.size(), 4u);
  EXPECT_TRUE(h.has("--center") && h.has("--centre") && h.has("-h") && !h.has("--wrapped"));
  EXPECT_EQ(h.required, std::vector<std::string>{"--out"});
  EXPECT_EQ(fd::parse_help(helps.at("git")).commands, (std::vector<std::string>{"add", "log"}));

  const fd::Doc good = fd::parse_doc(
      "```usage\ntool FILE --out F [--flag]   # a comment --not-this\n"
      "     [--center N,E]\ngit add [--all]\n```\n\n| `--oneline` | x |\n"
      "```usage\ngit log [--oneline]\n```\n",
      "good.md");
  const fd::UsageReport ok = fd::check_usages({good}, {"tool", "git"}, help);
  EXPECT_TRUE(ok.failures.empty()) << joined(ok.failures);
  EXPECT_EQ(ok.blocks, 2u);
  EXPECT_EQ(ok.synopses, 3u);
  EXPECT_EQ(ok.commands, (std::set<std::string>{"tool", "git add", "git log"}));

  const fd::Doc stale = fd::parse_doc(
      "# stale\n\n```usage\ntool FILE [--out F] --bogus\n```\n\n| `--flag` | a flag |\n\n"
      "```usage\ngit [--all]\nnope --x\n```\n",
      "stale.md");
  const fd::UsageReport bad = fd::check_usages({stale}, {"tool", "git"}, help);
  const std::vector<std::string>& f = bad.failures;
  EXPECT_TRUE(has(f, "stale.md:4: `tool FILE [--out F] --bogus`: --bogus is not an option"))
      << joined(f);
  EXPECT_TRUE(has(f, "stale.md:4:", "requires --out")) << joined(f);
  EXPECT_TRUE(has(f, "stale.md:4: `tool --help` lists --center", "no `--option` code span"))
      << joined(f);
  EXPECT_TRUE(has(f, "stale.md:10: `git [--all]`", "has commands")) << joined(f);
  EXPECT_TRUE(has(f, "stale.md:11: `nope --help` cannot be run")) << joined(f);
  EXPECT_TRUE(has(f, "`git add` has no ```usage synopsis")) << joined(f);
  EXPECT_TRUE(has(f, "`git log` has no ```usage synopsis")) << joined(f);
  EXPECT_EQ(f.size(), 7u) << joined(
      f);  // --flag is in the table (a code span); --help needs no mention
}
