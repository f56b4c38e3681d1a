// The executable documentation: parsing the Markdown, the masking rule, running the commands.
// The format is README.md's "Examples in the docs run"; doc_examples.h sums it up.
#include "doc_examples.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>
#include <thread>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace fms::docs {

namespace fs = std::filesystem;

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

namespace {

std::string rstrip(std::string s) {
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.pop_back();
  return s;
}

std::string trim(const std::string& s) {
  const std::size_t b = s.find_first_not_of(" \t");
  return b == std::string::npos ? std::string() : rstrip(s.substr(b));
}

std::vector<std::string> words_of(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

// A command line goes on after one that ends in "\", "|" or "&&".
bool continues(const std::string& line) {
  const std::string t = rstrip(line);
  return t.ends_with("\\") || t.ends_with("|") || t.ends_with("&&");
}

std::string join_continued(std::string a, const std::string& b) {
  a = rstrip(a);
  if (a.ends_with("\\")) a.pop_back();
  return rstrip(a) + " " + trim(b);
}

// What a shell-looking line starts with: a block holding one must be marked.
bool looks_like_shell(const std::string& line) {
  static const std::regex kShell(
      R"(^\s*(\$ |fms |vclc |build/|build-[a-z]+/|bash |sh |mpirun |OMPI_|\./|printf |openssl |cmake |ctest ))");
  return std::regex_search(line, kShell);
}

// "$ CMD  # exit N": N, and CMD without a final "&" (then background).
Command make_command(int line, std::string text) {
  Command c;
  c.line = line;
  static const std::regex kExit(R"(\s+#\s*exit\s+([0-9]+)\b[^#]*$)");
  std::smatch m;
  if (std::regex_search(text, m, kExit)) c.expect_status = std::stoi(m[1]);
  std::string code = text;
  const std::size_t hash = code.find(" #");
  if (hash != std::string::npos) code = code.substr(0, hash);
  code = rstrip(code);
  if (code.ends_with("&") && !code.ends_with("&&")) {
    c.background = true;
    code.pop_back();
    text = rstrip(code);
  }
  c.text = rstrip(text);
  const std::vector<std::string> w = words_of(code);
  c.heredoc = w.size() == 2 && w[0] == "cat";
  return c;
}

const std::regex& prompt_regex() {
  static const std::regex kPrompt(R"(^fms(?: \S+ \[[^\]]*\])?> (.*)$)");
  return kPrompt;
}

void parse_block(Block b, Doc& doc) {
  const std::string where = b.file + ":" + std::to_string(b.line) + ": ";
  if (b.illustration) {
    if (b.reason.empty())
      doc.problems.push_back(where +
                             "an illustration says why it is not run: 'illustration (WHY)'");
    doc.illustrations.push_back(b);
    return;
  }
  if (b.lang == "usage") {
    doc.usages.push_back(b);
    return;
  }
  if (b.lang == "json" && !b.words.empty() && b.words[0].starts_with("link-")) {
    ++doc.other_checked;
    return;
  }
  if (b.lang == "bash" || b.lang == "shell" || b.lang == "shell-session") {
    doc.problems.push_back(where + "'```" + b.lang +
                           "': mark shell examples ```console (commands and output) or ```sh "
                           "(commands only)");
    return;
  }
  if (b.lang != "console" && b.lang != "sh") {
    for (const std::string& l : b.body) {
      if (trim(l).empty()) continue;
      if (looks_like_shell(l))
        doc.problems.push_back(where + "a shell example in an unmarked block ('" + trim(l) +
                               "'): mark it ```console, ```sh, ```usage or illustration (WHY)");
      break;
    }
    return;
  }
  Example ex;
  ex.compare_output = b.lang == "console";
  for (std::size_t i = 0; i < b.body.size(); ++i) {
    const std::string& l = b.body[i];
    const int line = b.line + 1 + static_cast<int>(i);
    if (b.lang == "console") {
      if (l.starts_with("$ ")) {
        std::string text = l.substr(2);
        while (continues(text) && i + 1 < b.body.size()) text = join_continued(text, b.body[++i]);
        ex.commands.push_back(make_command(line, text));
      } else if (ex.commands.empty()) {
        if (!trim(l).empty())
          doc.problems.push_back(b.file + ":" + std::to_string(line) +
                                 ": output before the block's first '$ ' command");
      } else {
        ex.commands.back().expected.push_back(rstrip(l));
      }
    } else {  // sh: every line a command, "#" lines comments
      const std::string t = trim(l);
      if (t.empty() || t.starts_with("#")) continue;
      std::string text = t;
      while (continues(text) && i + 1 < b.body.size()) text = join_continued(text, b.body[++i]);
      ex.commands.push_back(make_command(line, text));
    }
  }
  if (ex.commands.empty()) {
    doc.problems.push_back(where + "a ```" + b.lang + " block with no command");
    return;
  }
  // A console session: "$ fms repl ..." and the lines typed after its prompts.
  const Command& first = ex.commands.front();
  if (ex.compare_output && ex.commands.size() == 1 && first.text.starts_with("fms repl") &&
      std::any_of(first.expected.begin(), first.expected.end(),
                  [](const std::string& l) { return std::regex_match(l, prompt_regex()); })) {
    ex.session = true;
    ex.session_command = "$ " + first.text;
  }
  ex.block = std::move(b);
  doc.examples.push_back(std::move(ex));
}

}  // namespace

namespace {

// The options a synopsis, a usage line or a table cell names, each with whether it stands
// outside [...]: "-o", "--emit", "--T" (a word opening with '-' and a letter, after a blank, a
// bracket, '`' or '|').
std::vector<std::pair<std::string, bool>> options_with_depth(const std::string& text) {
  std::vector<std::pair<std::string, bool>> out;
  int depth = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '[') ++depth;
    if (c == ']') depth = std::max(0, depth - 1);
    const bool starts = c == '-' && (i == 0 || std::strchr(" \t[(|`", text[i - 1]) != nullptr);
    if (!starts) continue;
    std::size_t j = i;
    while (j < text.size() && text[j] == '-') ++j;
    if (j - i > 2 || j == text.size() || !std::isalpha(static_cast<unsigned char>(text[j])))
      continue;
    std::size_t k = j;
    while (k < text.size() && (std::isalnum(static_cast<unsigned char>(text[k])) || text[k] == '-'))
      ++k;
    out.emplace_back(text.substr(i, k - i), depth == 0);
    i = k - 1;
  }
  return out;
}

}  // namespace

