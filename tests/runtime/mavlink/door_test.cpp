// The MAVLink door without sockets (runtime/mavlink/door.h): telemetry from a service's
// snapshot, commands into console requests, replies into COMMAND_ACK, events as STATUSTEXT.
// The service is a fake that records what it is asked and answers as the test says.
#include "mavlink/door.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>
#include <utility>

namespace fms::mavlink {
namespace {

using nlohmann::json;

struct FakeService : link::Service {
  json vehicle = {{"vehicle", "uav1"},
                  {"state", "running"},
                  {"mode", "FlyTo"},
                  {"position", {100.0, 0.0, -10.0}},
                  {"velocity", {2.0, 0.0, 0.5}},
                  {"altitude_m", 10.0},
                  {"heading_deg", 90.0},
                  {"t", 12.5},
                  {"failsafe", "none"},
                  {"failsafe_state", nullptr}};
  std::vector<json> requests;
  json answer = {{"ok", true}};
  json load_answer = {{"ok", true}};
  void handle(const json& request, link::Respond respond) override {
    requests.push_back(request);
    if (request["op"] == "home")
      respond({{"ok", true}, {"home", {0.0, 0.0}}});
    else if (request["op"] == "load")
      respond(load_answer);
    else
      respond(answer);
  }
  bool needs_authority(const std::string& op) const override {
    return op != "home" && op != "status";
  }
  json snapshot() override { return {{"kind", "status"}, {"vehicles", {vehicle}}}; }
  std::mutex events_mutex;  // take_events runs on a link server's thread
  std::vector<json> events;
  std::vector<json> take_events() override {
    std::lock_guard lock(events_mutex);
    return std::exchange(events, {});
  }
  link::FailsafeReport on_command_link_lost(const std::string&, double) override { return {}; }
  link::FailsafeReport on_failsafe_timeout() override { return {}; }
  std::vector<json> commands() const {
    std::vector<json> out;
    for (const json& r : requests)
      if (r["op"] != "home") out.push_back(r);
    return out;
  }
};

struct DoorTest : ::testing::Test {
  FakeService service;
  EndpointOptions options;
  std::vector<Frame> sent;
  std::unique_ptr<Door> door;
  double now = 100;

