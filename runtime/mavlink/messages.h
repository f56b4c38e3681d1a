// The MAVLink messages the door speaks, written from the published definitions
// (message_definitions/v1.0/minimal.xml, standard.xml and common.xml of the MAVLink project;
// docs/mavlink.md lists them). One table below holds each message's id, name and fields in the
// XML's order, with their XML types and array lengths and where the extensions begin; from it
// come the structs, the wire order, the payload lengths and the CRC_EXTRA byte, computed as the
// specification defines it (messages.cpp), so a field written once cannot disagree with its
// checksum.
//
// FMS_MAVLINK_MESSAGES(M): M(id, NAME, Type, FIELDS)
//   FIELDS(F, A): F(ctype, "xml type", name, ext) a scalar, A(ctype, "xml type", name, n, ext)
//   an array of n; ext 1 for a field after <extensions/> (not in CRC_EXTRA, sent after the rest).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace fms::mavlink {

// clang-format off
#define FMS_MAVLINK_HEARTBEAT(F, A)                                                               \
  F(std::uint8_t,  "uint8_t",  type, 0)                                                          \
  F(std::uint8_t,  "uint8_t",  autopilot, 0)                                                     \
  F(std::uint8_t,  "uint8_t",  base_mode, 0)                                                     \
  F(std::uint32_t, "uint32_t", custom_mode, 0)                                                   \
  F(std::uint8_t,  "uint8_t",  system_status, 0)                                                 \
  F(std::uint8_t,  "uint8_t_mavlink_version", mavlink_version, 0)

#define FMS_MAVLINK_SYS_STATUS(F, A)                                                              \
  F(std::uint32_t, "uint32_t", onboard_control_sensors_present, 0)                               \
  F(std::uint32_t, "uint32_t", onboard_control_sensors_enabled, 0)                               \
  F(std::uint32_t, "uint32_t", onboard_control_sensors_health, 0)                                \
  F(std::uint16_t, "uint16_t", load, 0)                                                          \
  F(std::uint16_t, "uint16_t", voltage_battery, 0)                                               \
  F(std::int16_t,  "int16_t",  current_battery, 0)                                               \
  F(std::int8_t,   "int8_t",   battery_remaining, 0)                                             \
  F(std::uint16_t, "uint16_t", drop_rate_comm, 0)                                                \
  F(std::uint16_t, "uint16_t", errors_comm, 0)                                                   \
  F(std::uint16_t, "uint16_t", errors_count1, 0)                                                 \
  F(std::uint16_t, "uint16_t", errors_count2, 0)                                                 \
  F(std::uint16_t, "uint16_t", errors_count3, 0)                                                 \
  F(std::uint16_t, "uint16_t", errors_count4, 0)                                                 \
  F(std::uint32_t, "uint32_t", onboard_control_sensors_present_extended, 1)                      \
  F(std::uint32_t, "uint32_t", onboard_control_sensors_enabled_extended, 1)                      \
  F(std::uint32_t, "uint32_t", onboard_control_sensors_health_extended, 1)

#define FMS_MAVLINK_ATTITUDE(F, A)                                                                \
  F(std::uint32_t, "uint32_t", time_boot_ms, 0)                                                  \
  F(float, "float", roll, 0)                                                                     \
  F(float, "float", pitch, 0)                                                                    \
  F(float, "float", yaw, 0)                                                                      \
  F(float, "float", rollspeed, 0)                                                                \
  F(float, "float", pitchspeed, 0)                                                               \
  F(float, "float", yawspeed, 0)

#define FMS_MAVLINK_LOCAL_POSITION_NED(F, A)                                                      \
  F(std::uint32_t, "uint32_t", time_boot_ms, 0)                                                  \
  F(float, "float", x, 0)                                                                        \
  F(float, "float", y, 0)                                                                        \
  F(float, "float", z, 0)                                                                        \
  F(float, "float", vx, 0)                                                                       \
  F(float, "float", vy, 0)                                                                       \
  F(float, "float", vz, 0)