std::vector<std::string> options_in(const std::string& text) {
  std::vector<std::string> out;
  for (const auto& [o, outside] : options_with_depth(text)) out.push_back(o);
  return out;
}

Doc parse_doc(const std::string& text, const std::string& file) {
  Doc doc;
  doc.file = file;
  const std::vector<std::string> lines = split_lines(text);
  static const std::regex kOpen(R"(^( {0,3})```\s*([^`]*)$)");
  bool blank_before = true;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    std::smatch m;
    if (std::regex_match(lines[i], m, kOpen)) {
      Block b;
      b.file = file;
      b.line = static_cast<int>(i) + 1;
      const std::string indent = m[1];
      std::string info = trim(m[2]);
      std::vector<std::string> w = words_of(info);
      if (!w.empty()) {
        b.lang = w[0];
        b.words.assign(w.begin() + 1, w.end());
      }
      const std::size_t ill = info.find("illustration");
      if (ill != std::string::npos) {
        b.illustration = true;
        const std::string rest = trim(info.substr(ill + 12));
        if (rest.size() > 2 && rest.front() == '(' && rest.back() == ')')
          b.reason = rest.substr(1, rest.size() - 2);
      }
      b.mask_figures = std::find(b.words.begin(), b.words.end(), "mask-figures") != b.words.end();
      std::size_t j = i + 1;
      for (; j < lines.size() && trim(lines[j]) != "```"; ++j) {
        std::string l = lines[j];
        if (l.starts_with(indent)) l = l.substr(indent.size());
        b.body.push_back(l);
      }
      if (j == lines.size())
        doc.problems.push_back(file + ":" + std::to_string(b.line) + ": the block is not closed");
      parse_block(std::move(b), doc);
      i = j;
      blank_before = true;
      continue;
    }
    // The options the text names: code spans opening with one ("`--wind N,E[,G]`").
    for (std::size_t at = lines[i].find('`'); at != std::string::npos;) {
      const std::size_t end = lines[i].find('`', at + 1);
      if (end == std::string::npos) break;
      const std::string span = lines[i].substr(at + 1, end - at - 1);
      const std::vector<std::string> named = options_in(span);
      if (span.starts_with("-") && !named.empty() && span.starts_with(named[0]))
        doc.named_options.push_back(named[0]);
      at = lines[i].find('`', end + 1);
    }
    // An indented code block that holds a command: it must be fenced and marked.
    if (blank_before && lines[i].starts_with("    ") && looks_like_shell(lines[i]))
      doc.problems.push_back(file + ":" + std::to_string(i + 1) +
                             ": a shell example in an indented block ('" + trim(lines[i]) +
                             "'): fence it ```console, ```sh, ```usage or illustration (WHY)");
    blank_before = trim(lines[i]).empty() || (blank_before && lines[i].starts_with("    "));
  }
  return doc;
}

