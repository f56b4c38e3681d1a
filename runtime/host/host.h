// The vehicle host: the one closed loop of the FMS. It owns the simulated world and its
// vehicles (each a sequencer VM running its flight modes, and a tracker), and flies them tick
// by tick. Every front end drives it: `fms fly`, the operator console and `fms serve`, the
// pursuit-evasion game and the benchmarks. Nothing that draws, logs or serves runs inside it:
// front ends attach observers (events and one sample per vehicle per tick, on the control
// thread) and issue commands through the command set (any thread).
//
// One tick, at simulated time t (step()):
//   1. observers' before_tick (scheduled commands are issued here);
//   2. vehicles added since the last tick join the world;
//   3. every sequencer ticks on its vehicle's observed state and yields the reference over the
//      horizon; its events go to the observers;
//   4. every tracker solves from the observed state, the reference and the other vehicles'
//      predictions, all taken from the previous tick (the same moment for every vehicle,
//      whatever its place in the list), shifted one step to line up with this horizon; a
//      vehicle standing on the ground with its reference there is given none (it cannot dodge).
//      The trackers are independent, so they solve in parallel on HostConfig::threads lanes
//      (vehicle i on lane i % lanes; lane 0 is the control thread), each touching only its own
//      vehicle; the result is the same whatever the number of threads;
//   5. on the control thread, in vehicle order: the host's failsafes and observers' on_tick per
//      vehicle, then after_tick; the world advances by the tracker step.
//
// Memory is sized when a vehicle joins; a tick allocates nothing that outlives it, so the host
// runs for hours with bounded memory.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stop_token>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "bytecode/bytecode.h"
#include "compiler/compiler.h"
#include "model/model.h"
#include "profile/vehicle_profile.h"
#include "result/result.h"
#include "sim/sim.h"
#include "tracker/tracker.h"
#include "vm/dynamic.h"
#include "vm/events.h"
#include "vm/sequencer.h"

