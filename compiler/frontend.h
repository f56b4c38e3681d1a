// The VCL front end: source text -> AST, through the ANTLR parser generated from Vcl.g4.
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "compiler/ast.h"
#include "compiler/compiler.h"

namespace fms::compiler {

// The statements of one chunk (a run of whole top-level statements) and the syntax errors
// found in it, in source order.
struct ChunkAst {
  std::vector<Statement> statements;
  std::vector<Diagnostic> diagnostics;
};

// Parses the whole source, handing each chunk to on_chunk in source order (so memory stays
// bounded by the chunks in flight, not the file). threads = 0 picks min(2, cores).
void parse(std::string_view source, const std::string& file_name, unsigned threads,
           const std::function<void(ChunkAst&&)>& on_chunk);

// Edit distance, for "did you mean" hints.
std::size_t edit_distance(std::string_view a, std::string_view b);

// The keyword whose spelling is nearest to word (lower-cased), or empty if none is close.
std::string nearest_keyword(std::string_view word);

}  // namespace fms::compiler
