// The gate before flight (check_program) on bytecode written by hand from docs/bytecode.md
// (tests/compiler/vclb_writer.h): one crafted file per envelope rule, each accepted by the
// verifier and refused by the gate with the rule's message at the instruction and its line.
// And the other way round: whatever the compiler accepts, the gate accepts too.
#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "../seed_missions.h"
#include "compiler/compiler.h"
#include "vclb_writer.h"

namespace {

using fms::compiler::Diagnostic;
using fms::compiler::Severity;
using vclb_writer::Writer;

constexpr double kPi = 3.14159265358979323846;

fms::compiler::StartState on_ground_at_origin() {
  fms::compiler::StartState s;
  s.position_given = true;
  return s;
}

// Loads the crafted bytes through the real loader (the verifier must accept them), then gates.
std::vector<Diagnostic> gate(const Writer& w,
                             fms::compiler::StartState start = on_ground_at_origin(),
                             bool fragment = false) {
  const std::vector<std::uint8_t> bytes = w.bytes();
  const auto loaded = fms::bytecode::load(bytes, "crafted.vclb");
  EXPECT_TRUE(loaded) << (loaded ? "" : loaded.error().text());
  if (!loaded) return {};
  return fms::compiler::check_program(*loaded, fms::profile::VehicleProfile{}, start,
                                      "crafted.vclb", fragment);
}

std::vector<std::string> errors(const std::vector<Diagnostic>& ds) {
  std::vector<std::string> out;
  for (const Diagnostic& d : ds) {
    if (d.severity == Severity::kError) out.push_back(fms::compiler::format_diagnostic(d));
  }
  return out;
}

// Exactly one error, starting with prefix and containing part.
void expect_refused(const std::vector<Diagnostic>& ds, const std::string& prefix,
                    const std::string& part) {
  const auto es = errors(ds);
  ASSERT_EQ(es.size(), 1u) << ::testing::PrintToString(es);
  EXPECT_EQ(es[0].rfind(prefix, 0), 0u) << es[0];
  EXPECT_NE(es[0].find(part), std::string::npos) << es[0];
}

// ---- the five files of issue 14 ---------------------------------------------------------

TEST(Gate, RefusesAFlightBelowTheGround) {
  Writer w;
  w.takeoff_to(0, 0, -10, 1).fly_to(20, 0, 30, 5, 2).land(3);
  expect_refused(gate(w), "crafted.vclb: instruction 1 (line 2, FlyTo): ",
                 "altitude -30 m (z = 30) is below the floor of 2 m; z points down (NED)");
}

TEST(Gate, RefusesASpeedAboveTheVehiclesMaximum) {
  Writer w;
  w.takeoff_to(0, 0, -10, 1).fly_to(20, 0, -10, 120, 2).land(3);
  expect_refused(gate(w), "crafted.vclb: instruction 1 (line 2, FlyTo): ",
                 "velocity 120 m/s exceeds the vehicle's maximum speed of 10 m/s");
}

TEST(Gate, RefusesAMissionThatDoesNotStartWithTakeoffTo) {
  Writer w;
  w.fly_to(20, 0, -10, 5, 4).land(5);
  expect_refused(gate(w), "crafted.vclb: instruction 0 (line 4, FlyTo): ",
                 "the first flight command must be TakeoffTo, not FlyTo");
}

TEST(Gate, RefusesATurnTighterThanTheVehicleCanBank) {
  Writer w;
  w.takeoff_to(0, 0, -10, 1).bank_to_turn(kPi / 2, 1, 8, 2).land(3);
  expect_refused(gate(w), "crafted.vclb: instruction 1 (line 2, BankToTurn): ",
                 "radius 1 m is tighter than the vehicle can turn at 8 m/s: the minimum is "
                 "v^2/(g tan 30 deg) = 11.3");
}

TEST(Gate, RefusesALegOutOfTheGeofence) {
  Writer w;
  w.takeoff_to(0, 0, -10, 1).fly_to(5000, 0, -10, 5, 2).land(3);
  expect_refused(gate(w), "crafted.vclb: instruction 1 (line 2, FlyTo): ",
                 "the target (5000, 0, -10) is outside the geofence: x = 5000 m is outside "
                 "[-500, 500]");
}

// ---- the other rules, one file each -----------------------------------------------------

TEST(Gate, RefusesAnAltitudeAboveTheCeiling) {
  Writer w;
  w.takeoff_to(0, 0, -10, 1).move_to(0, 0, -150, 3, 2).land(3);
  expect_refused(gate(w), "crafted.vclb: instruction 1 (line 2, MoveTo): ",
                 "altitude 150 m (z = -150) is above the ceiling of 120 m");
}

TEST(Gate, RefusesATakeoffOrHoverUnderTheFloor) {
  Writer a;
  a.takeoff_to(0, 0, -1, 1).land(2);
  expect_refused(gate(a), "crafted.vclb: instruction 0 (line 1, TakeoffTo): ",
                 "altitude 1 m (z = -1) is below the floor of 2 m");
  Writer b;
  b.takeoff_to(0, 0, -10, 1).hover(0, 0, -1.5, 0, 5, 2).land(3);
  expect_refused(gate(b),
                 "crafted.vclb: instruction 1 (line 2, Hover): ", "is below the floor of 2 m");
}

TEST(Gate, RefusesAnythingButTakeoffToAfterLand) {
  Writer w;
  w.takeoff_to(0, 0, -10, 1).land(2).fly_to(5, 0, -10, 5, 3);
  expect_refused(gate(w), "crafted.vclb: instruction 2 (line 3, FlyTo): ",
                 "FlyTo after Land: the vehicle is on the ground; only TakeoffTo may follow Land");
  Writer again;
  again.takeoff_to(0, 0, -10, 1).land(2).takeoff_to(0, 0, -5, 3).land(4);
  EXPECT_TRUE(errors(gate(again)).empty());
}

TEST(Gate, RefusesAnArcOutOfTheGeofence) {
  Writer w;  // heading north at x = 480, a right half-turn of radius 30 reaches x = 510
  w.takeoff_to(480, 0, -10, 1).bank_to_turn(kPi, 30, 5, 2).land(3);
  expect_refused(gate(w), "crafted.vclb: instruction 1 (line 2, BankToTurn): ",
                 "leaves the geofence at (510, 30.0428, -10) during this BankToTurn: x = 510 m");
}

TEST(Gate, RefusesAPassByTurnOutOfTheGeofence) {
  Writer w;  // passing (501, 0) northward at 10 m/s, then turning east: the turn reaches x = 501,
             // and the pass-by flying it is refused (not the leg after it)
  w.takeoff_to(0, 0, -10, 1)
      .fly_to(501, 0, -10, 10, 2, vclb_writer::kHeadingAuto | vclb_writer::kPassby)
      .fly_to(499, 300, -10, 10, 3)
      .land(4);
  expect_refused(gate(w), "crafted.vclb: instruction 1 (line 2, FlyTo): ",
                 "the target (501, 0, -10) is outside the geofence: x = 501 m is outside [-500, "
                 "500]; its pass-by turn leaves the fence at (500.958, 5.79465, -10)");
  Writer u;  // a U-turn there reverses 2.5 m short of the waypoint, inside the fence
  u.takeoff_to(0, 0, -10, 1)
      .fly_to(501, 0, -10, 10, 2, vclb_writer::kHeadingAuto | vclb_writer::kPassby)
      .fly_to(0, 0, -10, 10, 3)
      .land(4);
  EXPECT_TRUE(errors(gate(u)).empty());
}

TEST(Gate, RefusesBrakingToLandOutOfTheGeofence) {
  Writer w;  // 10 m/s at the profile's 1.5 m/s^2 takes 33 m to stop: Land, from 3 m short of
             // the waypoint where the pass-by hands over, stops at x = 520.5
  w.takeoff_to(0, 0, -10, 1)
      .fly_to(490, 0, -10, 10, 2, vclb_writer::kHeadingAuto | vclb_writer::kPassby)
      .land(3);
  const auto ds = gate(w);
  expect_refused(ds, "crafted.vclb: instruction 2 (line 3, Land): ",
                 "leaves the geofence at (520.5, 0, -9.99917) during this Land: x = 520.5 m");
  // and the pass-by into Land warns, as the compiler does
  bool warned = false;
  for (const Diagnostic& d : ds)
    warned = warned || (d.severity == Severity::kWarning &&
                        d.message.find("FlyTo passby followed by Land") != std::string::npos);
  EXPECT_TRUE(warned);
}

TEST(Gate, FliesEveryLapOfALoopAndNamesTheLap) {
  Writer w;  // 100 m east per lap: lap 6 leaves the fence at y = 500 and stops at y = 600 (a
             // hair short: the next lap starts within the acceptance radius)
  w.takeoff_to(0, 0, -10, 1)
      .repeat(10, 2)
      .fly_to(0, 100, 0, 5, 3, vclb_writer::kRel | vclb_writer::kHeadingAuto)
      .next(2)
      .land(5);
  expect_refused(gate(w), "crafted.vclb: instruction 2 (line 3, FlyTo): ",
                 "during this FlyTo (on lap 6 of the repeat at line 2): y = 599.999 m is outside "
                 "[-500, 500]");
  Writer fits;
  fits.takeoff_to(0, 0, -10, 1)
      .repeat(4, 2)
      .fly_to(0, 100, 0, 5, 3, vclb_writer::kRel | vclb_writer::kHeadingAuto)
      .next(2);
  fits.land(5);
  EXPECT_TRUE(errors(gate(fits)).empty());
}

TEST(Gate, ChecksAFragmentFromWhereTheVehicleIs) {
  fms::compiler::StartState airborne;
  airborne.airborne = true;
  airborne.position_given = true;
  airborne.x = 450;
  airborne.z = -20;
  Writer ok;
  ok.fly_to(400, 0, -20, 5, 1);
  EXPECT_TRUE(gate(ok, airborne, true).empty());
  Writer out;
  out.fly_to(60, 0, 0, 5, 1, vclb_writer::kHeadingAuto | vclb_writer::kRel);
  expect_refused(gate(out, airborne, true), "crafted.vclb: instruction 0 (line 1, FlyTo): ",
                 "x = 510 m is outside [-500, 500]");
}

TEST(Gate, AcceptsAProgramWithinTheEnvelope) {
  Writer w;
  w.takeoff_to(0, 0, -10, 1)
      .hover(0, 0, -10, kPi / 2, 3, 2, vclb_writer::kHeadingFixed)
      .fly_to(20, 0, -10, 4, 3, vclb_writer::kHeadingAuto | vclb_writer::kPassby)
      .fly_to(20, 20, -10, 4, 4)
      .bank_to_turn(kPi / 2, 20, 5, 5)
      .land(6);
  EXPECT_TRUE(gate(w).empty()) << ::testing::PrintToString(errors(gate(w)));
}

TEST(Gate, RefusesBytecodeTheVerifierRejects) {
  fms::bytecode::Program p;
  fms::bytecode::Instruction ins;
  ins.op = fms::bytecode::Opcode::kFlyTo;
  ins.vel = -1;  // the verifier's range, checked first
  ins.line = 1;
  p.code.push_back(ins);
  const auto ds = fms::compiler::check_program(p, {}, on_ground_at_origin(), "x.vclb");
  ASSERT_EQ(errors(ds).size(), 1u);
  EXPECT_EQ(errors(ds)[0].rfind("x.vclb: bad bytecode (", 0), 0u) << errors(ds)[0];
}

// ---- one definition: the compiler's verdict and the gate's agree ------------------------

TEST(Gate, SaysWhatTheCompilerSaysAboutTheSameRule) {
  fms::compiler::CompileOptions o;
  o.file_name = "m.vcl";
  o.start = on_ground_at_origin();
  const auto compiled =
      fms::compiler::compile("TakeoffTo (0, 0, -10) abs\nFlyTo (5000, 0, -10) abs\n", o);
  ASSERT_EQ(compiled.error_count(), 1u);
  Writer w;
  w.takeoff_to(0, 0, -10, 1).fly_to(5000, 0, -10, 5, 2);
  const auto es = errors(gate(w));
  ASSERT_EQ(es.size(), 1u);
  EXPECT_EQ(es[0], "crafted.vclb: instruction 1 (line 2, FlyTo): " +
                       compiled.diagnostics[0].message + "\n");
}

TEST(Gate, AcceptsEveryMissionTheCompilerAccepts) {
  for (const char* name : {"circuit", "demo", "patrol", "relative", "survey"}) {
    const std::string path = std::string(FMS_SOURCE_DIR) + "/missions/" + name + ".vcl";
    std::ifstream in(path);
    std::ostringstream text;
    text << in.rdbuf();
    fms::compiler::CompileOptions o;
    o.file_name = path;
    const auto r = fms::compiler::compile(text.str(), o);
    ASSERT_TRUE(r.ok) << path;
    // The compiler stands the vehicle below the first TakeoffTo target.
    fms::compiler::StartState start;
    const auto& first = r.program.code.front();
    start.position_given = true;
    if (first.frame == fms::bytecode::Frame::kAbs) {
      start.x = first.x;
      start.y = first.y;
    }
    const auto ds = fms::compiler::check_program(r.program, o.profile, start, path);
    EXPECT_TRUE(errors(ds).empty()) << path << ::testing::PrintToString(errors(ds));
  }
}

// Mutated missions (as the mutation test makes them): every one the compiler accepts, the gate
// accepts; so no program the gate refuses was ever compiled.
TEST(Gate, AcceptsEveryMutantTheCompilerAccepts) {
  std::mt19937 rng(1402);
  const auto base = seed_missions();
  int accepted = 0;
  for (int i = 0; i < 1500; ++i) {
    std::string src = base[static_cast<std::size_t>(i) % base.size()];
    for (int e = 0; e < 2; ++e) {  // numbers nudged, lines dropped
      const std::size_t at = rng() % src.size();
      if (rng() % 2) {
        const std::size_t nl = src.find('\n', at);
        if (nl != std::string::npos) src.erase(at, nl - at);
      } else if (std::isdigit(static_cast<unsigned char>(src[at]))) {
        src[at] = static_cast<char>('0' + rng() % 10);
      }
    }
    fms::compiler::CompileOptions o;
    o.file_name = "mutant.vcl";
    o.threads = 1;
    o.start = on_ground_at_origin();
    const auto r = fms::compiler::compile(src, o);
    if (!r.ok) continue;
    ++accepted;
    const auto ds = fms::compiler::check_program(r.program, o.profile, o.start, "mutant.vcl");
    ASSERT_TRUE(errors(ds).empty()) << src << ::testing::PrintToString(errors(ds));
  }
  EXPECT_GT(accepted, 200);
}

}  // namespace
