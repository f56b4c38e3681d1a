#include "link/server.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <openssl/rand.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "link/authority.h"
#include "link/connection.h"
#include "link/payload.h"

namespace fms::link {

namespace {

constexpr std::size_t kReadChunk = 64 * 1024;
constexpr std::size_t kReadBudget = 4 * kReadChunk;  // per connection per loop iteration
constexpr double kCloseFlushS = 1.0;
constexpr int kPollMaxMs = 50;
constexpr int kUnauthenticatedLogLinesPerS = 50;

void set_nonblocking(int fd) {
  const int flags = ::fcntl(fd, F_GETFL, 0);
  if (flags >= 0) ::fcntl(fd, F_SETFL, flags | O_NONBLOCK);
}

std::string errno_text() {
  return std::strerror(errno);
}

}  // namespace

Server::Server(Service& service, ServerOptions options)
    : service_(service),
      opt_(std::move(options)),
      authority_(std::make_unique<Authority>(opt_.command_silence_s, opt_.failsafe_land_after_s)) {
  const std::string where = opt_.bind + ":" + std::to_string(opt_.port);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(opt_.port);
  if (::inet_pton(AF_INET, opt_.bind.c_str(), &addr.sin_addr) != 1)
    throw std::runtime_error("cannot listen on " + where + ": not an IPv4 address");
  listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (listen_fd_ < 0) throw std::runtime_error("cannot create a socket: " + errno_text());
  const int one = 1;
  ::setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      ::listen(listen_fd_, SOMAXCONN) != 0) {
    const std::string why = errno_text();
    ::close(listen_fd_);
    throw std::runtime_error("cannot listen on " + where + ": " + why);
  }
  socklen_t len = sizeof addr;
  ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  port_ = ntohs(addr.sin_port);
  if (::pipe2(wake_pipe_, O_CLOEXEC | O_NONBLOCK) != 0) {
    ::close(listen_fd_);
    throw std::runtime_error("cannot create the server's wake pipe: " + errno_text());
  }
  answers_->wake_fd = wake_pipe_[1];
  service_.set_wake([this] { wake(); });
  thread_ = std::thread([this] { run(); });
}

Server::~Server() {
  stop();
}

void Server::stop() {
  if (stopping_.exchange(true)) {
    if (thread_.joinable()) thread_.join();
    return;
  }
  wake();
  if (thread_.joinable()) thread_.join();
  service_.set_wake({});
  {
    std::lock_guard lock(answers_->mutex);
    answers_->wake_fd = -1;
  }
  stop_parties();
  for (auto& c : connections_) ::close(c->fd);
  connections_.clear();
  ::close(listen_fd_);
  ::close(wake_pipe_[0]);
  ::close(wake_pipe_[1]);
}

void Server::wake() {
  const char b = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_pipe_[1], &b, 1);  // full pipe: already awake
}

ServerStats Server::stats() const {
  std::lock_guard lock(stats_mutex_);
  return stats_;
}

double Server::now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void Server::log(const std::string& line) {
  if (opt_.log) opt_.log(line);
}

void Server::log_about(const Connection& c, const std::string& line) {
  if (c.authenticated)
    log(line);
  else
    log_unauthenticated(line);
}

void Server::log_unauthenticated(const std::string& line) {
  roll_unauthenticated_log(now());
  if (unauth_log_lines_ < kUnauthenticatedLogLinesPerS) {
    ++unauth_log_lines_;
    log(line);
  } else {
    ++unauth_log_left_out_;
  }
}

void Server::roll_unauthenticated_log(double t) {
  if (t - unauth_log_since_ < 1.0) return;
  if (unauth_log_left_out_ > 0)
    log("server: " + std::to_string(unauth_log_left_out_) +
        " more lines about unauthenticated connections left out in " +
        seconds(t - unauth_log_since_) + " (more than " +
        std::to_string(kUnauthenticatedLogLinesPerS) +
        " a second); the server's counters have them all");
  unauth_log_since_ = t;
  unauth_log_lines_ = 0;
  unauth_log_left_out_ = 0;
}