#define FMS_MAVLINK_GLOBAL_POSITION_INT(F, A)                                                     \
  F(std::uint32_t, "uint32_t", time_boot_ms, 0)                                                  \
  F(std::int32_t,  "int32_t",  lat, 0)                                                           \
  F(std::int32_t,  "int32_t",  lon, 0)                                                           \
  F(std::int32_t,  "int32_t",  alt, 0)                                                           \
  F(std::int32_t,  "int32_t",  relative_alt, 0)                                                  \
  F(std::int16_t,  "int16_t",  vx, 0)                                                            \
  F(std::int16_t,  "int16_t",  vy, 0)                                                            \
  F(std::int16_t,  "int16_t",  vz, 0)                                                            \
  F(std::uint16_t, "uint16_t", hdg, 0)

#define FMS_MAVLINK_MISSION_ITEM(F, A)                                                            \
  F(std::uint8_t,  "uint8_t",  target_system, 0)                                                 \
  F(std::uint8_t,  "uint8_t",  target_component, 0)                                              \
  F(std::uint16_t, "uint16_t", seq, 0)                                                           \
  F(std::uint8_t,  "uint8_t",  frame, 0)                                                         \
  F(std::uint16_t, "uint16_t", command, 0)                                                       \
  F(std::uint8_t,  "uint8_t",  current, 0)                                                       \
  F(std::uint8_t,  "uint8_t",  autocontinue, 0)                                                  \
  F(float, "float", param1, 0)                                                                   \
  F(float, "float", param2, 0)                                                                   \
  F(float, "float", param3, 0)                                                                   \
  F(float, "float", param4, 0)                                                                   \
  F(float, "float", x, 0)                                                                        \
  F(float, "float", y, 0)                                                                        \
  F(float, "float", z, 0)                                                                        \
  F(std::uint8_t,  "uint8_t",  mission_type, 1)

#define FMS_MAVLINK_MISSION_REQUEST(F, A)                                                         \
  F(std::uint8_t,  "uint8_t",  target_system, 0)                                                 \
  F(std::uint8_t,  "uint8_t",  target_component, 0)                                              \
  F(std::uint16_t, "uint16_t", seq, 0)                                                           \
  F(std::uint8_t,  "uint8_t",  mission_type, 1)

#define FMS_MAVLINK_MISSION_SET_CURRENT(F, A)                                                     \
  F(std::uint8_t,  "uint8_t",  target_system, 0)                                                 \
  F(std::uint8_t,  "uint8_t",  target_component, 0)                                              \
  F(std::uint16_t, "uint16_t", seq, 0)

#define FMS_MAVLINK_MISSION_CURRENT(F, A)                                                         \
  F(std::uint16_t, "uint16_t", seq, 0)                                                           \
  F(std::uint16_t, "uint16_t", total, 1)                                                         \
  F(std::uint8_t,  "uint8_t",  mission_state, 1)                                                 \
  F(std::uint8_t,  "uint8_t",  mission_mode, 1)                                                  \
  F(std::uint32_t, "uint32_t", mission_id, 1)                                                    \
  F(std::uint32_t, "uint32_t", fence_id, 1)                                                      \
  F(std::uint32_t, "uint32_t", rally_points_id, 1)

#define FMS_MAVLINK_MISSION_REQUEST_LIST(F, A)                                                    \
  F(std::uint8_t,  "uint8_t",  target_system, 0)                                                 \
  F(std::uint8_t,  "uint8_t",  target_component, 0)                                              \
  F(std::uint8_t,  "uint8_t",  mission_type, 1)

#define FMS_MAVLINK_MISSION_COUNT(F, A)                                                           \
  F(std::uint8_t,  "uint8_t",  target_system, 0)                                                 \
  F(std::uint8_t,  "uint8_t",  target_component, 0)                                              \
  F(std::uint16_t, "uint16_t", count, 0)                                                         \
  F(std::uint8_t,  "uint8_t",  mission_type, 1)                                                  \
  F(std::uint32_t, "uint32_t", opaque_id, 1)

