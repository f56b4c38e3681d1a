// fms: the vehicle host. Dispatches to one subcommand per file (see commands.def).
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include "fms/commands.h"

namespace {

struct Command {
  const char* name;
  int (*run)(const std::vector<std::string>&);
  const char* summary;
};

#define FMS_COMMAND(name, summary) {#name, fms::cmd_##name, summary},
const Command kCommands[] = {
#include "fms/commands.def"
    {nullptr, nullptr, nullptr},
};
#undef FMS_COMMAND

void print_usage(std::FILE* out) {
  std::fprintf(out, "usage: fms COMMAND [ARGS...]\n\ncommands:\n");
  for (const Command* c = kCommands; c->name; ++c)
    std::fprintf(out, "  %-8s %s\n", c->name, c->summary);
  std::fprintf(out, "\n'fms COMMAND --help' describes one command.\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    print_usage(stderr);
    return fms::kExitUsage;
  }
  if (!std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") ||
      !std::strcmp(argv[1], "help")) {
    print_usage(stdout);
    return fms::kExitOk;
  }
  for (const Command* c = kCommands; c->name; ++c) {
    if (std::strcmp(argv[1], c->name) != 0) continue;
    try {
      return c->run(std::vector<std::string>(argv + 2, argv + argc));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "fms %s: error: %s\n", c->name, e.what());
      return fms::kExitUsage;
    }
  }
  std::fprintf(stderr, "fms: unknown command '%s'\n\n", argv[1]);
  print_usage(stderr);
  return fms::kExitUsage;
}
