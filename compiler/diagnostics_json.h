// The one diagnostics schema (docs/vcl.md, "Diagnostics as JSON") that every door writes: vclc
// --json, fms fly --json, the console and the link, for VCL source, imported .plan / .waypoints
// files, bytecode through the gate and dynamic-mode fragments alike:
//
//   {"file": "demo.vcl", "line": 7, "col": 3, "severity": "error", "message": "...",
//    "where": "line 7", "item": null, "instruction": null}
//
// Every key is always there: line and col are 0 where the place has none (an item of a .plan,
// the gate's instruction, the file as a whole), item and instruction null where there is none;
// "where" names the place as a person reads it (compiler::where).
#pragma once

#include <vector>

#include <nlohmann/json.hpp>

#include "compiler/compiler.h"

namespace fms::compiler {

nlohmann::json diagnostic_json(const Diagnostic& d);
// An array, in order.
nlohmann::json diagnostics_json(const std::vector<Diagnostic>& diagnostics);

}  // namespace fms::compiler
