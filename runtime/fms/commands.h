// The fms vehicle host's subcommands, declared from commands.def.
#pragma once

#include <cstdio>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "cli/cli.h"
#include "profile/vehicle_profile.h"

namespace fms {

// Exit codes shared by every tool (ARCHITECTURE.md): 0 ok, 1 input rejected, 2 usage or I/O.
using cli::kExitOk;
using cli::kExitRejected;
using cli::kExitUsage;

// The command line as typed ("fms peg search --grid 10 ..."), for files that record how they
// were made; main() sets it.
inline std::string& typed_command() {
  static std::string line;
  return line;
}

// What runs a subcommand once its command line is parsed; returns the exit status.
using Runner = std::function<int()>;

// --vehicle FILE, as fms fly and fms plan declare it.
inline void add_vehicle_option(CLI::App& app, std::string& file) {
  app.add_option("--vehicle", file,
                 "vehicle profile (JSON; default: the built-in small helicopter)")
      ->type_name("FILE");
}

// The profile --vehicle FILE names (the built-in one for an empty name). A file that cannot be
// read or is refused is said on stderr, and *exit_status tells which (kExitUsage, kExitRejected).
inline std::optional<profile::VehicleProfile> vehicle_profile(const std::string& file,
                                                              int* exit_status) {
  if (file.empty()) return profile::VehicleProfile{};
  Result<profile::VehicleProfile> p = profile::load_profile(file);
  if (!p) {
    std::fprintf(stderr, "%s\n", p.error().text().c_str());
    *exit_status = p.error().io() ? kExitUsage : kExitRejected;
    return std::nullopt;
  }
  return std::move(*p);
}

// Each subcommand declares its options (and sub-subcommands) on `app` and returns its runner.
#define FMS_COMMAND(name, summary) Runner declare_##name(CLI::App& app);
#include "fms/commands.def"
#undef FMS_COMMAND

}  // namespace fms