void Server::run() {
  std::vector<pollfd> fds;
  next_telemetry_ = now() + opt_.telemetry_period_s;
  while (!stopping_.load()) {
    fds.clear();
    fds.push_back({listen_fd_, POLLIN, 0});
    fds.push_back({wake_pipe_[0], POLLIN, 0});
    for (auto& c : connections_) {
      short events = c->closing ? 0 : POLLIN;
      if (c->queued() > 0) events |= POLLOUT;
      fds.push_back({c->fd, events, 0});
    }
    const double wait_s = std::clamp(next_telemetry_ - now(), 0.0, kPollMaxMs / 1000.0);
    const int ready = ::poll(fds.data(), fds.size(), static_cast<int>(wait_s * 1000.0 + 0.5));
    if (ready < 0 && errno != EINTR) {
      log("server: poll failed: " + errno_text());
      break;
    }
    if (stopping_.load()) break;
    const double t = now();
    if (fds[1].revents & POLLIN) {
      char drain[256];
      while (::read(wake_pipe_[0], drain, sizeof drain) > 0) {
      }
    }
    // Connections accepted below are not in `fds` yet; they are polled next time round.
    const std::size_t polled = connections_.size();
    for (std::size_t i = 0; i < polled; ++i) {
      Connection& c = *connections_[i];
      const short re = fds[i + 2].revents;
      if (c.dead) continue;
      if (re & (POLLIN | POLLHUP | POLLERR)) read_from(c, t);
      if (!c.dead && (re & POLLOUT)) write_to(c);
    }
    // Peers that left in this poll make room for those arriving in it.
    reap_closed();
    if (fds[0].revents & POLLIN) accept_all(t);

    send_replies();
    do_party_calls(t);
    for (nlohmann::json& e : service_.take_events()) broadcast(e);
    if (t >= next_telemetry_) {
      next_telemetry_ = t + opt_.telemetry_period_s;
      const bool anyone = std::any_of(connections_.begin(), connections_.end(),
                                      [](const auto& c) { return c->authenticated && !c->dead; });
      if (anyone) broadcast(service_.snapshot(), false);
    }
    check_timers(t);
    // Queued output goes out now rather than after the next poll.
    for (auto& c : connections_)
      if (!c->dead && c->queued() > 0) write_to(*c);
    for (auto& c : connections_)
      if (!c->dead && c->closing && (c->queued() == 0 || t - c->closing_since > kCloseFlushS))
        close(*c, "");
    reap_closed();
  }
}

void Server::reap_closed() {
  const auto gone = std::remove_if(connections_.begin(), connections_.end(),
                                   [](const auto& c) { return c->dead; });
  connections_.erase(gone, connections_.end());
  publish_counts();
}

std::size_t Server::open_count(bool authenticated) const {
  return static_cast<std::size_t>(std::count_if(
      connections_.begin(), connections_.end(),
      [authenticated](const auto& c) { return !c->dead && c->authenticated == authenticated; }));
}

void Server::publish_counts() {
  const std::size_t pending = open_count(false);
  const std::size_t links = open_count(true);
  std::lock_guard lock(stats_mutex_);
  stats_.connections = pending + links;
  stats_.pending = pending;
  stats_.has_commander = authority_->state() == AuthorityState::kHeld;
}

// The pending pool is full: the oldest pending connection goes (one already being closed for
// refused frames first), so that the newcomer gets its hello. Whoever holds sockets open
// without the key thus only ever displaces itself, and a console that answers its hello before
// max_pending newer connections arrive is never displaced.
void Server::drop_oldest_pending(const std::string& newcomer, double t) {
  Connection* victim = nullptr;
  for (auto& c : connections_) {
    if (c->dead || c->authenticated) continue;
    if (!victim || (c->closing && !victim->closing) ||
        (c->closing == victim->closing && c->opened_at < victim->opened_at))
      victim = c.get();
  }
  if (!victim) return;
  {
    std::lock_guard lock(stats_mutex_);
    ++stats_.pending_dropped;
  }
  close(*victim, "dropped unauthenticated after " + seconds(t - victim->opened_at) + ": " +
                     std::to_string(opt_.max_pending) +
                     " connections pending, the oldest makes room for " + newcomer);
}

