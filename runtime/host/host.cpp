#include "host/host.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <thread>

#include "flight/mode.h"
#include "host/lanes.h"
#include "host/solver_guard.h"
#include "nmpc/nmpc.h"
#include "nmpc/offset_free.h"
#include "vm/dynamic.h"

namespace fms::host {

struct VehicleHost::Vehicle {
  std::string name;
  profile::VehicleProfile profile;
  model::State initial;
  ReferenceFunction reference_fn;
  std::unique_ptr<vm::Sequencer> seq;  // null for a reference vehicle
  std::unique_ptr<tracker::Tracker> tracker;
  int world_id = -1;
  // Sized when the vehicle joins; reused every tick.
  std::vector<flight::Setpoint> setpoints;
  std::vector<tracker::ReferencePoint> reference;
  std::vector<Eigen::Vector3d> predicted;  // the last plan's positions, for the others
  std::vector<Eigen::Vector3d> shifted;    // the previous tick's plan, one step on
  // The others' shifted plans, this vehicle's own copy (its tracker may run on any lane).
  std::vector<tracker::NeighbourPrediction> neighbours;
  tracker::TrackerOutput output;
  double sequencer_us = 0;
  // The host's failsafes.
  int unsolved_steps = 0;         // consecutive control steps without a solved plan
  double wind_avg_mps = 0.0;      // averaged estimated wind magnitude, in the air
  double wind_above_since = -1;   // since when the average is above the limit
  bool failsafe_landing = false;  // a host failsafe is landing it: not again
};

namespace {

std::string program_name(const bytecode::Program& p) {
  return p.source_name.empty() ? "<bytecode>" : p.source_name;
}

flight::Kinematics kinematics(const model::State& x) {
  return {model::position_ned(x), model::velocity_ned(x), model::heading(x)};
}

// The reference over the horizon stays on the ground (a parked vehicle's hold pressed into it,
// the end of a Land): nothing to fly.
bool reference_on_ground(std::span<const tracker::ReferencePoint> reference) {
  return std::all_of(reference.begin(), reference.end(),
                     [](const tracker::ReferencePoint& r) { return r.z >= flight::kGroundZ; });
}

std::unique_ptr<tracker::Tracker> default_tracker(const HostConfig& config) {
  nmpc::NmpcConfig nc;
  nc.params = config.world.params;
  nc.collision_weight = config.collision_weight;
  nc.enforce_deadline = config.enforce_deadline;
  if (config.estimator) {
    estimate::EstimatorConfig ec;
    // Matched to the simulator's sensors where they are noisier than the filter's defaults.
    const sim::NoiseConfig& n = config.world.noise;
    ec.r_position_m = std::max(ec.r_position_m, n.position_m);
    ec.r_angle_rad = std::max(ec.r_angle_rad, n.angle_rad);
    ec.r_velocity_mps = std::max(ec.r_velocity_mps, n.velocity_mps);
    ec.r_rate_radps = std::max(ec.r_rate_radps, n.rate_radps);
    return std::make_unique<estimate::OffsetFreeTracker>(nc, ec);
  }
  return std::make_unique<nmpc::NmpcTracker>(nc);
}

}  // namespace

VehicleHost::VehicleHost(HostConfig config)
    : config_(std::move(config)),
      world_(config_.world),
      threads_(config_.threads > 0 ? config_.threads
                                   : std::max(1u, std::thread::hardware_concurrency())) {}

VehicleHost::~VehicleHost() = default;

Result<std::size_t> VehicleHost::add_vehicle(VehicleSpec spec) {
  auto v = std::make_unique<Vehicle>();
  v->name = std::move(spec.name);
  v->profile = spec.profile;
  v->reference_fn = std::move(spec.reference);
  if (spec.initial) {
    v->initial = *spec.initial;
  } else {
    const Result<model::Trim> trim =
        model::trim_hover(config_.world.params, spec.start_heading_rad);
    if (!trim) return fail(v->name + ": " + trim.error().text());
    v->initial = trim->x;
    v->initial[model::kX] = spec.start.x();
    v->initial[model::kY] = spec.start.y();
    v->initial[model::kZ] = flight::kGroundZ;
  }
  if (!v->reference_fn) {
    vm::SequencerOptions so = config_.sequencer;
    so.profile = spec.profile;
    if (!so.explain_unfinished) {
      so.explain_unfinished = [this, self = v.get()](const Eigen::Vector3d& goal) {
        return held_off(*self, goal);
      };
    }
    v->seq = std::make_unique<vm::Sequencer>(so);
    if (spec.program) {
      if (const Result<> loaded = v->seq->load(std::move(*spec.program)); !loaded) {
        return fail(v->name + ": bad bytecode (" + loaded.error().text() + ")");
      }
    }
  }
  std::lock_guard lock(vehicles_mutex_);
  for (const auto& other : vehicles_) {
    if (!v->name.empty() && other->name == v->name) {
      return fail("a vehicle named '" + v->name + "' exists already");
    }
  }
  vehicles_.push_back(std::move(v));
  return vehicles_.size() - 1;
}

std::size_t VehicleHost::vehicle_count() const {
  std::lock_guard lock(vehicles_mutex_);
  return vehicles_.size();
}

std::optional<std::size_t> VehicleHost::find(std::string_view name) const {
  std::lock_guard lock(vehicles_mutex_);
  for (std::size_t i = 0; i < vehicles_.size(); ++i) {
    if (vehicles_[i]->name == name) return i;
  }
  return std::nullopt;
}

VehicleHost::Vehicle& VehicleHost::at(std::size_t vehicle) const {
  std::lock_guard lock(vehicles_mutex_);
  if (vehicle >= vehicles_.size()) {
    throw std::out_of_range("no vehicle " + std::to_string(vehicle) + " (there are " +
                            std::to_string(vehicles_.size()) + ")");
  }
  return *vehicles_[vehicle];
}

std::string VehicleHost::name(std::size_t vehicle) const {
  return at(vehicle).name;
}

const profile::VehicleProfile& VehicleHost::profile(std::size_t vehicle) const {
  return at(vehicle).profile;
}

void VehicleHost::add_observer(Observer* observer) {
  observers_.push_back(observer);
}

void VehicleHost::remove_observer(Observer* observer) {
  std::erase(observers_, observer);
}

CommandResult VehicleHost::submit_vcl(std::size_t vehicle, std::string_view text,
                                      vm::Placement placement, const std::string& name) {
  Vehicle& v = at(vehicle);
  CommandResult r;
  if (!v.seq) {
    r.error = v.name + ": flies a fixed reference and takes no commands";
    return r;
  }
  return vm::submit_vcl(*v.seq, text, placement, v.profile, name);
}

CommandResult VehicleHost::submit(std::size_t vehicle, bytecode::Program program,
                                  vm::Placement placement) {
  Vehicle& v = at(vehicle);
  CommandResult r;
  if (!v.seq) {
    r.error = v.name + ": flies a fixed reference and takes no commands";
    return r;
  }
  return vm::submit(*v.seq, std::move(program), placement, v.profile, program_name(program));
}

CommandResult VehicleHost::load(std::size_t vehicle, bytecode::Program program) {
  Vehicle& v = at(vehicle);
  CommandResult r;
  if (!v.seq) {
    r.error = v.name + ": flies a fixed reference and takes no commands";
    return r;
  }
  if (const Result<> loaded = v.seq->load(std::move(program)); !loaded) {
    r.error = loaded.error().text();
    return r;
  }
  r.ok = true;
  return r;
}

void VehicleHost::pause(std::size_t vehicle) {
  if (auto& s = at(vehicle).seq) s->pause();
}

void VehicleHost::resume(std::size_t vehicle) {
  if (auto& s = at(vehicle).seq) s->resume();
}

void VehicleHost::abort(std::size_t vehicle) {
  if (auto& s = at(vehicle).seq) s->abort();
}

vm::Status VehicleHost::status(std::size_t vehicle) const {
  const Vehicle& v = at(vehicle);
  if (v.seq) return v.seq->status();
  vm::Status s;
  s.state = vm::RunState::kRunning;
  s.mode = "Reference";
  return s;
}

double VehicleHost::time_s() const {
  return world_.time_s();
}

double VehicleHost::step_s() const {
  return step_s_;
}

unsigned VehicleHost::threads() const {
  return threads_;
}

double VehicleHost::tick_ms() const {
  return tick_ms_;
}

unsigned solver_copies() {
  return detail::solver_copies();
}

const sim::World& VehicleHost::world() const {
  return world_;
}

const vm::Sequencer* VehicleHost::sequencer(std::size_t vehicle) const {
  return at(vehicle).seq.get();
}

bool VehicleHost::crashed(std::size_t vehicle) const {
  const Vehicle& v = at(vehicle);
  return v.world_id >= 0 && world_.crashed(v.world_id);
}

bool VehicleHost::on_ground(std::size_t vehicle) const {
  const Vehicle& v = at(vehicle);
  return v.world_id >= 0 && world_.on_ground(v.world_id);
}

double VehicleHost::averaged_wind_mps(std::size_t vehicle) const {
  return at(vehicle).wind_avg_mps;
}

const model::State& VehicleHost::true_state(std::size_t vehicle) const {
  return world_.true_state(at(vehicle).world_id);
}

bool VehicleHost::all_done() const {
  std::lock_guard lock(vehicles_mutex_);
  if (joined_ < vehicles_.size()) return false;
  for (const auto& v : vehicles_) {
    if (v->seq && !v->seq->finished()) return false;
  }
  for (const Observer* o : observers_) {
    if (o->pending()) return false;
  }
  return true;
}

// Vehicles added since the last tick join the world, with their trackers and buffers.
void VehicleHost::join_pending() {
  std::lock_guard lock(vehicles_mutex_);
  if (joined_ == vehicles_.size()) return;
  const std::size_t count = vehicles_.size();
  for (; joined_ < count; ++joined_) {
    Vehicle& v = *vehicles_[joined_];
    active_.push_back(&v);
    v.tracker =
        config_.make_tracker ? config_.make_tracker(joined_, count) : default_tracker(config_);
    if (!v.tracker) throw std::logic_error("the tracker factory returned no tracker");
    v.world_id = world_.add_vehicle(
        v.initial, model::trim_hover(config_.world.params, v.initial[model::kPsi])->u);
    v.tracker->reset(v.initial);
    step_s_ = v.tracker->step_s();
    const auto n = static_cast<std::size_t>(v.tracker->horizon()) + 1;
    v.setpoints.resize(n);
    v.reference.resize(n);
    v.predicted.assign(n, v.initial.segment<3>(model::kX));
    v.shifted = v.predicted;
  }
  for (Vehicle* v : active_) {
    v->neighbours.resize(count - 1);
    for (tracker::NeighbourPrediction& n : v->neighbours) n.positions.resize(v->shifted.size());
  }
  // One lane per vehicle up to threads_; made anew when more vehicles could use more lanes.
  const auto lanes = static_cast<unsigned>(std::min<std::size_t>(threads_, count));
  if (lanes > 1 && (!lanes_ || lanes_->size() < lanes)) {
    lanes_.reset();
    lanes_ = std::make_unique<detail::Lanes>(lanes);
  }
}

bool VehicleHost::tick_sequencers() {
  bool done = true;
  const double t = world_.time_s();
  const double dt = step_s_;
  for (std::size_t i = 0; i < active_.size(); ++i) {
    Vehicle& v = *active_[i];
    if (!v.seq) {
      for (std::size_t k = 0; k < v.reference.size(); ++k) {
        v.reference[k] = v.reference_fn(t + static_cast<double>(k) * dt);
      }
      v.sequencer_us = 0;
      continue;
    }
    const model::State& x = world_.observed_state(v.world_id);
    const auto c0 = std::chrono::steady_clock::now();
    flight::Kinematics now = kinematics(x);
    now.on_ground = world_.on_ground(v.world_id);  // contact is the simulator's, not a height
    v.seq->tick(now, t);
    v.seq->reference(t, dt, v.setpoints);
    v.sequencer_us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - c0).count();
    for (std::size_t k = 0; k < v.setpoints.size(); ++k) {
      const flight::Setpoint& s = v.setpoints[k];
      v.reference[k] = {s.position.x(), s.position.y(), s.position.z(), s.heading};
    }
    for (const vm::Event& e : v.seq->take_events()) {
      for (Observer* o : observers_) o->on_event(*this, i, e);
    }
    done = done && v.seq->finished();
  }
  return done;
}

