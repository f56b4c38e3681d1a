#include "link/payload.h"

namespace fms::link {

namespace {

// The deepest nesting of arrays and objects outside strings; stops counting past `limit`.
int nesting_depth(std::string_view text, int limit) {
  int depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (char c : text) {
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > deepest) deepest = depth;
      if (deepest > limit) return deepest;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

}  // namespace

Result<nlohmann::json> parse_payload(std::string_view text) {
  if (nesting_depth(text, kMaxPayloadDepth) > kMaxPayloadDepth) {
    return fail("payload nested deeper than " + std::to_string(kMaxPayloadDepth) + " levels");
  }
  nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) {
    return fail("payload is not JSON");
  }
  if (!j.is_object()) {
    return fail("payload is not a JSON object");
  }
  return j;
}

std::string dump_payload(const nlohmann::json& j) {
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace fms::link
