// The operator console (paper Section 2.4, the human-to-console interface): one command set,
// typed at a readline prompt or read from a script, executed by a Backend that is either the
// vehicle host in this process (HostService, service.h) or `fms serve` over the authenticated
// link (connect()). Every command becomes one request object and its reply one line of output
// (the reply's "text"), or the reply itself with --json, so both backends print the same.
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <istream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "console/commands.h"

namespace CLI {
class App;
}

namespace fms::console {

// What executes the console's requests (docs/link.md lists them).
class Backend {
 public:
  virtual ~Backend() = default;
  // Blocks until the reply; {"ok": false, "error": ...} rather than throwing.
  virtual nlohmann::json call(const nlohmann::json& request) = 0;
  // Telemetry (events, status snapshots, authority, failsafe), on a thread of the backend's.
  virtual void set_telemetry(std::function<void(const nlohmann::json&)> handler) = 0;
  virtual std::string where() const = 0;  // "in-process" or "HOST:PORT"
  // Ends the session; a commanding console over the link releases command first.
  virtual void close() = 0;
  // As call(), but gives up as soon as cancelled() is true (polled every 50 ms), answering
  // {"ok": false, "cancelled": true, ...}; the request itself is not called off (a `wait` the
  // host still runs answers into the void). The default cannot give up.
  virtual nlohmann::json call_cancellable(const nlohmann::json& request,
                                          const std::function<bool()>& cancelled);
  // What leaving the console does to the vehicles in the air, as the end of "quitting ...";
  // empty when it does nothing to them (a telemetry-only console over the link).
  virtual std::string quit_effect() const;
};

// Ctrl-C. While an InterruptGuard lives, SIGINT only sets a flag and writes a byte to
// interrupt_fd() (a self-pipe), both async-signal-safe, so it never ends the process: the
// console clears the line at the prompt, cancels a `wait` or `watch`, and ends a script.
class InterruptGuard {
 public:
  InterruptGuard();   // installs the handler, then unblocks SIGINT in this thread
  ~InterruptGuard();  // the previous handler again
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
};
bool interrupted();      // a Ctrl-C came since clear_interrupt()
void clear_interrupt();  // forgets it and drains the pipe
int interrupt_fd();      // readable after a Ctrl-C; -1 when no guard was ever made

// The link's command-line options, shared by `fms repl` (--connect HOST:PORT, --key FILE)
// and `fms serve` (--port P, --key FILE).
struct LinkArgs {
  std::string key_file;               // --key FILE
  std::string host;                   // --connect's HOST
  std::optional<std::uint16_t> port;  // --port P (0: any free port) or --connect's PORT
};
enum LinkOption : unsigned { kKeyOption = 1, kPortOption = 2, kConnectOption = 4 };
// Declares the `accepted` link options on the command line `app` (CLI11), parsed into `out`,
// which outlives the parse; a malformed value is a usage error naming the option and the text.
void add_link_options(CLI::App& app, unsigned accepted, LinkArgs& out);

// Connects to `fms serve` at the host and port of `args` with the key in its key file (as the
// link checks it). Throws std::runtime_error saying why it could not.
std::unique_ptr<Backend> connect(const LinkArgs& args, bool command);
struct ConsoleOptions {
  bool json = false;         // one JSON object per result
  bool keep_going = false;   // a script runs on after a failed command
  std::string history_file;  // interactive: where the history is kept (empty: none)
  std::FILE* out = stdout;
};

class Console {
 public:
  Console(Backend& backend, ConsoleOptions options);
  ~Console();
  // Executes one line; prints its one line of output; returns false if the command failed.
  // Sets quit() on `quit`.
  bool execute(const std::string& line);
  bool quit() const { return quit_; }
  // Non-interactive: every line of `in` (blank lines and # comments skipped). Exit status:
  // 0 all succeeded, 1 a command failed (the script stops there unless keep_going).
  int run_script(std::istream& in);
  // Interactive, with GNU readline: history, completion, help. Exit status as run_script.
  int run_interactive();
  std::string prompt();
  const std::string& selected() const { return selected_; }

 private:
  enum class ReadEnd { kLine, kEnd, kInterrupted };
  // Interactive: one line from readline (its alternate interface, polled with interrupt_fd()
  // and the alerts' pipe). With live_prompt the prompt is the console's, redrawn with the
  // vehicle's state now whenever alerts are printed above it.
  ReadEnd read_line(const std::string& prompt, std::string& line, bool live_prompt = false);
  // Interactive: prints the alerts (events, authority, failsafes) that telemetry brought since
  // the last call, on the console's thread; at the prompt above it, readline's way (the line
  // cleared, the alerts printed, the prompt and what was typed drawn again).
  void show_alerts(bool at_prompt, bool live_prompt);
  // `quit` and Ctrl-D: with vehicles in the air, asks (interactive) or refuses (a script)
  // unless forced; true when the console may leave.
  // `why` says what quitting would do to them.
  bool may_quit(bool force, std::string& why);
  std::vector<std::string> airborne();
  bool run_watch(double seconds, bool interactive);
  void print(const nlohmann::json& reply);
  void on_telemetry(const nlohmann::json& j);
  // A command the console answers itself (commands.h: door kConsole), its arguments checked.
  nlohmann::json local(Command command, const std::vector<std::string>& words);

  Backend& backend_;
  ConsoleOptions opt_;
  std::string selected_;
  bool quit_ = false;
  bool interactive_ = false;
  std::mutex telemetry_mutex_;
  std::FILE* log_ = nullptr;  // `log FILE`: events as JSON lines
  std::string log_name_;
  bool watching_ = false;
  std::uint64_t watch_lines_ = 0;
  // Interactive: alert lines waiting for the console's thread, which a byte down the pipe
  // wakes (telemetry arrives on a thread of the backend's; readline is not thread-safe).
  std::vector<std::string> alerts_;
  int alert_pipe_[2] = {-1, -1};
};

}  // namespace fms::console
