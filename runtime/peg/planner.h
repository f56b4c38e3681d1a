// An online POMDP planner for the pursuers (issue 32; docs/peg.md, "The planner"): at every
// decision it chooses every pursuer's action jointly by rollout search in the belief MDP, whose
// state is the exact Bayes map. Each simulation plays the game forward by the game's own rules
// (rules.h: the sensor's readings, capture) and filter (filter.h: the EvaderMap update the game
// runs, with its evader model), the evader drawn from the map at each step to make the readings,
// a base policy acting on the simulated map; the joint actions are raced by successive halving
// on common scenarios. Deterministic for a seed and a simulation budget; a wall-time budget can
// cut a search short (then not replayable).
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "peg/filter.h"
#include "peg/grid.h"
#include "peg/rules.h"

namespace fms::peg {

struct PlannerSettings {
  int simulations = 500;  // rollouts per decision (all pursuers together); 0: the base policy
  double wall_ms = 0.0;   // > 0: stop the search after this much wall time too (not replayable)
  int depth = 0;          // steps a rollout plays before its terminal estimate; 0: grid / 2 + 2
  int candidates = 12;    // joint actions raced (the best by the base policy's score)
  // The base policy's score: the mass within capture + view_weight x the mass in view +
  // far_weight x the mass within far_radius views.
  double view_weight = 0.25, far_weight = 0.02;
  int far_radius = 2;
  friend bool operator==(const PlannerSettings&, const PlannerSettings&) = default;
};
// Throws std::invalid_argument naming the setting ("planner: simulations must be in 0..10^7").
void validate(const PlannerSettings& settings);

// What the last search did.
struct PlanStats {
  int simulations = 0;  // rollouts played
  int candidates = 0;   // joint actions raced
  int scenarios = 0;    // scenarios the chosen action was scored on
  double wall_ms = 0.0;
  double value = 0.0;  // the chosen action's estimated steps to capture (rollouts), or 0
};

class Planner {
 public:
  explicit Planner(const GameConfig& game);
  const GameConfig& game() const { return game_; }

  // The joint action for the decision at step t: `predicted` is p_e(x_e(t) | Z^{t-1}) (the map
  // the pursuers decide from), `pursuers` their cells at t-1, `seed` the scenarios' stream (the
  // caller's: the game hands a policy its decision draws). One offered action per pursuer.
  const std::vector<Action>& plan(std::span<const double> predicted, std::span<const Cell> pursuers,
                                  const PlannerSettings& settings, std::uint64_t seed);
  const PlanStats& stats() const { return stats_; }

  // The base policy (the rollouts' policy, and the planner with no simulations): the joint move
  // with the most score, score = the mass of `map` within the pursuers' capture squares +
  // view_weight x the mass within their views + far_weight x the mass within far_radius views
  // (the last plan's settings; each the union over the pursuers, so two pursuers covering the
  // same cells count them once); ties to the first in STAY, N, NE, ... order, pursuer 1's action
  // varying slowest. Beyond two pursuers, pursuer by pursuer given the others.
  void base_policy(std::span<const double> map, std::span<const Cell> from,
                   std::vector<Action>& out);
  // The score of the pursuers standing on `at` (the base policy's, above).
  double score(std::span<const double> map, std::span<const Cell> at);

 private:
  struct Candidate {
    std::vector<Action> actions;
    std::vector<Cell> cells;
    double score = 0.0, sum = 0.0;
    int runs = 0, rank = 0;
  };
  void prefix_sums(std::span<const double> map);
  double square_mass(Cell c, int r) const;
  double union_mass(std::span<const Cell> at, int r) const;
  double joint_score(std::span<const Cell> at) const;  // on the prefix sums
  void enumerate(std::span<const double> map, std::span<const Cell> from);
  void coordinate_best(std::span<const Cell> from, std::vector<Action>& out);
  double rollout(const Candidate& c, std::uint64_t seed, std::uint64_t scenario, int depth,
                 std::span<const double> predicted);
  double terminal(std::span<const double> map, std::span<const Cell> at) const;
  double capture_mass(std::span<const double> map, std::span<const Cell> at);

  GameConfig game_;
  int capture_r_ = 0;
  double view_weight_ = 0.25, far_weight_ = 0.02;
  int far_r_ = 2;  // the widest square around a pursuer that is all capture cells
  std::vector<double> prefix_;
  std::vector<Candidate> candidates_;
  std::vector<Action> chosen_, base_;
  std::vector<Cell> cells_, next_;
  std::vector<std::uint8_t> readings_, mask_;
  std::vector<double> draw_;
  std::vector<std::size_t> touched_;
  EvaderMap sim_;
  PlanStats stats_;
};

// The acting pursuer's action from the joint plan for this view (ctx.plan): the plan is made
// once per decision per thread and the other pursuers' calls at the same decision (same step,
// cells and map) reuse it. A new plan takes its seed from two draws of `uniform`. The game is
// the view's (decision_view sets it); a view without one (a dry run) plays the default game on
// its grid, view radius and evader model. Throws std::invalid_argument for bad settings or an
// inconsistent view.
Action plan_action(const PlannerView& view, const PlannerSettings& settings,
                   const std::function<double()>& uniform);
// The stats of this thread's last plan (plan_action).
PlanStats last_plan_stats();

}  // namespace fms::peg