namespace fms::host {

// What flies a vehicle: its sequencer (a mission or dynamic commands), or, for benchmarks, a
// reference trajectory y_d(t) given directly.
using ReferenceFunction = std::function<tracker::ReferencePoint(double t_s)>;

struct VehicleSpec {
  std::string name;  // mission file or operator's name; events and reports carry it
  // A verified program (bytecode::load or the compiler), or none: the vehicle waits on the
  // ground for commands.
  std::optional<bytecode::Program> program;
  Eigen::Vector2d start = Eigen::Vector2d::Zero();  // north, east on the ground, m
  double start_heading_rad = 0.0;
  profile::VehicleProfile profile;
  // Instead of a sequencer: the vehicle tracks this reference from `initial` until the run's
  // max time (the tracker benchmarks).
  ReferenceFunction reference;
  // The full initial state; default: hover trim standing on the ground at `start`.
  std::optional<model::State> initial;
};

// Makes the tracker of vehicle `index` when it joins a world of `count` vehicles.
using TrackerFactory =
    std::function<std::unique_ptr<tracker::Tracker>(std::size_t index, std::size_t count)>;

struct HostConfig {
  sim::WorldConfig world;
  // Empty: the NMPC (runtime/nmpc), its collision-avoidance term always on (it sums over the
  // other vehicles, so it is exactly zero while a vehicle flies alone, and a vehicle that flew
  // alone avoids the ones that join later), its wall-clock deadline enforced only when
  // enforce_deadline is set (faster than real time, a deadline would make a seeded flight
  // depend on the machine's load).
  TrackerFactory make_tracker;
  bool enforce_deadline = false;
  double collision_weight = 200.0;
  // The default tracker puts the state and wind estimator in front of the NMPC (offset-free
  // tracking, estimate::OffsetFreeTracker); false: the NMPC alone on the measured state.
  bool estimator = true;
  // Failsafes the host owns (docs/nmpc.md, "The fallback" and "The wind limit"). Both end
  // the mission and land the vehicle where it is, flown by whatever the tracker can give
  // (under a persistent fallback: the NMPC's LQR); 0 disables each.
  // - this many consecutive control steps without a solved plan (1 s at 20 Hz): the one
  //   fallback failsafe (the sequencer has none; with 0 nothing trips on fallbacks);
  int fallback_land_steps = 20;
  // - the tracker's estimated wind, averaged (exponential, wind_average_s from zero at
  //   take-off), above wind_limit_factor x the profile's max_wind_mps (steady plus gusts)
  //   for wind_persist_s in the air.
  double wind_average_s = 20.0;
  double wind_limit_factor = 1.15;
  double wind_persist_s = 3.0;
  // Sequencer settings other than the profile (which comes with each vehicle).
  vm::SequencerOptions sequencer;
  // Threads that solve the trackers of a tick (docs/host.md, "Threads"): 0, the machine's
  // cores; 1, every tracker on the control thread. The flight is bit-identical whatever the
  // number: every tracker works from the previous tick's data and its own vehicle's.
  unsigned threads = 0;
};

// One vehicle's tick, as observers see it (valid during the call only).
struct TickSample {
  double t_s = 0;
  std::size_t vehicle = 0;
  const model::State* truth = nullptr;                 // the simulator's state
  const model::State* observed = nullptr;              // what the tracker was given
  const model::Input* input = nullptr;                 // what the tracker commanded
  const tracker::ReferencePoint* reference = nullptr;  // y_d(t)
  const tracker::TrackerOutput* output = nullptr;      // input, plan and solve statistics
  double sequencer_us = 0;  // the sequencer's own time this tick (tick + reference)
};

class VehicleHost;

namespace detail {
class Lanes;
}

// Called on the control thread. Observers must not block: a printer or a recorder copies what
// it needs; a server hands it to another thread.
class Observer {
 public:
  virtual ~Observer() = default;
  virtual void before_tick(VehicleHost& /*host*/, double /*t_s*/) {}
  virtual void on_event(const VehicleHost& /*host*/, std::size_t /*vehicle*/,
                        const vm::Event& /*event*/) {}
  virtual void on_tick(const TickSample& /*sample*/) {}
  virtual void after_tick(const VehicleHost& /*host*/) {}
  // True while this observer still has commands to give (a run that stops when done waits).
  virtual bool pending() const { return false; }
};

// How many copies of the sparse solver under the NMPC's Ipopt (MUMPS, not thread-safe) the
// process has loaded for the host's lanes (docs/host.md, "Threads"): one per lane up to 8, so
// the lanes factorise in parallel; lanes beyond share the first, one call at a time.
unsigned solver_copies();

// The result of a command that carries VCL or bytecode: dynamic mode's, one type at both faces.
using CommandResult = vm::DynamicResult;

struct RunOptions {
  double speed = 0.0;          // 0: as fast as it computes; otherwise real time times this factor
  double max_time_s = 1800.0;  // stop at this simulated time
  bool stop_when_done = true;  // stop once every vehicle is done (else fly until stopped)
};

enum class RunEnd { kDone, kMaxTime, kStopped };

class VehicleHost {
 public:
  explicit VehicleHost(HostConfig config = {});
  ~VehicleHost();
  VehicleHost(const VehicleHost&) = delete;
  VehicleHost& operator=(const VehicleHost&) = delete;

  // Any thread. The vehicle joins the world at the next tick; returns its index, or why not:
  // the program fails the verifier, the name is taken, or there is no hover trim for it.
  Result<std::size_t> add_vehicle(VehicleSpec spec);
  std::size_t vehicle_count() const;
  // The index of the vehicle with this name, if any. Any thread.
  std::optional<std::size_t> find(std::string_view name) const;
  std::string name(std::size_t vehicle) const;
  const profile::VehicleProfile& profile(std::size_t vehicle) const;

