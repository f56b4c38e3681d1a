// The link server and client on loopback, with a fake service behind the server: round trips,
// refusals (wrong key, replays, stale counters, truncated/oversize/garbage frames), idle and
// vanishing clients, admission (the pending pool, the lock-out by idle sockets, the hello,
// idle and partial-frame timeouts), command authority, fan-out to 50 clients, and the
// lost-link failsafe. Every wait is bounded; the server's timeouts are shortened so the suite
// runs in seconds.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fcntl.h>

#include <atomic>
#include <chrono>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "link/client.h"
#include "link/frame.h"
#include "link/payload.h"
#include "link/server.h"

namespace fl = fms::link;
using nlohmann::json;

namespace {

fl::Key test_key(std::uint8_t salt = 0) {
  fl::Key k{};
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = static_cast<std::uint8_t>(i * 7 + salt);
  return k;
}

// Waits up to `limit_s` for `pred`; returns whether it came true.
bool eventually(const std::function<bool()>& pred, double limit_s = 10) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(limit_s);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return pred();
}

// A service with one number in it: "get" reads it, "set" changes it (needs authority).
class FakeService : public fl::Service {
 public:
  void handle(const json& request, fl::Respond respond) override {
    if (request["op"] == "hold") {
      // Keeps the server's thread here until released, so that what peers do meanwhile reaches
      // it in one poll.
      held = true;
      const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (!released && std::chrono::steady_clock::now() < end)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      respond({{"ok", true}});
      return;
    }
    if (request["op"] == "later") {
      // Answers from another thread, after a while, as a service waiting on the vehicles does.
      std::thread([respond, v = request.value("value", 0)] {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        respond({{"ok", true}, {"later", v}});
      }).detach();
      return;
    }
    respond(answer(request));
  }
  json answer(const json& request) {
    std::lock_guard lock(mutex);
    const std::string op = request["op"];
    if (op == "get") return {{"ok", true}, {"value", value}};
    if (op == "set") {
      ++sets;
      value = request.value("value", 0);
      return {{"ok", true}, {"value", value}};
    }
    if (op == "throw") throw std::runtime_error("boom");
    return {{"ok", false}, {"error", "unknown command '" + op + "'"}};
  }
  bool needs_authority(const std::string& op) const override { return op != "get"; }
  json snapshot() override {
    std::lock_guard lock(mutex);
    return {{"kind", "status"}, {"value", value}};
  }
  std::vector<json> take_events() override {
    std::lock_guard lock(mutex);
    return std::exchange(events, {});
  }
  fl::FailsafeReport on_command_link_lost(const std::string& why, double land_after_s) override {
    std::lock_guard lock(mutex);
    ++lost;
    lost_why = why;
    lost_land_after_s = land_after_s;
    return {};
  }
  fl::FailsafeReport on_failsafe_timeout() override {
    std::lock_guard lock(mutex);
    ++landed;
    return landing;
  }
  void on_failsafe_called_off(const std::string& who) override {
    std::lock_guard lock(mutex);
    called_off_by = who;
  }
  void set_wake(std::function<void()> w) override {
    std::lock_guard lock(mutex);
    wake = std::move(w);
  }
  void push_event(json e) {
    std::lock_guard lock(mutex);
    events.push_back(std::move(e));
    if (wake) wake();
  }
  int count(const int& field) {
    std::lock_guard lock(mutex);
    return field;
  }

  std::atomic<bool> held{false}, released{false};
  std::mutex mutex;
  int value = 0, sets = 0, lost = 0, landed = 0;
  std::string lost_why, called_off_by;
  double lost_land_after_s = -1;
  fl::FailsafeReport landing;  // what on_failsafe_timeout answers
  std::vector<json> events;
  std::function<void()> wake;
};

struct Logged {
  std::mutex mutex;
  std::vector<std::string> lines;
  std::function<void(const std::string&)> sink() {
    return [this](const std::string& l) {
      std::lock_guard lock(mutex);
      lines.push_back(l);
    };
  }
  bool has(const std::string& needle, const std::string& and_needle = "") {
    std::lock_guard lock(mutex);
    for (const auto& l : lines)
      if (l.find(needle) != std::string::npos && l.find(and_needle) != std::string::npos)
        return true;
    return false;
  }
  std::size_t count() {
    std::lock_guard lock(mutex);
    return lines.size();
  }
};

fl::ServerOptions fast_options(Logged& log) {
  fl::ServerOptions o;
  o.key = test_key();
  o.telemetry_period_s = 0.02;
  o.auth_timeout_s = 0.5;
  o.command_silence_s = 0.5;
  o.failsafe_land_after_s = 0.5;
  o.log = log.sink();
  return o;
}

fl::ClientOptions client_options(std::uint16_t port, bool command = true) {
  fl::ClientOptions o;
  o.port = port;
  o.key = test_key();
  o.command = command;
  o.ping_period_s = 0.1;
  return o;
}

