// The console's command service and console with the real vehicle host in this process: the
// refusals of issue 26 item 6 (a wait beyond a day, a field of the wrong JSON type, a spawn
// outside the fence or on another vehicle, a load with no mission, an empty fragment, the
// hint that named vclc's option), rtl and home, "did you mean", --json errors' text, the
// scripted quit with vehicles in the air, and the key file's line ends.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>
#include <sstream>
#include <string>

#include "console/console.h"
#include "console/service.h"
#include "host/host.h"
#include "link/key.h"

using nlohmann::json;

namespace {

struct World {
  explicit World(double speed = 0) {
    fms::host::VehicleSpec spec;
    spec.name = "uav1";
    host.add_vehicle(std::move(spec)).value();
    fms::console::ServiceOptions so;
    so.speed = speed;  // 0: as fast as it computes
    service = std::make_unique<fms::console::HostService>(host, so);
  }
  ~World() { service.reset(); }
  json call(json request) { return service->call(request); }
  json uav1(json request) {
    request["vehicle"] = "uav1";
    return service->call(request);
  }
  fms::host::VehicleHost host;
  std::unique_ptr<fms::console::HostService> service;
};

std::string error_of(const json& r) {
  return r.value("error", std::string());
}

}  // namespace

TEST(ConsoleService, WaitIsBoundedToADay) {
  World w;
  const json r = w.uav1({{"op", "wait"}, {"seconds", 1e300}});
  ASSERT_FALSE(r.value("ok", true)) << r.dump();
  EXPECT_NE(error_of(r).find("at most 86400 s (24 h)"), std::string::npos) << r.dump();
  EXPECT_NE(error_of(r).find("1e+300"), std::string::npos) << r.dump();
  EXPECT_FALSE(w.uav1({{"op", "wait"}, {"seconds", 86400.5}}).value("ok", true));
  const json ok = w.uav1({{"op", "wait"}, {"seconds", 0.5}});
  EXPECT_TRUE(ok.value("ok", false)) << ok.dump();
}

TEST(ConsoleService, AFieldOfTheWrongTypeIsNamed) {
  World w;
  json r = w.uav1({{"op", "wait"}, {"seconds", "ten"}});
  EXPECT_EQ(error_of(r), "wait: 'seconds' must be a number, not a string") << r.dump();
  r = w.call({{"op", "status"}, {"vehicle", 7}});
  EXPECT_EQ(error_of(r), "status: 'vehicle' must be a string, not a number") << r.dump();
  r = w.uav1({{"op", "load"}, {"vcl", json::array()}});
  EXPECT_EQ(error_of(r), "load: 'vcl' must be a string, not a array") << r.dump();
  r = w.call({{"op", "spawn"}, {"name", "b"}, {"at", "1,2"}});
  EXPECT_EQ(error_of(r), "spawn: 'at' must be an array, not a string") << r.dump();
  r = w.call({{"op", "vehicles"}, {"name", nullptr}});
  EXPECT_EQ(error_of(r), "vehicles: 'name' must be a string, not null") << r.dump();
  EXPECT_EQ(error_of(w.call({{"op", 3}})), "'op' must be a string, not a number");
}

TEST(ConsoleService, SpawnStaysInsideTheFenceAndClearOfOthers) {
  World w;
  json r = w.call({{"op", "spawn"}, {"name", "far"}, {"at", {1e308, 0.0}}});
  ASSERT_FALSE(r.value("ok", true)) << r.dump();
  EXPECT_NE(error_of(r).find("1e+308,0.0 is outside the geofence (north -500.0 to 500.0 m"),
            std::string::npos)
      << r.dump();
  EXPECT_FALSE(std::regex_search(error_of(r), std::regex("[0-9]{10}"))) << r.dump();
  r = w.call({{"op", "spawn"}, {"name", "edge"}, {"at", {0.0, -500.5}}});
  EXPECT_NE(error_of(r).find("outside the geofence"), std::string::npos) << r.dump();
  r = w.call({{"op", "spawn"}, {"name", "onto"}, {"at", {1.0, 1.0}}});
  EXPECT_EQ(error_of(r),
            "spawn: 1.0,1.0 is 1.4 m from uav1; a vehicle is spawned at least 3.0 m from the "
            "others")
      << r.dump();
  EXPECT_EQ(w.host.vehicle_count(), 1u);
  r = w.call({{"op", "spawn"}, {"name", "beside"}, {"at", {0.0, 3.5}}});
  EXPECT_TRUE(r.value("ok", false)) << r.dump();
  EXPECT_EQ(w.host.vehicle_count(), 2u);
}

