// fms repl: the operator console (docs/operator-guide.md). In-process, over a simulated world
// of its own, or `--connect HOST:PORT --key FILE` to a world `fms serve` hosts: the same
// commands and the same output. Interactive at a terminal (readline), else one result per line
// from standard input or --script.
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "console/console.h"
#include "console/service.h"
#include "fms/commands.h"
#include "host/host.h"
#include "profile/vehicle_profile.h"

namespace fms {

namespace {

constexpr const char* kReplDescription =
    "The operator console. By default over a simulated world in this process with one vehicle, "
    "uav1, standing at the origin; with --connect, over the authenticated link to a world hosted "
    "by `fms serve` (docs/link.md). 'help' lists the commands."
    " Exit status: 0 every command succeeded, 1 a command failed, 2 usage or I/O error.";

struct Options {
  std::string script, vehicle_file, history;
  console::LinkArgs link_args;
  bool json = false, keep_going = false, telemetry_only = false;
  double speed = 1.0;
};

int repl(const Options& o) {
  const std::string& script = o.script;
  const std::string& vehicle_file = o.vehicle_file;
  const std::string& history = o.history;
  const console::LinkArgs& link_args = o.link_args;
  const bool json = o.json, keep_going = o.keep_going, telemetry_only = o.telemetry_only;
  const double speed = o.speed;
  const bool remote = !link_args.host.empty();
  if (remote != !link_args.key_file.empty())
    cli::usage_error(remote ? "--connect" : "--key", "--connect and --key go together");

  std::ifstream script_in;
  if (!script.empty()) {
    script_in.open(script);
    if (!script_in) {
      std::fprintf(stderr, "fms repl: error: cannot read %s: %s\n", script.c_str(),
                   std::strerror(errno));
      return kExitUsage;
    }
  }
  const bool interactive = script.empty() && ::isatty(STDIN_FILENO);
  // Ctrl-C is the console's (it clears the line, cancels a wait, never ends the process): it
  // is blocked in every thread started from here on, and the console's thread takes it
  // (console::InterruptGuard).
  sigset_t interrupt;
  sigemptyset(&interrupt);
  sigaddset(&interrupt, SIGINT);
  pthread_sigmask(SIG_BLOCK, &interrupt, nullptr);

  std::unique_ptr<host::VehicleHost> host;
  std::unique_ptr<console::HostService> service;
  std::unique_ptr<console::Backend> backend;
  if (!remote) {
    int status = kExitOk;
    const std::optional<profile::VehicleProfile> profile = vehicle_profile(vehicle_file, &status);
    if (!profile) return status;
    host = std::make_unique<host::VehicleHost>();
    host::VehicleSpec spec;
    spec.name = "uav1";
    spec.profile = *profile;
    if (const Result<std::size_t> added = host->add_vehicle(std::move(spec)); !added) {
      std::fprintf(stderr, "fms repl: %s\n", added.error().text().c_str());
      return kExitRejected;
    }
    console::ServiceOptions so;
    so.speed = speed;
    service = std::make_unique<console::HostService>(*host, so);
    backend = console::local_backend(*service);
  } else {
    try {
      backend = console::connect(link_args, !telemetry_only);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "fms repl: %s\n", e.what());
      return kExitUsage;
    }
    const nlohmann::json who = backend->call({{"op", "status"}});
    (void)who;
  }

  console::ConsoleOptions co;
  co.json = json;
  co.keep_going = keep_going;
  if (interactive) {
    co.history_file = history;
    if (co.history_file.empty())
      if (const char* home = std::getenv("HOME"))
        co.history_file = std::string(home) + "/.fms_history";
  }
  int status = kExitOk;
  {
    console::Console console(*backend, co);
    if (interactive) {
      std::fprintf(stderr, "fms repl: %s; 'help' lists the commands, 'quit' leaves\n",
                   backend->where().c_str());
      status = console.run_interactive();
    } else {
      status = console.run_script(script.empty() ? std::cin : script_in);
    }
  }
  backend->close();
  backend.reset();
  service.reset();  // stops the world before the host goes
  return status;
}

}  // namespace

Runner declare_repl(CLI::App& app) {
  auto o = std::make_shared<Options>();
  app.footer(kReplDescription);
  console::add_link_options(app, console::kConnectOption | console::kKeyOption, o->link_args);
  app.add_flag("--telemetry-only", o->telemetry_only,
               "do not ask for command authority ('take' takes it later)");
  app.add_option("--script", o->script,
                 "read commands from FILE (default: the terminal, or standard input when it is "
                 "not a terminal); one line of output per result")
      ->type_name("FILE");
  app.add_flag("--json", o->json, "one JSON object per result");
  app.add_flag("--keep-going", o->keep_going,
               "a script runs on after a failed command (exit status still 1)");
  app.add_option("--speed", o->speed,
                 "in-process: the world flies at real time x X (0: as fast as it computes)")
      ->type_name("X")
      ->check(cli::kNonNegative)
      ->capture_default_str();
  app.add_option("--vehicle", o->vehicle_file,
                 "in-process: the vehicle profile (docs/vehicle-profile.md)")
      ->type_name("FILE");
  app.add_option("--history", o->history, "interactive history (default ~/.fms_history)")
      ->type_name("FILE");
  return [o] { return repl(*o); };
}

}  // namespace fms
