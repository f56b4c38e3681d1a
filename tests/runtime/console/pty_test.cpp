// The interactive console under a pseudo-terminal: tab completion of commands, file names and
// VCL keywords, and the history kept in a file across sessions.
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

class Terminal {
 public:
  explicit Terminal(const std::string& history) {
    pid_ = ::forkpty(&fd_, nullptr, nullptr, nullptr);
    if (pid_ == 0) {
      if (::chdir(FMS_SOURCE_DIR) != 0) ::_exit(127);
      ::setenv("TERM", "dumb", 1);
      ::execl(FMS_EXE, FMS_EXE, "repl", "--speed", "20", "--history", history.c_str(),
              static_cast<char*>(nullptr));
      ::_exit(127);
    }
  }
  ~Terminal() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    ::close(fd_);
  }
  void type(const std::string& keys) {
    ASSERT_EQ(::write(fd_, keys.data(), keys.size()), static_cast<ssize_t>(keys.size()));
  }
  // Reads until `needle` has appeared in the output since the last expect, or 20 s pass.
  bool expect(const std::string& needle) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < end) {
      const auto at = seen_.find(needle, from_);
      if (at != std::string::npos) {
        from_ = at + needle.size();
        return true;
      }
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      char buf[4096];
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n <= 0) break;
      seen_.append(buf, static_cast<std::size_t>(n));
    }
    ADD_FAILURE() << "no '" << needle << "' in:\n" << seen_.substr(from_);
    return false;
  }
  int wait_exit() {
    int status = 0;
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < end) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      char buf[4096];
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) > 0) (void)::read(fd_, buf, sizeof buf);
    }
    return -2;
  }

 private:
  int fd_ = -1;
  pid_t pid_ = -1;
  std::string seen_;
  std::size_t from_ = 0;
};

}  // namespace

TEST(ConsolePty, CompletesCommandsFilesAndVclAndKeepsHistory) {
  const std::string history =
      (std::filesystem::temp_directory_path() / ("fms_history_" + std::to_string(::getpid())))
          .string();
  std::filesystem::remove(history);
  {
    Terminal t(history);
    ASSERT_TRUE(t.expect("fms uav1 ["));  // the prompt names the vehicle and its state
    t.type("stat\t\n");                   // completes to "status"
    ASSERT_TRUE(t.expect("status"));
    ASSERT_TRUE(t.expect("uav1: "));
    ASSERT_TRUE(t.expect("queued"));
    t.type("load tests/runtime/console/ho\t\n");  // a file name
    ASSERT_TRUE(t.expect("loaded tests/runtime/console/hop.vcl"));
    t.type("vcl Takeo\t(0, 0, -3) rel\n");  // a VCL keyword (completed with its space)
    ASSERT_TRUE(t.expect("TakeoffTo (0, 0, -3) rel"));
    ASSERT_TRUE(t.expect("appended"));
    t.type("help wai\t\n");
    ASSERT_TRUE(t.expect("wait done|SECONDS"));
    t.type("quit\n");
    EXPECT_EQ(t.wait_exit(), 0);
  }
  std::ifstream in(history);
  std::stringstream saved;
  saved << in.rdbuf();
  EXPECT_NE(saved.str().find("status"), std::string::npos) << saved.str();
  EXPECT_NE(saved.str().find("load tests/runtime/console/hop.vcl"), std::string::npos);
  {
    // A new session recalls the old lines: up-arrow past quit and help to the vcl line.
    Terminal t(history);
    ASSERT_TRUE(t.expect("fms uav1 ["));
    t.type("\x1b[A\x1b[A\x1b[A\x1b[A\n");
    ASSERT_TRUE(t.expect("loaded tests/runtime/console/hop.vcl"));
    t.type("quit\n");
    EXPECT_EQ(t.wait_exit(), 0);
  }
  std::filesystem::remove(history);
}