#define FMS_MAVLINK_MISSION_CLEAR_ALL(F, A)                                                       \
  F(std::uint8_t,  "uint8_t",  target_system, 0)                                                 \
  F(std::uint8_t,  "uint8_t",  target_component, 0)                                              \
  F(std::uint8_t,  "uint8_t",  mission_type, 1)

#define FMS_MAVLINK_MISSION_ITEM_REACHED(F, A)                                                    \
  F(std::uint16_t, "uint16_t", seq, 0)

#define FMS_MAVLINK_MISSION_ACK(F, A)                                                             \
  F(std::uint8_t,  "uint8_t",  target_system, 0)                                                 \
  F(std::uint8_t,  "uint8_t",  target_component, 0)                                              \
  F(std::uint8_t,  "uint8_t",  type, 0)                                                          \
  F(std::uint8_t,  "uint8_t",  mission_type, 1)                                                  \
  F(std::uint32_t, "uint32_t", opaque_id, 1)

#define FMS_MAVLINK_MISSION_REQUEST_INT(F, A)                                                     \
  F(std::uint8_t,  "uint8_t",  target_system, 0)                                                 \
  F(std::uint8_t,  "uint8_t",  target_component, 0)                                              \
  F(std::uint16_t, "uint16_t", seq, 0)                                                           \
  F(std::uint8_t,  "uint8_t",  mission_type, 1)

#define FMS_MAVLINK_MISSION_ITEM_INT(F, A)                                                        \
  F(std::uint8_t,  "uint8_t",  target_system, 0)                                                 \
  F(std::uint8_t,  "uint8_t",  target_component, 0)                                              \
  F(std::uint16_t, "uint16_t", seq, 0)                                                           \
  F(std::uint8_t,  "uint8_t",  frame, 0)                                                         \
  F(std::uint16_t, "uint16_t", command, 0)                                                       \
  F(std::uint8_t,  "uint8_t",  current, 0)                                                       \
  F(std::uint8_t,  "uint8_t",  autocontinue, 0)                                                  \
  F(float, "float", param1, 0)                                                                   \
  F(float, "float", param2, 0)                                                                   \
  F(float, "float", param3, 0)                                                                   \
  F(float, "float", param4, 0)                                                                   \
  F(std::int32_t, "int32_t", x, 0)                                                               \
  F(std::int32_t, "int32_t", y, 0)                                                               \
  F(float, "float", z, 0)                                                                        \
  F(std::uint8_t,  "uint8_t",  mission_type, 1)

#define FMS_MAVLINK_VFR_HUD(F, A)                                                                 \
  F(float, "float", airspeed, 0)                                                                 \
  F(float, "float", groundspeed, 0)                                                              \
  F(std::int16_t,  "int16_t",  heading, 0)                                                       \
  F(std::uint16_t, "uint16_t", throttle, 0)                                                      \
  F(float, "float", alt, 0)                                                                      \
  F(float, "float", climb, 0)

#define FMS_MAVLINK_COMMAND_INT(F, A)                                                             \
  F(std::uint8_t,  "uint8_t",  target_system, 0)                                                 \
  F(std::uint8_t,  "uint8_t",  target_component, 0)                                              \
  F(std::uint8_t,  "uint8_t",  frame, 0)                                                         \
  F(std::uint16_t, "uint16_t", command, 0)                                                       \
  F(std::uint8_t,  "uint8_t",  current, 0)                                                       \
  F(std::uint8_t,  "uint8_t",  autocontinue, 0)                                                  \
  F(float, "float", param1, 0)                                                                   \
  F(float, "float", param2, 0)                                                                   \
  F(float, "float", param3, 0)                                                                   \
  F(float, "float", param4, 0)                                                                   \
  F(std::int32_t, "int32_t", x, 0)                                                               \
  F(std::int32_t, "int32_t", y, 0)                                                               \
  F(float, "float", z, 0)

