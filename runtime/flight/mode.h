// The flight-mode interface (ARCHITECTURE.md: start, reference over a horizon, done?, timeout).
// A mode turns one VCL flight instruction into a reference trajectory y_d(t) = [x, y, z, psi]
// (plus the velocity it implies, as a feed-forward and for error reports) and a completion test
// on the vehicle's state. docs/flight-modes.md states each mode's reference and acceptance.
//
// Times are absolute simulation seconds. Positions NED metres, the ground at z = kGroundZ.
#pragma once

#include <memory>
#include <optional>

#include <Eigen/Core>

#include "bytecode/bytecode.h"
#include "profile/vehicle_profile.h"

namespace fms::flight {

inline constexpr double kGroundZ = 0.0;

// What a mode may know about the vehicle: the tracked outputs and their rates.
struct Kinematics {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // NED m
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // NED m/s
  double heading = 0.0;                                // rad
};

// One point of the reference trajectory.
struct Setpoint {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  double heading = 0.0;
};

enum class ModeStatus { kRunning, kDone, kFailed };

// How a mode that ends at speed hands over to the next one: the state the next mode starts from
// (the reference where the hand-over happens, so the planned path goes on without a jump) and
// the point the next mode's `rel` target is an offset from (the pass-by's waypoint).
struct Handover {
  Kinematics state;
  Eigen::Vector3d rel_origin = Eigen::Vector3d::Zero();
};

class Mode {
 public:
  virtual ~Mode() = default;
  virtual const char* name() const = 0;

  // Plans the reference from the vehicle's state at time t. The first call resolves a `rel`
  // target against this state; a later call (resume after a pause) replans from the new state
  // towards the same, already resolved, goal and whatever part of the mode is left.
  virtual void start(const Kinematics& now, double t) = 0;
  // The first start after a mode that handed over (handover()): from its state, with `rel`
  // resolved against its rel_origin.
  virtual void start_after(const Handover& from, double t) { start(from.state, t); }

  // Lookahead: the flight instruction that follows this one, or nullptr while none is known.
  // The sequencer calls it after each start and whenever the queue changes. A pass-by plans its
  // corner into it (docs/flight-modes.md) unless the turn has begun: then it finishes that turn.
  virtual void set_next(const bytecode::Instruction* next, double t) {
    (void)next;
    (void)t;
  }
  // Called once the mode is done at t: the hand-over it planned, if any; without one the next
  // mode starts from the vehicle's state.
  virtual std::optional<Handover> handover(double t) const {
    (void)t;
    return std::nullopt;
  }

  // y_d(t) for any t >= the last start; after the planned end it holds (or, for modes that
  // hand over at speed, extrapolates) so that a horizon reaching past the end stays valid.
  virtual Setpoint reference(double t) const = 0;

  // The completion test. Not const: some tests need the state to persist (touchdown).
  virtual ModeStatus check(const Kinematics& now, double t) = 0;

  // Planned duration of the reference from the last start; the sequencer derives the timeout.
  virtual double nominal_duration_s() const = 0;

  // 0..1, how far along the planned reference the mode is at t.
  virtual double progress(double t) const = 0;

  // The point the mode is heading for (waypoint label in the SVG, status display).
  virtual Eigen::Vector3d goal() const = 0;
};

// The mode for a flight instruction (any opcode for which bytecode::is_flight is true).
std::unique_ptr<Mode> make_mode(const bytecode::Instruction& instruction,
                                const profile::VehicleProfile& profile);

// Holds position (and heading) indefinitely after braking from the current velocity: what the
// sequencer flies while paused, after an abort or a failsafe, and when the mission is over.
std::unique_ptr<Mode> make_hold(const profile::VehicleProfile& profile);
// As make_hold, but towards a given point (a failsafe holds inside the geofence).
std::unique_ptr<Mode> make_hold_at(const profile::VehicleProfile& profile,
                                   const Eigen::Vector3d& point);

}  // namespace fms::flight
