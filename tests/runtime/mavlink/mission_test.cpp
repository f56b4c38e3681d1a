// The mission protocol's state machine (runtime/mavlink/mission.h) without sockets or service:
// a scripted ground station (255/190) against one vehicle, with the hooks recording what the
// vehicle sends and says. Upload, download, clear, the legacy messages, out-of-order and
// duplicate items, time-outs and retries, refusals; and the .plan translation both ways.
#include "mavlink/mission.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

namespace fms::mavlink {
namespace {

using nlohmann::json;

constexpr Peer kGcs{255, 190};
constexpr Peer kOther{254, 1};

struct MissionTest : ::testing::Test {
  std::vector<MissionProtocol::Outgoing> sent;
  std::vector<std::string> warnings;
  std::vector<std::vector<PlanItem>> checks;
  std::string refuse_change;  // may_change's answer
  int cleared = 0;
  std::unique_ptr<MissionProtocol> p;
  double now = 10;

  void SetUp() override {
    MissionProtocol::Hooks h;
    h.send = [this](const MissionProtocol::Outgoing& m) { sent.push_back(m); };
    h.may_change = [this](const Peer&) { return refuse_change; };
    h.check = [this](const Peer&, const std::vector<PlanItem>& items) { checks.push_back(items); };
    h.cleared = [this](const Peer&) { ++cleared; };
    h.warn = [this](const std::string& w) { warnings.push_back(w); };
    p = std::make_unique<MissionProtocol>(std::move(h));
  }

