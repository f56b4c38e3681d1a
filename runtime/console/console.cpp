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

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

json fail(const std::string& why) {
  return {{"ok", false}, {"error", why}};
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

// The longest `wait` or `watch` at once: a day of simulated time.
constexpr double kMaxWaitS = 24 * 3600.0;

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

json Console::local(Command command, const std::vector<std::string>& words) {
  switch (command) {
    case Command::help: {
      if (words.size() == 2) {
        const CommandInfo* c = find_command(words[1]);
        if (!c)
          return fail("no command '" + words[1] + "'" + did_you_mean(words[1]) +
                      " (help lists them)");
        return {{"ok", true}, {"command", c->name}, {"text", help_text(*c)}};
      }
      std::string names;
      for (const CommandInfo& c : command_table())
        names += (names.empty() ? "" : " ") + std::string(c.name);
      return {{"ok", true}, {"text", "commands: " + names + " ('help COMMAND' for one)"}};
    }
    case Command::quit: {
      std::string refusal;
      if (!may_quit(words.size() == 2, refusal)) {
        if (interactive_) return {{"ok", true}, {"text", "not quitting"}};
        return fail(refusal + " ('quit --force' quits anyway)");
      }
      quit_ = true;
      return {{"ok", true}, {"text", "bye"}};
    }
    case Command::use: {
      const json v = backend_.call({{"op", "vehicles"}});
      if (!v.value("ok", false)) return v;
      for (const json& x : v["vehicles"])
        if (x.value("name", std::string()) == words[1]) {
          selected_ = words[1];
          return {{"ok", true}, {"vehicle", selected_}, {"text", "using " + selected_}};
        }
      return fail("no vehicle '" + words[1] + "' ('vehicles' lists them)");
    }
    case Command::log: {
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
    case Command::watch: {
      const double s = words.size() == 2 ? std::stod(words[1]) : 0.0;
      if (!interactive_ && s <= 0)
        return fail("watch in a script needs SECONDS (there is no Enter to end it)");
      if (s > kMaxWaitS)
        return fail("watch: at most " + std::to_string(static_cast<int>(kMaxWaitS)) +
                    " s (24 h) at once");
      run_watch(s, interactive_);
      return {{"ok", true}, {"text", "watch ended"}};
    }
    default:
      return fail("internal error: '" + words[0] + "' is no command of the console's own");
  }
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
  const LineWords split = split_line(line);
  const std::vector<std::string>& words = split.words;
  const ParsedLine parsed = parse_line(words, split.rest, selected_);
  if (!parsed.error.empty() || !parsed.command) {
    print(fail(parsed.error));
    return false;
  }
  if (parsed.request.is_null()) {
    const json r = local(parsed.command->command, words);
    print(r);
    return r.value("ok", false);
  }
  const json& request = parsed.request;
  const std::string op = request.value("op", std::string());
  const RequestInfo* asked = find_request(op);
  // A request that lasts (a wait) is the one Ctrl-C gives up (the console stops waiting).
  // Alerts that arrive meanwhile are printed as they come (no prompt is shown during a wait).
  const bool lasts = asked && asked->lasts == Lasts::kUntilDone;
  json reply = lasts ? backend_.call_cancellable(request,
                                                 [this] {
                                                   show_alerts(false, false);
                                                   return interrupted();
                                                 })
                     : backend_.call(request);
  if (reply.value("cancelled", false)) {
    std::string what = op;
    std::replace(what.begin(), what.end(), '_', ' ');
    reply["error"] = (asked->target == Target::kVehicle ? selected_ + ": " : std::string()) + what +
                     " cancelled (Ctrl-C)";
  }
  if (parsed.command->door == Door::kLink && reply.value("ok", false) && !reply.contains("text"))
    reply["text"] = reply.value("commander", false) ? "this console commands"
                                                    : "this console has telemetry only";
  if (parsed.command->command == Command::spawn && reply.value("ok", false) && selected_.empty())
    selected_ = words[1];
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
