// The tuned lexer and parser (compiler/frontend/antlr_tuning.h) against the stock ANTLR runtime
// classes: on every mission, every case file and a generated corpus of valid and broken text,
// both must give the same tokens, the same parse tree, and the same diagnostics.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "../seed_missions.h"
#include "antlr4-runtime.h"
#include "compiler/frontend/antlr_tuning.h"
#include "compiler/frontend/converter.h"
#include "compiler/frontend/keywords.h"
#include "compiler/frontend/prescan.h"
#include "compiler/frontend/syntax_errors.h"

namespace fms::compiler::frontend {
namespace {

// The generated lexer as the runtime runs it, with only the keyword retyping added (that is the
// language, not a tuning): the stock simulator, DFA, token factory, nextToken and token stream.
class StockKeywordLexer : public VclLexer {
 public:
  using VclLexer::VclLexer;
  void emit(std::unique_ptr<antlr4::Token> t) override {
    if (t->getType() == IDENT) {
      if (std::size_t kw = keyword_token(trim_blanks(t->getText())); kw != 0)
        static_cast<antlr4::CommonToken*>(t.get())->setType(kw);
    }
    VclLexer::emit(std::move(t));
  }
};

struct TokenRecord {
  std::size_t type, channel, start, stop, line, col, index;
  std::string text;
  bool operator==(const TokenRecord&) const = default;
};

std::string describe(const TokenRecord& t) {
  return "type " + std::to_string(t.type) + " '" + t.text + "' at " + std::to_string(t.line) + ":" +
         std::to_string(t.col) + " [" + std::to_string(t.start) + "," + std::to_string(t.stop) +
         "] ch " + std::to_string(t.channel) + " #" + std::to_string(t.index);
}

std::vector<TokenRecord> records(antlr4::CommonTokenStream& stream) {
  stream.fill();
  std::vector<TokenRecord> out;
  for (antlr4::Token* t : stream.getTokens()) {
    out.push_back({t->getType(), t->getChannel(), t->getStartIndex(), t->getStopIndex(),
                   t->getLine(), t->getCharPositionInLine(), t->getTokenIndex(), t->getText()});
  }
  return out;
}

struct ParseRecord {
  std::string tree;
  std::vector<std::string> diagnostics;
  std::size_t statements = 0;
};

std::vector<std::string> flatten(const std::vector<Diagnostic>& ds) {
  std::vector<std::string> out;
  for (const Diagnostic& d : ds) {
    out.push_back(std::to_string(d.line) + ":" + std::to_string(d.col) + ": " + d.message);
  }
  return out;
}

bool is_ascii(std::string_view text) {
  return std::all_of(text.begin(), text.end(),
                     [](char c) { return static_cast<unsigned char>(c) < 0x80; });
}

// One chunk through the front end's own path (tuned) or the stock classes.
template <class Lexer, class Parser, class Stream>
ParseRecord parse_with(std::string_view text, std::uint32_t first_line, Lexer& lexer) {
  ParseRecord r;
  std::vector<Diagnostic> diagnostics;
  lexer.removeErrorListeners();
  lexer.setLine(first_line);
  Stream tokens(&lexer);
  Parser parser(&tokens);
  parser.removeErrorListeners();
  parser.setErrorHandler(make_error_strategy("t.vcl", diagnostics));
  VclParser::ChunkContext* tree = parser.chunk();
  r.tree = tree->toStringTree(&parser);
  std::vector<Statement> statements;
  convert_chunk(tree, "t.vcl", diagnostics, text, is_ascii(text), statements);
  r.statements = statements.size();
  r.diagnostics = flatten(diagnostics);
  return r;
}

// Chunks compared that had syntax errors, and that had none: the corpus must exercise both.
std::size_t g_chunks_with_errors = 0, g_clean_chunks = 0;

// Returns the number of chunks compared; reports every difference through gtest.
std::size_t compare(const std::string& source, const std::string& what) {
  PreScan scan;
  pre_scan(source, "t.vcl", scan);
  for (const ChunkSpan& c : scan.chunks) {
    const std::string_view text = scan.text.substr(c.begin, c.end - c.begin);
    const bool ascii = is_ascii(text);
    std::vector<TokenRecord> tuned_tokens, stock_tokens;
    {
      antlr4::ANTLRInputStream input(text.data(), text.size());
      KeywordLexer lexer(&input, text, ascii);
      lexer.removeErrorListeners();
      lexer.setLine(c.first_line);
      LexedTokenStream stream(&lexer);
      tuned_tokens = records(stream);
    }
    {
      antlr4::ANTLRInputStream input(text.data(), text.size());
      StockKeywordLexer lexer(&input);
      lexer.removeErrorListeners();
      lexer.setLine(c.first_line);
      antlr4::CommonTokenStream stream(&lexer);
      stock_tokens = records(stream);
    }
    EXPECT_EQ(tuned_tokens.size(), stock_tokens.size()) << what << " line " << c.first_line;
    for (std::size_t i = 0; i < std::min(tuned_tokens.size(), stock_tokens.size()); ++i) {
      if (!(tuned_tokens[i] == stock_tokens[i])) {
        ADD_FAILURE() << what << ": token " << i << " differs: tuned " << describe(tuned_tokens[i])
                      << ", stock " << describe(stock_tokens[i]);
        break;
      }
    }

    ParseRecord tuned, stock;
    {
      antlr4::ANTLRInputStream input(text.data(), text.size());
      KeywordLexer lexer(&input, text, ascii);
      tuned = parse_with<KeywordLexer, TunedParser, LexedTokenStream>(text, c.first_line, lexer);
    }
    {
      antlr4::ANTLRInputStream input(text.data(), text.size());
      StockKeywordLexer lexer(&input);
      stock = parse_with<StockKeywordLexer, VclParser, antlr4::CommonTokenStream>(
          text, c.first_line, lexer);
    }
    EXPECT_EQ(tuned.tree, stock.tree) << what << " line " << c.first_line;
    EXPECT_EQ(tuned.diagnostics, stock.diagnostics) << what << " line " << c.first_line;
    EXPECT_EQ(tuned.statements, stock.statements) << what << " line " << c.first_line;
    ++(stock.diagnostics.empty() ? g_clean_chunks : g_chunks_with_errors);
  }
  return scan.chunks.size();
}

TEST(Differential, MissionsAndCasesLexAndParseAlikeTunedAndStock) {
  const auto seeds = seed_missions();
  ASSERT_GE(seeds.size(), 5u);
  std::size_t chunks = 0;
  for (std::size_t i = 0; i < seeds.size(); ++i)
    chunks += compare(seeds[i], "seed " + std::to_string(i));
  EXPECT_GE(chunks, seeds.size());
}

// Text made of VCL's own pieces in random order and case: mostly well-formed commands, with
// stray tokens, bad characters, non-ASCII text, comments and unbalanced brackets mixed in.
std::string generated(std::mt19937& rng, bool noisy = true) {
  static const std::vector<std::string> kCommands = {
      "TakeoffTo (0, 0, -10) abs",
      "takeoffto (1.5, -2, -3e1) rel",
      "Hover (0, 0, -10) abs heading = 90 deg 3 sec",
      "FlyTo (20, 0, -10) abs vel 4 mps passby autoheading",
      "FLYTO wp rel stopover heading=1.5 rad vel 10 kmph",
      "MoveTo (0, 20, -10) abs vel 3 knots heading = 180 deg",
      "BankToTurn 90 deg radius 20 m vel 5 mps",
      "banktoturn -45 deg 30 ft 8 fps",
      "Land",
      "const v = (2 + 3) * -4 / 2",
      "waypoint wp = (10, 10, -5 - 1)",
      "repeat 3 {\n FlyTo (5, 0, 0) rel\n}",
      "repeat n\n{ Hover (0,0,-5) abs 1 min ; Land }",
  };
  static const std::vector<std::string> kNoise = {
      "(",  ")",     "{",   "}",   ",",      ";",       "=",  "+",   "-",
      "*",  "/",     "1e",  ".5",  "@",      "$",       "é",  "→",   "\t",
      "  ", "# c\n", "//",  "abs", "radius", "x_1",     "9",  "vel", "\r\n",
      "\r", "Hover", "deg", "mph", "kmps",   "HEADING", "\f", "0.",  "1e+3"};
  std::uniform_int_distribution<int> pick(0, 99);
  std::string out;
  const int lines = 1 + pick(rng) % 40;
  for (int l = 0; l < lines; ++l) {
    if (!noisy || pick(rng) < 75) {
      std::string cmd = kCommands[static_cast<std::size_t>(pick(rng)) % kCommands.size()];
      if (pick(rng) < 20) {  // random case
        for (char& ch : cmd)
          if (std::isalpha(static_cast<unsigned char>(ch)) && pick(rng) < 50)
            ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
      }
      if (noisy && pick(rng) < 25) {  // a noise token inside
        const std::size_t at = static_cast<std::size_t>(pick(rng)) % (cmd.size() + 1);
        cmd.insert(at, " " + kNoise[static_cast<std::size_t>(pick(rng)) % kNoise.size()] + " ");
      }
      if (noisy && pick(rng) < 10 && !cmd.empty())
        cmd.erase(static_cast<std::size_t>(pick(rng)) % cmd.size(), 1);
      out += cmd;
    } else {
      for (int k = pick(rng) % 6; k >= 0; --k)
        out += kNoise[static_cast<std::size_t>(pick(rng)) % kNoise.size()] + " ";
    }
    out += pick(rng) < 90 ? "\n" : "; ";
  }
  return out;
}

TEST(Differential, GeneratedCorpusLexesAndParsesAlikeTunedAndStock) {
  std::mt19937 rng(74);
  g_chunks_with_errors = g_clean_chunks = 0;
  for (int i = 0; i < 400; ++i) {
    const std::string src = generated(rng, i % 3 != 0);
    compare(src, "generated #" + std::to_string(i) + ":\n" + src);
    if (HasFailure()) return;  // one reproducer is enough
  }
  EXPECT_GT(g_chunks_with_errors, 100u);
  EXPECT_GT(g_clean_chunks, 20u);
}

// A file long enough to be cut into several chunks, each parsed from its own first line.
TEST(Differential, MultiChunkFileLexesAndParsesAlike) {
  std::mt19937 rng(1);
  std::string src = "TakeoffTo (0, 0, -10) abs\n";
  while (src.size() < 20000) src += generated(rng);
  EXPECT_GT(compare(src, "long file"), 2u);
}

}  // namespace
}  // namespace fms::compiler::frontend

namespace fms::compiler {
namespace {

TEST(Differential, LoadedAntlrRuntimeIsTheOneTheTuningWasWrittenFor) {
  EXPECT_EQ(antlr_runtime_problem(), "");
  EXPECT_EQ(antlr4::RuntimeMetaData::getRuntimeVersion().rfind(VCL_ANTLR_RUNTIME_VERSION, 0), 0u);
}

}  // namespace
}  // namespace fms::compiler