  template <class T>
  void from(const T& m, Peer peer = kGcs) {
    Frame f;
    f.sysid = peer.sysid;
    f.compid = peer.compid;
    f.msgid = T::kId;
    f.payload = pack(m);
    std::uint8_t ts = 0, tc = 0;
    ASSERT_TRUE(mission_target(f, ts, tc));
    p->receive(f, now);
  }
  void count(std::uint16_t n, Peer peer = kGcs, std::uint8_t type = 0) {
    MissionCount m;
    m.target_system = 1;
    m.target_component = 1;
    m.count = n;
    m.mission_type = type;
    from(m, peer);
  }
  static PlanItem waypoint(int k) {
    PlanItem it;
    it.command = 16;
    it.frame = 3;
    it.x = 473977420 + k * 1000;
    it.y = 85455940;
    it.z = 10.0f + static_cast<float>(k);
    return it;
  }
  void item(std::uint16_t seq, const PlanItem& it, Peer peer = kGcs) {
    MissionItemInt m = item_message(it, seq);
    m.target_system = 1;
    m.target_component = 1;
    from(m, peer);
  }
  template <class T>
  std::vector<T> of() const {
    std::vector<T> out;
    for (const auto& m : sent)
      if (const T* t = std::get_if<T>(&m)) out.push_back(*t);
    return out;
  }
  // The sequence numbers of the MISSION_REQUEST_INTs sent, in order.
  std::vector<int> requested() const {
    std::vector<int> out;
    for (const MissionRequestInt& r : of<MissionRequestInt>()) out.push_back(r.seq);
    return out;
  }
  MavMissionResult last_ack() const {
    const auto acks = of<MissionAck>();
    EXPECT_FALSE(acks.empty());
    return acks.empty() ? MavMissionResult::kError
                        : static_cast<MavMissionResult>(acks.back().type);
  }
  void upload(int n) {
    count(static_cast<std::uint16_t>(n));
    for (int k = 0; k < n; ++k) item(static_cast<std::uint16_t>(k), waypoint(k));
  }
};

TEST_F(MissionTest, UploadRequestsEachItemInTurnThenAcksTheCheck) {
  upload(3);
  EXPECT_EQ(requested(), (std::vector<int>{0, 1, 2}));
  for (const MissionRequestInt& r : of<MissionRequestInt>()) {
    EXPECT_EQ(r.target_system, 255);
    EXPECT_EQ(r.target_component, 190);
  }
  ASSERT_EQ(checks.size(), 1u);
  EXPECT_EQ(checks[0], (std::vector<PlanItem>{waypoint(0), waypoint(1), waypoint(2)}));
  EXPECT_EQ(p->state(), MissionProtocol::State::kChecking);
  EXPECT_TRUE(of<MissionAck>().empty());  // not before the check has answered
  std::vector<PlanItem> exported = {waypoint(0), waypoint(2)};
  p->checked(MavMissionResult::kAccepted, exported);
  EXPECT_EQ(last_ack(), MavMissionResult::kAccepted);
  EXPECT_EQ(of<MissionAck>().back().target_system, 255);
  EXPECT_NE(of<MissionAck>().back().opaque_id, 0u);
  EXPECT_EQ(p->mission(), exported);
  EXPECT_EQ(p->state(), MissionProtocol::State::kIdle);
  EXPECT_EQ(p->stats().uploads_accepted, 1u);
}

TEST_F(MissionTest, ARefusedUploadKeepsTheMissionBefore) {
  upload(1);
  p->checked(MavMissionResult::kAccepted, {waypoint(7)});
  const std::uint32_t id = p->mission_id();
  upload(2);
  p->checked(MavMissionResult::kInvalidParam5X);
  EXPECT_EQ(last_ack(), MavMissionResult::kInvalidParam5X);
  EXPECT_EQ(p->mission(), std::vector<PlanItem>{waypoint(7)});
  EXPECT_EQ(p->mission_id(), id);
  EXPECT_EQ(p->stats().uploads_refused, 1u);
}

TEST_F(MissionTest, DuplicateAndOutOfOrderItemsAreDroppedAndTheExpectedOneRequested) {
  count(3);
  item(0, waypoint(0));
  item(0, waypoint(9));  // a duplicate of item 0 (different content: must not replace it)
  item(2, waypoint(2));  // ahead of the request
  item(1, waypoint(1));
  item(2, waypoint(2));
  EXPECT_EQ(requested(), (std::vector<int>{0, 1, 1, 1, 2}));
  EXPECT_EQ(p->stats().out_of_sequence, 2u);
  ASSERT_EQ(checks.size(), 1u);
  EXPECT_EQ(checks[0], (std::vector<PlanItem>{waypoint(0), waypoint(1), waypoint(2)}));
}

TEST_F(MissionTest, ATimeOutRequestsTheItemAgainThenCancelsAfterTheRetries) {
  count(2);
  item(0, waypoint(0));
  EXPECT_EQ(p->next_due_s(), now + MissionTimeouts{}.item_s);
  now += 0.2;
  p->tick(now);  // not yet
  EXPECT_EQ(requested(), (std::vector<int>{0, 1}));
  for (int k = 0; k < 5; ++k) {
    now += 0.26;
    p->tick(now);
  }
  EXPECT_EQ(requested(), (std::vector<int>{0, 1, 1, 1, 1, 1, 1}));  // 5 retries
  EXPECT_TRUE(of<MissionAck>().empty());
  now += 0.26;
  p->tick(now);
  EXPECT_EQ(last_ack(), MavMissionResult::kOperationCancelled);
  EXPECT_EQ(p->state(), MissionProtocol::State::kIdle);
  EXPECT_TRUE(checks.empty());
  ASSERT_FALSE(warnings.empty());
  EXPECT_EQ(warnings.back(),
            "mission upload from 255/190 cancelled: item 1 of 2 did not come (6 requests)");
  EXPECT_EQ(p->stats().requests_repeated, 5u);
  EXPECT_EQ(p->stats().uploads_cancelled, 1u);
  // A late item changes nothing.
  item(1, waypoint(1));
  EXPECT_TRUE(checks.empty());
}

TEST_F(MissionTest, AnItemInTimeResetsTheRetries) {
  count(3);
  for (int k = 0; k < 4; ++k) {
    now += 0.26;
    p->tick(now);
  }
  item(0, waypoint(0));
  for (int k = 0; k < 5; ++k) {
    now += 0.26;
    p->tick(now);
  }
  EXPECT_EQ(p->state(), MissionProtocol::State::kUploading);  // 5 retries for item 1 as well
  item(1, waypoint(1));
  item(2, waypoint(2));
  EXPECT_EQ(checks.size(), 1u);
}

TEST_F(MissionTest, ALostAckIsRepeatedWhenTheLastItemComesAgain) {
  upload(2);
  p->checked(MavMissionResult::kAccepted, {waypoint(0), waypoint(1)});
  item(1, waypoint(1));  // the station did not hear the ACK
  ASSERT_EQ(of<MissionAck>().size(), 2u);
  EXPECT_EQ(last_ack(), MavMissionResult::kAccepted);
  EXPECT_EQ(checks.size(), 1u);  // not checked again
  item(0, waypoint(0));          // not the last: ignored
  EXPECT_EQ(of<MissionAck>().size(), 2u);
}

TEST_F(MissionTest, ASecondStationIsDeniedWhileAnUploadRuns) {
  count(2);
  count(1, kOther);
  EXPECT_EQ(last_ack(), MavMissionResult::kDenied);
  EXPECT_EQ(of<MissionAck>().back().target_system, kOther.sysid);
  item(0, waypoint(5), kOther);  // not its upload
  item(0, waypoint(0));
  item(1, waypoint(1));
  ASSERT_EQ(checks.size(), 1u);
  EXPECT_EQ(checks[0][0], waypoint(0));
}

TEST_F(MissionTest, TheSameStationMayStartAgain) {
  count(3);
  item(0, waypoint(0));
  count(1);
  item(0, waypoint(4));
  ASSERT_EQ(checks.size(), 1u);
  EXPECT_EQ(checks[0], std::vector<PlanItem>{waypoint(4)});
}

TEST_F(MissionTest, NoAuthorityMeansDenied) {
  refuse_change = "link 7 commands (it must release command authority)";
  count(2);
  EXPECT_EQ(last_ack(), MavMissionResult::kDenied);
  EXPECT_TRUE(requested().empty());
  EXPECT_EQ(warnings.back(),
            "mission upload refused: link 7 commands (it must release command "
            "authority)");
  MissionClearAll c;
  from(c);
  EXPECT_EQ(last_ack(), MavMissionResult::kDenied);
  EXPECT_EQ(cleared, 0);
}

TEST_F(MissionTest, FenceAndRallyUploadsAreUnsupportedTheirListsEmpty) {
  count(4, kGcs, 1);
  EXPECT_EQ(last_ack(), MavMissionResult::kUnsupported);
  EXPECT_EQ(of<MissionAck>().back().mission_type, 1);
  MissionRequestList l;
  l.mission_type = 2;
  from(l);
  ASSERT_EQ(of<MissionCount>().size(), 1u);
  EXPECT_EQ(of<MissionCount>()[0].count, 0);
  EXPECT_EQ(of<MissionCount>()[0].mission_type, 2);
}

TEST_F(MissionTest, TooManyItemsHaveNoSpace) {
  count(65535);
  EXPECT_EQ(last_ack(), MavMissionResult::kNoSpace);
}

TEST_F(MissionTest, DownloadAnswersTheCountAndEachRequestLegacyOnesToo) {
  p->set_mission({waypoint(0), waypoint(1)});
  MissionRequestList l;
  from(l);
  ASSERT_EQ(of<MissionCount>().size(), 1u);
  EXPECT_EQ(of<MissionCount>()[0].count, 2);
  EXPECT_EQ(of<MissionCount>()[0].target_system, 255);
  EXPECT_EQ(of<MissionCount>()[0].opaque_id, p->mission_id());
  MissionRequestInt r;
  r.seq = 1;
  from(r);
  MissionRequest legacy;  // deprecated: answered with MISSION_ITEM_INT
  legacy.seq = 0;
  from(legacy);
  const auto items = of<MissionItemInt>();
  ASSERT_EQ(items.size(), 2u);
  EXPECT_EQ(items[0].seq, 1);
  EXPECT_EQ(items[0].x, waypoint(1).x);
  EXPECT_FLOAT_EQ(items[0].z, 11);
  EXPECT_EQ(items[1].seq, 0);
  EXPECT_EQ(items[1].command, 16);
  EXPECT_EQ(items[1].target_component, 190);
  r.seq = 2;  // beyond the mission
  from(r);
  EXPECT_EQ(last_ack(), MavMissionResult::kInvalidSequence);
  MissionAck done;  // the station's end of the download: nothing to answer
  from(done);
  EXPECT_EQ(of<MissionAck>().size(), 1u);
}

TEST_F(MissionTest, ClearAllAndAnEmptyUploadClear) {
  p->set_mission({waypoint(0)});
  MissionClearAll c;
  from(c);
  EXPECT_EQ(last_ack(), MavMissionResult::kAccepted);
  EXPECT_TRUE(p->mission().empty());
  EXPECT_EQ(p->mission_id(), 0u);
  EXPECT_EQ(cleared, 1);
  p->set_mission({waypoint(0)});
  count(0);
  EXPECT_EQ(last_ack(), MavMissionResult::kAccepted);
  EXPECT_TRUE(p->mission().empty());
  EXPECT_EQ(cleared, 2);
}

TEST_F(MissionTest, TheStationMayCancelItsUpload) {
  count(2);
  MissionAck cancel;
  cancel.type = static_cast<std::uint8_t>(MavMissionResult::kOperationCancelled);
  from(cancel);
  EXPECT_EQ(p->state(), MissionProtocol::State::kIdle);
  EXPECT_EQ(p->stats().uploads_cancelled, 1u);
  item(0, waypoint(0));
  EXPECT_TRUE(checks.empty());
}

TEST_F(MissionTest, LegacyMissionItemIsReadAsItsIntCounterpart) {
  count(1);
  MissionItem m;
  m.seq = 0;
  m.frame = 3;
  m.command = 16;
  m.autocontinue = 1;
  m.x = 47.5f;
  m.y = 8.25f;
  m.z = 12;
  from(m);
  ASSERT_EQ(checks.size(), 1u);
  EXPECT_EQ(checks[0][0].x, 475000000);
  EXPECT_EQ(checks[0][0].y, 82500000);
  EXPECT_FLOAT_EQ(checks[0][0].z, 12);
}

TEST(MissionPlan, ItemsBecomeAPlanNumberedAsQGroundControlNumbersThem) {
  PlanItem takeoff;
  takeoff.command = 22;
  takeoff.frame = 3;
  takeoff.x = 473977420;
  takeoff.y = 85455940;
  takeoff.z = 10;
  PlanItem hold = takeoff;
  hold.command = 16;
  hold.param[0] = 0.1f;           // written as 0.1, not 0.100000001490116
  hold.param[3] = std::nanf("");  // null
  PlanItem jump;
  jump.command = kCmdDoJump;
  jump.frame = 2;
  jump.param = {1, 2, 0, 0};  // to seq 1, twice
  PlanItem here = takeoff;
  here.command = 21;
  here.x = here.y = 2147483647;  // unset: null
  const json plan = json::parse(plan_text({takeoff, hold, jump, here}));
  EXPECT_EQ(plan["fileType"], "Plan");
  EXPECT_FALSE(plan["mission"].contains("plannedHomePosition"));
  const json& items = plan["mission"]["items"];
  ASSERT_EQ(items.size(), 4u);
  EXPECT_EQ(items[0]["doJumpId"], 1);
  EXPECT_DOUBLE_EQ(items[0]["params"][4].get<double>(), 47.397742);
  EXPECT_DOUBLE_EQ(items[0]["params"][5].get<double>(), 8.545594);
  EXPECT_EQ(items[1]["params"][0].dump(), "0.1");
  EXPECT_TRUE(items[1]["params"][3].is_null());
  EXPECT_EQ(items[2]["params"][0], 2);  // seq 1 is the plan's doJumpId 2
  EXPECT_TRUE(items[3]["params"][4].is_null());
  EXPECT_TRUE(items[3]["params"][5].is_null());
  // And back, as an exported plan reads.
  const auto back = plan_items(plan.dump());
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->size(), 4u);
  EXPECT_EQ((*back)[0], takeoff);
  EXPECT_EQ((*back)[2].param[0], 1);  // the sequence number again
  EXPECT_EQ((*back)[3].x, 2147483647);
}

TEST(MissionPlan, ABadPlanSaysWhichItem) {
  const auto r = plan_items(R"({"mission":{"items":[{"type":"SimpleItem","command":16}]}})");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message,
            "exported item 1: not a SimpleItem with a command, a frame and 7 params");
  EXPECT_FALSE(plan_items("not json"));
}

