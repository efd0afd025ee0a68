// Expected failures (bad files, bad parameters, full disks) travel as Error values that name the
// file and the element; bugs go through LUCENT_CHECK (check.h). Nothing here throws.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace lucent {

// What went wrong, written for the person who gave the input: "bunny.glb: accessor 3 (indices)
// refers to vertex 40211, but the mesh has 35947".
struct Error {
  enum class Kind { BadInput, Runtime };
  Kind kind = Kind::BadInput;
  std::string message;
  // The setting that changes the outcome, by name ("overwrite", "rerun"): the command line shows
  // it as its flag, a window as its control. Messages below app/ name no flags themselves.
  std::string setting;

  static Error bad_input(std::string m) { return {Kind::BadInput, std::move(m), {}}; }
  static Error runtime(std::string m) { return {Kind::Runtime, std::move(m), {}}; }
  Error with_setting(std::string s) && {
    setting = std::move(s);
    return std::move(*this);
  }
  // The exit code the command line maps this to: 2 for bad input, 1 for a runtime failure.
  int exit_code() const { return kind == Kind::BadInput ? 2 : 1; }
};

template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}          // NOLINT(google-explicit-constructor)
  Result(Error error) : v_(std::move(error)) {}      // NOLINT(google-explicit-constructor)

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  T& value() & { return std::get<0>(v_); }
  const T& value() const& { return std::get<0>(v_); }
  T&& value() && { return std::get<0>(std::move(v_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  T&& operator*() && { return std::move(*this).value(); }
  const T& operator*() const& { return value(); }
  const Error& error() const { return std::get<1>(v_); }

 private:
  std::variant<T, Error> v_;
};

// For functions that produce nothing but may fail.
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Error error) : error_(std::move(error)) {}  // NOLINT(google-explicit-constructor)
  bool ok() const { return !error_.has_value(); }
  explicit operator bool() const { return ok(); }
  const Error& error() const { return *error_; }

 private:
  std::optional<Error> error_;
};

}  // namespace lucent