TEST(ConsoleService, LoadWantsAMission) {
  World w;
  const json r = w.uav1({{"op", "load"}, {"file", "x.vcl"}});
  ASSERT_FALSE(r.value("ok", true)) << r.dump();
  EXPECT_NE(error_of(r).find("carries no mission"), std::string::npos) << r.dump();
  EXPECT_NE(error_of(w.uav1({{"op", "run"}})).find("nothing loaded"), std::string::npos);
}

TEST(ConsoleService, AnEmptyFragmentQueuesNothingAndSaysSo) {
  World w;
  for (const char* text : {";", " ; ;", "# only a comment"}) {
    const json r = w.uav1({{"op", "vcl"}, {"text", text}});
    ASSERT_FALSE(r.value("ok", true)) << text << ": " << r.dump();
    EXPECT_NE(error_of(r).find("uav1: nothing to queue"), std::string::npos) << r.dump();
  }
  EXPECT_FALSE(w.uav1({{"op", "replace"}, {"text", ";"}}).value("ok", true));
  const json r = w.uav1({{"op", "vcl"}, {"text", "TakeoffTo (0, 0, -3) rel;"}});
  EXPECT_TRUE(r.value("ok", false)) << r.dump();
}

TEST(ConsoleService, TheHintSaysWhatAppliesAtTheConsole) {
  World w;
  const json r = w.uav1({{"op", "insert"}, {"text", "Hover (0, 0, 0) rel 2 sec"}});
  ASSERT_FALSE(r.value("ok", true));
  EXPECT_EQ(error_of(r),
            "<insert>:1:1: the first flight command must be TakeoffTo, not Hover (the vehicle is "
            "on the ground: begin with TakeoffTo)");
  EXPECT_EQ(r["diagnostics_text"].get<std::string>().find("--airborne"), std::string::npos);
  EXPECT_EQ(r["diagnostics"][0]["message"].get<std::string>().find("--airborne"),
            std::string::npos);
}

TEST(ConsoleService, ReturnsToLaunchAndLands) {
  World w;
  json r = w.uav1({{"op", "home"}});
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  EXPECT_EQ(r["text"], "uav1: home N 0.0 E 0.0");
  EXPECT_NEAR(r["home"][0].get<double>(), 0.0, 0.01) << r.dump();
  EXPECT_NEAR(r["home"][1].get<double>(), 0.0, 0.01) << r.dump();
  EXPECT_NE(error_of(w.uav1({{"op", "rtl"}})).find("on the ground"), std::string::npos);
  r = w.call({{"op", "spawn"}, {"name", "b"}, {"at", {30.0, -20.0}}});
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  EXPECT_EQ(w.call({{"op", "home"}, {"vehicle", "b"}})["home"], json({30.0, -20.0}));
  r = w.uav1({{"op", "vcl"},
              {"text",
               "TakeoffTo (0, 0, -6) rel; FlyTo (15, 10, -6) abs stopover; "
               "Hover (0, 0, 0) rel 300 sec"}});
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  r = w.uav1({{"op", "wait"}, {"seconds", 25}});
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  ASSERT_EQ(r["mode"], "Hover") << r.dump();
  r = w.uav1({{"op", "rtl"}});
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  EXPECT_EQ(r["text"].get<std::string>().rfind(
                "uav1: returning home to N 0.0 E 0.0, then landing -- running FlyTo", 0),
            0u)
      << r.dump();
  r = w.uav1({{"op", "wait"}, {"until", "done"}});
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  const auto& p = r["position"];
  EXPECT_LT(std::hypot(p[0].get<double>(), p[1].get<double>()), 1.0) << r.dump();
  EXPECT_LT(r["altitude_m"].get<double>(), 0.3) << r.dump();
  EXPECT_EQ(r["state"], "idle") << r.dump();
}

TEST(ConsoleService, AParkedVehiclesAltitudeIsZeroNotMinusZero) {
  // The status JSON read "altitude_m":-0.0 for a vehicle on the ground (it wrote -z).
  World w;
  const json r = w.uav1({{"op", "status"}});
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  EXPECT_FALSE(std::signbit(r["altitude_m"].get<double>())) << r.dump();
  EXPECT_NE(r.dump().find("\"altitude_m\":0.0,"), std::string::npos) << r.dump();
}