TEST(MissionPlan, LoaderFindingsNameTheirResult) {
  EXPECT_EQ(mission_result_for("frame 1 is not a global frame; positions are read in frames 0, "
                               "3 and 6"),
            MavMissionResult::kUnsupportedFrame);
  EXPECT_EQ(mission_result_for("param 1 (the loiter time, s) is missing"),
            MavMissionResult::kInvalidParam1);
  EXPECT_EQ(mission_result_for("param 7 (the altitude) is missing"),
            MavMissionResult::kInvalidParam7);
  EXPECT_EQ(mission_result_for("latitude 95, longitude 8 is not a position on the Earth"),
            MavMissionResult::kInvalidParam5X);
  EXPECT_EQ(mission_result_for("repeats forever (param 2 = -1): VCL has no endless loop"),
            static_cast<MavMissionResult>(7));  // MAV_MISSION_INVALID_PARAM2
  EXPECT_EQ(mission_result_for("jumps forward or to itself (to item 3); only loops back are read"),
            MavMissionResult::kUnsupported);
  EXPECT_EQ(mission_result_for("FlyTo leaves the geofence"), MavMissionResult::kError);
  EXPECT_STREQ(mission_result_name(MavMissionResult::kInvalidParam5X),
               "MAV_MISSION_INVALID_PARAM5_X");
}

}  // namespace
}  // namespace fms::mavlink
