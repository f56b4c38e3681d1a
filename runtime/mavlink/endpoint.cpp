#include "mavlink/endpoint.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "mavlink/door.h"

namespace fms::mavlink {

namespace {

constexpr std::size_t kMaxTcpClients = 8;
constexpr std::size_t kMaxQueuedBytes = 1u << 20;  // per TCP client: telemetry dropped beyond

double steady_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string sys_error(const std::string& what) {
  return what + ": " + std::strerror(errno);
}

void set_nonblocking(int fd) {
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL, 0) | O_NONBLOCK);
}

sockaddr_in resolve(const Address& a) {
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(a.port);
  if (::inet_pton(AF_INET, a.host.c_str(), &sa.sin_addr) == 1) return sa;
  addrinfo hints{}, *res = nullptr;
  hints.ai_family = AF_INET;
  if (::getaddrinfo(a.host.c_str(), nullptr, &hints, &res) != 0 || !res)
    throw std::runtime_error("mavlink: cannot resolve host '" + a.host + "'");
  sa.sin_addr = reinterpret_cast<sockaddr_in*>(res->ai_addr)->sin_addr;
  ::freeaddrinfo(res);
  return sa;
}

std::string to_string(const sockaddr_in& sa) {
  char ip[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &sa.sin_addr, ip, sizeof ip);
  return std::string(ip) + ":" + std::to_string(ntohs(sa.sin_port));
}

}  // namespace

Result<Address> parse_address(std::string_view text) {
  const std::string quoted = "'" + std::string(text) + "': ";
  Address a;
  const std::size_t colon = text.find(':');
  const std::size_t last = text.rfind(':');
  if (colon == std::string_view::npos || last == colon)
    return fail(quoted + "expected udp:HOST:PORT or tcp:HOST:PORT");
  const std::string_view scheme = text.substr(0, colon);
  if (scheme == "udp")
    a.transport = Transport::kUdp;
  else if (scheme == "tcp")
    a.transport = Transport::kTcp;
  else
    return fail(quoted + "the transport must be udp or tcp, not '" + std::string(scheme) + "'");
  a.host = std::string(text.substr(colon + 1, last - colon - 1));
  if (a.host.empty()) return fail(quoted + "no host given");
  const std::string_view port = text.substr(last + 1);
  unsigned value = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
  const unsigned lowest = a.transport == Transport::kTcp ? 0 : 1;
  if (port.empty() || ec != std::errc() || end != port.data() + port.size() || value < lowest ||
      value > 65535)
    return fail(quoted + "the port must be a number from " + std::to_string(lowest) +
                " to 65535, not '" + std::string(port) + "'");
  a.port = static_cast<std::uint16_t>(value);
  return a;
}

struct Endpoint::Impl {
  struct Client {
    int fd = -1;
    std::string peer;
    Parser parser;
    std::vector<std::uint8_t> out;
  };