  void SetUp() override { make(); }
  void make() {
    door = std::make_unique<Door>(
        service, options,
        [this](std::vector<std::uint8_t> bytes) {
          Parser p;
          for (Frame& f : p.feed(bytes)) sent.push_back(std::move(f));
          ASSERT_EQ(p.stats().bad_crc, 0u);
        },
        nullptr);
  }
  std::vector<Frame> of(std::uint32_t id) const {
    std::vector<Frame> out;
    for (const Frame& f : sent)
      if (f.msgid == id) out.push_back(f);
    return out;
  }
  void tick() {
    door->tick(now);
    now += 0.1;
  }
  void send_command(std::uint16_t id, std::array<float, 7> p = {}, std::uint8_t target = 1) {
    CommandLong c;
    c.target_system = target;
    c.target_component = 1;
    c.command = id;
    c.param1 = p[0];
    c.param2 = p[1];
    c.param7 = p[6];
    send(c);
  }
  template <class T>
  void send(const T& m) {
    Parser parser;
    for (const Frame& f : parser.feed(encode(m, 0, 255, 190))) door->receive(f);
  }
  template <class T>
  std::vector<T> all() const {
    std::vector<T> out;
    for (const Frame& f : of(T::kId)) out.push_back(unpack<T>(f.payload));
    return out;
  }
  // A ground station's upload of `items` (seq in order), answered as the door requests them.
  void upload(const std::vector<MissionItemInt>& items) {
    MissionCount c;
    c.target_system = 1;
    c.target_component = 1;
    c.count = static_cast<std::uint16_t>(items.size());
    send(c);
    for (std::size_t k = 0; k < items.size(); ++k) {
      const auto requests = all<MissionRequestInt>();
      ASSERT_FALSE(requests.empty());
      ASSERT_EQ(requests.back().seq, k);
      MissionItemInt m = items[k];
      m.target_system = 1;
      m.target_component = 1;
      m.seq = static_cast<std::uint16_t>(k);
      send(m);
    }
    tick();  // the load's reply
  }
  static MissionItemInt item(std::uint16_t command, double north_deg, float z) {
    MissionItemInt m;
    m.command = command;
    m.frame = 3;  // MAV_FRAME_GLOBAL_RELATIVE_ALT
    m.autocontinue = 1;
    m.x = static_cast<std::int32_t>(std::lround((47.397742 + north_deg) * 1e7));
    m.y = 85455940;
    m.z = z;
    return m;
  }
  CommandAck last_ack() {
    tick();
    const std::vector<Frame> acks = of(CommandAck::kId);
    EXPECT_FALSE(acks.empty());
    return acks.empty() ? CommandAck{} : unpack<CommandAck>(acks.back().payload);
  }
  std::vector<std::string> texts() const {
    // Chunks of one text (the same non-zero id) are joined.
    std::vector<std::string> out;
    std::uint16_t last_id = 0;
    for (const Frame& f : of(StatusText::kId)) {
      const auto m = unpack<StatusText>(f.payload);
      const std::string text(m.text.data(), strnlen(m.text.data(), m.text.size()));
      if (m.id != 0 && m.id == last_id && m.chunk_seq > 0)
        out.back() += text;
      else
        out.push_back(text);
      last_id = m.id;
    }
    return out;
  }
};

TEST_F(DoorTest, HeartbeatSaysHelicopterArmedAuto) {
  tick();
  const std::vector<Frame> hb = of(Heartbeat::kId);
  ASSERT_EQ(hb.size(), 1u);
  EXPECT_EQ(hb[0].sysid, 1);
  EXPECT_EQ(hb[0].compid, kMavCompIdAutopilot1);
  const auto m = unpack<Heartbeat>(hb[0].payload);
  EXPECT_EQ(m.type, kMavTypeHelicopter);
  EXPECT_EQ(m.custom_mode, 1u);  // running
  EXPECT_TRUE(m.base_mode & kModeFlagSafetyArmed);
  EXPECT_TRUE(m.base_mode & kModeFlagAutoEnabled);
  EXPECT_EQ(m.system_status, static_cast<std::uint8_t>(MavState::kActive));
  // One a second: the next ticks within the second send none.
  for (int k = 0; k < 5; ++k) tick();
  EXPECT_EQ(of(Heartbeat::kId).size(), 1u);
  for (int k = 0; k < 6; ++k) tick();
  EXPECT_EQ(of(Heartbeat::kId).size(), 2u);
}

TEST_F(DoorTest, OnTheGroundIdleIsDisarmedStandby) {
  service.vehicle["state"] = "idle";
  service.vehicle["mode"] = "Hold";
  service.vehicle["altitude_m"] = 0.0;
  service.vehicle["position"] = {0.0, 0.0, 0.0};
  tick();
  const auto m = unpack<Heartbeat>(of(Heartbeat::kId).at(0).payload);
  EXPECT_FALSE(m.base_mode & kModeFlagSafetyArmed);
  EXPECT_EQ(m.system_status, static_cast<std::uint8_t>(MavState::kStandby));
  const auto s = unpack<ExtendedSysState>(of(ExtendedSysState::kId).at(0).payload);
  EXPECT_EQ(s.landed_state, static_cast<std::uint8_t>(MavLandedState::kOnGround));
}

TEST_F(DoorTest, PositionsThroughTheProfilesHome) {
  tick();
  const auto g = unpack<GlobalPositionInt>(of(GlobalPositionInt::kId).at(0).payload);
  // 100 m north of home: 100 / 111 200 m per degree of latitude near 47.4 deg.
  EXPECT_NEAR(g.lat * 1e-7, options.home.lat_deg + 100 / 111200.0, 2e-6);
  EXPECT_NEAR(g.lon * 1e-7, options.home.lon_deg, 1e-7);
  EXPECT_EQ(g.relative_alt, 10000);
  EXPECT_EQ(g.alt, static_cast<std::int32_t>(std::lround((options.home.alt_m + 10) * 1000)));
  EXPECT_EQ(g.vx, 200);
  EXPECT_EQ(g.vz, 50);
  EXPECT_EQ(g.hdg, 9000);
  EXPECT_EQ(g.time_boot_ms, 12500u);
  const auto l = unpack<LocalPositionNed>(of(LocalPositionNed::kId).at(0).payload);
  EXPECT_FLOAT_EQ(l.x, 100);
  EXPECT_FLOAT_EQ(l.z, -10);
  const auto h = unpack<VfrHud>(of(VfrHud::kId).at(0).payload);
  EXPECT_FLOAT_EQ(h.groundspeed, 2);
  EXPECT_FLOAT_EQ(h.climb, -0.5f);
  EXPECT_EQ(h.heading, 90);
  // The home position follows the service's `home` reply.
  tick();
  const auto home = unpack<HomePosition>(of(HomePosition::kId).at(0).payload);
  EXPECT_NEAR(home.latitude * 1e-7, options.home.lat_deg, 1e-7);
  EXPECT_EQ(home.altitude, static_cast<std::int32_t>(options.home.alt_m * 1000));
}

TEST_F(DoorTest, AttitudeFromTheStatusInRadians) {
  // No attitude in the status (a vehicle not ticked yet): no ATTITUDE.
  tick();
  EXPECT_TRUE(of(Attitude::kId).empty());
  service.vehicle["attitude_deg"] = {10.0, -5.0, 270.0};
  service.vehicle["rates_dps"] = {1.0, 2.0, -90.0};
  tick();
  const auto a = unpack<Attitude>(of(Attitude::kId).at(0).payload);
  constexpr double kRad = 3.14159265358979323846 / 180.0;
  EXPECT_FLOAT_EQ(a.roll, static_cast<float>(10 * kRad));
  EXPECT_FLOAT_EQ(a.pitch, static_cast<float>(-5 * kRad));
  EXPECT_FLOAT_EQ(a.yaw, static_cast<float>(-90 * kRad));  // in (-pi, pi], as MAVLink has it
  EXPECT_FLOAT_EQ(a.rollspeed, static_cast<float>(1 * kRad));
  EXPECT_FLOAT_EQ(a.yawspeed, static_cast<float>(-90 * kRad));
  EXPECT_EQ(a.time_boot_ms, 12500u);
}

TEST_F(DoorTest, LandBecomesTheConsolesLandAndIsAcknowledged) {
  tick();
  send_command(kCmdNavLand);
  ASSERT_EQ(service.commands().size(), 1u);
  EXPECT_EQ(service.commands()[0], (json{{"op", "land"}, {"vehicle", "uav1"}}));
  const CommandAck a = last_ack();
  EXPECT_EQ(a.command, kCmdNavLand);
  EXPECT_EQ(a.result, static_cast<std::uint8_t>(MavResult::kAccepted));
  EXPECT_EQ(a.target_system, 255);
  EXPECT_EQ(a.target_component, 190);
}

TEST_F(DoorTest, EachCommandMapsOntoItsRequest) {
  tick();
  send_command(kCmdNavReturnToLaunch);
  send_command(kCmdMissionStart);
  send_command(kCmdDoPauseContinue, {0});
  send_command(kCmdDoPauseContinue, {1});
  send_command(kCmdNavTakeoff, {0, 0, 0, 0, 0, 0, 12});
  const std::vector<json> c = service.commands();
  ASSERT_EQ(c.size(), 5u);
  EXPECT_EQ(c[0]["op"], "rtl");
  EXPECT_EQ(c[1]["op"], "run");
  EXPECT_EQ(c[2]["op"], "pause");
  EXPECT_EQ(c[3]["op"], "resume");
  EXPECT_EQ(
      c[4],
      (json{{"op", "vcl"}, {"vehicle", "uav1"}, {"text", "TakeoffTo (100.00, 0.00, -12.00) abs"}}));
}

TEST_F(DoorTest, UnsupportedCommandIsAnsweredUnsupported) {
  tick();
  send_command(176);  // DO_SET_MODE
  EXPECT_TRUE(service.commands().empty());
  const CommandAck a = last_ack();
  EXPECT_EQ(a.command, 176);
  EXPECT_EQ(a.result, static_cast<std::uint8_t>(MavResult::kUnsupported));
}

TEST_F(DoorTest, ARefusalIsDeniedWithTheServicesReason) {
  service.answer = {{"ok", false}, {"error", "uav1: on the ground already"}};
  tick();
  send_command(kCmdNavLand);
  EXPECT_EQ(last_ack().result, static_cast<std::uint8_t>(MavResult::kDenied));
  ASSERT_FALSE(texts().empty());
  EXPECT_EQ(texts().back(), "NAV_LAND refused: uav1: on the ground already");
}

TEST_F(DoorTest, BadParametersAreDeniedWithoutARequest) {
  tick();
  send_command(kCmdDoPauseContinue, {2});
  send_command(kCmdNavTakeoff, {0, 0, 0, 0, 0, 0, -3});
  EXPECT_TRUE(service.commands().empty());
  EXPECT_EQ(last_ack().result, static_cast<std::uint8_t>(MavResult::kDenied));
  EXPECT_EQ(of(CommandAck::kId).size(), 2u);
}

TEST_F(DoorTest, AnotherCommanderMeansNotInControl) {
  options.commander_elsewhere = [] { return std::string("link 7 commands"); };
  make();
  tick();
  send_command(kCmdNavLand);
  EXPECT_TRUE(service.commands().empty());
  EXPECT_EQ(last_ack().result, static_cast<std::uint8_t>(MavResult::kNotInControl));
  ASSERT_FALSE(texts().empty());
  EXPECT_EQ(texts().back(),
            "uav1: NAV_LAND refused: link 7 commands (it must release command authority)");
}

TEST_F(DoorTest, DisarmInTheAirIsDeniedArmOnTheGroundAccepted) {
  tick();
  send_command(kCmdComponentArmDisarm, {0});
  EXPECT_EQ(last_ack().result, static_cast<std::uint8_t>(MavResult::kDenied));
  service.vehicle["state"] = "idle";
  service.vehicle["altitude_m"] = 0.0;
  for (int k = 0; k < 11; ++k) tick();  // landed: disarmed, as a vehicle disarms after landing
  EXPECT_FALSE(unpack<Heartbeat>(of(Heartbeat::kId).back().payload).base_mode &
               kModeFlagSafetyArmed);
  send_command(kCmdComponentArmDisarm, {1});
  EXPECT_EQ(last_ack().result, static_cast<std::uint8_t>(MavResult::kAccepted));
  for (int k = 0; k < 11; ++k) tick();
  const auto m = unpack<Heartbeat>(of(Heartbeat::kId).back().payload);
  EXPECT_TRUE(m.base_mode & kModeFlagSafetyArmed);
  EXPECT_TRUE(service.commands().empty());
}

TEST_F(DoorTest, OtherSystemsAndSignedFramesAreNotObeyed) {
  tick();
  send_command(kCmdNavLand, {}, 9);  // system 9: not ours
  EXPECT_TRUE(service.commands().empty());
  CommandLong c;
  c.target_system = 1;
  c.command = kCmdNavLand;
  Frame f;
  f.msgid = CommandLong::kId;
  f.incompat_flags = kIncompatSigned;
  f.payload = pack(c);
  door->receive(f);
  EXPECT_TRUE(service.commands().empty());
  EndpointStats s;
  door->add_to(s);
  EXPECT_EQ(s.refused_signed, 1u);
  EXPECT_EQ(s.ignored_other, 1u);
}

TEST_F(DoorTest, ChangesBecomeStatusTexts) {
  tick();
  service.vehicle["mode"] = "Land";
  tick();
  service.vehicle["failsafe"] = "wind";
  service.vehicle["failsafe_state"] = {{"name", "wind"}, {"why", "the wind is 14.2 m/s"}};
  tick();
  service.vehicle["state"] = "idle";
  service.vehicle["verdict"] = {{"text", "failsafe: landed"}};
  tick();
  const std::vector<std::string> t = texts();
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t[0], "uav1: mode Land");
  EXPECT_EQ(t[1], "uav1: failsafe wind: the wind is 14.2 m/s");
  EXPECT_EQ(t[2], "uav1: idle");
  EXPECT_EQ(t[3], "uav1: mission over: failsafe: landed");
  const auto critical = unpack<StatusText>(of(StatusText::kId)[1].payload);
  EXPECT_EQ(critical.severity, static_cast<std::uint8_t>(MavSeverity::kCritical));
}

TEST_F(DoorTest, LongStatusTextIsChunked) {
  service.answer = {{"ok", false}, {"error", std::string(70, 'x')}};
  tick();
  send_command(kCmdNavLand);
  tick();
  const std::vector<Frame> f = of(StatusText::kId);
  ASSERT_EQ(f.size(), 2u);
  const auto a = unpack<StatusText>(f[0].payload), b = unpack<StatusText>(f[1].payload);
  EXPECT_NE(a.id, 0);
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.chunk_seq, 0);
  EXPECT_EQ(b.chunk_seq, 1);
  EXPECT_EQ(std::string(a.text.data(), 50) + std::string(b.text.data()),
            "NAV_LAND refused: " + std::string(70, 'x'));
}