// A socket speaking the frame format by hand, for what a well-behaved client never sends.
class RawPeer {
 public:
  explicit RawPeer(std::uint16_t port, fl::Key key = test_key()) : reader_(test_key()), key_(key) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) ADD_FAILURE() << "connect";
  }
  ~RawPeer() { ::close(fd_); }
  void send_bytes(const std::vector<std::uint8_t>& b) {
    ASSERT_EQ(::send(fd_, b.data(), b.size(), MSG_NOSIGNAL), static_cast<ssize_t>(b.size()));
  }
  std::vector<std::uint8_t> command_bytes(std::uint64_t counter, const json& j) {
    fl::Frame f;
    f.type = fl::FrameType::kCommand;
    f.link_id = link_id;
    f.counter = counter;
    f.payload = fl::dump_payload(j);
    return fl::encode(key_, f);
  }
  // The next frame the server sends, verified with the server's key; nullopt on close/timeout.
  std::optional<fl::Frame> next(double timeout_s = 5) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    for (;;) {
      fl::Frame f;
      const fl::ParseResult r = reader_.next(f);
      if (r.status == fl::ParseStatus::kFrame) return f;
      if (r.status != fl::ParseStatus::kNeedMore) return std::nullopt;
      const auto left = std::chrono::duration<double>(end - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count() * 1000) + 1) <= 0) return std::nullopt;
      std::uint8_t buf[65536];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) return std::nullopt;
      reader_.feed(std::span(buf, static_cast<std::size_t>(n)));
    }
  }
  // The next reply, skipping telemetry.
  std::optional<json> reply(double timeout_s = 5) {
    for (;;) {
      auto f = next(timeout_s);
      if (!f) return std::nullopt;
      if (f->type != fl::FrameType::kReply) continue;
      fms::Result<json> j = fl::parse_payload(f->payload);
      if (!j) return std::nullopt;
      return std::move(*j);
    }
  }
  bool hello() {
    auto f = next();
    if (!f || f->type != fl::FrameType::kHello) return false;
    link_id = f->link_id;
    return true;
  }
  // Whether the server closed the connection within the time (pending frames are drained).
  bool closed_by_server(double timeout_s = 5) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (std::chrono::steady_clock::now() < end) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      std::uint8_t buf[65536];
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n <= 0) return true;
    }
    return false;
  }
  std::uint32_t link_id = 0;

 private:
  int fd_ = -1;
  fl::FrameReader reader_;
  fl::Key key_;
};

class LinkServer : public ::testing::Test {
 protected:
  void SetUp() override { server = std::make_unique<fl::Server>(service, fast_options(log)); }
  std::uint16_t port() const { return server->port(); }
  // The server still answers a fresh, well-behaved client.
  void expect_alive() {
    fl::Client c(client_options(port(), false));
    EXPECT_EQ(c.call({{"op", "get"}})["ok"], true);
  }
  FakeService service;
  Logged log;
  std::unique_ptr<fl::Server> server;
};

}  // namespace

TEST_F(LinkServer, AuthenticatedRoundTrip) {
  fl::Client c(client_options(port()));
  EXPECT_TRUE(c.commander());
  EXPECT_NE(c.link_id(), 0u);
  json r = c.call({{"op", "set"}, {"value", 42}});
  EXPECT_EQ(r["ok"], true);
  EXPECT_EQ(r["value"], 42);
  r = c.call({{"op", "get"}});
  EXPECT_EQ(r["value"], 42);
  r = c.call({{"op", "nonsense"}});
  EXPECT_EQ(r["ok"], false);
  EXPECT_EQ(r["error"], "unknown command 'nonsense'");
  r = c.call({{"op", "throw"}});
  EXPECT_EQ(r["ok"], false);
  EXPECT_EQ(r["error"], "internal error: boom");
  r = c.call({{"op", "later"}, {"value", 3}});
  EXPECT_EQ(r["later"], 3);
  EXPECT_EQ(c.call({{"op", "get"}})["value"], 42);
  EXPECT_TRUE(log.has("authenticated"));
  c.close(true);
  EXPECT_TRUE(eventually([&] { return log.has("released command authority"); }));
  EXPECT_EQ(service.count(service.lost), 0);
}

TEST_F(LinkServer, WrongKeyIsRefusedAndChangesNothing) {
  fl::ClientOptions o = client_options(port());
  o.key = test_key(1);
  try {
    fl::Client c(o);
    ADD_FAILURE() << "a client with the wrong key connected";
  } catch (const fl::LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("does not verify with this key"), std::string::npos)
        << e.what();
  }
  // A peer that signs its commands with another key is refused frame by frame.
  RawPeer peer(port(), test_key(1));
  ASSERT_TRUE(peer.hello());
  peer.send_bytes(peer.command_bytes(1, {{"op", "set"}, {"value", 9}}));
  auto r = peer.reply();
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)["ok"], false);
  EXPECT_EQ((*r)["refused"], "tag does not verify (wrong key or altered frame)");
  EXPECT_EQ(service.count(service.sets), 0);
  EXPECT_TRUE(log.has("refused frame: tag does not verify"));
  // Unauthenticated, it gets no telemetry, and after 8 refusals it is closed.
  for (std::uint64_t i = 2; i <= 8; ++i)
    peer.send_bytes(peer.command_bytes(i, {{"op", "set"}, {"value", 9}}));
  EXPECT_TRUE(peer.closed_by_server());
  EXPECT_EQ(service.count(service.sets), 0);
  expect_alive();
}

