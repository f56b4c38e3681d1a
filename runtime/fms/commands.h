// The fms vehicle host's subcommands, declared from commands.def.
#pragma once

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "profile/vehicle_profile.h"

namespace fms {

// Exit codes shared by every tool (ARCHITECTURE.md): 0 ok, 1 input rejected, 2 usage or I/O.
inline constexpr int kExitOk = 0;
inline constexpr int kExitRejected = 1;
inline constexpr int kExitUsage = 2;

// True when the arguments ask for the usage text (--help or -h anywhere).
inline bool asks_for_help(const std::vector<std::string>& args) {
  for (const std::string& a : args)
    if (a == "--help" || a == "-h") return true;
  return false;
}

// The profile --vehicle FILE names (the built-in one for an empty name). A file that cannot be
// read or is refused is said on stderr, and *exit_status tells which (kExitUsage, kExitRejected).
inline std::optional<profile::VehicleProfile> vehicle_profile(const std::string& file,
                                                              int* exit_status) {
  if (file.empty()) return profile::VehicleProfile{};
  profile::ProfileResult p = profile::load_profile(file);
  if (!p.ok) {
    std::fprintf(stderr, "%s\n", p.error.c_str());
    *exit_status = p.io_error ? kExitUsage : kExitRejected;
    return std::nullopt;
  }
  return p.profile;
}

#define FMS_COMMAND(name, summary) int cmd_##name(const std::vector<std::string>& args);
#include "fms/commands.def"
#undef FMS_COMMAND

}  // namespace fms
