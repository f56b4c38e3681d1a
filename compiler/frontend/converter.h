// Parse tree -> AST: our own types, each node stamped with its source position. The checks and
// lowering never see an ANTLR type.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "VclParser.h"
#include "compiler/ast.h"
#include "compiler/compiler.h"

namespace fms::compiler::frontend {

// Converts one parsed chunk. text is the chunk's text (ascii: all of it is ASCII, so token
// indices are byte offsets); errors go to diagnostics.
void convert_chunk(vcl::gen::VclParser::ChunkContext* tree, const std::string& file,
                   std::vector<Diagnostic>& diagnostics, std::string_view text, bool ascii,
                   std::vector<Statement>& out);

}  // namespace fms::compiler::frontend
