// The interactive console under a pseudo-terminal: tab completion of commands, file names and
// VCL keywords, the history kept in a file across sessions, Ctrl-C (clears the line, cancels a
// wait or a watch, never ends the console, in-process and over the link), Ctrl-D and quit
// with vehicles in the air, and VCL errors shown once.
#include <fcntl.h>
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
#include <thread>
#include <vector>

#include "link/client.h"
#include "link/key.h"

namespace {

class Terminal {
 public:
  explicit Terminal(const std::string& history)
      : Terminal(std::vector<std::string>{"repl", "--speed", "20", "--history", history}) {}
  explicit Terminal(const std::vector<std::string>& args) {
    std::vector<char*> argv{const_cast<char*>(FMS_EXE)};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    pid_ = ::forkpty(&fd_, nullptr, nullptr, nullptr);
    if (pid_ == 0) {
      if (::chdir(FMS_SOURCE_DIR) != 0) ::_exit(127);
      ::setenv("TERM", "dumb", 1);
      ::execv(FMS_EXE, argv.data());
      ::_exit(127);
    }
  }
  // The process has not ended (a Ctrl-C that killed it would show here).
  bool alive() {
    int status = 0;
    return pid_ > 0 && ::waitpid(pid_, &status, WNOHANG) == 0;
  }
  // Everything read since the last mark().
  std::string since_mark() const { return seen_.substr(mark_); }
  void mark() { mark_ = from_ = seen_.size(); }
  // Reads whatever arrives for `ms` milliseconds.
  void drain(int ms) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
    while (std::chrono::steady_clock::now() < end) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      char buf[4096];
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n <= 0) break;
      seen_.append(buf, static_cast<std::size_t>(n));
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
  std::size_t from_ = 0, mark_ = 0;
};

std::size_t count(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (auto at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

std::string temp_path(const std::string& stem) {
  return (std::filesystem::temp_directory_path() / (stem + "_" + std::to_string(::getpid())))
      .string();
}

// `fms serve` with a new key, for a console over the link.
class Server {
 public:
  Server() : key_(temp_path("fms_pty_key")) {
    std::filesystem::remove(key_);
    int out[2];
    if (::pipe(out) != 0) return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(out[1], STDOUT_FILENO);
      ::close(out[0]);
      const int null = ::open("/dev/null", O_WRONLY);
      ::dup2(null, STDERR_FILENO);
      ::execl(FMS_EXE, FMS_EXE, "serve", "--new-key", "--key", key_.c_str(), "--speed", "20",
              static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ::close(out[1]);
    std::string said;
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (said.find('\n') == std::string::npos && std::chrono::steady_clock::now() < end) {
      pollfd p{out[0], POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      char buf[256];
      const ssize_t n = ::read(out[0], buf, sizeof buf);
      if (n <= 0) break;
      said.append(buf, static_cast<std::size_t>(n));
    }
    ::close(out[0]);
    const std::string prefix = "fms serve: listening on ";
    if (said.rfind(prefix, 0) == 0)
      address_ = said.substr(prefix.size(), said.find('\n') - prefix.size());
  }
  ~Server() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, nullptr, 0);
    }
    std::filesystem::remove(key_);
  }
  const std::string& address() const { return address_; }
  const std::string& key() const { return key_; }

 private:
  std::string key_, address_;
  pid_t pid_ = -1;
};

// Ctrl-C at the prompt drops the line typed so far; during a wait it stops waiting; during a
// watch it ends the watch; the console answers the next command every time.
void ctrl_c_session(Terminal& t) {
  ASSERT_TRUE(t.expect("fms uav1 ["));
  t.type("stat");
  ASSERT_TRUE(t.expect("stat"));
  t.type("\x03");  // Ctrl-C
  t.type("us\n");  // what is left of "status" after the line was cleared
  ASSERT_TRUE(t.expect("unknown command 'us'"));
  ASSERT_TRUE(t.alive());
  t.type("wait 1000\n");
  t.drain(500);  // the wait is under way
  t.type("\x03");
  ASSERT_TRUE(t.expect("uav1: wait cancelled (Ctrl-C)"));
  t.type("status\n");
  ASSERT_TRUE(t.expect("uav1: "));
  ASSERT_TRUE(t.expect("queued"));
  t.type("watch\n");
  ASSERT_TRUE(t.expect("watch: uav1"));
  t.type("\x03");
  ASSERT_TRUE(t.expect("watch ended"));
  t.type("vehicles\n");
  ASSERT_TRUE(t.expect("uav1 "));
  ASSERT_TRUE(t.alive());
}

}  // namespace

