#include "console/console.h"

#include <poll.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <thread>

namespace fms::console {

namespace {

using nlohmann::json;

const std::vector<CommandInfo> kCommands = {
    {"help", "help [COMMAND]", "list the commands, or describe one"},
    {"vehicles", "vehicles", "list the vehicles, their state and mode"},
    {"spawn", "spawn NAME [at N,E]", "add a vehicle standing on the ground at N,E (m)"},
    {"use", "use NAME", "select the vehicle the commands below act on"},
    {"load", "load FILE",
     "load a mission (.vcl, .vclb, .plan, .waypoints) for the selected vehicle, checked as "
     "'fms fly' checks it, against the vehicle's state now; it flies on 'run'. If it fails, the "
     "mission loaded before stays"},
    {"run", "run", "fly the loaded mission (replaces whatever the vehicle was flying)"},
    {"pause", "pause", "hold in place; 'resume' continues the mode in progress"},
    {"resume", "resume", "continue after 'pause'"},
    {"abort", "abort", "drop the rest of the mission and hover in place"},
    {"land", "land", "drop the rest of the mission and land where the vehicle is"},
    {"vcl", "vcl TEXT",
     "append dynamic VCL (';' separates commands), compiled against the "
     "vehicle's state now"},
    {"insert", "insert TEXT", "dynamic VCL to fly right after the mode in progress"},
    {"replace", "replace TEXT", "dynamic VCL that replaces the rest of the mission at once"},
    {"status", "status", "the selected vehicle: state, mode, mission line, position"},
    {"wait", "wait done|SECONDS",
     "wait until the selected vehicle has finished its mission (or for SECONDS of simulated "
     "time)"},
    {"watch", "watch [SECONDS]", "live telemetry until Enter or Ctrl-C (or for SECONDS)"},
    {"policy", "policy load FILE | swap FILE | rollback | show",
     "the selected vehicle's strategy policy (Lua, docs/lua-api.md): a swap is validated "
     "first; on failure the running one stays"},
    {"reward", "reward FILE", "the selected vehicle's reward script (operator objectives)"},
    {"prior", "prior FILE", "the selected vehicle's prior script (a priori knowledge)"},
    {"peg", "peg start [FLAGS] | status | wait | stop",
     "the pursuit-evasion game flown (docs/peg.md): the first vehicles are the pursuers (missing "
     "ones are spawned), each decision a FlyTo through the envelope gate; 'wait' until it is "
     "over, 'stop' holds them. FLAGS: --grid N (10) --cell M (10) --altitude M (10) --policy "
     "FILE (lua/greedy.lua) --params FILE --set NAME=VALUE --seed S (1) --max-steps K (40) "
     "--step-period S --centre N,E and the game flags of 'fms peg fly --help'"},
    {"log", "log FILE | log off", "append every event to FILE as JSON lines"},
    {"take", "take", "take command authority (over the link)"},
    {"release", "release", "give command authority up (over the link)"},
    {"quit", "quit", "leave the console (a commanding console releases command first)"},
};

const std::vector<std::string> kVclKeywords = {
    "TakeoffTo", "Hover",    "FlyTo",       "MoveTo", "BankToTurn", "Land",   "abs",
    "rel",       "heading",  "autoheading", "vel",    "radius",     "passby", "stopover",
    "const",     "waypoint", "repeat",      "sec",    "min",        "deg",    "mps"};

std::vector<std::string> split_words(const std::string& s) {
  std::istringstream in(s);
  return {std::istream_iterator<std::string>(in), std::istream_iterator<std::string>()};
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

json fail(const std::string& why) {
  return {{"ok", false}, {"error", why}};
}

const CommandInfo* find_command(const std::string& name) {
  for (const CommandInfo& c : kCommands)
    if (name == c.name) return &c;
  return nullptr;
}

// A file's bytes, or nullopt and `error`.
std::optional<std::string> read_file(const std::string& path, std::string& error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    error = "cannot read " + path + ": " + std::strerror(errno);
    return std::nullopt;
  }
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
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

volatile std::sig_atomic_t g_interrupted = 0;
void on_interrupt(int) {
  g_interrupted = 1;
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

}  // namespace

const std::vector<CommandInfo>& command_table() {
  return kCommands;
}
const std::vector<std::string>& vcl_keywords() {
  return kVclKeywords;
}

Console::Console(Backend& backend, ConsoleOptions options)
    : backend_(backend), opt_(std::move(options)) {
  backend_.set_telemetry([this](const json& j) { on_telemetry(j); });
  const json v = backend_.call({{"op", "vehicles"}});
  if (v.value("ok", false) && !v["vehicles"].empty())
    selected_ = v["vehicles"][0].value("name", std::string());
}

Console::~Console() {
  backend_.set_telemetry({});
  if (log_) std::fclose(log_);
}

void Console::on_telemetry(const json& j) {
  std::lock_guard lock(telemetry_mutex_);
  const std::string kind = j.value("kind", std::string());
  if (log_ && kind != "status") {
    std::fprintf(log_, "%s\n", j.dump(-1, ' ', false, json::error_handler_t::replace).c_str());
    std::fflush(log_);
  }
  if (!watching_) return;
  if (opt_.json) {
    std::fprintf(opt_.out, "%s\n", j.dump(-1, ' ', false, json::error_handler_t::replace).c_str());
  } else if (kind == "status") {
    for (const json& v : j.value("vehicles", json::array()))
      std::fprintf(opt_.out, "watch: %s\n", v.value("text", std::string()).c_str());
  } else {
    std::fprintf(opt_.out, "%s\n", j.value("text", j.dump()).c_str());
  }
  std::fflush(opt_.out);
  ++watch_lines_;
}

void Console::print(const json& reply) {
  json r = reply;
  r.erase("re");
  std::lock_guard lock(telemetry_mutex_);
  if (opt_.json) {
    std::fprintf(opt_.out, "%s\n", r.dump(-1, ' ', false, json::error_handler_t::replace).c_str());
  } else if (r.value("ok", false)) {
    std::fprintf(opt_.out, "%s\n", r.value("text", std::string("ok")).c_str());
  } else {
    std::fprintf(opt_.out, "error: %s\n", r.value("error", std::string("failed")).c_str());
    // Interactively, VCL diagnostics are shown in full, with the source line and a caret.
    if (interactive_ && r.contains("diagnostics_text"))
      std::fprintf(opt_.out, "%s", r["diagnostics_text"].get<std::string>().c_str());
  }
  std::fflush(opt_.out);
}

json Console::local(const std::string& command, const std::vector<std::string>& words,
                    const std::string& rest) {
  if (command == "help") {
    if (words.size() > 2) return fail("usage: help [COMMAND]");
    if (words.size() == 2) {
      const CommandInfo* c = find_command(words[1]);
      if (!c) return fail("no command '" + words[1] + "' (help lists them)");
      return {{"ok", true}, {"command", c->name}, {"text", std::string(c->usage) + ": " + c->help}};
    }
    std::string names;
    for (const CommandInfo& c : kCommands)
      names += (names.empty() ? "" : " ") + std::string(c.name);
    return {{"ok", true}, {"text", "commands: " + names + " ('help COMMAND' for one)"}};
  }
  if (command == "quit" || command == "exit") {
    quit_ = true;
    return {{"ok", true}, {"text", "bye"}};
  }
  if (command == "use") {
    if (words.size() != 2) return fail("usage: use NAME");
    const json v = backend_.call({{"op", "vehicles"}});
    if (!v.value("ok", false)) return v;
    for (const json& x : v["vehicles"])
      if (x.value("name", std::string()) == words[1]) {
        selected_ = words[1];
        return {{"ok", true}, {"vehicle", selected_}, {"text", "using " + selected_}};
      }
    return fail("no vehicle '" + words[1] + "' ('vehicles' lists them)");
  }
  if (command == "log") {
    if (words.size() != 2) return fail("usage: log FILE | log off");
    std::lock_guard lock(telemetry_mutex_);
    if (words[1] == "off") {
      if (!log_) return fail("no log is being written");
      std::fclose(log_);
      log_ = nullptr;
      return {{"ok", true}, {"text", "log " + log_name_ + " closed"}};
    }
    std::FILE* f = std::fopen(words[1].c_str(), "a");
    if (!f) return fail("cannot write " + words[1] + ": " + std::strerror(errno));
    if (log_) std::fclose(log_);
    log_ = f;
    log_name_ = words[1];
    return {{"ok", true}, {"file", log_name_}, {"text", "logging events to " + log_name_}};
  }
  (void)rest;
  return fail("unknown command '" + command + "' (help lists the commands)");
}

bool Console::run_watch(double seconds, bool interactive) {
  {
    std::lock_guard lock(telemetry_mutex_);
    watching_ = true;
  }
  // Ctrl-C ends the watch, not the console.
  struct sigaction interrupt {
  }, previous{};
  interrupt.sa_handler = on_interrupt;
  sigemptyset(&interrupt.sa_mask);
  g_interrupted = 0;
  ::sigaction(SIGINT, &interrupt, &previous);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!g_interrupted) {
    const double left =
        std::chrono::duration<double>(end - std::chrono::steady_clock::now()).count();
    if (seconds > 0 && left <= 0) break;
    if (interactive) {
      // Enter ends it; Ctrl-C too (the terminal turns it into a line end, see repl.cpp).
      pollfd p{STDIN_FILENO, POLLIN, 0};
      const int wait_ms = seconds > 0 ? static_cast<int>(std::min(left, 0.1) * 1000) + 1 : 100;
      if (::poll(&p, 1, wait_ms) > 0) {
        char buf[256];
        (void)::read(STDIN_FILENO, buf, sizeof buf);
        break;
      }
    } else {
      std::this_thread::sleep_for(std::chrono::duration<double>(std::min(left, 0.1)));
    }
  }
  ::sigaction(SIGINT, &previous, nullptr);
  std::lock_guard lock(telemetry_mutex_);
  watching_ = false;
  return true;
}

bool Console::execute(const std::string& raw) {
  const std::string line = trim(raw);
  if (line.empty() || line[0] == '#') return true;
  const std::vector<std::string> words = split_words(line);
  const std::string& command = words[0];
  const std::string rest = trim(line.substr(command.size()));
  json request;
  const auto needs_args = [&](std::size_t n, const char* usage) {
    if (words.size() - 1 != n) {
      print(fail(std::string("usage: ") + usage));
      return false;
    }
    return true;
  };
  const auto for_vehicle = [&](json r) {
    r["vehicle"] = selected_;
    return r;
  };
  if (command == "vehicles") {
    if (!needs_args(0, "vehicles")) return false;
    request = {{"op", "vehicles"}};
  } else if (command == "spawn") {
    double n = 0, e = 0;
    if (!(words.size() == 2 || (words.size() == 4 && words[2] == "at"))) {
      print(fail("usage: spawn NAME [at N,E]"));
      return false;
    }
    if (words.size() == 4) {
      if (const std::string bad = parse_point(words[3], n, e); !bad.empty()) {
        print(fail("spawn: " + bad + " (spawn NAME at N,E)"));
        return false;
      }
    }
    request = {{"op", "spawn"}, {"name", words[1]}, {"at", {n, e}}};
  } else if (command == "load") {
    if (!needs_args(1, "load FILE")) return false;
    std::string error;
    const std::optional<std::string> bytes = read_file(words[1], error);
    if (!bytes) {
      print(fail(error));
      return false;
    }
    // The contents, read here, where the operator is; the vehicle host's loader (the one every
    // door uses) tells from the name and the bytes what they are. Text goes as it is, anything
    // else (bytecode, bytes that are not UTF-8) in hex.
    request = for_vehicle({{"op", "load"}, {"file", words[1]}});
    const bool binary = bytes->size() >= 4 && bytes->compare(0, 4, "\x1bVCL") == 0;
    if (binary || words[1].ends_with(".vclb") || !valid_utf8(*bytes))
      request["vclb_hex"] = to_hex(*bytes);
    else
      request["vcl"] = *bytes;
  } else if (command == "run" || command == "pause" || command == "resume" || command == "abort" ||
             command == "land" || command == "status") {
    if (!needs_args(0, command.c_str())) return false;
    request = for_vehicle({{"op", command}});
  } else if (command == "vcl" || command == "insert" || command == "replace") {
    if (rest.empty()) {
      print(fail("usage: " + command + " TEXT"));
      return false;
    }
    request = for_vehicle({{"op", command}, {"text", rest}});
  } else if (command == "wait") {
    double s = 0;
    if (words.size() == 2 && words[1] == "done") {
      request = for_vehicle({{"op", "wait"}, {"until", "done"}});
    } else if (words.size() == 2 && (std::istringstream(words[1]) >> s) && s > 0) {
      request = for_vehicle({{"op", "wait"}, {"seconds", s}});
    } else {
      print(fail("usage: wait done|SECONDS"));
      return false;
    }
  } else if (command == "watch") {
    double s = 0;
    if (words.size() > 2 ||
        (words.size() == 2 && !((std::istringstream(words[1]) >> s) && s > 0))) {
      print(fail("usage: watch [SECONDS]"));
      return false;
    }
    if (!interactive_ && s <= 0) {
      print(fail("watch in a script needs SECONDS (there is no Enter to end it)"));
      return false;
    }
    run_watch(s, interactive_);
    print({{"ok", true}, {"text", "watch ended"}});
    return true;
  } else if (command == "policy") {
    const std::string action = words.size() > 1 ? words[1] : "";
    if ((action == "load" || action == "swap") && words.size() == 3) {
      std::string error;
      const std::optional<std::string> text = read_file(words[2], error);
      if (!text) {
        print(fail(error));
        return false;
      }
      request =
          for_vehicle({{"op", "policy"}, {"action", action}, {"file", words[2]}, {"text", *text}});
    } else if ((action == "rollback" || action == "show") && words.size() == 2) {
      request = for_vehicle({{"op", "policy"}, {"action", action}});
    } else {
      print(fail("usage: policy load FILE | swap FILE | rollback | show"));
      return false;
    }
  } else if (command == "reward" || command == "prior") {
    if (!needs_args(1, (command + " FILE").c_str())) return false;
    std::string error;
    const std::optional<std::string> text = read_file(words[1], error);
    if (!text) {
      print(fail(error));
      return false;
    }
    request = for_vehicle({{"op", command}, {"file", words[1]}, {"text", *text}});
  } else if (command == "peg") {
    const std::string sub = words.size() > 1 ? words[1] : "";
    if (sub == "start") {
      request = {{"op", "peg_start"},
                 {"args", std::vector<std::string>(words.begin() + 2, words.end())}};
    } else if ((sub == "status" || sub == "wait" || sub == "stop") && words.size() == 2) {
      request = {{"op", "peg_" + sub}};
    } else {
      print(fail("usage: peg start [FLAGS] | status | wait | stop"));
      return false;
    }
  } else if (command == "take" || command == "release") {
    if (!needs_args(0, command.c_str())) return false;
    request = {{"op", command}};
  } else {
    const json r = local(command, words, rest);
    print(r);
    return r.value("ok", false);
  }
  if (request.contains("vehicle") && selected_.empty()) {
    print(fail("no vehicle selected ('spawn NAME' adds one)"));
    return false;
  }
  json reply = backend_.call(request);
  if (command == "take" || command == "release") {
    if (reply.value("ok", false) && !reply.contains("text"))
      reply["text"] = reply.value("commander", false) ? "this console commands"
                                                      : "this console has telemetry only";
  }
  if (command == "spawn" && reply.value("ok", false) && selected_.empty()) selected_ = words[1];
  print(reply);
  return reply.value("ok", false);
}

std::string Console::prompt() {
  if (selected_.empty()) return "fms> ";
  const json r = backend_.call({{"op", "status"}, {"vehicle", selected_}});
  const std::string state = r.value("state", std::string("?"));
  const std::string mode = r.value("mode", std::string());
  return "fms " + selected_ + " [" + state + (mode.empty() ? "" : " " + mode) + "]> ";
}

int Console::run_script(std::istream& in) {
  int status = 0;
  std::string line;
  while (!quit_ && std::getline(in, line)) {
    if (!execute(line)) {
      status = 1;
      if (!opt_.keep_going) break;
    }
  }
  return status;
}

}  // namespace fms::console