void VehicleHost::fly() {
  const double t = world_.time_s();
  const std::size_t count = active_.size();
  // Every vehicle sees the others' plans from the previous tick, shifted one step to line up
  // with this horizon, whatever its place in the list (not a neighbour re-solved this tick).
  for (Vehicle* v : active_) {
    const auto& p = v->predicted;
    for (std::size_t k = 0; k < p.size(); ++k) v->shifted[k] = p[std::min(k + 1, p.size() - 1)];
  }
  // The trackers solve, on the lanes when there are several: each reads the world as it
  // stands and the others' shifted plans, and writes only its own vehicle.
  if (lanes_) {
    lanes_->run(count, [this](std::size_t i) { solve(i); });
  } else {
    for (std::size_t i = 0; i < count; ++i) solve(i);
  }
  // Back on the control thread, in vehicle order: the failsafes, the input, the observers.
  for (std::size_t i = 0; i < count; ++i) {
    Vehicle& v = *active_[i];
    const model::State& x = world_.observed_state(v.world_id);
    if (v.seq) v.seq->report_tracker(v.output.stats, t);
    watch(i, t);
    world_.set_input(v.world_id, v.output.input);
    for (std::size_t k = 0; k < v.predicted.size() && k < v.output.predicted.size(); ++k) {
      v.predicted[k] = v.output.predicted[k].segment<3>(model::kX);
    }
    TickSample s;
    s.t_s = t;
    s.vehicle = i;
    s.truth = &world_.true_state(v.world_id);
    s.observed = &x;
    s.input = &v.output.input;
    s.reference = &v.reference[0];
    s.output = &v.output;
    s.sequencer_us = v.sequencer_us;
    for (Observer* o : observers_) o->on_tick(s);
  }
  for (Observer* o : observers_) o->after_tick(*this);
  const std::size_t crashes_before = world_.crashes().size();
  world_.step(step_s_);
  // A crash ends the vehicle's flight: its sequencer is stopped, observers hear why.
  for (std::size_t c = crashes_before; c < world_.crashes().size(); ++c) {
    const sim::Crash& crash = world_.crashes()[c];
    for (std::size_t i = 0; i < count; ++i) {
      Vehicle& v = *active_[i];
      if (v.world_id != crash.vehicle) continue;
      vm::Event e;
      e.kind = vm::EventKind::kFailsafe;
      e.t = crash.t_s;
      char msg[160];
      std::snprintf(msg, sizeof msg, "crashed into the ground at %.2f m/s at (%.2f, %.2f) m",
                    crash.speed_mps, crash.position_ned.x(), crash.position_ned.y());
      e.message = msg;
      if (v.seq) {
        const vm::Status st = v.seq->status();
        e.line = st.line;
        e.command = st.command;
        v.seq->abort();
      }
      for (Observer* o : observers_) o->on_event(*this, i, e);
    }
  }
}

