// The translation between MAVLink and the command service, without sockets (endpoint.cpp owns
// those): the telemetry due at a moment, built from the service's snapshot; a received frame
// turned into a console request; the service's reply turned into a COMMAND_ACK; each vehicle's
// mission protocol (mission.h), whose uploads become the console's `load` of a .plan.
#pragma once

#include <GeographicLib/LocalCartesian.hpp>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mavlink/endpoint.h"
#include "mavlink/frame.h"
#include "mavlink/mission.h"

namespace fms::mavlink {

class Door {
 public:
  using Send = std::function<void(std::vector<std::uint8_t> frame)>;  // to every peer
  // `wake` is called from any thread when a reply has come (the loop then calls tick).
  Door(link::Service& service, const EndpointOptions& options, Send send,
       std::function<void()> wake);
  ~Door();
  Door(const Door&) = delete;
  Door& operator=(const Door&) = delete;

  // Sends what is due at `now_s` (steady seconds): telemetry, STATUSTEXT for what changed, and
  // the COMMAND_ACK of every reply that has come.
  void tick(double now_s);
  // A frame that checked (parser). Mission-protocol time-outs count from the last tick's time.
  void receive(const Frame& frame);
  // When tick next has something to send.
  double next_due_s() const { return next_due_s_; }
  void add_to(EndpointStats& stats) const;

  // One command as both COMMAND_LONG and COMMAND_INT carry it.
  struct Command {
    std::uint16_t id = 0;
    float param[7] = {0, 0, 0, 0, 0, 0, 0};  // params 5 and 6 as degrees for COMMAND_INT
    std::uint8_t from_sysid = 0, from_compid = 0;
  };

 private:
  struct Vehicle;
  struct Replies;  // the acknowledgements waiting to be sent, shared with the Respond functions
  void command(std::size_t vehicle, const Command& c);
  // Which vehicle a frame addressed to (target_system, target_component) is for; false when it
  // is for none of ours.
  bool vehicle_for(std::uint8_t target_system, std::uint8_t target_component, std::size_t& i);
  MissionProtocol& mission(std::size_t vehicle);
  // An upload of vehicle i is whole: the console's `load` of its .plan (mission.h).
  void check_upload(std::size_t vehicle, const Peer& from, const std::vector<PlanItem>& items);
  void upload_checked(std::size_t vehicle, const nlohmann::json& reply, const std::string& plan,
                      const std::vector<PlanItem>& items, const nlohmann::json& status);
  // What a download gives once the service has loaded `plan`: the items the loaded program
  // exports as (`vclc --emit plan`), compiled from the vehicle's state `status` as the service
  // did; the uploaded items themselves if that fails (said in the log).
  std::vector<PlanItem> exported_items(std::size_t vehicle, const std::string& plan,
                                       const std::vector<PlanItem>& items,
                                       const nlohmann::json& status);
  void set_current(std::size_t vehicle, const MissionSetCurrent& m);
  void mission_telemetry(std::size_t vehicle, const nlohmann::json& status, double now_s, bool due);
  // "" when `from` may send a request that needs command authority now (it takes command when
  // nobody commands), else why not.
  std::string authority_for(std::uint8_t sysid, std::uint8_t compid);
  void heard_from(std::uint8_t sysid, std::uint8_t compid);
  // MAV_CMD_SET_MESSAGE_INTERVAL / REQUEST_MESSAGE: the stream of a message id (its rate and
  // each vehicle's next time), false for a message not streamed.
  static bool stream_of(std::uint32_t message_id, double Rates::*& rate, double Vehicle::*& next);
  void ack(const Command& c, std::uint8_t sysid, MavResult result);
  void status_text(std::uint8_t sysid, MavSeverity severity, const std::string& text);
  void telemetry(std::size_t i, const nlohmann::json& status, double now_s);
  void events(std::size_t i, const nlohmann::json& status);
  template <class T>
  void emit(std::size_t vehicle, const T& message);
  std::uint8_t sysid(std::size_t vehicle) const;
  Vehicle& vehicle(std::size_t i);

  link::Service& service_;
  EndpointOptions opt_;
  Send send_;
  std::function<void()> wake_;
  GeographicLib::LocalCartesian frame_;
  std::vector<std::unique_ptr<Vehicle>> vehicles_;
  nlohmann::json snapshot_;  // the last status of every vehicle
  double next_due_s_ = 0;
  std::shared_ptr<Replies> replies_;
  std::uint16_t text_id_ = 0;
  EndpointStats counts_;
  double now_ = 0;  // the last tick's
  Rates rates_;     // the streams' rates now (SET_MESSAGE_INTERVAL changes them)
  // The ground stations that are parties of the link server's command authority, by system
  // and component id (EndpointOptions::authority).
  std::map<std::pair<std::uint8_t, std::uint8_t>, std::uint32_t> parties_;
};

}  // namespace fms::mavlink
