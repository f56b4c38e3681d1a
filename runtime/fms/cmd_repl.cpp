// fms repl: the operator console (docs/operator-guide.md). In-process, over a simulated world
// of its own, or `--connect HOST:PORT --key FILE` to a world `fms serve` hosts: the same
// commands and the same output. Interactive at a terminal (readline), else one result per line
// from standard input or --script.
#include <signal.h>
#include <unistd.h>

#include <cstdio>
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

const char* kReplUsage =
    "usage: fms repl [--connect HOST:PORT --key FILE [--telemetry-only]] [--script FILE]\n"
    "                [--json] [--keep-going] [--speed X] [--vehicle FILE] [--history FILE]\n"
    "\n"
    "The operator console. By default over a simulated world in this process with one\n"
    "vehicle, uav1, standing at the origin; with --connect, over the authenticated link to a\n"
    "world hosted by `fms serve` (docs/link.md). 'help' lists the commands.\n"
    "\n"
    "  --connect HOST:PORT  the server; --key FILE is the link's key (mode 0600)\n"
    "  --telemetry-only     do not ask for command authority ('take' takes it later)\n"
    "  --script FILE        read commands from FILE (default: the terminal, or standard input\n"
    "                       when it is not a terminal); one line of output per result\n"
    "  --json               one JSON object per result\n"
    "  --keep-going         a script runs on after a failed command (exit status still 1)\n"
    "  --speed X            in-process: the world flies at real time x X (default 1; 0: as\n"
    "                       fast as it computes)\n"
    "  --vehicle FILE       in-process: the vehicle profile (docs/vehicle-profile.md)\n"
    "  --history FILE       interactive history (default ~/.fms_history)\n"
    "\n"
    "exit status: 0 every command succeeded, 1 a command failed, 2 usage or I/O error\n";

int usage_error(const std::string& why) {
  std::fprintf(stderr, "fms repl: %s\n\n%s", why.c_str(), kReplUsage);
  return kExitUsage;
}

}  // namespace

int cmd_repl(const std::vector<std::string>& args) {
  std::string script, vehicle_file, history;
  console::LinkArgs link_args;
  bool json = false, keep_going = false, telemetry_only = false;
  double speed = 1.0;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    const bool has_value = i + 1 < args.size();
    std::string bad;
    if (console::parse_link_option(args, i, console::kConnectOption | console::kKeyOption,
                                   link_args, bad)) {
      if (!bad.empty()) return usage_error(bad);
    } else if (a == "--help" || a == "-h") {
      std::fputs(kReplUsage, stdout);
      return kExitOk;
    } else if (a == "--json") {
      json = true;
    } else if (a == "--keep-going") {
      keep_going = true;
    } else if (a == "--telemetry-only") {
      telemetry_only = true;
    } else if (has_value && (a == "--script" || a == "--vehicle" || a == "--history")) {
      (a == "--script" ? script : a == "--vehicle" ? vehicle_file : history) = args[++i];
    } else if (a == "--speed" && has_value) {
      try {
        speed = std::stod(args[++i]);
      } catch (const std::exception&) {
        return usage_error("--speed wants a number");
      }
      if (!(speed >= 0)) return usage_error("--speed must be 0 or more");
    } else {
      return usage_error("unknown argument '" + a + "'");
    }
  }
  const bool remote = !link_args.host.empty();
  if (remote != !link_args.key_file.empty()) return usage_error("--connect and --key go together");

  std::ifstream script_in;
  if (!script.empty()) {
    script_in.open(script);
    if (!script_in) return usage_error("cannot read " + script);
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
    profile::VehicleProfile profile;
    if (!vehicle_file.empty()) {
      profile::ProfileResult p = profile::load_profile(vehicle_file);
      if (!p.ok) {
        std::fprintf(stderr, "%s\n", p.error.c_str());
        return p.io_error ? kExitUsage : kExitRejected;
      }
      profile = p.profile;
    }
    host = std::make_unique<host::VehicleHost>();
    host::VehicleSpec spec;
    spec.name = "uav1";
    spec.profile = profile;
    host->add_vehicle(std::move(spec));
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

}  // namespace fms
