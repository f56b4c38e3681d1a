#include "compiler/diagnostics_json.h"

namespace fms::compiler {

nlohmann::json diagnostic_json(const Diagnostic& d) {
  const auto optional = [](int v) { return v >= 0 ? nlohmann::json(v) : nlohmann::json(nullptr); };
  return {{"file", d.file},
          {"line", d.line},
          {"col", d.col},
          {"severity", severity_name(d.severity)},
          {"message", d.message},
          {"where", where(d)},
          {"item", optional(d.item)},
          {"instruction", optional(d.instruction)}};
}

nlohmann::json diagnostics_json(const std::vector<Diagnostic>& diagnostics) {
  nlohmann::json out = nlohmann::json::array();
  for (const Diagnostic& d : diagnostics) out.push_back(diagnostic_json(d));
  return out;
}

}  // namespace fms::compiler
