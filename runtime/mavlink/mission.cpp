#include "mavlink/mission.h"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>

namespace fms::mavlink {

using nlohmann::json;

namespace {

constexpr std::int32_t kUnsetCoordinate = std::numeric_limits<std::int32_t>::max();
constexpr std::uint16_t kMaxItems = 65535;  // MAVLink numbers items with a uint16
constexpr std::uint8_t kFrameMission = 2;   // MAV_FRAME_MISSION: no position (DO_ commands)

// The shortest decimal that reads back as the same float, as a double: 0.1f is 0.1, not
// 0.100000001490116.
json float_json(float v) {
  if (std::isnan(v)) return nullptr;
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::strtod(std::string(buf, r.ptr).c_str(), nullptr);
}

json coordinate_json(std::int32_t v, std::uint8_t frame) {
  if (is_global_frame(frame)) return v == kUnsetCoordinate ? json(nullptr) : json(v * 1e-7);
  if (frame == kFrameMission) return v;
  return v * 1e-4;  // a local frame: metres * 1e4 (the importer refuses these frames)
}

double number_or_nan(const json& v) {
  return v.is_number() ? v.get<double>() : std::nan("");
}

}  // namespace

std::string Peer::label() const {
  return std::to_string(sysid) + "/" + std::to_string(compid);
}

bool mission_target(const Frame& f, std::uint8_t& system, std::uint8_t& component) {
  auto take = [&](const auto& m) {
    system = m.target_system;
    component = m.target_component;
    return true;
  };
  switch (f.msgid) {
    case MissionCount::kId:
      return take(unpack<MissionCount>(f.payload));
    case MissionItemInt::kId:
      return take(unpack<MissionItemInt>(f.payload));
    case MissionItem::kId:
      return take(unpack<MissionItem>(f.payload));
    case MissionRequestInt::kId:
      return take(unpack<MissionRequestInt>(f.payload));
    case MissionRequest::kId:
      return take(unpack<MissionRequest>(f.payload));
    case MissionRequestList::kId:
      return take(unpack<MissionRequestList>(f.payload));
    case MissionClearAll::kId:
      return take(unpack<MissionClearAll>(f.payload));
    case MissionAck::kId:
      return take(unpack<MissionAck>(f.payload));
    case MissionSetCurrent::kId:
      return take(unpack<MissionSetCurrent>(f.payload));
    default:
      return false;
  }
}

MissionProtocol::MissionProtocol(Hooks hooks, MissionTimeouts timeouts)
    : hooks_(std::move(hooks)), timeouts_(timeouts) {}

void MissionProtocol::set_mission(std::vector<PlanItem> mission) {
  mission_ = std::move(mission);
  ++mission_id_;
  if (mission_id_ == 0) ++mission_id_;
}

double MissionProtocol::next_due_s() const {
  return state_ == State::kUploading ? deadline_ : std::numeric_limits<double>::infinity();
}

void MissionProtocol::ack(const Peer& to, MavMissionResult result, MavMissionType type) {
  MissionAck m;
  m.target_system = to.sysid;
  m.target_component = to.compid;
  m.type = static_cast<std::uint8_t>(result);
  m.mission_type = static_cast<std::uint8_t>(type);
  m.opaque_id =
      type == MavMissionType::kMission && result == MavMissionResult::kAccepted ? mission_id() : 0;
  hooks_.send(m);
}

void MissionProtocol::request(double now) {
  MissionRequestInt m;
  m.target_system = uploader_.sysid;
  m.target_component = uploader_.compid;
  m.seq = next_;
  m.mission_type = static_cast<std::uint8_t>(MavMissionType::kMission);
  deadline_ = now + timeouts_.item_s;
  hooks_.send(m);
}

void MissionProtocol::clear(const Peer& from) {
  set_mission({});
  if (hooks_.cleared) hooks_.cleared(from);
}

void MissionProtocol::receive(const Frame& f, double now) {
  const Peer from{f.sysid, f.compid};
  switch (f.msgid) {
    case MissionCount::kId:
      return on_count(from, unpack<MissionCount>(f.payload), now);
    case MissionItemInt::kId: {
      const auto m = unpack<MissionItemInt>(f.payload);
      return on_item(from, m.seq, m.mission_type, plan_item(m), now);
    }
    case MissionItem::kId: {
      const auto m = unpack<MissionItem>(f.payload);
      PlanItem base;
      base.command = m.command;
      base.autocontinue = m.autocontinue;
      base.param = {m.param1, m.param2, m.param3, m.param4};
      base.z = m.z;
      return on_item(from, m.seq, m.mission_type, from_float_item(base, m.x, m.y, m.frame), now);
    }
    case MissionRequestInt::kId: {
      const auto m = unpack<MissionRequestInt>(f.payload);
      return on_request(from, m.seq, m.mission_type);
    }
    case MissionRequest::kId: {
      // Deprecated: answered with MISSION_ITEM_INT, as though MISSION_REQUEST_INT had come
      // (common.xml).
      const auto m = unpack<MissionRequest>(f.payload);
      return on_request(from, m.seq, m.mission_type);
    }
    case MissionRequestList::kId: {
      const auto m = unpack<MissionRequestList>(f.payload);
      MissionCount c;
      c.target_system = from.sysid;
      c.target_component = from.compid;
      c.mission_type = m.mission_type;
      // A fence or rally-point list is empty: the vehicle has none.
      if (m.mission_type == static_cast<std::uint8_t>(MavMissionType::kMission)) {
        c.count = static_cast<std::uint16_t>(mission_.size());
        c.opaque_id = mission_id();
      } else if (m.mission_type != static_cast<std::uint8_t>(MavMissionType::kFence) &&
                 m.mission_type != static_cast<std::uint8_t>(MavMissionType::kRally)) {
        return ack(from, MavMissionResult::kUnsupported,
                   static_cast<MavMissionType>(m.mission_type));
      }
      hooks_.send(c);
      return;
    }
    case MissionClearAll::kId: {
      const auto m = unpack<MissionClearAll>(f.payload);
      const auto type = static_cast<MavMissionType>(m.mission_type);
      if (type != MavMissionType::kMission && type != MavMissionType::kAll) {
        // No fence or rally points are kept: there is nothing to clear.
        if (type != MavMissionType::kFence && type != MavMissionType::kRally)
          return ack(from, MavMissionResult::kUnsupported, type);
        return ack(from, MavMissionResult::kAccepted, type);
      }
      if (state_ != State::kIdle && !(uploader_ == from)) {
        hooks_.warn("MISSION_CLEAR_ALL from " + from.label() + " refused: an upload from " +
                    uploader_.label() + " is in progress");
        return ack(from, MavMissionResult::kDenied, type);
      }
      if (const std::string why = hooks_.may_change ? hooks_.may_change(from) : ""; !why.empty()) {
        hooks_.warn("MISSION_CLEAR_ALL refused: " + why);
        return ack(from, MavMissionResult::kDenied, type);
      }
      if (state_ == State::kUploading) {
        state_ = State::kIdle;  // the uploader cleared instead
        ++stats_.uploads_cancelled;
      }
      if (state_ == State::kChecking) return ack(from, MavMissionResult::kDenied, type);
      clear(from);
      return ack(from, MavMissionResult::kAccepted, type);
    }
    case MissionAck::kId: {
      const auto m = unpack<MissionAck>(f.payload);
      // The end of a download (nothing to do), or the uploader cancelling its upload.
      if (state_ == State::kUploading && from == uploader_ &&
          m.mission_type == static_cast<std::uint8_t>(MavMissionType::kMission)) {
        state_ = State::kIdle;
        ++stats_.uploads_cancelled;
        hooks_.warn("mission upload from " + from.label() + " cancelled by the ground station (" +
                    mission_result_name(static_cast<MavMissionResult>(m.type)) + ")");
      }
      return;
    }
    default:
      ++stats_.ignored;
      return;
  }
}

void MissionProtocol::on_count(const Peer& from, const MissionCount& m, double now) {
  const auto type = static_cast<MavMissionType>(m.mission_type);
  if (type != MavMissionType::kMission) {
    hooks_.warn("mission upload from " + from.label() + " refused: mission type " +
                std::to_string(m.mission_type) +
                (type == MavMissionType::kFence   ? " (fence)"
                 : type == MavMissionType::kRally ? " (rally points)"
                                                  : "") +
                " is not supported; the vehicle profile's geofence applies");
    ++stats_.uploads_refused;
    return ack(from, MavMissionResult::kUnsupported, type);
  }
  if (state_ == State::kChecking || (state_ == State::kUploading && !(from == uploader_))) {
    hooks_.warn("mission upload from " + from.label() + " refused: busy with the upload from " +
                uploader_.label());
    ++stats_.uploads_refused;
    return ack(from, MavMissionResult::kDenied);
  }
  if (const std::string why = hooks_.may_change ? hooks_.may_change(from) : ""; !why.empty()) {
    state_ = State::kIdle;
    hooks_.warn("mission upload refused: " + why);
    ++stats_.uploads_refused;
    return ack(from, MavMissionResult::kDenied);
  }
  if (state_ == State::kUploading) ++stats_.uploads_cancelled;  // the uploader starts again
  state_ = State::kIdle;
  if (m.count == 0) {  // the specification: an empty upload clears the mission
    clear(from);
    ++stats_.uploads_accepted;
    return ack(from, MavMissionResult::kAccepted);
  }
  if (m.count > kMaxItems - 1) {
    hooks_.warn("mission upload refused: " + std::to_string(m.count) + " items; at most " +
                std::to_string(kMaxItems - 1));
    ++stats_.uploads_refused;
    return ack(from, MavMissionResult::kNoSpace);
  }
  state_ = State::kUploading;
  uploader_ = from;
  count_ = m.count;
  next_ = 0;
  retries_ = 0;
  upload_.clear();
  upload_.reserve(count_);
  answered_ = false;
  request(now);
}

void MissionProtocol::on_item(const Peer& from, std::uint16_t seq, std::uint8_t mission_type,
                              const PlanItem& item, double now) {
  if (mission_type != static_cast<std::uint8_t>(MavMissionType::kMission)) {
    ++stats_.ignored;
    return;
  }
  if (state_ != State::kUploading || !(from == uploader_)) {
    // The last item again after the upload was answered: the MISSION_ACK was lost; say it again.
    if (state_ == State::kIdle && answered_ && from == last_uploader_ && seq + 1 == last_count_) {
      ack(from, last_result_);
      return;
    }
    ++stats_.ignored;
    return;
  }
  if (seq != next_) {
    // Out of sequence (a duplicate, or one ahead of the request): dropped, the expected item
    // requested again (the specification: recoverable, not an error).
    ++stats_.out_of_sequence;
    request(now);
    return;
  }
  upload_.push_back(item);
  ++next_;
  retries_ = 0;
  if (next_ < count_) return request(now);
  state_ = State::kChecking;
  deadline_ = std::numeric_limits<double>::infinity();
  hooks_.check(uploader_, upload_);
}

void MissionProtocol::checked(MavMissionResult result, std::vector<PlanItem> mission) {
  if (state_ != State::kChecking) return;
  state_ = State::kIdle;
  if (result == MavMissionResult::kAccepted) {
    set_mission(std::move(mission));
    ++stats_.uploads_accepted;
  } else {
    ++stats_.uploads_refused;
  }
  last_uploader_ = uploader_;
  last_count_ = count_;
  last_result_ = result;
  answered_ = true;
  upload_.clear();
  ack(uploader_, result);
}

void MissionProtocol::on_request(const Peer& from, std::uint16_t seq, std::uint8_t mission_type) {
  if (mission_type != static_cast<std::uint8_t>(MavMissionType::kMission) ||
      seq >= mission_.size()) {
    hooks_.warn("mission item " + std::to_string(seq) + " requested by " + from.label() +
                ": the mission has " + std::to_string(mission_.size()) + " items");
    return ack(from, MavMissionResult::kInvalidSequence, static_cast<MavMissionType>(mission_type));
  }
  MissionItemInt m = item_message(mission_[seq], seq);
  m.target_system = from.sysid;
  m.target_component = from.compid;
  m.mission_type = mission_type;
  ++stats_.items_sent;
  hooks_.send(m);
}

void MissionProtocol::tick(double now) {
  if (state_ != State::kUploading || now < deadline_) return;
  if (retries_ < timeouts_.retries) {
    ++retries_;
    ++stats_.requests_repeated;
    request(now);
    return;
  }
  state_ = State::kIdle;
  upload_.clear();
  ++stats_.uploads_cancelled;
  hooks_.warn("mission upload from " + uploader_.label() + " cancelled: item " +
              std::to_string(next_) + " of " + std::to_string(count_) + " did not come (" +
              std::to_string(timeouts_.retries + 1) + " requests)");
  ack(uploader_, MavMissionResult::kOperationCancelled);
}

// ---- items and .plan text -----------------------------------------------------------------

MissionItemInt item_message(const PlanItem& it, std::uint16_t seq) {
  MissionItemInt m;
  m.seq = seq;
  m.frame = it.frame;
  m.command = it.command;
  m.autocontinue = it.autocontinue;
  m.param1 = it.param[0];
  m.param2 = it.param[1];
  m.param3 = it.param[2];
  m.param4 = it.param[3];
  m.x = it.x;
  m.y = it.y;
  m.z = it.z;
  return m;
}

PlanItem plan_item(const MissionItemInt& m) {
  return {m.command, m.frame, m.autocontinue, {m.param1, m.param2, m.param3, m.param4}, m.x,
          m.y,       m.z};
}

PlanItem from_float_item(const PlanItem& base, float x, float y, std::uint8_t frame) {
  PlanItem out = base;
  out.frame = frame;
  auto scaled = [&](float v) -> std::int32_t {
    if (std::isnan(v)) return kUnsetCoordinate;
    const double s = is_global_frame(frame) ? 1e7 : frame == kFrameMission ? 1 : 1e4;
    const double r = std::round(static_cast<double>(v) * s);
    return static_cast<std::int32_t>(std::clamp(r, -2147483647.0, 2147483646.0));
  };
  out.x = scaled(x);
  out.y = scaled(y);
  return out;
}

std::string plan_text(const std::vector<PlanItem>& items) {
  json list = json::array();
  for (std::size_t seq = 0; seq < items.size(); ++seq) {
    const PlanItem& it = items[seq];
    json params = json::array();
    for (std::size_t k = 0; k < 4; ++k) params.push_back(float_json(it.param[k]));
    // DO_JUMP names its target by sequence number; the plan, by doJumpId (seq + 1 here).
    if (it.command == kCmdDoJump && params[0].is_number()) params[0] = params[0].get<double>() + 1;
    params.push_back(coordinate_json(it.x, it.frame));
    params.push_back(coordinate_json(it.y, it.frame));
    params.push_back(float_json(it.z));
    list.push_back({{"type", "SimpleItem"},
                    {"command", it.command},
                    {"frame", it.frame},
                    {"autoContinue", it.autocontinue != 0},
                    {"doJumpId", seq + 1},
                    {"params", params}});
  }
  const json plan = {{"fileType", "Plan"},
                     {"version", 1},
                     {"groundStation", "fms mavlink upload"},
                     {"mission", {{"version", 2}, {"items", list}}}};
  return plan.dump(1) + "\n";
}

Result<std::vector<PlanItem>> plan_items(std::string_view plan) {
  const json root = json::parse(plan, nullptr, false);
  if (!root.is_object() || !root.contains("mission") || !root["mission"].is_object() ||
      !root["mission"].contains("items") || !root["mission"]["items"].is_array())
    return fail("the exported plan has no mission.items array");
  std::vector<PlanItem> out;
  const json& items = root["mission"]["items"];
  for (std::size_t k = 0; k < items.size(); ++k) {
    const json& j = items[k];
    const std::string where = "exported item " + std::to_string(k + 1);
    if (!j.is_object() || j.value("type", std::string()) != "SimpleItem" || !j.contains("params") ||
        !j["params"].is_array() || j["params"].size() != 7 || !j.contains("command") ||
        !j["command"].is_number_integer() || !j.contains("frame") ||
        !j["frame"].is_number_integer())
      return fail(where + ": not a SimpleItem with a command, a frame and 7 params");
    if (out.size() >= kMaxItems - 1) return fail("the exported plan has more than 65534 items");
    PlanItem it;
    it.command = static_cast<std::uint16_t>(j["command"].get<int>());
    it.frame = static_cast<std::uint8_t>(j["frame"].get<int>());
    it.autocontinue = j.value("autoContinue", true) ? 1 : 0;
    const json& p = j["params"];
    for (std::size_t i = 0; i < 4; ++i) it.param[i] = static_cast<float>(number_or_nan(p[i]));
    if (it.command == kCmdDoJump && !std::isnan(it.param[0])) it.param[0] -= 1;  // seq
    const double lat = number_or_nan(p[4]), lon = number_or_nan(p[5]);
    if (is_global_frame(it.frame)) {
      it.x = std::isnan(lat) ? kUnsetCoordinate : static_cast<std::int32_t>(std::lround(lat * 1e7));
      it.y = std::isnan(lon) ? kUnsetCoordinate : static_cast<std::int32_t>(std::lround(lon * 1e7));
    } else {
      it.x = std::isnan(lat) ? 0 : static_cast<std::int32_t>(std::lround(lat));
      it.y = std::isnan(lon) ? 0 : static_cast<std::int32_t>(std::lround(lon));
    }
    it.z = static_cast<float>(number_or_nan(p[6]));
    out.push_back(it);
  }
  return out;
}

MavMissionResult mission_result_for(std::string_view message) {
  auto has = [&](std::string_view s) { return message.find(s) != std::string_view::npos; };
  if (message.starts_with("frame ")) return MavMissionResult::kUnsupportedFrame;
  if (const std::size_t at = message.find("param ");
      at != std::string_view::npos && at + 6 < message.size()) {
    const char n = message[at + 6];
    if (n >= '1' && n <= '7')
      return static_cast<MavMissionResult>(static_cast<int>(MavMissionResult::kInvalidParam1) +
                                           (n - '1'));
  }
  if (has("latitude") || has("km from home")) return MavMissionResult::kInvalidParam5X;
  if (has("no VCL counterpart") || has("VCL has no") || has("only loops back") ||
      has("loops must nest") || has("cannot write it as VCL"))
    return MavMissionResult::kUnsupported;
  return MavMissionResult::kError;
}

const char* mission_result_name(MavMissionResult r) {
  static constexpr const char* kNames[] = {"MAV_MISSION_ACCEPTED",
                                           "MAV_MISSION_ERROR",
                                           "MAV_MISSION_UNSUPPORTED_FRAME",
                                           "MAV_MISSION_UNSUPPORTED",
                                           "MAV_MISSION_NO_SPACE",
                                           "MAV_MISSION_INVALID",
                                           "MAV_MISSION_INVALID_PARAM1",
                                           "MAV_MISSION_INVALID_PARAM2",
                                           "MAV_MISSION_INVALID_PARAM3",
                                           "MAV_MISSION_INVALID_PARAM4",
                                           "MAV_MISSION_INVALID_PARAM5_X",
                                           "MAV_MISSION_INVALID_PARAM6_Y",
                                           "MAV_MISSION_INVALID_PARAM7",
                                           "MAV_MISSION_INVALID_SEQUENCE",
                                           "MAV_MISSION_DENIED",
                                           "MAV_MISSION_OPERATION_CANCELLED"};
  const auto i = static_cast<std::size_t>(r);
  return i < std::size(kNames) ? kNames[i] : "MAV_MISSION_RESULT ?";
}

}  // namespace fms::mavlink