TEST_F(LinkServer, ReplayedAndStaleCountersAreRefused) {
  RawPeer peer(port());
  ASSERT_TRUE(peer.hello());
  const auto attach = peer.command_bytes(1, {{"op", "attach"}, {"role", "command"}});
  peer.send_bytes(attach);
  ASSERT_EQ((*peer.reply())["commander"], true);
  const auto set5 = peer.command_bytes(5, {{"op", "set"}, {"value", 5}});
  peer.send_bytes(set5);
  ASSERT_EQ((*peer.reply())["value"], 5);
  peer.send_bytes(set5);  // the same bytes again
  auto r = peer.reply();
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)["refused"], "stale or replayed counter 5 (last accepted 5)");
  peer.send_bytes(peer.command_bytes(3, {{"op", "set"}, {"value", 3}}));  // older than 5
  r = peer.reply();
  EXPECT_EQ((*r)["refused"], "stale or replayed counter 3 (last accepted 5)");
  EXPECT_EQ(service.count(service.sets), 1);
  EXPECT_EQ(service.count(service.value), 5);
  // A frame recorded on this link is refused on another one.
  RawPeer other(port());
  ASSERT_TRUE(other.hello());
  other.send_bytes(set5);
  r = other.reply();
  ASSERT_TRUE(r);
  EXPECT_NE((*r)["refused"].get<std::string>().find("frame for link"), std::string::npos);
  EXPECT_EQ(service.count(service.sets), 1);
  // The refused frames did not move the counter: 6 is still accepted.
  peer.send_bytes(peer.command_bytes(6, {{"op", "set"}, {"value", 6}}));
  EXPECT_EQ((*peer.reply())["value"], 6);
}

TEST_F(LinkServer, MalformedPayloadsAndReflectedFramesAreRefused) {
  RawPeer peer(port());
  ASSERT_TRUE(peer.hello());
  fl::Frame f;
  f.type = fl::FrameType::kCommand;
  f.link_id = peer.link_id;
  f.counter = 1;
  f.payload = "not json";
  peer.send_bytes(fl::encode(test_key(), f));
  EXPECT_EQ((*peer.reply())["refused"], "payload is not JSON");
  f.counter = 2;
  f.payload = R"({"value":1})";
  peer.send_bytes(fl::encode(test_key(), f));
  EXPECT_EQ((*peer.reply())["refused"], "request has no \"op\" string");
  f.counter = 3;
  f.type = fl::FrameType::kReply;
  f.payload = R"({"op":"set"})";
  peer.send_bytes(fl::encode(test_key(), f));
  EXPECT_EQ((*peer.reply())["refused"], "a reply frame cannot come from the console");
  EXPECT_EQ(service.count(service.sets), 0);
}

TEST_F(LinkServer, GarbageOversizeAndTruncatedFramesCostOnlyTheirConnection) {
  {
    RawPeer garbage(port());
    ASSERT_TRUE(garbage.hello());
    garbage.send_bytes({'G', 'E', 'T', ' ', '/', ' ', 'H', 'T', 'T', 'P'});
    auto r = garbage.reply();
    ASSERT_TRUE(r);
    EXPECT_NE((*r)["refused"].get<std::string>().find("outside 48..1048572"), std::string::npos);
    EXPECT_TRUE(garbage.closed_by_server());
  }
  {
    RawPeer oversize(port());
    ASSERT_TRUE(oversize.hello());
    oversize.send_bytes({0xfd, 0xff, 0x0f, 0x00});  // one byte over the limit
    EXPECT_TRUE(oversize.closed_by_server());
  }
  {
    RawPeer truncated(port());
    ASSERT_TRUE(truncated.hello());
    auto bytes = truncated.command_bytes(1, {{"op", "set"}, {"value", 1}});
    bytes.resize(bytes.size() / 2);
    truncated.send_bytes(bytes);
  }  // disconnects mid-frame
  EXPECT_TRUE(eventually([&] { return log.has("disconnected mid-frame"); }));
  {
    // Random bytes of every kind, in many connections.
    std::mt19937 rng(3);
    for (int i = 0; i < 20; ++i) {
      RawPeer p(port());
      std::vector<std::uint8_t> junk(1 + rng() % 2000);
      for (auto& b : junk) b = static_cast<std::uint8_t>(rng());
      p.send_bytes(junk);
    }
  }
  EXPECT_EQ(service.count(service.sets), 0);
  expect_alive();
  EXPECT_GE(server->stats().closed_malformed, 2u);
}

TEST_F(LinkServer, AnIdleClientIsClosedAtTheHelloDeadlineAndBlocksNobody) {
  const auto start = std::chrono::steady_clock::now();
  RawPeer idle(port());
  ASSERT_TRUE(idle.hello());
  expect_alive();  // served while the idle one sits there
  EXPECT_TRUE(idle.closed_by_server(5));
  // Not before the deadline (auth_timeout_s, 0.5 s in these tests).
  EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 0.5);
  EXPECT_TRUE(log.has("did not authenticate within 0.5 s"));
  const fl::ServerStats st = server->stats();
  EXPECT_EQ(st.closed_hello_timeout, 1u);
  EXPECT_EQ(st.closed_idle, 0u);  // that counts authenticated links only
  EXPECT_EQ(st.pending_dropped, 0u);
}

TEST_F(LinkServer, MoreAuthenticatedLinksThanServedAreTurnedAway) {
  fl::ServerOptions o = fast_options(log);
  o.max_connections = 2;
  o.auth_timeout_s = 60;
  server.reset();
  server = std::make_unique<fl::Server>(service, o);
  fl::Client first(client_options(port(), false));
  // Two connections arrive while there is room for one more link: both get their hello (they
  // are pending, not links yet); the first to authenticate gets the room, the other is told.
  RawPeer a(port()), b(port());
  ASSERT_TRUE(a.hello());
  ASSERT_TRUE(b.hello());
  a.send_bytes(a.command_bytes(1, {{"op", "attach"}, {"role", "telemetry"}}));
  ASSERT_EQ((*a.reply())["ok"], true);
  b.send_bytes(b.command_bytes(1, {{"op", "attach"}, {"role", "telemetry"}}));
  auto r = b.reply();
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)["ok"], false);
  EXPECT_EQ((*r)["error"], "server full: 2 authenticated links open");
  EXPECT_TRUE(b.closed_by_server());
  // With the links full, a new connection is closed at once, before any hello.
  try {
    fl::Client third(client_options(port(), false));
    ADD_FAILURE() << "a third link was served";
  } catch (const fl::LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("closed the connection before its hello"),
              std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(log.has("2 authenticated links open"));
  EXPECT_EQ(server->stats().turned_away, 2u);
  EXPECT_EQ(server->stats().authenticated, 2u);
  first.close(false);
  EXPECT_TRUE(eventually([&] { return server->stats().connections == 1; }));
  expect_alive();  // the slot is free again
}

