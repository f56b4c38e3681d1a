#include "vm/dynamic.h"

namespace fms::vm {

compiler::StartState fragment_start(const Status& now, Placement placement) {
  compiler::StartState start;
  start.x = now.position.x();
  start.y = now.position.y();
  start.z = now.position.z();
  start.heading = now.heading;
  start.position_given = true;
  // The fragment starts after what it is placed behind: after a queued Land it must take off.
  bool on_ground = flight::kGroundZ - now.position.z() <= kAirborneAboveM;
  if (placement == Placement::kAppend) on_ground = now.on_ground_after_queue;
  if (placement == Placement::kInsertNext) on_ground = now.on_ground_after_current;
  start.airborne = !on_ground;
  if (placement == Placement::kReplaceRest) {
    // It starts now, from the vehicle's velocity; the others start after a mode that may stop.
    start.vx = now.velocity.x();
    start.vy = now.velocity.y();
    start.vz = now.velocity.z();
  }
  return start;
}

namespace {

// The gate, then the queue. The fragment is checked against the state it was compiled for.
DynamicResult gate_and_queue(Sequencer& sequencer, bytecode::Program program, Placement placement,
                             const profile::VehicleProfile& profile,
                             const compiler::StartState& start, const std::string& name,
                             DynamicResult result) {
  std::vector<compiler::Diagnostic> gate =
      compiler::check_program(program, profile, start, name, /*fragment=*/true);
  const std::size_t errors = compiler::error_count(gate);
  if (errors > 0) {
    for (compiler::Diagnostic& d : gate) result.diagnostics.push_back(std::move(d));
    result.error = name + ": refused by the gate, " + std::to_string(errors) + " error(s)";
    return result;
  }
  if (const Result<> queued = sequencer.submit(std::move(program), placement); !queued) {
    result.error = queued.error().text();
    return result;
  }
  result.ok = true;
  return result;
}

}  // namespace

DynamicResult submit_vcl(Sequencer& sequencer, std::string_view source, Placement placement,
                         const profile::VehicleProfile& profile, const std::string& name) {
  compiler::CompileOptions options;
  options.file_name = name;
  options.profile = profile;
  options.fragment = true;
  options.threads = 1;
  options.start = fragment_start(sequencer.status(), placement);

  compiler::CompileResult compiled = compiler::compile(source, options);
  DynamicResult result;
  const std::size_t errors = compiled.error_count();  // before the diagnostics move out
  result.diagnostics = std::move(compiled.diagnostics);
  if (!compiled.ok) {
    result.error = name + ": rejected, " + std::to_string(errors) + " error(s)";
    return result;
  }
  // The compiler applied the same envelope; the gate is the one door every fragment passes.
  return gate_and_queue(sequencer, std::move(compiled.program), placement, profile, options.start,
                        name, std::move(result));
}

DynamicResult submit(Sequencer& sequencer, bytecode::Program fragment, Placement placement,
                     const profile::VehicleProfile& profile, const std::string& name) {
  return gate_and_queue(sequencer, std::move(fragment), placement, profile,
                        fragment_start(sequencer.status(), placement), name, {});
}

}  // namespace fms::vm
