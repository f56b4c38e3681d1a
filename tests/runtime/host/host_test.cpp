// The vehicle host with a tracker double (no optimiser): vehicles join, commands from other
// threads, observers, the neighbours' predictions, pacing and the stop token.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>

#include <gtest/gtest.h>

#include "bytecode/bytecode.h"
#include "host/host.h"
#include "model/model.h"
#include "support/tracker_doubles.h"

namespace fms::host {
namespace {

constexpr int kHorizon = 4;

// The hover trim; its plan encodes (vehicle, tick) in the positions so that a test can tell
// which tick's plan a neighbour saw: x = 1000 id + 10 tick + k at step k. Records the
// neighbours' first positions it was given.
std::unique_ptr<tracker::Tracker> trim_tracker(std::size_t id,
                                               std::vector<std::vector<double>>* seen) {
  return std::make_unique<test::TrimTracker>(
      kHorizon, [id, seen](tracker::TrackerOutput& out, int tick,
                           std::span<const tracker::ReferencePoint> reference,
                           std::span<const tracker::NeighbourPrediction> neighbours) {
        EXPECT_EQ(reference.size(), static_cast<std::size_t>(kHorizon + 1));
        for (const auto& n : neighbours) {
          if (seen) (*seen)[id].push_back(n.positions.at(0).x());
        }
        for (int k = 0; k <= kHorizon; ++k) {
          out.predicted[k][model::kX] = 1000.0 * static_cast<double>(id) + 10.0 * tick + k;
        }
      });
}

HostConfig trim_config(std::vector<std::vector<double>>* seen = nullptr) {
  HostConfig c;
  c.make_tracker = [seen](std::size_t i, std::size_t) { return trim_tracker(i, seen); };
  return c;
}

// Hover trim at 10 m above (north, east): airborne, so that no floor failsafe applies.
model::State airborne(double north, double east) {
  model::State x = model::trim_hover({}, 0.0)->x;
  x[model::kX] = north;
  x[model::kY] = east;
  x[model::kZ] = -10.0;
  return x;
}

// A program that hovers where it is for `seconds` (the trim holds the vehicle still).
bytecode::Program hover_program(double seconds) {
  bytecode::Program p;
  p.source_name = "hover.vcl";
  bytecode::Instruction h;
  h.op = bytecode::Opcode::kHover;
  h.frame = bytecode::Frame::kRel;
  h.duration = seconds;
  h.line = 1;
  p.code.push_back(h);
  return p;
}

struct Counting : Observer {
  int before = 0, after = 0, ticks = 0, events = 0, started = 0;
  std::vector<std::string> order;
  void before_tick(VehicleHost&, double) override {
    ++before;
    order.push_back("before");
  }
  void on_event(const VehicleHost&, std::size_t, const vm::Event& e) override {
    ++events;
    started += e.kind == vm::EventKind::kModeStarted;
  }
  void on_tick(const TickSample& s) override {
    ++ticks;
    EXPECT_NE(s.truth, nullptr);
    EXPECT_NE(s.output, nullptr);
    order.push_back("tick" + std::to_string(s.vehicle));
  }
  void after_tick(const VehicleHost&) override {
    ++after;
    order.push_back("after");
  }
};

TEST(VehicleHost, RunsAMissionToTheEndAndCallsObserversInOrder) {
  VehicleHost host(trim_config());
  VehicleSpec s;
  s.name = "a";
  s.program = hover_program(1.0);
  s.initial = airborne(0, 0);
  host.add_vehicle(std::move(s)).value();
  Counting c;
  host.add_observer(&c);
  EXPECT_EQ(host.run({}), RunEnd::kDone);
  EXPECT_TRUE(host.sequencer(0)->completed());
  // 1 s of hover at 20 Hz, then the tick that finds it done.
  EXPECT_GE(c.ticks, 20);
  EXPECT_LE(c.ticks, 23);
  EXPECT_EQ(c.before, c.ticks + 1);
  EXPECT_EQ(c.after, c.ticks);
  EXPECT_EQ(c.started, 1);
  ASSERT_GE(c.order.size(), 3u);
  EXPECT_EQ(c.order[0], "before");
  EXPECT_EQ(c.order[1], "tick0");
  EXPECT_EQ(c.order[2], "after");
}

TEST(VehicleHost, EveryVehicleSeesTheOthersPlansFromThePreviousTick) {
  std::vector<std::vector<double>> seen(3);
  VehicleHost host(trim_config(&seen));
  for (int i = 0; i < 3; ++i) {
    VehicleSpec s;
    s.name = "v" + std::to_string(i);
    s.initial = airborne(10.0 * i, 0);
    s.program = hover_program(5.0);
    host.add_vehicle(std::move(s)).value();
  }
  for (int n = 0; n < 5; ++n) host.step();
  // At tick n >= 1 each vehicle is given the others' plans of tick n-1 shifted one step:
  // x = 1000 j + 10 (n-1) + 1, whether j comes before or after it in the list.
  for (std::size_t i = 0; i < 3; ++i) {
    ASSERT_EQ(seen[i].size(), 10u) << i;
    for (int n = 1; n < 5; ++n) {
      std::vector<double> expect;
      for (std::size_t j = 0; j < 3; ++j) {
        if (j != i) expect.push_back(1000.0 * static_cast<double>(j) + 10.0 * (n - 1) + 1);
      }
      EXPECT_DOUBLE_EQ(seen[i][2 * n], expect[0]) << "vehicle " << i << " tick " << n;
      EXPECT_DOUBLE_EQ(seen[i][2 * n + 1], expect[1]) << "vehicle " << i << " tick " << n;
    }
  }
}

TEST(VehicleHost, RejectsABadProgramAndATakenName) {
  VehicleHost host(trim_config());
  VehicleSpec bad;
  bad.name = "x";
  bad.program = hover_program(1.0);
  bad.program->code[0].duration = -1;  // the verifier's range
  const Result<std::size_t> unverified = host.add_vehicle(std::move(bad));
  ASSERT_FALSE(unverified);
  EXPECT_NE(unverified.error().text().find("bad bytecode"), std::string::npos)
      << unverified.error().text();
  EXPECT_EQ(host.vehicle_count(), 0u);
  VehicleSpec a;
  a.name = "x";
  host.add_vehicle(std::move(a)).value();
  VehicleSpec b;
  b.name = "x";
  const Result<std::size_t> taken = host.add_vehicle(std::move(b));
  ASSERT_FALSE(taken);
  EXPECT_EQ(taken.error().text(), "a vehicle named 'x' exists already");
  EXPECT_EQ(host.find("x"), std::optional<std::size_t>(0));
  EXPECT_FALSE(host.find("y"));
  EXPECT_THROW(host.status(3), std::out_of_range);
}

TEST(VehicleHost, CommandsFromAnotherThreadReachTheVehicle) {
  VehicleHost host(trim_config());
  VehicleSpec s;
  s.name = "a";  // no program: waits on the ground for commands
  host.add_vehicle(std::move(s)).value();
  std::stop_source stop;
  std::atomic<bool> queued{false};
  struct Watch : Observer {
    std::atomic<bool>* queued;
    std::stop_source* stop;
    void on_event(const VehicleHost&, std::size_t, const vm::Event& e) override {
      // A vehicle with nothing loaded starts the first commands it is given at once.
      if (e.kind == vm::EventKind::kModeStarted && e.command == "TakeoffTo") {
        *queued = true;
        stop->request_stop();
      }
    }
  } watch;
  watch.queued = &queued;
  watch.stop = &stop;
  host.add_observer(&watch);
  std::thread operator_thread([&] {
    // Airborne checks aside, a vehicle on the ground must take off first.
    const CommandResult bad = host.submit_vcl(0, "FlyTo (1, 1, -5) abs", vm::Placement::kAppend);
    EXPECT_FALSE(bad.ok);
    EXPECT_FALSE(bad.diagnostics.empty());
    const CommandResult ok =
        host.submit_vcl(0, "Hover (0, 0, 0) rel 0.5 sec; Land", vm::Placement::kAppend, "console");
    EXPECT_FALSE(ok.ok);  // still on the ground: TakeoffTo must come first
    const CommandResult good =
        host.submit_vcl(0, "TakeoffTo (0, 0, -3) rel", vm::Placement::kAppend);
    EXPECT_TRUE(good.ok) << good.error;
  });
  RunOptions ro;
  ro.stop_when_done = false;
  ro.max_time_s = 120;
  const RunEnd end = host.run(ro, stop.get_token());
  operator_thread.join();
  EXPECT_TRUE(queued.load());
  EXPECT_EQ(end, RunEnd::kStopped);
}

TEST(VehicleHost, StopsAtTheMaxTimeAndPacesRealTime) {
  VehicleHost host(trim_config());
  VehicleSpec s;
  s.name = "a";
  host.add_vehicle(std::move(s)).value();
  RunOptions ro;
  ro.stop_when_done = false;
  ro.max_time_s = 1.0;
  ro.speed = 20.0;  // 1 s of flight in at least 50 ms
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(host.run(ro), RunEnd::kMaxTime);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(wall, 0.045);  // sleeping never ends early; an upper bound would be load-dependent
  EXPECT_NEAR(host.time_s(), 1.0, 0.051);
}

TEST(VehicleHost, ReferenceVehiclesTakeNoCommands) {
  VehicleHost host(trim_config());
  VehicleSpec s;
  s.name = "ref";
  s.reference = [](double) { return tracker::ReferencePoint{0, 0, -10, 0}; };
  host.add_vehicle(std::move(s)).value();
  EXPECT_FALSE(host.submit_vcl(0, "Land", vm::Placement::kAppend).ok);
  EXPECT_EQ(host.sequencer(0), nullptr);
  host.step();
  EXPECT_TRUE(host.all_done());
}

TEST(VehicleHost, BytecodeCommandsPassTheGate) {
  VehicleHost host(trim_config());
  VehicleSpec s;
  s.name = "a";
  host.add_vehicle(std::move(s)).value();
  bytecode::Program p = hover_program(1.0);  // on the ground: must take off first
  const CommandResult r = host.submit(0, p, vm::Placement::kAppend);
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.diagnostics.empty());
}

// Bypasses the gate and the modes: full negative collective, whatever the reference.
class DiveTracker : public tracker::Tracker {
 public:
  double step_s() const override { return 0.05; }
  int horizon() const override { return 2; }
  void reset(const model::State&) override {}
  tracker::TrackerOutput step(const model::State&, std::span<const tracker::ReferencePoint>,
                              std::span<const tracker::NeighbourPrediction>) override {
    tracker::TrackerOutput out;
    out.input = model::trim_hover({}, 0.0)->u;
    out.input[model::kUthetaM] = model::Params{}.input_min[model::kUthetaM];
    out.predicted.assign(3, model::State::Zero());
    out.stats.status = tracker::SolveStatus::kSolved;
    return out;
  }
};

TEST(VehicleHost, AVehicleFlownIntoTheGroundCrashesAndStopsThere) {
  HostConfig hc;
  hc.make_tracker = [](std::size_t, std::size_t) { return std::make_unique<DiveTracker>(); };
  VehicleHost host(hc);
  VehicleSpec s;
  s.name = "diver";
  s.initial = airborne(5, 0);
  s.program = hover_program(30.0);
  host.add_vehicle(std::move(s)).value();
  struct Failsafes : Observer {
    std::vector<std::string> messages;
    void on_event(const VehicleHost&, std::size_t, const vm::Event& e) override {
      if (e.kind == vm::EventKind::kFailsafe) messages.push_back(e.message);
    }
  } failsafes;
  host.add_observer(&failsafes);
  for (int k = 0; k < 100; ++k) {
    host.step();
    ASSERT_LE(host.true_state(0)[model::kZ], 0.0) << "below the ground at tick " << k;
  }
  EXPECT_TRUE(host.crashed(0));
  EXPECT_TRUE(host.on_ground(0));
  EXPECT_FALSE(host.sequencer(0)->completed());
  bool said = false;
  for (const std::string& m : failsafes.messages)
    said = said || m.find("crashed into the ground") != std::string::npos;
  EXPECT_TRUE(said);
}

// The host tells the tracker, before each step, whether the vehicle stands on the ground
// (an estimator must not read the ground's reaction as wind).
TEST(VehicleHost, TellsTheTrackerWhenTheVehicleStandsOnTheGround) {
  struct GroundTracker : test::TrimTracker {
    std::vector<bool>* told;
    explicit GroundTracker(std::vector<bool>* t) : test::TrimTracker(0), told(t) {}
    void set_on_ground(bool on_ground) override { told->push_back(on_ground); }
  };
  std::vector<bool> grounded, flying;
  for (auto* told : {&grounded, &flying}) {
    HostConfig hc;
    hc.make_tracker = [told](std::size_t, std::size_t) {
      return std::make_unique<GroundTracker>(told);
    };
    VehicleHost host(hc);
    VehicleSpec s;
    s.name = "v";
    if (told == &flying) s.initial = airborne(0, 0);  // else: standing at the origin
    s.program = hover_program(10.0);
    host.add_vehicle(std::move(s)).value();
    for (int k = 0; k < 3; ++k) host.step();
  }
  EXPECT_EQ(grounded, std::vector<bool>(3, true));
  EXPECT_EQ(flying, std::vector<bool>(3, false));
}

// The persistent tracker fallback has one owner, the host (HostConfig::fallback_land_steps):
// the sequencer has none of its own. A vehicle in the air whose every solve falls back trips
// it once, after fallback_land_steps steps, and lands; with fallback_land_steps = 0 it is off
// and nothing trips at all. (Before, the sequencer's own fallback failsafe, switched off by an
// infinite timer only while the host's was on, came back when the host's was off: after 1 s
// "tracker fallback persisted: tracker fell back for 1.000000 s (fallback)", holding.)
TEST(VehicleHost, ThePersistentTrackerFallbackIsTheHostsFailsafeAlone) {
  for (const int steps : {20, 0}) {
    SCOPED_TRACE(steps);
    HostConfig hc;
    hc.fallback_land_steps = steps;
    hc.make_tracker = [](std::size_t, std::size_t) {
      return std::make_unique<test::TrimTracker>(
          kHorizon, [](tracker::TrackerOutput& out, int, auto, auto) {
            out.stats.status = tracker::SolveStatus::kFallback;
          });
    };
    VehicleHost host(hc);
    VehicleSpec s;
    s.name = "v";
    s.initial = airborne(0, 0);
    s.program = hover_program(30.0);
    host.add_vehicle(std::move(s)).value();
    struct Failsafes : Observer {
      std::vector<vm::Event> seen;
      void on_event(const VehicleHost&, std::size_t, const vm::Event& e) override {
        if (e.kind == vm::EventKind::kFailsafe) seen.push_back(e);
      }
    } failsafes;
    host.add_observer(&failsafes);
    for (int k = 0; k < 100; ++k) host.step();  // 5 s
    if (steps == 0) {
      EXPECT_TRUE(failsafes.seen.empty()) << failsafes.seen.front().message;
      EXPECT_EQ(host.status(0).state, vm::RunState::kRunning);
      continue;
    }
    ASSERT_EQ(failsafes.seen.size(), 1u) << failsafes.seen.back().message;
    EXPECT_EQ(failsafes.seen[0].message.rfind("tracker_fallback: no solved plan for 20", 0), 0u)
        << failsafes.seen[0].message;
    EXPECT_NEAR(failsafes.seen[0].t, 19 * host.step_s(), 1e-9);
    EXPECT_STREQ(host.status(0).command, "Land");
  }
}

}  // namespace
}  // namespace fms::host
