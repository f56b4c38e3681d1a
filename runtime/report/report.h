// Reports of a flight, as observers of the vehicle host and pure functions over what they
// recorded: the flight recorder (mode records, a decimated track, solve statistics, minimum
// separation), the per-mode text printer, the SVG picture, the text and JSON summary, and the
// telemetry writer (CSV or JSON lines). Everything here has bounded memory however long the
// host runs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <limits>
#include <map>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "host/host.h"
#include "profile/vehicle_profile.h"
#include "result/result.h"

namespace fms::report {

// Quantiles of a stream of non-negative samples in bounded memory: exact (nearest rank, as a
// sorted list would give) up to kExactSamples, then from a log-spaced histogram with 1 %
// relative resolution.
class Quantiles {
 public:
  static constexpr std::size_t kExactSamples = 1 << 16;
  void add(double v);
  double quantile(double q) const;  // 0 with no samples
  std::size_t count() const { return count_; }
  double max() const { return max_; }

 private:
  void fold();
  std::vector<double> exact_;
  std::vector<std::uint32_t> bins_;  // empty while exact
  std::size_t count_ = 0;
  double max_ = 0;
};

struct ModeRecord {
  std::uint32_t line = 0;
  std::string command;
  std::string source;  // the program it belongs to: the mission file, or a fragment's name
  double t_start = 0, t_end = -1;  // t_end < 0 while running
  std::string status = "running";
  double max_err_m = 0;
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();
};

struct TrackPoint {
  double t = 0;
  Eigen::Vector3d flown = Eigen::Vector3d::Zero(), reference = Eigen::Vector3d::Zero();
  double psi = 0;  // the flown heading, rad (0 north, pi/2 east)
};

// What one vehicle's flight left behind.
struct VehicleRecord {
  std::string name;
  std::deque<ModeRecord> modes;  // the latest kMaxModes
  std::size_t modes_dropped = 0;
  std::vector<TrackPoint> track;  // every track_stride-th tick, at most kMaxTrack points
  std::size_t track_stride = 1;
  std::size_t ticks = 0;
  std::string failsafe;  // the last failsafe's reason, if any
  // Where and when the last failsafe happened (true position), and its mission line.
  double failsafe_t_s = -1;
  Eigen::Vector3d failsafe_at = Eigen::Vector3d::Zero();
  std::uint32_t failsafe_line = 0;
  Quantiles solve_ms;
  int fallbacks = 0, deadline_misses = 0;
};

class FlightRecorder : public host::Observer {
 public:
  static constexpr std::size_t kMaxModes = 4096;
  static constexpr std::size_t kMaxTrack = 1 << 16;

  void on_event(const host::VehicleHost& host, std::size_t vehicle,
                const vm::Event& event) override;
  void on_tick(const host::TickSample& sample) override;
  void after_tick(const host::VehicleHost& host) override;

  const std::vector<VehicleRecord>& vehicles() const { return vehicles_; }
  // What the observer calls do, for a flight that no host flew: `fms plan` records the
  // reference flight (vm/reference_flight.h) so, its vehicle exactly on its reference, and
  // draws it with the same picture as a flight. `at` is where a failsafe struck.
  void record_event(std::size_t vehicle, const std::string& name, const vm::Event& event,
                    const Eigen::Vector3d& at);
  void record_track(std::size_t vehicle, double t, const Eigen::Vector3d& flown,
                    const Eigen::Vector3d& reference, double psi);
  // Forgets what vehicle `vehicle` flew (its name stays): the console starts each mission's
  // record afresh, so that its verdict judges that mission alone.
  void clear(std::size_t vehicle);
  // Closest approach between two vehicles' true positions; infinite with fewer than two.
  double min_separation_m() const { return min_separation_m_; }
  const Quantiles& sequencer_us() const { return sequencer_us_; }

 private:
  VehicleRecord& record(std::size_t vehicle);
  std::vector<VehicleRecord> vehicles_;
  double min_separation_m_ = std::numeric_limits<double>::infinity();
  Quantiles sequencer_us_;
};

// One line per mode as it starts and ends, per dynamic-mode event, and failsafes on stderr:
// what `fms fly` prints while flying. Vehicle names are prefixed ("[1] ") when several fly.
class EventPrinter : public host::Observer {
 public:
  EventPrinter(std::FILE* out, std::FILE* err, bool modes, bool failsafes, bool many)
      : out_(out), err_(err), modes_(modes), failsafes_(failsafes), many_(many) {}
  void on_event(const host::VehicleHost& host, std::size_t vehicle,
                const vm::Event& event) override;