TEST_F(LinkServer, PendingConnectionsHaveAPoolOfTheirOwnAndTheOldestMakesRoom) {
  fl::ServerOptions o = fast_options(log);
  o.max_pending = 8;
  o.max_connections = 4;
  o.auth_timeout_s = 60;
  server.reset();
  server = std::make_unique<fl::Server>(service, o);
  fl::Client link(client_options(port(), false));
  std::vector<std::unique_ptr<RawPeer>> idle;
  for (int i = 0; i < 20; ++i) {
    idle.push_back(std::make_unique<RawPeer>(port()));
    ASSERT_TRUE(idle.back()->hello()) << "connection " << i << " got no hello";
  }
  // Each got its hello, and the 12 oldest were dropped, oldest first, to make room.
  for (int i = 0; i < 12; ++i) EXPECT_TRUE(idle[i]->closed_by_server()) << "connection " << i;
  fl::ServerStats st = server->stats();
  EXPECT_EQ(st.pending_dropped, 12u);
  EXPECT_EQ(st.pending, 8u);
  EXPECT_EQ(st.connections, 9u);
  EXPECT_EQ(st.turned_away, 0u);
  EXPECT_TRUE(log.has("8 connections pending, the oldest makes room for 127.0.0.1:"));
  // The link was not touched, and a keyed console still gets in (displacing one more).
  EXPECT_EQ(link.call({{"op", "get"}})["ok"], true);
  expect_alive();
  st = server->stats();
  EXPECT_EQ(st.pending_dropped, 13u);
  EXPECT_TRUE(link.connected());
}

TEST_F(LinkServer, IdleUnauthenticatedSocketsDoNotLockAKeyedConsoleOut) {
  // The lock-out of issue 26: 130 sockets that connect and say nothing, more than the 128
  // links served, and stay for the whole test (the hello deadline is put out of reach). The
  // pools are the defaults.
  fl::ServerOptions o = fast_options(log);
  o.auth_timeout_s = 60;
  server.reset();
  server = std::make_unique<fl::Server>(service, o);
  std::vector<std::unique_ptr<RawPeer>> idle;
  for (int i = 0; i < 130; ++i) idle.push_back(std::make_unique<RawPeer>(port()));
  ASSERT_TRUE(eventually([&] { return server->stats().accepted >= 130; }))
      << "accepted " << server->stats().accepted;
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<fl::Client> console;
  try {
    console = std::make_unique<fl::Client>(client_options(port()));
  } catch (const fl::LinkError& e) {
    FAIL() << "the keyed console was locked out: " << e.what();
  }
  const double took_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(took_s, 1.0) << "hello and attach took " << took_s << " s";
  EXPECT_TRUE(console->commander());
  EXPECT_EQ(console->call({{"op", "get"}})["ok"], true);
  const fl::ServerStats st = server->stats();
  EXPECT_EQ(st.pending_dropped, 131u - 32u);  // the console displaced one as well
  EXPECT_EQ(st.pending, 31u);                 // 32 until the console authenticated
  EXPECT_EQ(st.turned_away, 0u);
  console->close(true);
}

// A socket connected without blocking, or -1; the connection completes in the kernel's queue
// of the listening socket, whether or not the server has accepted it yet.
int connect_nonblocking(std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 && errno != EINPROGRESS) {
    ::close(fd);
    return -1;
  }
  return fd;
}

TEST_F(LinkServer, AKeyedConsoleGetsInWhileSocketsKeepArriving) {
  // An attacker keeps opening sockets as fast as it can, never sending a byte, holding the
  // newest 512 (which keeps the pending pool full and the queue of the listening socket long);
  // the console connects in the middle of it.
  fl::ServerOptions o = fast_options(log);
  o.auth_timeout_s = 60;
  server.reset();
  server = std::make_unique<fl::Server>(service, o);
  std::atomic<bool> stop{false};
  std::atomic<int> opened{0};
  const auto flood_start = std::chrono::steady_clock::now();
  std::thread attacker([&] {
    std::deque<int> held;
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!stop && opened < 50000 && std::chrono::steady_clock::now() < end) {
      const int fd = connect_nonblocking(port());
      if (fd < 0) {  // out of descriptors, say: make room
        if (!held.empty()) {
          ::close(held.front());
          held.pop_front();
        }
        continue;
      }
      ++opened;
      held.push_back(fd);
      if (held.size() > 512) {
        ::close(held.front());
        held.pop_front();
      }
    }
    for (const int fd : held) ::close(fd);
  });
  // The flood is on: the server has been taking connections for a while.
  const bool flooding = eventually([&] { return server->stats().accepted >= 1000; });
  double took_s = -1;
  std::string locked_out;
  std::uint32_t console_link = 0;
  if (flooding) {
    const auto start = std::chrono::steady_clock::now();
    try {
      fl::Client console(client_options(port()));
      took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      console_link = console.link_id();
      EXPECT_TRUE(console.commander());
    } catch (const std::exception& e) {
      // LinkError, or whatever else the client throws (out of descriptors in the flood, say):
      // a failure reported here, never an exception that skips the join below (which made
      // std::thread's destructor terminate the whole test binary once, under load).
      locked_out = e.what();
    }
  }
  stop = true;
  attacker.join();
  ASSERT_TRUE(flooding) << "accepted " << server->stats().accepted;
  EXPECT_EQ(locked_out, "");
  EXPECT_GE(took_s, 0);
  EXPECT_LT(took_s, 1.0);
  EXPECT_EQ(server->stats().turned_away, 0u);
  // Nor is the log flooded: lines about connections without the key are capped at 50 a
  // second and the rest summed up; the console's own lines are all there.
  EXPECT_TRUE(eventually([&] { return log.has("more lines about unauthenticated connections"); }));
  const double flood_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - flood_start).count();
  EXPECT_LT(static_cast<double>(log.count()), (flood_s + 2) * 51 + 10)
      << "in " << flood_s << " s, with " << server->stats().accepted << " accepted";
  EXPECT_TRUE(log.has("link " + std::to_string(console_link) + " (", "authenticated"));
  std::printf("console in after %.3f s; %d sockets opened, %llu pending dropped\n", took_s,
              opened.load(), static_cast<unsigned long long>(server->stats().pending_dropped));
}