TEST(ConsolePty, CtrlCNeverEndsTheConsole) {
  const std::string history = temp_path("fms_history_ctrl_c");
  Terminal t(history);
  ctrl_c_session(t);
  t.type("quit\n");  // on the ground: no question
  // It leaves when told to, with status 1: commands failed ('us', the cancelled wait).
  EXPECT_EQ(t.wait_exit(), 1);
  std::filesystem::remove(history);
}

TEST(ConsolePty, CtrlCNeverEndsTheConsoleOverTheLink) {
  Server server;
  ASSERT_FALSE(server.address().empty());
  const std::string history = temp_path("fms_history_ctrl_c_link");
  Terminal t({"repl", "--connect", server.address(), "--key", server.key(), "--history", history});
  ctrl_c_session(t);
  // Quitting a commanding console over the link with a vehicle in the air says what follows.
  t.type("vcl TakeoffTo (0, 0, -5) rel\n");
  ASSERT_TRUE(t.expect("appended"));
  t.type("wait 6\n");
  ASSERT_TRUE(t.expect("waited"));
  t.type("quit\n");
  ASSERT_TRUE(t.expect("1 vehicle is airborne (uav1); quitting releases command: they fly on"));
  ASSERT_TRUE(t.expect("Quit anyway? [y/N]"));
  t.type("y\n");
  EXPECT_EQ(t.wait_exit(), 1);
  std::filesystem::remove(history);
}

TEST(ConsolePty, CtrlDAndQuitAskWithVehiclesInTheAir) {
  const std::string history = temp_path("fms_history_quit");
  Terminal t(history);
  ASSERT_TRUE(t.expect("fms uav1 ["));
  t.type("vcl TakeoffTo (0, 0, -5) rel; Hover (0, 0, 0) rel 100 sec\n");
  ASSERT_TRUE(t.expect("appended"));
  t.type("wait 6\n");
  ASSERT_TRUE(t.expect("waited"));
  ASSERT_TRUE(t.expect("fms uav1 [running Hover]> "));  // Ctrl-D at the prompt, not typed ahead
  t.type("\x04");                                       // Ctrl-D
  ASSERT_TRUE(t.expect(
      "1 vehicle is airborne (uav1); quitting stops the simulated world in this process: they "
      "are gone with it."));
  ASSERT_TRUE(t.expect("Quit anyway? [y/N]"));
  t.type("n\n");
  t.type("status\n");
  ASSERT_TRUE(t.expect("uav1: running Hover"));
  t.type("quit\n");
  ASSERT_TRUE(t.expect("Quit anyway? [y/N]"));
  t.type("\x03");  // Ctrl-C at the question: no
  t.type("status\n");
  ASSERT_TRUE(t.expect("uav1: running Hover"));
  ASSERT_TRUE(t.alive());
  t.type("quit\n");
  ASSERT_TRUE(t.expect("Quit anyway? [y/N]"));
  t.type("y\n");
  EXPECT_EQ(t.wait_exit(), 0);
  std::filesystem::remove(history);
}

