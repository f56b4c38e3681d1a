// Lua policies as Deciders: one sandboxed state per worker, reloaded with theta on configure.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <utility>
#include <variant>

#include "peg/script_policy.h"

#include "io/read_file.h"
#include "io/write_file.h"

namespace fms::peg {

namespace {

namespace fs = fms::script;

std::string read_text_file(const std::string& path) {
  Result<std::string> file = io::read_file(path);
  if (!file) throw std::runtime_error(file.error().text());  // "cannot read PATH: Is a directory"
  return std::move(*file);
}

nlohmann::json parse_json_text(const std::string& name, const std::string& text) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::invalid_argument(name + ": " + e.what());
  }
}

// A script from its text when the caller has it, else from its file.
fs::Source script_source(const std::string& file, const std::optional<std::string>& text) {
  if (text) return fs::Source{file, *text};
  Result<fs::Source> read = fs::read_source(file);
  if (!read) throw std::runtime_error(read.error().text());
  return std::move(*read);
}

// The game reports a script's failure by exception (ScriptError), whether it is found when
// the script loads or while it plays.
template <class T>
T loaded(Result<T> r) {
  if (!r) fs::ScriptError::raise(r.error());
  return std::move(*r);
}

std::string shortest(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

class ScriptDecider : public Decider {
 public:
  ScriptDecider(std::shared_ptr<const fs::Source> policy, fs::Params overrides,
                std::shared_ptr<const fs::Source> reward)
      : source_(std::move(policy)), overrides_(std::move(overrides)) {
    policy_ = loaded(fs::Policy::load(*source_, overrides_));
    if (reward) reward_ = loaded(fs::RewardScript::load(*reward));
  }
  void configure(const ParamSet& theta) override {
    if (theta.empty()) return;
    fs::Params p = overrides_;
    for (const auto& [k, v] : theta) p[k] = v;
    policy_ = loaded(fs::Policy::load(*source_, p));
  }
  void start() override { policy_->reset(); }
  Action decide(const PlannerView& view, const Uniform01& uniform) override {
    return policy_->act(view, uniform).action;
  }
  bool reward(int n, int t, std::span<double> out) override {
    if (!reward_) return false;
    const std::vector<double> w = reward_->weights(n, n, t);
    std::copy(w.begin(), w.end(), out.begin());
    return true;
  }

 private:
  std::shared_ptr<const fs::Source> source_;
  fs::Params overrides_;
  std::unique_ptr<fs::Policy> policy_;
  std::unique_ptr<fs::RewardScript> reward_;
};

}  // namespace

DeciderFactory script_factory(const ScriptSetup& setup) {
  auto policy =
      std::make_shared<const fs::Source>(script_source(setup.policy_file, setup.policy_text));
  loaded(fs::check_policy(*policy, setup.overrides));
  std::shared_ptr<const fs::Source> reward;
  if (!setup.reward_file.empty()) {
    reward =
        std::make_shared<const fs::Source>(script_source(setup.reward_file, setup.reward_text));
    loaded(fs::RewardScript::load(*reward))->weights(2, 2, 0);
  }
  return [policy, reward, overrides = setup.overrides] {
    return std::make_unique<ScriptDecider>(policy, overrides, reward);
  };
}

std::vector<double> script_prior(const ScriptSetup& setup, int n) {
  if (setup.prior_file.empty()) return {};
  const auto prior =
      loaded(fs::PriorScript::load(script_source(setup.prior_file, setup.prior_text)));
  const auto cells = static_cast<std::size_t>(n) * static_cast<std::size_t>(n);
  const std::vector<double> uniform(cells, 1.0 / static_cast<double>(cells));
  return prior->apply(uniform, n, n);
}

fs::Params read_param_file(const std::string& path) {
  return read_param_text(path, read_text_file(path));
}

fs::Params read_param_text(const std::string& name, const std::string& text) {
  parse_json_text(name, text);  // malformed JSON: the message names the file as before
  Result<fs::Params> params = fs::parse_params_json(text);
  if (!params) throw std::invalid_argument(name + ": " + params.error().text());
  return std::move(*params);
}

ParamSet start_point(const std::string& path) {
  ParamSet start;
  for (const auto& [k, v] : read_param_file(path))
    if (const double* d = std::get_if<double>(&v)) start[k] = *d;
  return start;
}

std::string param_file_game_differences(const std::string& path, const GameConfig& game) {
  return param_text_game_differences(path, read_text_file(path), game);
}

std::string param_text_game_differences(const std::string& name, const std::string& text,
                                        const GameConfig& game) {
  const nlohmann::json j = parse_json_text(name, text);
  if (!j.is_object() || !j.contains("game") || !j["game"].is_object()) return "";
  const nlohmann::json& g = j["game"];
  const auto recorded = [&](const char* key, double& value) {
    const auto it = g.find(key);
    if (it == g.end() || !it->is_number()) return false;
    value = it->get<double>();
    return true;
  };
  std::string out;
  const auto compare = [&](const std::string& what, double there, double here, const char* unit) {
    if (std::abs(there - here) <= 1e-12 * std::max(1.0, std::abs(here))) return;
    out += (out.empty() ? "" : ", ") + what + " " + shortest(there) + unit + " (here " +
           shortest(here) + unit + ")";
  };
  double v = 0.0;
  if (recorded("grid", v)) compare("--grid", v, game.grid, "");
  if (recorded("pursuers", v)) compare("--pursuers", v, game.pursuers, "");
  if (recorded("view", v)) compare("--view", v, game.view, "");
  double capture = 0.0, cell = 0.0;
  if (recorded("capture", capture) && recorded("cell", cell) && cell > 0.0 && game.cell > 0.0)
    compare("capture", capture / cell, game.capture / game.cell, " cells");
  if (recorded("evader_stay", v)) compare("--evader-stay", v, game.evader_stay, "");
  if (recorded("p_miss", v)) compare("--p-miss", v, game.p_miss, "");
  if (recorded("p_false", v)) compare("--p-false", v, game.p_false, "");
  return out;
}

void write_param_file(const std::string& path, const SearchResult& result,
                      const SearchSettings& settings, const GameConfig& game, int ranks,
                      int threads, const std::string& command) {
  const nlohmann::json file = {
      {"policy", "boltzmann.lua"},
      {"params", result.theta},
      {"value", result.value},
      {"evals", result.evals},
      {"algorithm", result.algorithm},
      {"seed", settings.seed},
      {"samples", settings.samples},
      {"horizon", settings.horizon},
      {"game",
       {{"grid", game.grid},
        {"cell", game.cell},
        {"pursuers", game.pursuers},
        {"view", game.view},
        {"capture", game.capture},
        {"evader_stay", game.evader_stay},
        {"p_miss", game.p_miss},
        {"p_false", game.p_false}}},
      {"heldout",
       {{"mean", result.heldout.mean()},
        {"std", result.heldout.std()},
        {"runs", result.heldout.runs}}},
      {"ranks", ranks},
      {"threads", threads},
      {"seconds", result.seconds},
      {"command", command},
  };
  // Through a temporary file renamed over `path` ("-": standard output).
  if (const Result<> w = io::write_file(path, file.dump(2) + "\n"); !w)
    throw std::runtime_error(w.error().text());
}

}  // namespace fms::peg