  // Control thread, before running. The host does not own observers.
  void add_observer(Observer* observer);
  void remove_observer(Observer* observer);

  // The command set, any thread; applied at the start of the vehicle's next tick. VCL is
  // compiled against the vehicle's state (position, heading, airborne) then, with the same
  // compiler and checks as a mission; a rejected command changes nothing.
  CommandResult submit_vcl(std::size_t vehicle, std::string_view text, vm::Placement placement,
                           const std::string& name = "<dynamic>");
  // Bytecode passes the gate against the vehicle's profile and state first.
  CommandResult submit(std::size_t vehicle, bytecode::Program program, vm::Placement placement);
  // Batch mode: replaces the vehicle's program (verified first; a bad one changes nothing).
  CommandResult load(std::size_t vehicle, bytecode::Program program);
  void pause(std::size_t vehicle);
  void resume(std::size_t vehicle);
  void abort(std::size_t vehicle);
  vm::Status status(std::size_t vehicle) const;

  // Control thread.
  void step();  // one control tick for every vehicle
  double time_s() const;
  double step_s() const;  // the control tick
  // The threads the trackers of a tick are solved on (HostConfig::threads resolved: at least 1).
  unsigned threads() const;
  // The wall time the last tick took to compute (observers, sequencers, trackers, the world's
  // step; not run()'s pacing), ms: above step_s() a run at real time falls behind.
  double tick_ms() const;
  // Every vehicle's sequencer is finished (or it flies a reference) and nothing is queued.
  bool all_done() const;
  const sim::World& world() const;
  const vm::Sequencer* sequencer(std::size_t vehicle) const;  // null for a reference vehicle
  const model::State& true_state(std::size_t vehicle) const;
  // The simulator's ground: touching it faster than its landing speed is a crash, which ends
  // the vehicle's flight (a failsafe event says where and how fast).
  bool crashed(std::size_t vehicle) const;
  bool on_ground(std::size_t vehicle) const;
  // The wind-limit failsafe's averaged estimate of the wind (m/s; 0 without an estimator).
  double averaged_wind_mps(std::size_t vehicle) const;

  // Runs step() with pacing until done, the max time or the stop token, whichever comes first.
  // The control thread is the caller's.
  RunEnd run(const RunOptions& options, std::stop_token stop = {});

 private:
  struct Vehicle;
  void join_pending();
  bool tick_sequencers();     // phase 3; true when every vehicle is done
  void fly();                 // phases 4 and 5
  void solve(std::size_t i);  // phase 4 for vehicle i: touches only vehicle i (any lane)
  // The host's failsafes for vehicle i after its tracker step (persistent fallback, wind).
  void watch(std::size_t i, double t);
  // Why vehicle v's mode did not reach `goal`, when another vehicle holds it off: the nearest
  // other vehicle within the reach of v's tracker's separation term, on the goal's side (within
  // 60 degrees of the way to it), from the true positions ("held 1.56 m from its goal by the
  // separation from vehicle b.vcl (...)").
  // Empty otherwise, or when the tracker has no such term. Control thread (the sequencer asks,
  // SequencerOptions::explain_unfinished).
  std::string held_off(const Vehicle& v, const Eigen::Vector3d& goal) const;
  Vehicle& at(std::size_t vehicle) const;

  HostConfig config_;
  sim::World world_;
  double step_s_ = 0.05;
  std::vector<Observer*> observers_;
  mutable std::mutex vehicles_mutex_;  // guards the list, not the vehicles' control state
  std::vector<std::unique_ptr<Vehicle>> vehicles_;
  std::size_t joined_ = 0;        // vehicles_[0, joined_) are in the world
  std::vector<Vehicle*> active_;  // the joined ones, for the control thread without the lock
  unsigned threads_ = 1;
  double tick_ms_ = 0;
  std::unique_ptr<detail::Lanes> lanes_;  // made when a second vehicle joins, if threads_ > 1
};

}  // namespace fms::host
