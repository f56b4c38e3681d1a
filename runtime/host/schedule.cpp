#include "host/schedule.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <utility>

#include "compiler/compiler.h"

namespace fms::host {

Result<ScheduledCommand> parse_scheduled_command(const std::string& spec) {
  const std::size_t comma = spec.find(',');
  if (comma == std::string::npos) return fail("'" + spec + "' is not T,[V:]ACTION");
  const std::string t = spec.substr(0, comma);
  ScheduledCommand c;
  std::size_t used = 0;
  try {
    c.t = std::stod(t, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (t.empty() || used != t.size() || !std::isfinite(c.t) || c.t < 0)
    return fail("T must be a time >= 0 s, not '" + t + "'");
  std::string rest = spec.substr(comma + 1);
  if (const std::size_t colon = rest.find(':');
      colon != std::string::npos && colon > 0 && rest.find_first_not_of("0123456789") == colon) {
    c.vehicle = std::stoul(rest.substr(0, colon));
    rest = rest.substr(colon + 1);
  }
  const std::size_t colon = rest.find(':');
  c.action = rest.substr(0, colon);
  if (colon != std::string::npos) c.vcl = rest.substr(colon + 1);
  const bool vcl_action = c.action == "append" || c.action == "next" || c.action == "replace";
  const bool plain = c.action == "pause" || c.action == "resume" || c.action == "abort";
  if (!(vcl_action && !c.vcl.empty()) && !(plain && colon == std::string::npos))
    return fail("unknown action '" + rest +
                "' (pause, resume, abort, append:VCL, next:VCL, replace:VCL)");
  // ';' separates statements in VCL, so one argument can carry several commands.
  return c;
}

CommandSchedule::CommandSchedule(std::vector<ScheduledCommand> commands, std::FILE* echo,
                                 std::FILE* err, std::string who)
    : commands_(std::move(commands)), echo_(echo), err_(err), who_(std::move(who)) {}

void CommandSchedule::before_tick(VehicleHost& host, double t) {
  for (ScheduledCommand& c : commands_) {
    if (c.done || t < c.t) continue;
    c.done = true;
    if (!run(c, host)) rejected_ = true;
  }
}

bool CommandSchedule::pending() const {
  return std::any_of(commands_.begin(), commands_.end(),
                     [](const ScheduledCommand& c) { return !c.done; });
}

bool CommandSchedule::pending_for(std::size_t vehicle) const {
  return std::any_of(commands_.begin(), commands_.end(),
                     [&](const ScheduledCommand& c) { return !c.done && c.vehicle == vehicle; });
}

bool CommandSchedule::run(const ScheduledCommand& c, VehicleHost& host) {
  if (echo_ != nullptr)
    std::fprintf(echo_, "          --at %.2f s, vehicle %zu: %s%s%s\n", c.t, c.vehicle,
                 c.action.c_str(), c.vcl.empty() ? "" : ": ", c.vcl.c_str());
  if (c.action == "pause") {
    host.pause(c.vehicle);
  } else if (c.action == "resume") {
    host.resume(c.vehicle);
  } else if (c.action == "abort") {
    host.abort(c.vehicle);
  } else {
    const vm::Placement placement = c.action == "append" ? vm::Placement::kAppend
                                    : c.action == "next" ? vm::Placement::kInsertNext
                                                         : vm::Placement::kReplaceRest;
    // Named as the console names its fragments: "fragment 1 at t=30 s".
    const std::string name = compiler::fragment_name(++fragments_, c.t);
    const CommandResult r = host.submit_vcl(c.vehicle, c.vcl, placement, name);
    for (const compiler::Diagnostic& d : r.diagnostics)
      std::fprintf(err_, "%s\n", compiler::format_diagnostic(d, c.vcl).c_str());
    if (!r.ok) {
      std::fprintf(err_, "%s: %s\n", who_.c_str(), r.error.c_str());
      return false;
    }
  }
  return true;
}

}  // namespace fms::host
