// The station's WebSocket messages (docs/station.md, "Messages") without the sockets: reading a
// page's message, turning a line or a dropped file into the console's request by the console's
// own parser, and the server's hello and replies. Private to fms_station.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "console/commands.h"
#include "profile/vehicle_profile.h"
#include "result/result.h"

namespace fms::station {

// A page's message checked: a JSON object (nested at most kMaxDepth deep) with a known "type"
// and its fields of the right JSON types; else `error` says why. `id` is the message's id (a
// number, or null if it has none or it could not be read), for the reply to it.
inline constexpr int kMaxDepth = 32;
enum class MessageType { kLine, kLoad, kPing };
struct Message {
  MessageType type = MessageType::kPing;
  nlohmann::json id;
  nlohmann::json body;
  std::string error;  // empty: the message is good
};
Message read_message(std::string_view text);

// A line the page typed, for `vehicle` (may be empty), as the console parses it: the one
// command table, its parsers; files are never read on the host (the reader refuses them).
console::ParsedLine parse_page_line(const std::string& text, const std::string& vehicle);
// A file dropped on `vehicle`: `load NAME` parsed as the console parses it, the file's bytes
// those the page sent. An error for a name with a path or white space.
console::ParsedLine parse_dropped_file(const std::string& name, const std::string& bytes,
                                       const std::string& vehicle);
// "1b5643..." as bytes, or why not.
Result<std::string> from_hex(const std::string& hex);

// The answer to a command the console answers itself (help, use, watch, log, quit), `text`
// being its line; `use` checks the name against `vehicles`.
nlohmann::json console_own(const console::ParsedLine& line, const std::string& text,
                           const std::vector<std::string>& vehicles);

// The refusal of a viewer's request that needs command authority, naming who commands.
std::string viewer_refusal(const std::string& op, const std::string& commander);

// The hello's fixed part: the command table, the completions, home and geofence.
nlohmann::json hello_json(const profile::VehicleProfile& profile);

// {"type":"reply","id":ID,...reply} with "text" always set (the error when it failed).
nlohmann::json reply_json(const nlohmann::json& id, nlohmann::json reply);
nlohmann::json error_reply(const nlohmann::json& id, const std::string& why);

}  // namespace fms::station
