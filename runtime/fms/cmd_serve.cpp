// fms serve: the vehicle host behind the authenticated link (docs/link.md). Consoles connect
// with `fms repl --connect HOST:PORT --key FILE`; one commands at a time, the others watch.
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "compiler/loader/loader.h"
#include "console/console.h"
#include "console/service.h"
#include "fms/commands.h"
#include "host/host.h"
#include "link/key.h"
#include "link/server.h"
#include "mavlink/endpoint.h"
#include "profile/vehicle_profile.h"
#include "station/station.h"

namespace fms {

namespace {

constexpr const char* kServeDescription =
    "Hosts simulated vehicles and serves them to operator consoles over TCP, every frame "
    "authenticated with HMAC-SHA256 under the key in FILE (docs/link.md). Prints the address it "
    "listens on, then logs connections, refusals and failsafes on standard error. Runs until "
    "interrupted (Ctrl-C, SIGTERM)."
    " Exit status: 0 stopped by a signal, 1 a mission was rejected, 2 usage or I/O error.";

struct Options {
  std::string bind = "127.0.0.1", vehicle_file;
  console::LinkArgs link_args;
  std::vector<std::string> missions;
  double speed = 1.0, land_after = 30;
  bool new_key = false;
  std::string mavlink;  // udp:HOST:PORT or tcp:HOST:PORT (docs/mavlink.md); empty: none
  std::string http;     // the web station's ADDR:PORT (docs/station.md); empty: none
  std::string mavlink_signing = "off";  // off, sign or require (docs/mavlink.md, "Signing")
};

void log_line(const std::string& line) {
  const std::time_t now = std::time(nullptr);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%H:%M:%S", std::gmtime(&now));
  std::fprintf(stderr, "%s %s\n", stamp, line.c_str());
}

int serve(const Options& o) {
  const std::string& bind = o.bind;
  const std::string& vehicle_file = o.vehicle_file;
  const console::LinkArgs& link_args = o.link_args;
  const std::vector<std::string>& missions = o.missions;
  const double speed = o.speed, land_after = o.land_after;
  const bool new_key = o.new_key;
  const std::string& key_file = link_args.key_file;

  link::ServerOptions so;
  try {
    so.key = new_key ? link::write_new_key(key_file) : link::load_key(key_file);
  } catch (const link::KeyError& e) {
    std::fprintf(stderr, "fms serve: %s\n", e.what());
    return kExitUsage;
  }
  int status = kExitOk;
  const std::optional<profile::VehicleProfile> vehicle = vehicle_profile(vehicle_file, &status);
  if (!vehicle) return status;
  const profile::VehicleProfile& profile = *vehicle;
  // Every mission is checked before anything flies.
  std::vector<host::VehicleSpec> specs;
  for (const std::string& path : missions) {
    loader::LoadedMission m = loader::load_mission_file(path, loader::LoadOptions(profile));
    if (!m.ok) {
      for (const std::string& line : m.messages()) std::fprintf(stderr, "%s\n", line.c_str());
      return m.io_error ? kExitUsage : kExitRejected;
    }
    host::VehicleSpec spec;
    spec.name = std::filesystem::path(path).stem().string();
    for (int n = 2; std::any_of(specs.begin(), specs.end(),
                                [&](const auto& s) { return s.name == spec.name; });
         ++n)
      spec.name = std::filesystem::path(path).stem().string() + "-" + std::to_string(n);
    spec.start = loader::default_start(m.program);
    spec.program = std::move(m.program);
    spec.profile = profile;
    specs.push_back(std::move(spec));
  }
  if (specs.empty()) {
    host::VehicleSpec spec;
    spec.name = "uav1";
    spec.profile = profile;
    specs.push_back(std::move(spec));
  }

  // Signals are taken by sigwait below; every thread started from here on blocks them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  host::VehicleHost host;
  for (host::VehicleSpec& s : specs) {
    if (const Result<std::size_t> added = host.add_vehicle(std::move(s)); !added) {
      std::fprintf(stderr, "fms serve: %s\n", added.error().text().c_str());
      return kExitRejected;
    }
  }
  console::ServiceOptions service_options;
  service_options.speed = speed;
  console::HostService service(host, service_options);
  so.bind = bind;
  so.port = link_args.port.value_or(0);
  so.failsafe_land_after_s = land_after;
  so.log = log_line;
  std::unique_ptr<link::Server> server;
  try {
    server = std::make_unique<link::Server>(service, so);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fms serve: %s\n", e.what());
    return kExitUsage;
  }
  std::printf("fms serve: listening on %s:%u\n", bind.c_str(), server->port());
  // The MAVLink door (docs/mavlink.md): the same service; each ground station is a party of
  // the link server's one command authority.
  std::unique_ptr<mavlink::Endpoint> mavlink_door;
  if (!o.mavlink.empty()) {
    mavlink::EndpointOptions mo;
    mo.address = *mavlink::parse_address(o.mavlink);  // checked when the option was parsed
    mo.home = profile.home;
    mo.profile = profile;
    mo.authority = server.get();
    mo.log = log_line;
    mo.signing = *mavlink::parse_signing_mode(o.mavlink_signing);  // checked when parsed
    mo.signing_key = mavlink::signing_key_for(so.key);
    try {
      mavlink_door = std::make_unique<mavlink::Endpoint>(service, mo);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "fms serve: %s\n", e.what());
      return kExitUsage;
    }
    std::printf("fms serve: mavlink %s (local port %u)\n", o.mavlink.c_str(),
                mavlink_door->local_port());
    if (mo.signing != mavlink::SigningMode::kOff)
      log_line("fms serve: mavlink signing " + std::string(mavlink::signing_mode_name(mo.signing)) +
               ": the key is SHA-256 of the key file's 64 hex digits (a ground station's "
               "passphrase; docs/mavlink.md, \"Signing\")");
    const bool loopback = mo.address.host.starts_with("127.") || mo.address.host == "localhost";
    if (mo.signing != mavlink::SigningMode::kRequire && !loopback)
      log_line("fms serve: warning: --mavlink " + o.mavlink +
               " is not a loopback address and signing is not required: anyone who can reach "
               "it can command the vehicles (--mavlink-signing require)");
  }
  // The web station (docs/station.md): the same service; each page a party of the link
  // server's one command authority; the log-in token derived from the link key.
  std::unique_ptr<station::Station> web;
  if (!o.http.empty()) {
    const station::HttpAddress at = *station::parse_http_address(o.http);  // checked when parsed
    station::StationOptions wo;
    wo.bind = at.bind;
    wo.port = at.port;
    wo.key = so.key;
    wo.profile = profile;
    wo.game = [&service] { return service.game_view(); };
    wo.log = log_line;
    try {
      web = std::make_unique<station::Station>(service, *server, wo);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "fms serve: %s\n", e.what());
      return kExitUsage;
    }
    std::printf("fms serve: station %s\n", web->login_url().c_str());
  }
  std::fflush(stdout);
  int signal = 0;
  sigwait(&stop_signals, &signal);
  log_line(std::string("fms serve: stopping (") + (signal == SIGINT ? "SIGINT" : "SIGTERM") + ")");
  if (web) web->stop();
  if (mavlink_door) {
    mavlink_door->stop();
    const mavlink::EndpointStats m = mavlink_door->stats();
    log_line("fms serve: mavlink: " + std::to_string(m.frames_sent) + " frames sent (" +
             std::to_string(m.frames_signed) + " signed), " + std::to_string(m.signed_accepted) +
             " signed frames verified; refused: unsigned " + std::to_string(m.refused_unsigned) +
             ", bad signature " + std::to_string(m.refused_bad_signature) + ", replayed " +
             std::to_string(m.refused_replayed) + ", signed with signing off " +
             std::to_string(m.refused_signed));
  }
  server->stop();
  return kExitOk;
}

