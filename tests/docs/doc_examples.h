// The executable documentation: the shell examples of README.md and docs/*.md, read from the
// Markdown, run, and their output compared with what the doc shows, as Rust's doctests and
// Python's doctest do. The format and the masking rule are stated in README.md ("Examples in
// the docs run"); this header is the one place that implements them.
//
//   ```console [WORDS]   commands ("$ " lines, "\" continues one) and the output each prints
//   ```sh [WORDS]        commands only: each must exit with its status, output not compared
//   ```usage             a synopsis (FILE, [--opt]): not run; checked against the command's
//                        --help (check_usages: its options exist, the required ones shown)
//   WORDS: illustration (WHY)   not run; counted and listed with its reason
//          mask-figures         a session flown in real time: decimals, percentages and
//                               headings compared as '#' (the console goldens' mask)
//   masks:  "..." alone on a line matches any lines (none too); "[..]" any text in a line
//   "$ CMD  # exit N": CMD must exit with N (default 0); "$ CMD &" runs in the background
//   "$ cat NAME" with lines after it, NAME not there: writes NAME with those lines first
//   "$ fms repl ..." followed by "fms ...> TYPED" lines: a console session, each TYPED line
//   run by the console on the real host in this process, prompt and answer compared
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace fms::docs {

// One fenced block, or one shell-looking indented block (which is a problem: see problems).
struct Block {
  std::string file;                // as named in messages: "docs/vcl.md"
  int line = 0;                    // the opening fence's line, 1-based
  std::string lang;                // the info string's first word ("console", "sh", "json", "")
  std::vector<std::string> words;  // the rest of the info string, split on blanks
  std::vector<std::string> body;   // the lines inside the fences
  std::string reason;              // "illustration (WHY)": WHY
  bool illustration = false;
  bool mask_figures = false;
};

struct Command {
  int line = 0;           // in the doc, 1-based
  std::string text;       // without "$ ", continuations joined, "&" removed
  int expect_status = 0;  // from a trailing "# exit N"
  bool background = false;
  bool heredoc = false;               // "$ cat NAME" that writes NAME from its shown lines
  std::vector<std::string> expected;  // the lines shown after it
};

// A block the test runs, split into its commands; or a console session (session = true),
// whose commands are the typed lines after the prompts.
struct Example {
  Block block;
  std::vector<Command> commands;
  bool compare_output = true;  // console: yes; sh: no
  bool session = false;
  std::string session_command;  // "$ fms repl --speed 20"
};

// What one Markdown text holds: the examples to run, the illustrations, the usage synopses,
// the blocks other tests check (```json link-*: LinkDoc in console_doc_test), and problems:
// a shell-looking block not marked as one of these, a command without an exit status the
// format allows, an illustration without its reason.
struct Doc {
  std::string file;
  std::vector<Example> examples;
  std::vector<Block> illustrations;
  std::vector<Block> usages;
  int other_checked = 0;  // json link-request / link-reply / link-telemetry
  // The options the text outside code blocks names: each code span that opens with one
  // ("`--lua-dir DIR`", a table's "| `--wind N,E[,G]` |"): "--lua-dir", "--wind".
  std::vector<std::string> named_options;
  std::vector<std::string> problems;  // "docs/x.md:12: ..."
};
Doc parse_doc(const std::string& text, const std::string& file);

// The masking rule. `pattern` is a doc's line, `got` what the command printed.
std::string mask_figures(const std::string& s);
bool line_matches(const std::string& pattern, const std::string& got, bool figures);
// Expected lines (with "..." lines) against the lines printed; true when they match. Else
// `diff` is a unified-diff-like view: "  " matched, "- " the doc's line, "+ " printed.
bool lines_match(const std::vector<std::string>& expected, const std::vector<std::string>& got,
                 bool figures, std::string& diff);

// Where examples run: a scratch directory holding links to the repository's top-level
// entries (and `build` to the build tree under test), `fms` and `vclc` on PATH.
struct Setup {
  std::string source_dir;                    // the repository
  std::string binary_dir;                    // its build tree: `build` in the scratch directory
  std::map<std::string, std::string> tools;  // name on PATH -> executable
  std::string scratch;                       // made by make_scratch
  int timeout_s = 120;                       // per command
};
void make_scratch(Setup& setup, const std::string& name);
void remove_scratch(const Setup& setup);

struct Outcome {
  int status = -1;  // exit status, -1 died or timed out
  bool timed_out = false;
  std::string output;  // stdout and stderr together, as they came (both line-buffered)
};
// Runs `command` with bash in the scratch directory, stdin from /dev/null.
Outcome run_shell(const Setup& setup, const std::string& command);

// Runs one example's commands in order; returns the failures, each starting with the doc's
// file:line and naming the command. `cache`: output of commands already run in this doc (the
// same line again is not run twice: the flights are reproducible).
std::vector<std::string> run_example(const Setup& setup, const Example& example,
                                     std::map<std::string, Outcome>& cache);

// A console session run in-process (repl_session.cpp): what it produced, in the doc's
// form (the command line, then each prompt and typed line and the console's answer).
std::string run_console_session(const Example& example, std::string& error);

std::vector<std::string> split_lines(const std::string& text);

// ---- ```usage synopses against the generated --help (README.md, "Examples in the docs run")

// The options a text names ("[-o OUT] [--emit plan|wpl]": "-o", "--emit").
std::vector<std::string> options_in(const std::string& text);

// What `CMD --help` prints (CLI11's format), read back.
struct Help {
  std::vector<std::vector<std::string>> options;  // each option's names: {"--centre", "--center"}
  std::vector<std::string> required;  // options its "usage:" line shows outside brackets
  std::vector<std::string> commands;  // its "commands:" section: the subcommands' names
  bool has(const std::string& option) const;
};
Help parse_help(const std::string& text);

// One synopsis of a ```usage block: a line starting with the program, with the indented lines
// after it (its continuation); a "# comment" is not part of it.
struct Synopsis {
  std::string file;
  int line = 0;
  std::string text;                         // joined, comment removed
  std::vector<std::string> words;           // split on blanks
  std::vector<std::string> options;         // the options it names, "-o", "--emit"
  std::vector<std::string> shown_required;  // those outside [...]
};
std::vector<Synopsis> synopses_of(const Block& usage);

// `help("fms peg eval")`: what "fms peg eval --help" prints; nullopt when it cannot be run.
using HelpSource = std::function<std::optional<std::string>(const std::string& command)>;

struct UsageReport {
  std::size_t blocks = 0, synopses = 0;
  std::set<std::string> commands;     // the commands the synopses are of: "fms peg eval"
  std::vector<std::string> failures;  // each opens with the doc's file:line (or file)
};
// The rule: each synopsis is of the command its leading words name (the program, then words
// its --help lists as commands); every option it names is one that command's --help lists, and
// every option the help's usage line requires is shown outside brackets. A doc showing a
// command's synopsis names each of the help's options (but --help): in a synopsis of that
// command, or a code span of its text that opens with the option (an options table's row). Every
// command under `roots` without subcommands of its own has a synopsis in some doc.
UsageReport check_usages(const std::vector<Doc>& docs, const std::vector<std::string>& roots,
                         const HelpSource& help);

}  // namespace fms::docs
