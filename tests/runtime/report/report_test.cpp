// The flight reports: bounded quantiles and track, the recorder, the telemetry writer, and the
// summary, text and SVG of a flight compared with golden files.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "host/host.h"
#include "report/report.h"
#include "support/tracker_doubles.h"

namespace fms::report {
namespace {

TEST(Quantiles, ExactUpToTheCapThenWithinOnePercent) {
  Quantiles q;
  EXPECT_EQ(q.quantile(0.5), 0.0);
  for (int i = 1; i <= 100; ++i) q.add(i);
  EXPECT_EQ(q.quantile(0.5), 50.0);  // nearest rank
  EXPECT_EQ(q.quantile(0.99), 99.0);
  EXPECT_EQ(q.quantile(1.0), 100.0);
  EXPECT_EQ(q.max(), 100.0);

  Quantiles big;
  std::mt19937 rng(7);
  std::lognormal_distribution<double> d(1.0, 0.8);
  std::vector<double> all;
  for (std::size_t i = 0; i < 3 * Quantiles::kExactSamples; ++i) {
    all.push_back(d(rng));
    big.add(all.back());
  }
  std::sort(all.begin(), all.end());
  for (double p : {0.5, 0.9, 0.99}) {
    const double exact = all[static_cast<std::size_t>(std::ceil(p * all.size())) - 1];
    EXPECT_NEAR(big.quantile(p), exact, 0.011 * exact) << p;
  }
  EXPECT_EQ(big.count(), all.size());
}

host::TickSample sample(std::size_t vehicle, double t, const model::State& x,
                        const tracker::ReferencePoint& ref, const tracker::TrackerOutput& out) {
  host::TickSample s;
  s.t_s = t;
  s.vehicle = vehicle;
  s.truth = &x;
  s.observed = &x;
  s.input = &out.input;
  s.reference = &ref;
  s.output = &out;
  s.sequencer_us = 1.0;
  return s;
}

TEST(FlightRecorder, TrackStaysBoundedAndSpansTheWholeFlight) {
  FlightRecorder rec;
  model::State x = model::State::Zero();
  const tracker::ReferencePoint ref{0, 0, -5, 0};
  tracker::TrackerOutput out;
  out.input.setZero();
  const std::size_t ticks = 3 * FlightRecorder::kMaxTrack + 17;
  for (std::size_t k = 0; k < ticks; ++k) {
    x[model::kX] = static_cast<double>(k);
    rec.on_tick(sample(0, 0.05 * static_cast<double>(k), x, ref, out));
  }
  const VehicleRecord& v = rec.vehicles().at(0);
  EXPECT_LE(v.track.size(), FlightRecorder::kMaxTrack);
  EXPECT_GE(v.track.size(), FlightRecorder::kMaxTrack / 2);
  EXPECT_EQ(v.track.front().flown.x(), 0.0);
  // Evenly spaced and reaching the last stride of the flight.
  EXPECT_GT(v.track.back().flown.x(), static_cast<double>(ticks - 1 - v.track_stride));
  for (std::size_t k = 1; k < v.track.size(); ++k) {
    ASSERT_EQ(v.track[k].flown.x() - v.track[k - 1].flown.x(), static_cast<double>(v.track_stride));
  }
  EXPECT_EQ(v.solve_ms.count(), ticks);
}

TEST(FlightRecorder, KeepsTheLatestModes) {
  FlightRecorder rec;
  host::VehicleHost host;
  host::VehicleSpec s;
  s.name = "v";
  host.add_vehicle(std::move(s)).value();
  vm::Event e;
  for (std::size_t k = 0; k < FlightRecorder::kMaxModes + 10; ++k) {
    e.kind = vm::EventKind::kModeStarted;
    e.line = static_cast<std::uint32_t>(k);
    e.command = "Hover";
    rec.on_event(host, 0, e);
    e.kind = vm::EventKind::kModeFinished;
    rec.on_event(host, 0, e);
  }
  const VehicleRecord& v = rec.vehicles().at(0);
  EXPECT_EQ(v.modes.size(), FlightRecorder::kMaxModes);
  EXPECT_EQ(v.modes_dropped, 10u);
  EXPECT_EQ(v.modes.front().line, 10u);
  EXPECT_EQ(v.modes.back().status, "done");
  EXPECT_EQ(v.name, "v");
}

TEST(Telemetry, CsvAndJsonLines) {
  TelemetryRecord r;
  r.t_s = 0.25;
  r.vehicle = 1;
  r.x[model::kZ] = -5.0;
  r.u[model::kUthetaM] = 0.13;
  r.reference << 1, 2, -5, 0.1;
  r.solve_ms = 3.5;
  r.iterations = 4;
  r.status = "solved";
  std::ostringstream csv;
  TelemetryWriter wc(csv, TelemetryFormat::kCsv);
  wc.write(r);
  wc.write(r);
  std::istringstream lines(csv.str());
  std::string header, row;
  std::getline(lines, header);
  std::getline(lines, row);
  EXPECT_EQ(header.rfind("t,vehicle,x,y,z,phi", 0), 0u);
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), std::count(row.begin(), row.end(), ','));