// Accepts what is waiting, at most half the pending pool per loop iteration: the connections
// already open are read between two batches, so one accepted in this batch survives the next
// and a flood of connections never keeps the server from its links.
void Server::accept_all(double t) {
  const std::size_t max_pending = std::max<std::size_t>(1, opt_.max_pending);
  for (std::size_t batch = std::max<std::size_t>(1, max_pending / 2); batch > 0; --batch) {
    sockaddr_in peer{};
    socklen_t len = sizeof peer;
    const int fd = ::accept4(listen_fd_, reinterpret_cast<sockaddr*>(&peer), &len,
                             SOCK_CLOEXEC | SOCK_NONBLOCK);
    if (fd < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return;
      // Out of descriptors or a connection reset before accept: log and serve on.
      log("server: accept failed: " + errno_text());
      return;
    }
    char ip[INET_ADDRSTRLEN] = "?";
    ::inet_ntop(AF_INET, &peer.sin_addr, ip, sizeof ip);
    const std::string who = std::string(ip) + ":" + std::to_string(ntohs(peer.sin_port));
    {
      std::lock_guard lock(stats_mutex_);
      ++stats_.accepted;
    }
    if (open_count(true) >= opt_.max_connections) {
      log_unauthenticated("server: turned away " + who + ": " +
                          std::to_string(opt_.max_connections) + " authenticated links open");
      {
        std::lock_guard lock(stats_mutex_);
        ++stats_.turned_away;
      }
      ::close(fd);
      continue;
    }
    if (open_count(false) >= max_pending) drop_oldest_pending(who, t);
    set_nonblocking(fd);
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    const std::uint32_t id = new_id();
    if (id == 0) {
      ::close(fd);
      log("server: cannot draw a link id (RAND_bytes failed); closed " + who);
      return;
    }
    connections_.push_back(std::make_unique<Connection>(fd, id, who, opt_.key, t));
    // Counted at once, as turned_away is, so the figures agree whenever they are read.
    publish_counts();
    Connection& c = *connections_.back();
    log_unauthenticated("server: " + c.name() + " connected");
    send(c, FrameType::kHello,
         {{"kind", "hello"}, {"server", "fms serve"}, {"protocol", kVersion}, {"link", id}});
    write_to(c);  // the hello goes out now, not after the rest of the batch
  }
}

// Reads what has arrived, then notes when the frame left incomplete began: now if a frame was
// completed in this read (the rest is the start of the next one), else when first seen.
void Server::read_from(Connection& c, double t) {
  const std::uint64_t frames_before = c.frames_in;
  c.drained = false;
  read_stream(c, t);
  if (c.dead || c.closing) return;
  if (!c.reader.mid_frame())
    c.partial_since = -1;
  else if (c.partial_since < 0 || c.frames_in != frames_before)
    c.partial_since = t;
}

void Server::read_stream(Connection& c, double t) {
  std::uint8_t buf[kReadChunk];
  std::size_t budget = kReadBudget;
  while (budget > 0 && !c.dead && !c.closing) {
    const ssize_t n = ::recv(c.fd, buf, sizeof buf, 0);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) {
        c.drained = true;
        return;
      }
      if (errno == EINTR) continue;
      close(c, "read failed: " + errno_text());
      return;
    }
    if (n == 0) {
      close(c, c.reader.mid_frame() ? "disconnected mid-frame (" +
                                          std::to_string(c.reader.buffered()) + " bytes of it)"
                                    : "disconnected");
      return;
    }
    budget -= std::min(budget, static_cast<std::size_t>(n));
    c.reader.feed(std::span(buf, static_cast<std::size_t>(n)));
    Frame frame;
    for (;;) {
      const ParseResult r = c.reader.next(frame);
      if (r.status == ParseStatus::kNeedMore) break;
      if (r.status == ParseStatus::kMalformed) {
        refuse(c, 0, r.error);
        log_about(c, "server: " + c.name() + ": closing: unreadable stream");
        std::lock_guard lock(stats_mutex_);
        ++stats_.closed_malformed;
        c.closing = true;
        c.closing_since = t;
        return;
      }
      ++c.frames_in;
      if (r.status == ParseStatus::kBadTag) {
        refuse(c, 0, r.error);
        if (c.closing) return;
        continue;
      }
      handle_frame(c, frame, t);
      if (c.dead || c.closing) return;
    }
  }
}

