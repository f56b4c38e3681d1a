// The console's side of the link: connects to `fms serve`, checks the server's hello against
// the key, attaches as commander or telemetry-only, sends requests and waits for their
// replies, and hands every telemetry message to a callback. A background thread reads the
// socket and pings, so that the server knows the console is still there.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "link/frame.h"

namespace fms::link {

class LinkError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ClientOptions {
  std::string host = "127.0.0.1";
  std::uint16_t port = 0;
  Key key{};
  bool command = true;  // ask for command authority when attaching (granted if nobody has it)
  double connect_timeout_s = 5;
  double ping_period_s = 1;  // well inside the server's command_silence_s and idle_timeout_s
  // Called on the reader thread for every telemetry message, in the order sent; keep it short.
  std::function<void(const nlohmann::json&)> on_telemetry;
};

class Client {
 public:
  // Connects and attaches; throws LinkError saying why it could not (refused connection,
  // wrong key: the server's hello does not verify, not an fms server, timeout).
  explicit Client(ClientOptions options);
  ~Client();  // close(false): to the server this looks like a lost link if it commanded
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  // Sends one request and returns the server's reply object ({"ok": ..., "re": counter}).
  // Throws LinkError if the link is down or no reply comes within timeout_s.
  nlohmann::json call(const nlohmann::json& request, double timeout_s = 60);

  std::uint32_t link_id() const { return link_id_; }
  bool commander() const { return commander_.load(); }
  bool connected() const { return !dead_.load(); }
  std::string error() const;  // why the link went down, once it has
  std::string attach_note() const { return attach_note_; }

  // Ends the link. With release, a commander gives up command authority first, so the server
  // does not treat the end as a lost link.
  void close(bool release);

 private:
  void read_loop();
  void fail(const std::string& why);
  void send_request(std::uint64_t counter, const nlohmann::json& request);
  void dispatch(const Frame& frame);

  ClientOptions opt_;
  int fd_ = -1;
  std::uint32_t link_id_ = 0;
  LinkState state_;
  std::mutex send_mutex_;
  std::uint64_t out_counter_ = 0;
  double last_send_s_ = 0;
  FrameReader reader_buf_;
  mutable std::mutex mutex_;  // guards pending_, error_
  std::condition_variable replied_;
  std::map<std::uint64_t, std::optional<nlohmann::json>> pending_;
  std::string error_;
  std::string attach_note_;
  std::atomic<bool> dead_{false};
  std::atomic<bool> closing_{false};
  std::atomic<bool> commander_{false};
  std::thread reader_;
};

}  // namespace fms::link