  std::ostringstream js;
  TelemetryWriter wj(js, TelemetryFormat::kJsonLines);
  r.solve_ms = std::nan("");
  wj.write(r);
  const auto j = nlohmann::json::parse(js.str());
  EXPECT_EQ(j["vehicle"], 1);
  EXPECT_DOUBLE_EQ(j["z"].get<double>(), -5.0);
  EXPECT_DOUBLE_EQ(j["ref_y"].get<double>(), 2.0);
  EXPECT_TRUE(j["solve_ms"].is_null());
  EXPECT_EQ(j["status"], "solved");
  EXPECT_EQ(telemetry_format_for("a.jsonl"), TelemetryFormat::kJsonLines);
  EXPECT_EQ(telemetry_format_for("a.csv"), TelemetryFormat::kCsv);
  EXPECT_EQ(telemetry_format_for("jsonl"), TelemetryFormat::kCsv);
}

// Deterministic flights for the golden files: a tracker double that holds the hover trim and
// plans nothing, so no optimiser's last bits and no wall-clock figures enter the reports.
// A fallback every 7th tick, solve times 2..5 ms in turn.
std::unique_ptr<tracker::Tracker> golden_tracker() {
  return std::make_unique<test::TrimTracker>(3, [](tracker::TrackerOutput& out, int tick, auto,
                                                   auto) {
    const int n = tick + 1;
    out.stats.status = n % 7 == 0 ? tracker::SolveStatus::kFallback : tracker::SolveStatus::kSolved;
    out.stats.solve_ms = 1.0 + n % 5;
  });
}

bytecode::Program hovers(double first_s, double second_s) {
  bytecode::Program p;
  p.source_name = "golden.vcl";
  for (double d : {first_s, second_s}) {
    bytecode::Instruction h;
    h.op = bytecode::Opcode::kHover;
    h.frame = bytecode::Frame::kRel;
    h.duration = d;
    h.line = static_cast<std::uint32_t>(p.code.size() + 3);
    p.code.push_back(h);
  }
  return p;
}

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Compares with tests/runtime/report/golden/NAME; on a difference the new text is written
// beside the build's test binary for review, and the test fails.
void expect_golden(const std::string& name, const std::string& actual) {
  const std::string golden = std::string(FMS_SOURCE_DIR) + "/tests/runtime/report/golden/" + name;
  const std::string expected = read(golden);
  if (actual != expected || expected.empty()) {
    const std::string out = std::string(FMS_BINARY_DIR) + "/" + name + ".actual";
    std::ofstream(out, std::ios::binary) << actual;
    ADD_FAILURE() << name << " differs from " << golden << "; the new text is in " << out;
  }
}

