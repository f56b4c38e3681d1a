// `fms serve`'s parts with the real vehicle host behind the link: fifty telemetry consoles
// while a mission flies, and the lost-link failsafe on a flying vehicle. Bounded in time.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "console/console.h"
#include "console/service.h"
#include "host/host.h"
#include "link/client.h"
#include "link/server.h"

namespace fl = fms::link;
using nlohmann::json;

namespace {

fl::Key key() {
  fl::Key k{};
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = static_cast<std::uint8_t>(3 * i + 1);
  return k;
}

bool eventually(const std::function<bool()>& pred, double limit_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(limit_s);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return pred();
}

struct Served {
  explicit Served(double land_after_s,
                  std::function<fms::host::CommandResult(std::size_t)> failsafe_land = {}) {
    fms::host::VehicleSpec spec;
    spec.name = "uav1";
    host.add_vehicle(std::move(spec)).value();
    fms::console::ServiceOptions so;
    so.speed = 10;
    so.failsafe_land = std::move(failsafe_land);
    service = std::make_unique<fms::console::HostService>(host, so);
    fl::ServerOptions o;
    o.key = key();
    o.command_silence_s = 5;  // the machine may be loaded; the console pings every second
    o.failsafe_land_after_s = land_after_s;
    server = std::make_unique<fl::Server>(*service, o);
  }
  ~Served() {
    server.reset();
    service.reset();
  }
  fl::ClientOptions client(bool command) const {
    fl::ClientOptions c;
    c.port = server->port();
    c.key = key();
    c.command = command;
    return c;
  }
  fms::host::VehicleHost host;
  std::unique_ptr<fms::console::HostService> service;
  std::unique_ptr<fl::Server> server;
};

json load(const std::string& vcl) {
  return {{"op", "load"}, {"vehicle", "uav1"}, {"file", "test.vcl"}, {"vcl", vcl}};
}

}  // namespace

// A console over the link waits for a game or a mission as long as it lasts: under load a
// 5x5 game at 20x took over a minute of wall time, and `peg wait` used to give up at 60 s.
TEST(ConsoleRemote, WaitsLastAsLongAsWhatTheyWaitFor) {
  EXPECT_GE(fms::console::reply_timeout_s("wait"), 3600.0);
  EXPECT_GE(fms::console::reply_timeout_s("peg_wait"), 3600.0);
  EXPECT_EQ(fms::console::reply_timeout_s("status"), 60.0);
  EXPECT_EQ(fms::console::reply_timeout_s("peg_status"), 60.0);
}

TEST(ConsoleServe, FiftyTelemetryConsolesWhileAMissionFlies) {
  Served w(30);
  struct Seen {
    std::mutex m;
    std::uint64_t last = 0, gaps = 0, statuses = 0;
    bool complete = false;
  };
  std::vector<std::unique_ptr<Seen>> seen;
  std::vector<std::unique_ptr<fl::Client>> watchers;
  for (int i = 0; i < 50; ++i) {
    seen.push_back(std::make_unique<Seen>());
    fl::ClientOptions o = w.client(false);
    o.on_telemetry = [s = seen.back().get()](const json& j) {
      std::lock_guard lock(s->m);
      const auto seq = j["seq"].get<std::uint64_t>();
      if (s->last && seq != s->last + 1) ++s->gaps;
      s->last = seq;
      if (j["kind"] == "status") ++s->statuses;
      if (j["kind"] == "event" && j["event"] == "mission complete") s->complete = true;
    };
    watchers.push_back(std::make_unique<fl::Client>(o));
  }
  fl::Client commander(w.client(true));
  ASSERT_TRUE(commander.commander());
  ASSERT_EQ(
      commander.call(load("TakeoffTo (0, 0, -3) rel\nHover (0, 0, 0) rel 1 sec\nLand\n"))["ok"],
      true);
  json r = commander.call({{"op", "run"}, {"vehicle", "uav1"}});
  ASSERT_EQ(r["ok"], true) << r.dump();
  EXPECT_EQ(r["state"], "running");
  r = commander.call({{"op", "wait"}, {"vehicle", "uav1"}, {"until", "done"}}, 300);
  ASSERT_EQ(r["ok"], true) << r.dump();
  EXPECT_EQ(r["state"], "idle") << r.dump();
  EXPECT_TRUE(eventually(
      [&] {
        for (auto& s : seen) {
          std::lock_guard lock(s->m);
          if (!s->complete) return false;
        }
        return true;
      },
      30));
  for (auto& s : seen) {
    std::lock_guard lock(s->m);
    EXPECT_EQ(s->gaps, 0u);
    EXPECT_GT(s->statuses, 5u);
  }
  EXPECT_EQ(w.server->stats().telemetry_skipped, 0u);
  commander.close(true);
}

