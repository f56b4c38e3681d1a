#include "console/console.h"

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <fstream>
#include <future>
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
    {"rtl", "rtl",
     "return to launch: replace the rest of the mission with a stop-over FlyTo home at cruise "
     "speed and the present altitude, then Land"},
    {"home", "home",
     "where the selected vehicle's rtl flies: where it last took off (or was "
     "spawned)"},
    {"vcl", "vcl TEXT",
     "append dynamic VCL (';' separates commands), compiled against the "
     "vehicle's state now"},
    {"insert", "insert TEXT", "dynamic VCL to fly right after the mode in progress"},
    {"replace", "replace TEXT", "dynamic VCL that replaces the rest of the mission at once"},
    {"status", "status", "the selected vehicle: state, mode, mission line, position"},
    {"wait", "wait done|SECONDS",
     "wait until the selected vehicle has finished its mission (or for SECONDS of simulated "
     "time, at most 86400); Ctrl-C stops waiting"},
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
    {"quit", "quit [--force]",
     "leave the console (a commanding console releases command first); with vehicles in the "
     "air it asks first, and a script needs --force"},
};

// The game flags that name a file (peg::file_flags()): `peg start` sends those files' contents.
const std::vector<std::string> kPegFileFlags = {"--policy", "--params", "--reward", "--prior"};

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

// Ctrl-C: a flag and a byte down a self-pipe, nothing else (async-signal-safe).
volatile std::sig_atomic_t g_interrupted = 0;
int g_interrupt_pipe[2] = {-1, -1};
void on_interrupt(int) {
  const int saved = errno;
  g_interrupted = 1;
  if (g_interrupt_pipe[1] >= 0) {
    const char byte = 1;
    [[maybe_unused]] const ssize_t n = ::write(g_interrupt_pipe[1], &byte, 1);
  }
  errno = saved;
}
struct sigaction g_previous_interrupt {};
sigset_t g_previous_mask;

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

// " (did you mean 'status'?)" for a near miss of a command's name (one edit for short names,
// two from five letters), else empty.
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

// The longest `wait` or `watch` at once: a day of simulated time.
constexpr double kMaxWaitS = 24 * 3600.0;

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

InterruptGuard::InterruptGuard() {
  if (g_interrupt_pipe[0] < 0 && ::pipe2(g_interrupt_pipe, O_CLOEXEC | O_NONBLOCK) != 0)
    g_interrupt_pipe[0] = g_interrupt_pipe[1] = -1;
  struct sigaction interrupt {};
  interrupt.sa_handler = on_interrupt;
  sigemptyset(&interrupt.sa_mask);
  interrupt.sa_flags = SA_RESTART;
  ::sigaction(SIGINT, &interrupt, &g_previous_interrupt);
  clear_interrupt();
  sigset_t only;
  sigemptyset(&only);
  sigaddset(&only, SIGINT);
  ::pthread_sigmask(SIG_UNBLOCK, &only, &g_previous_mask);
}

InterruptGuard::~InterruptGuard() {
  ::pthread_sigmask(SIG_SETMASK, &g_previous_mask, nullptr);
  ::sigaction(SIGINT, &g_previous_interrupt, nullptr);
}

bool interrupted() {
  return g_interrupted != 0;
}

void clear_interrupt() {
  g_interrupted = 0;
  char buf[64];
  if (g_interrupt_pipe[0] >= 0)
    while (::read(g_interrupt_pipe[0], buf, sizeof buf) > 0) {
    }
}

int interrupt_fd() {
  return g_interrupt_pipe[0];
}

json Backend::call_cancellable(const json& request, const std::function<bool()>&) {
  return call(request);
}

std::string Backend::quit_effect() const {
  return "stops the simulated world in this process: they are gone with it";
}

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
  for (int fd : alert_pipe_)
    if (fd >= 0) ::close(fd);
}

namespace {

// The line an alert prints: the message's own text, else one made from its fields.
std::string alert_text(const json& j) {
  if (j.contains("text") && j["text"].is_string()) return j["text"].get<std::string>();
  return j.value("kind", std::string("telemetry")) + ": " + j.dump();
}

}  // namespace

