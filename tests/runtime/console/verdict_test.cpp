// The console's status shows the verdict on a vehicle's mission once it is done: two vehicles
// fly the same mission with a pass-by corner on the real vehicle host, one with the default
// profile (completed), one whose profile allows 5 cm of cross-track error (the planned turn
// alone cuts its corner by most of a metre: deviated). In-process, as `fms repl` runs it.
#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>

#include "console/service.h"
#include "host/host.h"

namespace {

using nlohmann::json;

std::string mission(double east_m) {
  const std::string y = std::to_string(east_m), y2 = std::to_string(east_m + 20);
  return "TakeoffTo (0, " + y + ", -5) abs\n" + "FlyTo (20, " + y + ", -5) abs vel 4 mps passby\n" +
         "FlyTo (20, " + y2 + ", -5) abs\n" + "Land\n";
}

TEST(ConsoleVerdict, StatusJudgesAFinishedMissionAgainstItsProfile) {
  fms::host::VehicleHost host;
  fms::host::VehicleSpec plain, tight;
  plain.name = "plain";
  tight.name = "tight";
  tight.start = {0, 50};
  tight.profile.cross_track_tolerance_m = 0.05;
  host.add_vehicle(std::move(plain)).value();
  host.add_vehicle(std::move(tight)).value();
  fms::console::ServiceOptions so;
  so.speed = 0;  // as fast as it computes
  so.max_wait_s = 300;
  fms::console::HostService service(host, so);

  for (const auto& [name, east] : {std::pair{"plain", 0.0}, std::pair{"tight", 50.0}}) {
    const json loaded = service.call(
        {{"op", "load"}, {"vehicle", name}, {"file", "corner.vcl"}, {"vcl", mission(east)}});
    ASSERT_EQ(loaded["ok"], true) << loaded.dump();
    // Nothing flown yet: no verdict.
    EXPECT_FALSE(service.call({{"op", "status"}, {"vehicle", name}}).contains("verdict"));
    ASSERT_EQ(service.call({{"op", "run"}, {"vehicle", name}})["ok"], true);
  }
  // While it flies: no verdict either.
  const json flying = service.call({{"op", "status"}, {"vehicle", "plain"}});
  EXPECT_EQ(flying["state"], "running") << flying.dump();
  EXPECT_FALSE(flying.contains("verdict")) << flying.dump();

  for (const char* name : {"plain", "tight"}) {
    const json done = service.call({{"op", "wait"}, {"vehicle", name}, {"until", "done"}});
    ASSERT_EQ(done["ok"], true) << done.dump();
  }
  const json plain_status = service.call({{"op", "status"}, {"vehicle", "plain"}});
  ASSERT_TRUE(plain_status.contains("verdict")) << plain_status.dump();
  const json& pv = plain_status["verdict"];
  EXPECT_EQ(pv["outcome"], "completed") << pv.dump();
  EXPECT_TRUE(pv["deviation"].is_null());
  EXPECT_EQ(pv["worst_waypoint"]["line"], 2);  // the pass-by, passed about 1.3 m off
  EXPECT_TRUE(pv["cross_track"]["within"].get<bool>());
  const std::string plain_text = plain_status["text"];
  EXPECT_NE(plain_text.find("; verdict: completed: worst waypoint miss "), std::string::npos)
      << plain_text;
  EXPECT_NE(plain_text.find(", tolerance 5 m"), std::string::npos) << plain_text;

  const json tight_status = service.call({{"op", "status"}, {"vehicle", "tight"}});
  ASSERT_TRUE(tight_status.contains("verdict")) << tight_status.dump();
  const json& tv = tight_status["verdict"];
  EXPECT_EQ(tv["outcome"], "deviated") << tv.dump();
  EXPECT_FALSE(tv["cross_track"]["within"].get<bool>());
  EXPECT_DOUBLE_EQ(tv["cross_track"]["tolerance_m"].get<double>(), 0.05);
  ASSERT_TRUE(tv["deviation"].is_string()) << tv.dump();
  const std::string why = tv["deviation"];
  EXPECT_EQ(why.rfind("cross-track ", 0), 0u) << why;
  EXPECT_NE(why.find("(tolerance 0.05 m)"), std::string::npos) << why;
  const std::string tight_text = tight_status["text"];
  EXPECT_NE(tight_text.find("; verdict: deviated: " + why), std::string::npos) << tight_text;
}

}  // namespace
