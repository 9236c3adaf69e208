// Validated YAML configuration (yaml-cpp underneath): every unknown key, missing key, wrong type
// or out-of-range value is a config::Error naming the file, line, column and full key path:
//
//   vehicle.yaml:12:3: vehicle.mass_kg: 0.0 is out of range [0.1, 20]
//
// Loading, in an options struct (../shared/STYLE.md #3: options load, validate and print
// themselves):
//
//   struct InnerLoop {
//     double tau_roll_s = 0.2;
//     static InnerLoop load(config::Reader r) {
//       InnerLoop o;
//       o.tau_roll_s = r.optional<double>("tau_roll_s", o.tau_roll_s, config::Range{0.01, 2.0});
//       return o;
//     }
//     void save(config::Writer w) const { w.set("tau_roll_s", tau_roll_s); }   // writer.h
//   };
//   struct Vehicle {
//     double mass_kg; std::string wind; Eigen::Vector3d inertia_kgm2; InnerLoop inner;
//     static Vehicle load(config::Reader r) {
//       Vehicle v;
//       v.mass_kg = r.required<double>("mass_kg", config::Range{0.1, 20.0});
//       v.wind = r.optional<std::string>("wind", "calm", config::OneOf{{"calm", "fan", "gusty"}});
//       v.inertia_kgm2 = r.required<Eigen::Vector3d>("inertia_kgm2",
//       config::Range::greater_than(0)); v.inner = InnerLoop::load(r.child("inner_loop")); return
//       v;
//     }
//   };
//   config::Node root = config::load_file("vehicle.yaml");   // throws config::Error (file:line)
//   config::Reader r = root.reader();
//   Vehicle v = Vehicle::load(r.child("vehicle"));
//   r.finish();   // unknown keys anywhere below r (children included) -> one Error listing them
//
// Value types: bool (true/false only), integers (decimal, checked against the type's limits),
// float/double (YAML floats incl. .inf/.nan), std::string, enums via EnumNames, durations
// (std::chrono::duration, written in SECONDS in the file, key names end in _s), fixed-size Eigen
// vectors "[1, 2, 3]" and matrices "[[1, 0], [0, 1]]" (rows), Eigen::VectorXd, std::vector<T>.
// Quoted scalars are strings: `mass_kg: "1.5"` is a type error. A Range applies to each number
// (also inside vectors/matrices, and to durations in seconds); NaN is never within a Range.
// An empty value (`key:`) where a map is expected is an empty map.
//
// Locations: 1-based line:column of the KEY of a map entry, of the element in a sequence; for a
// missing key, of the map's own key (or the document start). Key paths: `a.b`, `list[2].x`.
#pragma once

#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace kestrel::config {

// A place in a configuration file. line/column are 1-based, 0 when unknown.
struct Location {
  std::string file;
  int line = 0;
  int column = 0;
  std::string key_path;  // "vehicle.mass_kg", "waypoints[2].x"; empty for the whole file
};

// "file:line:column: key.path: " (parts that are unknown are left out).
std::string format_location(const Location& where);

class Error : public std::runtime_error {
 public:
  // what() = format_location(where) + detail.
  Error(Location where, const std::string& detail);
  const Location& location() const { return where_; }
  const std::string& file() const { return where_.file; }
  int line() const { return where_.line; }
  int column() const { return where_.column; }
  const std::string& key_path() const { return where_.key_path; }
  const std::string& detail() const { return detail_; }

 private:
  Location where_;
  std::string detail_;
};

// A closed (default) or open interval of allowed numbers. NaN is never inside.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;  // true: min itself is excluded
  bool max_open = false;

  Range() = default;  // everything but NaN
  Range(double lo, double hi, bool lo_open = false, bool hi_open = false)
      : min(lo), max(hi), min_open(lo_open), max_open(hi_open) {}
  static Range at_least(double lo) { return {lo, std::numeric_limits<double>::infinity()}; }
  static Range greater_than(double lo) {
    return {lo, std::numeric_limits<double>::infinity(), true};
  }
  static Range at_most(double hi) { return {-std::numeric_limits<double>::infinity(), hi}; }
  bool contains(double x) const;
  std::string describe() const;  // "[0.1, 20]", "(0, inf)"
};