void Console::on_telemetry(const json& j) {
  std::lock_guard lock(telemetry_mutex_);
  const std::string kind = j.value("kind", std::string());
  if (log_ && kind != "status") {
    std::fprintf(log_, "%s\n", j.dump(-1, ' ', false, json::error_handler_t::replace).c_str());
    std::fflush(log_);
  }
  if (!watching_) {
    // Interactively, what happens is printed as it happens (above the prompt), not only
    // during a watch: events, authority moving, failsafes. The status snapshots are not.
    if (interactive_ && alert_pipe_[1] >= 0 && kind != "status") {
      alerts_.push_back(alert_text(j));
      const char byte = 1;
      [[maybe_unused]] const ssize_t n = ::write(alert_pipe_[1], &byte, 1);
    }
    return;
  }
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
  // An error's one line, as the console prints it, is its text too (--json).
  if (!r.value("ok", false) && !r.contains("text"))
    r["text"] = "error: " + r.value("error", std::string("failed"));
  std::lock_guard lock(telemetry_mutex_);
  if (opt_.json) {
    std::fprintf(opt_.out, "%s\n", r.dump(-1, ' ', false, json::error_handler_t::replace).c_str());
  } else if (r.value("ok", false)) {
    std::fprintf(opt_.out, "%s\n", r.value("text", std::string("ok")).c_str());
  } else if (interactive_ && r.contains("diagnostics_text") && r["diagnostics_text"].is_string()) {
    // Interactively, VCL diagnostics are shown in full, with the source line and a caret,
    // instead of the one line (which repeats the first of them).
    const std::string full = r["diagnostics_text"].get<std::string>();
    if (full.substr(0, full.find('\n')).find(": error: ") == std::string::npos)
      std::fputs("error: ", opt_.out);
    std::fputs(full.c_str(), opt_.out);
  } else {
    std::fprintf(opt_.out, "%s\n", r.value("text", std::string("error: failed")).c_str());
  }
  std::fflush(opt_.out);
}

