// Generated missions for the corner planner's property (docs/flight-modes.md, "Pass-by
// corners"): a take-off, legs of 1-100 m (log-uniform, so short legs are as common as long
// ones) at speeds up to the profile's maximum, turning 0-180 degrees, some climbing or
// descending, mostly pass-by with now and then a stop-over, the last one a stop-over, and a
// landing. The same mission as bytecode (the reference test) and as VCL text (the flights with
// the NMPC), so both judge the same missions.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "bytecode/bytecode.h"
#include "profile/vehicle_profile.h"

namespace fms::testing {

struct GeneratedLeg {
  Eigen::Vector3d to = Eigen::Vector3d::Zero();
  double vel = 0;  // m/s
  bool stop = false;
};

struct GeneratedMission {
  Eigen::Vector3d takeoff = Eigen::Vector3d::Zero();  // straight above the start at the origin
  std::vector<GeneratedLeg> legs;

  // Ground start, take-off point, every leg's end, the landing spot below the last.
  std::vector<Eigen::Vector3d> polyline() const {
    std::vector<Eigen::Vector3d> p = {Eigen::Vector3d(takeoff.x(), takeoff.y(), 0), takeoff};
    for (const GeneratedLeg& l : legs) p.push_back(l.to);
    p.push_back(Eigen::Vector3d(legs.back().to.x(), legs.back().to.y(), 0));
    return p;
  }
  // Indices into polyline() of the pass-by waypoints.
  std::vector<std::size_t> pass_bys() const {
    std::vector<std::size_t> out;
    for (std::size_t k = 0; k < legs.size(); ++k)
      if (!legs[k].stop) out.push_back(k + 2);
    return out;
  }
  // Largest |x| or |y| of any point: the mission fits a fence of this half-width.
  double extent_m() const {
    double e = 0;
    for (const Eigen::Vector3d& p : polyline())
      e = std::max({e, std::fabs(p.x()), std::fabs(p.y())});
    return e;
  }

  // Line k + 1 is the k-th instruction: TakeoffTo on line 1, legs on 2.., Land last.
  bytecode::Program program() const {
    bytecode::Program prog;
    prog.source_name = "generated";
    bytecode::Instruction t;
    t.op = bytecode::Opcode::kTakeoffTo;
    t.x = takeoff.x();
    t.y = takeoff.y();
    t.z = takeoff.z();
    t.line = 1;
    prog.code.push_back(t);
    std::uint32_t line = 2;
    for (const GeneratedLeg& l : legs) {
      bytecode::Instruction f;
      f.op = bytecode::Opcode::kFlyTo;
      f.x = l.to.x();
      f.y = l.to.y();
      f.z = l.to.z();
      f.vel = l.vel;
      f.transit = l.stop ? bytecode::Transit::kStopover : bytecode::Transit::kPassby;
      f.heading_mode = bytecode::HeadingMode::kAuto;
      f.line = line++;
      prog.code.push_back(f);
    }
    bytecode::Instruction land;
    land.op = bytecode::Opcode::kLand;
    land.line = line;
    prog.code.push_back(land);
    return prog;
  }

  // The same, line for line, in VCL.
  std::string vcl() const {
    std::ostringstream os;
    os.precision(10);
    os << "TakeoffTo (" << takeoff.x() << ", " << takeoff.y() << ", " << takeoff.z() << ") abs\n";
    for (const GeneratedLeg& l : legs) {
      os << "FlyTo (" << l.to.x() << ", " << l.to.y() << ", " << l.to.z() << ") abs vel " << l.vel
         << " mps " << (l.stop ? "stopover" : "passby") << "\n";
    }
    os << "Land\n";
    return os.str();
  }
};

inline GeneratedMission generate_mission(std::mt19937_64& rng, const profile::VehicleProfile& p,
                                         int legs) {
  std::uniform_real_distribution<double> u(0, 1);
  GeneratedMission m;
  Eigen::Vector3d at(0, 0, -(p.floor_m + 8 + 30 * u(rng)));
  m.takeoff = at;
  double course = 2 * std::numbers::pi * u(rng);
  for (int k = 0; k < legs; ++k) {
    const double length = std::exp(std::log(100.0) * u(rng));                  // 1-100 m
    if (k > 0) course += (u(rng) < 0.5 ? -1 : 1) * std::numbers::pi * u(rng);  // 0-180 deg
    const double climb = u(rng) < 0.3 ? (u(rng) - 0.5) * length : 0.0;
    GeneratedLeg leg;
    leg.to = at + length * Eigen::Vector3d(std::cos(course), std::sin(course), 0);
    leg.to.z() = std::clamp(at.z() - climb, -(p.ceiling_m - 5), -(p.floor_m + 3));
    leg.vel = 0.5 + (p.max_speed_mps - 0.5) * u(rng);
    leg.stop = k + 1 == legs || u(rng) < 0.15;
    m.legs.push_back(leg);
    at = leg.to;
  }
  return m;
}

// The missions of one seed, in order: the reference test takes them all, the NMPC test the
// first few that fit its fence.
inline std::vector<GeneratedMission> generate_missions(std::uint64_t seed, std::size_t count,
                                                       const profile::VehicleProfile& p) {
  std::mt19937_64 rng(seed);
  std::vector<GeneratedMission> out;
  for (std::size_t n = 0; n < count; ++n) {
    const int legs = 2 + static_cast<int>(rng() % 6);
    out.push_back(generate_mission(rng, p, legs));
  }
  return out;
}

}  // namespace fms::testing