namespace {

// A console over the in-process service, its output in memory.
struct Session {
  explicit Session(bool json_out = false) {
    out = ::open_memstream(&buf, &size);
    backend = fms::console::local_backend(*w.service);
    fms::console::ConsoleOptions o;
    o.json = json_out;
    o.keep_going = true;
    o.out = out;
    console = std::make_unique<fms::console::Console>(*backend, o);
  }
  ~Session() {
    console.reset();
    backend.reset();
    std::fclose(out);
    std::free(buf);
  }
  std::string run(const std::string& script) {
    std::istringstream in(script);
    status = console->run_script(in);
    std::fflush(out);
    const std::string text(buf, size);
    const std::string fresh = text.substr(seen);
    seen = text.size();
    return fresh;
  }
  World w;
  char* buf = nullptr;
  std::size_t size = 0, seen = 0;
  std::FILE* out = nullptr;
  std::unique_ptr<fms::console::Backend> backend;
  std::unique_ptr<fms::console::Console> console;
  int status = 0;
};

}  // namespace

TEST(ConsoleCommands, ATypoGetsADidYouMean) {
  Session s;
  EXPECT_EQ(s.run("stauts\n"),
            "error: unknown command 'stauts' (did you mean 'status'?) (help lists the commands)\n");
  EXPECT_EQ(s.run("lod x\n"),
            "error: unknown command 'lod' (did you mean 'load'?) (help lists the commands)\n");
  EXPECT_EQ(s.run("help waitt\n"),
            "error: no command 'waitt' (did you mean 'wait'?) (help lists them)\n");
  // Nothing near: no guess.
  EXPECT_EQ(s.run("frobnicate\n"),
            "error: unknown command 'frobnicate' (help lists the commands)\n");
}

TEST(ConsoleCommands, JsonErrorsCarryTheirText) {
  Session s(/*json_out=*/true);
  const json r = json::parse(s.run("wait 1e300\n"));
  EXPECT_FALSE(r["ok"].get<bool>());
  ASSERT_TRUE(r.contains("text")) << r.dump();
  EXPECT_EQ(r["text"], "error: " + r["error"].get<std::string>());
  const json u = json::parse(s.run("frobnicate\n"));
  EXPECT_EQ(u["text"], "error: unknown command 'frobnicate' (help lists the commands)");
}

TEST(ConsoleCommands, AScriptedQuitWithVehiclesInTheAirIsRefusedUnlessForced) {
  {
    Session s;  // one world at a time: the NMPC's solver is not for two threads at once
    EXPECT_EQ(s.run("quit\n"), "bye\n");  // on the ground: nothing to say
    EXPECT_TRUE(s.console->quit());
  }
  Session t;
  t.run("vcl TakeoffTo (0, 0, -5) rel; Hover (0, 0, 0) rel 100 sec\nwait 6\n");
  const std::string out = t.run("quit\n");
  EXPECT_EQ(out,
            "error: 1 vehicle is airborne (uav1); quitting stops the simulated world in this "
            "process: they are gone with it ('quit --force' quits anyway)\n");
  EXPECT_EQ(t.status, 1);
  EXPECT_FALSE(t.console->quit());
  EXPECT_EQ(t.run("quit now\n"), "error: usage: quit [--force]\n");
  EXPECT_EQ(t.run("quit --force\n"), "bye\n");
  EXPECT_TRUE(t.console->quit());
}

namespace {

std::string key_file(const std::string& content) {
  static int n = 0;
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("fms_key_" + std::to_string(::getpid()) + "_" + std::to_string(++n)))
                               .string();
  std::ofstream(path, std::ios::binary) << content;
  ::chmod(path.c_str(), 0600);
  return path;
}

std::string key_error(const std::string& content) {
  const std::string path = key_file(content);
  std::string why;
  try {
    fms::link::load_key(path);
  } catch (const fms::link::KeyError& e) {
    why = e.what();
  }
  std::filesystem::remove(path);
  return why;
}

}  // namespace

TEST(LinkKeyFile, AtMostOneNewlineAfterTheDigits) {
  const std::string hex = "000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f";
  EXPECT_EQ(key_error(hex), "");
  EXPECT_EQ(key_error(hex + "\n"), "");
  EXPECT_EQ(key_error(hex + "\r\n"), "");
  for (const char* end : {"\n\n", "\r\n\r\n", "\r", "\n\r\n", "\r\r\n"}) {
    const std::string why = key_error(hex + end);
    EXPECT_NE(why.find("key file must end with at most one newline (LF or CRLF)"),
              std::string::npos)
        << "ending " << json(end).dump() << ": " << why;
  }
}
