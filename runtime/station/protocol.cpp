// The station's messages (protocol.h, docs/station.md "Messages").
#include "station/protocol.h"

#include <algorithm>
#include <cstring>
#include <iterator>
#include <sstream>
#include <vector>

namespace fms::station {

using nlohmann::json;

namespace {

const char* type_name(const json& j) {
  switch (j.type()) {
    case json::value_t::string:
      return "a string";
    case json::value_t::array:
      return "an array";
    case json::value_t::object:
      return "an object";
    case json::value_t::boolean:
      return "a boolean";
    case json::value_t::null:
      return "null";
    case json::value_t::discarded:
      return "nothing";
    default:
      return "a number";
  }
}

// The fields of each type of message, checked before anything reads them.
struct Field {
  const char* name;
  bool required;
  bool string;  // else a number
};
struct Shape {
  const char* type;
  MessageType message;
  std::vector<Field> fields;
};
const std::vector<Shape>& shapes() {
  static const std::vector<Shape> kShapes = {
      {"line", MessageType::kLine, {{"text", true, true}, {"vehicle", false, true}}},
      {"load",
       MessageType::kLoad,
       {{"name", true, true},
        {"vehicle", false, true},
        {"text", false, true},
        {"hex", false, true}}},
      {"ping", MessageType::kPing, {{"t", false, false}}},
  };
  return kShapes;
}

}  // namespace

Message read_message(std::string_view text) {
  Message m;
  // nlohmann's parser keeps its own stack; what is nested too deep is left out and refused.
  bool too_deep = false;
  const json::parser_callback_t depth = [&](int d, json::parse_event_t, json&) {
    too_deep = too_deep || d > kMaxDepth;
    return !too_deep;
  };
  json j = json::parse(text, depth, false);
  if (too_deep) {
    m.error = "the message nests deeper than " + std::to_string(kMaxDepth) + " levels";
    return m;
  }
  if (j.is_discarded()) {
    m.error = "the message is not JSON";
    return m;
  }
  if (!j.is_object()) {
    m.error = std::string("the message must be a JSON object, not ") + type_name(j);
    return m;
  }
  if (j.contains("id")) {
    if (!j["id"].is_number() && !j["id"].is_null()) {
      m.error = std::string("'id' must be a number, not ") + type_name(j["id"]);
      return m;
    }
    m.id = j["id"];
  }
  if (!j.contains("type") || !j["type"].is_string()) {
    m.error = j.contains("type")
                  ? std::string("'type' must be a string, not ") + type_name(j["type"])
                  : "the message has no 'type' (line, load, ping)";
    return m;
  }
  const std::string type = j["type"];
  const auto shape = std::find_if(shapes().begin(), shapes().end(),
                                  [&](const Shape& s) { return type == s.type; });
  if (shape == shapes().end()) {
    m.error = "unknown message type '" + type + "' (line, load, ping)";
    return m;
  }
  for (const Field& f : shape->fields) {
    if (!j.contains(f.name)) {
      if (f.required) {
        m.error = type + ": no '" + f.name + "' given";
        return m;
      }
      continue;
    }
    const json& v = j[f.name];
    if (f.string ? !v.is_string() : !v.is_number()) {
      m.error = type + ": '" + f.name + "' must be " + (f.string ? "a string" : "a number") +
                ", not " + type_name(v);
      return m;
    }
  }
  if (shape->message == MessageType::kLoad && j.contains("text") == j.contains("hex")) {
    m.error = "load: give the file's 'text' or its bytes in 'hex', one of them";
    return m;
  }
  m.type = shape->message;
  m.body = std::move(j);
  return m;
}

console::ParsedLine parse_page_line(const std::string& text, const std::string& vehicle) {
  const console::LineWords split = console::split_line(text);
  if (split.words.empty()) return {nullptr, nullptr, "an empty line ('help' lists the commands)"};
  static const console::FileReader kNoFiles = [](const std::string& path) -> Result<std::string> {
    return fail(path +
                ": the station reads no file on the vehicle host: drop the file on a vehicle "
                "instead");
  };
  return console::parse_line(split.words, split.rest, vehicle, kNoFiles);
}

console::ParsedLine parse_dropped_file(const std::string& name, const std::string& bytes,
                                       const std::string& vehicle) {
  const bool plain = !name.empty() && name.find_first_of("/\\ \t\r\n") == std::string::npos;
  if (!plain)
    return {nullptr, nullptr,
            "load: '" + name + "' is not a file name (a name without a path or white space)"};
  const console::FileReader dropped = [&](const std::string& path) -> Result<std::string> {
    if (path != name) return fail(path + ": not the file dropped");
    return bytes;
  };
  return console::parse_line({"load", name}, name, vehicle, dropped);
}

Result<std::string> from_hex(const std::string& hex) {
  const auto digit = [](char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  if (hex.size() % 2 != 0) return fail("load: 'hex' has an odd number of digits");
  std::string out(hex.size() / 2, '\0');
  for (std::size_t i = 0; i < out.size(); ++i) {
    const int hi = digit(hex[2 * i]), lo = digit(hex[2 * i + 1]);
    if (hi < 0 || lo < 0)
      return fail("load: 'hex' is not hex (at digit " + std::to_string(2 * i + (hi < 0 ? 1 : 2)) +
                  ")");
    out[i] = static_cast<char>(hi * 16 + lo);
  }
  return out;
}

json console_own(const console::ParsedLine& line, const std::string& text,
                 const std::vector<std::string>& vehicles) {
  const std::vector<std::string> words = console::split_line(text).words;
  switch (line.command->command) {
    case console::Command::help: {
      if (words.size() == 2) {
        const console::CommandInfo* c = console::find_command(words[1]);
        if (!c)
          return {{"ok", false},
                  {"error", "no command '" + words[1] + "'" + console::did_you_mean(words[1]) +
                                " (help lists them)"}};
        return {{"ok", true}, {"command", c->name}, {"text", console::help_text(*c)}};
      }
      std::string names;
      for (const console::CommandInfo& c : console::command_table())
        names += (names.empty() ? "" : " ") + std::string(c.name);
      return {{"ok", true}, {"text", "commands: " + names + " ('help COMMAND' for one)"}};
    }
    case console::Command::use:
      if (std::find(vehicles.begin(), vehicles.end(), words[1]) == vehicles.end())
        return {{"ok", false}, {"error", "no vehicle '" + words[1] + "' ('vehicles' lists them)"}};
      return {{"ok", true}, {"vehicle", words[1]}, {"text", "using " + words[1]}};
    default:
      return {{"ok", false},
              {"error", "'" + std::string(line.command->name) +
                            "' is the console's own: the page shows the telemetry live"}};
  }
}

std::string viewer_refusal(const std::string& op, const std::string& commander) {
  return "'" + op + "' refused: this session is a viewer; " +
         (commander.empty() ? std::string("nobody commands") : commander + " commands") +
         " ('take' takes command authority)";
}

json hello_json(const profile::VehicleProfile& profile) {
  json commands = json::array(), names = json::array(), args = json::object();
  for (const console::CommandInfo& c : console::command_table()) {
    bool authority = false;
    for (const console::RequestInfo& r : console::request_table())
      authority =
          authority || (r.command == c.command && r.authority == console::Authority::kCommander);
    const char* door = c.door == console::Door::kConsole ? "console"
                       : c.door == console::Door::kLink  ? "link"
                                                         : "service";
    commands.push_back({{"name", c.name},
                        {"usage", c.usage},
                        {"help", console::help_text(c)},
                        {"door", door},
                        {"authority", authority}});
    names.push_back(c.name);
    // What the console's completion offers at each argument position (the last repeats).
    if (!*c.completes) continue;
    const std::size_t positions = static_cast<std::size_t>(std::count(
                                      c.completes, c.completes + std::strlen(c.completes), ' ')) +
                                  1;
    json specs = json::array();
    std::string before = std::string(c.name) + " ";
    for (std::size_t k = 0; k < positions; ++k, before += "x ") {
      const console::Completion done = console::complete(before);
      if (done.files)
        specs.push_back("FILE");
      else if (done.words == console::vcl_keywords())
        specs.push_back("VCL");
      else if (done.words.size() == console::command_table().size() &&
               done.words.front() == console::command_table().front().name)
        specs.push_back("COMMAND");
      else
        specs.push_back(done.words);
    }
    args[c.name] = std::move(specs);
  }
  const profile::Geofence& g = profile.geofence;
  return {{"type", "hello"},
          {"home",
           {{"lat", profile.home.lat_deg},
            {"lon", profile.home.lon_deg},
            {"alt_m", profile.home.alt_m}}},
          {"geofence",
           {{"north_min_m", g.x_min_m},
            {"north_max_m", g.x_max_m},
            {"east_min_m", g.y_min_m},
            {"east_max_m", g.y_max_m},
            {"floor_m", profile.floor_m},
            {"ceiling_m", profile.ceiling_m}}},
          {"commands", std::move(commands)},
          {"completions",
           {{"commands", std::move(names)},
            {"vcl", console::vcl_keywords()},
            {"args", std::move(args)}}}};
}

json reply_json(const json& id, json reply) {
  if (!reply.is_object())
    reply = {{"ok", false}, {"error", "the service's reply is not an object"}};
  const bool ok = reply.value("ok", false);
  if (!ok && !reply.contains("error")) reply["error"] = "refused";
  if (!reply.contains("text") || !reply["text"].is_string())
    reply["text"] = ok ? std::string("ok")
                    : reply["error"].is_string()
                        ? reply["error"].get<std::string>()
                        : reply["error"].dump(-1, ' ', false, json::error_handler_t::replace);
  else if (!ok && reply["error"].is_string())
    reply["text"] = reply["error"];
  reply["type"] = "reply";
  reply["id"] = id;
  return reply;
}

json error_reply(const json& id, const std::string& why) {
  return reply_json(id, {{"ok", false}, {"error", why}});
}

}  // namespace fms::station