// The allowed values of a string.
struct OneOf {
  std::vector<std::string> values;
};

// Names of an enum's values, in the file and in the emitted YAML: {{"calm", Wind::kCalm}, ...}.
template <class E>
using EnumNames = std::vector<std::pair<std::string, E>>;

class Reader;

// A loaded YAML document and the name of its file.
class Node {
 public:
  // A reader over the document's top-level map (an empty document is an empty map).
  Reader reader() const;
  const std::string& file() const { return *file_; }
  const YAML::Node& yaml() const { return root_; }

 private:
  friend Node load_file(const std::string& path);
  friend Node load_string(const std::string& text, const std::string& pseudo_file_name);
  std::shared_ptr<const std::string> file_;
  YAML::Node root_;
};

// Throws Error when the file cannot be read or is not valid YAML (with the parser's line:column).
Node load_file(const std::string& path);
// The same for text in memory; pseudo_file_name stands for the file in messages.
Node load_string(const std::string& text, const std::string& pseudo_file_name = "<string>");

namespace detail {

struct Entry {
  std::string key;
  YAML::Mark key_mark;
  YAML::Node value;
  bool read = false;
};

// The state of one map being read; shared by copies of a Reader and linked to its children.
struct MapState {
  std::shared_ptr<const std::string> file;
  std::string path;  // key path of the map itself ("" for the document)
  YAML::Mark mark;   // where the map is named (its key), for "missing key" errors
  std::vector<Entry> entries;
  std::vector<std::string> asked;  // every key the code asked for, present or not
  std::vector<std::shared_ptr<MapState>> children;
};

struct NoConstraint {};

[[noreturn]] void fail(const Location& where, const std::string& detail);
Location location_of(const std::string& file, const YAML::Mark& mark, std::string key_path);
// "'abc'", "the quoted string \"1.5\"", "a map", "a sequence", "nothing".
std::string describe(const YAML::Node& node);
std::string join_path(const std::string& parent, std::string_view key);
// The location of element i of a sequence at `where`.
Location element_location(const Location& where, const YAML::Node& element, std::size_t i);

double parse_floating(const YAML::Node& node, const Location& where);
long long parse_signed(const YAML::Node& node, const Location& where, long long lo, long long hi);
unsigned long long parse_unsigned(const YAML::Node& node, const Location& where,
                                  unsigned long long hi);
bool parse_bool(const YAML::Node& node, const Location& where);
std::string parse_string(const YAML::Node& node, const Location& where);
void check_range(double value, const Range& range, const YAML::Node& node, const Location& where);
void check_one_of(const std::string& value, const OneOf& one_of, const Location& where);
std::shared_ptr<MapState> make_map_state(std::shared_ptr<const std::string> file,
                                         const YAML::Node& node, const YAML::Mark& mark,
                                         std::string path);

template <class T>
struct IsStdVector : std::false_type {};
template <class T, class A>
struct IsStdVector<std::vector<T, A>> : std::true_type {};

template <class T>
struct IsDuration : std::false_type {};
template <class R, class P>
struct IsDuration<std::chrono::duration<R, P>> : std::true_type {};

template <class T>
struct IsEigenMatrix : std::false_type {};
template <class S, int R, int C, int O, int MR, int MC>
struct IsEigenMatrix<Eigen::Matrix<S, R, C, O, MR, MC>> : std::true_type {};

template <class>
inline constexpr bool kAlwaysFalse = false;

template <class T, class C>
T parse(const YAML::Node& node, const Location& where, const C& constraint);

template <class T, class C>
T parse_number(const YAML::Node& node, const Location& where, const C& constraint) {
  T value;
  if constexpr (std::is_floating_point_v<T>) {
    value = static_cast<T>(parse_floating(node, where));
  } else if constexpr (std::is_signed_v<T>) {
    value = static_cast<T>(
        parse_signed(node, where, std::numeric_limits<T>::min(), std::numeric_limits<T>::max()));
  } else {
    value = static_cast<T>(parse_unsigned(node, where, std::numeric_limits<T>::max()));
  }
  if constexpr (std::is_same_v<C, Range>) {
    check_range(static_cast<double>(value), constraint, node, where);
  } else {
    static_assert(std::is_same_v<C, NoConstraint>, "numbers take a config::Range");
  }
  return value;
}

template <class T, class C>
T parse(const YAML::Node& node, const Location& where, const C& constraint) {
  if constexpr (std::is_same_v<T, bool>) {
    static_assert(std::is_same_v<C, NoConstraint>, "booleans take no constraint");
    return parse_bool(node, where);
  } else if constexpr (std::is_arithmetic_v<T>) {
    return parse_number<T>(node, where, constraint);
  } else if constexpr (std::is_same_v<T, std::string>) {
    std::string value = parse_string(node, where);
    if constexpr (std::is_same_v<C, OneOf>) {
      check_one_of(value, constraint, where);
    } else {
      static_assert(std::is_same_v<C, NoConstraint>, "strings take a config::OneOf");
    }
    return value;
  } else if constexpr (IsDuration<T>::value) {
    // Seconds in the file, rounded to the duration's tick.
    const double seconds = parse_floating(node, where);
    if constexpr (std::is_same_v<C, Range>) {
      check_range(seconds, constraint, node, where);
    } else {
      static_assert(std::is_same_v<C, NoConstraint>, "durations take a config::Range (seconds)");
    }
    using Ticks = std::chrono::duration<double, typename T::period>;
    const double ticks =
        std::chrono::duration_cast<Ticks>(std::chrono::duration<double>(seconds)).count();
    if (!std::isfinite(ticks) ||
        std::abs(ticks) >= static_cast<double>(std::numeric_limits<typename T::rep>::max())) {
      fail(where, "duration " + node.Scalar() + " s is not finite or too long");
    }
    return std::chrono::round<T>(std::chrono::duration<double, typename T::period>(ticks));
  } else if constexpr (IsStdVector<T>::value) {
    if (!node.IsSequence()) fail(where, "expected a sequence, got " + describe(node));
    T out;
    out.reserve(node.size());
    for (std::size_t i = 0; i < node.size(); ++i) {
      out.push_back(
          parse<typename T::value_type>(node[i], element_location(where, node[i], i), constraint));
    }
    return out;
  } else if constexpr (IsEigenMatrix<T>::value) {
    using S = typename T::Scalar;
    constexpr int R = T::RowsAtCompileTime;
    constexpr int Cc = T::ColsAtCompileTime;
    if constexpr (R == Eigen::Dynamic || Cc == Eigen::Dynamic) {
      static_assert(Cc == 1, "dynamic Eigen types: only column vectors (Eigen::VectorXd)");
      if (!node.IsSequence()) fail(where, "expected a sequence of numbers, got " + describe(node));
      T out(static_cast<Eigen::Index>(node.size()));
      for (std::size_t i = 0; i < node.size(); ++i) {
        out[static_cast<Eigen::Index>(i)] =
            parse<S>(node[i], element_location(where, node[i], i), constraint);
      }
      return out;
    } else if constexpr (R == 1 || Cc == 1) {
      constexpr int N = R * Cc;
      if (!node.IsSequence() || node.size() != static_cast<std::size_t>(N)) {
        fail(where,
             "expected a sequence of " + std::to_string(N) + " numbers, got " +
                 (node.IsSequence() ? std::to_string(node.size()) + " elements" : describe(node)));
      }
      T out;
      for (int i = 0; i < N; ++i) {
        out[i] = parse<S>(node[i], element_location(where, node[i], i), constraint);
      }
      return out;
    } else {
      const std::string shape = std::to_string(R) + " rows of " + std::to_string(Cc) + " numbers";
      if (!node.IsSequence() || node.size() != static_cast<std::size_t>(R)) {
        fail(where,
             "expected " + shape + ", got " +
                 (node.IsSequence() ? std::to_string(node.size()) + " rows" : describe(node)));
      }
      T out;
      for (int r = 0; r < R; ++r) {
        const YAML::Node row = node[r];
        const Location row_where = element_location(where, row, r);
        if (!row.IsSequence() || row.size() != static_cast<std::size_t>(Cc)) {
          fail(row_where,
               "expected a row of " + std::to_string(Cc) + " numbers, got " +
                   (row.IsSequence() ? std::to_string(row.size()) + " elements" : describe(row)));
        }
        for (int c = 0; c < Cc; ++c) {
          out(r, c) = parse<S>(row[c], element_location(row_where, row[c], c), constraint);
        }
      }
      return out;
    }
  } else {
    static_assert(kAlwaysFalse<T>, "config: unsupported value type");
  }
}

}  // namespace detail