TEST_F(DoorTest, AnUploadIsTheConsolesLoadOfAPlanAndDownloadsAsItExports) {
  options.home = {47.397742, 8.545594, 488};
  make();
  service.vehicle["state"] = "idle";
  service.vehicle["altitude_m"] = 0.0;
  service.vehicle["position"] = {0.0, 0.0, 0.0};
  tick();
  upload({item(22, 0, 10), item(16, 0.0002, 10), item(21, 0.0002, 0)});
  const std::vector<json> loads = [&] {
    std::vector<json> out;
    for (const json& r : service.requests)
      if (r["op"] == "load") out.push_back(r);
    return out;
  }();
  ASSERT_EQ(loads.size(), 1u);
  EXPECT_EQ(loads[0]["vehicle"], "uav1");
  EXPECT_EQ(loads[0]["file"], "uav1-mavlink.plan");
  const json plan = json::parse(loads[0]["vcl"].get<std::string>());
  ASSERT_EQ(plan["mission"]["items"].size(), 3u);
  EXPECT_EQ(plan["mission"]["items"][1]["command"], 16);
  const auto acks = all<MissionAck>();
  ASSERT_EQ(acks.size(), 1u);
  EXPECT_EQ(acks[0].type, static_cast<std::uint8_t>(MavMissionResult::kAccepted));
  EXPECT_EQ(acks[0].target_system, 255);
  EXPECT_EQ(texts().back(), "uav1: mission of 3 items loaded; MISSION_START flies it");
  // The download is what `vclc --emit plan` writes for the loaded mission: takeoff, the
  // cruise speed (DO_CHANGE_SPEED), waypoint, land, at the uploaded places (to 1e-7 deg).
  MissionRequestList list;
  list.target_system = 1;
  send(list);
  ASSERT_EQ(all<MissionCount>().size(), 1u);
  const std::uint16_t n = all<MissionCount>()[0].count;
  ASSERT_EQ(n, 4);
  for (std::uint16_t k = 0; k < n; ++k) {
    MissionRequestInt r;
    r.target_system = 1;
    r.seq = k;
    send(r);
  }
  const auto items = all<MissionItemInt>();
  ASSERT_EQ(items.size(), 4u);
  EXPECT_EQ(items[0].command, 22);
  EXPECT_EQ(items[1].command, 178);
  EXPECT_EQ(items[2].command, 16);
  EXPECT_EQ(items[3].command, 21);
  EXPECT_NEAR(items[2].x, item(16, 0.0002, 10).x, 1);
  EXPECT_EQ(items[2].y, 85455940);
  EXPECT_FLOAT_EQ(items[2].z, 10);
  EXPECT_NEAR(items[3].x, item(16, 0.0002, 10).x, 1);
}