  Impl(link::Service& service, EndpointOptions options)
      : opt(std::move(options)),
        signing(opt.signing, opt.signing_key, opt.signing_link_id),
        door(
            service, opt,
            [this](std::vector<std::uint8_t> f) { send_all(signing.outgoing(std::move(f))); },
            [this] { wake(); }) {
    if (::pipe(wake_pipe) != 0) throw std::runtime_error(sys_error("mavlink: pipe"));
    set_nonblocking(wake_pipe[0]);
    set_nonblocking(wake_pipe[1]);
    const sockaddr_in target = resolve(opt.address);
    const std::string where = (opt.address.transport == Transport::kUdp ? "udp:" : "tcp:") +
                              opt.address.host + ":" + std::to_string(opt.address.port);
    const int type = opt.address.transport == Transport::kUdp ? SOCK_DGRAM : SOCK_STREAM;
    fd = ::socket(AF_INET, type, 0);
    if (fd < 0) throw std::runtime_error(sys_error("mavlink: socket for " + where));
    set_nonblocking(fd);
    if (opt.address.transport == Transport::kUdp) {
      // The vehicle's side: send to the ground station; bind the address family's wildcard or
      // loopback (as the target is), any port; the station answers to where the frames came from.
      sockaddr_in local{};
      local.sin_family = AF_INET;
      local.sin_addr.s_addr =
          (ntohl(target.sin_addr.s_addr) >> 24) == 127 ? htonl(INADDR_LOOPBACK) : INADDR_ANY;
      if (::bind(fd, reinterpret_cast<sockaddr*>(&local), sizeof local) != 0)
        throw std::runtime_error(sys_error("mavlink: bind for " + where));
      udp_target = target;
    } else {
      const int one = 1;
      ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
      if (::bind(fd, reinterpret_cast<const sockaddr*>(&target), sizeof target) != 0)
        throw std::runtime_error(sys_error("mavlink: cannot listen on " + where));
      if (::listen(fd, 8) != 0) throw std::runtime_error(sys_error("mavlink: listen " + where));
    }
    sockaddr_in bound{};
    socklen_t len = sizeof bound;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &len);
    port = ntohs(bound.sin_port);
    thread = std::thread([this] { run(); });
  }

  ~Impl() {
    stop();
    for (Client& c : clients) ::close(c.fd);
    if (fd >= 0) ::close(fd);
    ::close(wake_pipe[0]);
    ::close(wake_pipe[1]);
  }

  void stop() {
    if (stopping.exchange(true)) return;
    wake();
    if (thread.joinable()) thread.join();
  }

  void wake() {
    const char b = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_pipe[1], &b, 1);
  }

  void log(const std::string& line) const {
    if (opt.log) opt.log(line);
  }

  // The loop's thread only.
  void send_all(const std::vector<std::uint8_t>& frame) {
    if (opt.address.transport == Transport::kUdp) {
      ::sendto(fd, frame.data(), frame.size(), MSG_NOSIGNAL,
               reinterpret_cast<const sockaddr*>(&udp_target), sizeof udp_target);
      return;
    }
    for (Client& c : clients) {
      if (c.out.size() + frame.size() > kMaxQueuedBytes) continue;  // not reading: dropped
      c.out.insert(c.out.end(), frame.begin(), frame.end());
    }
  }

  // Every frame the parser accepts passes signing first; the door gets only frames it may obey,
  // a verified signed frame with its signature taken off (the door refuses signed frames: it
  // cannot check them).
  void received(Parser& parser, std::span<const std::uint8_t> bytes) {
    for (Frame& f : parser.feed(bytes)) {
      const Verdict v = signing.incoming(f);
      if (!accepted(v)) {
        refused(f, v);
        continue;
      }
      if (v == Verdict::kSigned) {
        f.incompat_flags = static_cast<std::uint8_t>(f.incompat_flags & ~kIncompatSigned);
        f.signature.fill(0);
      }
      door.receive(f);
    }
  }

  void refused(const Frame& f, Verdict v) {
    const SigningStats& s = signing.stats();
    const std::uint64_t n = v == Verdict::kRefusedUnsigned ? s.refused_unsigned
                            : v == Verdict::kRefusedSigned ? s.refused_signed
                            : v == Verdict::kBadSignature  ? s.refused_bad_signature
                                                           : s.refused_replayed;
    if (n > 10 && n % 100 != 0) return;
    const MessageInfo* info = find_message(f.msgid);
    log("mavlink: refused " + std::string(info ? info->name : "a frame") + " from system " +
        std::to_string(f.sysid) + " component " + std::to_string(f.compid) + ": " +
        std::string(describe(v)) + " (signing " + std::string(signing_mode_name(signing.mode())) +
        "; refused so far: unsigned " + std::to_string(s.refused_unsigned) + ", bad signature " +
        std::to_string(s.refused_bad_signature) + ", replayed " +
        std::to_string(s.refused_replayed) + ", signed with signing off " +
        std::to_string(s.refused_signed) + ")");
  }

  void read_udp() {
    std::uint8_t buf[2048];
    for (;;) {
      sockaddr_in from{};
      socklen_t len = sizeof from;
      const ssize_t n =
          ::recvfrom(fd, buf, sizeof buf, 0, reinterpret_cast<sockaddr*>(&from), &len);
      if (n <= 0) return;
      // A datagram holds whole frames: what is left of one is not carried into the next.
      Parser parser;
      received(parser, std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)));
      std::lock_guard lock(stats_mutex);
      add_parser(udp_parser_stats, parser.stats());
    }
  }

  void accept_tcp() {
    for (;;) {
      sockaddr_in from{};
      socklen_t len = sizeof from;
      const int c = ::accept(fd, reinterpret_cast<sockaddr*>(&from), &len);
      if (c < 0) return;
      if (clients.size() >= kMaxTcpClients) {
        log("mavlink: tcp " + to_string(from) + " turned away: " + std::to_string(kMaxTcpClients) +
            " ground stations connected");
        ::close(c);
        continue;
      }
      set_nonblocking(c);
      const int one = 1;
      ::setsockopt(c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      clients.push_back({c, to_string(from), {}, {}});
      {
        std::lock_guard lock(stats_mutex);
        ++tcp_clients;
      }
      log("mavlink: tcp " + clients.back().peer + " connected");
    }
  }

  // False when the client is gone.
  bool read_tcp(Client& c) {
    std::uint8_t buf[4096];
    for (;;) {
      const ssize_t n = ::recv(c.fd, buf, sizeof buf, 0);
      if (n == 0) return false;
      if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR;
      received(c.parser, std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)));
    }
  }

  bool write_tcp(Client& c) {
    while (!c.out.empty()) {
      const ssize_t n = ::send(c.fd, c.out.data(), c.out.size(), MSG_NOSIGNAL);
      if (n < 0) return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR;
      c.out.erase(c.out.begin(), c.out.begin() + n);
    }
    return true;
  }

  void close_client(std::size_t k, const char* why) {
    log("mavlink: tcp " + clients[k].peer + " closed (" + why + ")");
    {
      std::lock_guard lock(stats_mutex);
      add_parser(closed_parser_stats, clients[k].parser.stats());
    }
    ::close(clients[k].fd);
    clients.erase(clients.begin() + static_cast<std::ptrdiff_t>(k));
  }

  static void add_parser(ParserStats& t, const ParserStats& s) {
    t.frames += s.frames;
    t.v1_frames += s.v1_frames;
    t.bad_crc += s.bad_crc;
    t.unknown_msgid += s.unknown_msgid;
    t.bad_length += s.bad_length;
    t.bad_flags += s.bad_flags;
    t.skipped_bytes += s.skipped_bytes;
  }

  void run() {
    while (!stopping.load()) {
      const double now = steady_now();
      door.tick(now);
      std::vector<pollfd> fds = {{wake_pipe[0], POLLIN, 0}, {fd, POLLIN, 0}};
      for (const Client& c : clients)
        fds.push_back({c.fd, static_cast<short>(POLLIN | (c.out.empty() ? 0 : POLLOUT)), 0});
      const int wait_ms = std::max(1, static_cast<int>((door.next_due_s() - now) * 1000) + 1);
      if (::poll(fds.data(), fds.size(), wait_ms) < 0 && errno != EINTR) {
        log(sys_error("mavlink: poll"));
        return;
      }
      if (fds[0].revents & POLLIN) {
        char drain[64];
        while (::read(wake_pipe[0], drain, sizeof drain) > 0) {
        }
      }
      if (fds[1].revents & POLLIN) {
        if (opt.address.transport == Transport::kUdp)
          read_udp();
        else
          accept_tcp();
      }
      for (std::size_t k = clients.size(); k-- > 0;) {
        const short ev = fds[2 + k].revents;
        if ((ev & (POLLIN | POLLHUP | POLLERR)) && !read_tcp(clients[k]))
          close_client(k, "the ground station closed the connection");
        else if (!write_tcp(clients[k]))
          close_client(k, "write failed");
      }
      publish();
    }
  }

  void publish() {
    EndpointStats s;
    door.add_to(s);
    std::lock_guard lock(stats_mutex);
    s.tcp_clients = tcp_clients;
    const SigningStats& g = signing.stats();
    s.refused_signed += g.refused_signed;
    s.refused_unsigned = g.refused_unsigned;
    s.refused_bad_signature = g.refused_bad_signature;
    s.refused_replayed = g.refused_replayed;
    s.signed_accepted = g.signed_accepted;
    s.frames_signed = g.frames_signed;
    s.parser = closed_parser_stats;
    add_parser(s.parser, udp_parser_stats);
    for (const Client& c : clients) add_parser(s.parser, c.parser.stats());
    stats = s;
  }

  EndpointOptions opt;
  Signing signing;  // the loop's thread only (received, send_all, publish)
  Door door;
  int fd = -1;
  int wake_pipe[2] = {-1, -1};
  std::uint16_t port = 0;
  sockaddr_in udp_target{};
  std::vector<Client> clients;
  std::atomic<bool> stopping{false};
  mutable std::mutex stats_mutex;
  ParserStats udp_parser_stats, closed_parser_stats;
  std::uint64_t tcp_clients = 0;
  EndpointStats stats;
  std::thread thread;
};

Endpoint::Endpoint(link::Service& service, EndpointOptions options)
    : impl_(std::make_unique<Impl>(service, std::move(options))) {}

Endpoint::~Endpoint() = default;

std::uint16_t Endpoint::local_port() const {
  return impl_->port;
}

void Endpoint::stop() {
  impl_->stop();
}

EndpointStats Endpoint::stats() const {
  std::lock_guard lock(impl_->stats_mutex);
  return impl_->stats;
}

}  // namespace fms::mavlink