// An option's check: the parser's error text, or none.
template <class Parse>
CLI::Validator parsed_by(Parse parse, const std::string& name) {
  return CLI::Validator(
      [parse](const std::string& text) {
        const auto r = parse(text);
        return r ? std::string() : r.error().text();
      },
      name);
}

}  // namespace

Runner declare_serve(CLI::App& app) {
  auto o = std::make_shared<Options>();
  app.footer(kServeDescription);
  console::add_link_options(app, console::kKeyOption | console::kPortOption, o->link_args);
  app.get_option("--key")->required();
  app.add_flag("--new-key", o->new_key,
               "write a new random key to FILE first (refuses to overwrite)");
  app.add_option("--bind", o->bind, "IPv4 address to listen on (127.0.0.1: loopback only)")
      ->type_name("ADDR")
      ->capture_default_str();
  app.add_option("--mission", o->missions,
                 "a vehicle flying this .vcl/.vclb from the start, named after the file "
                 "(repeatable); without any, one idle vehicle uav1 at the origin")
      ->type_name("FILE");
  app.add_option("--speed", o->speed, "the world flies at real time x X")
      ->type_name("X")
      ->check(cli::kNonNegative)
      ->capture_default_str();
  app.add_option("--vehicle", o->vehicle_file, "the vehicle profile (docs/vehicle-profile.md)")
      ->type_name("FILE");
  app.add_option("--mavlink", o->mavlink,
                 "also serve the vehicles to MAVLink ground stations: udp:HOST:PORT sends to a "
                 "station listening there (14550), tcp:HOST:PORT listens there (5760); "
                 "docs/mavlink.md")
      ->type_name("ADDR")
      ->check(parsed_by(mavlink::parse_address, "udp:HOST:PORT|tcp:HOST:PORT"));
  app.add_option("--mavlink-signing", o->mavlink_signing,
                 "MAVLink 2 message signing, the key made from the link key's: off; sign (every "
                 "frame sent signed, signed frames checked, unsigned ones taken); require "
                 "(unsigned frames refused too); docs/mavlink.md")
      ->type_name("MODE")
      ->check(parsed_by(mavlink::parse_signing_mode, "off|sign|require"))
      ->capture_default_str();
  app.add_option("--http", o->http,
                 "also serve the web station (docs/station.md) on ADDR:PORT (or PORT: on "
                 "127.0.0.1; 0: any free port) and print its log-in URL")
      ->type_name("ADDR:PORT")
      ->check(CLI::Validator(
          [](const std::string& text) {
            const auto a = station::parse_http_address(text);
            return a ? std::string() : a.error().text();
          },
          ""));  // the type name says ADDR:PORT
  app.add_option("--failsafe-land-after", o->land_after,
                 "after the commanding console's link is lost the vehicles hover; they land "
                 "after S seconds unless a console takes command")
      ->type_name("S")
      ->check(cli::kNonNegative)
      ->capture_default_str();
  return [o] { return serve(*o); };
}

}  // namespace fms
