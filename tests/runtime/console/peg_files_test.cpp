// Files are read where the operator is: `peg start` sends the contents of the files its flags
// name (--policy, --params, --reward, --prior), as `policy load` does, and the server never opens
// a path a request names. A request naming a server path is refused without opening it (a FIFO
// would block an open) and without a word of a server file in the reply.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <memory>
#include <string>
#include <vector>

#include "console/console.h"
#include "console/service.h"
#include "host/host.h"
#include "peg/game_flags.h"
#include "support/tool_run.h"
#include "support/tracker_doubles.h"

namespace {

namespace ft = fms::testing;
using nlohmann::json;

struct World {
  World() : host(config()) {
    fms::host::VehicleSpec spec;
    spec.name = "uav1";
    host.add_vehicle(std::move(spec)).value();
    fms::console::ServiceOptions so;
    so.speed = 20;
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

std::string slurp(const std::string& path) {
  return ft::slurp(path);
}

// What a secret file on the server holds, written so that each reader would quote it in its
// error: a Lua chunk (policy, reward, prior) and a JSON parameter file.
const char* kSecretLua = "return SECRET_TOKEN_42 SECRET_TOKEN_42\n";
const char* kSecretJson = "{\"SECRET_TOKEN_42\": tru}\n";

// A path on the server named in a request, with no contents sent: refused at once, naming the
// flag, the file not opened (a FIFO with no writer blocks whoever opens it for reading) and
// nothing of a regular file's contents in the reply.
TEST(PegStartFiles, AServerPathIsRefusedWithoutOpeningIt) {
  World w;
  for (const std::string& flag : fms::peg::file_flags()) {
    const std::string fifo = ft::temp_path("peg_files", flag.substr(2) + ".fifo");
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0) << fifo;
    auto reply = std::async(std::launch::async, [&] {
      return w.service->call({{"op", "peg_start"}, {"args", {"--grid", "3", flag, fifo}}});
    });
    const bool answered = reply.wait_for(std::chrono::seconds(20)) == std::future_status::ready;
    if (!answered) {
      // The server opened it and waits for a writer: give it one, so the test ends.
      const int fd = ::open(fifo.c_str(), O_WRONLY);
      if (fd >= 0) ::close(fd);
    }
    const json r = reply.get();
    EXPECT_TRUE(answered) << flag << ": the server opened the path the request named";
    EXPECT_FALSE(r.value("ok", true)) << flag << ": " << r.dump();
    EXPECT_NE(r.value("error", std::string()).find(flag + " " + fifo), std::string::npos)
        << r.dump();
    EXPECT_NE(r.value("error", std::string()).find("contents were not sent"), std::string::npos)
        << r.dump();
    // Nobody holds it open for reading now.
    const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
    EXPECT_EQ(fd, -1) << flag;
    EXPECT_EQ(errno, ENXIO) << flag;
    if (fd >= 0) ::close(fd);
    std::filesystem::remove(fifo);

    const std::string secret = ft::temp_path("peg_files", flag.substr(2) + ".secret");
    std::ofstream(secret) << (flag == "--params" ? kSecretJson : kSecretLua);
    const json s = w.service->call({{"op", "peg_start"}, {"args", {"--grid", "3", flag, secret}}});
    EXPECT_FALSE(s.value("ok", true)) << flag << ": " << s.dump();
    EXPECT_EQ(s.dump().find("SECRET"), std::string::npos) << flag << ": " << s.dump();
    EXPECT_NE(s.value("error", std::string()).find("contents were not sent"), std::string::npos)
        << s.dump();
    // Sent under another name than the flag gives: refused too, still without opening it.
    const json other = w.service->call(
        {{"op", "peg_start"},
         {"args", {"--grid", "3", flag, secret}},
         {"files", {{flag.substr(2), {{"file", "elsewhere.txt"}, {"text", "x"}}}}}});
    EXPECT_FALSE(other.value("ok", true)) << flag << ": " << other.dump();
    EXPECT_EQ(other.dump().find("SECRET"), std::string::npos) << flag << ": " << other.dump();
    std::filesystem::remove(secret);
  }
}

// The contents sent are what plays: the path they came from need not exist on the server, and
// a script's error names the file and quotes the operator's own text.
TEST(PegStartFiles, TheSentContentsArePlayed) {
  World w;
  const std::string greedy = slurp(std::string(FMS_SOURCE_DIR) + "/lua/greedy.lua");
  ASSERT_FALSE(greedy.empty());
  const std::string there = "/no/such/dir/on/the/server/mine.lua";
  const json r = w.service->call(
      {{"op", "peg_start"},
       {"args", {"--grid", "3", "--pursuers", "1", "--max-steps", "1", "--policy", there}},
       {"files", {{"policy", {{"file", there}, {"text", greedy}}}}}});
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  EXPECT_NE(r["text"].get<std::string>().find("policy mine.lua"), std::string::npos) << r.dump();
  w.service->call({{"op", "peg_stop"}});
  const json p = w.service->call(
      {{"op", "peg_start"},
       {"args", {"--grid", "3", "--pursuers", "1", "--params", "/nowhere/p.json"}},
       {"files", {{"params", {{"file", "/nowhere/p.json"}, {"text", "{\"beta\": tru}"}}}}}});
  EXPECT_FALSE(p.value("ok", true)) << p.dump();
  EXPECT_NE(p.value("error", std::string()).find("/nowhere/p.json: "), std::string::npos)
      << p.dump();
}

// A console that records what it would send.
class Recorder : public fms::console::Backend {
 public:
  json call(const json& request) override {
    requests.push_back(request);
    if (request.value("op", std::string()) == "vehicles")
      return {{"ok", true}, {"vehicles", json::array()}, {"text", "no vehicles"}};
    return {{"ok", true}, {"text", "ok"}};
  }
  void set_telemetry(std::function<void(const json&)>) override {}
  std::string where() const override { return "recorder"; }
  void close() override {}
  std::vector<json> requests;
};

// The console reads every file the flags name, where it runs, and sends name and text.
TEST(PegStartFiles, TheConsoleSendsTheFilesContents) {
  std::string line = "peg start --grid 3";
  std::vector<std::string> paths;
  for (const std::string& flag : fms::peg::file_flags()) {
    paths.push_back(ft::temp_path("peg_files", flag.substr(2) + ".txt"));
    std::ofstream(paths.back()) << "contents of " << flag << "\n";
    line += " " + flag + " " + paths.back();
  }
  Recorder backend;
  std::FILE* out = std::tmpfile();
  fms::console::ConsoleOptions co;
  co.out = out;
  {
    fms::console::Console console(backend, co);
    ASSERT_TRUE(console.execute(line));
    // A file the console cannot read is not sent: the command fails here.
    EXPECT_FALSE(console.execute("peg start --policy /no/such/file.lua"));
  }
  std::fclose(out);
  ASSERT_EQ(backend.requests.size(), 2u);  // vehicles, then the one peg_start
  const json& r = backend.requests[1];
  EXPECT_EQ(r["op"], "peg_start");
  std::size_t k = 0;
  for (const std::string& flag : fms::peg::file_flags()) {
    const json& f = r["files"][flag.substr(2)];
    EXPECT_EQ(f["file"], paths[k]) << flag;
    EXPECT_EQ(f["text"], "contents of " + flag + "\n") << flag;
    std::filesystem::remove(paths[k++]);
  }
}

}  // namespace
