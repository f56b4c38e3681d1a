// Lowering, AST -> bytecode (internal to the compiler library).
#pragma once

#include <string_view>

#include "compiler/compiler.h"

namespace fms::compiler {

// Parses source and lowers it into result.program, appending every diagnostic (unsorted).
void lower(std::string_view source, const CompileOptions& options, CompileResult& result);

}  // namespace fms::compiler