#define FMS_MAVLINK_COMMAND_LONG(F, A)                                                            \
  F(std::uint8_t,  "uint8_t",  target_system, 0)                                                 \
  F(std::uint8_t,  "uint8_t",  target_component, 0)                                              \
  F(std::uint16_t, "uint16_t", command, 0)                                                       \
  F(std::uint8_t,  "uint8_t",  confirmation, 0)                                                  \
  F(float, "float", param1, 0)                                                                   \
  F(float, "float", param2, 0)                                                                   \
  F(float, "float", param3, 0)                                                                   \
  F(float, "float", param4, 0)                                                                   \
  F(float, "float", param5, 0)                                                                   \
  F(float, "float", param6, 0)                                                                   \
  F(float, "float", param7, 0)

#define FMS_MAVLINK_COMMAND_ACK(F, A)                                                             \
  F(std::uint16_t, "uint16_t", command, 0)                                                       \
  F(std::uint8_t,  "uint8_t",  result, 0)                                                        \
  F(std::uint8_t,  "uint8_t",  progress, 1)                                                      \
  F(std::int32_t,  "int32_t",  result_param2, 1)                                                 \
  F(std::uint8_t,  "uint8_t",  target_system, 1)                                                 \
  F(std::uint8_t,  "uint8_t",  target_component, 1)

#define FMS_MAVLINK_HOME_POSITION(F, A)                                                           \
  F(std::int32_t, "int32_t", latitude, 0)                                                        \
  F(std::int32_t, "int32_t", longitude, 0)                                                       \
  F(std::int32_t, "int32_t", altitude, 0)                                                        \
  F(float, "float", x, 0)                                                                        \
  F(float, "float", y, 0)                                                                        \
  F(float, "float", z, 0)                                                                        \
  A(float, "float", q, 4, 0)                                                                     \
  F(float, "float", approach_x, 0)                                                               \
  F(float, "float", approach_y, 0)                                                               \
  F(float, "float", approach_z, 0)                                                               \
  F(std::uint64_t, "uint64_t", time_usec, 1)

#define FMS_MAVLINK_EXTENDED_SYS_STATE(F, A)                                                      \
  F(std::uint8_t, "uint8_t", vtol_state, 0)                                                      \
  F(std::uint8_t, "uint8_t", landed_state, 0)

#define FMS_MAVLINK_STATUSTEXT(F, A)                                                              \
  F(std::uint8_t, "uint8_t", severity, 0)                                                        \
  A(char, "char", text, 50, 0)                                                                   \
  F(std::uint16_t, "uint16_t", id, 1)                                                            \
  F(std::uint8_t,  "uint8_t",  chunk_seq, 1)

