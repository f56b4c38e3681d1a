// A raw HTTP/1.1 and WebSocket (RFC 6455) client over loopback for the station's tests and its
// bench: written here from the RFC, sharing no code with the server (civetweb), so that a test
// sees the bytes a browser would. Text frames masked as a client must; frames of any size read
// back; nothing but POSIX sockets.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace fms::station::test {

inline int connect_loopback(std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw std::runtime_error("socket failed");
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(port);
  sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) != 0) {
    ::close(fd);
    throw std::runtime_error("connect to 127.0.0.1:" + std::to_string(port) + " failed");
  }
  const int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  return fd;
}

inline void send_all(int fd, const std::string& bytes) {
  std::size_t sent = 0;
  while (sent < bytes.size()) {
    const ssize_t n = ::send(fd, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) throw std::runtime_error("send failed");
    sent += static_cast<std::size_t>(n);
  }
}

// Reads what is there within timeout_ms; false at the end of the stream or on time-out.
inline bool read_some(int fd, std::string& into, int timeout_ms) {
  pollfd p{fd, POLLIN, 0};
  if (::poll(&p, 1, timeout_ms) <= 0) return false;
  char buf[65536];
  const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
  if (n <= 0) return false;
  into.append(buf, static_cast<std::size_t>(n));
  return true;
}

struct HttpAnswer {
  int status = 0;
  std::map<std::string, std::string> headers;  // names in lower case
  std::string body;
  std::string header(const std::string& name) const {
    const auto it = headers.find(name);
    return it == headers.end() ? std::string() : it->second;
  }
};