void Server::handle_frame(Connection& c, const Frame& frame, double t) {
  const std::string bad = c.state.accept(frame);
  if (!bad.empty()) {
    refuse(c, frame.counter, bad);
    return;
  }
  c.last_frame_at = t;
  if (!c.authenticated) {
    if (open_count(true) >= opt_.max_connections) {
      const std::string why =
          "server full: " + std::to_string(opt_.max_connections) + " authenticated links open";
      log_unauthenticated("server: turned away " + c.name() + ": " + why);
      {
        std::lock_guard lock(stats_mutex_);
        ++stats_.turned_away;
      }
      send(c, FrameType::kReply, {{"re", frame.counter}, {"ok", false}, {"error", why}});
      c.closing = true;
      c.closing_since = t;
      return;
    }
    c.authenticated = true;
    log("server: " + c.name() + " authenticated");
    std::lock_guard lock(stats_mutex_);
    ++stats_.authenticated;
  }
  const Result<nlohmann::json> request = parse_payload(frame.payload);
  const auto reply = [&](nlohmann::json j) {
    j["re"] = frame.counter;
    send(c, FrameType::kReply, j);
  };
  if (!request) {
    refuse(c, frame.counter, request.error().text());
    return;
  }
  const auto op_it = request->find("op");
  if (op_it == request->end() || !op_it->is_string()) {
    refuse(c, frame.counter, "request has no \"op\" string");
    return;
  }
  const std::string op = op_it->get<std::string>();
  const auto authority = [&](bool commander) {
    return nlohmann::json{{"ok", true}, {"link", c.link_id}, {"commander", commander}};
  };
  if (op == "ping") {
    reply({{"ok", true}});
  } else if (op == "attach") {
    const bool wants = request->value("role", std::string("telemetry")) == "command";
    if (wants) on_authority({AuthorityEvent::Kind::kAttachAsCommander, c.link_id, t});
    nlohmann::json j = authority(commands(c));
    if (wants && !commands(c))
      j["note"] = who(authority_->commander()) + " commands; 'take' takes command authority";
    reply(j);
  } else if (op == "take") {
    on_authority({AuthorityEvent::Kind::kTake, c.link_id, t});
    reply(authority(true));
  } else if (op == "release") {
    on_authority({AuthorityEvent::Kind::kRelease, c.link_id, t});
    reply(authority(false));
  } else if (service_.needs_authority(op) && !commands(c)) {
    reply({{"ok", false},
           {"error", "'" + op + "' refused: this console has telemetry only" +
                         (authority_->state() == AuthorityState::kHeld
                              ? "; " + who(authority_->commander()) +
                                    " commands ('take' takes command authority)"
                              : std::string("; 'take' takes command authority"))}});
  } else {
    {
      std::lock_guard lock(stats_mutex_);
      ++stats_.commands;
    }
    // The reply goes out from this thread in send_replies(), whichever thread gave it.
    auto answered = std::make_shared<std::atomic<bool>>(false);
    const Respond respond = [box = answers_, link = c.link_id, re = frame.counter,
                             answered](nlohmann::json j) {
      if (answered->exchange(true)) return;
      std::lock_guard lock(box->mutex);
      if (box->wake_fd < 0) return;
      box->list.push_back({link, re, std::move(j)});
      const char b = 1;
      [[maybe_unused]] const ssize_t n = ::write(box->wake_fd, &b, 1);
    };
    try {
      service_.handle(*request, respond);
    } catch (const std::exception& e) {
      log("server: " + c.name() + ": '" + op + "' failed inside the service: " + e.what());
      respond({{"ok", false}, {"error", std::string("internal error: ") + e.what()}});
    }
    send_replies();
  }
}

void Server::send_replies() {
  std::vector<Answer> answers;
  {
    std::lock_guard lock(answers_->mutex);
    answers.swap(answers_->list);
  }
  for (Answer& a : answers) {
    // The console may have gone meanwhile: then the answer has nobody to go to.
    for (auto& c : connections_) {
      if (c->link_id != a.link_id || c->dead) continue;
      a.reply["re"] = a.re;
      send(*c, FrameType::kReply, a.reply);
      break;
    }
  }
}

void Server::refuse(Connection& c, std::uint64_t re, const std::string& why) {
  log_about(c, "server: " + c.name() + ": refused frame: " + why);
  {
    std::lock_guard lock(stats_mutex_);
    ++stats_.refused;
  }
  send(c, FrameType::kReply, {{"re", re}, {"ok", false}, {"refused", why}, {"error", why}});
  if (++c.refusals >= opt_.max_refusals && !c.closing) {
    log_about(c, "server: " + c.name() + ": closing after " + std::to_string(c.refusals) +
                     " refused frames");
    c.closing = true;
    c.closing_since = now();
  }
}

