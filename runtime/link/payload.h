// Frame payloads: one JSON object per frame (docs/link.md lists the messages). Parsed only
// after the frame's tag has verified, and then with a nesting limit, so that even a key holder
// cannot make the parser recurse without bound.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "result/result.h"

namespace fms::link {

inline constexpr int kMaxPayloadDepth = 32;

// The object in `text`, or an error saying why not (not JSON, nested deeper than
// kMaxPayloadDepth, not an object).
Result<nlohmann::json> parse_payload(std::string_view text);

// Compact JSON text; strings that are not valid UTF-8 are repaired, never thrown on.
std::string dump_payload(const nlohmann::json& j);

}  // namespace fms::link