// The trim's residual leaves values of 1e-25 m that the last bits of a build could flip.
nlohmann::json rounded(const nlohmann::json& j) {
  if (j.is_number_float()) return std::round(j.get<double>() * 1e9) / 1e9 + 0.0;
  if (!j.is_structured()) return j;
  nlohmann::json out = j;
  for (auto it = out.begin(); it != out.end(); ++it) *it = rounded(*it);
  return out;
}

TEST(Reports, SummaryTextAndSvgOfAFlightMatchTheGoldenFiles) {
  host::HostConfig hc;
  hc.make_tracker = [](std::size_t, std::size_t) { return golden_tracker(); };
  host::VehicleHost host(hc);
  for (int i = 0; i < 2; ++i) {
    host::VehicleSpec s;
    s.name = i == 0 ? "north.vcl" : "south.vcl";
    model::State x = model::trim_hover({}, 0.0)->x;  // airborne: no floor failsafe
    x[model::kX] = i == 0 ? 20.0 : -20.0;
    x[model::kY] = 5.0 * i;
    x[model::kZ] = -10.0;
    s.initial = x;
    s.program = hovers(1.0 + i, 0.5);
    host.add_vehicle(std::move(s)).value();
  }
  FlightRecorder rec;
  host.add_observer(&rec);
  ASSERT_EQ(host.run({}), host::RunEnd::kDone);
  RunInfo run;
  run.wall_s = 0.5;  // fixed: the golden files must not depend on the machine
  run.max_time_s = 1800;
  run.finished = {true, true};
  nlohmann::json summary = rounded(summarise(host, rec, run));
  EXPECT_TRUE(summary["completed"].get<bool>());
  ASSERT_TRUE(summary["vm_us_per_tick_median"].get<double>() >= 0.0);
  summary["vm_us_per_tick_median"] = 1.0;  // the one wall-clock figure

  expect_golden("summary.json", summary.dump(2) + "\n");
  char* text = nullptr;
  std::size_t size = 0;
  std::FILE* mem = open_memstream(&text, &size);
  print_summary(mem, summary, run.max_time_s);
  std::fclose(mem);
  expect_golden("summary.txt", std::string(text, size));
  std::free(text);
  const std::string svg = ::testing::TempDir() + "golden.svg";
  ASSERT_TRUE(write_svg(svg, rec, summary, run));
  expect_golden("flight.svg", read(svg));
  const fms::Result<> w = write_svg("/nonexistent-dir/x.svg", rec, summary, run);
  ASSERT_FALSE(w);
  EXPECT_EQ(w.error().text(), "cannot write /nonexistent-dir/x.svg: No such file or directory");
}

bytecode::Program land_only() {
  bytecode::Program p;
  p.source_name = "land.vcl";
  bytecode::Instruction l;
  l.op = bytecode::Opcode::kLand;
  l.line = 1;
  p.code.push_back(l);
  return p;
}

host::VehicleSpec low_vehicle(double height_m) {
  host::VehicleSpec s;
  s.name = "land.vcl";
  model::State x = model::trim_hover({}, 0.0)->x;
  x[model::kZ] = -height_m;
  s.initial = x;
  s.program = land_only();
  return s;
}

// The tracker holds the hover trim 10 cm above the ground: Land never gets contact, so it is
// never done and the vehicle is not landed, however close to the ground and still it stays.
TEST(Summary, ALandThatCannotReachTheGroundIsNotLanded) {
  host::HostConfig hc;
  hc.make_tracker = [](std::size_t, std::size_t) { return std::make_unique<test::TrimTracker>(3); };
  host::VehicleHost host(hc);
  host.add_vehicle(low_vehicle(0.1)).value();
  FlightRecorder recorder;
  host.add_observer(&recorder);
  host::RunOptions ro;
  ro.max_time_s = 60;
  host.run(ro);
  RunInfo run;
  const nlohmann::json j = summarise(host, recorder, run);
  const auto& v = j["vehicles"][0];
  EXPECT_FALSE(v["final"]["landed"].get<bool>()) << v.dump();
  EXPECT_NEAR(v["final"]["z"].get<double>(), -0.1, 1e-6);
  ASSERT_FALSE(v["modes"].empty());
  EXPECT_EQ(v["modes"].back()["command"], "Land");
  EXPECT_NE(v["modes"].back()["status"], "done");
  EXPECT_FALSE(host.on_ground(0));
}

