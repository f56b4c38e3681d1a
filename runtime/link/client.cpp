#include "link/client.h"

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <vector>

#include "link/payload.h"

namespace fms::link {

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string where(const ClientOptions& o) {
  return o.host + ":" + std::to_string(o.port);
}

// A connected blocking socket, or LinkError.
int connect_to(const ClientOptions& o) {
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const std::string port = std::to_string(o.port);
  if (const int e = ::getaddrinfo(o.host.c_str(), port.c_str(), &hints, &found); e != 0)
    throw LinkError("cannot resolve " + o.host + ": " + ::gai_strerror(e));
  std::string why = "no address";
  int fd = -1;
  for (addrinfo* a = found; a && fd < 0; a = a->ai_next) {
    fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC | SOCK_NONBLOCK, a->ai_protocol);
    if (fd < 0) {
      why = std::strerror(errno);
      continue;
    }
    if (::connect(fd, a->ai_addr, a->ai_addrlen) != 0 && errno != EINPROGRESS) {
      why = std::strerror(errno);
      ::close(fd);
      fd = -1;
      continue;
    }
    pollfd p{fd, POLLOUT, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(o.connect_timeout_s * 1000));
    int err = 0;
    socklen_t len = sizeof err;
    if (ready <= 0) {
      why = "timed out";
    } else if (::getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len) != 0 || err != 0) {
      why = std::strerror(err ? err : errno);
    } else {
      break;
    }
    ::close(fd);
    fd = -1;
  }
  ::freeaddrinfo(found);
  if (fd < 0) throw LinkError("cannot connect to " + where(o) + ": " + why);
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL, 0) & ~O_NONBLOCK);
  const int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  return fd;
}

}  // namespace

Client::Client(ClientOptions options) : opt_(std::move(options)), reader_buf_(opt_.key) {
  fd_ = connect_to(opt_);
  // The hello comes first; until it verifies nothing else is read.
  FrameReader& reader = reader_buf_;
  Frame hello;
  const double deadline = now_s() + opt_.connect_timeout_s;
  std::uint8_t buf[4096];
  for (;;) {
    const ParseResult r = reader.next(hello);
    if (r.status == ParseStatus::kFrame) break;
    if (r.status == ParseStatus::kBadTag) {
      ::close(fd_);
      throw LinkError(where(opt_) +
                      ": the server's hello does not verify with this key (wrong key?)");
    }
    if (r.status == ParseStatus::kMalformed) {
      ::close(fd_);
      throw LinkError(where(opt_) + ": not an fms link server (" + r.error + ")");
    }
    pollfd p{fd_, POLLIN, 0};
    const double left = deadline - now_s();
    if (left <= 0 || ::poll(&p, 1, static_cast<int>(left * 1000) + 1) <= 0) {
      ::close(fd_);
      throw LinkError(where(opt_) + ": no hello from the server within " +
                      std::to_string(static_cast<int>(opt_.connect_timeout_s)) + " s");
    }
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) {
      ::close(fd_);
      throw LinkError(where(opt_) + ": the server closed the connection before its hello" +
                      (n < 0 ? std::string(": ") + std::strerror(errno) : std::string()));
    }
    reader.feed(std::span(buf, static_cast<std::size_t>(n)));
  }
  if (hello.type != FrameType::kHello) {
    ::close(fd_);
    throw LinkError(where(opt_) + ": the server's first frame is a " + to_string(hello.type) +
                    ", not a hello");
  }
  link_id_ = hello.link_id;
  state_ = LinkState(link_id_, true);
  (void)state_.accept(hello);
  // Whatever the reader holds past the hello is left in it for the read loop.
  last_send_s_ = now_s();
  reader_ = std::thread([this] { read_loop(); });
  const nlohmann::json attached = call(
      {{"op", "attach"}, {"role", opt_.command ? "command" : "telemetry"}}, opt_.connect_timeout_s);
  if (!attached.value("ok", false)) {
    const std::string why = attached.value("error", std::string("attach refused"));
    close(false);
    throw LinkError(where(opt_) + ": " + why);
  }
  commander_ = attached.value("commander", false);
  attach_note_ = attached.value("note", std::string());
}

Client::~Client() {
  close(false);
}

std::string Client::error() const {
  std::lock_guard lock(mutex_);
  return error_;
}

void Client::close(bool release) {
  if (closing_.exchange(true)) return;
  if (release && !dead_ && commander_) {
    try {
      call({{"op", "release"}}, 2.0);
    } catch (const LinkError&) {
      // The link is already down; the server treats that as lost either way.
    }
  }
  ::shutdown(fd_, SHUT_RDWR);
  if (reader_.joinable()) reader_.join();
  ::close(fd_);
  fail("closed");
}