// Parses the status line and headers of `raw` (up to the blank line); the rest is the body.
inline HttpAnswer parse_http(const std::string& raw) {
  HttpAnswer a;
  const std::size_t end = raw.find("\r\n\r\n");
  const std::string head = raw.substr(0, end);
  a.body = end == std::string::npos ? std::string() : raw.substr(end + 4);
  std::size_t at = head.find("\r\n");
  const std::string status_line = head.substr(0, at);
  if (status_line.rfind("HTTP/1.", 0) == 0 && status_line.size() >= 12)
    a.status = std::stoi(status_line.substr(9, 3));
  while (at != std::string::npos) {
    const std::size_t next = head.find("\r\n", at + 2);
    const std::string line = head.substr(at + 2, next - at - 2);
    const std::size_t colon = line.find(':');
    if (colon != std::string::npos) {
      std::string name = line.substr(0, colon);
      std::transform(name.begin(), name.end(), name.begin(),
                     [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
      std::string value = line.substr(colon + 1);
      value.erase(0, value.find_first_not_of(' '));
      a.headers[name] += (a.headers.count(name) && !a.headers[name].empty() ? "\n" : "") + value;
    }
    at = next;
  }
  return a;
}

// One request on a connection of its own, read to its end.
inline HttpAnswer http_request(std::uint16_t port, const std::string& method,
                               const std::string& path, const std::string& extra_headers = {}) {
  const int fd = connect_loopback(port);
  send_all(fd, method + " " + path + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
                   "\r\n" + extra_headers + "Connection: close\r\n\r\n");
  std::string raw;
  while (read_some(fd, raw, 5000)) {
  }
  ::close(fd);
  return parse_http(raw);
}

inline HttpAnswer http_get(std::uint16_t port, const std::string& path,
                           const std::string& extra_headers = {}) {
  return http_request(port, "GET", path, extra_headers);
}

// "fms_session=..." from a 303's Set-Cookie, as a browser would send it back.
inline std::string cookie_of(const HttpAnswer& a) {
  const std::string set = a.header("set-cookie");
  return set.substr(0, set.find(';'));
}

class WsClient {
 public:
  // Opens /ws with the cookie and Origin given (empty: the header is left out). status() is the
  // HTTP status of the answer: 101 when the upgrade was accepted.
  WsClient(std::uint16_t port, const std::string& cookie, const std::string& origin) {
    fd_ = connect_loopback(port);
    std::string request = "GET /ws HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
                          "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                          "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                          "Sec-WebSocket-Version: 13\r\n";
    if (!cookie.empty()) request += "Cookie: " + cookie + "\r\n";
    if (!origin.empty()) request += "Origin: " + origin + "\r\n";
    send_all(fd_, request + "\r\n");
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (buffer_.find("\r\n\r\n") == std::string::npos &&
           std::chrono::steady_clock::now() < deadline)
      if (!read_some(fd_, buffer_, 100) && closed_by_peer()) break;
    const std::size_t end = buffer_.find("\r\n\r\n");
    answer_ = parse_http(buffer_.substr(0, end == std::string::npos ? buffer_.size() : end + 4));
    buffer_.erase(0, end == std::string::npos ? buffer_.size() : end + 4);
    if (answer_.status != 101) {
      while (read_some(fd_, buffer_, 500)) {
      }
      answer_.body = buffer_;
    }
  }
  ~WsClient() {
    if (fd_ >= 0) ::close(fd_);
  }
  WsClient(const WsClient&) = delete;
  WsClient& operator=(const WsClient&) = delete;

  int status() const { return answer_.status; }
  const HttpAnswer& answer() const { return answer_; }

  // One frame, masked; opcode 1 text, 2 binary, 8 close, 9 ping; fin false for a fragment.
  void send_frame(int opcode, const std::string& payload, bool fin = true) {
    std::string f;
    f.push_back(static_cast<char>((fin ? 0x80 : 0) | opcode));
    const std::size_t n = payload.size();
    if (n < 126) {
      f.push_back(static_cast<char>(0x80 | n));
    } else if (n < 65536) {
      f.push_back(static_cast<char>(0x80 | 126));
      f.push_back(static_cast<char>(n >> 8));
      f.push_back(static_cast<char>(n & 0xff));
    } else {
      f.push_back(static_cast<char>(0x80 | 127));
      for (int k = 7; k >= 0; --k) f.push_back(static_cast<char>((n >> (8 * k)) & 0xff));
    }
    std::uint8_t mask[4];
    for (auto& m : mask) m = static_cast<std::uint8_t>(rng_());
    f.append(reinterpret_cast<const char*>(mask), 4);
    for (std::size_t i = 0; i < n; ++i) f.push_back(static_cast<char>(payload[i] ^ mask[i % 4]));
    send_all(fd_, f);
  }
  void send_text(const std::string& text) { send_frame(1, text); }
  void send_json(const nlohmann::json& j) { send_text(j.dump()); }

  struct Frame {
    int opcode = 0;
    std::string payload;
  };
  // The next whole frame within timeout_s, or none (time-out or the stream ended).
  std::optional<Frame> next_frame(double timeout_s) {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    for (;;) {
      if (std::optional<Frame> f = take_frame()) return f;
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                            deadline - std::chrono::steady_clock::now())
                            .count();
      if (left <= 0 || !read_some(fd_, buffer_, static_cast<int>(left))) {
        if (std::optional<Frame> f = take_frame()) return f;
        return std::nullopt;
      }
    }
  }
  // The next text message that is JSON and satisfies `want`, within timeout_s (others are
  // skipped); null if none came.
  nlohmann::json next(double timeout_s, const std::function<bool(const nlohmann::json&)>& want) {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    for (;;) {
      const double left =
          std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
      if (left <= 0) return nullptr;
      const std::optional<Frame> f = next_frame(left);
      if (!f) return nullptr;
      if (f->opcode == 8) {
        close_payload_ = f->payload;
        return nullptr;
      }
      if (f->opcode != 1) continue;
      const nlohmann::json j = nlohmann::json::parse(f->payload, nullptr, false);
      if (!j.is_discarded() && want(j)) return j;
    }
  }
  nlohmann::json next_of_type(const std::string& type, double timeout_s = 5) {
    return next(timeout_s, [&](const nlohmann::json& j) { return j.value("type", "") == type; });
  }
  // The reply to message `id`.
  nlohmann::json reply_to(int id, double timeout_s = 10) {
    return next(timeout_s, [&](const nlohmann::json& j) {
      return j.value("type", "") == "reply" && j.contains("id") && j["id"] == id;
    });
  }
  // Sends a line and waits for its reply.
  nlohmann::json line(const std::string& text, const std::string& vehicle = "uav1",
                      double timeout_s = 10) {
    const int id = ++id_;
    send_json({{"type", "line"}, {"id", id}, {"vehicle", vehicle}, {"text", text}});
    return reply_to(id, timeout_s);
  }
  int new_id() { return ++id_; }
  // The payload of the close frame the server sent, once next() has met one.
  const std::string& close_payload() const { return close_payload_; }
  bool closed_by_peer() {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 0) <= 0) return false;
    char c;
    return ::recv(fd_, &c, 1, MSG_PEEK) == 0;
  }

 private:
  std::optional<Frame> take_frame() {
    if (buffer_.size() < 2) return std::nullopt;
    const auto byte = [&](std::size_t i) { return static_cast<std::uint8_t>(buffer_[i]); };
    std::size_t at = 2;
    std::uint64_t n = byte(1) & 0x7f;
    if (n == 126) {
      if (buffer_.size() < 4) return std::nullopt;
      n = (std::uint64_t{byte(2)} << 8) | byte(3);
      at = 4;
    } else if (n == 127) {
      if (buffer_.size() < 10) return std::nullopt;
      n = 0;
      for (std::size_t k = 0; k < 8; ++k) n = (n << 8) | byte(2 + k);
      at = 10;
    }
    if (buffer_.size() < at + n) return std::nullopt;
    Frame f{byte(0) & 0x0f, buffer_.substr(at, static_cast<std::size_t>(n))};
    buffer_.erase(0, at + static_cast<std::size_t>(n));
    return f;
  }

  int fd_ = -1;
  int id_ = 0;
  std::string buffer_;
  std::string close_payload_;
  HttpAnswer answer_;
  std::mt19937 rng_{12345};
};

}  // namespace fms::station::test
