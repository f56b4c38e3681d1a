#include "compiler/frontend/keywords.h"

#include "VclParser.h"
#include "compiler/compiler.h"
#include "compiler/frontend.h"

namespace fms::compiler::frontend {

using vcl::gen::VclParser;

namespace {

const Keyword kKeywords[] = {
    {"takeoffto", "TakeoffTo", VclParser::K_TAKEOFFTO},
    {"hover", "Hover", VclParser::K_HOVER},
    {"flyto", "FlyTo", VclParser::K_FLYTO},
    {"moveto", "MoveTo", VclParser::K_MOVETO},
    {"banktoturn", "BankToTurn", VclParser::K_BANKTOTURN},
    {"land", "Land", VclParser::K_LAND},
    {"abs", "abs", VclParser::K_ABS},
    {"rel", "rel", VclParser::K_REL},
    {"heading", "heading=", VclParser::K_HEADING},
    {"autoheading", "autoheading", VclParser::K_AUTOHEADING},
    {"vel", "vel", VclParser::K_VEL},
    {"radius", "radius", VclParser::K_RADIUS},
    {"passby", "passby", VclParser::K_PASSBY},
    {"stopover", "stopover", VclParser::K_STOPOVER},
    {"deg", "deg", VclParser::K_DEG},
    {"rad", "rad", VclParser::K_RAD},
    {"sec", "sec", VclParser::K_SEC},
    {"min", "min", VclParser::K_MIN},
    {"mps", "mps", VclParser::K_MPS},
    {"kmps", "kmps", VclParser::K_KMPS},
    {"kmph", "kmph", VclParser::K_KMPH},
    {"fps", "fps", VclParser::K_FPS},
    {"knots", "knots", VclParser::K_KNOTS},
    {"mph", "mph", VclParser::K_MPH},
    {"m", "m", VclParser::K_M},
    {"ft", "ft", VclParser::K_FT},
    {"const", "const", VclParser::K_CONST},
    {"waypoint", "waypoint", VclParser::K_WAYPOINT},
    {"repeat", "repeat", VclParser::K_REPEAT},
};
constexpr std::size_t kLongestKeyword = 11;

}  // namespace

std::size_t keyword_token(std::string_view word) {
  if (word.size() > kLongestKeyword) return 0;
  char lower[kLongestKeyword];
  for (std::size_t i = 0; i < word.size(); ++i) {
    const char c = word[i];
    lower[i] = (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
  }
  const std::string_view key(lower, word.size());
  for (const Keyword& k : kKeywords) {
    if (key == k.lower) return k.token;
  }
  return 0;
}

const Keyword* keyword_by_token(std::size_t token) {
  for (const Keyword& k : kKeywords) {
    if (k.token == token) return &k;
  }
  return nullptr;
}

std::string_view trim_blanks(std::string_view s) {
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\f'))
    s.remove_suffix(1);
  return s;
}
std::string token_text(antlr4::Token* t) {
  return std::string(trim_blanks(t->getText()));
}

std::string nearest_keyword_spelling(std::string_view word) {
  if (word.size() < 3 || word.size() > 16) return {};
  std::string best;
  std::size_t best_d = 3;
  for (const Keyword& k : kKeywords) {
    const std::string_view spelling = k.token == VclParser::K_HEADING ? "heading" : k.spelling;
    if (spelling.size() < 3) continue;
    const std::size_t d = edit_distance(word, spelling);
    if (d < best_d && d < spelling.size() / 2 + 1) {
      best_d = d;
      best = k.spelling;
    }
  }
  return best;
}

}  // namespace fms::compiler::frontend

namespace fms::compiler {

std::vector<std::string> keywords() {
  std::vector<std::string> out;
  for (const frontend::Keyword& k : frontend::kKeywords) {
    std::string_view spelling = k.spelling;
    if (spelling.ends_with('=')) spelling.remove_suffix(1);  // "heading=": the word is "heading"
    out.emplace_back(spelling);
  }
  return out;
}

}  // namespace fms::compiler
