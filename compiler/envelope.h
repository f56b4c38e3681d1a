// The vehicle's envelope, defined once: the point rules a program must meet to fly on a given
// vehicle (speed, altitude band of every target, the start and every abs target inside the
// geofence, turn radius, TakeoffTo first and only TakeoffTo after Land), checked by following
// the instructions on paper. The path between targets (legs, turns, arcs, swings, braking) is
// checked on the flight modes' own reference (reference_check.h), once these rules hold.
// Lowering (lower.cpp) runs it on each instruction as it is emitted and places the messages at
// the source; the gate before flight (check_program, gate.cpp) runs it on any bytecode and places
// them at the instruction. Internal to the compiler library; the gate is its public face.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "bytecode/bytecode.h"
#include "compiler/compiler.h"
#include "profile/vehicle_profile.h"

namespace fms::compiler {

struct Vec3 {
  double x = 0, y = 0, z = 0;
  Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  Vec3 operator*(double k) const { return {x * k, y * k, z * k}; }
  double dot(const Vec3& o) const { return x * o.x + y * o.y + z * o.z; }
  double norm() const { return std::sqrt(dot(*this)); }
  double horizontal_norm() const { return std::hypot(x, y); }
  bool operator==(const Vec3& o) const { return x == o.x && y == o.y && z == o.z; }
};

// "12.5", as messages write numbers (6 significant digits, no "-0").
std::string num(double v);
std::string point(const Vec3& p);
// Empty if (x, y) is inside the profile's geofence box, else which bound it breaks
// ("x = 65 m is outside [-50, 60]").
std::string fence_violation(const profile::VehicleProfile& profile, double x, double y);

// Where the vehicle is, on paper, between two instructions.
struct FlightState {
  Vec3 pos;
  double heading = 0;
  bool airborne = false;
  bool has_landed = false;  // a Land has been flown
  bool position_known = false;
  bool uncertain = false;  // after a syntax error: position and phase unknown
  // The velocity the next mode starts from: zero after a command that stops at its target,
  // the leg's or the arc's velocity after a pass-by or a turn (m/s, NED).
  Vec3 velocity;
  // After a pass-by (pos is its waypoint): its turn, and so the velocity the next leg starts
  // with, depend on what follows (flight/corner.h). corner_from is where its leg started.
  bool corner_pending = false;
  Vec3 corner_from;
  bool operator==(const FlightState& o) const {
    return pos == o.pos && heading == o.heading && airborne == o.airborne &&
           has_landed == o.has_landed && velocity == o.velocity &&
           corner_pending == o.corner_pending && corner_from == o.corner_from;
  }
};

class Envelope {
 public:
  Envelope(const profile::VehicleProfile& profile, const StartState& start);

  // ---- operand rules: empty if the value is within the vehicle's envelope, else why not ----
  std::string speed_violation(double v) const;
  std::string turn_radius_violation(double radius, double v) const;
  // Both, for an instruction as decoded from bytecode (the gate).
  std::vector<std::string> operand_violations(const bytecode::Instruction& ins) const;
  // A warning, not an error: a pass-by straight into a Land never stops over the waypoint.
  static bool passby_before_land(const bytecode::Instruction& previous,
                                 const bytecode::Instruction& ins);
  static const char* passby_before_land_message();

  // ---- the flight on paper ----
  // Flies one flight instruction (not Repeat/Next), appending every violation to errors.
  void fly(const bytecode::Instruction& ins, std::vector<std::string>& errors);
  // A command that could not be read may have taken off, landed or moved: stop checking what
  // depends on where the vehicle is until an abs command says so again.
  void mark_uncertain() {
    state_.airborne = true;
    state_.uncertain = true;
  }
  // A command the compiler rejected for one of its values (not emitted): the rule that needs
  // no value (TakeoffTo first, only TakeoffTo after Land) is checked, then the vehicle's place
  // is unknown as after a syntax error, so the rejected value feeds no later check.
  void rejected(bytecode::Opcode op, std::vector<std::string>& errors);
  // The end of the program (a pass-by left pending runs on through its waypoint: its path is
  // the reference's to check).
  void finish();
  const FlightState& state() const { return state_; }
  // Appended to messages while later laps of a loop are flown (" (on lap 2 of ...)").
  void set_note(std::string note) { note_ = std::move(note); }

 private:
  bool check_altitude(const Vec3& p, std::vector<std::string>& errors) const;
  // False (with the error) when the vehicle is on the ground and op is not TakeoffTo; then the
  // vehicle is taken to be airborne somewhere unknown.
  bool check_airborne(bytecode::Opcode op, std::vector<std::string>& errors);
  std::string fence_violation(double x, double y) const;
  void check_start(std::vector<std::string>& errors);
  void check_target(const bytecode::Instruction& ins, const Vec3& to,
                    std::vector<std::string>& errors) const;
  double rate_limited(const Vec3& dir, double v) const;
  // The velocity the leg after the pending pass-by starts with.
  void pass_corner(const bytecode::Instruction& next);
  Vec3 stopping_point() const;
  Vec3 target_of(const bytecode::Instruction& ins) const;
  void bank_to_turn(const bytecode::Instruction& ins);

  const profile::VehicleProfile& profile_;
  FlightState state_;
  bool start_checked_ = false, start_outside_ = false;
  std::string note_;
};

}  // namespace fms::compiler
