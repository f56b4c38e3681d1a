// A console session of the docs ("$ fms repl ..." followed by "fms ...> TYPED" lines), run
// as `fms repl` runs it at a terminal: console::Console on HostService with the real vehicle
// host in this process, one vehicle uav1 at the origin; each typed line executed after the
// prompt the console shows then, and the session produced again in the doc's form.
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "console/console.h"
#include "console/service.h"
#include "doc_examples.h"
#include "host/host.h"

namespace fms::docs {

namespace {

// The world `fms repl` makes.
struct World {
  explicit World(double speed) {
    fms::host::VehicleSpec spec;
    spec.name = "uav1";
    host.add_vehicle(std::move(spec)).value();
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

}  // namespace

std::string run_console_session(const Example& ex, std::string& error) {
  std::istringstream in(ex.commands.front().text);
  std::vector<std::string> w;
  for (std::string s; in >> s;) w.push_back(s);
  double speed = 1;
  for (std::size_t i = 2; i < w.size(); ++i) {  // "fms repl [--speed X]"
    if (w[i] == "--speed" && i + 1 < w.size()) {
      speed = std::stod(w[++i]);
    } else {
      error = "a console session runs 'fms repl [--speed X]'; not " + w[i];
      return {};
    }
  }
  static const std::regex kPrompt(R"(^fms(?: \S+ \[[^\]]*\])?> (.*)$)");
  World world(speed);
  Caught out;
  fms::console::ConsoleOptions co;
  co.keep_going = true;
  co.out = out.file;
  fms::console::Console console(*world.backend, co);
  std::string produced = ex.session_command + "\n";
  for (const std::string& line : ex.commands.front().expected) {
    std::smatch m;
    if (!std::regex_match(line, m, kPrompt)) continue;  // the console's answer, compared
    const std::string typed = m[1];
    produced += console.prompt() + typed + "\n";
    console.execute(typed);
    produced += out.take();
  }
  return produced;
}

}  // namespace fms::docs