TEST(ConsoleServe, LostCommandLinkHoversThenLandsTheVehicle) {
  Served w(1.0);
  auto commander = std::make_unique<fl::Client>(w.client(true));
  ASSERT_EQ(
      commander->call(load("TakeoffTo (0, 0, -3) rel\nHover (0, 0, 0) rel 120 sec\nLand\n"))["ok"],
      true);
  ASSERT_EQ(commander->call({{"op", "run"}, {"vehicle", "uav1"}})["ok"], true);
  json r = commander->call({{"op", "wait"}, {"vehicle", "uav1"}, {"seconds", 6}}, 120);
  ASSERT_EQ(r["ok"], true) << r.dump();
  ASSERT_GT(r["altitude_m"].get<double>(), 2.0) << r.dump();
  fl::Client watcher(w.client(false));
  commander.reset();  // the link is lost: no release
  EXPECT_TRUE(eventually(
      [&] {
        return watcher.call({{"op", "status"}, {"vehicle", "uav1"}})["state"] == "paused";
      },
      30));
  // Then, nobody taking command, it lands where it is.
  json last;
  EXPECT_TRUE(eventually(
      [&] {
        last = watcher.call({{"op", "status"}, {"vehicle", "uav1"}});
        return last["mode"] != "Land" && last["queued"] == 0 &&
               last["altitude_m"].get<double>() < 0.3;
      },
      120))
      << last.dump();
  EXPECT_EQ(w.server->stats().links_lost, 1u);
  EXPECT_EQ(w.server->stats().failsafe_lands, 1u);
}

namespace {

// A console that only watches: every telemetry message it got, kept.
struct Watcher {
  explicit Watcher(const Served& w) {
    fl::ClientOptions o = w.client(false);
    o.on_telemetry = [this](const json& j) {
      if (j["kind"] == "status") return;
      std::lock_guard lock(mutex);
      seen.push_back(j);
    };
    client = std::make_unique<fl::Client>(o);
  }
  bool has(const std::function<bool(const json&)>& pred) {
    std::lock_guard lock(mutex);
    return std::any_of(seen.begin(), seen.end(), pred);
  }
  std::string all() {
    std::lock_guard lock(mutex);
    std::string out;
    for (const json& j : seen) out += j.dump() + "\n";
    return out;
  }
  json status() { return client->call({{"op", "status"}, {"vehicle", "uav1"}}); }
  std::mutex mutex;
  std::vector<json> seen;
  std::unique_ptr<fl::Client> client;
};

// Takes off and hovers for long, then loses the commanding link (no release).
void fly_then_lose_the_link(Served& w) {
  auto commander = std::make_unique<fl::Client>(w.client(true));
  ASSERT_EQ(
      commander->call(load("TakeoffTo (0, 0, -3) rel\nHover (0, 0, 0) rel 300 sec\nLand\n"))["ok"],
      true);
  ASSERT_EQ(commander->call({{"op", "run"}, {"vehicle", "uav1"}})["ok"], true);
  json r = commander->call({{"op", "wait"}, {"vehicle", "uav1"}, {"seconds", 6}}, 120);
  ASSERT_EQ(r["ok"], true) << r.dump();
  ASSERT_GT(r["altitude_m"].get<double>(), 2.0) << r.dump();
}

}  // namespace