// Reads one map. Copies share their state. Every key read (or child taken) is marked; finish()
// reports the keys never read, in this map and in every child map taken from it.
class Reader {
 public:
  // Key path of this map ("" for the document root).
  const std::string& path() const { return state_->path; }
  const std::string& file() const { return *state_->file; }
  bool has(std::string_view key) const;
  // The keys present in the file, in file order (for maps whose keys are names).
  std::vector<std::string> keys() const;

  template <class T, class C = detail::NoConstraint>
  T required(std::string_view key, const C& constraint = {}) {
    const detail::Entry* e = take(key);
    if (e == nullptr) throw missing(key);
    return detail::parse<T>(e->value, where(*e), constraint);
  }

  template <class T, class C = detail::NoConstraint>
  T optional(std::string_view key, const T& default_value, const C& constraint = {}) {
    const detail::Entry* e = take(key);
    if (e == nullptr) return default_value;
    return detail::parse<T>(e->value, where(*e), constraint);
  }

  template <class E>
  E required_enum(std::string_view key, const EnumNames<E>& names) {
    const detail::Entry* e = take(key);
    if (e == nullptr) throw missing(key);
    return parse_enum(*e, names);
  }

  template <class E>
  E optional_enum(std::string_view key, E default_value, const EnumNames<E>& names) {
    const detail::Entry* e = take(key);
    if (e == nullptr) return default_value;
    return parse_enum(*e, names);
  }

