// fms fly's report after a run: the summary, the pictures and exports, the text or the JSON.
#include <cstdio>

#include "io/write_file.h"
#include "report/report.h"

namespace fms::report {

Result<nlohmann::json> report_flight(const host::VehicleHost& host, const FlightRecorder& recorder,
                                     const RunInfo& run, const std::vector<std::string>& missions,
                                     const profile::VehicleProfile& profile,
                                     const FlightOutputs& outputs) {
  const nlohmann::json summary = summarise(host, recorder, run);
  // The pictures and exports: the profile's fence and home, and each mission's items.
  const FlightContext context = flight_context(missions, profile);
  if (!outputs.svg.empty())
    if (Result<> w = write_svg(outputs.svg, recorder, summary, run, context); !w)
      return fail(w.error());
  if (!outputs.geojson.empty())
    if (Result<> w = write_geojson(outputs.geojson, recorder, summary, context); !w)
      return fail(w.error());
  if (!outputs.kml.empty())
    if (Result<> w = write_kml(outputs.kml, recorder, summary, context); !w) return fail(w.error());
  if (outputs.json) {
    std::printf("%s\n", summary.dump(2).c_str());
  } else {
    print_summary(outputs.text, summary, outputs.max_time_s);
    for (const std::string* f : {&outputs.svg, &outputs.geojson, &outputs.kml})
      if (!f->empty() && !io::is_standard_output(*f))
        std::fprintf(outputs.text, "wrote %s\n", f->c_str());
  }
  return summary;
}

}  // namespace fms::report
