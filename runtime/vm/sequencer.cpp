#include "vm/sequencer.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

namespace fms::vm {

using bytecode::Opcode;

// Height below which a vehicle with no mode running counts as standing on the ground.
constexpr double kOnGroundBelowM = 0.3;

Sequencer::Sequencer(SequencerOptions options) : options_(std::move(options)) {}
Sequencer::~Sequencer() = default;

Result<> Sequencer::load(bytecode::Program program) {
  if (auto v = bytecode::verify(program); !v) return v;
  auto frame = std::make_shared<Frame>();
  frame->source = std::move(program.source_name);
  frame->code = std::move(program.code);
  std::lock_guard lock(request_mutex_);
  requests_.push_back({Request::kSubmit, Placement::kReplaceRest, std::move(frame)});
  has_requests_ = true;
  return {};
}

Result<> Sequencer::submit(bytecode::Program fragment, Placement placement) {
  if (auto v = bytecode::verify(fragment); !v) return v;
  auto frame = std::make_shared<Frame>();
  frame->source = std::move(fragment.source_name);
  frame->code = std::move(fragment.code);
  std::lock_guard lock(request_mutex_);
  requests_.push_back({Request::kSubmit, placement, std::move(frame)});
  has_requests_ = true;
  return {};
}

void Sequencer::pause() {
  std::lock_guard lock(request_mutex_);
  requests_.push_back({Request::kPause, Placement::kAppend, nullptr});
  has_requests_ = true;
}

void Sequencer::resume() {
  std::lock_guard lock(request_mutex_);
  requests_.push_back({Request::kResume, Placement::kAppend, nullptr});
  has_requests_ = true;
}

void Sequencer::abort() {
  std::lock_guard lock(request_mutex_);
  requests_.push_back({Request::kAbort, Placement::kAppend, nullptr});
  has_requests_ = true;
}

Status Sequencer::status() const {
  std::lock_guard lock(status_mutex_);
  return status_;
}

std::vector<Event> Sequencer::take_events() {
  std::lock_guard lock(event_mutex_);
  return std::exchange(events_, {});
}

bool Sequencer::finished() const {
  return (state_ == RunState::kIdle || state_ == RunState::kHolding) && frames_.empty() &&
         !has_requests_;
}

// The control loop's one step per tick. Reads top to bottom: commands, failsafes, the running
// mode's completion test, then fetch until a flight mode is running (or nothing is left).
void Sequencer::tick(const flight::Kinematics& now, double t) {
  assert(std::isfinite(t) && t >= t_);
  now_ = now;
  t_ = t;
  ++ticks_;
  if (!hold_) hold(flight::make_hold(options_.profile));  // before anything is loaded

  if (has_requests_.exchange(false)) {
    std::vector<Request> batch;
    {
      std::lock_guard lock(request_mutex_);
      batch.swap(requests_);
    }
    for (Request& r : batch) apply(r);
  }
  // A suspended mode is told on resume: re-planned from its reference while paused, it would
  // count the pause as flown.
  if (next_changed_ && state_ == RunState::kRunning) tell_next();

  if (state_ == RunState::kRunning || state_ == RunState::kPaused) {
    std::string why;
    if (const Failsafe breach = envelope_breach(now, t, why); breach != Failsafe::kNone) {
      if (options_.observe_envelope) {
        options_.observe_envelope(breach, why);
      } else {
        enter_failsafe(breach, why);
      }
    }
  }

  if (state_ == RunState::kRunning && active_) {
    current_.max_err_m =
        std::max(current_.max_err_m, (now.position - active_->reference(t).position).norm());
    switch (active_->check(now, t)) {
      case flight::ModeStatus::kDone:
        end_mode(EventKind::kModeFinished, {});
        break;
      case flight::ModeStatus::kFailed:
        enter_failsafe(Failsafe::kModeFailed, unfinished(" failed"));
        break;
      case flight::ModeStatus::kRunning:
        if (t > current_.deadline) {
          enter_failsafe(Failsafe::kModeTimeout, unfinished(" did not complete by its timeout"));
        }
        break;
    }
  }

  for (std::uint32_t n = 0; state_ == RunState::kRunning && !active_; ++n) {
    if (n == options_.max_control_steps_per_tick) {
      // Out of fetch budget between two modes: hold until a later tick reaches the next one.
      if (!gap_hold_) hold(flight::make_hold(options_.profile));
      gap_hold_ = true;
      handover_.reset();  // the next mode starts later, from wherever the hold leaves it
      break;
    }
    if (!step()) break;
  }
  handover_.reset();
  publish();
}

// Executes the instruction at the front frame's pc. The pc moves before a mode starts, so a
// fragment inserted while the mode runs is fetched next.
bool Sequencer::step() {
  queue_changed_ = true;
  while (!frames_.empty() && frames_.front().pc >= frames_.front().code.size()) {
    frames_.pop_front();
  }
  if (frames_.empty()) {
    state_ = RunState::kIdle;
    emit(EventKind::kMissionComplete);
    hold(flight::make_hold(options_.profile));
    return false;
  }
  Frame& f = frames_.front();
  const std::uint32_t pc = f.pc++;
  const bytecode::Instruction& ins = f.code[pc];
  switch (ins.op) {
    case Opcode::kRepeat:
      f.loops.push_back(ins.count);
      break;
    case Opcode::kNext:
      assert(!f.loops.empty());  // verify() checked the loop structure
      if (--f.loops.back() > 0) {
        f.pc = ins.target;
      } else {
        f.loops.pop_back();
      }
      break;
    case Opcode::kTakeoffTo:
    case Opcode::kHover:
    case Opcode::kFlyTo:
    case Opcode::kMoveTo:
    case Opcode::kBankToTurn:
    case Opcode::kLand:
      start_mode(f, pc, ins);
      break;
  }
  return true;
}

void Sequencer::start_mode(const Frame& frame, std::uint32_t pc, const bytecode::Instruction& ins) {
  gap_hold_ = false;
  active_ = options_.make_mode(ins, options_.profile);
  if (handover_) {
    active_->start_after(*handover_, t_);
    handover_.reset();
  } else {
    active_->start(now_, t_);
  }
  active_->set_next(peek_next_flight(), t_);
  next_changed_ = false;
  current_ = {
      frame.source,
      pc,
      ins.line,
      bytecode::info(ins.op).name,
      t_ + options_.timeout_factor * active_->nominal_duration_s() + options_.timeout_margin_s,
      0.0,
      ins.op};
  emit(EventKind::kModeStarted);
}

void Sequencer::end_mode(EventKind kind, const std::string& message) {
  emit(kind, message);
  handover_.reset();
  if (kind == EventKind::kModeFinished) handover_ = active_->handover(t_);
  active_.reset();
}

std::string Sequencer::unfinished(const char* what) const {
  std::string message = std::string(current_.command) + what;
  if (options_.explain_unfinished && active_) {
    if (const std::string cause = options_.explain_unfinished(active_->goal()); !cause.empty())
      message += ": " + cause;
  }
  return message;
}

Failsafe Sequencer::envelope_breach(const flight::Kinematics& now, double t, std::string& why) {
  const profile::VehicleProfile& profile = options_.profile;
  const auto& fence = profile.geofence;
  const Eigen::Vector3d& p = now.position;
  auto at = [&] {
    return " at (" + std::to_string(p.x()) + ", " + std::to_string(p.y()) + ", " +
           std::to_string(p.z()) + ")";
  };
  if (p.x() < fence.x_min_m || p.x() > fence.x_max_m || p.y() < fence.y_min_m ||
      p.y() > fence.y_max_m || -p.z() > profile.ceiling_m) {
    why = "outside the geofence" + at();
    return Failsafe::kGeofence;
  }
  // Take-off starts and landing ends on the ground; every other mode stays above the floor.
  const bool near_ground_allowed =
      current_.op == bytecode::Opcode::kTakeoffTo || current_.op == bytecode::Opcode::kLand;
  if (!near_ground_allowed && -p.z() < profile.floor_m - options_.floor_margin_m) {
    why = "altitude " + std::to_string(-p.z()) + " m is below the floor of " +
          std::to_string(profile.floor_m) + " m" + at();
    return Failsafe::kAltitudeFloor;
  }
  const double speed = now.velocity.norm();
  if (speed > options_.overspeed_factor * profile.max_speed_mps) {
    if (overspeed_since_ < 0) overspeed_since_ = t;
    if (t - overspeed_since_ >= options_.overspeed_persist_s) {
      why = "speed " + std::to_string(speed) + " m/s above the maximum of " +
            std::to_string(profile.max_speed_mps) + " m/s for " +
            std::to_string(t - overspeed_since_) + " s" + at();
      overspeed_since_ = -1;
      return Failsafe::kOverspeed;
    }
  } else {
    overspeed_since_ = -1;
  }
  return Failsafe::kNone;
}

void Sequencer::enter_failsafe(Failsafe why, const std::string& message) {
  if (active_) {
    end_mode(why == Failsafe::kModeTimeout  ? EventKind::kModeTimedOut
             : why == Failsafe::kModeFailed ? EventKind::kModeFailed
                                            : EventKind::kModePreempted,
             message);
  }
  frames_.clear();
  queue_changed_ = true;
  last_failsafe_ = why;
  ended_abnormally_ = true;
  state_ = RunState::kHolding;
  if (why == Failsafe::kGeofence) {
    // Hold at the nearest point a metre inside the fence (and below the ceiling).
    const auto& fence = options_.profile.geofence;
    Eigen::Vector3d in = now_.position;
    in.x() = std::clamp(in.x(), fence.x_min_m + 1, fence.x_max_m - 1);
    in.y() = std::clamp(in.y(), fence.y_min_m + 1, fence.y_max_m - 1);
    in.z() = std::max(in.z(), -(options_.profile.ceiling_m - 1));
    hold(flight::make_hold_at(options_.profile, in));
  } else if (why == Failsafe::kAltitudeFloor) {
    // Climb back to a metre above the floor, where it is.
    Eigen::Vector3d up = now_.position;
    up.z() = std::min(up.z(), -(options_.profile.floor_m + 1));
    hold(flight::make_hold_at(options_.profile, up));
  } else {
    hold(flight::make_hold(options_.profile));
  }
  emit(EventKind::kFailsafe, std::string(to_string(why)) + ": " + message);
}

void Sequencer::apply(Request& r) {
  switch (r.kind) {
    case Request::kSubmit: {
      queue_changed_ = true;
      next_changed_ = true;
      const std::string source = r.frame->source;
      const bool replace = r.placement == Placement::kReplaceRest;
      if (replace) {
        frames_.clear();
        if (active_) end_mode(EventKind::kModePreempted, "replaced by new commands");
      }
      if (r.placement == Placement::kInsertNext) {
        frames_.push_front(std::move(*r.frame));
      } else {
        frames_.push_back(std::move(*r.frame));
      }
      if (state_ != RunState::kEmpty) emit(EventKind::kCommandsQueued, source);
      // New commands put an idle, aborted or failsafe-holding vehicle back to work; a paused
      // one stays paused until resumed.
      if (state_ != RunState::kPaused) state_ = RunState::kRunning;
      if (replace && state_ != RunState::kPaused) ended_abnormally_ = false;
      break;
    }
    case Request::kPause:
      if (state_ != RunState::kRunning) break;
      state_ = RunState::kPaused;
      hold(flight::make_hold(options_.profile));
      emit(EventKind::kPaused);
      break;
    case Request::kResume:
      if (state_ != RunState::kPaused) break;
      state_ = RunState::kRunning;
      if (active_) {
        // Replan from where the pause left the vehicle; the timeout starts afresh.
        active_->start(now_, t_);
        current_.deadline = t_ + options_.timeout_factor * active_->nominal_duration_s() +
                            options_.timeout_margin_s;
      }
      emit(EventKind::kResumed);
      break;
    case Request::kAbort:
      if (active_) end_mode(EventKind::kModePreempted, "aborted");
      frames_.clear();
      queue_changed_ = true;
      ended_abnormally_ = true;
      state_ = RunState::kHolding;
      hold(flight::make_hold(options_.profile));
      emit(EventKind::kAborted);
      break;
  }
}

void Sequencer::report_tracker(const tracker::TrackerStats& stats, double /*t*/) {
  tracker_ = stats;
}

void Sequencer::hold(std::unique_ptr<flight::Mode> mode) {
  hold_ = std::move(mode);
  hold_->start(now_, t_);
}

const flight::Mode* Sequencer::in_charge() const {
  return state_ == RunState::kRunning && active_ ? active_.get() : hold_.get();
}

void Sequencer::reference(double t, double dt, std::span<flight::Setpoint> out) const {
  const flight::Mode* mode = in_charge();
  for (std::size_t k = 0; k < out.size(); ++k) {
    const double tk = t + static_cast<double>(k) * dt;
    out[k] = mode ? mode->reference(tk) : flight::Setpoint{now_.position, {0, 0, 0}, now_.heading};
  }
}

std::uint32_t Sequencer::queued() const {
  std::size_t n = 0;
  for (const Frame& f : frames_) n += f.code.size() - std::min<std::size_t>(f.pc, f.code.size());
  return static_cast<std::uint32_t>(n);
}

const bytecode::Instruction* Sequencer::last_queued_flight() {
  if (!queue_changed_) return last_queued_flight_;
  queue_changed_ = false;
  last_queued_flight_ = nullptr;
  for (auto f = frames_.rbegin(); f != frames_.rend() && !last_queued_flight_; ++f) {
    for (std::size_t i = f->code.size(); i > f->pc; --i) {
      if (bytecode::is_flight(f->code[i - 1].op)) {
        last_queued_flight_ = &f->code[i - 1];
        break;
      }
    }
  }
  return last_queued_flight_;
}

const bytecode::Instruction* Sequencer::peek_next_flight() const {
  // As step() would run it: a copy of the loop counters, bounded like one tick's fetch.
  std::uint32_t budget = options_.max_control_steps_per_tick;
  for (const Frame& f : frames_) {
    std::uint32_t pc = f.pc;
    std::vector<std::uint32_t> loops = f.loops;
    while (pc < f.code.size()) {
      if (budget-- == 0) return nullptr;
      const bytecode::Instruction& ins = f.code[pc++];
      if (ins.op == Opcode::kRepeat) {
        loops.push_back(ins.count);
      } else if (ins.op == Opcode::kNext) {
        if (--loops.back() > 0) {
          pc = ins.target;
        } else {
          loops.pop_back();
        }
      } else {
        return &ins;
      }
    }
  }
  return nullptr;
}

void Sequencer::tell_next() {
  next_changed_ = false;
  if (!active_) return;
  active_->set_next(peek_next_flight(), t_);
  // A re-planned corner may take longer: the timeout follows the new plan.
  current_.deadline =
      std::max(current_.deadline, t_ + options_.timeout_factor * active_->nominal_duration_s() +
                                      options_.timeout_margin_s);
}

void Sequencer::emit(EventKind kind, const std::string& message) {
  Event e;
  e.kind = kind;
  e.t = t_;
  e.message = message;
  const bool about_mode = kind == EventKind::kModeStarted || kind == EventKind::kModeFinished ||
                          kind == EventKind::kModeFailed || kind == EventKind::kModeTimedOut ||
                          kind == EventKind::kModePreempted;
  if (about_mode || (kind == EventKind::kFailsafe && current_.line != 0)) {
    e.source = current_.source;
    e.pc = current_.pc;
    e.line = current_.line;
    e.command = current_.command;
    e.max_err_m = current_.max_err_m;
    if (active_) e.goal = active_->goal();
  }
  std::lock_guard lock(event_mutex_);
  events_.push_back(std::move(e));
}

void Sequencer::publish() {
  const flight::Mode* mode = in_charge();
  const bool running = state_ == RunState::kRunning && active_;
  const bool on_ground_now = flight::kGroundZ - now_.position.z() <= kOnGroundBelowM;
  const bool ground_after_current = active_ ? current_.op == Opcode::kLand : on_ground_now;
  const bytecode::Instruction* last = last_queued_flight();
  const bool ground_after_queue = last ? last->op == Opcode::kLand : ground_after_current;
  std::lock_guard lock(status_mutex_);
  status_.on_ground_after_current = ground_after_current;
  status_.on_ground_after_queue = ground_after_queue;
  status_.t = t_;
  status_.ticks = ticks_;
  status_.state = state_;
  status_.mode = mode ? mode->name() : "";
  status_.command = active_ ? current_.command : "";
  status_.pc = current_.pc;
  status_.line = current_.line;
  if (!status_.source || *status_.source != current_.source)
    status_.source = std::make_shared<const std::string>(current_.source);
  status_.progress = running ? active_->progress(t_) : 0.0;
  status_.position = now_.position;
  status_.velocity = now_.velocity;
  status_.heading = now_.heading;
  status_.tracker = tracker_;
  status_.last_failsafe = last_failsafe_;
  status_.queued_instructions = queued();
}

}  // namespace fms::vm
