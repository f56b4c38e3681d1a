#include <cmath>
#include <cstdio>
#include <iterator>
#include <numbers>
#include <string>

#include "compiler/compiler.h"
#include "flight/mode.h"
#include "flight/track_metrics.h"
#include "report/report.h"
#include "report/svg_draw.h"

namespace fms::report {

namespace {

// A coordinate as a mission writes it: at most one decimal, no trailing ".0" ("60", "-10",
// "2.5").
std::string coord(double v) {
  return axis_label(v, 1);
}

std::string metres(double v, int decimals = 1) {
  return fixed(v, decimals);
}

// A tolerance as the profile gives it: "3", "0.25".
std::string tolerance(double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

constexpr const char* kOutcomes[] = {"completed",    "deviated", "rejected",
                                     "not finished", "aborted",  "failsafe"};

int outcome_rank(const std::string& outcome) {
  for (int r = 0; r < static_cast<int>(std::size(kOutcomes)); ++r) {
    if (outcome == kOutcomes[r]) return r;
  }
  return static_cast<int>(std::size(kOutcomes)) - 1;
}

// The program a vehicle's record counts as its mission: the one named as the vehicle is (fms
// fly names a vehicle after its mission file), else the first one it flew (a console's vehicle,
// "uav1", flies what was loaded before any fragment).
std::string mission_of(const VehicleRecord& v) {
  for (const ModeRecord& m : v.modes)
    if (m.source == v.name) return v.name;
  return v.modes.empty() ? std::string() : v.modes.front().source;
}

// How the summary names a mode's line: "line 9", "item 2" (an imported mission's line table
// holds its items), "fragment 1 at t=3 s, line 1" (another program than the vehicle's mission),
// as the per-mode lines do (compiler::line_label).
std::string label(const ModeRecord& m, const std::string& mission) {
  return compiler::line_label(m.source, m.line, mission);
}

}  // namespace

nlohmann::json judge_path(const VehicleRecord& v, const profile::VehicleProfile& profile) {
  std::vector<path::TrackSample> track;
  track.reserve(v.track.size());
  for (const TrackPoint& p : v.track) track.push_back({p.t, p.flown});
  std::vector<path::TrackWaypoint> waypoints;
  for (const ModeRecord& m : v.modes) {
    path::TrackWaypoint w{m.goal, m.t_start, m.t_end, m.command != "BankToTurn"};
    if (m.status == "preempted") {
      // Cut short (a replace-the-rest command, an abort): its waypoint was dropped, not missed,
      // and the path goes on from where the reference was when it was cut.
      w.judged = false;
      for (const TrackPoint& p : v.track) {
        if (p.t > m.t_end) break;
        if (p.t >= m.t_start) w.at = p.reference;
      }
    }
    waypoints.push_back(w);
  }
  const path::TrackMetrics metrics = path::track_metrics(track, waypoints);
  const std::string mission = mission_of(v);
  const path::TrackVerdict verdict = path::judge_track(metrics, waypoints, profile);
  nlohmann::json wps = nlohmann::json::array();
  for (std::size_t k = 0; k < v.modes.size(); ++k) {
    const double d = metrics.waypoints[k].closest_m;
    wps.push_back({{"line", v.modes[k].line},
                   {"label", label(v.modes[k], mission)},
                   {"command", v.modes[k].command},
                   {"x", v.modes[k].goal.x()},
                   {"y", v.modes[k].goal.y()},
                   {"z", v.modes[k].goal.z()},
                   {"closest_m", std::isfinite(d) ? nlohmann::json(d) : nlohmann::json(nullptr)},
                   {"judged", waypoints[k].judged}});
  }
  nlohmann::json worst = nullptr;
  std::string reasons;
  if (verdict.worst_waypoint) {
    const ModeRecord& m = v.modes[*verdict.worst_waypoint];
    worst = {{"line", m.line},
             {"label", label(m, mission)},
             {"command", m.command},
             {"x", m.goal.x()},
             {"y", m.goal.y()},
             {"z", m.goal.z()},
             {"miss_m", verdict.worst_miss_m},
             {"t", metrics.waypoints[*verdict.worst_waypoint].t},
             {"tolerance_m", verdict.waypoint_tolerance_m},
             {"within", !verdict.waypoint_missed}};
    if (verdict.waypoint_missed) {
      reasons = "waypoint (" + coord(m.goal.x()) + ", " + coord(m.goal.y()) + ", " +
                coord(m.goal.z()) + ") (" + label(m, mission) + ") missed by " +
                metres(verdict.worst_miss_m) + " m (tolerance " +
                tolerance(verdict.waypoint_tolerance_m) + " m)";
    }
  }
  // The mode running at the worst sample (none when no sample could be measured).
  const bool measured = metrics.cross_track_measured;
  const ModeRecord* during = measured ? &v.modes[metrics.max_cross_track_mode] : nullptr;
  const nlohmann::json cross = {
      {"max_m", metrics.max_cross_track_m},
      {"t", metrics.max_cross_track_t},
      {"x", metrics.max_cross_track_at.x()},
      {"y", metrics.max_cross_track_at.y()},
      {"line", during ? nlohmann::json(during->line) : nlohmann::json(nullptr)},
      {"label", during ? nlohmann::json(label(*during, mission)) : nlohmann::json(nullptr)},
      {"command", during ? nlohmann::json(during->command) : nlohmann::json(nullptr)},
      {"tolerance_m", verdict.cross_track_tolerance_m},
      {"within", !verdict.off_track}};
  if (verdict.off_track) {
    if (!reasons.empty()) reasons += "; ";
    reasons += "cross-track " + metres(metrics.max_cross_track_m) + " m at (" +
               metres(metrics.max_cross_track_at.x()) + ", " +
               metres(metrics.max_cross_track_at.y()) + ") during " + label(*during, mission) +
               " (tolerance " + tolerance(verdict.cross_track_tolerance_m) + " m)";
  }
  return {{"waypoints", wps},
          {"max_cross_track_m", metrics.max_cross_track_m},
          {"worst_waypoint", worst},
          {"cross_track", cross},
          {"deviated", verdict.deviated()},
          {"deviation", reasons.empty() ? nlohmann::json(nullptr) : nlohmann::json(reasons)}};
}

std::string describe_path(const nlohmann::json& path) {
  std::string text;
  const nlohmann::json& w = path["worst_waypoint"];
  if (w.is_null()) {
    text = "no waypoint judged";
  } else {
    text = "worst waypoint miss " + metres(w["miss_m"].get<double>(), 2) + " m at (" +
           coord(w["x"].get<double>()) + ", " + coord(w["y"].get<double>()) + ", " +
           coord(w["z"].get<double>()) + ") (" + w["label"].get<std::string>() + "), tolerance " +
           tolerance(w["tolerance_m"].get<double>()) + " m";
  }
  const nlohmann::json& c = path["cross_track"];
  text += "; worst cross-track " + metres(c["max_m"].get<double>(), 2) + " m";
  if (!c["line"].is_null()) {
    text += " at (" + metres(c["x"].get<double>()) + ", " + metres(c["y"].get<double>()) +
            ") during " + c["label"].get<std::string>();
  }
  text += ", tolerance " + tolerance(c["tolerance_m"].get<double>()) + " m";
  return text;
}

const char* flight_outcome(bool completed, bool finished, bool failsafe, bool deviated) {
  if (completed) return deviated ? "deviated" : "completed";
  if (failsafe) return "failsafe";
  return finished ? "aborted" : "not finished";
}

nlohmann::json summarise(const host::VehicleHost& host, const FlightRecorder& recorder,
                         const RunInfo& run) {
  bool all_completed = !run.timed_out && !run.commands_rejected;
  std::string worst_outcome = run.commands_rejected ? "rejected" : "completed";
  nlohmann::json jv = nlohmann::json::array();
  const std::vector<VehicleRecord>& records = recorder.vehicles();
  for (std::size_t i = 0; i < host.vehicle_count(); ++i) {
    static const VehicleRecord kNone;
    const VehicleRecord& v = i < records.size() ? records[i] : kNone;
    const vm::Sequencer* seq = host.sequencer(i);
    const bool crashed = host.crashed(i);
    const bool completed = seq && seq->completed() && !crashed;
    all_completed = all_completed && completed;
    const nlohmann::json path = judge_path(v, host.profile(i));
    const bool finished = i < run.finished.size() ? run.finished[i] : seq && seq->finished();
    const std::string outcome =
        flight_outcome(completed, finished, !v.failsafe.empty(), path["deviated"].get<bool>());
    if (outcome_rank(outcome) > outcome_rank(worst_outcome)) worst_outcome = outcome;
    nlohmann::json modes = nlohmann::json::array();
    const std::string mission = mission_of(v);
    for (const ModeRecord& m : v.modes) {
      modes.push_back({{"line", m.line},
                       {"label", label(m, mission)},
                       {"command", m.command},
                       {"t_start", m.t_start},
                       {"t_end", m.t_end < 0 ? nlohmann::json(nullptr) : nlohmann::json(m.t_end)},
                       {"status", m.status},
                       {"max_err_m", m.max_err_m}});
    }
    const model::State& x = host.true_state(i);
    // On the ground as the simulator says (contact), at rest, not crashed, after a completed
    // Land (report.h).
    const bool landed = host.on_ground(i) && !crashed &&
                        model::velocity_ned(x).norm() < kRestBelowMps && !v.modes.empty() &&
                        v.modes.back().command == "Land" && v.modes.back().status == "done";
    jv.push_back(
        {{"mission", host.name(i)},
         {"completed", completed},
         {"outcome", outcome},
         {"failsafe", v.failsafe.empty() ? nlohmann::json(nullptr) : nlohmann::json(v.failsafe)},
         {"deviation", outcome == "deviated" ? path["deviation"] : nlohmann::json(nullptr)},
         {"modes", modes},
         {"path", path},
         {"final",
          {{"x", x[model::kX]},
           {"y", x[model::kY]},
           {"z", x[model::kZ]},
           {"psi", x[model::kPsi]},
           {"landed", landed}}},
         {"tracker",
          {{"solve_ms_median", v.solve_ms.quantile(0.5)},
           {"solve_ms_p99", v.solve_ms.quantile(0.99)},
           {"fallbacks", v.fallbacks},
           {"deadline_misses", v.deadline_misses}}}});
  }
  const double flight_time = host.time_s();
  const double min_sep = recorder.min_separation_m();
  return {{"completed", all_completed},
          {"outcome", worst_outcome},
          {"vehicles", jv},
          {"min_separation_m",
           std::isfinite(min_sep) ? nlohmann::json(min_sep) : nlohmann::json(nullptr)},
          {"flight_time_s", flight_time},
          {"wall_time_s", run.wall_s},
          {"realtime_factor", run.wall_s > 0 ? flight_time / run.wall_s : 0.0},
          {"vm_us_per_tick_median", recorder.sequencer_us().quantile(0.5)},
          {"timed_out", run.timed_out}};
}

void print_summary(std::FILE* out, const nlohmann::json& summary, double max_time_s) {
  std::fprintf(out, "\n");
  const bool many = summary["vehicles"].size() > 1;
  for (const auto& v : summary["vehicles"]) {
    const auto& f = v["final"];
    const std::string outcome = v["outcome"].get<std::string>();
    const std::string said = outcome == "completed" || outcome == "deviated"
                                 ? outcome
                                 : "NOT completed (" + outcome + ")";
    std::fprintf(out,
                 "%s: %s; final (%s, %s, %s) m, heading %s deg%s; NMPC solve %.1f ms median, %.1f "
                 "ms p99, %d fallbacks\n",
                 v["mission"].get<std::string>().c_str(), said.c_str(),
                 fixed(f["x"].get<double>(), 2).c_str(), fixed(f["y"].get<double>(), 2).c_str(),
                 fixed(f["z"].get<double>(), 2).c_str(),
                 fixed(f["psi"].get<double>() * 180 / std::numbers::pi, 1).c_str(),
                 f["landed"].get<bool>() ? ", landed" : "",
                 v["tracker"]["solve_ms_median"].get<double>(),
                 v["tracker"]["solve_ms_p99"].get<double>(), v["tracker"]["fallbacks"].get<int>());
    std::fprintf(out, "  path: %s\n", describe_path(v["path"]).c_str());
    // The reason, on a line of its own; named by its mission when several fly.
    if (!v["deviation"].is_null())
      std::fprintf(out, "%s%sdeviated: %s\n", many ? v["mission"].get<std::string>().c_str() : "",
                   many ? ": " : "", v["deviation"].get<std::string>().c_str());
  }
  if (!summary["min_separation_m"].is_null()) {
    std::fprintf(out, "closest approach between vehicles: %.2f m\n",
                 summary["min_separation_m"].get<double>());
  }
  if (summary["timed_out"].get<bool>()) {
    std::fprintf(out, "stopped at the --max-time limit of %.0f s\n", max_time_s);
  }
  const double wall_s = summary["wall_time_s"].get<double>();
  const double flight_time = summary["flight_time_s"].get<double>();
  std::fprintf(
      out, "flew %.1f s in %.2f s wall time (%.1fx real time); sequencer %.2f us/tick (median)\n",
      flight_time, wall_s, wall_s > 0 ? flight_time / wall_s : 0.0,
      summary["vm_us_per_tick_median"].get<double>());
}

}  // namespace fms::report