 private:
  std::FILE* out_;
  std::FILE* err_;
  bool modes_, failsafes_, many_;
  std::vector<double> mode_start_;  // per vehicle, for "after X s"
};

// Telemetry: one record per vehicle per control tick.
struct TelemetryRecord {
  double t_s = 0.0;
  int vehicle = 0;
  model::State x = model::State::Zero();
  model::Input u = model::Input::Zero();
  Eigen::Vector4d reference = Eigen::Vector4d::Zero();  // x, y, z, psi
  double solve_ms = 0.0;
  int iterations = 0;
  std::string status;
};

enum class TelemetryFormat { kCsv, kJsonLines };
// .jsonl names JSON lines; anything else is CSV.
TelemetryFormat telemetry_format_for(const std::string& path);

// Writes records as CSV (header first) or JSON lines, one record per line.
class TelemetryWriter {
 public:
  TelemetryWriter(std::ostream& out, TelemetryFormat format);
  void write(const TelemetryRecord& r);

 private:
  std::ostream& out_;
  TelemetryFormat format_;
  bool header_written_ = false;
};

// The host's ticks as telemetry records (the true state, the input, y_d(t), the solve).
class TelemetryObserver : public host::Observer {
 public:
  TelemetryObserver(std::ostream& out, TelemetryFormat format) : writer_(out, format) {}
  void on_tick(const host::TickSample& sample) override;

