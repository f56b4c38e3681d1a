// The console's command table (commands.h) and what reads it without a console: lookups,
// authority, time-outs, completion, and a line's parsing into the request it sends.
#include "console/commands.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>
#include <utility>

#include <CLI/CLI.hpp>

#include "compiler/compiler.h"
#include "io/read_file.h"
#include "peg/flight.h"
#include "peg/game_flags.h"

namespace fms::console {

using nlohmann::json;

namespace {

const std::vector<CommandInfo> kCommands = {
#define FMS_COMMAND_ROW(name, door, completes, usage, help) \
  {#name, usage, help, Command::name, Door::door, completes},
    FMS_CONSOLE_COMMANDS(FMS_COMMAND_ROW)
#undef FMS_COMMAND_ROW
};

const std::vector<RequestInfo> kRequests = {
#define FMS_REQUEST_ROW(op, command, target, authority, lasts) \
  {#op, Request::op, Command::command, Target::target, Authority::authority, Lasts::lasts},
    FMS_CONSOLE_REQUESTS(FMS_REQUEST_ROW)
#undef FMS_REQUEST_ROW
};

// Other names a command answers to.
constexpr std::pair<std::string_view, Command> kAliases[] = {{"exit", Command::quit}};

}  // namespace

std::string peg_start_flags() {
  CLI::App app;
  peg::FlightFlags flags;  // the defaults the flags' help shows
  peg::add_flight_flags(app, flags, false);
  std::string out;
  for (const CLI::Option* o : app.get_options()) {
    if (o == app.get_help_ptr() || o->get_lnames().empty()) continue;
    std::string flag = "--" + o->get_lnames().front();
    if (const std::string value = o->get_type_name(); !value.empty()) flag += " " + value;
    if (const std::string given = o->get_default_str(); !given.empty()) flag += " (" + given + ")";
    out += (out.empty() ? "" : " ") + flag;
  }
  return out;
}

std::string help_text(const CommandInfo& command) {
  std::string text = std::string(command.usage) + ": " + command.help;
  if (command.command == Command::peg) text += " " + peg_start_flags();
  return text;
}

namespace {

// The number of edits (insert, delete, substitute, swap two neighbours) from a to b.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min(
          {d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

std::vector<std::string> split(std::string_view s, char by) {
  std::vector<std::string> out;
  std::size_t from = 0;
  for (;;) {
    const std::size_t at = s.find(by, from);
    out.emplace_back(s.substr(from, at - from));
    if (at == std::string_view::npos) return out;
    from = at + 1;
  }
}

// Whether `s` is UTF-8, which a JSON string carries as it is (shortest forms, no surrogates).
bool valid_utf8(const std::string& s) {
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    const std::size_t n = c < 0x80           ? 1
                          : (c >> 5) == 0x6  ? 2
                          : (c >> 4) == 0xE  ? 3
                          : (c >> 3) == 0x1E ? 4
                                             : 0;
    if (n == 0 || i + n > s.size() || (n == 2 && c < 0xC2)) return false;
    std::uint32_t cp = n == 1 ? c : c & (0x7F >> n);
    for (std::size_t k = 1; k < n; ++k) {
      const auto t = static_cast<unsigned char>(s[i + k]);
      if ((t >> 6) != 0x2) return false;
      cp = cp << 6 | (t & 0x3F);
    }
    if ((n == 3 && (cp < 0x800 || (cp >= 0xD800 && cp <= 0xDFFF))) ||
        (n == 4 && (cp < 0x10000 || cp > 0x10FFFF)))
      return false;
    i += n;
  }
  return true;
}

std::string to_hex(const std::string& bytes) {
  static const char* d = "0123456789abcdef";
  std::string out;
  out.reserve(bytes.size() * 2);
  for (unsigned char c : bytes) {
    out.push_back(d[c >> 4]);
    out.push_back(d[c & 15]);
  }
  return out;
}

// "N,E" in metres. An empty result is success; otherwise what is wrong, naming the coordinate.
std::string parse_point(const std::string& s, double& n, double& e) {
  const auto comma = s.find(',');
  if (comma == std::string::npos) return "'" + s + "' is not N,E (north and east in metres)";
  const auto number = [](const std::string& text, double& out) {
    std::istringstream in(text);
    return (in >> out) && in.peek() == EOF && std::isfinite(out);
  };
  const std::string north = s.substr(0, comma), east = s.substr(comma + 1);
  if (!number(north, n)) return "north '" + north + "' in '" + s + "' is not a number";
  if (!number(east, e)) return "east '" + east + "' in '" + s + "' is not a number";
  return {};
}

bool positive_number(const std::string& word, double& s) {
  return (std::istringstream(word) >> s) && s > 0;
}

// --- the parsers: one per command -------------------------------------------------------------
//
// Each checks its command's arguments against its usage and builds the request it sends
// (parse_line names the vehicle); a command the console answers itself is only checked here.

struct Line {
  const CommandInfo& command;
  const std::vector<std::string>& words;  // words[0] is the command's name
  const std::string& rest;                // the line after the name
  const FileReader& read_file;            // where the files it names are read
  std::size_t args() const { return words.size() - 1; }
};

ParsedLine request(const Line& l, json r) {
  return {&l.command, std::move(r), {}};
}
ParsedLine refuse(const Line& l, std::string why) {
  return {&l.command, nullptr, std::move(why)};
}
ParsedLine usage(const Line& l) {
  return refuse(l, std::string("usage: ") + l.command.usage);
}
// A command of the console's own, its arguments as its usage wants them.
ParsedLine local(const Line& l, bool shape_ok) {
  return shape_ok ? ParsedLine{&l.command, nullptr, {}} : usage(l);
}
// A request without arguments.
ParsedLine bare(const Line& l) {
  return l.args() == 0 ? request(l, {{"op", l.command.name}}) : usage(l);
}
// A request with one file's text (and its name).
ParsedLine with_file(const Line& l, const std::string& path, json r) {
  const Result<std::string> text = l.read_file(path);
  if (!text) return refuse(l, text.error().message);
  r["file"] = path;
  r["text"] = *text;
  return request(l, std::move(r));
}

ParsedLine parse_help(const Line& l) {
  return local(l, l.args() <= 1);
}
ParsedLine parse_use(const Line& l) {
  return local(l, l.args() == 1);
}
ParsedLine parse_log(const Line& l) {
  return local(l, l.args() == 1);
}
ParsedLine parse_quit(const Line& l) {
  return local(l, l.args() == 0 || (l.args() == 1 && l.words[1] == "--force"));
}
ParsedLine parse_watch(const Line& l) {
  double s = 0;
  return local(l, l.args() == 0 || (l.args() == 1 && positive_number(l.words[1], s)));
}

ParsedLine parse_vehicles(const Line& l) {
  return bare(l);
}
ParsedLine parse_run(const Line& l) {
  return bare(l);
}
ParsedLine parse_pause(const Line& l) {
  return bare(l);
}
ParsedLine parse_resume(const Line& l) {
  return bare(l);
}
ParsedLine parse_abort(const Line& l) {
  return bare(l);
}
ParsedLine parse_land(const Line& l) {
  return bare(l);
}
ParsedLine parse_rtl(const Line& l) {
  return bare(l);
}
ParsedLine parse_home(const Line& l) {
  return bare(l);
}
ParsedLine parse_status(const Line& l) {
  return bare(l);
}
ParsedLine parse_take(const Line& l) {
  return bare(l);
}
ParsedLine parse_release(const Line& l) {
  return bare(l);
}

ParsedLine parse_spawn(const Line& l) {
  double n = 0, e = 0;
  if (!(l.args() == 1 || (l.args() == 3 && l.words[2] == "at"))) return usage(l);
  if (l.args() == 3) {
    if (const std::string bad = parse_point(l.words[3], n, e); !bad.empty())
      return refuse(l, "spawn: " + bad + " (spawn NAME at N,E)");
  }
  return request(l, {{"op", "spawn"}, {"name", l.words[1]}, {"at", {n, e}}});
}

ParsedLine parse_load(const Line& l) {
  if (l.args() != 1) return usage(l);
  const std::string& path = l.words[1];
  const Result<std::string> bytes = l.read_file(path);
  if (!bytes) return refuse(l, bytes.error().message);
  // The vehicle host's loader (the one every door uses) tells from the name and the bytes what
  // they are. Text goes as it is, anything else (bytecode, bytes that are not UTF-8) in hex.
  json r = {{"op", "load"}, {"file", path}};
  const bool binary = bytes->size() >= 4 && bytes->compare(0, 4, "\x1bVCL") == 0;
  if (binary || path.ends_with(".vclb") || !valid_utf8(*bytes))
    r["vclb_hex"] = to_hex(*bytes);
  else
    r["vcl"] = *bytes;
  return request(l, std::move(r));
}

ParsedLine fragment(const Line& l) {
  if (l.rest.empty()) return usage(l);
  return request(l, {{"op", l.command.name}, {"text", l.rest}});
}
ParsedLine parse_vcl(const Line& l) {
  return fragment(l);
}
ParsedLine parse_insert(const Line& l) {
  return fragment(l);
}
ParsedLine parse_replace(const Line& l) {
  return fragment(l);
}

ParsedLine parse_wait(const Line& l) {
  double s = 0;
  if (l.args() == 1 && l.words[1] == "done") return request(l, {{"op", "wait"}, {"until", "done"}});
  if (l.args() == 1 && positive_number(l.words[1], s))
    return request(l, {{"op", "wait"}, {"seconds", s}});
  return usage(l);
}

ParsedLine parse_policy(const Line& l) {
  const std::string action = l.args() > 0 ? l.words[1] : "";
  if ((action == "load" || action == "swap") && l.args() == 2)
    return with_file(l, l.words[2], {{"op", "policy"}, {"action", action}});
  if ((action == "rollback" || action == "show") && l.args() == 1)
    return request(l, {{"op", "policy"}, {"action", action}});
  return usage(l);
}

ParsedLine parse_reward(const Line& l) {
  if (l.args() != 1) return usage(l);
  return with_file(l, l.words[1], {{"op", "reward"}});
}
ParsedLine parse_prior(const Line& l) {
  if (l.args() != 1) return usage(l);
  return with_file(l, l.words[1], {{"op", "prior"}});
}

ParsedLine parse_peg(const Line& l) {
  const std::string sub = l.args() > 0 ? l.words[1] : "";
  if ((sub == "status" || sub == "wait" || sub == "stop") && l.args() == 1)
    return request(l, {{"op", "peg_" + sub}});
  if (sub != "start") return usage(l);
  const std::vector<std::string> args(l.words.begin() + 2, l.words.end());
  json r = {{"op", "peg_start"}, {"args", args}};
  // The files the flags name (peg::file_flags) are read here and sent with the flags.
  const std::vector<std::string>& file_flags = peg::file_flags();
  json files = json::object();
  for (std::size_t k = 0; k + 1 < args.size(); ++k) {
    const std::string& flag = args[k];
    if (std::find(file_flags.begin(), file_flags.end(), flag) == file_flags.end()) continue;
    const std::string& path = args[++k];
    const Result<std::string> text = l.read_file(path);
    if (!text || !valid_utf8(*text))
      return refuse(l, "peg start: " + (text ? path + " is not UTF-8 text" : text.error().message));
    files[flag.substr(2)] = {{"file", path}, {"text", *text}};
  }
  if (!files.empty()) r["files"] = files;
  return request(l, std::move(r));
}

using Parser = ParsedLine (*)(const Line&);
constexpr Parser kParsers[] = {
#define FMS_COMMAND_PARSER(name, ...) &parse_##name,
    FMS_CONSOLE_COMMANDS(FMS_COMMAND_PARSER)
#undef FMS_COMMAND_PARSER
};

}  // namespace

const std::vector<CommandInfo>& command_table() {
  return kCommands;
}

const std::vector<RequestInfo>& request_table() {
  return kRequests;
}

const CommandInfo& info(Command command) {
  return kCommands[static_cast<std::size_t>(command)];
}

const RequestInfo& info(Request request) {
  return kRequests[static_cast<std::size_t>(request)];
}

const CommandInfo* find_command(std::string_view name) {
  for (const CommandInfo& c : kCommands)
    if (name == c.name) return &c;
  for (const auto& [alias, command] : kAliases)
    if (name == alias) return &info(command);
  return nullptr;
}

const RequestInfo* find_request(std::string_view op) {
  for (const RequestInfo& r : kRequests)
    if (op == r.op) return &r;
  return nullptr;
}

bool needs_authority(std::string_view op) {
  const RequestInfo* r = find_request(op);
  return !r || r->authority == Authority::kCommander;
}

double reply_timeout_s(std::string_view op) {
  const RequestInfo* r = find_request(op);
  return r && r->lasts == Lasts::kUntilDone ? 24 * 3600.0 : 60.0;
}

std::string did_you_mean(const std::string& word) {
  std::string best;
  std::size_t best_d = 0;
  for (const CommandInfo& c : kCommands) {
    const std::size_t d = edit_distance(word, c.name);
    if (best.empty() || d < best_d) {
      best = c.name;
      best_d = d;
    }
  }
  const std::size_t limit = std::min(word.size(), best.size()) >= 5 ? 2 : 1;
  if (best_d > 0 && best_d <= limit) return " (did you mean '" + best + "'?)";
  // Else the one command the word begins (`stat`, `pol`).
  std::string only;
  for (const CommandInfo& c : kCommands)
    if (word.size() >= 2 && std::string_view(c.name).starts_with(word)) {
      if (!only.empty()) return {};
      only = c.name;
    }
  return only.empty() || only == word ? std::string() : " (did you mean '" + only + "'?)";
}

const std::vector<std::string>& vcl_keywords() {
  static const std::vector<std::string> kWords = compiler::keywords();
  return kWords;
}

Completion complete(std::string_view before) {
  std::istringstream in{std::string(before)};
  const std::vector<std::string> words{std::istream_iterator<std::string>(in),
                                       std::istream_iterator<std::string>()};
  Completion out;
  if (words.empty()) {
    for (const CommandInfo& c : kCommands) out.words.emplace_back(c.name);
    return out;
  }
  const CommandInfo* c = find_command(words[0]);
  if (!c || !*c->completes) return out;
  // The argument being completed is the one after the words typed; the last spec repeats.
  const std::vector<std::string> specs = split(c->completes, ' ');
  const std::string& spec = specs[std::min(words.size() - 1, specs.size() - 1)];
  if (spec == "FILE") {
    out.files = true;
  } else if (spec == "VCL") {
    out.words = vcl_keywords();
  } else if (spec == "COMMAND") {
    for (const CommandInfo& k : kCommands) out.words.emplace_back(k.name);
  } else {
    out.words = split(spec, '|');
  }
  return out;
}

LineWords split_line(const std::string& line) {
  std::istringstream in(line);
  LineWords out{{std::istream_iterator<std::string>(in), std::istream_iterator<std::string>()}, {}};
  if (out.words.empty()) return out;
  const std::size_t after = line.find(out.words[0]) + out.words[0].size();
  const std::size_t b = line.find_first_not_of(" \t\r\n", after);
  if (b != std::string::npos) out.rest = line.substr(b, line.find_last_not_of(" \t\r\n") - b + 1);
  return out;
}

ParsedLine parse_line(const std::vector<std::string>& words, const std::string& rest,
                      const std::string& vehicle) {
  static const FileReader kOperatorsFiles = [](const std::string& path) {
    return io::read_file(path);
  };
  return parse_line(words, rest, vehicle, kOperatorsFiles);
}

ParsedLine parse_line(const std::vector<std::string>& words, const std::string& rest,
                      const std::string& vehicle, const FileReader& read_file) {
  if (words.empty()) return {};
  const CommandInfo* c = find_command(words[0]);
  if (!c)
    return {nullptr, nullptr,
            "unknown command '" + words[0] + "'" + did_you_mean(words[0]) +
                " (help lists the commands)"};
  ParsedLine p = kParsers[static_cast<std::size_t>(c->command)](Line{*c, words, rest, read_file});
  if (p.request.is_null()) return p;
  const RequestInfo* r = find_request(p.request.value("op", std::string()));
  if (!r || r->command != c->command)
    return {c, nullptr, "internal error: '" + words[0] + "' built a request not in its table"};
  if (r->target == Target::kVehicle) {
    if (vehicle.empty()) return {c, nullptr, "no vehicle selected ('spawn NAME' adds one)"};
    p.request["vehicle"] = vehicle;
  }
  return p;
}

}  // namespace fms::console