TEST_F(LinkServer, AnAuthenticatedLinkThatHalfSendsAFrameIsClosed) {
  fl::ServerOptions o = fast_options(log);
  o.partial_frame_timeout_s = 0.3;
  o.idle_timeout_s = 60;     // so that only the half frame can close it
  o.command_silence_s = 60;  // nor lose it as commander before
  server.reset();
  server = std::make_unique<fl::Server>(service, o);
  RawPeer peer(port());
  ASSERT_TRUE(peer.hello());
  peer.send_bytes(peer.command_bytes(1, {{"op", "attach"}, {"role", "command"}}));
  ASSERT_EQ((*peer.reply())["commander"], true);
  auto half = peer.command_bytes(2, {{"op", "set"}, {"value", 1}});
  half.resize(half.size() / 2);
  const auto start = std::chrono::steady_clock::now();
  peer.send_bytes(half);
  EXPECT_TRUE(peer.closed_by_server(5));
  EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 0.3);
  EXPECT_TRUE(log.has("is not whole (" + std::to_string(half.size()) +
                      " bytes of it; the limit is 0.3 s)"));
  const fl::ServerStats st = server->stats();
  EXPECT_EQ(st.closed_partial_frame, 1u);
  EXPECT_EQ(st.closed_idle, 0u);
  // The open count is published at the end of the server's turn, after the close.
  EXPECT_TRUE(eventually([&] { return server->stats().connections == 0; }));
  // The commander's link is lost: the failsafe follows, as for any lost link.
  EXPECT_TRUE(eventually([&] { return service.count(service.lost) == 1; }));
  std::lock_guard lock(service.mutex);
  EXPECT_NE(service.lost_why.find("is not whole"), std::string::npos) << service.lost_why;
  EXPECT_EQ(service.sets, 0);
}

TEST_F(LinkServer, AFrameSentInPiecesWithinThePartialFrameTimeoutIsServed) {
  fl::ServerOptions o = fast_options(log);
  o.partial_frame_timeout_s = 5;
  server.reset();
  server = std::make_unique<fl::Server>(service, o);
  RawPeer peer(port());
  ASSERT_TRUE(peer.hello());
  peer.send_bytes(peer.command_bytes(1, {{"op", "attach"}, {"role", "telemetry"}}));
  ASSERT_EQ((*peer.reply())["ok"], true);
  // Frames back to back, cut across their boundaries, each piece on its own.
  std::vector<std::uint8_t> stream;
  for (std::uint64_t n = 2; n <= 4; ++n) {
    const auto f = peer.command_bytes(n, {{"op", "get"}});
    stream.insert(stream.end(), f.begin(), f.end());
  }
  const std::size_t piece = stream.size() / 5 + 1;
  for (std::size_t at = 0; at < stream.size(); at += piece) {
    peer.send_bytes(std::vector<std::uint8_t>(
        stream.begin() + static_cast<std::ptrdiff_t>(at),
        stream.begin() + static_cast<std::ptrdiff_t>(std::min(stream.size(), at + piece))));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (int i = 0; i < 3; ++i) {
    auto r = peer.reply();
    ASSERT_TRUE(r) << "reply " << i;
    EXPECT_EQ((*r)["ok"], true);
  }
  EXPECT_EQ(server->stats().closed_partial_frame, 0u);
}

TEST_F(LinkServer, ASilentAuthenticatedLinkIsClosedAPingingOneStays) {
  fl::ServerOptions o = fast_options(log);
  o.idle_timeout_s = 0.5;
  server.reset();
  server = std::make_unique<fl::Server>(service, o);
  fl::Client pinging(client_options(port(), false));  // pings every 0.1 s, asks nothing
  RawPeer silent(port());
  ASSERT_TRUE(silent.hello());
  silent.send_bytes(silent.command_bytes(1, {{"op", "attach"}, {"role", "telemetry"}}));
  ASSERT_EQ((*silent.reply())["ok"], true);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(silent.closed_by_server(5));
  EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 0.5);
  EXPECT_TRUE(log.has("idle: no frame for more than 0.5 s"));
  // The console has been there longer than the silent one, saying nothing but its pings.
  EXPECT_TRUE(pinging.connected());
  EXPECT_EQ(pinging.call({{"op", "get"}})["ok"], true);
  const fl::ServerStats st = server->stats();
  EXPECT_EQ(st.closed_idle, 1u);
  EXPECT_EQ(st.closed_hello_timeout, 0u);
  EXPECT_TRUE(eventually([&] { return server->stats().connections == 1; }));
}

