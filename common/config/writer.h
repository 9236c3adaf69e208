// Printing an effective configuration back as YAML, so that logs store what a run used
// (../shared/STYLE.md #3). The output reads back with config.h to the same values:
// doubles in their shortest exact form ("0.1", ".nan", ".inf"), strings always double-quoted,
// durations in seconds (exact decimals for ns/us/ms), vectors and matrices in flow style.
//
//   config::Writer w;
//   w.set("mass_kg", 2.9);
//   w.set("gains", Eigen::Vector3d(1, 2, 3));              // gains: [1.0, 2.0, 3.0]
//   w.set("period_s", std::chrono::milliseconds(20));      // period_s: 0.02
//   w.set_enum("wind", Wind::kCalm, kWindNames);           // wind: "calm"
//   inner.save(w.child("inner_loop"));                     // nested map
//   for (const auto& wp : waypoints) wp.save(w.append("waypoints"));   // sequence of maps
//   std::string yaml = w.str();
#pragma once

#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "common/config/config.h"

namespace kestrel::config {

namespace detail {

// Flow-style YAML text of one value.
std::string format_double(double x);
std::string format_float(float x);  // shortest text of the float itself ("0.1", not 0.100000001)
std::string format_string(std::string_view s);
std::string format_seconds(long long count, long long num, long long den);

template <class T>
std::string format_value(const T& v) {
  if constexpr (std::is_same_v<T, bool>) {
    return v ? "true" : "false";
  } else if constexpr (std::is_same_v<T, float>) {
    return format_float(v);
  } else if constexpr (std::is_floating_point_v<T>) {
    return format_double(static_cast<double>(v));
  } else if constexpr (std::is_integral_v<T>) {
    return std::to_string(v);
  } else if constexpr (std::is_convertible_v<const T&, std::string_view>) {
    return format_string(v);
  } else if constexpr (IsDuration<T>::value) {
    using P = typename T::period;
    if constexpr (std::is_integral_v<typename T::rep>) {
      return format_seconds(static_cast<long long>(v.count()), P::num, P::den);
    } else {
      return format_double(std::chrono::duration<double>(v).count());
    }
  } else if constexpr (IsStdVector<T>::value) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + format_value(v[i]);
    return s + "]";
  } else if constexpr (IsEigenMatrix<T>::value) {
    const bool vector = T::ColsAtCompileTime == 1 || T::RowsAtCompileTime == 1;
    std::string s = "[";
    if (vector) {
      for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + format_value(v(i));
    } else {
      for (Eigen::Index r = 0; r < v.rows(); ++r) {
        s += r ? ", [" : "[";
        for (Eigen::Index c = 0; c < v.cols(); ++c) s += (c ? ", " : "") + format_value(v(r, c));
        s += "]";
      }
    }
    return s + "]";
  } else {
    static_assert(kAlwaysFalse<T>, "config::Writer: unsupported value type");
  }
}

struct WriterNode {
  enum class Kind { kValue, kMap, kList };
  Kind kind = Kind::kMap;
  std::string value;                                                     // kValue: flow text
  std::vector<std::pair<std::string, std::shared_ptr<WriterNode>>> map;  // kMap, in order
  std::vector<std::shared_ptr<WriterNode>> list;                         // kList: maps
};

}  // namespace detail

class Writer {
 public:
  Writer() : node_(std::make_shared<detail::WriterNode>()) {}

  // Sets (or replaces) a value; keys keep the order of their first setting.
  template <class T>
  Writer& set(std::string_view key, const T& value) {
    slot(key, detail::WriterNode::Kind::kValue)->value = detail::format_value(value);
    return *this;
  }
  Writer& set(std::string_view key, const char* value) { return set(key, std::string(value)); }

  // Throws std::logic_error when the value has no name (a programming error).
  template <class E>
  Writer& set_enum(std::string_view key, E value, const EnumNames<E>& names) {
    for (const auto& [name, v] : names) {
      if (v == value) return set(key, name);
    }
    throw std::logic_error("config::Writer: enum value without a name for key " + std::string(key));
  }

  // The nested map `key` (created on first use). Copies of a Writer write to the same tree.
  Writer child(std::string_view key);
  // A new map appended to the sequence of maps `key`.
  Writer append(std::string_view key);

  // Block-style YAML, two-space indentation, ending in a newline ("{}\n" when empty).
  std::string str() const;

 private:
  explicit Writer(std::shared_ptr<detail::WriterNode> n) : node_(std::move(n)) {}
  std::shared_ptr<detail::WriterNode> slot(std::string_view key, detail::WriterNode::Kind kind);
  std::shared_ptr<detail::WriterNode> node_;
};

// YAML text of an options struct with `void save(config::Writer) const`.
template <class Options>
std::string to_yaml(const Options& options) {
  Writer w;
  options.save(w);
  return w.str();
}

}  // namespace kestrel::config
