#include "vm/reference_flight.h"

#include <algorithm>
#include <array>
#include <string>

#include "vm/sequencer.h"

namespace fms::vm {

ReferenceResult fly_reference(const bytecode::Program& program, const flight::Kinematics& start,
                              const ReferenceOptions& options,
                              const std::function<void(const ReferenceSample&)>& on_sample,
                              const std::function<void(const Event&)>& on_event) {
  ReferenceResult result;
  SequencerOptions so;
  so.profile = options.profile;
  Failsafe breach = Failsafe::kNone;
  if (!options.stop_at_envelope_breach) {
    so.observe_envelope = [&breach](Failsafe f, const std::string&) { breach = f; };
  }
  Sequencer seq(so);
  if (const Result<> loaded = seq.load(program); !loaded) {
    result.failsafe = Failsafe::kModeFailed;
    result.failsafe_message = loaded.error().text();
    return result;
  }
  flight::Kinematics now = start;
  now.on_ground = now.position.z() >= flight::kGroundZ - 1e-9;
  const double dt = options.step_s;
  std::array<flight::Setpoint, 2> ahead;
  for (std::uint64_t k = 0;; ++k) {
    const double t = static_cast<double>(k) * dt;
    breach = Failsafe::kNone;
    seq.tick(now, t);
    result.ticks = k + 1;
    for (const Event& e : seq.take_events()) {
      if (e.kind == EventKind::kFailsafe && result.failsafe == Failsafe::kNone) {
        result.failsafe = seq.status().last_failsafe;
        result.failsafe_message = e.message;
      }
      if (e.kind == EventKind::kMissionComplete) result.duration_s = t;
      if (on_event) on_event(e);
    }
    seq.reference(t, dt, ahead);
    if (on_sample) {
      const Status s = seq.status();
      ReferenceSample sample;
      sample.t = t;
      sample.vehicle = now;
      sample.setpoint = ahead[0];
      sample.on_ground = now.on_ground;
      sample.in_mission = s.state == RunState::kRunning && *s.command != '\0';
      sample.pc = s.pc;
      sample.line = s.line;
      sample.breach = breach;
      // One program is flown, so the status's pc indexes it.
      if (sample.in_mission && s.pc < program.code.size()) sample.op = program.code[s.pc].op;
      on_sample(sample);
    }
    if (result.failsafe != Failsafe::kNone || seq.finished()) {
      result.completed = seq.completed();
      if (!result.completed) result.duration_s = t;
      break;
    }
    if (t + dt > options.max_time_s) {
      result.cut_short = true;
      result.duration_s = t;
      break;
    }
    // The vehicle is where the reference says at the next tick.
    now.position = ahead[1].position;
    now.velocity = ahead[1].velocity;
    now.heading = ahead[1].heading;
    // As the simulator's ground: never below it, no motion into or along it, contact reported.
    now.on_ground = now.position.z() >= flight::kGroundZ && now.velocity.z() >= 0;
    if (now.on_ground) {
      now.position.z() = flight::kGroundZ;
      now.velocity.setZero();
    }
  }
  return result;
}

}  // namespace fms::vm
