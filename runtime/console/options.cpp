// The link's command-line options, parsed once for `fms repl` and `fms serve`.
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

}  // namespace

bool parse_link_option(const std::vector<std::string>& args, std::size_t& i, unsigned accepted,
                       LinkArgs& out, std::string& error) {
  const std::string& a = args[i];
  const bool key = (accepted & kKeyOption) && a == "--key";
  const bool port = (accepted & kPortOption) && a == "--port";
  const bool connect = (accepted & kConnectOption) && a == "--connect";
  if (!key && !port && !connect) return false;
  if (i + 1 >= args.size()) {
    error = a + (key ? " wants a FILE" : port ? " wants a port number" : " wants HOST:PORT");
    return true;
  }
  const std::string& value = args[++i];
  if (key) {
    out.key_file = value;
  } else if (port) {
    out.port = parse_port(value, /*allow_zero=*/true);
    if (!out.port) error = "--port: '" + value + "' is not a port number (0..65535)";
  } else {
    const auto colon = value.rfind(':');
    if (colon == std::string::npos || colon == 0 || colon + 1 == value.size()) {
      error = "--connect wants HOST:PORT, not '" + value + "'";
      return true;
    }
    out.host = value.substr(0, colon);
    out.port = parse_port(value.substr(colon + 1), /*allow_zero=*/false);
    if (!out.port) error = "--connect: '" + value.substr(colon + 1) + "' is not a port (1..65535)";
  }
  return true;
}

}  // namespace fms::console