std::string mask_figures(const std::string& text) {
  std::string s = std::regex_replace(text, std::regex(R"(-?[0-9]+\.[0-9]+(e-?[0-9]+)?)"), "#");
  s = std::regex_replace(s, std::regex(R"([0-9]+%)"), "#%");
  return std::regex_replace(s, std::regex(R"(heading -?[0-9]+ deg)"), "heading # deg");
}

bool line_matches(const std::string& pattern_in, const std::string& got_in, bool figures) {
  const std::string pattern = rstrip(figures ? mask_figures(pattern_in) : pattern_in);
  const std::string got = rstrip(figures ? mask_figures(got_in) : got_in);
  static const std::string kAny = "[..]";
  std::vector<std::string> pieces;
  for (std::size_t at = 0;;) {
    const std::size_t next = pattern.find(kAny, at);
    pieces.push_back(pattern.substr(at, next == std::string::npos ? std::string::npos : next - at));
    if (next == std::string::npos) break;
    at = next + kAny.size();
  }
  if (pieces.size() == 1) return pattern == got;
  const std::string& head = pieces.front();
  const std::string& tail = pieces.back();
  if (got.size() < head.size() + tail.size() || !got.starts_with(head) || !got.ends_with(tail))
    return false;
  std::size_t at = head.size();
  const std::size_t end = got.size() - tail.size();
  for (std::size_t k = 1; k + 1 < pieces.size(); ++k) {
    const std::size_t found = got.find(pieces[k], at);
    if (found == std::string::npos || found + pieces[k].size() > end) return false;
    at = found + pieces[k].size();
  }
  return true;
}

bool lines_match(const std::vector<std::string>& expected, const std::vector<std::string>& got,
                 bool figures, std::string& diff) {
  // Edit distance with "..." matching any run of printed lines for free; the cheapest
  // alignment is both the verdict (cost 0) and the diff.
  const std::size_t n = expected.size(), m = got.size();
  const auto dots = [&](std::size_t i) { return trim(expected[i]) == "..."; };
  std::vector<std::vector<int>> cost(n + 1, std::vector<int>(m + 1, 0));
  std::vector<std::vector<char>> same(n, std::vector<char>(m, 0));
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < m; ++j)
      same[i][j] = !dots(i) && line_matches(expected[i], got[j], figures);
  for (std::size_t i = n + 1; i-- > 0;) {
    for (std::size_t j = m + 1; j-- > 0;) {
      if (i == n && j == m) continue;
      int best = 1 << 29;
      if (i < n && dots(i)) {
        best = std::min(best, cost[i + 1][j]);
        if (j < m) best = std::min(best, cost[i][j + 1]);
      } else {
        if (i < n && j < m && same[i][j]) best = std::min(best, cost[i + 1][j + 1]);
        if (i < n) best = std::min(best, 1 + cost[i + 1][j]);
      }
      if (j < m) best = std::min(best, 1 + cost[i][j + 1]);
      cost[i][j] = best;
    }
  }
  diff.clear();
  std::size_t i = 0, j = 0;
  bool in_dots = false;
  while (i < n || j < m) {
    if (i < n && dots(i)) {
      if (j < m && cost[i][j] == cost[i][j + 1]) {
        if (!in_dots) diff += "  ...\n";
        in_dots = true;
        ++j;
        continue;
      }
      if (!in_dots) diff += "  ...\n";
      in_dots = false;
      ++i;
      continue;
    }
    in_dots = false;
    if (i < n && j < m && same[i][j] && cost[i][j] == cost[i + 1][j + 1]) {
      diff += "  " + got[j] + "\n";
      ++i, ++j;
    } else if (i < n && cost[i][j] == 1 + cost[i + 1][j]) {
      diff += "- " + expected[i] + "\n";
      ++i;
    } else {
      diff += "+ " + got[j] + "\n";
      ++j;
    }
  }
  return cost[0][0] == 0;
}