TEST_F(DoorTest, ARefusedUploadAnswersTheResultOfItsItemAndSaysWhy) {
  tick();
  service.load_answer = {
      {"ok", false},
      {"error", "uav1-mavlink.plan: item 2 (command 16): error: latitude 95 ..."},
      {"diagnostics",
       {{{"severity", "warning"}, {"message", "the takeoff yaw is ignored"}, {"item", 1}},
        {{"severity", "error"},
         {"message", "latitude 95, longitude 8 is not a position on the Earth"},
         {"item", 2}}}}};
  upload({item(22, 0, 10), item(16, 47.6, 10)});
  const auto acks = all<MissionAck>();
  ASSERT_EQ(acks.size(), 1u);
  EXPECT_EQ(acks[0].type, static_cast<std::uint8_t>(MavMissionResult::kInvalidParam5X));
  EXPECT_EQ(texts().back(),
            "uav1: mission refused (MAV_MISSION_INVALID_PARAM5_X): item 1 (NAV_WAYPOINT): "
            "latitude 95, longitude 8 is not a position on the Earth");
  // Nothing to download: the refused upload changed nothing.
  MissionRequestList list;
  list.target_system = 1;
  send(list);
  EXPECT_EQ(all<MissionCount>().at(0).count, 0);
}

TEST_F(DoorTest, AnUploadNeedsCommandAuthority) {
  options.commander_elsewhere = [] { return std::string("link 7 commands"); };
  make();
  tick();
  MissionCount c;
  c.target_system = 1;
  c.count = 2;
  send(c);
  EXPECT_TRUE(all<MissionRequestInt>().empty());
  ASSERT_EQ(all<MissionAck>().size(), 1u);
  EXPECT_EQ(all<MissionAck>()[0].type, static_cast<std::uint8_t>(MavMissionResult::kDenied));
  EXPECT_EQ(texts().back(),
            "uav1: mission upload refused: link 7 commands (it must release command authority)");
}

