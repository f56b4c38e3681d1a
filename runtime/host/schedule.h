// Commands handed to vehicles at simulated times, as an operator's console would hand them:
// fms fly --at T,[V:]ACTION (docs/operator-guide.md). The schedule is a host observer: each
// command goes to its vehicle at the start of the first tick at or after its time, and a run
// that stops when done waits for the ones still to come.
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>
#include <vector>

#include "host/host.h"
#include "result/result.h"

namespace fms::host {

// One --at command: at simulated time t, for vehicle `vehicle`, pause | resume | abort, or
// append | next | replace with its VCL (';' separates statements, so one carries several).
struct ScheduledCommand {
  double t = 0;
  std::size_t vehicle = 0;
  std::string action;  // pause | resume | abort | append | next | replace
  std::string vcl;
  bool done = false;
};

// T,[V:]ACTION ("3,1:append:Hover 2 sec"), or why it is not one ("T must be a time >= 0 s, not
// 'x'", "unknown action 'hop' (pause, resume, abort, append:VCL, next:VCL, replace:VCL)").
Result<ScheduledCommand> parse_scheduled_command(const std::string& spec);

class CommandSchedule : public Observer {
 public:
  // `echo`: where each command is said as it is handed over ("          --at 3.00 s, vehicle
  // 0: pause"), nullptr for nowhere; `err`: a rejected fragment's diagnostics and
  // "WHO: ERROR".
  CommandSchedule(std::vector<ScheduledCommand> commands, std::FILE* echo, std::FILE* err,
                  std::string who);
  void before_tick(VehicleHost& host, double t) override;
  bool pending() const override;
  // A command for `vehicle` is still to come.
  bool pending_for(std::size_t vehicle) const;
  // A fragment's VCL was rejected (it changed nothing).
  bool rejected() const { return rejected_; }

 private:
  // False if its VCL was rejected (it then changes nothing, and its diagnostics are printed).
  bool run(const ScheduledCommand& c, VehicleHost& host);

  std::vector<ScheduledCommand> commands_;
  std::size_t fragments_ = 0;  // the VCL fragments handed over so far, to number them
  std::FILE* echo_;
  std::FILE* err_;
  std::string who_;
  bool rejected_ = false;
};

}  // namespace fms::host