#define FMS_MAVLINK_MESSAGES(M)                                                                   \
  M(0,   HEARTBEAT,            Heartbeat,          FMS_MAVLINK_HEARTBEAT)                        \
  M(1,   SYS_STATUS,           SysStatus,          FMS_MAVLINK_SYS_STATUS)                       \
  M(30,  ATTITUDE,             Attitude,           FMS_MAVLINK_ATTITUDE)                         \
  M(32,  LOCAL_POSITION_NED,   LocalPositionNed,   FMS_MAVLINK_LOCAL_POSITION_NED)               \
  M(33,  GLOBAL_POSITION_INT,  GlobalPositionInt,  FMS_MAVLINK_GLOBAL_POSITION_INT)              \
  M(39,  MISSION_ITEM,         MissionItem,        FMS_MAVLINK_MISSION_ITEM)                     \
  M(40,  MISSION_REQUEST,      MissionRequest,     FMS_MAVLINK_MISSION_REQUEST)                  \
  M(41,  MISSION_SET_CURRENT,  MissionSetCurrent,  FMS_MAVLINK_MISSION_SET_CURRENT)              \
  M(42,  MISSION_CURRENT,      MissionCurrent,     FMS_MAVLINK_MISSION_CURRENT)                  \
  M(43,  MISSION_REQUEST_LIST, MissionRequestList, FMS_MAVLINK_MISSION_REQUEST_LIST)             \
  M(44,  MISSION_COUNT,        MissionCount,       FMS_MAVLINK_MISSION_COUNT)                    \
  M(45,  MISSION_CLEAR_ALL,    MissionClearAll,    FMS_MAVLINK_MISSION_CLEAR_ALL)                \
  M(46,  MISSION_ITEM_REACHED, MissionItemReached, FMS_MAVLINK_MISSION_ITEM_REACHED)             \
  M(47,  MISSION_ACK,          MissionAck,         FMS_MAVLINK_MISSION_ACK)                      \
  M(51,  MISSION_REQUEST_INT,  MissionRequestInt,  FMS_MAVLINK_MISSION_REQUEST_INT)              \
  M(73,  MISSION_ITEM_INT,     MissionItemInt,     FMS_MAVLINK_MISSION_ITEM_INT)                 \
  M(74,  VFR_HUD,              VfrHud,             FMS_MAVLINK_VFR_HUD)                          \
  M(75,  COMMAND_INT,          CommandInt,         FMS_MAVLINK_COMMAND_INT)                      \
  M(76,  COMMAND_LONG,         CommandLong,        FMS_MAVLINK_COMMAND_LONG)                     \
  M(77,  COMMAND_ACK,          CommandAck,         FMS_MAVLINK_COMMAND_ACK)                      \
  M(242, HOME_POSITION,        HomePosition,       FMS_MAVLINK_HOME_POSITION)                    \
  M(245, EXTENDED_SYS_STATE,   ExtendedSysState,   FMS_MAVLINK_EXTENDED_SYS_STATE)               \
  M(253, STATUSTEXT,           StatusText,         FMS_MAVLINK_STATUSTEXT)
// clang-format on

// One struct per message, its fields in the XML's order (zero-initialised).
#define FMS_MAVLINK_MEMBER(ctype, xml, name, ext) ctype name{};
#define FMS_MAVLINK_ARRAY(ctype, xml, name, n, ext) std::array<ctype, n> name{};
#define FMS_MAVLINK_STRUCT(msg_id, NAME, Type, FIELDS) \
  struct Type {                                        \
    static constexpr std::uint32_t kId = msg_id;       \
    FIELDS(FMS_MAVLINK_MEMBER, FMS_MAVLINK_ARRAY)      \
  };
FMS_MAVLINK_MESSAGES(FMS_MAVLINK_STRUCT)
#undef FMS_MAVLINK_STRUCT
#undef FMS_MAVLINK_ARRAY
#undef FMS_MAVLINK_MEMBER

// One field as the definitions give it.
struct FieldInfo {
  const char* type;          // the XML type, e.g. "uint8_t_mavlink_version", "char"
  const char* name;          // the XML name
  std::size_t element_size;  // bytes of one element
  std::size_t count;         // array length; 0 for a scalar
  bool extension;            // after <extensions/>
  std::size_t offset;        // of the member in the struct
  std::size_t size() const { return element_size * (count ? count : 1); }
};

struct MessageInfo {
  std::uint32_t id;
  const char* name;
  std::vector<FieldInfo> fields;  // the XML's order
  std::vector<FieldInfo> wire;    // the order on the wire: base fields by element size, largest
                                  // first (stable), then the extensions in the XML's order
  std::size_t base_length;        // payload bytes without the extensions (a MAVLink 1 payload)
  std::size_t max_length;         // payload bytes with them
  std::uint8_t crc_extra;         // from the base fields' types and names (see messages.cpp)
};

// Every message of the table, by id order of the table.
const std::vector<MessageInfo>& message_table();
// The message with this id, or null (a message the door does not know).
const MessageInfo* find_message(std::uint32_t id);
// CRC_EXTRA of a message described by `fields`, named `name`, as the specification computes it
// (public so that a test can check the computation on its own).
std::uint8_t compute_crc_extra(std::string_view name, const std::vector<FieldInfo>& fields);

// The message's whole payload (max_length bytes, every field little-endian in wire order; the
// frame truncates the trailing zeros) and its struct from a payload (shorter ones zero-extended,
// as MAVLink 2 defines; longer bytes than max_length are ignored).
std::vector<std::uint8_t> pack_payload(const MessageInfo& info, const void* message);
void unpack_payload(const MessageInfo& info, std::span<const std::uint8_t> payload, void* message);

