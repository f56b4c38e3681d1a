// docs/operator-guide.md's sample console sessions, produced by the console itself: every block
// marked ```console fms-repl-sample (typed lines after the prompt) or ```console
// fms-script-sample (a script and the output of `fms repl --script`) is run again through the
// console (console::Console on HostService, the real vehicle host in this process, as `fms
// repl` runs it) and must equal the doc's text once the figures that depend on the moment are
// masked as the golden transcripts mask them (golden_test.sh): every decimal number, every
// percentage, every heading. FMS_UPDATE_DOCS=1 writes the real output into the doc's blocks,
// and then fails, so that a rewrite is always looked at.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "console/console.h"
#include "console/service.h"
#include "host/host.h"
#include "link/key.h"

namespace {

const char* kGuide = FMS_SOURCE_DIR "/docs/operator-guide.md";

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct Sample {
  std::string kind;       // "repl" or "script"
  std::size_t begin = 0;  // the body's first character in the doc
  std::size_t end = 0;    // one past its last (the closing fence's first)
  int line = 0;           // the opening fence's line, 1-based
  std::string body;
};

std::vector<Sample> samples(const std::string& doc) {
  std::vector<Sample> out;
  static const std::regex kFence("```console fms-(repl|script)-sample[ \t]*\n");
  for (auto it = std::sregex_iterator(doc.begin(), doc.end(), kFence); it != std::sregex_iterator();
       ++it) {
    Sample s;
    s.kind = (*it)[1];
    s.begin = static_cast<std::size_t>(it->position() + it->length());
    s.end = doc.find("\n```", s.begin - 1);
    if (s.end == std::string::npos) break;
    s.end += 1;
    s.line = 1 + static_cast<int>(std::count(doc.begin(), doc.begin() + it->position(), '\n'));
    s.body = doc.substr(s.begin, s.end - s.begin);
    out.push_back(s);
  }
  return out;
}

// golden_test.sh's mask for text transcripts.
std::string mask(const std::string& text) {
  std::string s = std::regex_replace(text, std::regex(R"(-?[0-9]+\.[0-9]+(e-?[0-9]+)?)"), "#");
  s = std::regex_replace(s, std::regex(R"([0-9]+%)"), "#%");
  return std::regex_replace(s, std::regex(R"(heading [0-9]+ deg)"), "heading # deg");
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

std::vector<std::string> words_of(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

// The world `fms repl` makes: one vehicle uav1 at the origin, the host in this process.
struct World {
  explicit World(double speed) {
    fms::host::VehicleSpec spec;
    spec.name = "uav1";
    host.add_vehicle(std::move(spec));
    fms::console::ServiceOptions so;
    so.speed = speed;
    service = std::make_unique<fms::console::HostService>(host, so);
    backend = fms::console::local_backend(*service);
  }
  ~World() {
    backend->close();
    backend.reset();
    service.reset();
  }
  fms::host::VehicleHost host;
  std::unique_ptr<fms::console::HostService> service;
  std::unique_ptr<fms::console::Backend> backend;
};

// What the console prints, caught in memory.
struct Caught {
  Caught() : file(open_memstream(&data, &size)) {}
  ~Caught() {
    std::fclose(file);
    std::free(data);
  }
  std::string take() {  // what was printed since the last take
    std::fflush(file);
    std::string s(data + taken, size - taken);
    taken = size;
    return s;
  }
  char* data = nullptr;
  std::size_t size = 0, taken = 0;
  std::FILE* file;
};

struct Options {
  double speed = 1;
  bool keep_going = false;
  std::string script;
  std::string error;
};

// `$ fms repl [--speed X] [--keep-going] [--script NAME]`: the options the samples use.
Options repl_options(const std::string& command) {
  Options o;
  const std::vector<std::string> w = words_of(command);
  if (w.size() < 3 || w[0] != "$" || w[1] != "fms" || w[2] != "repl") {
    o.error = "not a '$ fms repl' line: " + command;
    return o;
  }
  for (std::size_t i = 3; i < w.size(); ++i) {
    if (w[i] == "--speed" && i + 1 < w.size())
      o.speed = std::stod(w[++i]);
    else if (w[i] == "--keep-going")
      o.keep_going = true;
    else if (w[i] == "--script" && i + 1 < w.size())
      o.script = w[++i];
    else
      o.error = "an option the test does not run: " + w[i];
  }
  return o;
}

// A repl sample: `$ fms repl ...`, then a prompt and a typed line, the console's answer, and
// so on. Produced again: the prompt the console shows, the line, what it prints.
std::string run_repl_sample(const std::string& body, std::string& error) {
  const std::vector<std::string> lines = lines_of(body);
  if (lines.empty()) {
    error = "empty sample";
    return {};
  }
  const Options o = repl_options(lines[0]);
  if (!o.error.empty() || !o.script.empty()) {
    error = o.error.empty() ? "a repl sample types its commands" : o.error;
    return {};
  }
  static const std::regex kPrompt(R"(^fms(?: \S+ \[[^\]]*\])?> (.*)$)");
  World w(o.speed);
  Caught out;
  fms::console::ConsoleOptions co;
  co.keep_going = true;
  co.out = out.file;
  fms::console::Console console(*w.backend, co);
  std::string produced = lines[0] + "\n";
  for (std::size_t i = 1; i < lines.size(); ++i) {
    std::smatch m;
    if (!std::regex_match(lines[i], m, kPrompt)) continue;  // the console's output
    const std::string typed = m[1];
    produced += console.prompt() + typed + "\n";
    console.execute(typed);
    produced += out.take();
  }
  return produced;
}

// A script sample: `$ cat NAME`, the script, `$ fms repl ... --script NAME`, its output.
std::string run_script_sample(const std::string& body, std::string& error) {
  const std::vector<std::string> lines = lines_of(body);
  std::size_t i = 0;
  std::string produced, script_name, script;
  if (lines.empty() || words_of(lines[0]).size() != 3 || !lines[0].starts_with("$ cat ")) {
    error = "a script sample begins with '$ cat NAME'";
    return {};
  }
  script_name = words_of(lines[0])[2];
  produced = lines[0] + "\n";
  for (i = 1; i < lines.size() && !lines[i].starts_with("$ "); ++i) {
    script += lines[i] + "\n";
    produced += lines[i] + "\n";
  }
  if (i == lines.size()) {
    error = "no '$ fms repl ... --script " + script_name + "' line";
    return {};
  }
  const Options o = repl_options(lines[i]);
  if (!o.error.empty() || o.script != script_name) {
    error = o.error.empty() ? "the sample runs another script than " + script_name : o.error;
    return {};
  }
  produced += lines[i] + "\n";
  World w(o.speed);
  Caught out;
  fms::console::ConsoleOptions co;
  co.keep_going = o.keep_going;
  co.out = out.file;
  {
    fms::console::Console console(*w.backend, co);
    std::istringstream in(script);
    console.run_script(in);
  }
  return produced + out.take();
}

}  // namespace

TEST(GuideSamples, TheConsoleSessionsAreTheConsolesOwn) {
  // The samples name files as the guide's reader runs them: from the source directory.
  std::filesystem::current_path(FMS_SOURCE_DIR);
  std::string doc = read_file(kGuide);
  const std::vector<Sample> list = samples(doc);
  ASSERT_GE(list.size(), 2u) << "docs/operator-guide.md has no ```console fms-*-sample blocks";
  const bool update = std::getenv("FMS_UPDATE_DOCS") != nullptr;
  std::string rewritten = doc;
  std::ptrdiff_t shift = 0;
  int changed = 0;
  for (const Sample& s : list) {
    std::string error;
    const std::string produced =
        s.kind == "repl" ? run_repl_sample(s.body, error) : run_script_sample(s.body, error);
    ASSERT_TRUE(error.empty()) << "docs/operator-guide.md:" << s.line << ": " << error;
    if (mask(produced) == mask(s.body)) continue;
    if (update) {
      rewritten.replace(static_cast<std::size_t>(static_cast<std::ptrdiff_t>(s.begin) + shift),
                        s.end - s.begin, produced);
      shift += static_cast<std::ptrdiff_t>(produced.size()) -
               static_cast<std::ptrdiff_t>(s.end - s.begin);
      ++changed;
      continue;
    }
    ADD_FAILURE() << "docs/operator-guide.md:" << s.line
                  << ": the sample is not what the console prints (masked: decimals, percentages "
                     "and headings as #; FMS_UPDATE_DOCS=1 writes it from the console)\n"
                  << "--- the doc\n"
                  << mask(s.body) << "--- the console\n"
                  << mask(produced);
  }
  if (changed > 0) {
    std::ofstream(kGuide) << rewritten;
    FAIL() << "FMS_UPDATE_DOCS: " << changed
           << " sample(s) of docs/operator-guide.md rewritten from the console; review them, then "
              "run without FMS_UPDATE_DOCS";
  }
}

// The excerpt of a session over the link (marked ```console fms-link-excerpt): `fms serve`'s
// listening line, then the console's output, which golden_test.sh holds line for line to the
// in-process transcript tests/runtime/console/fly.golden over a real `fms serve`, so each shown
// line up to the "..." must be that golden file's, in order; and the loose key's refusal must be
// what link::load_key says of a key file readable by others.
TEST(GuideSamples, TheSessionOverTheLinkIsTheGoldenTranscriptsOwn) {
  const std::string doc = read_file(kGuide);
  const std::string fence = "```console fms-link-excerpt\n";
  const std::size_t at = doc.find(fence);
  ASSERT_NE(at, std::string::npos) << "no " << fence << "block in " << kGuide;
  const std::size_t begin = at + fence.size();
  const std::vector<std::string> shown =
      lines_of(doc.substr(begin, doc.find("\n```", begin) - begin));
  const std::vector<std::string> golden =
      lines_of(read_file(FMS_SOURCE_DIR "/tests/runtime/console/fly.golden"));
  std::size_t next = 0;  // the golden line the next shown output line must be
  bool excerpt = true, listened = false, refused = false;
  for (const std::string& line : shown) {
    if (line.rfind("$ ", 0) == 0) continue;  // a command typed
    if (line == "...") {
      excerpt = false;
      continue;
    }
    if (line.rfind("fms serve: listening on ", 0) == 0) {
      EXPECT_TRUE(
          std::regex_match(line, std::regex(R"(fms serve: listening on 127\.0\.0\.1:[0-9]+)")))
          << line;
      listened = true;
      continue;
    }
    if (line.find("loose.key") != std::string::npos) {
      const std::string key = (std::filesystem::temp_directory_path() /
                               ("guide_loose_" + std::to_string(::getpid()) + ".key"))
                                  .string();
      std::ofstream(key) << std::string(64, 'a') << "\n";
      std::filesystem::permissions(
          key, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write |
                   std::filesystem::perms::group_read | std::filesystem::perms::others_read);
      std::string said;
      try {
        fms::link::load_key(key);
      } catch (const fms::link::KeyError& e) {
        said = std::string("fms repl: ") + e.what();
      }
      std::filesystem::remove(key);
      std::string expected = line;
      for (std::size_t p; (p = expected.find("loose.key")) != std::string::npos;)
        expected.replace(p, 9, key);
      EXPECT_EQ(said, expected);
      refused = true;
      continue;
    }
    if (!excerpt) continue;
    ASSERT_LT(next, golden.size()) << "the doc shows more than fly.golden has: " << line;
    EXPECT_EQ(mask(line), golden[next]) << kGuide << ": line " << next + 1 << " of fly.golden";
    ++next;
  }
  EXPECT_TRUE(listened);
  EXPECT_TRUE(refused);
  EXPECT_GT(next, 0u);
}
