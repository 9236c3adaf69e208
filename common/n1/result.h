// A value or a readable error, for decoders and validators of the N1 protocol (no exceptions on
// bad input from the wire: a corrupt frame is an expected event, not an exceptional one).
#pragma once

#include <string>
#include <utility>
#include <variant>

namespace kestrel::n1 {

/// What went wrong and where, e.g. "broadcast: item 5 (position) needs 25 bytes at offset 60, 12 left".
struct Error {
  std::string message;
};

/// Either a T or an Error. Minimal stand-in for C++23 std::expected.
template <typename T>
class Result {
 public:
  Result(T value) : v_(std::move(value)) {}       // NOLINT: implicit on purpose
  Result(Error error) : v_(std::move(error)) {}   // NOLINT: implicit on purpose

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  /// The value; only when ok().
  const T& value() const& { return std::get<0>(v_); }
  T& value() & { return std::get<0>(v_); }
  T&& value() && { return std::get<0>(std::move(v_)); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }
  /// The error; only when !ok().
  const Error& error() const { return std::get<1>(v_); }
  const std::string& message() const { return error().message; }

 private:
  std::variant<T, Error> v_;
};

/// Result of an operation without a value.
struct Ok {};
using Status = Result<Ok>;

inline Error make_error(std::string message) { return Error{std::move(message)}; }

}  // namespace kestrel::n1
