// One loader for every door: the table of files (tests/support/mission_files.h) fed to
// `vclc --check`, `vclc --disasm`, `fms fly`, and the console's `load`, in-process and over the
// authenticated link to the service `fms serve` runs. Every door loads what the table loads and
// refuses what it refuses, with the same message. (The loader function itself is fed the same
// table in tests/compiler/loader/loader_test.cpp.)
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "console/console.h"
#include "console/service.h"
#include "host/host.h"
#include "link/server.h"
#include "support/mission_files.h"
#include "support/tool_run.h"
#include "support/tracker_doubles.h"

namespace {

namespace ft = fms::testing;
namespace fsys = std::filesystem;

struct Files {
  fsys::path dir;
  std::vector<ft::MissionFile> table = ft::mission_files();
  std::vector<std::string> paths;
  Files() : dir(ft::temp_path("one_loader", "files")) { paths = ft::write_mission_files(dir); }
  ~Files() { fsys::remove_all(dir); }
};

// What a refusal of `f` at `path` must say, wherever it is said.
std::string refusal(const ft::MissionFile& f, const std::string& path) {
  return f.message[0] == ':' ? path + f.message : f.message;
}

// A door that runs a tool: loaded (exit 0) or refused (exit 1, the message on stderr).
void expect_tool(const std::string& door, const std::string& command, const ft::MissionFile& f,
                 const std::string& path, bool loads, const std::string& said_when_ok) {
  const ft::ToolRun r = ft::run_tool(command + " '" + path + "'", "one_loader");
  if (loads) {
    EXPECT_EQ(r.status, 0) << door << " " << f.name << ": " << r.err;
    EXPECT_NE(r.out.find(said_when_ok), std::string::npos)
        << door << " " << f.name << ": " << r.out;
  } else {
    EXPECT_EQ(r.status, 1) << door << " " << f.name << ": " << r.out << r.err;
    EXPECT_NE(r.err.find(refusal(f, path)), std::string::npos)
        << door << " " << f.name << ": " << r.err;
  }
}

TEST(OneLoader, VclcCheck) {
  const Files files;
  for (std::size_t i = 0; i < files.table.size(); ++i) {
    const ft::MissionFile& f = files.table[i];
    const std::string& p = files.paths[i];
    expect_tool("vclc --check", std::string(VCLC_PATH) + " --check", f, p, f.ok,
                p + ": ok, " + std::to_string(f.instructions) + " instructions");
  }
}

// --disasm verifies and does not gate: a program only the gate refuses is shown.
TEST(OneLoader, VclcDisasm) {
  const Files files;
  for (std::size_t i = 0; i < files.table.size(); ++i) {
    const ft::MissionFile& f = files.table[i];
    expect_tool("vclc --disasm", std::string(VCLC_PATH) + " --disasm", f, files.paths[i],
                f.ok || f.gate_only, "; index [line] instruction");
  }
}

TEST(OneLoader, FmsFly) {
  const Files files;
  for (std::size_t i = 0; i < files.table.size(); ++i) {
    const ft::MissionFile& f = files.table[i];
    expect_tool("fms fly", std::string(FMS_PATH) + " fly --quiet --max-time 120", f, files.paths[i],
                f.ok, "completed");
  }
}

// The console's `load` of every file of the table through `backend`: one line each, as printed.
void expect_console_loads(fms::console::Backend& backend, const std::string& door) {
  const Files files;
  std::FILE* out = std::tmpfile();
  ASSERT_NE(out, nullptr);
  fms::console::ConsoleOptions co;
  co.out = out;
  fms::console::Console console(backend, co);
  for (std::size_t i = 0; i < files.table.size(); ++i) {
    const ft::MissionFile& f = files.table[i];
    const std::string& p = files.paths[i];
    const long at = std::ftell(out);
    const bool ok = console.execute("load " + p);
    std::fflush(out);
    std::string line(static_cast<std::size_t>(std::ftell(out) - at), '\0');
    std::fseek(out, at, SEEK_SET);
    ASSERT_EQ(std::fread(line.data(), 1, line.size(), out), line.size());
    EXPECT_EQ(ok, f.ok) << door << " " << f.name << ": " << line;
    if (f.ok) {
      EXPECT_EQ(line, "uav1: loaded " + p + " (" + std::to_string(f.instructions) +
                          " instructions); 'run' flies it\n")
          << door << " " << f.name;
    } else {
      EXPECT_EQ(line.rfind("error: ", 0), 0u) << door << " " << f.name << ": " << line;
      EXPECT_NE(line.find(refusal(f, p)), std::string::npos)
          << door << " " << f.name << ": " << line;
    }
  }
  std::fclose(out);
}

struct World {
  World() : host(config()) {
    fms::host::VehicleSpec spec;
    spec.name = "uav1";
    host.add_vehicle(std::move(spec)).value();
    fms::console::ServiceOptions so;
    so.speed = 10;
    service = std::make_unique<fms::console::HostService>(host, so);
  }
  static fms::host::HostConfig config() {
    fms::host::HostConfig hc;
    hc.make_tracker = [](std::size_t, std::size_t) {
      return std::make_unique<fms::test::TrimTracker>(4);
    };
    return hc;
  }
  fms::host::VehicleHost host;
  std::unique_ptr<fms::console::HostService> service;
};

TEST(OneLoader, ConsoleInProcess) {
  World w;
  const std::unique_ptr<fms::console::Backend> backend = fms::console::local_backend(*w.service);
  expect_console_loads(*backend, "console in-process");
}

// Over the link the console sends the file's contents, with its name; the server opens nothing.
TEST(OneLoader, ConsoleOverTheLink) {
  World w;
  fms::link::ServerOptions o;
  for (std::size_t i = 0; i < o.key.size(); ++i) o.key[i] = static_cast<std::uint8_t>(7 * i + 3);
  fms::link::Server server(*w.service, o);
  const std::string key_file = ft::temp_path("one_loader", "key");
  {
    std::ofstream k(key_file);
    static const char* kHex = "0123456789abcdef";
    for (const std::uint8_t b : o.key) k << kHex[b >> 4] << kHex[b & 15];
    k << "\n";
  }
  ASSERT_EQ(::chmod(key_file.c_str(), 0600), 0);
  fms::console::LinkArgs args;
  args.key_file = key_file;
  args.host = "127.0.0.1";
  args.port = server.port();
  const std::unique_ptr<fms::console::Backend> backend = fms::console::connect(args, true);
  expect_console_loads(*backend, "console over the link");
  backend->close();
  fsys::remove(key_file);
}

}  // namespace
