// The link server and client on loopback, with a fake service behind the server: round trips,
// refusals (wrong key, replays, stale counters, truncated/oversize/garbage frames), idle and
// vanishing clients, command authority, fan-out to 50 clients, and the lost-link failsafe.
// Every wait is bounded; the server's timeouts are shortened so the suite runs in seconds.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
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
  void on_command_link_lost(const std::string& why) override {
    std::lock_guard lock(mutex);
    ++lost;
    lost_why = why;
  }
  void on_failsafe_timeout() override {
    std::lock_guard lock(mutex);
    ++landed;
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
  std::string lost_why;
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
  bool has(const std::string& needle) {
    std::lock_guard lock(mutex);
    for (const auto& l : lines)
      if (l.find(needle) != std::string::npos) return true;
    return false;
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
      std::string error;
      return fl::parse_payload(f->payload, error);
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

TEST_F(LinkServer, AnIdleClientIsClosedAndBlocksNobody) {
  RawPeer idle(port());
  ASSERT_TRUE(idle.hello());
  expect_alive();  // served while the idle one sits there
  EXPECT_TRUE(idle.closed_by_server(5));
  EXPECT_TRUE(log.has("did not authenticate within 0.5 s"));
  EXPECT_GE(server->stats().closed_idle, 1u);
}

TEST_F(LinkServer, MoreConnectionsThanServedAreTurnedAway) {
  // Idle connections must stay open for this one, however slowly the machine connects them.
  fl::ServerOptions o = fast_options(log);
  o.auth_timeout_s = 60;
  server.reset();
  server = std::make_unique<fl::Server>(service, o);
  std::vector<std::unique_ptr<RawPeer>> peers;
  for (int i = 0; i < 140; ++i) peers.push_back(std::make_unique<RawPeer>(port()));
  EXPECT_TRUE(eventually([&] { return server->stats().turned_away >= 12; }))
      << "accepted " << server->stats().accepted << ", open " << server->stats().connections;
  peers.clear();
  EXPECT_TRUE(eventually([&] { return server->stats().connections == 0; }));
  expect_alive();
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
