// fms: the vehicle host. Dispatches to one subcommand per file (see commands.def); every
// command line is declared with CLI11 (cli/cli.h), which also writes each --help.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <string>
#include <utility>
#include <vector>

#include "fms/commands.h"

int main(int argc, char** argv) {
  CLI::App app{"", "fms"};
  fms::cli::style(app, "'fms COMMAND --help' describes one command.");
  std::vector<std::pair<CLI::App*, fms::Runner>> commands;
#define FMS_COMMAND(name, summary)                                  \
  {                                                                 \
    CLI::App* sub = app.add_subcommand(#name, summary)->footer(""); \
    commands.emplace_back(sub, fms::declare_##name(*sub));          \
  }
#include "fms/commands.def"
#undef FMS_COMMAND
  app.require_subcommand(1, 1);

  std::vector<std::string> args = fms::cli::arguments(argc, argv);
  if (args.empty()) {
    std::fputs(app.help().c_str(), stderr);
    return fms::kExitUsage;
  }
  if (args[0] == "help") args[0] = "--help";
  fms::typed_command() = "fms";
  for (const std::string& a : args) fms::typed_command() += " " + a;
  const bool known = std::any_of(commands.begin(), commands.end(),
                                 [&](const auto& c) { return c.first->get_name() == args[0]; });
  if (!known && args[0] != "--help" && args[0] != "-h") {
    std::fprintf(stderr, "fms: unknown command '%s'\n\n%s", args[0].c_str(), app.help().c_str());
    return fms::kExitUsage;
  }
  try {
    return fms::cli::run(app, args, [&] {
      for (const auto& [sub, run] : commands)
        if (sub->parsed()) return run();
      return fms::kExitUsage;
    });
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", fms::cli::command_name(app).c_str(), e.what());
    fms::cli::print_json_error(args, fms::cli::command_name(app), e.what(), "error");
    return fms::kExitUsage;
  }
}
