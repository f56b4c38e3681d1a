// The vehicle's envelope, defined once: every rule that a program must meet to fly on a given
// vehicle (speed, altitude band, geofence on legs, arcs, entry swings and braking, turn radius,
// TakeoffTo first and only TakeoffTo after Land), checked by flying the instructions on paper.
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
  // After a pass-by (pos is its waypoint): its turn depends on what follows, so its fence check
  // waits for the next instruction (path/corner.h). corner_from is where its leg started.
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
  // The end of the program: a pass-by left pending is checked as flown on through its waypoint.
  void finish(std::vector<std::string>& errors);
  const FlightState& state() const { return state_; }
  // Appended to messages while later laps of a loop are flown (" (on lap 2 of ...)").
  void set_note(std::string note) { note_ = std::move(note); }

 private:
  bool check_altitude(const Vec3& p, std::vector<std::string>& errors) const;
  std::string fence_violation(double x, double y) const;
  bool check_leg(const Vec3& from, const Vec3& to, std::vector<std::string>& errors) const;
  double rate_limited(const Vec3& dir, double v) const;
  void check_entry_swing(const Vec3& from, const Vec3& to, double v_cruise,
                         std::vector<std::string>& errors) const;
  // Checks the pending pass-by's corner into `next` and returns where next's leg starts.
  Vec3 pass_corner(const bytecode::Instruction& next, std::vector<std::string>& errors);
  Vec3 stopping_point() const;
  Vec3 target_of(const bytecode::Instruction& ins) const;
  void bank_to_turn(const bytecode::Instruction& ins, std::vector<std::string>& errors);

  const profile::VehicleProfile& profile_;
  FlightState state_;
  std::string note_;
};

}  // namespace fms::compiler
