#include "cli/cli.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

namespace fms::cli {

namespace {

constexpr std::size_t kWidth = 96;         // help lines wrap before this column
constexpr std::size_t kOptionColumn = 24;  // an option's help starts here

// `text` wrapped at kWidth: the first line after `first` characters already written, the
// others indented by `indent`; a '\n' in the text starts a new line.
std::string wrap(const std::string& text, std::size_t first, std::size_t indent) {
  std::string out;
  std::size_t column = first;
  std::istringstream lines(text);
  std::string line;
  bool first_line = true;
  while (std::getline(lines, line)) {
    if (!first_line) {
      out += "\n" + std::string(indent, ' ');
      column = indent;
    }
    first_line = false;
    std::istringstream words(line);
    std::string word;
    bool line_start = true;
    while (words >> word) {
      if (!line_start && column + 1 + word.size() > kWidth) {
        out += "\n" + std::string(indent, ' ');
        column = indent;
        line_start = true;
      }
      if (!line_start) {
        out += ' ';
        ++column;
      }
      out += word;
      column += word.size();
      line_start = false;
    }
  }
  return out;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

// "-o, --out FILE" or "MISSION".
std::string option_head(const CLI::Option* o) {
  if (o->get_positional()) return o->get_name(true, false);
  std::string names;
  for (const std::string& s : o->get_snames()) names += (names.empty() ? "-" : ", -") + s;
  for (const std::string& l : o->get_lnames()) names += (names.empty() ? "--" : ", --") + l;
  if (o->get_type_size() != 0 && !o->get_type_name().empty()) names += " " + o->get_type_name();
  return names;
}

// In the usage line: "--key FILE", "MISSION...", "[FILE]".
std::string usage_word(const CLI::Option* o) {
  std::string w = option_head(o);
  if (o->get_positional() && o->get_expected_max() >= CLI::detail::expected_max_vector_size)
    w += "...";
  return o->get_required() ? w : "[" + w + "]";
}

class Style final : public CLI::Formatter {
 public:
  std::string make_help(const CLI::App* app, std::string name, CLI::AppFormatMode) const override {
    std::string out = usage(app, name) + "\n";
    if (!app->get_description().empty()) out += "\n" + wrap(app->get_description(), 0, 0) + "\n";
    const auto positionals = app->get_options(
        [](const CLI::Option* o) { return o->get_positional() && !o->get_description().empty(); });
    if (!positionals.empty()) out += "\narguments:\n" + list(positionals);
    std::vector<std::string> groups;  // "Options" (CLI11's, the help flag's) is "options"
    for (const std::string& group : app->get_groups())
      if (!group.empty() && std::find(groups.begin(), groups.end(), lower(group)) == groups.end())
        groups.push_back(lower(group));
    for (const std::string& group : groups) {
      const auto options = app->get_options([&](const CLI::Option* o) {
        return o->nonpositional() && lower(o->get_group()) == group;
      });
      if (!options.empty()) out += "\n" + group + ":\n" + list(options);
    }
    const auto subcommands = app->get_subcommands([](const CLI::App* s) {
      return !s->get_disabled() && !s->get_name().empty() && s->get_group() != "";
    });
    if (!subcommands.empty()) {
      out += "\ncommands:\n";
      for (const CLI::App* s : subcommands) {
        std::string head = "  " + s->get_name();
        head.resize(std::max(head.size() + 2, std::size_t{12}), ' ');
        out += head + wrap(s->get_description(), head.size(), 12) + "\n";
      }
    }
    if (!app->get_footer().empty()) out += "\n" + wrap(app->get_footer(), 0, 0) + "\n";
    return out;
  }

 private:
  static std::string usage(const CLI::App* app, const std::string& name) {
    std::string line = "usage: " + name;
    const std::size_t indent = std::min<std::size_t>(line.size() + 1, 24);
    std::vector<std::string> words;
    if (app->get_require_subcommand_min() > 0) words.push_back("COMMAND");
    bool optional = false;
    for (const CLI::Option* o : app->get_options()) {
      if (o->get_positional()) continue;
      if (o->get_required())
        words.push_back(usage_word(o));
      else
        optional = true;
    }
    for (const CLI::Option* o : app->get_options())
      if (o->get_positional()) words.push_back(usage_word(o));
    if (optional) words.push_back("[options]");
    if (app->get_require_subcommand_min() > 0) words.push_back("[ARGS...]");
    std::string joined;
    for (const std::string& w : words) {
      std::string glued = w;  // "--key FILE" stays on one line
      std::replace(glued.begin(), glued.end(), ' ', '\x1f');
      joined += (joined.empty() ? "" : " ") + glued;
    }
    std::string out = line + (joined.empty() ? "" : " " + wrap(joined, line.size() + 1, indent));
    std::replace(out.begin(), out.end(), '\x1f', ' ');
    return out;
  }

  static std::string list(const std::vector<const CLI::Option*>& options) {
    std::string out;
    for (const CLI::Option* o : options) {
      std::string head = "  " + option_head(o);
      std::string help = o->get_description();
      if (!o->get_default_str().empty()) help += " (default " + o->get_default_str() + ")";
      if (head.size() + 2 > kOptionColumn) {
        out += head + "\n";
        head.clear();
      }
      head.resize(kOptionColumn, ' ');
      out += head + wrap(help, kOptionColumn, kOptionColumn) + "\n";
    }
    return out;
  }
};

bool finite_number(const std::string& text, double& v) {
  std::size_t used = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    return false;
  }
  return used == text.size() && std::isfinite(v);
}

}  // namespace

void style(CLI::App& app, const std::string& footer) {
  app.formatter(std::make_shared<Style>());
  app.set_help_flag("-h,--help", "this text");
  app.option_defaults()->group("options");
  app.footer(footer);
  app.allow_extras();  // run() names an unknown option itself, in the tools' words
}

std::vector<std::string> arguments(int argc, char** argv) {
  return std::vector<std::string>(argv + std::min(argc, 1), argv + argc);
}

std::string command_name(const CLI::App& app) {
  std::string name = app.get_name();
  for (const CLI::App* a = &app; !a->get_subcommands().empty();) {
    a = a->get_subcommands().front();
    name += " " + a->get_name();
  }
  return name;
}

void usage_error(const std::string& option, const std::string& why) {
  throw CLI::ValidationError(option, why);
}

void usage_error(const std::string& why) {
  throw CLI::ValidationError(why);
}

namespace {

// The first argument of the command line no option or argument declared takes, in the tools'
// words, or "".
std::string unknown_argument(const CLI::App& app) {
  for (const CLI::App* a = &app;; a = a->get_subcommands().front()) {
    const std::vector<std::string> extra = a->remaining();
    if (!extra.empty()) {
      const std::string& x = extra.front();
      return x.size() > 1 && x[0] == '-' ? "unknown option '" + x + "'"
                                         : "unexpected argument '" + x + "'";
    }
    if (a->get_subcommands().empty()) return "";
  }
}

}  // namespace

int run(CLI::App& app, const std::vector<std::string>& args, const std::function<int()>& then) {
  try {
    app.parse(std::vector<std::string>(args.rbegin(), args.rend()));
    if (const std::string unknown = unknown_argument(app); !unknown.empty())
      throw CLI::ValidationError(unknown);
    return then();
  } catch (const CLI::CallForHelp&) {
    std::fputs(app.help().c_str(), stdout);
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    // An unknown option explains a missing argument ("--bogus FILE": FILE taken as the
    // mission), so it is said first.
    std::string why = unknown_argument(app);
    if (why.empty()) why = e.what();
    // CLI11's "--key: 1 required FILE missing", for the option last on the line.
    if (dynamic_cast<const CLI::ArgumentMismatch*>(&e) &&
        why.find(" required ") != std::string::npos && why.ends_with(" missing"))
      why = why.substr(0, why.find(": ")) + " needs a value";
    const std::string name = command_name(app);
    std::fprintf(stderr, "%s: error: %s\nrun '%s --help' for the options\n", name.c_str(),
                 why.c_str(), name.c_str());
    print_json_error(args, name, why, "usage");
    return kExitUsage;
  }
}

bool asks_for_json(const std::vector<std::string>& args) {
  return std::find(args.begin(), args.end(), "--json") != args.end();
}

void print_json_error(const std::vector<std::string>& args, const std::string& command,
                      const std::string& error, const std::string& kind) {
  if (!asks_for_json(args)) return;
  const nlohmann::json j = {{"ok", false}, {"command", command}, {"error", error}, {"kind", kind}};
  std::fputs((j.dump(2) + "\n").c_str(), stdout);
  std::fflush(stdout);
}

const CLI::Validator kFinite(
    [](std::string& text) {
      double v = 0;
      return finite_number(text, v) ? std::string() : "'" + text + "' is not a number";
    },
    "");

const CLI::Validator kPositive(
    [](std::string& text) {
      double v = 0;
      if (!finite_number(text, v)) return "'" + text + "' is not a number";
      return v > 0 ? std::string() : "must be > 0, not " + text;
    },
    "");

const CLI::Validator kNonNegative(
    [](std::string& text) {
      double v = 0;
      if (!finite_number(text, v)) return "'" + text + "' is not a number";
      return v >= 0 ? std::string() : "must be >= 0, not " + text;
    },
    "");

CLI::Validator integer_in(long long lo, long long hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) {
        double v = 0;
        if (!finite_number(text, v) || v != std::floor(v))
          return "'" + text + "' is not an integer";
        if (v < static_cast<double>(lo) || v > static_cast<double>(hi))
          return "must be in " + std::to_string(lo) + ".." + std::to_string(hi) + ", not " + text;
        text = std::to_string(static_cast<long long>(v));  // "1e3" converts as 1000
        return std::string();
      },
      "");
}