void Server::send(Connection& c, FrameType type, const nlohmann::json& payload) {
  send_text(c, type, dump_payload(payload), false);
}

void Server::send_text(Connection& c, FrameType type, const std::string& payload, bool droppable) {
  if (c.dead) return;
  if (droppable && c.queued() > opt_.max_queued_bytes) {
    std::lock_guard lock(stats_mutex_);
    ++stats_.telemetry_skipped;
    return;
  }
  if (!droppable && c.queued() > 2 * opt_.max_queued_bytes) {
    close(c, "not reading: " + std::to_string(c.queued()) + " bytes queued");
    return;
  }
  Frame f;
  f.type = type;
  f.link_id = c.link_id;
  f.counter = ++c.out_counter;
  f.payload = payload.size() <= kMaxPayloadBytes
                  ? payload
                  : dump_payload({{"ok", false}, {"error", "reply too large for one frame"}});
  const std::vector<std::uint8_t> bytes = encode(opt_.key, f);
  if (c.out_pos > 0 && c.out_pos >= c.out.size() / 2) {
    c.out.erase(0, c.out_pos);
    c.out_pos = 0;
  }
  c.out.append(reinterpret_cast<const char*>(bytes.data()), bytes.size());
}

void Server::broadcast(const nlohmann::json& telemetry, bool to_listeners) {
  nlohmann::json j = telemetry;
  j["seq"] = ++telemetry_seq_;
  const std::string text = dump_payload(j);
  std::uint64_t sent = 0;
  for (auto& c : connections_) {
    if (!c->authenticated || c->dead || c->closing) continue;
    send_text(*c, FrameType::kTelemetry, text, true);
    ++sent;
  }
  {
    std::lock_guard lock(stats_mutex_);
    stats_.telemetry_frames += sent;
  }
  if (!to_listeners) return;
  std::vector<Listener> listeners;
  {
    std::lock_guard lock(party_mutex_);
    listeners = listeners_;
  }
  for (const Listener& l : listeners) l(j);
}

void Server::write_to(Connection& c) {
  while (c.queued() > 0) {
    const ssize_t n =
        ::send(c.fd, c.out.data() + c.out_pos, c.queued(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return;
      if (errno == EINTR) continue;
      close(c, "write failed: " + errno_text());
      return;
    }
    c.out_pos += static_cast<std::size_t>(n);
  }
  c.out.clear();
  c.out_pos = 0;
}

// The reason is logged (and counted, by the callers) before the peer can see the close, so
// whoever sees a connection closed finds why.
void Server::close(Connection& c, const std::string& why) {
  if (c.dead) return;
  c.dead = true;
  if (!why.empty()) log_about(c, "server: " + c.name() + " closed: " + why);
  on_authority({AuthorityEvent::Kind::kClosed, c.link_id, now()},
               c.name() + ": " + (why.empty() ? "closed" : why));
  ::close(c.fd);
}

// The reasons are counted before close() logs them and closes (see close()). A frame is only
// judged incomplete once its connection's socket has been read dry, so a server that was busy
// does not blame a peer for bytes it had not read yet.
void Server::check_timers(double t) {
  roll_unauthenticated_log(t);
  const auto count = [this](std::uint64_t ServerStats::*field) {
    std::lock_guard lock(stats_mutex_);
    ++(stats_.*field);
  };
  for (auto& c : connections_) {
    if (c->dead || c->closing) continue;
    if (c->partial_since >= 0 && c->drained &&
        t - c->partial_since > opt_.partial_frame_timeout_s) {
      count(&ServerStats::closed_partial_frame);
      close(*c, "a frame begun " + seconds(t - c->partial_since) + " ago is not whole (" +
                    std::to_string(c->reader.buffered()) + " bytes of it; the limit is " +
                    seconds(opt_.partial_frame_timeout_s) + ")");
    } else if (!c->authenticated && t - c->opened_at > opt_.auth_timeout_s) {
      count(&ServerStats::closed_hello_timeout);
      close(*c, "did not authenticate within " + seconds(opt_.auth_timeout_s));
    } else if (c->authenticated && t - c->last_frame_at > opt_.idle_timeout_s) {
      count(&ServerStats::closed_idle);
      close(*c, "idle: no frame for more than " + seconds(opt_.idle_timeout_s));
    }
  }
  check_authority(t);
}

}  // namespace fms::link