void VehicleHost::solve(std::size_t i) {
  Vehicle& v = *active_[i];
  const std::size_t count = active_.size();
  for (std::size_t j = 0, n = 0; j < count; ++j) {
    if (j != i) v.neighbours[n++].positions = active_[j]->shifted;
  }
  const model::State& x = world_.observed_state(v.world_id);
  const bool on_ground = world_.on_ground(v.world_id);
  v.tracker->set_on_ground(on_ground);
  // A vehicle standing on the ground with nothing to fly cannot dodge: it is given no
  // neighbours, and the others, in the air, keep the distance (its collision term made a
  // parked vehicle under a landing one plan away, solve after solve, and fall back).
  const std::size_t seen = on_ground && reference_on_ground(v.reference) ? 0 : count - 1;
  v.output = v.tracker->step(x, v.reference, std::span(v.neighbours).first(seen));
}

void VehicleHost::watch(std::size_t i, double t) {
  Vehicle& v = *active_[i];
  const bool solved = v.output.stats.status == tracker::SolveStatus::kSolved;
  v.unsolved_steps = solved ? 0 : v.unsolved_steps + 1;
  const bool airborne = !world_.on_ground(v.world_id);
  if (v.output.disturbance_estimated && airborne && config_.wind_average_s > 0) {
    const double a = std::min(1.0, step_s_ / config_.wind_average_s);
    v.wind_avg_mps += a * (v.output.disturbance_ned.norm() - v.wind_avg_mps);
  }
  const double limit = config_.wind_limit_factor * v.profile.max_wind_mps;
  if (v.wind_avg_mps > limit && config_.wind_persist_s > 0) {
    if (v.wind_above_since < 0) v.wind_above_since = t;
  } else {
    v.wind_above_since = -1;
  }
  if (!v.seq || v.failsafe_landing || !airborne || v.seq->finished()) return;
  const vm::Status st = v.seq->status();
  if (std::string_view(st.command) == "Land") return;  // landing already
  std::string why;
  char msg[200];
  if (config_.fallback_land_steps > 0 && v.unsolved_steps >= config_.fallback_land_steps) {
    std::snprintf(msg, sizeof msg,
                  "tracker_fallback: no solved plan for %d control steps (%s): landing under the "
                  "fallback controller",
                  v.unsolved_steps, tracker::to_string(v.output.stats.status));
    why = msg;
  } else if (v.wind_above_since >= 0 && t - v.wind_above_since >= config_.wind_persist_s) {
    std::snprintf(msg, sizeof msg,
                  "wind: estimated wind %.1f m/s (averaged) above the vehicle's limit %.1f m/s "
                  "(max_wind_mps %.1f) for %.1f s: landing",
                  v.wind_avg_mps, limit, v.profile.max_wind_mps, t - v.wind_above_since);
    why = msg;
  }
  if (why.empty()) return;
  // Ends the mission (abort) and lands where the vehicle is; the commands apply at the next
  // tick, in this order (the Land is compiled as following the mode in progress, which is in
  // the air). The failsafe stays in the record (the mission did not complete).
  v.failsafe_landing = true;
  vm::Event e;
  e.kind = vm::EventKind::kFailsafe;
  e.t = t;
  e.line = st.line;
  e.command = st.command;
  e.message = why;
  v.seq->abort();
  const vm::DynamicResult land =
      vm::submit_vcl(*v.seq, "Land", vm::Placement::kInsertNext, v.profile, "<failsafe>");
  if (!land.ok) e.message += " (the landing was refused: " + land.error + "; holding)";
  for (Observer* o : observers_) o->on_event(*this, i, e);
}