TEST_F(LinkServer, AClientArrivingAsAnotherLeavesIsServedIfThatMakesRoom) {
  // The server is full when one peer leaves and another arrives; both reach it in the same poll.
  fl::ServerOptions o = fast_options(log);
  o.max_connections = 2;
  server.reset();
  server = std::make_unique<fl::Server>(service, o);
  RawPeer holder(port());
  ASSERT_TRUE(holder.hello());
  holder.send_bytes(holder.command_bytes(1, {{"op", "attach"}, {"role", "command"}}));
  ASSERT_EQ((*holder.reply())["commander"], true);
  auto leaving = std::make_unique<RawPeer>(port());
  ASSERT_TRUE(leaving->hello());
  leaving->send_bytes(leaving->command_bytes(1, {{"op", "attach"}, {"role", "telemetry"}}));
  ASSERT_EQ((*leaving->reply())["ok"], true);  // the two links served are taken
  holder.send_bytes(holder.command_bytes(2, {{"op", "hold"}}));
  ASSERT_TRUE(eventually([&] { return service.held.load(); }));
  leaving.reset();
  RawPeer newcomer(port());
  service.released = true;
  EXPECT_TRUE(newcomer.hello()) << "turned away " << server->stats().turned_away;
  EXPECT_EQ(server->stats().turned_away, 0u);
  EXPECT_TRUE(eventually([&] { return server->stats().connections == 2; }));
}

TEST_F(LinkServer, OneCommanderAtATimeOthersTakeExplicitly) {
  fl::Client a(client_options(port()));
  fl::Client b(client_options(port()));  // asks to command, but a does
  EXPECT_TRUE(a.commander());
  EXPECT_FALSE(b.commander());
  EXPECT_NE(b.attach_note().find("'take' takes command authority"), std::string::npos);
  json r = b.call({{"op", "set"}, {"value", 7}});
  EXPECT_EQ(r["ok"], false);
  EXPECT_NE(r["error"].get<std::string>().find("'set' refused: this console has telemetry only"),
            std::string::npos);
  EXPECT_EQ(b.call({{"op", "get"}})["ok"], true);  // reading is fine
  EXPECT_EQ(service.count(service.sets), 0);
  EXPECT_EQ(b.call({{"op", "take"}})["commander"], true);
  EXPECT_TRUE(eventually([&] { return b.commander() && !a.commander(); }));
  EXPECT_EQ(b.call({{"op", "set"}, {"value", 7}})["ok"], true);
  EXPECT_EQ(a.call({{"op", "set"}, {"value", 8}})["ok"], false);
  EXPECT_EQ(service.count(service.value), 7);
  EXPECT_EQ(service.count(service.lost), 0);  // a take is not a lost link
  b.close(true);
  a.close(true);
}

TEST_F(LinkServer, FiftyTelemetryClientsGetEverythingInOrder) {
  constexpr int kClients = 50;
  struct Seen {
    std::mutex mutex;
    std::vector<std::uint64_t> seq;
    int events = 0;
  };
  std::vector<Seen> seen(kClients);
  std::vector<std::unique_ptr<fl::Client>> clients;
  for (int i = 0; i < kClients; ++i) {
    fl::ClientOptions o = client_options(port(), false);
    o.on_telemetry = [&s = seen[static_cast<std::size_t>(i)]](const json& j) {
      std::lock_guard lock(s.mutex);
      s.seq.push_back(j["seq"].get<std::uint64_t>());
      if (j["kind"] == "event") ++s.events;
    };
    clients.push_back(std::make_unique<fl::Client>(o));
  }
  fl::Client commander(client_options(port()));
  ASSERT_TRUE(commander.commander());
  for (int i = 1; i <= 200; ++i) {
    service.push_event({{"kind", "event"}, {"n", i}});
    if (i % 20 == 0) {
      EXPECT_EQ(commander.call({{"op", "set"}, {"value", i}})["ok"], true);
    }
  }
  const auto all_events = [&] {
    for (auto& s : seen) {
      std::lock_guard lock(s.mutex);
      if (s.events < 200) return false;
    }
    return true;
  };
  EXPECT_TRUE(eventually(all_events, 20));
  for (auto& s : seen) {
    std::lock_guard lock(s.mutex);
    ASSERT_FALSE(s.seq.empty());
    for (std::size_t k = 1; k < s.seq.size(); ++k) ASSERT_EQ(s.seq[k], s.seq[k - 1] + 1);
    EXPECT_EQ(s.events, 200);
  }
  EXPECT_EQ(server->stats().telemetry_skipped, 0u);
  EXPECT_EQ(service.count(service.value), 200);
  commander.close(true);
}

TEST_F(LinkServer, LostCommandLinkHoversThenLands) {
  auto c = std::make_unique<fl::Client>(client_options(port()));
  ASSERT_TRUE(c->commander());
  fl::Client watcher(client_options(port(), false));
  (void)watcher;
  c.reset();  // gone without a release
  EXPECT_TRUE(eventually([&] { return service.count(service.lost) == 1; }));
  EXPECT_TRUE(eventually([&] { return service.count(service.landed) == 1; }));
  EXPECT_TRUE(log.has("command link lost"));
  EXPECT_TRUE(log.has("failsafe: no console took command: vehicles land"));
  EXPECT_EQ(server->stats().links_lost, 1u);
  EXPECT_EQ(server->stats().failsafe_lands, 1u);
}

