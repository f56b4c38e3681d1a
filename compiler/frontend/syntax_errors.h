// Syntax errors in person-readable form: an ANTLR error strategy that reports every mistake once,
// in words ("expected a velocity unit (mps, ...)"), and recovers at statement level.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "compiler/compiler.h"

namespace antlr4 {
class ANTLRErrorStrategy;
class Token;
}  // namespace antlr4

namespace fms::compiler::frontend {

// "end of line", "'FlyTo'", ...: a token as messages name it.
std::string token_display(antlr4::Token* t);

// The strategy for one chunk's parser; it appends its diagnostics to out (which must outlive
// it; the file name is copied).
std::shared_ptr<antlr4::ANTLRErrorStrategy> make_error_strategy(const std::string& file,
                                                                std::vector<Diagnostic>& out);

}  // namespace fms::compiler::frontend
