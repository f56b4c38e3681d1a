// The front end: pre-scan (UTF-8, chunking, nesting guards) -> ANTLR lexer and parser per
// chunk -> our AST. Syntax errors are reported in person-readable form, every one in the file,
// with recovery at statement level (clox's panic mode / synchronize). Its parts, in order:
// frontend/prescan, frontend/antlr_tuning (lexer and parser), frontend/syntax_errors,
// frontend/converter; the keywords are in frontend/keywords.
#include "compiler/frontend.h"

#include <algorithm>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <thread>

#include "compiler/frontend/antlr_tuning.h"
#include "compiler/frontend/converter.h"
#include "compiler/frontend/keywords.h"
#include "compiler/frontend/prescan.h"
#include "compiler/frontend/syntax_errors.h"

namespace fms::compiler {
namespace {

using namespace frontend;

ChunkAst parse_chunk(std::string_view text, std::uint32_t first_line, const std::string& file) {
  ChunkAst result;
  const bool ascii = std::all_of(text.begin(), text.end(),
                                 [](char c) { return static_cast<unsigned char>(c) < 0x80; });
  antlr4::ANTLRInputStream input(text.data(), text.size());
  KeywordLexer lexer(&input, text, ascii);
  lexer.removeErrorListeners();
  lexer.setLine(first_line);
  LexedTokenStream tokens(&lexer);
  TunedParser parser(&tokens);
  parser.removeErrorListeners();
  parser.setErrorHandler(make_error_strategy(file, result.diagnostics));
  VclParser::ChunkContext* tree = nullptr;
  try {
    tree = parser.chunk();
  } catch (const std::exception& e) {
    // The strategy never lets an error escape the chunk; if one does, say so, do not crash.
    result.diagnostics.push_back(
        {file, first_line, 1, Severity::kError, std::string("internal parser error: ") + e.what()});
    return result;
  }
  convert_chunk(tree, file, result.diagnostics, text, ascii, result.statements);
  return result;
}

}  // namespace

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (same ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string nearest_keyword(std::string_view word) {
  return nearest_keyword_spelling(word);
}

const std::string& antlr_runtime_problem() {
  // A different runtime behind the same shared-library name would change the internals that
  // frontend/antlr_tuning.h overrides: refuse to parse rather than parse wrongly.
  static const std::string problem = [] {
    const std::string loaded = antlr4::RuntimeMetaData::getRuntimeVersion();
    const std::string built = VCL_ANTLR_RUNTIME_VERSION;
    if (loaded == built || loaded.rfind(built + ".", 0) == 0) return std::string();
    return "the ANTLR C++ runtime loaded is version " + loaded +
           ", but this front end was built and tested for " + built +
           " (see grammar/CMakeLists.txt); refusing to parse";
  }();
  return problem;
}

void parse(std::string_view source, const std::string& file_name, unsigned threads,
           const std::function<void(ChunkAst&&)>& on_chunk) {
  if (const std::string& problem = antlr_runtime_problem(); !problem.empty()) {
    ChunkAst failed;
    failed.diagnostics.push_back({file_name, 1, 1, Severity::kError, problem});
    on_chunk(std::move(failed));
    return;
  }
  PreScan scan;
  pre_scan(source, file_name, scan);
  if (!scan.diagnostics.empty()) {
    ChunkAst pre;
    pre.diagnostics = std::move(scan.diagnostics);
    on_chunk(std::move(pre));
  }
  const std::size_t n = scan.chunks.size();
  if (threads == 0) threads = std::clamp(std::thread::hardware_concurrency(), 1u, 2u);
  if (n <= 1 || threads <= 1) {
    for (const ChunkSpan& c : scan.chunks) {
      on_chunk(parse_chunk(scan.text.substr(c.begin, c.end - c.begin), c.first_line, file_name));
    }
    return;
  }

  // Workers parse ahead of the consumer by at most `window` chunks, so memory stays bounded.
  const std::size_t window = 4 * threads;
  std::vector<std::optional<ChunkAst>> slots(n);
  std::mutex mu;
  std::condition_variable produced, consumed;
  std::size_t next_to_parse = 0;
  std::size_t next_to_consume = 0;
  auto worker = [&] {
    for (;;) {
      std::size_t i = 0;
      {
        std::unique_lock lock(mu);
        consumed.wait(
            lock, [&] { return next_to_parse >= n || next_to_parse < next_to_consume + window; });
        if (next_to_parse >= n) return;
        i = next_to_parse++;
      }
      const ChunkSpan& c = scan.chunks[i];
      ChunkAst ast =
          parse_chunk(scan.text.substr(c.begin, c.end - c.begin), c.first_line, file_name);
      {
        std::lock_guard lock(mu);
        slots[i] = std::move(ast);
      }
      produced.notify_all();
    }
  };
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (std::size_t i = 0; i < n; ++i) {
    ChunkAst ast;
    {
      std::unique_lock lock(mu);
      produced.wait(lock, [&] { return slots[i].has_value(); });
      ast = std::move(*slots[i]);
      slots[i].reset();
      next_to_consume = i + 1;
    }
    consumed.notify_all();
    on_chunk(std::move(ast));
  }
  for (std::thread& t : pool) t.join();
}

}  // namespace fms::compiler