void make_scratch(Setup& setup, const std::string& name) {
  std::string safe = name;
  for (char& c : safe)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  setup.scratch =
      (fs::temp_directory_path() / ("fms_docs_" + std::to_string(::getpid()) + "_" + safe))
          .string();
  fs::remove_all(setup.scratch);
  fs::create_directories(setup.scratch + "/.bin");
  for (const auto& entry : fs::directory_iterator(setup.source_dir)) {
    const std::string n = entry.path().filename().string();
    if (n == ".git" || n == "build") continue;
    fs::create_symlink(entry.path(), setup.scratch + "/" + n);
  }
  fs::create_directory_symlink(setup.binary_dir, setup.scratch + "/build");
  for (const auto& [tool, exe] : setup.tools)
    fs::create_symlink(exe, setup.scratch + "/.bin/" + tool);
}

void remove_scratch(const Setup& setup) {
  std::error_code ec;
  if (!setup.scratch.empty()) fs::remove_all(setup.scratch, ec);  // links, not their targets
}

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// bash -c COMMAND in the scratch directory, stdout and stderr into `out_path` (both
// line-buffered through stdbuf, so they interleave as on a terminal), in a process group of
// its own so that everything it started can be stopped.
pid_t spawn(const Setup& setup, const std::string& command, const std::string& out_path) {
  std::vector<std::string> env;
  const char* path = std::getenv("PATH");
  const char* asan = std::getenv("ASAN_OPTIONS");
  for (char** e = environ; *e; ++e) {
    const std::string v = *e;
    if (v.starts_with("PATH=") || v.starts_with("HOME=") || v.starts_with("ASAN_OPTIONS=") ||
        v.starts_with("PWD=") || v.starts_with("OLDPWD="))
      continue;
    env.push_back(v);
  }
  env.push_back("PATH=" + setup.scratch + "/.bin:" + (path ? path : "/usr/bin:/bin"));
  env.push_back("HOME=" + setup.scratch);
  env.push_back("PWD=" + setup.scratch);
  // libstdbuf is preloaded: a sanitized tool must not insist on coming first.
  env.push_back(std::string("ASAN_OPTIONS=") + (asan ? std::string(asan) + ":" : "") +
                "verify_asan_link_order=0");
  std::vector<char*> envp;
  for (std::string& v : env) envp.push_back(v.data());
  envp.push_back(nullptr);
  std::vector<std::string> args;
  if (fs::exists("/usr/bin/stdbuf")) args = {"/usr/bin/stdbuf", "-oL", "-eL"};
  args.insert(args.end(), {"/bin/bash", "-c", command});
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setpgid(0, 0);
    if (::chdir(setup.scratch.c_str()) != 0) ::_exit(126);
    const int in = ::open("/dev/null", O_RDONLY);
    const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (in < 0 || out < 0) ::_exit(126);
    ::dup2(in, 0);
    ::dup2(out, 1);
    ::dup2(out, 2);
    ::close(in);
    ::close(out);
    ::execve(argv[0], argv.data(), envp.data());
    ::_exit(127);
  }
  if (pid > 0) ::setpgid(pid, pid);
  return pid;
}