TEST_F(LinkServer, ASilentCommanderIsLostAndATakeCallsTheLandingOff) {
  RawPeer silent(port());
  ASSERT_TRUE(silent.hello());
  silent.send_bytes(silent.command_bytes(1, {{"op", "attach"}, {"role", "command"}}));
  ASSERT_EQ((*silent.reply())["commander"], true);
  // Says nothing more: lost after command_silence_s (0.5 s).
  EXPECT_TRUE(eventually([&] { return service.count(service.lost) == 1; }));
  EXPECT_NE(service.lost_why.find("silent for more than 0.5 s"), std::string::npos);
  fl::Client rescuer(client_options(port()));  // attaches as commander: nobody holds it now
  EXPECT_TRUE(rescuer.commander());
  EXPECT_TRUE(log.has("the failsafe landing is called off"));
  std::this_thread::sleep_for(std::chrono::milliseconds(800));  // past the landing's time
  EXPECT_EQ(service.count(service.landed), 0);
  rescuer.close(true);
}

// Authority moving is announced to every other link: a take names the new commander and the
// old, a lost command link says nobody commands (it used to say nothing), and the failsafe
// that follows says what it does.
TEST_F(LinkServer, LosingOrTakingCommandIsAnnouncedToEveryLink) {
  struct Seen {
    std::mutex mutex;
    std::vector<json> authority, failsafe;
  };
  Seen a_seen, b_seen;
  const auto watch = [](Seen& seen) {
    fl::ClientOptions o = client_options(0, false);
    o.on_telemetry = [&seen](const json& j) {
      std::lock_guard lock(seen.mutex);
      if (j["kind"] == "authority") seen.authority.push_back(j);
      if (j["kind"] == "failsafe") seen.failsafe.push_back(j);
    };
    return o;
  };
  auto commander = std::make_unique<fl::Client>(client_options(port()));
  ASSERT_TRUE(commander->commander());
  fl::ClientOptions ao = watch(a_seen), bo = watch(b_seen);
  ao.port = bo.port = port();
  fl::Client a(ao), b(bo);
  const std::uint32_t lost_id = commander->link_id();
  commander.reset();  // gone without a release
  const auto has = [](Seen& seen, const std::function<bool(const json&)>& pred) {
    std::lock_guard lock(seen.mutex);
    return std::any_of(seen.authority.begin(), seen.authority.end(), pred) ||
           std::any_of(seen.failsafe.begin(), seen.failsafe.end(), pred);
  };
  const auto lost = [&](const json& j) {
    return j["kind"] == "authority" && j["commander"].is_null() && j["previous"] == lost_id &&
           j["why"] == "lost" && j["text"].get<std::string>().find("was lost") != std::string::npos;
  };
  EXPECT_TRUE(eventually([&] { return has(a_seen, lost) && has(b_seen, lost); }));
  const auto hover = [&](const json& j) {
    return j["kind"] == "failsafe" && j["failsafe"] == "lost_link" && j["action"] == "hover" &&
           j["ok"] == true && j["land_in_s"] == 0.5;
  };
  EXPECT_TRUE(eventually([&] { return has(a_seen, hover) && has(b_seen, hover); }));
  EXPECT_EQ(service.lost_land_after_s, 0.5);
  // b takes command before the landing: a is told who, and that the landing is off.
  ASSERT_EQ(b.call({{"op", "take"}})["commander"], true);
  const auto took = [&](const json& j) {
    return j["kind"] == "authority" && j["commander"] == b.link_id() && j["why"] == "took";
  };
  const auto called_off = [&](const json& j) {
    return j["kind"] == "failsafe" && j["action"] == "called off";
  };
  EXPECT_TRUE(eventually([&] { return has(a_seen, took) && has(a_seen, called_off); }));
  EXPECT_NE(service.called_off_by.find("took command"), std::string::npos);
  b.close(true);
  a.close(true);
}

// A failsafe landing the service could not carry out is reported as such, to the log and to
// every link; it used to be broadcast as "action land" whatever happened.
TEST_F(LinkServer, AFailedFailsafeLandingIsReported) {
  {
    std::lock_guard lock(service.mutex);
    service.landing = fms::fail("uav1: the Land was refused");
  }
  std::mutex mutex;
  std::vector<json> seen;
  fl::ClientOptions o = client_options(port(), false);
  o.on_telemetry = [&](const json& j) {
    std::lock_guard lock(mutex);
    if (j["kind"] == "failsafe") seen.push_back(j);
  };
  fl::Client watcher(o);
  auto c = std::make_unique<fl::Client>(client_options(port()));
  ASSERT_TRUE(c->commander());
  c.reset();
  const auto failed_landing = [&] {
    std::lock_guard lock(mutex);
    for (const json& j : seen)
      if (j["action"] == "land" && j["ok"] == false && j["error"] == "uav1: the Land was refused" &&
          j["text"].get<std::string>().find("the landing FAILED") != std::string::npos)
        return true;
    return false;
  };
  EXPECT_TRUE(eventually(failed_landing));
  EXPECT_TRUE(log.has("the landing failed: uav1: the Land was refused"));
  watcher.close(true);
}