template <class T>
std::vector<std::uint8_t> pack(const T& message) {
  return pack_payload(*find_message(T::kId), &message);
}
template <class T>
T unpack(std::span<const std::uint8_t> payload) {
  T message{};
  unpack_payload(*find_message(T::kId), payload, &message);
  return message;
}

// The enumerations' values the door uses (common.xml / minimal.xml).
inline constexpr std::uint8_t kMavTypeHelicopter = 4;
inline constexpr std::uint8_t kMavTypeGcs = 6;
inline constexpr std::uint8_t kMavAutopilotGeneric = 0;
inline constexpr std::uint8_t kMavCompIdAutopilot1 = 1;
inline constexpr std::uint8_t kMavlinkVersion = 3;  // HEARTBEAT.mavlink_version

enum MavModeFlag : std::uint8_t {
  kModeFlagCustomModeEnabled = 1,
  kModeFlagAutoEnabled = 4,
  kModeFlagGuidedEnabled = 8,
  kModeFlagStabilizeEnabled = 16,
  kModeFlagSafetyArmed = 128,
};
enum class MavState : std::uint8_t {
  kUninit = 0,
  kBoot,
  kCalibrating,
  kStandby,
  kActive,
  kCritical,
  kEmergency,
  kPoweroff,
  kFlightTermination
};
enum class MavLandedState : std::uint8_t { kUndefined = 0, kOnGround, kInAir, kTakeoff, kLanding };
enum class MavSeverity : std::uint8_t {
  kEmergency = 0,
  kAlert,
  kCritical,
  kError,
  kWarning,
  kNotice,
  kInfo,
  kDebug
};
enum class MavResult : std::uint8_t {
  kAccepted = 0,
  kTemporarilyRejected = 1,
  kDenied = 2,
  kUnsupported = 3,
  kFailed = 4,
  kInProgress = 5,
  kCancelled = 6,
  kNotInControl = 10
};
// MAV_CMD values the door answers (the rest are answered MAV_RESULT_UNSUPPORTED).
enum MavCmd : std::uint16_t {
  kCmdNavReturnToLaunch = 20,
  kCmdNavLand = 21,
  kCmdNavTakeoff = 22,
  kCmdDoPauseContinue = 193,
  kCmdDoJump = 177,  // a mission item: param1 is the sequence number jumped to
  kCmdMissionStart = 300,
  kCmdComponentArmDisarm = 400,
  kCmdSetMessageInterval = 511,
  kCmdRequestMessage = 512,
};
// MAV_MISSION_RESULT: MISSION_ACK.type.
enum class MavMissionResult : std::uint8_t {
  kAccepted = 0,
  kError = 1,
  kUnsupportedFrame = 2,
  kUnsupported = 3,
  kNoSpace = 4,
  kInvalid = 5,
  kInvalidParam1 = 6,  // kInvalidParam1 + k - 1: param k has an invalid value
  kInvalidParam5X = 10,
  kInvalidParam6Y = 11,
  kInvalidParam7 = 12,
  kInvalidSequence = 13,
  kDenied = 14,
  kOperationCancelled = 15,
};
// MAV_MISSION_TYPE: which plan a mission message is about.
enum class MavMissionType : std::uint8_t { kMission = 0, kFence = 1, kRally = 2, kAll = 255 };
// MISSION_STATE: MISSION_CURRENT.mission_state.
enum class MissionState : std::uint8_t {
  kUnknown = 0,
  kNoMission,
  kNotStarted,
  kActive,
  kPaused,
  kComplete
};
// MAV_FRAME values whose x and y are latitude and longitude (in MISSION_ITEM_INT, degrees * 1e7).
inline constexpr bool is_global_frame(std::uint8_t frame) {
  return frame == 0 || frame == 3 || frame == 5 || frame == 6 || frame == 10 || frame == 11;
}

}  // namespace fms::mavlink