// Waits for `pid` up to `timeout_s`; the exit status, -1 if it died of a signal or was killed.
int wait_for(pid_t pid, double timeout_s, bool& timed_out) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  int raw = 0;
  for (;;) {
    const pid_t r = ::waitpid(pid, &raw, WNOHANG);
    if (r == pid) break;
    if (r < 0 && errno != EINTR) return -1;
    if (std::chrono::steady_clock::now() > until) {
      // SIGTERM first, so that a build or a compiler it ran cleans up after itself.
      timed_out = true;
      ::kill(-pid, SIGTERM);
      for (int i = 0; i < 300 && ::waitpid(pid, &raw, WNOHANG) != pid; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      ::kill(-pid, SIGKILL);
      ::waitpid(pid, &raw, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(-pid, SIGKILL);  // whatever it left running
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

void stop(pid_t pid) {
  ::kill(-pid, SIGTERM);
  bool timed_out = false;
  wait_for(pid, 5, timed_out);
}

std::string out_file(const Setup& setup, std::size_t n) {
  return setup.scratch + "/.bin/out" + std::to_string(n) + ".txt";
}

std::string quote_lines(const std::vector<std::string>& lines) {
  std::string s;
  for (const std::string& l : lines) s += "    " + l + "\n";
  return s;
}

}  // namespace

Outcome run_shell(const Setup& setup, const std::string& command) {
  static std::size_t counter = 0;
  const std::string out = out_file(setup, counter++);
  Outcome o;
  const pid_t pid = spawn(setup, command, out);
  if (pid < 0) {
    o.output = std::string("cannot start bash: ") + std::strerror(errno);
    return o;
  }
  o.status = wait_for(pid, setup.timeout_s, o.timed_out);
  o.output = slurp(out);
  std::error_code ec;
  fs::remove(out, ec);
  return o;
}

std::vector<std::string> run_example(const Setup& setup, const Example& ex,
                                     std::map<std::string, Outcome>& cache) {
  std::vector<std::string> failures;
  const Block& b = ex.block;
  if (ex.session) {
    std::string error;
    std::string body;
    for (const std::string& l : b.body) body += l + "\n";
    const std::string produced = run_console_session(ex, error);
    if (!error.empty()) {
      failures.push_back(b.file + ":" + std::to_string(b.line) + ": " + error);
      return failures;
    }
    std::string diff;
    if (!lines_match(split_lines(body), split_lines(produced), b.mask_figures, diff))
      failures.push_back(b.file + ":" + std::to_string(b.line + 1) + ": the console session `" +
                         ex.session_command +
                         "` is not what the console prints (- the doc, + the console)\n" + diff);
    return failures;
  }
  struct Background {
    pid_t pid;
    std::string out;
  };
  std::vector<Background> background;
  static std::size_t bg_counter = 0;
  for (const Command& c : ex.commands) {
    const std::string where = b.file + ":" + std::to_string(c.line) + ": `" + c.text + "`";
    if (c.heredoc) {
      const std::string name = words_of(c.text)[1];
      const fs::path p = fs::path(setup.scratch) / name;
      if (!fs::exists(p) && !c.expected.empty()) {
        std::ofstream f(p);
        for (const std::string& l : c.expected) f << l << "\n";
      }
    }
    if (c.background) {
      const std::string out = setup.scratch + "/.bin/bg" + std::to_string(bg_counter++) + ".txt";
      const pid_t pid = spawn(setup, c.text, out);
      if (pid < 0) {
        failures.push_back(where + ": cannot start it");
        break;
      }
      background.push_back({pid, out});
      // Its shown lines, awaited (a server's "listening on"): then the next command runs.
      const std::size_t want = static_cast<std::size_t>(
          std::count_if(c.expected.begin(), c.expected.end(),
                        [](const std::string& l) { return trim(l) != "..."; }));
      std::string text;
      const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
      for (;;) {
        text = slurp(out);
        const std::size_t complete =
            static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
        int raw = 0;
        if (complete >= want || std::chrono::steady_clock::now() > until ||
            ::waitpid(pid, &raw, WNOHANG) == pid)
          break;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      text = text.substr(0, text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1);
      std::string diff;
      if (ex.compare_output && !lines_match(c.expected, split_lines(text), b.mask_figures, diff)) {
        failures.push_back(where +
                           " (in the background) printed other lines (- the doc, + "
                           "printed)\n" +
                           diff);
        break;
      }
      continue;
    }
    auto cached = cache.find(c.text);
    const Outcome o = cached != cache.end() ? cached->second : run_shell(setup, c.text);
    if (cached == cache.end() && !c.heredoc) cache[c.text] = o;
    const std::vector<std::string> got = split_lines(o.output);
    if (o.timed_out) {
      failures.push_back(where + ": did not finish in " + std::to_string(setup.timeout_s) +
                         " s; printed:\n" + quote_lines(got));
      break;
    }
    std::string diff;
    const bool output_ok = !ex.compare_output || lines_match(c.expected, got, b.mask_figures, diff);
    if (o.status != c.expect_status) {
      failures.push_back(where + ": exit status " + std::to_string(o.status) + ", the doc says " +
                         std::to_string(c.expect_status) +
                         (c.expect_status == 0 ? " (no '# exit N')" : "") + "; printed:\n" +
                         quote_lines(got));
      break;  // what follows may depend on it, as in a reader's shell
    }
    if (!output_ok) {
      failures.push_back(where +
                         ": printed other lines than the doc shows (- the doc, + "
                         "printed)\n" +
                         diff);
    }
  }
  for (const Background& bg : background) stop(bg.pid);
  return failures;
}

bool Help::has(const std::string& option) const {
  for (const std::vector<std::string>& names : options)
    if (std::find(names.begin(), names.end(), option) != names.end()) return true;
  return false;
}

Help parse_help(const std::string& text) {
  Help h;
  std::string section;
  for (const std::string& l : split_lines(text)) {
    if (l.starts_with("usage:")) {
      // Its options are the command's (a hand-written usage line lists them only there);
      // those outside [...] are required.
      for (const auto& [o, outside] : options_with_depth(l.substr(6))) {
        if (!h.has(o)) h.options.push_back({o});
        if (outside) h.required.push_back(o);
      }
      continue;
    }
    if (!l.empty() && l[0] != ' ') {
      section = rstrip(l);
      continue;
    }
    // "  -h, --help            this text", "  --centre, --center N,E": the names, up to the
    // first word that is not one. Descriptions go on at a deeper indent.
    if (l.starts_with("  -")) {
      std::vector<std::string> names;
      for (std::string w : words_of(l)) {
        if (!w.starts_with("-")) break;
        if (w.ends_with(",")) w.pop_back();
        names.push_back(w);
      }
      std::erase_if(h.options, [&](const std::vector<std::string>& o) {
        return o.size() == 1 && std::find(names.begin(), names.end(), o[0]) != names.end();
      });
      h.options.push_back(names);
    } else if (section == "commands:" && l.size() > 2 && l[2] != ' ') {
      h.commands.push_back(words_of(l)[0]);
    }
  }
  return h;
}

std::vector<Synopsis> synopses_of(const Block& usage) {
  std::vector<Synopsis> out;
  for (std::size_t i = 0; i < usage.body.size(); ++i) {
    std::string l = usage.body[i];
    const std::size_t hash = l.find(" #");
    if (hash != std::string::npos) l = l.substr(0, hash);
    if (trim(l).empty()) continue;
    if ((l[0] == ' ' || l[0] == '\t') && !out.empty()) {
      out.back().text += " " + trim(l);
      continue;
    }
    Synopsis s;
    s.file = usage.file;
    s.line = usage.line + 1 + static_cast<int>(i);
    s.text = trim(l);
    out.push_back(s);
  }
  for (Synopsis& s : out) {
    s.words = words_of(s.text);
    for (const auto& [o, outside] : options_with_depth(s.text)) {
      s.options.push_back(o);
      if (outside) s.shown_required.push_back(o);
    }
  }
  return out;
}

UsageReport check_usages(const std::vector<Doc>& docs, const std::vector<std::string>& roots,
                         const HelpSource& help) {
  UsageReport r;
  std::map<std::string, std::optional<Help>> helps;
  const auto help_of = [&](const std::string& command) -> const std::optional<Help>& {
    auto it = helps.find(command);
    if (it == helps.end()) {
      const std::optional<std::string> text = help(command);
      it = helps.emplace(command, text ? std::optional<Help>(parse_help(*text)) : std::nullopt)
               .first;
    }
    return it->second;
  };
  const auto named = [](const std::vector<std::string>& names, const std::vector<std::string>& in) {
    return std::any_of(names.begin(), names.end(), [&](const std::string& n) {
      return std::find(in.begin(), in.end(), n) != in.end();
    });
  };
  for (const Doc& doc : docs) {
    // The options each command's synopses in this doc name, and where its first one is.
    std::map<std::string, std::vector<std::string>> shown;
    std::map<std::string, int> first_line;
    for (const Block& b : doc.usages) {
      ++r.blocks;
      for (const Synopsis& s : synopses_of(b)) {
        ++r.synopses;
        const std::string where = s.file + ":" + std::to_string(s.line) + ": ";
        std::string command = s.words[0];
        const std::optional<Help>* h = &help_of(command);
        if (!*h) {
          r.failures.push_back(where + "`" + command + " --help` cannot be run");
          continue;
        }
        for (std::size_t w = 1; w < s.words.size(); ++w) {
          const std::vector<std::string>& subs = (**h).commands;
          if (std::find(subs.begin(), subs.end(), s.words[w]) == subs.end()) break;
          command += " " + s.words[w];
          h = &help_of(command);
          if (!*h) break;
        }
        if (!*h) {
          r.failures.push_back(where + "`" + command + " --help` cannot be run");
          continue;
        }
        if (!(**h).commands.empty()) {
          r.failures.push_back(where + "`" + s.text + "`: `" + command +
                               "` has commands; a synopsis names one of them");
          continue;
        }
        r.commands.insert(command);
        first_line.emplace(command, s.line);
        auto& mine = shown[command];
        mine.insert(mine.end(), s.options.begin(), s.options.end());
        for (const std::string& o : s.options)
          if (!(**h).has(o))
            r.failures.push_back(where + "`" + s.text + "`: " + o + " is not an option of `" +
                                 command + "` (its --help does not list it)");
        for (const std::string& o : (**h).required)
          if (std::find(s.shown_required.begin(), s.shown_required.end(), o) ==
              s.shown_required.end())
            r.failures.push_back(where + "`" + s.text + "`: `" + command + "` requires " + o +
                                 " (its --help's usage line); the synopsis does not show it, "
                                 "or shows it in [...]");
      }
    }
    for (const auto& [command, options] : shown) {
      for (const std::vector<std::string>& names : (*help_of(command)).options) {
        if (named(names, {"--help"}) || named(names, options) || named(names, doc.named_options))
          continue;
        r.failures.push_back(
            doc.file + ":" + std::to_string(first_line[command]) + ": `" + command +
            " --help` lists " + names.back() +
            ", which this doc names in no synopsis of it and no `--option` code span");
      }
    }
  }
  // Every command without subcommands has a synopsis somewhere.
  std::vector<std::string> todo(roots.rbegin(), roots.rend());
  while (!todo.empty()) {
    const std::string command = todo.back();
    todo.pop_back();
    const std::optional<Help>& h = help_of(command);
    if (!h) {
      r.failures.push_back("`" + command + " --help` cannot be run");
      continue;
    }
    for (auto it = h->commands.rbegin(); it != h->commands.rend(); ++it)
      todo.push_back(command + " " + *it);
    if (h->commands.empty() && !r.commands.contains(command))
      r.failures.push_back("`" + command + "` has no ```usage synopsis in README.md or docs/*.md");
  }
  return r;
}

}  // namespace fms::docs
