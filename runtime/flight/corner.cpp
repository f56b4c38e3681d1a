#include "flight/corner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace fms::path {

CornerLimits corner_limits(const profile::VehicleProfile& p) {
  CornerLimits l;
  l.lateral_accel_mps2 = profile::kGravityMps2 * std::tan(p.max_bank_rad());
  l.accel_mps2 = p.max_accel_mps2;
  l.pass_m = std::max(0.0, p.pass_radius_m - kTrackingMarginM);
  l.climb_rate_mps = p.max_climb_rate_mps;
  l.descent_rate_mps = p.max_descent_rate_mps;
  return l;
}

Corner plan_corner(const CornerLegs& legs, const CornerLimits& limits) {
  Corner c;
  const Eigen::Vector3d in = legs.waypoint - legs.from;
  const Eigen::Vector3d out = legs.to - legs.waypoint;
  const double l_in = in.norm(), l_out = out.norm();
  c.entry = c.exit = c.center = legs.waypoint;
  if (l_out < kMinLegM) {
    // Nowhere to turn to (a Hover at the waypoint): stop there.
    c.d_in = c.d_out = l_in >= kMinLegM ? Eigen::Vector3d(in / l_in) : Eigen::Vector3d::UnitX();
    return c;
  }
  c.d_out = out / l_out;
  c.d_in = l_in >= kMinLegM ? Eigen::Vector3d(in / l_in) : c.d_out;
  const double v0 = std::min(legs.v_in, legs.v_out);
  // The room on the leg out to brake in after the turn: to `to` for a stop; to rest on the leg's
  // first half when it ends in another corner, which may reverse there.
  const double brake_l = legs.stop_at_end ? l_out : legs.corner_at_end ? 0.5 * l_out : -1;
  const auto brake_room = [&](double tangent_m) {
    return brake_l >= 0 ? std::sqrt(2 * limits.accel_mps2 * std::max(0.0, brake_l - tangent_m))
                        : std::numeric_limits<double>::infinity();
  };
  c.angle = std::acos(std::clamp(c.d_in.dot(c.d_out), -1.0, 1.0));
  if (c.angle < legs.straight_rad) {
    c.d_in = c.d_out;
    c.speed = std::min(v0, brake_room(0));
    return c;
  }
  const double half = c.angle / 2, cos_h = std::cos(half), sin_h = std::sin(half);
  const double a_lat = std::max(limits.lateral_accel_mps2, 1e-6);
  // The tangent length, the tightest of: half of each leg, the pass distance, the radius the
  // speed asks for. R = t cos(h)/sin(h); the arc's middle is t (1 - cos h)/sin h from the
  // waypoint.
  double t = std::min(0.5 * std::min(l_in, l_out), std::max(0.0, legs.max_tangent_m));
  t = std::min(t, limits.pass_m * sin_h / (1 - cos_h));
  if (cos_h > 1e-12) {
    const double cot_h = cos_h / sin_h;
    t = std::min(t, v0 * v0 / a_lat / cot_h);
    // Past t_brake the lateral limit sqrt(a_lat t cot h) allows more than braking
    // sqrt(2 a (brake_l - t)) does: a wider turn would only be slower.
    if (brake_l >= 0) {
      const double two_a = 2 * limits.accel_mps2;
      t = std::min(t, two_a * brake_l / (a_lat * cot_h + two_a));
    }
  }
  c.tangent_m = t;
  c.radius = t * cos_h / sin_h;
  c.entry = legs.waypoint - t * c.d_in;
  c.exit = legs.waypoint + t * c.d_out;
  const Eigen::Vector3d n = c.d_out - std::cos(c.angle) * c.d_in;
  if (c.radius > 1e-9 && n.norm() > 1e-12) {
    c.normal = n.normalized();
    c.center = c.entry + c.radius * c.normal;
  } else {
    c.radius = 0;  // a U-turn: reverse in place at the entry
    c.center = c.entry;
  }
  double v = std::min(v0, std::sqrt(a_lat * c.radius));
  // The tangent's vertical part peaks inside the arc when both legs climb (or descend).
  constexpr int kSamples = 16;
  for (int k = 0; k <= kSamples && c.radius > 0; ++k) {
    const double z = c.tangent(c.length() * k / kSamples).z();  // NED: negative climbs
    if (z < 0) v = std::min(v, limits.climb_rate_mps / -z);
    if (z > 0) v = std::min(v, limits.descent_rate_mps / z);
  }
  c.speed = std::min(v, brake_room(t));
  return c;
}

Eigen::Vector3d Corner::point(double s) const {
  if (s <= 0) return entry + d_in * s;
  if (s >= length()) return exit + d_out * (s - length());
  const double phi = s / radius;
  return center + radius * (d_in * std::sin(phi) - normal * std::cos(phi));
}

Eigen::Vector3d Corner::tangent(double s) const {
  if (s <= 0) return d_in;
  if (s >= length()) return d_out;
  const double phi = s / radius;
  return d_in * std::cos(phi) + normal * std::sin(phi);
}

double Corner::pass_distance() const {
  if (radius <= 0) return tangent_m;  // 0 straight on or at a stop; a U-turn reverses short
  return tangent_m * (1 - std::cos(angle / 2)) / std::sin(angle / 2);
}

double Corner::extent(int axis, double sign) const {
  double best = std::max(sign * entry[axis], sign * exit[axis]);
  if (radius > 0) {
    // d/dphi of the arc's coordinate vanishes at tan(phi) = -d_in / normal.
    const double phi0 = std::atan2(-d_in[axis], normal[axis]);
    for (double phi : {phi0, phi0 + std::numbers::pi, phi0 - std::numbers::pi}) {
      if (phi > 0 && phi < angle) best = std::max(best, sign * point(phi * radius)[axis]);
    }
  }
  return sign * best;
}

}  // namespace fms::path
