// The flown game (peg/flight.h) on the vehicle host with a tracker double: the hover LQR, which
// flies the helicopter model to the sequencer's reference without an optimiser (fast, and
// deterministic). The real NMPC flies it in tests/e2e (fms peg fly).
#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "host/host.h"
#include "nmpc/lqr.h"
#include "peg/flight.h"

namespace fms::peg {
namespace {

class LqrTracker : public tracker::Tracker {
 public:
  LqrTracker() : lqr_(nmpc::HoverLqrConfig{}) {}
  double step_s() const override { return 0.05; }
  int horizon() const override { return 4; }
  void reset(const model::State&) override {}
  tracker::TrackerOutput step(const model::State& x,
                              std::span<const tracker::ReferencePoint> reference,
                              std::span<const tracker::NeighbourPrediction>) override {
    const tracker::ReferencePoint& r = reference[0];
    tracker::TrackerOutput out;
    out.input = lqr_.input(x, Eigen::Vector4d(r.x, r.y, r.z, r.psi));
    out.predicted.assign(reference.size(), x);
    for (std::size_t k = 0; k < reference.size(); ++k) {
      out.predicted[k][model::kX] = reference[k].x;
      out.predicted[k][model::kY] = reference[k].y;
      out.predicted[k][model::kZ] = reference[k].z;
    }
    out.stats.status = tracker::SolveStatus::kSolved;
    return out;
  }

 private:
  nmpc::HoverLqr lqr_;
};

host::HostConfig lqr_host() {
  host::HostConfig c;
  c.make_tracker = [](std::size_t, std::size_t) { return std::make_unique<LqrTracker>(); };
  return c;
}

// The paper's greedy reading, deterministic: the offered move with the most predicted mass in
// view at the next instant (ties to the first action).
class ArgmaxGreedy : public Decider {
 public:
  Action decide(const PlannerView& view, const Uniform01&) override {
    const auto f = features(view, FeatureSettings{0, 0.0, 0.0, 0.0, false});
    int best = -1;
    for (int a = 0; a < kActionCount; ++a)
      if (f[static_cast<std::size_t>(a)].offered &&
          (best < 0 || f[static_cast<std::size_t>(a)].f2 > f[static_cast<std::size_t>(best)].f2))
        best = a;
    return static_cast<Action>(best);
  }
};

// Always the same move (the caller keeps it on the grid).
class Always : public Decider {
 public:
  explicit Always(Action a) : a_(a) {}
  Action decide(const PlannerView&, const Uniform01&) override { return a_; }

