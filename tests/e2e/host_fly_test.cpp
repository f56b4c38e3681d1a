// End to end in-process: a mission from missions/ flown on the vehicle host with the NMPC,
// as `fms fly` flies it, and the same flight through the binary gives the same report.
#include <cstdio>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "compiler/loader/loader.h"
#include "host/host.h"
#include "report/report.h"

namespace {

const std::string kSource = FMS_SOURCE_DIR;
const std::string kFms = std::string(FMS_BINARY_DIR) + "/runtime/fms/fms";

// The report without the figures that depend on the machine's speed.
nlohmann::json flight_only(nlohmann::json j) {
  for (const char* k : {"wall_time_s", "realtime_factor", "vm_us_per_tick_median"}) j.erase(k);
  for (auto& v : j["vehicles"]) v.erase("tracker");
  return j;
}

TEST(HostFly, DemoInProcessMatchesTheBinary) {
  const std::string mission = kSource + "/missions/demo.vcl";
  const fms::profile::VehicleProfile profile;
  fms::loader::LoadedMission m =
      fms::loader::load_mission_file(mission, fms::loader::LoadOptions(profile));
  ASSERT_TRUE(m.ok) << m.error;
  fms::host::VehicleHost host;
  fms::host::VehicleSpec spec;
  spec.name = mission;
  spec.start = fms::loader::default_start(m.program);
  spec.program = std::move(m.program);
  host.add_vehicle(std::move(spec)).value();
  fms::report::FlightRecorder recorder;
  host.add_observer(&recorder);
  ASSERT_EQ(host.run({}), fms::host::RunEnd::kDone);
  fms::report::RunInfo run;
  run.max_time_s = 1800;
  const nlohmann::json in_process = fms::report::summarise(host, recorder, run);
  EXPECT_TRUE(in_process["completed"].get<bool>());
  EXPECT_TRUE(in_process["vehicles"][0]["final"]["landed"].get<bool>());

  FILE* p = popen((kFms + " fly " + mission + " --json 2>/dev/null").c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[4096];
  for (std::size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  ASSERT_EQ(pclose(p), 0);
  EXPECT_EQ(flight_only(nlohmann::json::parse(out)), flight_only(in_process));
}

}  // namespace
