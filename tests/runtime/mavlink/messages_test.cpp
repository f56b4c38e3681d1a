// The message table (runtime/mavlink/messages.h) against the published definitions: CRC_EXTRA
// computed by our code from the field lists, pinned to the values the MAVLink project's
// generated headers carry (and that node-mavlink's tables carry, tests/mavlink/); wire order and
// lengths as common.xml's field lists give them.
#include <gtest/gtest.h>

#include <cstring>

#include "mavlink/frame.h"
#include "mavlink/messages.h"

namespace fms::mavlink {
namespace {

TEST(MavlinkCrc, IsMcrf4xx) {
  // CRC-16/MCRF4XX's check value: "123456789" gives 0x6F91.
  Crc crc;
  crc.add(std::string_view("123456789"));
  EXPECT_EQ(crc.value(), 0x6F91);
}

TEST(MavlinkMessages, CrcExtraIsComputedFromTheDefinitions) {
  // id, name, CRC_EXTRA, payload length without / with the extensions
  struct Known {
    std::uint32_t id;
    const char* name;
    int crc_extra;
    std::size_t base, max;
  };
  const Known known[] = {
      {0, "HEARTBEAT", 50, 9, 9},
      {1, "SYS_STATUS", 124, 31, 43},
      {30, "ATTITUDE", 39, 28, 28},
      {32, "LOCAL_POSITION_NED", 185, 28, 28},
      {33, "GLOBAL_POSITION_INT", 104, 28, 28},
      {39, "MISSION_ITEM", 254, 37, 38},
      {40, "MISSION_REQUEST", 230, 4, 5},
      {41, "MISSION_SET_CURRENT", 28, 4, 4},
      {42, "MISSION_CURRENT", 28, 2, 18},
      {43, "MISSION_REQUEST_LIST", 132, 2, 3},
      {44, "MISSION_COUNT", 221, 4, 9},
      {45, "MISSION_CLEAR_ALL", 232, 2, 3},
      {46, "MISSION_ITEM_REACHED", 11, 2, 2},
      {47, "MISSION_ACK", 153, 3, 8},
      {51, "MISSION_REQUEST_INT", 196, 4, 5},
      {73, "MISSION_ITEM_INT", 38, 37, 38},
      {74, "VFR_HUD", 20, 20, 20},
      {75, "COMMAND_INT", 158, 35, 35},
      {76, "COMMAND_LONG", 152, 33, 33},
      {77, "COMMAND_ACK", 143, 3, 10},
      {242, "HOME_POSITION", 104, 52, 60},
      {245, "EXTENDED_SYS_STATE", 130, 2, 2},
      {253, "STATUSTEXT", 83, 51, 54},
  };
  ASSERT_EQ(message_table().size(), std::size(known));
  for (const Known& k : known) {
    const MessageInfo* m = find_message(k.id);
    ASSERT_NE(m, nullptr) << k.name;
    EXPECT_STREQ(m->name, k.name);
    EXPECT_EQ(m->crc_extra, k.crc_extra) << k.name;
    EXPECT_EQ(m->base_length, k.base) << k.name;
    EXPECT_EQ(m->max_length, k.max) << k.name;
  }
  EXPECT_EQ(find_message(244), nullptr);  // MESSAGE_INTERVAL: not spoken
}

TEST(MavlinkMessages, CrcExtraChangesWithAnyBaseFieldButNotWithExtensions) {
  const MessageInfo& ack = *find_message(CommandAck::kId);
  std::vector<FieldInfo> fields = ack.fields;
  EXPECT_EQ(compute_crc_extra("COMMAND_ACK", fields), 143);
  fields.pop_back();  // an extension less: the same
  EXPECT_EQ(compute_crc_extra("COMMAND_ACK", fields), 143);
  fields[1].name = "results";  // a base field renamed: another
  EXPECT_NE(compute_crc_extra("COMMAND_ACK", fields), 143);
  EXPECT_NE(compute_crc_extra("COMMAND_ACKS", ack.fields), 143);
}

TEST(MavlinkMessages, WireOrderIsBySizeLargestFirstThenExtensions) {
  const MessageInfo& hb = *find_message(Heartbeat::kId);
  std::vector<std::string> names;
  for (const FieldInfo& f : hb.wire) names.emplace_back(f.name);
  EXPECT_EQ(names, (std::vector<std::string>{"custom_mode", "type", "autopilot", "base_mode",
                                             "system_status", "mavlink_version"}));
  const MessageInfo& ack = *find_message(CommandAck::kId);
  names.clear();
  for (const FieldInfo& f : ack.wire) names.emplace_back(f.name);
  // result_param2 (int32) is an extension: it stays after the uint8 progress.
  EXPECT_EQ(names, (std::vector<std::string>{"command", "result", "progress", "result_param2",
                                             "target_system", "target_component"}));
}

TEST(MavlinkMessages, PackAndUnpackRoundTripAndZeroExtend) {
  GlobalPositionInt g;
  g.time_boot_ms = 123456;
  g.lat = 473977420;
  g.lon = -85455940;
  g.alt = 488000;
  g.relative_alt = 10000;
  g.vx = -150;
  g.vy = 20;
  g.vz = -3;
  g.hdg = 35999;
  const std::vector<std::uint8_t> p = pack(g);
  ASSERT_EQ(p.size(), 28u);
  EXPECT_EQ(p[0], 0x40);  // time_boot_ms first, little-endian: 123456 = 0x0001E240
  EXPECT_EQ(p[1], 0xE2);
  const auto back = unpack<GlobalPositionInt>(p);
  EXPECT_EQ(back.lat, g.lat);
  EXPECT_EQ(back.lon, g.lon);
  EXPECT_EQ(back.vx, g.vx);
  EXPECT_EQ(back.hdg, g.hdg);
  // A payload cut short reads as zeros where it is missing (MAVLink 2).
  const auto cut = unpack<GlobalPositionInt>(std::span(p).first(8));
  EXPECT_EQ(cut.lat, g.lat);
  EXPECT_EQ(cut.lon, 0);
  EXPECT_EQ(cut.hdg, 0);
}

}  // namespace
}  // namespace fms::mavlink