TEST_F(DoorTest, TheFlownUploadIsReportedItemByItem) {
  tick();
  upload({item(22, 0, 10), item(16, 0.0002, 10), item(21, 0.0002, 0)});
  send_command(kCmdMissionStart);
  EXPECT_EQ(last_ack().result, static_cast<std::uint8_t>(MavResult::kAccepted));
  auto at_item = [&](int n) {
    service.vehicle["line"] = n;
    service.vehicle["text"] =
        "uav1: running FlyTo (FlyTo item " + std::to_string(n) + ", 40%), N 0.00 ...";
  };
  at_item(1);
  for (int k = 0; k < 11; ++k) tick();
  EXPECT_EQ(all<MissionCurrent>().back().seq, 0);
  EXPECT_EQ(all<MissionCurrent>().back().total, 3);
  EXPECT_EQ(all<MissionCurrent>().back().mission_state,
            static_cast<std::uint8_t>(MissionState::kActive));
  EXPECT_TRUE(all<MissionItemReached>().empty());
  // A dynamic fragment's line is not an item: nothing changes.
  service.vehicle["line"] = 2;
  service.vehicle["text"] = "uav1: running Land (Land line 2, 10%), N 0.00 ...";
  tick();
  EXPECT_EQ(all<MissionCurrent>().back().seq, 0);
  EXPECT_TRUE(all<MissionItemReached>().empty());
  at_item(3);  // item 1 was short: it fell between two snapshots
  tick();
  EXPECT_EQ(all<MissionCurrent>().back().seq, 2);  // at once on the change
  ASSERT_EQ(all<MissionItemReached>().size(), 2u);
  EXPECT_EQ(all<MissionItemReached>()[0].seq, 0);
  EXPECT_EQ(all<MissionItemReached>()[1].seq, 1);
  service.vehicle["state"] = "idle";
  tick();
  ASSERT_EQ(all<MissionItemReached>().size(), 3u);
  EXPECT_EQ(all<MissionItemReached>()[2].seq, 2);
  EXPECT_EQ(all<MissionCurrent>().back().seq, 3);  // on the last item, seq == total
  EXPECT_EQ(all<MissionCurrent>().back().mission_state,
            static_cast<std::uint8_t>(MissionState::kComplete));
  for (int k = 0; k < 11; ++k) tick();
  EXPECT_EQ(all<MissionItemReached>().size(), 3u);  // once
}

