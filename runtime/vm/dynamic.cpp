#include "dynamic.h"

namespace fms::vm {

DynamicResult submit_vcl(Sequencer& sequencer, std::string_view source, Placement placement,
                         const profile::VehicleProfile& profile, const std::string& name) {
  const Status now = sequencer.status();
  compiler::CompileOptions options;
  options.file_name = name;
  options.profile = profile;
  options.fragment = true;
  options.threads = 1;
  options.start.x = now.position.x();
  options.start.y = now.position.y();
  options.start.z = now.position.z();
  options.start.heading = now.heading;
  options.start.position_given = true;
  // The fragment starts after what it is placed behind: after a queued Land it must take off.
  bool on_ground = flight::kGroundZ - now.position.z() <= kAirborneAboveM;
  if (placement == Placement::kAppend) on_ground = now.on_ground_after_queue;
  if (placement == Placement::kInsertNext) on_ground = now.on_ground_after_current;
  options.start.airborne = !on_ground;
  if (placement == Placement::kReplaceRest) {
    // It starts now, from the vehicle's velocity; the others start after a mode that may stop.
    options.start.vx = now.velocity.x();
    options.start.vy = now.velocity.y();
    options.start.vz = now.velocity.z();
  }

  compiler::CompileResult compiled = compiler::compile(source, options);
  DynamicResult result;
  result.diagnostics = std::move(compiled.diagnostics);
  if (!compiled.ok) {
    result.error = name + ": rejected, " + std::to_string(compiled.error_count()) + " error(s)";
    return result;
  }
  result.error = sequencer.submit(std::move(compiled.program), placement);
  result.ok = result.error.empty();
  return result;
}

}  // namespace fms::vm
