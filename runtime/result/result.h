// The one result type for fallible calls across the libraries: a value, or an Error that says
// what went wrong and, where it helps, where (file, line, column). Exceptions stay for
// programming errors only (a precondition broken, as reading the value of a failed result).
//
//   fms::Result<Program> load(...);          // a Program, or why not
//   fms::Result<> verify(...);               // nothing, or why not
//   if (auto r = load(...)) use(*r); else report(r.error().text());
//   return fms::fail("bad bytecode (...)");  // in a function returning any Result
//
// Its members carry std::expected's (C++23) names and meanings (has_value, value, error,
// operator*, value_or; fail() for std::unexpected), so that a move to std::expected, once the
// project leaves C++20, is a change of this header and of fail()'s callers' spelling alone.
//
// Reports are the one other shape, on purpose: a call whose answer is a list of findings, with
// warnings on success too, returns the findings and `ok` (no errors) rather than a Result, so that
// a caller never loses the warnings of an accepted mission: compiler::CompileResult,
// exchange::ImportResult, loader::LoadedMission, vm::DynamicResult (host::CommandResult).
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>

namespace fms {

// Where an error is: a file (or another name for the input, such as a fragment's), and a
// 1-based line and column when known (0: not known).
struct Location {
  Location() = default;
  explicit Location(std::string file_name, std::uint32_t line_1 = 0, std::uint32_t col_1 = 0)
      : file(std::move(file_name)), line(line_1), col(col_1) {}
  std::string file;
  std::uint32_t line = 0;
  std::uint32_t col = 0;
  bool operator==(const Location&) const = default;
};

// What kind of failure: the input was refused (exit status 1 at a command line), or it could
// not be read or written at all (I/O, exit status 2).
enum class ErrorKind : std::uint8_t { kRejected, kIo };

struct Error {
  explicit Error(std::string text, std::optional<Location> at = std::nullopt,
                 ErrorKind of_kind = ErrorKind::kRejected)
      : message(std::move(text)), where(std::move(at)), kind(of_kind) {}
  std::string message;
  std::optional<Location> where;
  ErrorKind kind = ErrorKind::kRejected;
  // What failed, as a word callers may branch on or print (a script error's "syntax",
  // "instruction_budget", ...); empty where the message says all.
  std::string code;

  // "file:line:col: message", "file:line: message", "file: message" or "message".
  std::string text() const {
    if (!where || where->file.empty()) return message;
    std::string s = where->file;
    if (where->line > 0) s += ":" + std::to_string(where->line);
    if (where->line > 0 && where->col > 0) s += ":" + std::to_string(where->col);
    return s + ": " + message;
  }
  bool io() const { return kind == ErrorKind::kIo; }
  bool operator==(const Error&) const = default;
};

// The failed side of a Result, as std::unexpected is std::expected's.
struct Failure {
  Error error;
};

inline Failure fail(Error error) {
  return {std::move(error)};
}
inline Failure fail(std::string message, std::optional<Location> where = std::nullopt,
                    ErrorKind kind = ErrorKind::kRejected) {
  return {Error(std::move(message), std::move(where), kind)};
}

// Thrown when the value of a failed result (or the error of a good one) is read: a programming
// error, as std::bad_expected_access is.
class BadResultAccess : public std::logic_error {
 public:
  explicit BadResultAccess(const Error& e)
      : std::logic_error("the value of a failed result was read (" + e.text() + ")") {}
  BadResultAccess() : std::logic_error("the error of a successful result was read") {}
};

template <class T = void>
class [[nodiscard]] Result {
  static_assert(!std::is_reference_v<T> && !std::is_same_v<std::remove_cv_t<T>, Error>);

 public:
  using value_type = T;
  using error_type = Error;

  Result() requires std::is_default_constructible_v<T> : v_(std::in_place_index<0>) {}
  Result(const T& value) : v_(std::in_place_index<0>, value) {}          // NOLINT: implicit
  Result(T&& value) : v_(std::in_place_index<0>, std::move(value)) {}    // NOLINT: implicit
  Result(Failure f) : v_(std::in_place_index<1>, std::move(f.error)) {}  // NOLINT: implicit

  bool has_value() const { return v_.index() == 0; }
  explicit operator bool() const { return has_value(); }

  T& value() & { return checked(), std::get<0>(v_); }
  const T& value() const& { return checked(), std::get<0>(v_); }
  T&& value() && { return checked(), std::get<0>(std::move(v_)); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }
  T&& operator*() && { return std::move(*this).value(); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  template <class U>
  T value_or(U&& fallback) const& {
    return has_value() ? std::get<0>(v_) : static_cast<T>(std::forward<U>(fallback));
  }

  const Error& error() const {
    if (has_value()) throw BadResultAccess();
    return std::get<1>(v_);
  }

 private:
  void checked() const {
    if (!has_value()) throw BadResultAccess(std::get<1>(v_));
  }
  std::variant<T, Error> v_;
};

// Success with nothing to return, or an Error.
template <>
class [[nodiscard]] Result<void> {
 public:
  using value_type = void;
  using error_type = Error;

  Result() = default;
  Result(Failure f) : error_(std::move(f.error)) {}  // NOLINT: implicit

  bool has_value() const { return !error_; }
  explicit operator bool() const { return has_value(); }
  void value() const {
    if (error_) throw BadResultAccess(*error_);
  }
  const Error& error() const {
    if (!error_) throw BadResultAccess();
    return *error_;
  }

 private:
  std::optional<Error> error_;
};

}  // namespace fms
