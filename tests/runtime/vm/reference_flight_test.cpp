// The reference flight (vm/reference_flight.h) and the property the corner planner promises
// (docs/flight-modes.md, "Pass-by corners"): over generated missions of pass-by legs 1-100 m
// long, at speeds up to the profile's maximum, turning 0-180 degrees and climbing, every pass-by
// waypoint is passed within pass_radius_m and the reference never strays farther than
// pass_radius_m from the waypoint polyline. Seeded; FMS_PROPERTY_SEED and FMS_PROPERTY_COUNT
// override the seed and the count, and a failure prints the seed and the mission.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/generated_missions.h"
#include "vm/reference_flight.h"

namespace fms::vm {
namespace {

using bytecode::HeadingMode;
using bytecode::Instruction;
using bytecode::Opcode;
using bytecode::Transit;
using Eigen::Vector3d;

Instruction takeoff_to(const Vector3d& p) {  // as the compiler emits them
  Instruction ins;
  ins.op = Opcode::kTakeoffTo;
  ins.x = p.x();
  ins.y = p.y();
  ins.z = p.z();
  ins.line = 1;
  return ins;
}

Instruction fly_to(const Vector3d& p, double vel, Transit transit, std::uint32_t line) {
  Instruction ins;
  ins.op = Opcode::kFlyTo;
  ins.x = p.x();
  ins.y = p.y();
  ins.z = p.z();
  ins.vel = vel;
  ins.transit = transit;
  ins.heading_mode = HeadingMode::kAuto;
  ins.line = line;
  return ins;
}

Instruction land(std::uint32_t line) {
  Instruction ins;
  ins.op = Opcode::kLand;
  ins.line = line;
  return ins;
}

double distance_to_segment(const Vector3d& p, const Vector3d& a, const Vector3d& b) {
  const Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double s = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + s * ab)).norm();
}

struct Mission {
  bytecode::Program program;
  std::vector<Vector3d> polyline;     // ground start, take-off point, waypoints, landing spot
  std::vector<std::size_t> pass_bys;  // indices into polyline of the pass-by waypoints
  std::string text;                   // for a failure message
};

Mission from(const testing::GeneratedMission& g) {
  return {g.program(), g.polyline(), g.pass_bys(), g.vcl()};
}

// The reference's speed along its path changes at most at max_accel_mps2 on a leg; a blend
// out of a sideways velocity shares the budget (0.6 a along, 0.8 a across, docs/flight-modes.md)
// and the speed of the sum can change faster, so the bound leaves half again.
constexpr double kSpeedChangeBound = 1.5;

profile::VehicleProfile wide_open_profile() {
  profile::VehicleProfile p;
  p.geofence = {-1e5, 1e5, -1e5, 1e5};
  return p;
}

struct Measured {
  ReferenceResult result;
  double worst_cross_track_m = 0;
  double worst_pass_miss_m = 0;
  double worst_cross_track_t = 0;
  // The largest rate of change of the reference's speed along its path (m/s^2): braking and
  // accelerating on the legs and turns, which the profile bounds by max_accel_mps2.
  double worst_speed_change_mps2 = 0;
  double worst_speed_change_t = 0;
};

Measured measure(const Mission& m, const profile::VehicleProfile& p) {
  ReferenceOptions options;
  options.profile = p;
  options.max_time_s = 3600;
  Measured out;
  std::vector<double> closest(m.polyline.size(), 1e300);
  flight::Kinematics start;
  start.position = m.polyline.front();
  double last_speed = -1;
  out.result = fly_reference(m.program, start, options, [&](const ReferenceSample& s) {
    const Vector3d& x = s.setpoint.position;
    const double speed = s.setpoint.velocity.norm();
    if (last_speed >= 0 && s.in_mission) {
      const double change = std::fabs(speed - last_speed) / options.step_s;
      if (change > out.worst_speed_change_mps2) {
        out.worst_speed_change_mps2 = change;
        out.worst_speed_change_t = s.t;
      }
    }
    last_speed = speed;
    double d = 1e300;
    for (std::size_t i = 0; i + 1 < m.polyline.size(); ++i) {
      d = std::min(d, distance_to_segment(x, m.polyline[i], m.polyline[i + 1]));
    }
    if (d > out.worst_cross_track_m) {
      out.worst_cross_track_m = d;
      out.worst_cross_track_t = s.t;
    }
    for (std::size_t i : m.pass_bys) closest[i] = std::min(closest[i], (x - m.polyline[i]).norm());
  });
  for (std::size_t i : m.pass_bys)
    out.worst_pass_miss_m = std::max(out.worst_pass_miss_m, closest[i]);
  return out;
}

std::uint64_t env_or(const char* name, std::uint64_t fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::strtoull(v, nullptr, 10) : fallback;
}

TEST(ReferenceFlight, FliesAMissionToItsLandingOnTheProgramsLines) {
  const profile::VehicleProfile p = wide_open_profile();
  std::mt19937_64 rng(7);
  const Mission m = from(testing::generate_mission(rng, p, 3));
  std::vector<std::uint32_t> lines;
  std::uint64_t samples = 0;
  ReferenceOptions options;
  options.profile = p;
  flight::Kinematics start;
  start.position = m.polyline.front();
  const ReferenceResult r = fly_reference(m.program, start, options, [&](const ReferenceSample& s) {
    ++samples;
    if (s.in_mission && (lines.empty() || lines.back() != s.line)) lines.push_back(s.line);
  });
  EXPECT_TRUE(r.completed) << r.failsafe_message;
  EXPECT_FALSE(r.cut_short);
  EXPECT_EQ(samples, r.ticks);
  EXPECT_EQ(lines, (std::vector<std::uint32_t>{1, 2, 3, 4, 5}));
  EXPECT_GT(r.duration_s, 10);
}

