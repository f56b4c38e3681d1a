// `fms serve --http` end to end: the binary prints the station's log-in URL with the real port
// and the token of its key file, and the URL logs in (tests/station/ws_client.h).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "link/key.h"
#include "station/station.h"
#include "station/ws_client.h"

namespace {

namespace fs = std::filesystem;
using fms::station::test::cookie_of;
using fms::station::test::http_get;
using fms::station::test::WsClient;

// `fms serve` with these arguments, its standard output read line by line; stopped (SIGTERM) and
// reaped at the end.
class Serve {
 public:
  explicit Serve(const std::vector<std::string>& args) {
    int out[2];
    if (::pipe(out) != 0) throw std::runtime_error("pipe");
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(out[1], STDOUT_FILENO);
      ::close(out[0]);
      ::close(out[1]);
      std::vector<char*> argv{const_cast<char*>(FMS_EXE), const_cast<char*>("serve")};
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execv(FMS_EXE, argv.data());
      ::_exit(127);
    }
    ::close(out[1]);
    out_ = ::fdopen(out[0], "r");
  }
  ~Serve() {
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    if (out_) std::fclose(out_);
  }
  // The next line of its standard output ("" at its end).
  std::string line() {
    char buf[512];
    return std::fgets(buf, sizeof buf, out_) ? std::string(buf) : std::string();
  }

 private:
  pid_t pid_ = -1;
  std::FILE* out_ = nullptr;
};

TEST(ServeHttp, PrintsTheLogInUrlWithTheRealPortAndTheKeysToken) {
  const fs::path dir = fs::temp_directory_path() / ("station_serve_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string key_file = (dir / "fms.key").string();
  Serve serve({"--new-key", "--key", key_file, "--http", "127.0.0.1:0"});
  const std::string listening = serve.line();
  EXPECT_TRUE(listening.starts_with("fms serve: listening on 127.0.0.1:")) << listening;
  const std::string station = serve.line();
  std::smatch m;
  ASSERT_TRUE(std::regex_match(
      station, m,
      std::regex(R"(fms serve: station http://127\.0\.0\.1:(\d+)/\?token=([0-9a-f]{64})\n)")))
      << station;
  const int port = std::stoi(m[1]);
  EXPECT_GT(port, 0);
  EXPECT_EQ(m[2].str(), fms::station::login_token(fms::link::load_key(key_file)));
  const auto login = http_get(static_cast<std::uint16_t>(port), "/?token=" + m[2].str());
  ASSERT_EQ(login.status, 303);
  WsClient ws(static_cast<std::uint16_t>(port), cookie_of(login),
              "http://127.0.0.1:" + std::to_string(port));
  ASSERT_EQ(ws.status(), 101);
  const nlohmann::json hello = ws.next_of_type("hello");
  EXPECT_EQ(hello["session"], "1");
  const nlohmann::json status = ws.line("status");
  EXPECT_TRUE(status.value("text", "").starts_with("uav1: ")) << status;
  fs::remove_all(dir);
}

TEST(ServeHttp, ABadAddressIsAUsageError) {
  const std::string cmd =
      std::string(FMS_EXE) + " serve --key /nonexistent --http 127.0.0.1:99999 2>&1";
  std::FILE* p = ::popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int status = ::pclose(p);
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_NE(out.find("--http: '127.0.0.1:99999': the port must be a number from 0 to 65535, not "
                     "'99999' (ADDR:PORT)"),
            std::string::npos)
      << out;
}

}  // namespace
