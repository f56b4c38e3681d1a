// The trackers of a tick solved on several threads (HostConfig::threads): a seeded flight of
// vehicles whose collision terms push them apart is bit-identical on 1, 2 and 3 threads; the
// observers are called on the control thread in vehicle order; a tracker's exception reaches
// the caller of step().
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "host/host.h"
#include "support/compile_at.h"
#include "support/tracker_doubles.h"

namespace fms::host {
namespace {

// Everything a flight produced, to the bit: per tick and vehicle the true and observed state,
// the input, the plan and the solve's outcome; every event with its text.
struct Record : Observer {
  std::vector<double> numbers;
  std::vector<std::string> lines;
  std::vector<std::size_t> sample_at;  // where each sample begins in numbers
  double min_separation_m = 1e9;

  void on_event(const VehicleHost&, std::size_t vehicle, const vm::Event& e) override {
    char head[64];
    std::snprintf(head, sizeof head, "%zu %d %a ", vehicle, static_cast<int>(e.kind), e.t);
    lines.push_back(head + e.message);
  }
  void on_tick(const TickSample& s) override {
    sample_at.push_back(numbers.size());
    numbers.push_back(s.t_s);
    numbers.push_back(static_cast<double>(s.vehicle));
    auto add = [&](const auto& v) { numbers.insert(numbers.end(), v.data(), v.data() + v.size()); };
    add(*s.truth);
    add(*s.observed);
    add(*s.input);
    for (const model::State& x : s.output->predicted) add(x);
    numbers.push_back(static_cast<double>(s.output->stats.status));
    numbers.push_back(static_cast<double>(s.output->stats.iterations));
    numbers.push_back(s.output->stats.cost);
    add(s.output->disturbance_ned);
  }
  void after_tick(const VehicleHost& host) override {
    for (std::size_t i = 0; i < host.vehicle_count(); ++i) {
      for (std::size_t j = i + 1; j < host.vehicle_count(); ++j) {
        if (host.on_ground(i) || host.on_ground(j)) continue;
        min_separation_m = std::fmin(min_separation_m, (model::position_ned(host.true_state(i)) -
                                                        model::position_ned(host.true_state(j)))
                                                           .norm());
      }
    }
  }
};

struct Flight {
  Record record;
  std::vector<std::string> status;  // each vehicle's final state and mode
  RunEnd end = RunEnd::kStopped;
  unsigned threads = 0;
};

// Three vehicles on crossing paths through one point at one height, in gusts with sensor
// noise (both drawn from the world's seeded generator), with the default tracker: the
// estimator and the NMPC with its collision term, which keeps them apart where they cross.
Flight fly_crossing(unsigned threads) {
  HostConfig hc;
  hc.threads = threads;
  hc.world.seed = 7;
  hc.world.wind.gust_stddev_mps = 1.0;
  hc.world.noise.position_m = 0.02;
  hc.world.noise.velocity_mps = 0.02;
  VehicleHost host(hc);
  const struct {
    const char* name;
    Eigen::Vector2d start, goal;
  } legs[] = {{"a", {-12, 0}, {12, 0}}, {"b", {0, -12}, {0, 12}}, {"c", {-9, -9}, {9, 9}}};
  for (const auto& leg : legs) {
    VehicleSpec s;
    s.name = leg.name;
    s.start = leg.start;
    char source[200];
    std::snprintf(source, sizeof source,
                  "TakeoffTo (%g, %g, -6) abs\nFlyTo (%g, %g, -6) abs vel 3 mps stopover\nLand\n",
                  leg.start.x(), leg.start.y(), leg.goal.x(), leg.goal.y());
    s.program = testing::compile_at(std::string(leg.name) + ".vcl", source, leg.start);
    host.add_vehicle(std::move(s)).value();
  }
  Flight f;
  f.threads = host.threads();
  host.add_observer(&f.record);
  RunOptions ro;
  ro.max_time_s = 60.0;
  f.end = host.run(ro);
  for (std::size_t i = 0; i < host.vehicle_count(); ++i) {
    const vm::Status st = host.status(i);
    f.status.push_back(std::to_string(static_cast<int>(st.state)) + " " + st.mode);
  }
  return f;
}

// Bit for bit: the same doubles (NaN included), in the same order.
bool same_bits(const std::vector<double>& a, const std::vector<double>& b, std::size_t* first) {
  const std::size_t n = std::min(a.size(), b.size());
  for (std::size_t k = 0; k < n; ++k) {
    if (std::memcmp(&a[k], &b[k], sizeof(double)) != 0) {
      *first = k;
      return false;
    }
  }
  *first = n;
  return a.size() == b.size();
}

TEST(HostThreads, ACrossingFlightIsBitIdenticalOnOneTwoAndThreeThreads) {
  const Flight one = fly_crossing(1);
  ASSERT_EQ(one.threads, 1u);
  // The flight is one where the collision term matters: the three meet mid-way.
  EXPECT_LT(one.record.min_separation_m, 6.3) << "the vehicles never came within reach";
  EXPECT_GT(one.record.min_separation_m, 2.0);
  EXPECT_EQ(one.end, RunEnd::kDone);
  for (const unsigned threads : {2u, 3u}) {
    SCOPED_TRACE(threads);
    const Flight many = fly_crossing(threads);
    EXPECT_EQ(many.threads, threads);
    // Each lane factorised in its own copy of MUMPS (one shared by all aborts the process:
    // "PB allocation in DMUMPS_LOAD_INIT").
    EXPECT_GE(solver_copies(), threads);
    std::size_t first = 0;
    const bool same = same_bits(one.record.numbers, many.record.numbers, &first);
    const auto& at = one.record.sample_at;
    const std::size_t sample =
        static_cast<std::size_t>(std::upper_bound(at.begin(), at.end(), first) - at.begin()) - 1;
    EXPECT_TRUE(same) << "the flights part at number " << first << " of "
                      << one.record.numbers.size() << " / " << many.record.numbers.size()
                      << ": t = " << one.record.numbers[at[sample]] << " s, vehicle "
                      << one.record.numbers[at[sample] + 1] << ", field " << first - at[sample];
    EXPECT_EQ(one.record.lines, many.record.lines);
    EXPECT_EQ(one.status, many.status);
    EXPECT_EQ(one.end, many.end);
  }
}

// Trackers that hold their vehicles still and say on which thread they ran.
struct ThreadsSeen {
  std::vector<std::set<std::thread::id>> solved_on;  // per vehicle
};

HostConfig doubles(unsigned threads, ThreadsSeen* seen, int throw_from = -1) {
  HostConfig hc;
  hc.threads = threads;
  hc.make_tracker = [seen, throw_from](std::size_t i, std::size_t) {
    return std::make_unique<test::TrimTracker>(
        4, [seen, i, throw_from](tracker::TrackerOutput&, int tick, auto, auto) {
          seen->solved_on[i].insert(std::this_thread::get_id());
          if (static_cast<int>(i) >= throw_from && throw_from >= 0 && tick == 2)
            throw std::runtime_error("tracker " + std::to_string(i) + " failed");
        });
  };
  return hc;
}

VehicleSpec still(std::size_t i) {
  VehicleSpec s;
  s.name = "v" + std::to_string(i);
  s.initial = model::trim_hover({}, 0.0)->x;
  (*s.initial)[model::kX] = 20.0 * static_cast<double>(i);
  (*s.initial)[model::kZ] = -10.0;
  return s;
}

// Two trackers that each wait (up to 10 s) for the other to begin: the tick completes at once
// only if they run at the same time, on the control thread and on the pool's.
TEST(HostThreads, TheTrackersOfATickRunAtTheSameTime) {
  std::atomic<int> begun[2] = {0, 0};
  std::thread::id ran_on[2];
  bool waited_out = false;
  HostConfig hc;
  hc.threads = 2;
  hc.make_tracker = [&](std::size_t i, std::size_t) {
    return std::make_unique<test::TrimTracker>(
        4, [&, i](tracker::TrackerOutput&, int tick, auto, auto) {
          if (tick > 0) return;
          ran_on[i] = std::this_thread::get_id();
          begun[i] = 1;
          const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
          while (begun[1 - i] == 0) {
            if (std::chrono::steady_clock::now() > until) {
              waited_out = true;
              return;
            }
            std::this_thread::yield();
          }
        });
  };
  VehicleHost host(hc);
  for (std::size_t i = 0; i < 2; ++i) host.add_vehicle(still(i)).value();
  host.step();
  EXPECT_FALSE(waited_out) << "the two trackers did not run at the same time";
  EXPECT_NE(ran_on[0], ran_on[1]);
  EXPECT_TRUE(ran_on[0] == std::this_thread::get_id() || ran_on[1] == std::this_thread::get_id());
}

TEST(HostThreads, TrackersRunOnTheLanesAndObserversOnTheControlThreadInVehicleOrder) {
  constexpr std::size_t kVehicles = 5;
  ThreadsSeen seen;
  seen.solved_on.resize(kVehicles);
  VehicleHost host(doubles(2, &seen));
  for (std::size_t i = 0; i < kVehicles; ++i) host.add_vehicle(still(i)).value();
  struct Order : Observer {
    std::thread::id control = std::this_thread::get_id();
    std::vector<std::size_t> vehicles;
    int off_thread = 0;
    void on_tick(const TickSample& s) override {
      vehicles.push_back(s.vehicle);
      off_thread += std::this_thread::get_id() != control;
    }
    void after_tick(const VehicleHost&) override {
      off_thread += std::this_thread::get_id() != control;
    }
  } order;
  host.add_observer(&order);
  for (int k = 0; k < 3; ++k) host.step();
  EXPECT_EQ(host.threads(), 2u);
  EXPECT_EQ(order.off_thread, 0);
  std::vector<std::size_t> expected;
  for (int k = 0; k < 3; ++k)
    for (std::size_t i = 0; i < kVehicles; ++i) expected.push_back(i);
  EXPECT_EQ(order.vehicles, expected);
  // Vehicle i on lane i % 2, always the same thread: the even ones on the control thread. (It
  // must: Ipopt 3.11 tags its objects from a thread-local counter, so an Ipopt instance moved
  // to another thread can take a changed object for an unchanged one; with lanes taking each
  // other's vehicles the crossing flight parted from one thread's at t = 3.55 s.)
  for (std::size_t i = 0; i < kVehicles; ++i) {
    SCOPED_TRACE(i);
    ASSERT_EQ(seen.solved_on[i].size(), 1u);
    EXPECT_EQ(*seen.solved_on[i].begin() == order.control, i % 2 == 0);
  }
}

// A tracker that throws on a lane: step() rethrows it on the control thread, the lowest
// vehicle's first, whichever lane finished first; the host can be destroyed after it.
TEST(HostThreads, ATrackersExceptionOnALaneReachesTheCaller) {
  ThreadsSeen seen;
  seen.solved_on.resize(4);
  VehicleHost host(doubles(2, &seen, 1));
  for (std::size_t i = 0; i < 4; ++i) host.add_vehicle(still(i)).value();
  host.step();
  host.step();
  try {
    host.step();
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "tracker 1 failed");
  }
}

// One thread, or one vehicle: nothing leaves the control thread.
TEST(HostThreads, OneThreadOrOneVehicleStaysOnTheControlThread) {
  for (const auto& [threads, vehicles] : {std::pair{1u, 3u}, std::pair{4u, 1u}}) {
    ThreadsSeen seen;
    seen.solved_on.resize(vehicles);
    VehicleHost host(doubles(threads, &seen));
    for (std::size_t i = 0; i < vehicles; ++i) host.add_vehicle(still(i)).value();
    for (int k = 0; k < 3; ++k) host.step();
    for (const auto& ids : seen.solved_on) {
      ASSERT_EQ(ids.size(), 1u);
      EXPECT_EQ(*ids.begin(), std::this_thread::get_id());
    }
  }
}

}  // namespace
}  // namespace fms::host