// Other doors (docs/link.md, "Other doors"): a party shares the links' one command authority.
TEST_F(LinkServer, APartyAndALinkShareOneCommander) {
  const std::uint32_t station = server->open_party("station session 1");
  ASSERT_NE(station, 0u);
  EXPECT_EQ(server->commander(), "");
  EXPECT_EQ(server->take(station), "station session 1 took command authority");
  EXPECT_TRUE(server->commands(station));
  EXPECT_EQ(server->commander(), "station session 1");
  EXPECT_EQ(server->take(station), "station session 1 commands already");
  fl::Client console(client_options(port()));  // asks to command: the party does
  EXPECT_FALSE(console.commander());
  EXPECT_NE(console.attach_note().find("station session 1 commands"), std::string::npos);
  const json r = console.call({{"op", "set"}, {"value", 3}});
  EXPECT_EQ(r["ok"], false);
  EXPECT_NE(r["error"].get<std::string>().find("station session 1 commands ('take'"),
            std::string::npos)
      << r.dump();
  EXPECT_EQ(console.call({{"op", "take"}})["commander"], true);
  EXPECT_FALSE(server->commands(station));
  EXPECT_EQ(server->commander(), "link " + std::to_string(console.link_id()));
  EXPECT_EQ(server->release(station), "station session 1 does not command; link " +
                                          std::to_string(console.link_id()) + " commands");
  EXPECT_EQ(server->take(station), "station session 1 took command authority from link " +
                                       std::to_string(console.link_id()));
  EXPECT_TRUE(eventually([&] { return !console.commander(); }));
  EXPECT_EQ(server->release(station),
            "station session 1 released command authority; nobody commands");
  EXPECT_EQ(server->commander(), "");
  EXPECT_EQ(service.count(service.lost), 0);  // takes and releases are no lost link
  EXPECT_TRUE(log.has("station session 1 joined the command authority"));
  server->close_party(station);
  EXPECT_TRUE(log.has("station session 1 left"));
  EXPECT_EQ(server->take(station),
            "link " + std::to_string(station) + " is not a party of the command authority");
  console.close(true);
}

TEST_F(LinkServer, ASilentCommandingPartyIsLostAndTheFailsafeFollows) {
  const std::uint32_t quiet = server->open_party("mavlink 255/190");
  const std::uint32_t talker = server->open_party("station session 2");
  ASSERT_EQ(server->take(quiet), "mavlink 255/190 took command authority");
  // Says nothing more: lost after command_silence_s (0.5 s), as a silent link is.
  EXPECT_TRUE(eventually([&] { return service.count(service.lost) == 1; }));
  EXPECT_NE(service.lost_why.find("mavlink 255/190: silent for more than 0.5 s"), std::string::npos)
      << service.lost_why;
  EXPECT_FALSE(server->commands(quiet));
  EXPECT_EQ(server->take(talker),
            "station session 2 took command authority; the failsafe landing is called off, the "
            "vehicles hold");
  EXPECT_EQ(service.called_off_by, "station session 2 took command");
  // One that is heard from stays in command.
  for (int i = 0; i < 15; ++i) {
    server->heard_from(talker);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_TRUE(server->commands(talker));
  EXPECT_EQ(service.count(service.lost), 1);
  EXPECT_EQ(service.count(service.landed), 0);
  // Its door closing is a lost link too; a viewer closing is nothing.
  const std::uint32_t viewer = server->open_party("station session 3");
  server->close_party(viewer);
  EXPECT_EQ(service.count(service.lost), 1);
  server->close_party(talker);
  EXPECT_TRUE(eventually([&] { return service.count(service.lost) == 2; }));
  EXPECT_EQ(service.lost_why, "station session 2: closed");
  EXPECT_TRUE(eventually([&] { return service.count(service.landed) == 1; }));
  server->close_party(quiet);
}

TEST_F(LinkServer, ListenersHearEventsAndAuthorityButNotTheStatus) {
  std::mutex mutex;
  std::vector<json> heard;
  server->add_listener([&](const json& j) {
    std::lock_guard lock(mutex);
    heard.push_back(j);
  });
  const auto kinds = [&] {
    std::lock_guard lock(mutex);
    std::vector<std::string> k;
    for (const json& j : heard) k.push_back(j.value("kind", ""));
    return k;
  };
  fl::Client watcher(client_options(port(), false));  // status goes out to links meanwhile
  service.push_event({{"kind", "event"}, {"text", "uav1: mission complete"}});
  EXPECT_TRUE(eventually([&] { return kinds().size() == 1; }));
  const std::uint32_t p = server->open_party("station session 4");
  server->take(p);
  EXPECT_TRUE(eventually([&] { return kinds().size() == 2; }));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // five status periods
  EXPECT_EQ(kinds(), (std::vector<std::string>{"event", "authority"}));
  {
    std::lock_guard lock(mutex);
    EXPECT_EQ(heard[0]["text"], "uav1: mission complete");
    EXPECT_EQ(heard[1]["commander_name"], "station session 4");
    EXPECT_EQ(heard[1]["text"], "authority: station session 4 took command authority");
    EXPECT_LT(heard[0]["seq"].get<std::uint64_t>(), heard[1]["seq"].get<std::uint64_t>());
  }
  server->release(p);
  server->close_party(p);
  watcher.close(true);
}

TEST_F(LinkServer, PartyCallsAfterStopAnswerAtOnce) {
  const std::uint32_t p = server->open_party("station session 5");
  server->stop();
  EXPECT_EQ(server->take(p), "the server has stopped");
  EXPECT_EQ(server->open_party("late"), 0u);
  EXPECT_FALSE(server->commands(p));
  EXPECT_EQ(server->commander(), "");
}
