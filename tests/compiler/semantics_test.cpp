// Operands in SI units, defaults, frames and heading modes, expressions, repeat encoding, and
// the multi-threaded front end agreeing with the single-threaded one.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "compiler/compiler.h"

using fms::bytecode::Frame;
using fms::bytecode::HeadingMode;
using fms::bytecode::Instruction;
using fms::bytecode::Opcode;
using fms::bytecode::Transit;

namespace {

constexpr double kPi = std::numbers::pi;

fms::compiler::CompileResult compile(const std::string& src, bool airborne = true) {
  fms::compiler::CompileOptions o;
  o.file_name = "t.vcl";
  o.start.airborne = airborne;
  o.start.position_given = true;
  o.start.z = -10;
  o.fragment = true;
  return fms::compiler::compile(src, o);
}

Instruction only(const std::string& src) {
  const auto r = compile(src);
  EXPECT_TRUE(r.ok) << src << (r.diagnostics.empty() ? "" : ": " + r.diagnostics[0].message);
  EXPECT_EQ(r.program.code.size(), 1u) << src;
  return r.program.code.empty() ? Instruction{} : r.program.code[0];
}

TEST(Units, VelocitiesConvertToMetresPerSecond) {
  EXPECT_DOUBLE_EQ(only("FlyTo (1,0,-10) abs vel 5 mps").vel, 5.0);
  EXPECT_DOUBLE_EQ(only("FlyTo (1,0,-10) abs vel 18 kmps").vel, 5.0);  // kmps is km/h
  EXPECT_DOUBLE_EQ(only("FlyTo (1,0,-10) abs vel 18 kmph").vel, 5.0);
  EXPECT_NEAR(only("FlyTo (1,0,-10) abs vel 10 fps").vel, 3.048, 1e-12);
  EXPECT_NEAR(only("FlyTo (1,0,-10) abs vel 10 knots").vel, 5.14444444, 1e-6);
  EXPECT_NEAR(only("FlyTo (1,0,-10) abs vel 10 mph").vel, 4.4704, 1e-12);
}

TEST(Units, AnglesDurationsAndLengths) {
  EXPECT_NEAR(only("Hover (0,0,-10) abs heading=90 deg 1 sec").heading, kPi / 2, 1e-12);
  EXPECT_NEAR(only("Hover (0,0,-10) abs heading=1 rad 1 sec").heading, 1.0, 1e-12);
  EXPECT_NEAR(only("Hover (0,0,-10) abs heading=270 deg 1 sec").heading, -kPi / 2,
              1e-12);  // wrapped
  EXPECT_DOUBLE_EQ(only("Hover (0,0,-10) abs 2 min").duration, 120.0);
  EXPECT_NEAR(only("BankToTurn 90 deg radius 50 ft").radius, 15.24, 1e-12);
  EXPECT_NEAR(only("BankToTurn -45 deg 20 m").turn, -kPi / 4, 1e-12);
}

TEST(Keywords, AreCaseInsensitiveAndNamesAreNot) {
  EXPECT_EQ(only("fLyTo (1,0,-10) ABS VEL 2 MpS PASSBY").transit, Transit::kPassby);
  const auto r = compile("const a = -10\nFlyTo (0, 0, A) abs");
  EXPECT_FALSE(r.ok);
}

TEST(Defaults, AreDocumented) {
  const fms::profile::VehicleProfile profile;
  const Instruction fly = only("FlyTo (1,0,-10) abs");
  EXPECT_EQ(fly.transit, Transit::kStopover);
  EXPECT_EQ(fly.heading_mode, HeadingMode::kAuto);
  EXPECT_DOUBLE_EQ(fly.vel, profile.cruise_speed_mps);
  EXPECT_EQ(only("Hover (0,0,-10) abs 1 sec").heading_mode, HeadingMode::kKeep);
  EXPECT_EQ(only("MoveTo (1,0,-10) abs").heading_mode, HeadingMode::kKeep);
  EXPECT_EQ(only("MoveTo (1,0,-10) abs autoheading").heading_mode, HeadingMode::kAuto);
  const Instruction turn = only("BankToTurn 90 deg");
  EXPECT_DOUBLE_EQ(turn.vel, profile.cruise_speed_mps);
  EXPECT_DOUBLE_EQ(turn.radius, profile.default_radius_m(profile.cruise_speed_mps));
}

TEST(Frames, RelAndAbsAreEncoded) {
  const Instruction rel = only("FlyTo (1, 2, -3) rel");
  EXPECT_EQ(rel.frame, Frame::kRel);
  EXPECT_DOUBLE_EQ(rel.y, 2.0);
  EXPECT_EQ(only("FlyTo (1, 2, -3) abs").frame, Frame::kAbs);
}

TEST(Expressions, FoldWithPrecedenceAndConstants) {
  const auto r =
      compile("const A = 2\nconst B = -(A + 1) * 2 - 4 / 2\nFlyTo (B, A * A, -10 + 1) abs");
  ASSERT_TRUE(r.ok);
  EXPECT_DOUBLE_EQ(r.program.code[0].x, -8.0);
  EXPECT_DOUBLE_EQ(r.program.code[0].y, 4.0);
  EXPECT_DOUBLE_EQ(r.program.code[0].z, -9.0);
}

TEST(Waypoints, StandWhereverACoordinateGoes) {
  const auto r = compile("waypoint W = (3, 4, -12)\nFlyTo W abs\nHover W abs 1 sec\nMoveTo W abs");
  ASSERT_TRUE(r.ok);
  for (const auto& ins : r.program.code) EXPECT_DOUBLE_EQ(ins.x, 3.0);
}

TEST(Repeat, EncodesLoopWithTargetsAndLines) {
  const auto r =
      compile("repeat 3 {\n  FlyTo (1,0,0) rel\n  repeat 2 { Hover (0,0,0) rel 1 sec }\n}");
  ASSERT_TRUE(r.ok);
  const auto& c = r.program.code;
  ASSERT_EQ(c.size(), 6u);
  EXPECT_EQ(c[0].op, Opcode::kRepeat);
  EXPECT_EQ(c[0].count, 3u);
  EXPECT_EQ(c[0].target, 6u);
  EXPECT_EQ(c[2].op, Opcode::kRepeat);
  EXPECT_EQ(c[2].target, 5u);
  EXPECT_EQ(c[4].op, Opcode::kNext);
  EXPECT_EQ(c[4].target, 3u);
  EXPECT_EQ(c[5].target, 1u);
  EXPECT_EQ(c[1].line, 2u);
  EXPECT_EQ(c[3].line, 3u);
}

TEST(Separators, NewlinesSemicolonsAndComments) {
  const auto r =
      compile("FlyTo (1,0,-10) abs; Hover (1,0,-10) abs 1 sec # c\n\n// c\n\r\nLand\r\n");
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.program.code.size(), 3u);
  EXPECT_EQ(r.program.code[2].line, 5u);
}

