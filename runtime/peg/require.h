// A precondition of the game's rules checked at a library face (private to fms_peg and
// fms_peg_flight): a bad argument is an std::invalid_argument carrying `message`.
#pragma once

#include <stdexcept>
#include <string>

namespace fms::peg {

inline void require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument(message);
}

}  // namespace fms::peg
