// The VCL keywords. The lexer reads every keyword as an IDENT and retypes it by its lower-cased
// text (antlr_tuning.h); messages spell keywords as written here.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace antlr4 {
class Token;
}

namespace fms::compiler::frontend {

struct Keyword {
  std::string_view lower;  // how it is looked up
  const char* spelling;    // how messages write it
  std::size_t token;
};

// The keyword token type for a word (any case), or 0 if it is no keyword.
std::size_t keyword_token(std::string_view word);
const Keyword* keyword_by_token(std::size_t token);

// Tokens carry the blanks that follow them (see the lexer in Vcl.g4); this is their text.
std::string_view trim_blanks(std::string_view s);
std::string token_text(antlr4::Token* t);

// The keyword whose spelling is nearest to word, or empty (frontend.h's nearest_keyword).
std::string nearest_keyword_spelling(std::string_view word);

}  // namespace fms::compiler::frontend
