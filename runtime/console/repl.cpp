// The interactive console: GNU readline for line editing, a history file, and completion of
// commands (first word), file names (after load, policy load/swap, reward, prior, log) and VCL
// keywords (after vcl, insert, replace). Ctrl-C clears the line, as in bash: readline's
// alternate (callback) interface reads the terminal, polled together with the self-pipe that
// the SIGINT handler writes to (InterruptGuard), so the handler itself does nothing unsafe.
#include <fcntl.h>
#include <poll.h>
#include <readline/history.h>
#include <readline/readline.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "console/console.h"

namespace fms::console {

namespace {

// Readline's generators are plain functions: the candidates of the word being completed.
std::vector<std::string> g_candidates;
std::size_t g_next = 0;

char* next_candidate(const char* text, int state) {
  if (state == 0) g_next = 0;
  const std::size_t n = std::strlen(text);
  while (g_next < g_candidates.size()) {
    const std::string& c = g_candidates[g_next++];
    if (c.compare(0, n, text) == 0) return ::strdup(c.c_str());
  }
  return nullptr;
}

// What the word completes to comes from the command table (console::complete).
char** complete_line(const char* text, int start, int /*end*/) {
  const Completion c = complete(std::string_view(rl_line_buffer, static_cast<std::size_t>(start)));
  rl_attempted_completion_over = c.files ? 0 : 1;  // no file names unless the table says so
  if (c.files) return rl_completion_matches(text, rl_filename_completion_function);
  g_candidates = c.words;
  return g_candidates.empty() ? nullptr : rl_completion_matches(text, next_candidate);
}

// The line readline's callback handed over, once it has (g_line_end: Ctrl-D on an empty line).
bool g_line_done = false;
bool g_line_end = false;
std::string g_line;

void on_line(char* raw) {
  g_line_done = true;
  g_line_end = raw == nullptr;
  g_line.clear();
  if (raw) {
    g_line.assign(raw);
    std::free(raw);
  }
  // Back to the terminal's own mode while the command runs: Ctrl-C is then a signal again.
  rl_callback_handler_remove();
}

}  // namespace

void Console::show_alerts(bool at_prompt, bool live_prompt) {
  std::vector<std::string> lines;
  {
    std::lock_guard lock(telemetry_mutex_);
    lines.swap(alerts_);
    char buf[256];
    if (alert_pipe_[0] >= 0)
      while (::read(alert_pipe_[0], buf, sizeof buf) > 0) {
      }
  }
  if (lines.empty()) return;
  // The prompt with the vehicle's state now (a request to the backend: asked before drawing).
  const std::string now = at_prompt && live_prompt ? prompt() : std::string();
  if (at_prompt) rl_clear_visible_line();  // the prompt and the line typed so far, kept
  for (const std::string& l : lines) std::fprintf(opt_.out, "%s\n", l.c_str());
  std::fflush(opt_.out);
  if (!at_prompt) return;
  if (live_prompt) rl_set_prompt(now.c_str());
  rl_on_new_line();
  rl_redisplay();
}

Console::ReadEnd Console::read_line(const std::string& prompt, std::string& line,
                                    bool live_prompt) {
  clear_interrupt();          // a Ctrl-C during the last command was for that command
  show_alerts(false, false);  // those that came during the last command, before the prompt
  g_line_done = false;
  rl_callback_handler_install(prompt.c_str(), on_line);
  while (!g_line_done) {
    pollfd p[3] = {
        {STDIN_FILENO, POLLIN, 0}, {interrupt_fd(), POLLIN, 0}, {alert_pipe_[0], POLLIN, 0}};
    if (::poll(p, 3, -1) < 0) {
      if (errno == EINTR) continue;
      rl_callback_handler_remove();
      return ReadEnd::kEnd;
    }
    if (interrupted()) {
      // As bash: show ^C, forget the line, a fresh prompt.
      clear_interrupt();
      rl_echo_signal_char(SIGINT);
      rl_free_line_state();
      rl_callback_sigcleanup();
      rl_replace_line("", 0);
      rl_crlf();
      rl_callback_handler_remove();
      return ReadEnd::kInterrupted;
    }
    if (p[2].revents & POLLIN) show_alerts(true, live_prompt);
    if (p[0].revents & (POLLIN | POLLHUP | POLLERR)) rl_callback_read_char();
  }
  if (g_line_end) return ReadEnd::kEnd;
  line = g_line;
  return ReadEnd::kLine;
}

int Console::run_interactive() {
  {
    std::lock_guard lock(telemetry_mutex_);
    if (alert_pipe_[0] < 0 && ::pipe2(alert_pipe_, O_CLOEXEC | O_NONBLOCK) != 0)
      alert_pipe_[0] = alert_pipe_[1] = -1;
    interactive_ = true;
  }
  InterruptGuard guard;
  rl_readline_name = "fms";
  rl_attempted_completion_function = complete_line;
  rl_catch_signals = 0;  // SIGINT is the console's (InterruptGuard), not readline's
  using_history();
  if (!opt_.history_file.empty()) read_history(opt_.history_file.c_str());
  int status = 0;
  std::string last;
  while (!quit_) {
    std::string line;
    const ReadEnd end = read_line(prompt(), line, /*live_prompt=*/true);
    if (end == ReadEnd::kInterrupted) continue;
    if (end == ReadEnd::kEnd) {  // Ctrl-D: as quit, asking first with vehicles in the air
      std::fputs("\n", opt_.out);
      std::string why;
      if (may_quit(false, why)) break;
      continue;
    }
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    if (line != last) {
      add_history(line.c_str());
      if (!opt_.history_file.empty()) {
        // Appended line by line, so a console that is killed keeps what was typed.
        if (append_history(1, opt_.history_file.c_str()) != 0)
          write_history(opt_.history_file.c_str());
        history_truncate_file(opt_.history_file.c_str(), 1000);
      }
      last = line;
    }
    if (!execute(line)) status = 1;
  }
  return status;
}

}  // namespace fms::console