 private:
  TelemetryWriter writer_;
};

// The telemetry an output option names (fms fly --log, fms bench nmpc --telemetry): its format
// by the name (telemetry_format_for), "-" for CSV on standard output; or an I/O error "cannot
// write PATH: REASON" when the file cannot be opened.
Result<std::unique_ptr<TelemetryObserver>> open_telemetry(const std::string& path);

// How a run ended, for the summary.
struct RunInfo {
  bool timed_out = false;
  bool commands_rejected = false;  // a scheduled dynamic command failed to compile
  double max_time_s = 0;
  double wall_s = 0;
  // Per vehicle: its sequencer finished with nothing left to do (the SVG's legend marks the
  // others "(failed)").
  std::vector<bool> finished;
};

// "landed" in the summary: the simulator reports ground contact (VehicleHost::on_ground), the
// vehicle is slower than kRestBelowMps, not crashed, and its last mode was a Land that
// completed. Height alone never counts: a vehicle hovering just above the ground is not landed.
inline constexpr double kRestBelowMps = 0.1;

// The JSON summary `fms fly --json` prints: {"completed", "outcome", "vehicles": [...],
// "min_separation_m", "flight_time_s", "wall_time_s", "realtime_factor",
// "vm_us_per_tick_median", "timed_out"}; docs/operator-guide.md lists the keys.
nlohmann::json summarise(const host::VehicleHost& host, const FlightRecorder& recorder,
                         const RunInfo& run);
// The text summary printed after the per-mode lines: per vehicle its outcome, both figures of
// the verdict and, when it deviated, why.
void print_summary(std::FILE* out, const nlohmann::json& summary, double max_time_s);

// The verdict on one vehicle's flight against its plan (docs/operator-guide.md, "The
// verdict"): the closest approach to each waypoint (every mode's goal; a mode cut short is not
// judged, and the path goes on from where it was cut) and the largest cross-track error,
// against the profile's pass_radius_m and cross_track_tolerance_m (path::judge_track):
// {"waypoints": [...], "max_cross_track_m", "worst_waypoint": {line, command, x, y, z, miss_m,
// t, tolerance_m, within} or null, "cross_track": {max_m, t, x, y, line, command, tolerance_m,
// within}, "deviated", "deviation": "waypoint (60, 10, -10) (line 7) missed by 7.4 m
// (tolerance 3 m)" and/or "cross-track ... during line 7 (tolerance 5 m)", or null}.
nlohmann::json judge_path(const VehicleRecord& record, const profile::VehicleProfile& profile);
// Both figures of a judge_path result in one line, for every flight: "worst waypoint miss
// 0.32 m at (0, 0, 0) (line 9), tolerance 3 m; worst cross-track 1.24 m at (38.1, 1.0) during
// line 5, tolerance 5 m".
std::string describe_path(const nlohmann::json& path);
// The outcome of one vehicle's flight, best first: "completed" (within both tolerances),
// "deviated" (its mission completed off its plan), "not finished" (still flying when the run
// stopped), "aborted", "failsafe" (a failsafe or a crash ended it; worse than deviating).
// The summary's own outcome is its vehicles' worst, or "rejected" (a scheduled command was
// rejected) when that is worse; `fms fly` exits 0 only on "completed".
const char* flight_outcome(bool completed, bool finished, bool failsafe, bool deviated);

// Where a vehicle's mission came from, for the pictures and the exports.
struct MissionSource {
  std::string file;       // the mission file as flown (the program's source name)
  bool imported = false;  // a QGroundControl .plan or QGC WPL file, translated into VCL
  profile::Home origin;   // where the mission's local frame lies on the Earth
  // How a picture names a mode's line: "item N" for an imported mission (whose line table holds
  // the file's mission items, QGroundControl's numbering), else
  // "L<line>"; a mode from another program than the file (`source` not empty and not the file)
  // is named by it, "--at 30 L1", or "failsafe" for the host's failsafe landing.
  std::string line_label(std::uint32_t line, const std::string& source = {}) const;
};
// Reads the file again: a .plan or .waypoints file is imported as `fms fly` loads it (its
// origin); anything else is the profile's home.
MissionSource describe_mission(const std::string& path, const profile::VehicleProfile& profile);

// What the pictures and exports know besides the recorder: the profile (geofence, floor and
// ceiling, home) and, per vehicle in order, where its mission came from.
struct FlightContext {
  bool has_profile = false;  // false: no geofence is drawn
  profile::VehicleProfile profile;
  std::vector<MissionSource> missions;
  // The picture's title begins with the command that made it ("fms plan" for a plan).
  std::string title = "fms fly";
  // The mission source of vehicle i (a default one, at the profile's home, past the end).
  MissionSource mission(std::size_t i) const;
};
FlightContext flight_context(const std::vector<std::string>& mission_files,
                             const profile::VehicleProfile& profile);

// Top view (north up) and altitude over time: reference dashed, flown path solid, time ticks
// and heading ticks along the track, mode goals labelled with their mission lines (item
// numbers for imported missions), the geofence, floor and ceiling, failsafe points with their
// reasons, and a legend (docs/operator-guide.md, "Read the SVG"). Labels are placed so that
// they neither overlap nor leave the picture. The title states the summary's outcome. "-" is
// standard output; a file that cannot be written is an I/O error "cannot write PATH: REASON".
Result<> write_svg(const std::string& path, const FlightRecorder& recorder,
                   const nlohmann::json& summary, const RunInfo& run,
                   const FlightContext& context = {});

// The flown tracks in WGS84 latitude/longitude, through each mission's origin (the profile's
// home, or an imported file's own; the local frame as mission exchange defines it,
// compiler/exchange/geodetic.h). Altitudes are metres: the origin's altitude (AMSL) plus the
// height above it.
//
// GeoJSON (RFC 7946): a FeatureCollection; per vehicle one LineString [lon, lat, alt] of the
// flown track (at most kGeoTrackHz points a second) with its times, a Point per mode goal, the
// failsafe point if there was one, and the end point ("landed" or "end"). docs/operator-guide.md
// lists the properties.
inline constexpr double kGeoTrackHz = 10.0;
nlohmann::json flight_geojson(const FlightRecorder& recorder, const nlohmann::json& summary,
                              const FlightContext& context);
// KML 2.2: a Document with a Folder per vehicle: a Placemark LineString of the track
// (altitudeMode absolute: metres above mean sea level) and the same points as the GeoJSON.
std::string flight_kml(const FlightRecorder& recorder, const nlohmann::json& summary,
                       const FlightContext& context);
// Both write "-" on standard output; a file that cannot be written is an I/O error "cannot
// write PATH: REASON".
Result<> write_geojson(const std::string& path, const FlightRecorder& recorder,
                       const nlohmann::json& summary, const FlightContext& context);
Result<> write_kml(const std::string& path, const FlightRecorder& recorder,
                   const nlohmann::json& summary, const FlightContext& context);

// Where fms fly's report goes: the pictures and exports ("" none, "-" standard output) and the
// summary, as --json on standard output or as text.
struct FlightOutputs {
  std::string svg, geojson, kml;
  bool json = false;
  std::FILE* text = stdout;  // the text summary and its "wrote FILE" lines
  double max_time_s = 0;     // the run's limit, which the text names when it was reached
};
// After a run: the summary (summarise), the pictures and exports `outputs` names (the profile's
// fence and home, each mission's items), then the summary as JSON or as text with a "wrote
// FILE" line per file written. The summary, or the first file that could not be written (and
// nothing printed).
Result<nlohmann::json> report_flight(const host::VehicleHost& host, const FlightRecorder& recorder,
                                     const RunInfo& run, const std::vector<std::string>& missions,
                                     const profile::VehicleProfile& profile,
                                     const FlightOutputs& outputs);

}  // namespace fms::report
