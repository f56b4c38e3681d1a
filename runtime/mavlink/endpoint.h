// The MAVLink door of `fms serve` (docs/mavlink.md): a UDP or TCP endpoint through which
// ground stations (QGroundControl, MAVProxy, MAVSDK, pymavlink) see and command the vehicles.
// It is one more front end of the command service behind the link (link::Service, which
// console::HostService implements): telemetry is built from the service's status snapshot, every
// command becomes one of the console's requests (console/commands.h) and its reply the
// COMMAND_ACK. One MAVLink system per vehicle, component autopilot.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "link/server.h"
#include "mavlink/frame.h"
#include "mavlink/signing.h"
#include "profile/vehicle_profile.h"
#include "result/result.h"

namespace fms::mavlink {

enum class Transport : std::uint8_t { kUdp, kTcp };

struct Address {
  Transport transport = Transport::kUdp;
  std::string host = "127.0.0.1";
  std::uint16_t port = 14550;
};

// "udp:HOST:PORT" (the vehicle sends to a ground station listening there) or "tcp:HOST:PORT"
// (the vehicle listens there, as SITL does on 5760); HOST an IPv4 address or a name, PORT
// 1..65535 (0 for tcp: any free port). The error names the text and what is wrong.
Result<Address> parse_address(std::string_view text);

// Messages a second of each stream (0: not sent).
struct Rates {
  double heartbeat_hz = 1;
  double sys_status_hz = 1;
  double extended_sys_state_hz = 1;
  double home_position_hz = 0.5;
  double global_position_hz = 5;
  double local_position_hz = 5;
  double vfr_hud_hz = 4;
  double attitude_hz = 10;
  double mission_current_hz = 1;
};

struct EndpointOptions {
  Address address;
  profile::Home home;  // the local NED frame's origin on the Earth (the vehicles' profile)
  std::uint8_t first_system_id = 1;  // vehicle i (in the service's order) is system first + i
  Rates rates;
  // Who else commands now, if anyone: a non-empty answer (e.g. "link 7 commands") refuses a
  // command that needs command authority with MAV_RESULT_NOT_IN_CONTROL and a STATUSTEXT saying
  // so. Empty function: nobody else ever commands.
  std::function<std::string()> commander_elsewhere;
  // The one command authority (docs/link.md, "Command authority"): each ground station that
  // sends a command needing it becomes a party (link::Server::open_party), takes command when
  // nobody commands, and is refused NOT_IN_CONTROL while another commands; its frames keep it
  // heard (a silent commander is lost, as a link is). Its listener's events become STATUSTEXT.
  // Null: commander_elsewhere decides.
  link::Server* authority = nullptr;
  // The vehicles' profile: an uploaded mission is exported with it for a download, as
  // `vclc --emit plan` does (its home is `home`).
  profile::VehicleProfile profile;
  std::function<void(const std::string&)> log;  // connections, refusals
  // Message signing (docs/mavlink.md, "Signing"; mavlink/signing.h): off, sign (every frame
  // sent signed, signed frames checked, unsigned ones taken) or require (unsigned refused too).
  SigningMode signing = SigningMode::kOff;
  SigningKey signing_key{};          // signing_key_for(the link key) in fms serve
  std::uint8_t signing_link_id = 0;  // the link id of the frames this endpoint signs
};

struct EndpointStats {
  ParserStats parser;             // every connection's parsers together
  std::uint64_t frames_sent = 0;  // frames written (to every peer)
  std::uint64_t commands = 0;     // COMMAND_LONG / COMMAND_INT for one of our systems
  std::uint64_t unsupported = 0;  // of which answered MAV_RESULT_UNSUPPORTED
  // Frames refused by signing (each logged, the first ten of a kind and then every hundredth):
  std::uint64_t refused_signed = 0;         // signed, with signing off: they cannot be checked
  std::uint64_t refused_unsigned = 0;       // unsigned, with signing required
  std::uint64_t refused_bad_signature = 0;  // the signature does not verify under our key
  std::uint64_t refused_replayed = 0;       // timestamp not after its stream's last, or too old
  std::uint64_t signed_accepted = 0;        // signed frames that verified
  std::uint64_t frames_signed = 0;          // frames sent signed (of frames_sent)
  std::uint64_t ignored_other = 0;          // frames for another system or of a message not handled
  std::uint64_t tcp_clients = 0;            // accepted so far
};

class Endpoint {
 public:
  // Opens the socket (throws std::runtime_error naming the address on failure) and serves on a
  // thread of its own at once.
  Endpoint(link::Service& service, EndpointOptions options);
  ~Endpoint();  // stop()
  Endpoint(const Endpoint&) = delete;
  Endpoint& operator=(const Endpoint&) = delete;

  // tcp: the port listened on; udp: the local port the vehicle sends from (the ground
  // station's replies arrive there).
  std::uint16_t local_port() const;
  void stop();  // idempotent
  EndpointStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fms::mavlink