json Console::local(const std::string& command, const std::vector<std::string>& words,
                    const std::string& rest) {
  if (command == "help") {
    if (words.size() > 2) return fail("usage: help [COMMAND]");
    if (words.size() == 2) {
      const CommandInfo* c = find_command(words[1]);
      if (!c)
        return fail("no command '" + words[1] + "'" + did_you_mean(words[1]) +
                    " (help lists them)");
      return {{"ok", true}, {"command", c->name}, {"text", std::string(c->usage) + ": " + c->help}};
    }
    std::string names;
    for (const CommandInfo& c : kCommands)
      names += (names.empty() ? "" : " ") + std::string(c.name);
    return {{"ok", true}, {"text", "commands: " + names + " ('help COMMAND' for one)"}};
  }
  if (command == "quit" || command == "exit") {
    if (words.size() > 2 || (words.size() == 2 && words[1] != "--force"))
      return fail("usage: quit [--force]");
    std::string refusal;
    if (!may_quit(words.size() == 2, refusal)) {
      if (interactive_) return {{"ok", true}, {"text", "not quitting"}};
      return fail(refusal + " ('quit --force' quits anyway)");
    }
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
  return fail("unknown command '" + command + "'" + did_you_mean(command) +
              " (help lists the commands)");
}

std::vector<std::string> Console::airborne() {
  std::vector<std::string> names;
  const json v = backend_.call({{"op", "vehicles"}});
  if (!v.value("ok", false) || !v.contains("vehicles") || !v["vehicles"].is_array()) return names;
  for (const json& x : v["vehicles"]) {
    const std::string name = x.value("name", std::string());
    const json s = backend_.call({{"op", "status"}, {"vehicle", name}});
    // As the service counts it (land, the lost-link failsafe): more than 0.3 m up.
    if (s.value("ok", false) && s.value("altitude_m", 0.0) > 0.3) names.push_back(name);
  }
  return names;
}

bool Console::may_quit(bool force, std::string& why) {
  if (force) return true;
  const std::string effect = backend_.quit_effect();
  if (effect.empty()) return true;
  const std::vector<std::string> names = airborne();
  if (names.empty()) return true;
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  why = std::to_string(names.size()) + (names.size() == 1 ? " vehicle is" : " vehicles are") +
        " airborne (" + list + "); quitting " + effect;
  if (!interactive_) return false;
  std::fprintf(opt_.out, "%s.\n", why.c_str());
  std::fflush(opt_.out);
  std::string answer;
  if (read_line("Quit anyway? [y/N] ", answer) != ReadEnd::kLine) {
    std::fputs("\n", opt_.out);
    return false;
  }
  answer = trim(answer);
  std::transform(answer.begin(), answer.end(), answer.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return answer == "y" || answer == "yes";
}

bool Console::run_watch(double seconds, bool interactive) {
  {
    std::lock_guard lock(telemetry_mutex_);
    watching_ = true;
  }
  // Ctrl-C ends the watch, not the console (InterruptGuard); so does Enter, interactively.
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!interrupted()) {
    const double left =
        std::chrono::duration<double>(end - std::chrono::steady_clock::now()).count();
    if (seconds > 0 && left <= 0) break;
    pollfd p[2] = {{interrupt_fd(), POLLIN, 0}, {STDIN_FILENO, POLLIN, 0}};
    const int wait_ms = seconds > 0 ? static_cast<int>(std::min(left, 0.1) * 1000) + 1 : 100;
    if (::poll(p, interactive ? 2 : 1, wait_ms) > 0 && interactive && (p[1].revents & POLLIN)) {
      char buf[256];
      [[maybe_unused]] const ssize_t n = ::read(STDIN_FILENO, buf, sizeof buf);
      break;
    }
  }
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
             command == "land" || command == "status" || command == "rtl" || command == "home") {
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
    if (s > kMaxWaitS) {
      print(fail("watch: at most " + std::to_string(static_cast<int>(kMaxWaitS)) +
                 " s (24 h) at once"));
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
      const std::vector<std::string> args(words.begin() + 2, words.end());
      request = {{"op", "peg_start"}, {"args", args}};
      // The files the flags name are read here, where the operator is, and sent with the flags:
      // the server opens no path (the flags as runtime/peg/game_flags.h lists them, file_flags).
      json files = json::object();
      for (std::size_t k = 0; k + 1 < args.size(); ++k) {
        const std::string& flag = args[k];
        if (std::find(kPegFileFlags.begin(), kPegFileFlags.end(), flag) == kPegFileFlags.end())
          continue;
        const std::string& path = args[++k];
        std::string error;
        const std::optional<std::string> text = read_file(path, error);
        if (!text || !valid_utf8(*text)) {
          print(fail("peg start: " + (text ? path + " is not UTF-8 text" : error)));
          return false;
        }
        files[flag.substr(2)] = {{"file", path}, {"text", *text}};
      }
      if (!files.empty()) request["files"] = files;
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
  const std::string op = request.value("op", std::string());
  // A wait is the one request that lasts: Ctrl-C gives it up (the console stops waiting).
  // Alerts that arrive meanwhile are printed as they come (no prompt is shown during a wait).
  json reply = op == "wait" || op == "peg_wait"
                   ? backend_.call_cancellable(request,
                                               [this] {
                                                 show_alerts(false, false);
                                                 return interrupted();
                                               })
                   : backend_.call(request);
  if (reply.value("cancelled", false))
    reply["error"] = op == "wait" ? selected_ + ": wait cancelled (Ctrl-C)"
                                  : std::string("peg wait cancelled (Ctrl-C)");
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
  InterruptGuard guard;
  int status = 0;
  std::string line;
  while (!quit_ && std::getline(in, line)) {
    if (!execute(line)) {
      status = 1;
      if (!opt_.keep_going) break;
    }
    // Ctrl-C ends a script (even with --keep-going) after cancelling a wait or watch; the
    // console then leaves as at the end of the script.
    if (interrupted()) {
      std::fprintf(stderr, "fms repl: interrupted (Ctrl-C): the script stops here\n");
      status = 1;
      break;
    }
  }
  return status;
}

}  // namespace fms::console