TEST(Structure, AirborneAtAnUnknownPlaceChecksRelTargetsOnlyAfterAnAbsOne) {
  fms::compiler::CompileOptions o;
  o.start.airborne = true;  // as vclc --airborne: where is not known
  EXPECT_TRUE(fms::compiler::compile("FlyTo (10, 0, 0) rel\nLand", o).ok);
  EXPECT_FALSE(fms::compiler::compile("FlyTo (10, 0, -10) abs\nFlyTo (0, 0, 20) rel\nLand", o).ok);
}

TEST(Lexical, ByteOrderMarkIsIgnored) {
  const auto r = compile(
      "\xEF\xBB\xBF"
      "FlyTo (1, 0, -10) abs\nFlyTo (1, 2) abs");
  ASSERT_EQ(r.diagnostics.size(), 1u);
  EXPECT_EQ(r.diagnostics[0].line, 2u);
  EXPECT_TRUE(compile("\xEF\xBB\xBF"
                      "FlyTo (1, 0, -10) abs")
                  .ok);
}

TEST(Structure, AirborneFlagAllowsAnyFirstCommand) {
  EXPECT_TRUE(compile("FlyTo (1,0,-10) abs", true).ok);
  EXPECT_FALSE(compile("FlyTo (1,0,-10) abs", false).ok);
}

TEST(Profile, LimitsComeFromTheVehicleProfile) {
  fms::compiler::CompileOptions o;
  o.start.airborne = true;
  o.fragment = true;
  o.profile.max_speed_mps = 3;
  o.profile.geofence.x_max_m = 50;
  EXPECT_FALSE(fms::compiler::compile("FlyTo (1,0,-10) abs vel 4 mps", o).ok);
  EXPECT_FALSE(fms::compiler::compile("FlyTo (60,0,-10) abs vel 2 mps", o).ok);
  EXPECT_TRUE(fms::compiler::compile("FlyTo (40,0,-10) abs vel 2 mps", o).ok);
}

// A fragment that starts at once (dynamic mode, replace) starts from the vehicle's velocity:
// its first leg swings out past where the vehicle is, as after a pass-by.
TEST(DynamicFragment, StartVelocitySwingsTheFirstLegOut) {
  fms::compiler::CompileOptions o;
  o.fragment = true;
  o.start.airborne = true;
  o.start.position_given = true;
  o.start.x = 490;
  o.start.z = -10;
  const std::string turn_north = "FlyTo (490, 100, -10) abs";
  EXPECT_TRUE(fms::compiler::compile(turn_north, o).ok);
  o.start.vx = 5;  // heading for the fence at x = 500 at 5 m/s
  const auto r = fms::compiler::compile(turn_north, o);
  ASSERT_FALSE(r.ok);
  // The first leg swings out, blending out the velocity it starts with: the reference says where.
  EXPECT_NE(r.diagnostics[0].message.find("leaves the geofence at (502.346, 13.8611, -10) during "
                                          "this FlyTo"),
            std::string::npos)
      << r.diagnostics[0].message;
}

