// The translation between MAVLink and the command service, without sockets (endpoint.cpp owns
// those): the telemetry due at a moment, built from the service's snapshot; a received frame
// turned into a console request; the service's reply turned into a COMMAND_ACK.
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
  // A frame that checked (parser).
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
};

}  // namespace fms::mavlink