 private:
  Action a_;
};

struct Flown {
  FlightResult result;
  FlightTrace trace;
  double max_east_m = -1e9;
};

// Flies `game` with one vehicle per pursuer standing on its start cell.
Flown fly(FlightGame& game, const std::vector<Cell>& start, double max_time_s = 900) {
  host::VehicleHost host(lqr_host());
  for (std::size_t k = 0; k < start.size(); ++k) {
    host::VehicleSpec spec;
    spec.name = "p" + std::to_string(k + 1);
    spec.start = game.centre_of(start[k]);
    host.add_vehicle(std::move(spec)).value();
  }
  struct East : host::Observer {
    double max_east = -1e9;
    void on_tick(const host::TickSample& s) override {
      max_east = std::max(max_east, (*s.truth)[model::kY]);
    }
  } east;
  host.add_observer(&game);
  host.add_observer(&east);
  host::RunOptions run;
  run.max_time_s = max_time_s;
  host.run(run);
  return {game.result(), game.trace(), east.max_east};
}

TEST(FlightGame, CellGeometryRoundTrips) {
  FlightSettings s;
  s.game.grid = 4;
  s.game.cell = 10;
  s.centre = {100, -50};
  FlightGame g(s, std::make_unique<Always>(Action::kStay), {0, 1});
  // Row 1 is the north edge, column 1 the west edge; the grid is centred on `centre`.
  EXPECT_DOUBLE_EQ(g.centre_of({1, 1}).x(), 115.0);
  EXPECT_DOUBLE_EQ(g.centre_of({1, 1}).y(), -65.0);
  EXPECT_DOUBLE_EQ(g.centre_of({4, 4}).x(), 85.0);
  EXPECT_DOUBLE_EQ(g.centre_of({4, 4}).y(), -35.0);
  for (int y = 1; y <= 4; ++y)
    for (int x = 1; x <= 4; ++x)
      EXPECT_EQ(g.cell_at(g.centre_of({x, y}) + Eigen::Vector2d(4.0, -4.0)), (Cell{x, y}));
  EXPECT_EQ(g.cell_at({1000, 1000}), (Cell{4, 1}));  // clamped into the grid
}

// With the pursuers arriving at their cells, the flown game is the grid game of `fms peg eval`
// for the same seed: same start, decisions, evader path, capture step.
TEST(FlightGame, PlaysTheGridGameWhenThePursuersArrive) {
  FlightSettings s;
  s.game.grid = 5;
  s.game.cell = 8.0;
  s.game.capture = 1.5 * s.game.cell;
  s.game.view = 1;
  s.max_steps = 12;
  s.seed = 1;  // six steps; the pursuers meet on one cell (the double has no avoidance)
  s.altitude_m = 6.0;
  s.arrive_radius_m = 0.5;
  const std::vector<Cell> start = FlightGame::start_cells(s.game, s.seed);
  ArgmaxGreedy grid_decider;
  Game grid(s.game);
  Trace want;
  const Outcome o = grid.run(grid_decider, ScenarioStream(s.seed, 0), s.max_steps, &want);
  ASSERT_EQ(want.pursuers.front(), start);

  FlightGame game(s, std::make_unique<ArgmaxGreedy>(), {0, 1}, {}, start);
  const Flown f = fly(game, start);
  EXPECT_EQ(f.result.phase, o.captured ? FlightPhase::kCaptured : FlightPhase::kCapped)
      << f.result.message;
  EXPECT_EQ(f.result.step, o.steps);
  EXPECT_EQ(f.trace.evader, want.evader);
  ASSERT_EQ(f.trace.decisions.size(), static_cast<std::size_t>(o.steps));
  for (int t = 1; t <= o.steps; ++t) EXPECT_EQ(f.trace.decisions[t - 1], want.pursuers[t]);
  EXPECT_EQ(f.result.late_legs, 0);
  EXPECT_GT(f.result.time_flown_s, 0.0);
  EXPECT_GE(f.result.min_separation_m, 0.0);
  ASSERT_EQ(f.trace.final_map.size(), 25u);
  // The pursuers that moved flew about a cell per diagonal or straight move.
  double moves = 0.0;
  for (int t = 1; t <= o.steps; ++t)
    moves += std::hypot(want.pursuers[t][0].x - want.pursuers[t - 1][0].x,
                        want.pursuers[t][0].y - want.pursuers[t - 1][0].y);
  EXPECT_GT(f.result.distance_m[0], 0.8 * moves * s.game.cell);
}

// Capture is judged where the pursuer IS: decisions every 0.3 s leave it short of the cell it
// was sent to, so the cell-based rule (capture at step 1) must not fire.
TEST(FlightGame, JudgesCaptureFromTheFlownPosition) {
  FlightSettings s;
  s.game.grid = 3;
  s.game.cell = 20.0;
  s.game.capture = 1.5 * s.game.cell;
  s.game.pursuers = 1;
  s.game.evader_stay = 1.0;  // the evader stays on its start cell
  s.max_steps = 200;
  s.altitude_m = 5.0;
  std::vector<double> prior(9, 0.0);
  prior[1 * 3 + 2] = 1.0;  // (3, 2): east middle
  const std::vector<Cell> start{{1, 2}};

  FlightGame arriving(s, std::make_unique<Always>(Action::kE), {0}, prior, start);
  const Flown a = fly(arriving, start);
  ASSERT_EQ(a.result.phase, FlightPhase::kCaptured) << a.result.message;
  EXPECT_EQ(a.result.step, 1);  // (2, 2) is within 1.5 cells of (3, 2)

  s.step_period_s = 0.3;
  FlightGame periodic(s, std::make_unique<Always>(Action::kE), {0}, prior, start);
  const Flown p = fly(periodic, start);
  ASSERT_EQ(p.result.phase, FlightPhase::kCaptured) << p.result.message;
  EXPECT_GT(p.result.step, 5);  // a 20 m leg takes seconds, not 0.3 s
  // Captured once the flown position came within 30 m of the evader's cell centre (east 20 m).
  EXPECT_NEAR(p.trace.tracks[0].back().y(), 20.0 - 30.0, 3.0);
}

// A leg beyond the geofence (fence at 500 m east) is refused by the gate before it flies:
// the game stops with the gate's message and no vehicle crosses the fence.
TEST(FlightGame, AFragmentTheGateRefusesIsReportedNotFlown) {
  FlightSettings s;
  s.game.grid = 2;
  s.game.cell = 20.0;
  s.game.capture = 1.5 * s.game.cell;
  s.centre = {0, 495};  // west column at east 485 m, east column at 505 m
  s.game.view = 1;
  s.max_steps = 5;
  s.altitude_m = 5.0;
  s.game.evader_stay = 1.0;
  std::vector<double> prior(4, 0.0);
  prior[0] = 1.0;  // the evader at (1, 1)
  s.game.capture = 1.0;
  const std::vector<Cell> start{{1, 1}, {1, 2}};
  FlightGame game(s, std::make_unique<Always>(Action::kE), {0, 1}, prior, start);
  const Flown f = fly(game, start, 200);
  ASSERT_EQ(f.result.phase, FlightPhase::kRefused) << f.result.message;
  EXPECT_EQ(f.result.step, 1);
  EXPECT_NE(f.result.message.find("FlyTo (10.00, 505.00"), std::string::npos) << f.result.message;
  EXPECT_NE(f.result.message.find("geofence"), std::string::npos) << f.result.message;
  EXPECT_LT(f.max_east_m, 490.0);
}

TEST(FlightGame, RejectsBadSettings) {
  FlightSettings s;
  EXPECT_THROW(FlightGame(s, std::make_unique<Always>(Action::kStay), {0}), std::invalid_argument);
  s.altitude_m = -1;
  EXPECT_THROW(FlightGame(s, std::make_unique<Always>(Action::kStay), {0, 1}),
               std::invalid_argument);
  s.altitude_m = 10;
  EXPECT_THROW(FlightGame(s, nullptr, {0, 1}), std::invalid_argument);
  EXPECT_THROW(FlightGame(s, std::make_unique<Always>(Action::kStay), {0, 1}, {}, {{0, 1}, {1, 1}}),
               std::invalid_argument);
}

TEST(FlightArgs, ParsesAndRefusesFlags) {
  const FlightArgs a = parse_flight_args(
      {"--grid", "6", "--cell", "5", "--seed", "3", "--set", "beta=2"}, "L", true);
  EXPECT_EQ(a.settings.game.grid, 6);
  EXPECT_DOUBLE_EQ(a.settings.game.capture, 7.5);  // 1.5 cells by default
  EXPECT_EQ(a.settings.seed, 3u);
  EXPECT_EQ(a.scripts.policy_file, "L/greedy.lua");
  EXPECT_EQ(std::get<double>(a.scripts.overrides.at("beta")), 2.0);
  EXPECT_THROW(parse_flight_args({"--grid"}, "L", true), FlightUsageError);
  EXPECT_THROW(parse_flight_args({"--grid", "x"}, "L", true), FlightUsageError);
  EXPECT_THROW(parse_flight_args({"--grid", "1"}, "L", true), FlightUsageError);
  EXPECT_THROW(parse_flight_args({"--svg", "a.svg"}, "L", false), FlightUsageError);
  EXPECT_THROW(parse_flight_args({"--frob"}, "L", true), FlightUsageError);
  EXPECT_THROW(parse_flight_args({"--set", "=3"}, "L", true), FlightUsageError);
}

}  // namespace
}  // namespace fms::peg