const CLI::Validator kNonNegativeInteger = integer_in(0, 9'000'000'000'000'000LL);

CLI::Validator one_of(const std::vector<std::string>& words) {
  return CLI::Validator(
      [words](std::string& text) {
        if (std::find(words.begin(), words.end(), text) != words.end()) return std::string();
        std::string list;
        for (std::size_t i = 0; i < words.size(); ++i)
          list += (i == 0 ? "" : i + 1 == words.size() ? " or " : ", ") + words[i];
        return "'" + text + "' is not " + list;
      },
      "");
}

CLI::Validator number_list(std::size_t min, std::size_t max, const std::string& form) {
  return CLI::Validator(
      [min, max, form](std::string& text) {
        std::size_t count = 0;
        std::stringstream ss(text);
        std::string item;
        bool numbers_only = !text.empty() && text.back() != ',';
        while (numbers_only && std::getline(ss, item, ',')) {
          double v = 0;
          numbers_only = finite_number(item, v);
          ++count;
        }
        if (numbers_only && count >= min && count <= max) return std::string();
        return "'" + text + "' is not " + form;
      },
      "");
}

std::vector<double> numbers(const std::string& list) {
  std::vector<double> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(std::stod(item));
  return out;
}

bool takes_stdout(const std::vector<std::pair<std::string, std::string>>& outputs, bool json) {
  const std::string* first = nullptr;
  for (const auto& [option, file] : outputs) {
    if (!is_stdout(file)) continue;
    if (json)
      usage_error(option, "- is standard output, which --json holds for its object; name a file");
    if (first != nullptr)
      usage_error(*first + " and " + option + " both write standard output (-); one may");
    first = &option;
  }
  return first != nullptr;
}

bool is_terminal(std::FILE* stream) {
  return ::isatty(::fileno(stream)) == 1;
}

}  // namespace fms::cli