// Interactively a VCL error is shown once, in full (source line and caret); it was shown as
// the one-line error and then again in full.
TEST(ConsolePty, VclErrorsAreShownOnce) {
  const std::string history = temp_path("fms_history_vcl");
  Terminal t(history);
  ASSERT_TRUE(t.expect("fms uav1 ["));
  t.mark();
  t.type("vcl FlyTo (1, 2\n");
  ASSERT_TRUE(t.expect("^"));
  t.type("status\n");
  ASSERT_TRUE(t.expect("queued"));
  EXPECT_EQ(count(t.since_mark(), "expected ','"), 1u) << t.since_mark();
  EXPECT_EQ(count(t.since_mark(), "<vcl>:1:12: error: expected ',' after '2'"), 1u)
      << t.since_mark();
  t.type("quit\n");
  EXPECT_EQ(t.wait_exit(), 1);  // a command failed
  std::filesystem::remove(history);
}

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

// What happens while the console sits at the prompt is printed as it happens, above the prompt,
// and the prompt follows the vehicle's state; the line typed so far stays. It used to print
// nothing unless 'watch' ran, and the prompt's "[running TakeoffTo]" went stale.
TEST(ConsolePty, EventsArrivingAtThePromptArePrintedAboveItAndThePromptFollows) {
  const std::string history = temp_path("fms_history_events");
  Terminal t({"repl", "--speed", "2", "--history", history});
  ASSERT_TRUE(t.expect("fms uav1 [empty Hold]> "));
  t.type("vcl TakeoffTo (0, 0, -3) rel\n");
  ASSERT_TRUE(t.expect("appended"));
  ASSERT_TRUE(t.expect("fms uav1 [running TakeoffTo]> "));
  t.type("sta");  // typed, not entered, while the vehicle climbs
  ASSERT_TRUE(t.expect("TakeoffTo  done"));
  ASSERT_TRUE(t.expect("mission complete"));
  ASSERT_TRUE(t.expect("fms uav1 [idle Hold]> sta"));  // the prompt now, and the line kept
  t.type("tus\n");
  ASSERT_TRUE(t.expect("uav1: idle Hold"));
  t.type("quit\n");
  ASSERT_TRUE(t.expect("Quit anyway? [y/N]"));  // it hovers at 3 m
  t.type("y\n");
  EXPECT_EQ(t.wait_exit(), 0);
  std::filesystem::remove(history);
}

// Over the link, another console taking command, and then its link being lost, are printed at
// the prompt of a console that sits there (both used to print nothing).
TEST(ConsolePty, AuthorityMovingAndTheLostLinkFailsafeArePrintedAtThePrompt) {
  Server server;
  ASSERT_FALSE(server.address().empty());
  const std::string history = temp_path("fms_history_authority");
  Terminal t({"repl", "--connect", server.address(), "--key", server.key(), "--history", history});
  ASSERT_TRUE(t.expect("fms uav1 [empty Hold]> "));
  fms::link::ClientOptions o;
  o.host = "127.0.0.1";
  o.port = static_cast<std::uint16_t>(
      std::stoi(server.address().substr(server.address().rfind(':') + 1)));
  o.key = fms::link::load_key(server.key());
  o.command = false;
  auto other = std::make_unique<fms::link::Client>(o);
  ASSERT_EQ(other->call({{"op", "take"}})["commander"], true);
  const std::string id = std::to_string(other->link_id());
  ASSERT_TRUE(t.expect("authority: link " + id + " took command authority from link "));
  ASSERT_TRUE(t.expect("fms uav1 [empty Hold]> "));  // the prompt again, below it
  other.reset();                                     // lost: closed without a release
  ASSERT_TRUE(t.expect("authority: the command link of link " + id + " was lost"));
  ASSERT_TRUE(t.expect("failsafe: lost_link: command link lost"));
  ASSERT_TRUE(t.alive());
  t.type("take\n");
  ASSERT_TRUE(t.expect("this console commands"));
  t.type("quit\n");
  EXPECT_EQ(t.wait_exit(), 0);
  std::filesystem::remove(history);
}