// Big files are cut into chunks parsed on several threads; the result must not depend on it.
TEST(FrontEnd, ThreadsAndChunksDoNotChangeTheResult) {
  std::string src = "TakeoffTo (0, 0, -10) abs\n";
  for (int i = 0; i < 6000; ++i) {
    src += "FlyTo (" + std::to_string(i % 50) + ", 1.5, -10) abs vel 3 mps passby  # leg\n";
    if (i % 1000 == 999) src += "repeat 2 {\n  Hover (0, 0, 0) rel 1 sec\n}\n";
  }
  src += "FlyTo (1, 2) abs\nLand\n";  // one syntax error at the very end
  fms::compiler::CompileOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const auto a = fms::compiler::compile(src, one);
  const auto b = fms::compiler::compile(src, two);
  ASSERT_EQ(a.diagnostics.size(), 1u);
  ASSERT_EQ(b.diagnostics.size(), 1u);
  EXPECT_EQ(a.diagnostics[0].line, b.diagnostics[0].line);
  EXPECT_EQ(a.diagnostics[0].line, 6000u + 6u * 3u + 2u);
  one.threads = two.threads = 0;
  src.replace(src.find("FlyTo (1, 2) abs"), 16, "FlyTo (1, 2, -10) abs");
  const auto c = fms::compiler::compile(src, one);
  ASSERT_TRUE(c.ok);
  EXPECT_EQ(c.program.code.size(), 1u + 6000u + 6u * 3u + 2u);
  EXPECT_EQ(c.program.code.back().line, 6000u + 6u * 3u + 3u);
}

// A block may open lines after its repeat (repeat N NEWLINE* block): no chunk may be cut
// between them. Long repeat lines make cuts land right after them at any chunk size.
TEST(FrontEnd, ChunksNeverSplitARepeatFromItsBlock) {
  std::string src = "TakeoffTo (0, 0, -10) abs\n";
  const std::string comment(150, '-');
  const int blocks = 3000;
  for (int i = 0; i < blocks; ++i) {
    src += "repeat 2  # " + comment.substr(0, static_cast<std::size_t>(i % 150)) + "\n";
    if (i % 3 == 0) src += "\n# between\n";
    src += "{\n  FlyTo (" + std::to_string(i % 40) + ", 1, -10) abs\n}\n";
  }
  src += "Land\n";
  for (unsigned threads : {1u, 2u}) {
    fms::compiler::CompileOptions o;
    o.threads = threads;
    const auto r = fms::compiler::compile(src, o);
    ASSERT_TRUE(r.ok) << (r.diagnostics.empty() ? "" : r.diagnostics[0].message) << " at line "
                      << (r.diagnostics.empty() ? 0 : r.diagnostics[0].line);
    ASSERT_EQ(r.program.code.size(), 2u + blocks * 3u);  // each repeat: begin, body, end
  }
  // However many blank lines (here far more than a chunk) lie between a repeat and its block.
  std::string comments;
  for (int i = 0; i < 100; ++i) comments += "# " + std::string(78, '-') + "\n";
  const std::string far = "TakeoffTo (0, 0, -10) abs\n" + comments + "repeat 2" +
                          std::string(300000, '\n') + "{\n  Hover (0, 0, 0) rel 1 sec\n}\nLand\n";
  const auto r = fms::compiler::compile(far, {});
  ASSERT_TRUE(r.ok) << r.diagnostics[0].message;
  EXPECT_EQ(r.program.code.size(), 5u);
}

TEST(Diagnostics, FormatHasSourceLineAndCaret) {
  const std::string src = "TakeoffTo (0, 0, -10)\n";
  fms::compiler::CompileOptions o;
  o.file_name = "m.vcl";
  const auto r = fms::compiler::compile(src, o);
  ASSERT_EQ(r.diagnostics.size(), 1u);
  EXPECT_EQ(fms::compiler::format_diagnostic(r.diagnostics[0], src),
            "m.vcl:1:22: error: expected a frame (abs, rel) after ')'\n"
            "    TakeoffTo (0, 0, -10)\n"
            "                         ^\n");
}

TEST(Guards, PathologicalInputIsRejectedWithoutCrashing) {
  EXPECT_FALSE(compile("FlyTo (" + std::string(5000, '(') + "1,0,0) abs").ok);
  EXPECT_FALSE(compile(std::string(100, '{')).ok);
  const auto deep = compile("FlyTo (" + std::string(2000, '-') + "1, 0, -10) abs\n");
  ASSERT_TRUE(deep.ok);
  EXPECT_DOUBLE_EQ(deep.program.code[0].x, 1.0);
  EXPECT_FALSE(compile(std::string("FlyTo (1,0,-10) abs \xff\xfe\n")).ok);
  EXPECT_FALSE(compile(std::string("Land\0Land", 9)).ok);
  EXPECT_FALSE(compile("repeat 99999999999 { Hover (0,0,0) rel 1 sec }").ok);
}

}  // namespace
