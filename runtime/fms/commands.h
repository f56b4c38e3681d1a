// The fms vehicle host's subcommands, declared from commands.def.
#pragma once

#include <string>
#include <vector>

namespace fms {

// Exit codes shared by every tool (ARCHITECTURE.md): 0 ok, 1 input rejected, 2 usage or I/O.
inline constexpr int kExitOk = 0;
inline constexpr int kExitRejected = 1;
inline constexpr int kExitUsage = 2;

#define FMS_COMMAND(name, summary) int cmd_##name(const std::vector<std::string>& args);
#include "fms/commands.def"
#undef FMS_COMMAND

}  // namespace fms
