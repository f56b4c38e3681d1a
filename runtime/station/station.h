// The web station of `fms serve --http ADDR:PORT` (docs/station.md): the ground station page of
// the paper's Figure 3 served over HTTP, its live telemetry and the operator's commands over a
// WebSocket (civetweb). One more front end of the command service behind the link: every line
// the page sends is parsed by the console's own parser (console/commands.h) and handled by the
// same service; command authority is the link server's (one commander for every door); the
// events are the link server's telemetry. Log-in as Jupyter does: a token in the URL printed at
// start, derived from the link key, then a session cookie; the WebSocket checks the cookie and
// the Origin.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "link/frame.h"
#include "link/server.h"
#include "profile/vehicle_profile.h"
#include "result/result.h"

namespace fms::station {

struct StationOptions {
  std::string bind = "127.0.0.1";   // IPv4 address to listen on (loopback by default)
  std::uint16_t port = 0;           // 0: any free port; Station::port() tells which
  link::Key key{};                  // the link's key: the log-in token is derived from it
  profile::VehicleProfile profile;  // its home and geofence go to the page
  // The pursuit-evasion game for the status (console::HostService::game_view): null when there
  // is none. Empty: never a game.
  std::function<nlohmann::json()> game;
  double status_period_s = 0.1;              // the status to every page at 10 Hz
  std::size_t max_sessions = 32;             // WebSockets open at once; one more is answered 503
  std::size_t max_logins = 64;               // log-ins (cookies) kept; one more forgets the oldest
  std::size_t max_message_bytes = 4u << 20;  // from the page: a larger message closes the socket
  std::size_t max_queued_bytes = 8u << 20;   // to a page that does not read: then it is closed
  double idle_timeout_s = 30;  // a page from which nothing came for this long is closed
  std::function<void(const std::string&)> log;  // log-ins, sessions, refusals
};

struct StationStats {
  std::uint64_t logins = 0;            // right tokens
  std::uint64_t refused_token = 0;     // 403: wrong token
  std::uint64_t refused_no_login = 0;  // 401: no valid session cookie (pages and /ws)
  std::uint64_t refused_origin = 0;    // 403: /ws with a foreign or missing Origin
  std::uint64_t refused_full = 0;      // 503: max_sessions open
  std::uint64_t sessions = 0;          // WebSockets opened so far
  std::uint64_t messages = 0;          // messages from the pages
  std::uint64_t bad_messages = 0;      // of which answered with an error (malformed)
  std::uint64_t status_frames = 0;     // status messages written, all sessions together
  std::uint64_t status_skipped = 0;    // replaced by a newer one before the page took it
  std::size_t open = 0;                // WebSockets open now
};

// `fms serve --http`'s address: "ADDR:PORT" (ADDR an IPv4 address, PORT 0..65535, 0: any free
// port) or "PORT" alone (on loopback, 127.0.0.1). The error names the text and what is wrong.
struct HttpAddress {
  std::string bind = "127.0.0.1";
  std::uint16_t port = 0;
};
Result<HttpAddress> parse_http_address(std::string_view text);

// HMAC-SHA256(key, "fms station login") in hex: the log-in token of the station's URL.
std::string login_token(const link::Key& key);

class Station {
 public:
  // Listens (throws std::runtime_error naming the address on failure) and serves on threads of
  // its own at once. `service` and `server` must outlive the station (stop() it first).
  Station(link::Service& service, link::Server& server, StationOptions options);
  ~Station();  // stop()
  Station(const Station&) = delete;
  Station& operator=(const Station&) = delete;

  std::uint16_t port() const;
  // "http://ADDR:PORT/?token=T", the one-time log-in URL fms serve prints.
  std::string login_url() const;
  // Closes every session (a commanding one as a lost link) and stops serving; idempotent.
  void stop();
  StationStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fms::station
