// Internal: the MAVLink mission protocol of one vehicle (mavlink.io "Mission Protocol";
// docs/mavlink.md, "Missions"), without sockets and without the service: upload (MISSION_COUNT,
// MISSION_REQUEST_INT, MISSION_ITEM_INT, MISSION_ACK) with the specification's time-outs and
// retries, download (MISSION_REQUEST_LIST, MISSION_COUNT, item requests, items, the ground
// station's MISSION_ACK), MISSION_CLEAR_ALL, and the legacy MISSION_REQUEST and MISSION_ITEM
// answered and read as their _INT counterparts. What an upload means is the door's business
// (Hooks::check: the one loader, as a .plan file); this is the state machine around it.
//
// And the translation between mission items and the exchange's .plan text, both ways: the
// uploaded items as the .plan the loader reads, the loaded mission as the items
// `vclc --emit plan` writes (exchange::export_mission), and a loader finding as the
// MAV_MISSION_RESULT that names it.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "mavlink/frame.h"
#include "mavlink/messages.h"
#include "result/result.h"

namespace fms::mavlink {

// One mission item as MISSION_ITEM_INT carries it, without its addressing and sequence number.
// x and y: degrees * 1e7 in a global frame (INT32_MAX: not given), else as the frame defines.
struct PlanItem {
  std::uint16_t command = 0;
  std::uint8_t frame = 0;
  std::uint8_t autocontinue = 1;
  std::array<float, 4> param{};
  std::int32_t x = 0, y = 0;
  float z = 0;
  bool operator==(const PlanItem&) const = default;
};

// A ground station (system and component id of its frames).
struct Peer {
  std::uint8_t sysid = 0, compid = 0;
  bool operator==(const Peer&) const = default;
  std::string label() const;  // "255/190"
};

// The specification's recommended values ("Timeouts and Retries").
struct MissionTimeouts {
  double item_s = 0.25;    // waiting for a requested plan item, before it is requested again
  double default_s = 1.5;  // any other answer
  int retries = 5;         // requests again before the operation is cancelled
};

struct MissionStats {
  std::uint64_t uploads_accepted = 0;
  std::uint64_t uploads_refused = 0;    // MISSION_ACK with an error (the check, no space, ...)
  std::uint64_t uploads_cancelled = 0;  // timed out, or cancelled by the ground station
  std::uint64_t requests_repeated = 0;  // MISSION_REQUEST_INT sent again after a time-out
  std::uint64_t out_of_sequence = 0;    // items dropped: not the one requested
  std::uint64_t items_sent = 0;         // MISSION_ITEM_INT answered to requests (downloads)
  std::uint64_t ignored = 0;            // mission messages that fitted no transaction
};

// If the frame is a mission-protocol message the vehicle answers (COUNT, ITEM, ITEM_INT,
// REQUEST, REQUEST_INT, REQUEST_LIST, CLEAR_ALL, ACK, SET_CURRENT), its target system and
// component.
bool mission_target(const Frame& frame, std::uint8_t& target_system,
                    std::uint8_t& target_component);

class MissionProtocol {
 public:
  using Outgoing = std::variant<MissionRequestInt, MissionItemInt, MissionCount, MissionAck>;
  struct Hooks {
    // Every message the vehicle sends (the door frames it for the vehicle's system).
    std::function<void(const Outgoing&)> send;
    // Whether `peer` may change the mission now: "" or why not (answered MAV_MISSION_DENIED).
    std::function<std::string(const Peer&)> may_change;
    // The upload is whole: check it, and answer with checked(), at once or later.
    std::function<void(const Peer&, const std::vector<PlanItem>&)> check;
    // The mission was cleared (MISSION_CLEAR_ALL, an upload of no items).
    std::function<void(const Peer&)> cleared;
    // A warning for the ground station's operator (a STATUSTEXT): time-outs, refusals.
    std::function<void(const std::string&)> warn;
  };

  explicit MissionProtocol(Hooks hooks, MissionTimeouts timeouts = {});

