// Where each mission came from, for the pictures and the exports: an imported .plan or
// .waypoints file is translated again, exactly as the host's loader does, to learn its origin
// (its program's line table holds the file's mission items).

#include "compiler/exchange/exchange.h"
#include "io/read_file.h"
#include "report/report.h"

namespace fms::report {

namespace {

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

}  // namespace

std::string MissionSource::line_label(std::uint32_t line, const std::string& source) const {
  // A mode the mission did not bring: the host's failsafe landing, a dynamic command.
  if (!source.empty() && !file.empty() && source != file) {
    if (source == "<failsafe>") return "failsafe";
    return source + " L" + std::to_string(line);
  }
  // An imported mission's line table holds its items (compiler::numbers_items).
  if (imported) return "item " + std::to_string(line);
  return "L" + std::to_string(line);
}

MissionSource describe_mission(const std::string& path, const profile::VehicleProfile& profile) {
  MissionSource m;
  m.file = path;
  m.origin = profile.home;
  if (ends_with(path, ".vclb")) return m;  // bytecode: no items, the profile's frame
  const Result<std::string> file = io::read_file(path);
  if (!file) return m;
  const std::string& text = *file;
  const exchange::Format format = exchange::detect_format(path, text);
  if (format != exchange::Format::kPlan && format != exchange::Format::kWpl) return m;
  exchange::ImportOptions options;
  options.compile.file_name = path;
  options.compile.profile = profile;
  const exchange::ImportResult r = exchange::import_mission(text, options);
  m.imported = true;
  m.origin = r.origin;
  return m;
}

MissionSource FlightContext::mission(std::size_t i) const {
  if (i < missions.size()) return missions[i];
  MissionSource m;
  m.origin = profile.home;
  return m;
}

FlightContext flight_context(const std::vector<std::string>& mission_files,
                             const profile::VehicleProfile& profile) {
  FlightContext c;
  c.has_profile = true;
  c.profile = profile;
  for (const std::string& f : mission_files) c.missions.push_back(describe_mission(f, profile));
  return c;
}

}  // namespace fms::report