TEST(ReferenceFlight, StopsAtTheTimeBudget) {
  const profile::VehicleProfile p = wide_open_profile();
  std::mt19937_64 rng(7);
  const Mission m = from(testing::generate_mission(rng, p, 3));
  ReferenceOptions options;
  options.profile = p;
  options.max_time_s = 5;
  flight::Kinematics start;
  start.position = m.polyline.front();
  const ReferenceResult r = fly_reference(m.program, start, options);
  EXPECT_TRUE(r.cut_short);
  EXPECT_FALSE(r.completed);
  EXPECT_LE(r.duration_s, 5);
}

TEST(ReferenceFlight, AnInvalidProgramIsRefusedUnflown) {
  bytecode::Program bad;
  bad.code.push_back(fly_to(Vector3d(1, 2, -3), -1, Transit::kPassby, 1));  // negative speed
  int samples = 0;
  const ReferenceResult r = fly_reference(bad, {}, {}, [&](const ReferenceSample&) { ++samples; });
  EXPECT_FALSE(r.completed);
  EXPECT_FALSE(r.failsafe_message.empty());
  EXPECT_EQ(samples, 0);
}

// The lawn-mower survey that flew loops off its field: 60 x 40 m, 10 m rows, every corner a
// pass-by at 6 m/s.
TEST(ReferenceFlight, ALawnMowerSurveyStaysOnItsRows) {
  const profile::VehicleProfile p = wide_open_profile();
  Mission m;
  m.program.source_name = "survey";
  const double z = -10;
  m.polyline = {Vector3d(0, 0, 0), Vector3d(0, 0, z)};
  m.program.code.push_back(takeoff_to(Vector3d(0, 0, z)));
  std::uint32_t line = 2;
  for (int row = 0; row <= 4; ++row) {
    const double x = 10.0 * row;
    const double y0 = row % 2 == 0 ? 0 : 60, y1 = 60 - y0;
    for (const double y : {y0, y1}) {
      if (row == 0 && y == 0) continue;
      const bool last = row == 4 && y == y1;
      m.program.code.push_back(
          fly_to(Vector3d(x, y, z), 6, last ? Transit::kStopover : Transit::kPassby, line++));
      if (!last) m.pass_bys.push_back(m.polyline.size());
      m.polyline.push_back(Vector3d(x, y, z));
    }
  }
  m.program.code.push_back(land(line));
  m.polyline.push_back(Vector3d(40, 60, 0));
  const Measured r = measure(m, p);
  EXPECT_TRUE(r.result.completed) << r.result.failsafe_message;
  EXPECT_LE(r.worst_pass_miss_m, p.pass_radius_m);
  EXPECT_LE(r.worst_cross_track_m, p.pass_radius_m) << "at t = " << r.worst_cross_track_t;
  // Both turns of a short side leg fit: the straight between them brakes within the profile's
  // acceleration (a turn that left too fast for the next one would brake harder than it).
  EXPECT_LE(r.worst_speed_change_mps2, kSpeedChangeBound * p.max_accel_mps2)
      << "at t = " << r.worst_speed_change_t;
}

TEST(ReferenceFlight, GeneratedPassByMissionsStayWithinThePassRadius) {
  const std::uint64_t seed = env_or("FMS_PROPERTY_SEED", 20261219);
  const std::uint64_t count = env_or("FMS_PROPERTY_COUNT", 1000);
  const profile::VehicleProfile p = wide_open_profile();
  double worst_cross = 0, worst_miss = 0, worst_accel = 0;
  int failures = 0;
  const std::vector<testing::GeneratedMission> missions =
      testing::generate_missions(seed, count, p);
  for (std::size_t n = 0; n < missions.size() && failures < 3; ++n) {
    const Mission m = from(missions[n]);
    const Measured r = measure(m, p);
    worst_cross = std::max(worst_cross, r.worst_cross_track_m);
    worst_miss = std::max(worst_miss, r.worst_pass_miss_m);
    worst_accel = std::max(worst_accel, r.worst_speed_change_mps2);
    const bool ok = r.result.completed && r.worst_pass_miss_m <= p.pass_radius_m &&
                    r.worst_cross_track_m <= p.pass_radius_m &&
                    r.worst_speed_change_mps2 <= kSpeedChangeBound * p.max_accel_mps2;
    if (!ok) ++failures;
    EXPECT_TRUE(ok) << "seed " << seed << ", mission " << n << " (FMS_PROPERTY_SEED=" << seed
                    << "): completed " << r.result.completed << " (" << r.result.failsafe_message
                    << "), worst pass-by miss " << r.worst_pass_miss_m << " m, worst cross-track "
                    << r.worst_cross_track_m << " m at t = " << r.worst_cross_track_t
                    << " s, fastest speed change " << r.worst_speed_change_mps2
                    << " m/s^2 at t = " << r.worst_speed_change_t << " s\n"
                    << m.text;
  }
  std::printf(
      "reference property: seed %llu, %llu missions, worst pass-by miss %.2f m, worst "
      "cross-track %.2f m (pass radius %.1f m), fastest speed change %.2f m/s^2 (max "
      "accel %.1f m/s^2)\n",
      static_cast<unsigned long long>(seed), static_cast<unsigned long long>(count), worst_miss,
      worst_cross, p.pass_radius_m, worst_accel, p.max_accel_mps2);
}

}  // namespace
}  // namespace fms::vm