// Collective a little under the trim settles the vehicle onto the ground: Land completes and
// it is landed. A moment over the trim lifts it off: a centimetre up and rising slowly, it is
// no longer landed, although it is near the ground and the Land did complete.
TEST(Summary, LandedMeansGroundContactNowNotHeight) {
  double collective_offset = -0.01;
  host::HostConfig hc;
  hc.make_tracker = [&collective_offset](std::size_t, std::size_t) {
    return std::make_unique<test::TrimTracker>(
        3, [&collective_offset](tracker::TrackerOutput& out, int, auto, auto) {
          out.input[model::kUthetaM] += collective_offset;
        });
  };
  host::VehicleHost host(hc);
  host.add_vehicle(low_vehicle(0.3)).value();
  FlightRecorder recorder;
  host.add_observer(&recorder);
  for (int k = 0; k < 400 && !host.sequencer(0)->completed(); ++k) host.step();
  ASSERT_TRUE(host.sequencer(0)->completed());
  ASSERT_FALSE(host.crashed(0));
  RunInfo run;
  nlohmann::json j = summarise(host, recorder, run);
  EXPECT_TRUE(j["vehicles"][0]["final"]["landed"].get<bool>()) << j["vehicles"][0].dump();
  EXPECT_TRUE(host.on_ground(0));

  // Over the trim until a centimetre up (a few ticks, still slower than kRestBelowMps).
  collective_offset = 0.004;
  for (int k = 0; k < 100 && host.true_state(0)[model::kZ] > -0.01; ++k) host.step();
  ASSERT_FALSE(host.on_ground(0));
  const model::State& x = host.true_state(0);
  ASSERT_LT(-x[model::kZ], 0.2);
  ASSERT_LT(model::velocity_ned(x).norm(), kRestBelowMps);
  j = summarise(host, recorder, run);
  EXPECT_FALSE(j["vehicles"][0]["final"]["landed"].get<bool>()) << j["vehicles"][0].dump();
  EXPECT_EQ(j["vehicles"][0]["modes"].back()["status"], "done");
}

// A vehicle landed a few millimetres south-west of the origin: its final place prints as zeros
// without a sign (issue 27: the summary said "final (-0.00, -0.00, 0.00) m").
TEST(Summary, AFinalPlaceThatRoundsToZeroHasNoMinusSign) {
  const nlohmann::json path = {
      {"worst_waypoint", nullptr},
      {"cross_track", {{"max_m", 0.0}, {"line", nullptr}, {"tolerance_m", 3.0}}}};
  const nlohmann::json summary = {
      {"vehicles",
       {{{"mission", "m.vcl"},
         {"outcome", "completed"},
         {"deviation", nullptr},
         {"path", path},
         {"final", {{"x", -0.0022}, {"y", -0.0047}, {"z", -0.0}, {"psi", -1e-4}, {"landed", true}}},
         {"tracker", {{"solve_ms_median", 4.0}, {"solve_ms_p99", 6.0}, {"fallbacks", 0}}}}}},
      {"min_separation_m", nullptr},
      {"timed_out", false},
      {"wall_time_s", 1.0},
      {"flight_time_s", 10.0},
      {"vm_us_per_tick_median", 0.5}};
  char* text = nullptr;
  std::size_t size = 0;
  std::FILE* out = open_memstream(&text, &size);
  ASSERT_NE(out, nullptr);
  print_summary(out, summary, 100);
  std::fclose(out);
  const std::string printed(text, size);
  std::free(text);
  EXPECT_NE(printed.find("m.vcl: completed; final (0.00, 0.00, 0.00) m, heading 0.0 deg, landed"),
            std::string::npos)
      << printed;
  EXPECT_EQ(printed.find("-0.0"), std::string::npos) << printed;
}

}  // namespace
}  // namespace fms::report
