// fms policy check FILE [--json] [--params FILE] [--kind policy|reward|prior]: loads a script
// in the sandbox, validates its API and dry-runs it on the probe context, exactly as a swap
// would. Without --kind, the kind is told from the table the script returns (act: policy,
// weight: reward, regions: prior). Exit 0 valid, 1 invalid (FILE:LINE: message), 2 usage or I/O.
#include <algorithm>
#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "compiler/compiler.h"
#include "fms/commands.h"
#include "script/script_host.h"

namespace fms {

namespace {

namespace fs = fms::script;

constexpr const char* kCheckDescription =
    "Loads FILE in the Lua sandbox, checks the script API and dry-runs it on the probe context "
    "(10x10 grid, uniform belief, pursuers at (1,1) and (10,10)), exactly as a swap would. Exit "
    "status: 0 valid, 1 invalid (FILE:LINE: message), 2 usage or I/O error.";

nlohmann::json params_json(const fs::Params& params) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [key, value] : params) {
    if (const double* d = std::get_if<double>(&value))
      j[key] = *d;
    else if (const bool* b = std::get_if<bool>(&value))
      j[key] = *b;
    else
      j[key] = std::get<std::string>(value);
  }
  return j;
}

std::string params_text(const fs::Params& params) {
  std::string out;
  for (const auto& [key, value] : params) {
    if (!out.empty()) out += ", ";
    out += key + "=";
    if (const double* d = std::get_if<double>(&value)) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%g", *d);
      out += buf;
    } else if (const bool* b = std::get_if<bool>(&value)) {
      out += *b ? "true" : "false";
    } else {
      out += "\"" + std::get<std::string>(value) + "\"";
    }
  }
  return out.empty() ? "(none)" : out;
}

struct Options {
  std::string file, params_file, kind;  // kind empty: detect it
  bool json = false;
};

// The kind whose entry function the returned table has. Each kind is loaded in a fresh sandbox
// (nothing is shared or sent); a kind is ruled out only by the loader's own complaint that its
// entry is nil, so a syntax error or a bad field of the one kind present is reported as such.
struct Detected {
  std::string kind;                  // empty when none or several
  std::vector<std::string> present;  // entries found
  std::optional<fms::Error> error;   // the loader's error when no entry decides
};

template <class T>
fms::Result<> loaded(const fms::Result<T>& r) {
  if (!r) return fms::Failure{r.error()};
  return {};
}

// The line of a script error (0: none).
unsigned line_of(const fms::Error& e) {
  return e.where ? e.where->line : 0;
}

Detected detect_kind(const fs::Source& source, const fs::Params& overrides) {
  struct Candidate {
    const char* kind;
    const char* entry;
    std::function<fms::Result<>()> load;
  };
  const Candidate candidates[] = {
      {"policy", "act", [&] { return loaded(fs::Policy::load(source, overrides)); }},
      {"reward", "weight", [&] { return loaded(fs::RewardScript::load(source, overrides)); }},
      {"prior", "regions", [&] { return loaded(fs::PriorScript::load(source, overrides)); }},
  };
  Detected d;
  std::vector<std::string> kinds, messages;
  for (const Candidate& c : candidates) {
    if (const fms::Result<> r = c.load()) {
      messages.emplace_back();
    } else {
      const std::string absent = std::string("needs a function '") + c.entry + "' (it is nil)";
      if (r.error().message.find(absent) != std::string::npos) continue;
      // Another complaint: about this kind's entry, or about the chunk itself (then every
      // kind fails alike, below).
      if (!d.error) d.error = r.error();
      messages.push_back(r.error().text());
    }
    kinds.push_back(c.kind);
    d.present.push_back(c.entry);
  }
  const bool chunk_error = kinds.size() == 3 && !messages[0].empty() &&
                           messages[0] == messages[1] && messages[1] == messages[2];
  if (chunk_error) {
    d.present.clear();
    return d;
  }
  if (kinds.size() == 1) d.kind = kinds[0];
  d.error.reset();
  return d;
}