std::string VehicleHost::held_off(const Vehicle& v, const Eigen::Vector3d& goal) const {
  if (!v.tracker || v.world_id < 0) return {};
  const tracker::SeparationTerm term = v.tracker->separation();
  if (term.reach_m <= 0) return {};
  const Eigen::Vector3d p = model::position_ned(world_.true_state(v.world_id));
  const Eigen::Vector3d to_goal = goal - p;
  const Vehicle* nearest = nullptr;
  double nearest_m = term.reach_m;
  for (const Vehicle* o : active_) {
    if (o == &v) continue;
    const Eigen::Vector3d to_other = model::position_ned(world_.true_state(o->world_id)) - p;
    // Within the term's reach and on the goal's side, within 60 degrees of the way there: its
    // push is then at least half against the goal (one beside the way barely slows it).
    if (to_other.norm() < nearest_m &&
        to_other.dot(to_goal) > 0.5 * to_other.norm() * to_goal.norm()) {
      nearest = o;
      nearest_m = to_other.norm();
    }
  }
  if (!nearest) return {};
  char held[48];
  std::snprintf(held, sizeof held, "held %.2f m from its goal", to_goal.norm());
  char figures[128];
  std::snprintf(figures, sizeof figures,
                " (%.2f m apart; the collision term keeps %.1f m and reaches %.1f m)", nearest_m,
                term.keep_m, term.reach_m);
  return std::string(held) + " by the separation from vehicle " + nearest->name + figures;
}

namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

void VehicleHost::step() {
  const auto t0 = std::chrono::steady_clock::now();
  for (Observer* o : observers_) o->before_tick(*this, world_.time_s());
  join_pending();
  tick_sequencers();
  fly();
  tick_ms_ = ms_since(t0);
}

RunEnd VehicleHost::run(const RunOptions& options, std::stop_token stop) {
  const auto wall0 = std::chrono::steady_clock::now();
  const double sim0 = world_.time_s();
  for (;;) {
    if (stop.stop_requested()) return RunEnd::kStopped;
    const auto tick0 = std::chrono::steady_clock::now();
    const double t = world_.time_s();
    for (Observer* o : observers_) o->before_tick(*this, t);
    join_pending();
    tick_sequencers();
    if (options.stop_when_done && all_done()) return RunEnd::kDone;
    if (t >= options.max_time_s) return RunEnd::kMaxTime;
    fly();
    tick_ms_ = ms_since(tick0);
    if (options.speed > 0) {
      const double wall_s = (world_.time_s() - sim0) / options.speed;
      std::this_thread::sleep_until(wall0 + std::chrono::duration_cast<std::chrono::nanoseconds>(
                                                std::chrono::duration<double>(wall_s)));
    }
  }
}

}  // namespace fms::host