  // A nested map that must be present (an empty value counts as an empty map).
  Reader child(std::string_view key);
  // A nested map, or an empty one when the key is absent (its optional reads give defaults).
  Reader optional_child(std::string_view key);
  // A sequence of maps (absent: empty when optional, else a missing-key error).
  std::vector<Reader> child_list(std::string_view key, bool required = true);

  // Throws one Error listing every unknown key (file:line:column: path: unknown key) of this
  // map and of the child maps taken from it. The Error's location is the first one.
  void finish() const;

  // An Error at `key` (or at this map when the key is absent), for checks that span keys:
  //   if (max_s <= min_s) throw r.error("max_s", "must be larger than min_s");
  Error error(std::string_view key, const std::string& detail) const;

 private:
  friend class Node;
  explicit Reader(std::shared_ptr<detail::MapState> state) : state_(std::move(state)) {}

  // Marks `key` asked and, when present, read. nullptr when absent.
  detail::Entry* take(std::string_view key);
  Location where(const detail::Entry& e) const;
  Error missing(std::string_view key) const;
  Reader make_child(detail::Entry* e, std::string_view key);

  template <class E>
  E parse_enum(const detail::Entry& e, const EnumNames<E>& names) {
    const Location at = where(e);
    const std::string text = detail::parse_string(e.value, at);
    for (const auto& [name, value] : names) {
      if (name == text) return value;
    }
    OneOf allowed;
    for (const auto& n : names) allowed.values.push_back(n.first);
    detail::check_one_of(text, allowed, at);  // throws
    return names.front().second;
  }

  std::shared_ptr<detail::MapState> state_;
};

}  // namespace kestrel::config