  // A mission-protocol frame from a ground station, for this vehicle (mission_target said so).
  void receive(const Frame& frame, double now_s);
  // Requests again what has not been answered in time; cancels after the retries.
  void tick(double now_s);
  // When tick has a time-out to look at (infinity: none).
  double next_due_s() const;

  // The door's verdict on the upload it was given to check: MISSION_ACK with `result` to the
  // uploader. Accepted: `mission` is what a download gives from now on (what the loaded mission
  // exports as). Ignored when no upload waits for its check.
  void checked(MavMissionResult result, std::vector<PlanItem> mission = {});

  // The mission a download gives.
  const std::vector<PlanItem>& mission() const { return mission_; }
  void set_mission(std::vector<PlanItem> mission);
  // Changes with every change of the mission (MISSION_COUNT/ACK opaque_id, MISSION_CURRENT
  // mission_id); 0 for none.
  std::uint32_t mission_id() const { return mission_.empty() ? 0 : mission_id_; }

  enum class State : std::uint8_t { kIdle, kUploading, kChecking };
  State state() const { return state_; }
  const MissionStats& stats() const { return stats_; }

 private:
  void on_count(const Peer& from, const MissionCount& m, double now);
  void on_item(const Peer& from, std::uint16_t seq, std::uint8_t mission_type, const PlanItem& item,
               double now);
  void on_request(const Peer& from, std::uint16_t seq, std::uint8_t mission_type);
  void request(double now);  // MISSION_REQUEST_INT for next_ from uploader_
  void ack(const Peer& to, MavMissionResult result, MavMissionType type = MavMissionType::kMission);
  void clear(const Peer& from);

  Hooks hooks_;
  MissionTimeouts timeouts_;
  State state_ = State::kIdle;
  Peer uploader_;
  std::uint16_t count_ = 0, next_ = 0;
  int retries_ = 0;
  double deadline_ = std::numeric_limits<double>::infinity();
  std::vector<PlanItem> upload_;
  // The last upload answered: its uploader, size and answer, repeated when its last item comes
  // again (the MISSION_ACK was lost).
  Peer last_uploader_;
  std::uint16_t last_count_ = 0;
  MavMissionResult last_result_ = MavMissionResult::kAccepted;
  bool answered_ = false;
  std::vector<PlanItem> mission_;
  std::uint32_t mission_id_ = 0;
  MissionStats stats_;
};

// ---- items and .plan text -----------------------------------------------------------------

// The items as a QGroundControl .plan (docs/mission-exchange.md), item seq as the plan's item
// seq + 1 (QGroundControl's numbering: home 0) with doJumpId seq + 1, DO_JUMP targets
// renumbered alike; NaN and an unset INT32_MAX coordinate as null; no planned home (the
// vehicle profile's home is the origin). Floats as the shortest decimal that reads back as the
// same float.
std::string plan_text(const std::vector<PlanItem>& items);
// A .plan's mission items (what exchange::export_mission writes) as MAVLink items, numbered
// back (DO_JUMP param1 the sequence number); the error names the item and what is wrong.
Result<std::vector<PlanItem>> plan_items(std::string_view plan);
// The item as MISSION_ITEM_INT `seq` carries it (unaddressed, mission type 0), and back.
MissionItemInt item_message(const PlanItem& item, std::uint16_t seq);
PlanItem plan_item(const MissionItemInt& message);
// A legacy MISSION_ITEM's content as MISSION_ITEM_INT carries it.
PlanItem from_float_item(const PlanItem& base, float x, float y, std::uint8_t frame);

// The MAV_MISSION_RESULT that names a loader finding about an item (its message): the frame
// (UNSUPPORTED_FRAME), a parameter ("param 3 ..." INVALID_PARAM3; the position INVALID_PARAM5_X;
// "param 7 (the altitude)" INVALID_PARAM7), something VCL cannot fly (UNSUPPORTED), else ERROR.
MavMissionResult mission_result_for(std::string_view message);
// "MAV_MISSION_INVALID_PARAM1", ...
const char* mission_result_name(MavMissionResult result);

}  // namespace fms::mavlink
