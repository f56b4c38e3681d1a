// The link's command-line options, declared once for `fms repl` and `fms serve`.
#include <CLI/CLI.hpp>

#include <charconv>
#include <string>
#include <vector>

#include "console/console.h"

namespace fms::console {

namespace {

// A decimal TCP port, the whole text (std::stoi would take "80x" as 80).
std::optional<std::uint16_t> parse_port(const std::string& text, bool allow_zero) {
  unsigned value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || value > 65535 || (value == 0 && !allow_zero))
    return std::nullopt;
  return static_cast<std::uint16_t>(value);
}

// HOST:PORT split at its last colon, or why not.
std::string split_host_port(const std::string& value, std::string& host,
                            std::optional<std::uint16_t>& port) {
  const auto colon = value.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == value.size())
    return "wants HOST:PORT, not '" + value + "'";
  host = value.substr(0, colon);
  port = parse_port(value.substr(colon + 1), /*allow_zero=*/false);
  if (!port) return "'" + value.substr(colon + 1) + "' is not a port (1..65535)";
  return "";
}

}  // namespace

void add_link_options(CLI::App& app, unsigned accepted, LinkArgs& out) {
  if (accepted & kConnectOption) {
    app.add_option_function<std::string>(
           "--connect",
           [&out](const std::string& v) { (void)split_host_port(v, out.host, out.port); },
           "the server; --key FILE is the link's key (mode 0600)")
        ->type_name("HOST:PORT")
        ->check(CLI::Validator(
            [](std::string& v) {
              std::string host;
              std::optional<std::uint16_t> port;
              return split_host_port(v, host, port);
            },
            ""));
  }
  if (accepted & kKeyOption) {
    app.add_option("--key", out.key_file,
                   "the link's key: 64 hex digits, mode 0600 (group/other access refused)")
        ->type_name("FILE");
  }
  if (accepted & kPortOption) {
    app.add_option_function<std::string>(
           "--port", [&out](const std::string& v) { out.port = parse_port(v, true); },
           "TCP port (default 0: any free port; the one bound is printed)")
        ->type_name("P")
        ->check(CLI::Validator(
            [](std::string& v) {
              return parse_port(v, /*allow_zero=*/true)
                         ? std::string()
                         : "'" + v + "' is not a port number (0..65535)";
            },
            ""));
  }
}

}  // namespace fms::console
