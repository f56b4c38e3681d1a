#include <cmath>
#include <numbers>

#include "flight/mode.h"
#include "flight/track_metrics.h"
#include "report/report.h"

namespace fms::report {

namespace {

// Per waypoint (each mode's goal) the closest approach, and the largest cross-track error.
nlohmann::json path_report(const VehicleRecord& v) {
  std::vector<path::TrackSample> track;
  track.reserve(v.track.size());
  for (const TrackPoint& p : v.track) track.push_back({p.t, p.flown});
  std::vector<path::TrackWaypoint> waypoints;
  for (const ModeRecord& m : v.modes)
    waypoints.push_back({m.goal, m.t_start, m.t_end, m.command != "BankToTurn"});
  const path::TrackMetrics metrics = path::track_metrics(track, waypoints);
  nlohmann::json wps = nlohmann::json::array();
  for (std::size_t k = 0; k < v.modes.size(); ++k) {
    const double d = metrics.waypoints[k].closest_m;
    wps.push_back({{"line", v.modes[k].line},
                   {"command", v.modes[k].command},
                   {"x", v.modes[k].goal.x()},
                   {"y", v.modes[k].goal.y()},
                   {"z", v.modes[k].goal.z()},
                   {"closest_m", std::isfinite(d) ? nlohmann::json(d) : nlohmann::json(nullptr)}});
  }
  return {{"waypoints", wps}, {"max_cross_track_m", metrics.max_cross_track_m}};
}

}  // namespace

nlohmann::json summarise(const host::VehicleHost& host, const FlightRecorder& recorder,
                         const RunInfo& run) {
  bool all_completed = !run.timed_out && !run.commands_rejected;
  nlohmann::json jv = nlohmann::json::array();
  const std::vector<VehicleRecord>& records = recorder.vehicles();
  for (std::size_t i = 0; i < host.vehicle_count(); ++i) {
    static const VehicleRecord kNone;
    const VehicleRecord& v = i < records.size() ? records[i] : kNone;
    const vm::Sequencer* seq = host.sequencer(i);
    const bool crashed = host.crashed(i);
    const bool completed = seq && seq->completed() && !crashed;
    all_completed = all_completed && completed;
    nlohmann::json modes = nlohmann::json::array();
    for (const ModeRecord& m : v.modes) {
      modes.push_back({{"line", m.line},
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
         {"failsafe", v.failsafe.empty() ? nlohmann::json(nullptr) : nlohmann::json(v.failsafe)},
         {"modes", modes},
         {"path", path_report(v)},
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
  for (const auto& v : summary["vehicles"]) {
    const auto& f = v["final"];
    std::fprintf(
        out,
        "%s: %s; final (%.2f, %.2f, %.2f) m, heading %.1f deg%s; NMPC solve %.1f ms "
        "median, %.1f ms p99, %d fallbacks\n",
        v["mission"].get<std::string>().c_str(),
        v["completed"].get<bool>() ? "completed" : "NOT completed", f["x"].get<double>(),
        f["y"].get<double>(), f["z"].get<double>(), f["psi"].get<double>() * 180 / std::numbers::pi,
        f["landed"].get<bool>() ? ", landed" : "", v["tracker"]["solve_ms_median"].get<double>(),
        v["tracker"]["solve_ms_p99"].get<double>(), v["tracker"]["fallbacks"].get<int>());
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