void Client::fail(const std::string& why) {
  {
    std::lock_guard lock(mutex_);
    if (error_.empty()) error_ = why;
  }
  dead_ = true;
  replied_.notify_all();
}

void Client::send_request(std::uint64_t counter, const nlohmann::json& request) {
  Frame f;
  f.type = FrameType::kCommand;
  f.link_id = link_id_;
  f.counter = counter;
  f.payload = dump_payload(request);
  if (f.payload.size() > kMaxPayloadBytes)
    throw LinkError("request of " + std::to_string(f.payload.size()) +
                    " bytes is larger than a link frame (" + std::to_string(kMaxPayloadBytes) +
                    ")");
  const std::vector<std::uint8_t> bytes = encode(opt_.key, f);
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = std::string("send failed: ") + std::strerror(errno);
      fail(why);
      throw LinkError(where(opt_) + ": " + why);
    }
    done += static_cast<std::size_t>(n);
  }
}

nlohmann::json Client::call(const nlohmann::json& request, double timeout_s) {
  if (dead_) throw LinkError(where(opt_) + ": link down: " + error());
  std::uint64_t counter = 0;
  {
    std::lock_guard send_lock(send_mutex_);
    counter = ++out_counter_;
    {
      std::lock_guard lock(mutex_);
      pending_[counter];
    }
    send_request(counter, request);
    last_send_s_ = now_s();
  }
  std::unique_lock lock(mutex_);
  const bool got = replied_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                                     [&] { return pending_[counter].has_value() || dead_.load(); });
  std::optional<nlohmann::json> reply = std::move(pending_[counter]);
  pending_.erase(counter);
  if (reply) return *reply;
  if (!got)
    throw LinkError(where(opt_) + ": no reply to '" + request.value("op", std::string("?")) +
                    "' within " + std::to_string(static_cast<int>(timeout_s)) + " s");
  throw LinkError(where(opt_) + ": link down: " + error_);
}

void Client::dispatch(const Frame& frame) {
  const std::string bad = state_.accept(frame);
  if (!bad.empty()) return;  // a frame not for this link, stale or replayed: dropped
  Result<nlohmann::json> j = parse_payload(frame.payload);
  if (!j) return;
  if (frame.type == FrameType::kReply) {
    const std::uint64_t re = j->value("re", std::uint64_t{0});
    std::lock_guard lock(mutex_);
    auto it = pending_.find(re);
    if (it != pending_.end()) {
      it->second = std::move(*j);
      replied_.notify_all();
    }
    return;
  }
  if (frame.type != FrameType::kTelemetry) return;
  if (j->value("kind", std::string()) == "authority" && j->contains("commander")) {
    const nlohmann::json& who = (*j)["commander"];
    commander_ = who.is_number() && who.get<std::uint32_t>() == link_id_;
  }
  if (opt_.on_telemetry) opt_.on_telemetry(*j);
}

void Client::read_loop() {
  FrameReader& reader = reader_buf_;
  std::vector<std::uint8_t> buf(64 * 1024);
  Frame frame;
  bool fed = reader.buffered() > 0;  // bytes that came with the hello
  for (;;) {
    if (!fed) {
      pollfd p{fd_, POLLIN, 0};
      const int ready = ::poll(&p, 1, static_cast<int>(opt_.ping_period_s * 500));
      if (ready < 0 && errno != EINTR) {
        fail(std::string("poll failed: ") + std::strerror(errno));
        return;
      }
      if (ready > 0) {
        const ssize_t n = ::recv(fd_, buf.data(), buf.size(), 0);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
          fail(n == 0 ? "the server closed the connection"
                      : std::string("read failed: ") + std::strerror(errno));
          return;
        }
        reader.feed(std::span(buf.data(), static_cast<std::size_t>(n)));
        fed = true;
      }
    }
    if (fed) {
      fed = false;
      for (;;) {
        const ParseResult r = reader.next(frame);
        if (r.status == ParseStatus::kNeedMore) break;
        if (r.status == ParseStatus::kMalformed) {
          fail("unreadable stream from the server: " + r.error);
          ::shutdown(fd_, SHUT_RDWR);
          return;
        }
        if (r.status == ParseStatus::kFrame) dispatch(frame);
      }
    }
    if (closing_) continue;
    // A console that has sent nothing for a ping period, commanding or not, says it is still
    // there: the server closes a link silent for its idle timeout, and loses a silent
    // commander much sooner.
    std::unique_lock send_lock(send_mutex_, std::try_to_lock);
    if (send_lock.owns_lock() && now_s() - last_send_s_ >= opt_.ping_period_s) {
      try {
        send_request(++out_counter_, {{"op", "ping"}});
        last_send_s_ = now_s();
      } catch (const LinkError&) {
        return;
      }
    }
  }
}

}  // namespace fms::link