// The lost-link failsafe is a state status shows (its name, what the vehicle does, when it
// will land) and events say, and the mission it lands ends as the failsafe's landing, not as
// "mission complete". It used to show `failsafe: none` and end "mission complete".
TEST(ConsoleServe, TheLostLinkFailsafeIsAStateStatusShowsAndEndsAsItsLanding) {
  Served w(4.0);
  Watcher watcher(w);
  fly_then_lose_the_link(w);
  json s;
  ASSERT_TRUE(eventually(
      [&] {
        s = watcher.status();
        return s["failsafe"] == "lost_link" && s["state"] == "paused";  // paused at a tick
      },
      30))
      << s.dump();
  ASSERT_TRUE(s["failsafe_state"].is_object()) << s.dump();
  EXPECT_EQ(s["failsafe_state"]["doing"], "hovering");
  EXPECT_EQ(s["failsafe_state"]["owner"], "link");
  ASSERT_TRUE(s["failsafe_state"]["land_in_s"].is_number()) << s.dump();
  EXPECT_GT(s["failsafe_state"]["land_in_s"].get<double>(), 0.0);
  EXPECT_LE(s["failsafe_state"]["land_in_s"].get<double>(), 4.0);
  const std::string text = s["text"];
  EXPECT_NE(text.find("; failsafe: lost_link at "), std::string::npos) << text;
  EXPECT_NE(text.find(": hovering, landing in "), std::string::npos) << text;
  EXPECT_NE(text.find(" s unless a console takes command"), std::string::npos) << text;
  EXPECT_TRUE(watcher.has([](const json& j) {
    return j["kind"] == "event" && j["event"] == "failsafe" && j["failsafe"] == "lost_link";
  })) << watcher.all();
  // Then the landing: status says so while it flies it, and after it the mission ended as the
  // failsafe's landing.
  ASSERT_TRUE(eventually(
      [&] {
        s = watcher.status();
        return s["failsafe_state"].is_object() && s["failsafe_state"]["doing"] == "landing";
      },
      30))
      << s.dump();
  EXPECT_TRUE(s["failsafe_state"]["land_in_s"].is_null());
  ASSERT_TRUE(eventually(
      [&] {
        s = watcher.status();
        return s["state"] == "idle" && s["altitude_m"].get<double>() < 0.3;
      },
      120))
      << s.dump();
  EXPECT_EQ(s["failsafe"], "lost_link") << s.dump();
  EXPECT_EQ(s["failsafe_state"]["doing"].get<std::string>().rfind("landed at ", 0), 0u) << s.dump();
  EXPECT_EQ(s["verdict"]["outcome"], "failsafe") << s.dump();
  EXPECT_TRUE(eventually(
      [&] {
        return watcher.has([](const json& j) {
          return j["kind"] == "event" && j["event"] == "failsafe landed" &&
                 j["text"].get<std::string>().find("failsafe landed (lost_link)") !=
                     std::string::npos;
        });
      },
      10))
      << watcher.all();
  EXPECT_FALSE(watcher.has([](const json& j) {
    return j["kind"] == "event" && j["event"] == "mission complete";
  })) << watcher.all();
  // The commander's loss was announced to the other link.
  EXPECT_TRUE(watcher.has([](const json& j) {
    return j["kind"] == "authority" && j["commander"].is_null() && j["why"] == "lost";
  })) << watcher.all();
  // A console taking command and running a mission takes the vehicle out of the failsafe.
  fl::Client next(w.client(true));
  ASSERT_TRUE(next.commander());
  ASSERT_EQ(next.call(load("TakeoffTo (0, 0, -3) rel\nLand\n"))["ok"], true);
  ASSERT_EQ(next.call({{"op", "run"}, {"vehicle", "uav1"}})["ok"], true);
  s = next.call({{"op", "status"}, {"vehicle", "uav1"}});
  EXPECT_EQ(s["failsafe"], "none") << s.dump();
  EXPECT_TRUE(s["failsafe_state"].is_null());
  next.close(true);
}

// A failsafe landing that cannot be flown (the Land refused: a seam puts a failing one in) is
// reported: status, an event and the server's failsafe message say it failed, and the vehicle
// is said to hover. It used to be ignored, and "action land" sent all the same.
TEST(ConsoleServe, AFailsafeLandingThatCannotBeFlownIsReported) {
  Served w(1.0, [](std::size_t) {
    fms::host::CommandResult r;
    r.error = "injected: the gate refused the Land";
    return r;
  });
  Watcher watcher(w);
  fly_then_lose_the_link(w);
  json s;
  ASSERT_TRUE(eventually(
      [&] {
        s = watcher.status();
        return s["failsafe_state"].is_object() && !s["failsafe_state"]["failed"].is_null();
      },
      30))
      << s.dump();
  EXPECT_EQ(s["failsafe"], "lost_link");
  EXPECT_EQ(s["failsafe_state"]["failed"],
            "the landing failed: injected: the gate refused the Land");
  EXPECT_EQ(s["failsafe_state"]["doing"], "hovering");
  EXPECT_NE(s["text"].get<std::string>().find("(the landing failed: injected"), std::string::npos)
      << s.dump();
  EXPECT_GT(s["altitude_m"].get<double>(), 2.0);
  EXPECT_TRUE(eventually(
      [&] {
        return watcher.has([](const json& j) {
          return j["kind"] == "event" && j["event"] == "failsafe failed";
        }) && watcher.has([](const json& j) {
          return j["kind"] == "failsafe" && j["action"] == "land" && j["ok"] == false &&
                 j["error"].get<std::string>().find("uav1: injected") != std::string::npos;
        });
      },
      10))
      << watcher.all();
  // `wait done` does not wait for a vehicle its failsafe could not land: it fails at once, so
  // a script stops there (it used to wait its 3600 s, the vehicle hovering paused).
  auto promise = std::make_shared<std::promise<json>>();
  std::future<json> waited = promise->get_future();
  w.service->handle({{"op", "wait"}, {"vehicle", "uav1"}, {"until", "done"}},
                    [promise](json j) { promise->set_value(std::move(j)); });
  ASSERT_EQ(waited.wait_for(std::chrono::seconds(10)), std::future_status::ready);
  const json r = waited.get();
  EXPECT_EQ(r["ok"], false) << r.dump();
  EXPECT_EQ(r.value("error", ""),
            "uav1: not done: the lost_link failsafe could not act (the landing failed: injected: "
            "the gate refused the Land); hovering")
      << r.dump();
}
