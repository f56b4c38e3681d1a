// The tools' command lines (vclc, every fms subcommand): each option declared once with CLI11,
// with its type, its check and its help, and from those declarations the --help of every
// (sub)command, in one style, and usage errors in one wording with exit status 2.
//
//   CLI::App app{"what it does", "vclc"};
//   cli::style(app, "exit status: ...");       // before adding options and subcommands
//   app.add_option("--seed", seed, "simulator seed")->transform(cli::kNonNegativeInteger);
//   return cli::run(app, args, [&] { return fly(options); });
#pragma once

#include <CLI/CLI.hpp>

#include <cstdio>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace fms::cli {

// Exit codes shared by every tool (ARCHITECTURE.md): 0 ok, 1 input rejected, 2 usage or I/O.
inline constexpr int kExitOk = 0;
inline constexpr int kExitRejected = 1;
inline constexpr int kExitUsage = 2;

// Gives `app` the tools' help layout (usage line, wrapped description, options with their
// values and defaults, commands, footer) and -h/--help; subcommands added later inherit it.
void style(CLI::App& app, const std::string& footer = "");

// Parses `args` (without the program's name) into `app`, then calls `then`. --help prints the
// help of the (sub)command it follows on standard output and returns kExitOk; a usage error
// (from the parse, or a CLI::ParseError thrown by `then` for options that do not fit together)
// is printed as "NAME: error: WHAT" and "run 'NAME --help' for the options" on standard error,
// NAME the (sub)command it belongs to, and returns kExitUsage. Otherwise returns what `then`
// returns.
int run(CLI::App& app, const std::vector<std::string>& args, const std::function<int()>& then);
std::vector<std::string> arguments(int argc, char** argv);  // argv[1..]

// --json promises one JSON object on standard output, failure included: when `args` hold
// --json, an error that ends the command before it printed its own object is also written
// there as {"ok": false, "command", "error", "kind"}, kind "usage" (a usage error, exit 2) or
// "error" (the command failed). run() does it for usage errors; a tool's last-resort handler
// calls it for the rest.
bool asks_for_json(const std::vector<std::string>& args);
void print_json_error(const std::vector<std::string>& args, const std::string& command,
                      const std::string& error, const std::string& kind);

// The (sub)command the parse arrived at, as typed: "fms peg search".
std::string command_name(const CLI::App& app);

// A usage error found after the parse: "OPTION: WHY", reported as run() reports a parse error.
[[noreturn]] void usage_error(const std::string& option, const std::string& why);
[[noreturn]] void usage_error(const std::string& why);  // a message that names its option

// Checks of option values, each named in the error it gives ("--seed: ..."). The integer ones
// go in ->transform(), as they also write the value as digits ("1e3" converts as 1000).
extern const CLI::Validator kFinite;              // a finite number (not nan, not inf)
extern const CLI::Validator kPositive;            // a finite number > 0
extern const CLI::Validator kNonNegative;         // a finite number >= 0
extern const CLI::Validator kNonNegativeInteger;  // an integer >= 0 (seeds, counts)
// An integer in lo..hi.
CLI::Validator integer_in(long long lo, long long hi);
// One of `words` ("on|off").
CLI::Validator one_of(const std::vector<std::string>& words);
// FORM, a comma-separated list of min..max finite numbers ("N,E[,G]").
CLI::Validator number_list(std::size_t min, std::size_t max, const std::string& form);
// The numbers of a list number_list() accepted.
std::vector<double> numbers(const std::string& list);

// An output option's file: "-" is standard output.
inline bool is_stdout(const std::string& path) {
  return path == "-";
}
// A command's output options as typed, {name, file} ({"--svg", "-"}): at most one may be "-",
// and none when --json (`json`) holds standard output for its object; otherwise a usage error
// naming them ("--svg and --log both write standard output (-); one may"). True when one is
// "-": the command's own text then goes to standard error.
bool takes_stdout(const std::vector<std::pair<std::string, std::string>>& outputs, bool json);
// True when `stream` is a terminal (a progress line that redraws itself with '\r' goes only
// there; a log gets plain lines or nothing).
bool is_terminal(std::FILE* stream);

}  // namespace fms::cli