TEST_F(DoorTest, AClearedMissionIsNotStarted) {
  tick();
  upload({item(22, 0, 10)});
  MissionClearAll c;
  c.target_system = 1;
  send(c);
  EXPECT_EQ(all<MissionAck>().back().type, static_cast<std::uint8_t>(MavMissionResult::kAccepted));
  send_command(kCmdMissionStart);
  EXPECT_EQ(last_ack().result, static_cast<std::uint8_t>(MavResult::kDenied));
  EXPECT_EQ(texts().back(),
            "uav1: MISSION_START refused: no mission: it was cleared (MISSION_CLEAR_ALL)");
  for (const json& r : service.commands()) EXPECT_NE(r["op"], "run");
}

TEST_F(DoorTest, SetMessageIntervalSetsAStreamsRate) {
  tick();
  const std::size_t before = of(GlobalPositionInt::kId).size();
  send_command(kCmdSetMessageInterval, {GlobalPositionInt::kId, 1e6});  // 1 Hz
  EXPECT_EQ(last_ack().result, static_cast<std::uint8_t>(MavResult::kAccepted));
  for (int k = 0; k < 20; ++k) tick();  // 2 s more
  const std::size_t at_1hz = of(GlobalPositionInt::kId).size() - before;
  EXPECT_GE(at_1hz, 2u);
  EXPECT_LE(at_1hz, 3u);
  send_command(kCmdSetMessageInterval, {GlobalPositionInt::kId, -1});  // off
  tick();
  const std::size_t off = of(GlobalPositionInt::kId).size();
  for (int k = 0; k < 20; ++k) tick();
  EXPECT_EQ(of(GlobalPositionInt::kId).size(), off);
  send_command(kCmdRequestMessage, {GlobalPositionInt::kId});  // once, even when off
  tick();
  EXPECT_EQ(of(GlobalPositionInt::kId).size(), off + 1);
  for (int k = 0; k < 20; ++k) tick();
  EXPECT_EQ(of(GlobalPositionInt::kId).size(), off + 1);
  send_command(kCmdSetMessageInterval, {GlobalPositionInt::kId, 0});  // the default, 5 Hz
  for (int k = 0; k < 10; ++k) tick();
  EXPECT_GE(of(GlobalPositionInt::kId).size(), off + 5);
  send_command(kCmdSetMessageInterval, {12345, 1e6});
  EXPECT_EQ(last_ack().result, static_cast<std::uint8_t>(MavResult::kDenied));
  EXPECT_EQ(texts().back(),
            "uav1: SET_MESSAGE_INTERVAL refused: param1: message 12345 is not one this vehicle "
            "streams");
  EXPECT_TRUE(service.commands().empty());
}

