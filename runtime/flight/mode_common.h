// Helpers the mode files share (not part of the public face: see mode.h).
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "bytecode/bytecode.h"
#include "flight/mode.h"

namespace fms::flight::detail {

// The instruction's target point: `rel` is an NED offset from `origin`: where the vehicle is
// when the mode first starts, or the waypoint of the pass-by that handed over to it.
inline Eigen::Vector3d resolve_target(const bytecode::Instruction& ins,
                                      const Eigen::Vector3d& origin) {
  const Eigen::Vector3d p(ins.x, ins.y, ins.z);
  return ins.frame == bytecode::Frame::kRel ? Eigen::Vector3d(origin + p) : p;
}
inline Eigen::Vector3d resolve_target(const bytecode::Instruction& ins, const Kinematics& now) {
  return resolve_target(ins, now.position);
}

// Bearing of the horizontal travel from a to b, or `fallback` when b is (nearly) above a.
inline double bearing_or(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double fallback) {
  const Eigen::Vector2d d = (b - a).head<2>();
  return d.norm() > 1.0 ? std::atan2(d.y(), d.x()) : fallback;
}

inline bool finite(const Kinematics& k) {
  return k.position.allFinite() && k.velocity.allFinite() && std::isfinite(k.heading);
}

// Stop-over acceptance: inside the acceptance radius and slower than the stop speed.
inline bool stopped_at(const Kinematics& now, const Eigen::Vector3d& goal,
                       const profile::VehicleProfile& p) {
  return (now.position - goal).norm() <= p.acceptance_radius_m &&
         now.velocity.norm() <= p.stop_speed_mps;
}

inline double fraction(double elapsed, double total) {
  return total <= 0 ? 1.0 : std::clamp(elapsed / total, 0.0, 1.0);
}

}  // namespace fms::flight::detail
