// The interactive console: GNU readline for line editing, a history file, and completion of
// commands (first word), file names (after load, policy load/swap, reward, prior, log) and VCL
// keywords (after vcl, insert, replace).
#include <readline/history.h>
#include <readline/readline.h>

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

char** complete(const char* text, int start, int /*end*/) {
  const std::string before(rl_line_buffer, static_cast<std::size_t>(start));
  const auto first = before.find_first_not_of(' ');
  rl_attempted_completion_over = 1;  // no file names unless chosen below
  g_candidates.clear();
  if (first == std::string::npos) {
    for (const CommandInfo& c : command_table()) g_candidates.emplace_back(c.name);
    return rl_completion_matches(text, next_candidate);
  }
  const std::string command = before.substr(first, before.find(' ', first) - first);
  if (command == "vcl" || command == "insert" || command == "replace") {
    g_candidates = vcl_keywords();
    return rl_completion_matches(text, next_candidate);
  }
  if (command == "help") {
    for (const CommandInfo& c : command_table()) g_candidates.emplace_back(c.name);
    return rl_completion_matches(text, next_candidate);
  }
  if (command == "policy" && before.find_first_not_of(' ', first + 6) == std::string::npos) {
    g_candidates = {"load", "swap", "rollback", "show"};
    return rl_completion_matches(text, next_candidate);
  }
  if (command == "wait") {
    g_candidates = {"done"};
    return rl_completion_matches(text, next_candidate);
  }
  if (command == "load" || command == "policy" || command == "reward" || command == "prior" ||
      command == "log") {
    rl_attempted_completion_over = 0;
    return rl_completion_matches(text, rl_filename_completion_function);
  }
  return nullptr;
}

}  // namespace

int Console::run_interactive() {
  interactive_ = true;
  rl_readline_name = "fms";
  rl_attempted_completion_function = complete;
  using_history();
  if (!opt_.history_file.empty()) read_history(opt_.history_file.c_str());
  int status = 0;
  std::string last;
  while (!quit_) {
    char* raw = readline(prompt().c_str());
    if (!raw) {  // Ctrl-D
      std::fputs("\n", opt_.out);
      break;
    }
    const std::string line = raw;
    std::free(raw);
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