// With the link server's authority (EndpointOptions::authority): a ground station is a party,
// takes command when nobody commands, is refused while another party commands, and the
// server's notices and the service's events become STATUSTEXT (the snapshot's diffs do not).
TEST_F(DoorTest, AGroundStationIsAPartyOfTheOneCommandAuthority) {
  link::ServerOptions so;
  so.key.fill(7);
  link::Server server(service, so);
  options.authority = &server;
  make();
  // The notices arrive on the server's thread; the door says them at its next tick.
  auto said = [&](const std::string& t) {
    const std::vector<std::string> all = texts();
    return std::find(all.begin(), all.end(), t) != all.end();
  };
  tick();
  send_command(kCmdNavLand);
  EXPECT_EQ(last_ack().result, static_cast<std::uint8_t>(MavResult::kAccepted));
  EXPECT_EQ(server.commander(), "mavlink 255/190");
  // Another door takes over: the ground station is refused, told who commands.
  const std::uint32_t station = server.open_party("station session 1");
  server.take(station);
  send_command(kCmdNavReturnToLaunch);
  EXPECT_EQ(last_ack().result, static_cast<std::uint8_t>(MavResult::kNotInControl));
  EXPECT_TRUE(
      said("uav1: NAV_RETURN_TO_LAUNCH refused: station session 1 commands (it must release "
           "command authority)"));
  server.release(station);
  {
    std::lock_guard lock(service.events_mutex);
    service.events.push_back({{"kind", "event"},
                              {"vehicle", "uav1"},
                              {"event", "failsafe"},
                              {"text", "[uav1] 3.00 s  failsafe: wind"}});
  }
  server.wake();
  for (int k = 0; k < 200 && !said("[uav1] 3.00 s  failsafe: wind"); ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    tick();
  }
  EXPECT_TRUE(said("authority: station session 1 took command authority from mavlink 255/190"));
  EXPECT_TRUE(said("[uav1] 3.00 s  failsafe: wind"));
  // The snapshot's own diffs are not said besides: a mode change is no STATUSTEXT of its own.
  service.vehicle["mode"] = "Land";
  const std::size_t before = texts().size();
  for (int k = 0; k < 3; ++k) tick();
  EXPECT_EQ(texts().size(), before);
  // Its next command takes command again (nobody commands).
  send_command(kCmdNavLand);
  EXPECT_EQ(last_ack().result, static_cast<std::uint8_t>(MavResult::kAccepted));
  EXPECT_EQ(server.commander(), "mavlink 255/190");
  door.reset();  // closes the party (it commanded: as a link closing, the failsafe begins)
  server.stop();
}

}  // namespace
}  // namespace fms::mavlink
