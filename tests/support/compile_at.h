// A mission compiled for a vehicle that starts on the ground at `start` (NED m), for the host's
// multi-vehicle tests; every diagnostic, even a warning, fails the test that asked.
#pragma once

#include <string>

#include <gtest/gtest.h>
#include <Eigen/Core>

#include "compiler/compiler.h"

namespace fms::testing {

inline bytecode::Program compile_at(const std::string& name, const std::string& source,
                                    const Eigen::Vector2d& start) {
  compiler::CompileOptions o;
  o.file_name = name;
  o.start.x = start.x();
  o.start.y = start.y();
  o.start.position_given = true;
  compiler::CompileResult r = compiler::compile(source, o);
  EXPECT_TRUE(r.ok);
  for (const auto& d : r.diagnostics) ADD_FAILURE() << compiler::format_diagnostic(d, source);
  return r.program;
}

}  // namespace fms::testing