int check(Options opt) {
  fs::Source source;
  fs::Params overrides;
  {
    fms::Result<fs::Source> read = fs::read_source(opt.file);
    fms::Result<fs::Params> params = fs::Params{};
    if (read && !opt.params_file.empty()) {
      const fms::Result<fs::Source> file = fs::read_source(opt.params_file);
      params = file ? fs::parse_params_json(file->text)
                    : fms::Result<fs::Params>(fms::Failure{file.error()});
    }
    const fms::Error* bad = !read ? &read.error() : !params ? &params.error() : nullptr;
    if (bad) {
      std::fprintf(stderr, "fms policy: %s\n", bad->text().c_str());
      return kExitUsage;
    }
    source = std::move(*read);
    overrides = std::move(*params);
  }

  bool detected = false;
  if (opt.kind.empty()) {
    const Detected d = detect_kind(source, overrides);
    if (d.kind.empty()) {
      std::string why;
      if (d.present.empty() && d.error) {
        why = opt.file + (line_of(*d.error) > 0 ? ":" + std::to_string(line_of(*d.error)) : "") +
              ": " + d.error->message;
      } else if (d.present.empty()) {
        why = opt.file +
              ": cannot tell the script's kind: the returned table has no function 'act' "
              "(policy), 'weight' (reward) or 'regions' (prior)";
      } else {
        std::string names;
        for (const std::string& e : d.present) names += (names.empty() ? "'" : ", '") + e + "'";
        why = opt.file + ": cannot tell the script's kind: the returned table has " + names +
              "; give --kind";
      }
      if (opt.json) {
        nlohmann::json out = {{"file", opt.file}, {"kind", nullptr}, {"valid", false}};
        out["error"] = {{"kind", d.error ? d.error->code : std::string("api")},
                        {"line", d.error ? line_of(*d.error) : 0},
                        {"message", d.error ? d.error->message : why},
                        {"text", why}};
        out["log"] = nlohmann::json::array();
        std::printf("%s\n", out.dump().c_str());
      } else {
        std::fprintf(stderr, "%s\n", why.c_str());
      }
      return kExitRejected;
    }
    opt.kind = d.kind;
    detected = true;
  }

  std::vector<std::string> log;
  fs::HostHooks hooks;
  hooks.log = [&log](std::string_view line) {
    if (log.size() < 100) log.emplace_back(line);
  };
  // The probe's fms.vcl text goes through the real compiler and its checks, as a dynamic-mode
  // fragment for a vehicle in flight at an unknown position; nothing is sent.
  hooks.vcl_check = [](std::string_view text) {
    fms::compiler::CompileOptions options;
    options.file_name = "fms.vcl";
    options.start.airborne = true;
    options.fragment = true;
    options.threads = 1;
    const fms::compiler::CompileResult r = fms::compiler::compile(text, options);
    for (const fms::compiler::Diagnostic& d : r.diagnostics) {
      if (d.severity != fms::compiler::Severity::kError) continue;
      throw std::runtime_error(std::to_string(d.line) + ":" + std::to_string(d.col) +
                               ": error: " + d.message);
    }
  };
  nlohmann::json out;
  out["file"] = opt.file;
  out["kind"] = opt.kind;
  out["kind_detected"] = detected;
  std::string summary;
  try {
    if (opt.kind == "policy") {
      fms::Result<fs::CheckResult> checked = fs::check_policy(source, overrides, {}, hooks);
      if (!checked) fs::ScriptError::raise(checked.error());
      const fs::CheckResult& r = *checked;
      const fs::Decision& d = r.probe_decision;
      out["name"] = r.name;
      out["params"] = params_json(r.params);
      nlohmann::json dist = nlohmann::json::object();
      for (int a = 0; a < fs::kActionCount; ++a)
        dist[std::string(fs::action_name(static_cast<fs::Action>(a)))] =
            d.distribution[static_cast<std::size_t>(a)];
      out["probe"] = {{"action", std::string(fs::action_name(d.action))},
                      {"sampled", d.sampled},
                      {"distribution", dist}};
      const long long upper = (r.stats.last_call_instructions + 1) * fs::kInstructionGranularity;
      out["act_instructions_below"] = upper;
      out["probe_vcl"] = r.probe_vcl;
      out["memory_bytes"] = r.stats.memory_bytes;
      out["peak_memory_bytes"] = r.stats.peak_memory_bytes;
      summary = "policy '" + r.name + "'\n  params: " + params_text(r.params) +
                "\n  probe decision: " + std::string(fs::action_name(d.action)) +
                (d.sampled ? " (sampled from a distribution)" : "") + "\n  probe act: fewer than " +
                std::to_string(upper) + " instructions; memory " +
                std::to_string(r.stats.memory_bytes) + " bytes (peak " +
                std::to_string(r.stats.peak_memory_bytes) + ")";
      for (const std::string& v : r.probe_vcl)
        summary += "\n  probe VCL (compiled and checked, not sent): " + v;
    } else if (opt.kind == "reward") {
      auto loaded_reward = fs::RewardScript::load(source, overrides, {}, hooks);
      if (!loaded_reward) fs::ScriptError::raise(loaded_reward.error());
      const auto& r = *loaded_reward;
      const std::vector<double> w = r->weights(10, 10, 0);
      double lo = w[0], hi = w[0];
      for (double v : w) lo = std::min(lo, v), hi = std::max(hi, v);
      out["name"] = r->name();
      out["probe"] = {{"min_weight", lo}, {"max_weight", hi}};
      summary = "reward '" + r->name() + "'\n  probe weights (10x10, t=0): " + std::to_string(lo) +
                " .. " + std::to_string(hi);
    } else {
      auto loaded_prior = fs::PriorScript::load(source, overrides, {}, hooks);
      if (!loaded_prior) fs::ScriptError::raise(loaded_prior.error());
      const auto& q = *loaded_prior;
      const std::vector<double> b = q->apply(fs::probe_view().belief, 10, 10);
      out["name"] = q->name();
      out["probe"] = {{"max_probability", *std::max_element(b.begin(), b.end())}};
      summary = "prior '" + q->name() + "'\n  probe belief (10x10 uniform) rescaled, max cell " +
                std::to_string(*std::max_element(b.begin(), b.end()));
    }
  } catch (const fs::ScriptError& e) {
    const std::string where = opt.file +
                              (e.line() > 0 ? ":" + std::to_string(e.line()) : std::string()) +
                              ": " + e.message();
    if (opt.json) {
      out["valid"] = false;
      out["error"] = {{"kind", fs::ScriptError::kind_name(e.kind())},
                      {"line", e.line()},
                      {"message", e.message()},
                      {"text", where}};
      out["log"] = log;
      std::printf("%s\n", out.dump().c_str());
    } else {
      for (const std::string& line : log)
        std::fprintf(stderr, "%s: log: %s\n", opt.file.c_str(), line.c_str());
      std::fprintf(stderr, "%s\n", where.c_str());
    }
    return kExitRejected;
  }
  if (opt.json) {
    out["valid"] = true;
    out["log"] = log;
    std::printf("%s\n", out.dump().c_str());
  } else {
    for (const std::string& line : log)
      std::printf("%s: log: %s\n", opt.file.c_str(), line.c_str());
    std::printf("%s: ok: %s\n", opt.file.c_str(), summary.c_str());
  }
  return kExitOk;
}

}  // namespace

Runner declare_policy(CLI::App& app) {
  app.require_subcommand(1);
  CLI::App* sub = app.add_subcommand("check", "check a Lua policy, reward or prior script");
  sub->footer(kCheckDescription);
  auto o = std::make_shared<Options>();
  sub->add_option("FILE", o->file, "the script")->required()->type_name("");
  sub->add_flag("--json", o->json, "one JSON object on standard output");
  sub->add_option("--params", o->params_file, "JSON object overriding the script's params defaults")
      ->type_name("FILE");
  sub->add_option("--kind", o->kind,
                  "what FILE is (default: told from the table it returns: a function 'act' makes "
                  "a policy, 'weight' a reward, 'regions' a prior)")
      ->type_name("policy|reward|prior")
      ->check(cli::one_of({"policy", "reward", "prior"}));
  return [o] { return check(*o); };
}

}  // namespace fms
