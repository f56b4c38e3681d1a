// The server's view of one TCP connection (private to fms_link: server.cpp and authority.cpp).
#pragma once

#include <cstdio>
#include <string>

#include "link/frame.h"
#include "link/server.h"

namespace fms::link {

struct Server::Connection {
  Connection(int fd_, std::uint32_t id, std::string peer_, const Key& key, double t)
      : fd(fd_),
        link_id(id),
        peer(std::move(peer_)),
        reader(key),
        state(id, false),
        opened_at(t),
        last_frame_at(t) {}
  int fd;
  std::uint32_t link_id;
  std::string peer;
  FrameReader reader;
  LinkState state;
  std::uint64_t out_counter = 0;
  std::string out;  // bytes queued to send, from out_pos
  std::size_t out_pos = 0;
  bool authenticated = false;
  bool closing = false;  // flush what is queued (a refusal), then close
  bool dead = false;     // closed; removed at the end of the loop iteration
  double opened_at, last_frame_at, closing_since = 0;
  double partial_since = -1;    // when the frame the reader holds part of began; < 0: none
  bool drained = true;          // the last read emptied the socket (no bytes waiting unread)
  std::uint64_t frames_in = 0;  // frames cut from the stream, whether accepted or refused
  int refusals = 0;

  std::size_t queued() const { return out.size() - out_pos; }
  std::string name() const { return "link " + std::to_string(link_id) + " (" + peer + ")"; }
};

inline std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g s", s);
  return buf;
}

}  // namespace fms::link
