// vclc_bench: compile speed and peak memory on generated missions of growing size.
// Each size runs in a child process so that its peak RSS is its own. See docs/vcl.md.
//
//   vclc_bench [--sizes 10000,100000,1000000] [--threads N] [--json]
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compiler/compiler.h"

namespace {

// A survey-like mission: every command kind, numbers of realistic length, inside the default
// geofence, and one TakeoffTo/Land around it.
std::string generate_mission(std::size_t commands) {
  std::string s;
  s.reserve(commands * 48 + 64);
  s += "# generated benchmark mission\nTakeoffTo (0, 0, -10) abs\n";
  char line[128];
  for (std::size_t i = 0; i + 2 < commands; ++i) {
    const double x = static_cast<double>(i % 200) * 1.5 - 150;
    const double y = static_cast<double>((i / 200) % 200) * 1.5 - 150;
    switch (i % 8) {
      case 0:
      case 1:
      case 2:
        std::snprintf(line, sizeof line, "FlyTo (%.1f, %.1f, -12.5) abs vel 5 mps passby\n", x, y);
        break;
      case 3:
        std::snprintf(line, sizeof line, "FlyTo (%.1f, %.1f, -15) abs stopover heading=45 deg\n", x,
                      y);
        break;
      case 4:
        std::snprintf(line, sizeof line, "Hover (%.1f, %.1f, -12) abs 2 sec\n", x, y);
        break;
      case 5:
        std::snprintf(line, sizeof line, "MoveTo (%.1f, %.1f, -12) abs vel 3 mps\n", x, y);
        break;
      case 6:
        std::snprintf(line, sizeof line, "FlyTo (2, -1.5, 0) rel vel 4 mps autoheading\n");
        break;
      default:
        std::snprintf(line, sizeof line, "FlyTo (%.1f, %.1f, -10) abs\n", x, y);
        break;
    }
    s += line;
  }
  s += "Land\n";
  return s;
}

struct Sample {
  std::size_t commands = 0;
  std::size_t bytes = 0;
  double seconds = 0;
  double commands_per_s = 0;
  double peak_rss_mib = 0;
  double baseline_rss_mib = 0;  // after generating the source, before compiling
  std::size_t instructions = 0;
  bool ok = false;
};

double rss_mib_now() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;
}

// Runs in the child: generate, compile, write the numbers to the pipe.
void child(std::size_t commands, unsigned threads, int fd) {
  const std::string source = generate_mission(commands);
  Sample s;
  s.commands = commands;
  s.bytes = source.size();
  s.baseline_rss_mib = rss_mib_now();
  fms::compiler::CompileOptions options;
  options.file_name = "generated.vcl";
  options.threads = threads;
  const auto t0 = std::chrono::steady_clock::now();
  const fms::compiler::CompileResult r = fms::compiler::compile(source, options);
  const auto t1 = std::chrono::steady_clock::now();
  s.seconds = std::chrono::duration<double>(t1 - t0).count();
  s.ok = r.ok;
  s.instructions = r.program.code.size();
  s.commands_per_s = static_cast<double>(commands) / s.seconds;
  const std::string out =
      nlohmann::json{{"commands", s.commands},         {"bytes", s.bytes},
                     {"seconds", s.seconds},           {"ok", s.ok},
                     {"instructions", s.instructions}, {"baseline_rss_mib", s.baseline_rss_mib}}
          .dump();
  if (write(fd, out.data(), out.size()) < 0) std::_Exit(3);
  std::_Exit(r.ok ? 0 : 4);
}

bool run_one(std::size_t commands, unsigned threads, Sample& s) {
  int fds[2];
  if (pipe(fds) != 0) return false;
  const pid_t pid = fork();
  if (pid < 0) return false;
  if (pid == 0) {
    close(fds[0]);
    child(commands, threads, fds[1]);
  }
  close(fds[1]);
  std::string text;
  char buf[4096];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;)
    text.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  rusage ru{};
  if (wait4(pid, &status, 0, &ru) != pid || !WIFEXITED(status) || text.empty()) return false;
  const auto j = nlohmann::json::parse(text);
  s.commands = j["commands"];
  s.bytes = j["bytes"];
  s.seconds = j["seconds"];
  s.ok = j["ok"];
  s.instructions = j["instructions"];
  s.baseline_rss_mib = j["baseline_rss_mib"];
  s.commands_per_s = static_cast<double>(s.commands) / s.seconds;
  s.peak_rss_mib = static_cast<double>(ru.ru_maxrss) / 1024.0;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::size_t> sizes = {10'000, 100'000, 1'000'000};
  unsigned threads = 0;
  bool json = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--json") {
      json = true;
    } else if (a == "--threads" && i + 1 < argc) {
      threads = static_cast<unsigned>(std::strtoul(argv[++i], nullptr, 10));
    } else if (a == "--sizes" && i + 1 < argc) {
      sizes.clear();
      for (char* tok = std::strtok(argv[++i], ","); tok; tok = std::strtok(nullptr, ",")) {
        sizes.push_back(std::strtoull(tok, nullptr, 10));
      }
    } else {
      std::fprintf(stderr, "usage: vclc_bench [--sizes N,N,...] [--threads N] [--json]\n");
      return 2;
    }
  }
  nlohmann::json results = nlohmann::json::array();
  if (!json) {
    std::printf("%10s %10s %9s %12s %10s %10s\n", "commands", "MiB src", "seconds", "commands/s",
                "peak MiB", "src MiB");
  }
  for (std::size_t n : sizes) {
    Sample s;
    if (!run_one(n, threads, s) || !s.ok) {
      std::fprintf(stderr, "vclc_bench: the %zu-command run failed\n", n);
      return 1;
    }
    if (!json) {
      std::printf("%10zu %10.1f %9.3f %12.0f %10.1f %10.1f\n", s.commands,
                  static_cast<double>(s.bytes) / 1048576.0, s.seconds, s.commands_per_s,
                  s.peak_rss_mib, s.baseline_rss_mib);
      std::fflush(stdout);
    }
    results.push_back({{"commands", s.commands},
                       {"source_bytes", s.bytes},
                       {"seconds", s.seconds},
                       {"commands_per_s", s.commands_per_s},
                       {"peak_rss_mib", s.peak_rss_mib},
                       {"rss_before_compile_mib", s.baseline_rss_mib},
                       {"instructions", s.instructions}});
  }
  if (json)
    std::printf(
        "%s\n",
        nlohmann::json{{"benchmark", "vclc compile"}, {"results", results}}.dump(2).c_str());
  return 0;
}
