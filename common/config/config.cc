// Validated YAML loading; the rules are documented in config.h.
#include "common/config/config.h"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <sstream>

namespace kestrel::config {
namespace {

// Shortest text that reads back as the same double ("0.1", "20", "inf").
std::string number_text(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

// YAML 1.2 core schema: a plain scalar is a number only if it looks like one. std::from_chars
// also takes "inf", "nan", "infinity" and hex with a flag; those are not YAML numbers.
bool looks_numeric(std::string_view s) {
  if (!s.empty() && (s[0] == '+' || s[0] == '-')) s.remove_prefix(1);
  return !s.empty() &&
         (std::isdigit(static_cast<unsigned char>(s[0])) ||
          (s[0] == '.' && s.size() > 1 && std::isdigit(static_cast<unsigned char>(s[1]))));
}

bool parse_double_text(const std::string& text, double* out) {
  static const std::vector<std::string> kPosInf = {".inf",  ".Inf",  ".INF",
                                                   "+.inf", "+.Inf", "+.INF"};
  static const std::vector<std::string> kNegInf = {"-.inf", "-.Inf", "-.INF"};
  static const std::vector<std::string> kNan = {".nan", ".NaN", ".NAN"};
  auto in = [&](const std::vector<std::string>& v) {
    return std::find(v.begin(), v.end(), text) != v.end();
  };
  if (in(kPosInf)) return *out = std::numeric_limits<double>::infinity(), true;
  if (in(kNegInf)) return *out = -std::numeric_limits<double>::infinity(), true;
  if (in(kNan)) return *out = std::numeric_limits<double>::quiet_NaN(), true;
  if (!looks_numeric(text)) return false;
  std::string_view s = text;
  if (s[0] == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), *out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// The scalar text of a plain (unquoted) scalar, or a type error.
const std::string& plain_scalar(const YAML::Node& node, const Location& where,
                                const std::string& expected) {
  if (!node.IsScalar() || node.Tag() == "!") {
    detail::fail(where, "expected " + expected + ", got " + detail::describe(node));
  }
  return node.Scalar();
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

void collect_unknown(const detail::MapState& s,
                     std::vector<std::pair<Location, std::string>>* out) {
  for (const detail::Entry& e : s.entries) {
    if (e.read) continue;
    std::string detail = "unknown key";
    // Suggest a key the code asked for that the file does not have.
    std::string best;
    std::size_t best_distance = std::max<std::size_t>(2, e.key.size() / 3) + 1;
    for (const std::string& asked : s.asked) {
      const bool present = std::any_of(s.entries.begin(), s.entries.end(),
                                       [&](const detail::Entry& x) { return x.key == asked; });
      if (present) continue;
      const std::size_t d = edit_distance(e.key, asked);
      if (d < best_distance) {
        best_distance = d;
        best = asked;
      }
    }
    if (!best.empty()) detail += " (did you mean '" + best + "'?)";
    out->emplace_back(detail::location_of(*s.file, e.key_mark, detail::join_path(s.path, e.key)),
                      detail);
  }
  for (const auto& c : s.children) collect_unknown(*c, out);
}

}  // namespace

std::string format_location(const Location& where) {
  std::string s = where.file;
  if (where.line > 0) {
    s += ":" + std::to_string(where.line);
    if (where.column > 0) s += ":" + std::to_string(where.column);
  }
  s += ": ";
  if (!where.key_path.empty()) s += where.key_path + ": ";
  return s;
}

Error::Error(Location where, const std::string& detail)
    : std::runtime_error(format_location(where) + detail),
      where_(std::move(where)),
      detail_(detail) {}

bool Range::contains(double x) const {
  if (std::isnan(x)) return false;
  const bool above = min_open ? x > min : x >= min;
  const bool below = max_open ? x < max : x <= max;
  return above && below;
}

std::string Range::describe() const {
  return std::string(min_open || std::isinf(min) ? "(" : "[") + number_text(min) + ", " +
         number_text(max) + (max_open || std::isinf(max) ? ")" : "]");
}

Node load_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(Location{path, 0, 0, ""}, "cannot open the file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw Error(Location{path, 0, 0, ""}, "cannot read the file");
  return load_string(text.str(), path);
}

Node load_string(const std::string& text, const std::string& pseudo_file_name) {
  Node n;
  n.file_ = std::make_shared<const std::string>(pseudo_file_name);
  try {
    n.root_ = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw Error(detail::location_of(pseudo_file_name, e.mark, ""), "invalid YAML: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw Error(detail::location_of(pseudo_file_name, e.mark, ""), "invalid YAML: " + e.msg);
  }
  return n;
}

Reader Node::reader() const {
  YAML::Mark start;  // line 0, column 0: the document start
  return Reader(detail::make_map_state(file_, root_, start, ""));
}

namespace detail {

void fail(const Location& where, const std::string& detail) { throw Error(where, detail); }

Location location_of(const std::string& file, const YAML::Mark& mark, std::string key_path) {
  Location l{file, 0, 0, std::move(key_path)};
  if (mark.line >= 0) {
    l.line = mark.line + 1;
    l.column = mark.column + 1;
  }
  return l;
}

std::string describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing";
  if (node.IsMap()) return "a map";
  if (node.IsSequence()) return "a sequence";
  if (node.Tag() == "!") return "the quoted string \"" + node.Scalar() + "\"";
  return "'" + node.Scalar() + "'";
}

std::string join_path(const std::string& parent, std::string_view key) {
  if (parent.empty()) return std::string(key);
  return parent + "." + std::string(key);
}

Location element_location(const Location& where, const YAML::Node& element, std::size_t i) {
  Location l = where;
  l.key_path += "[" + std::to_string(i) + "]";
  if (element.Mark().line >= 0 && !element.IsNull()) {
    l.line = element.Mark().line + 1;
    l.column = element.Mark().column + 1;
  }
  return l;
}

double parse_floating(const YAML::Node& node, const Location& where) {
  const std::string& text = plain_scalar(node, where, "a number");
  double x;
  if (!parse_double_text(text, &x)) fail(where, "expected a number, got '" + text + "'");
  return x;
}

long long parse_signed(const YAML::Node& node, const Location& where, long long lo, long long hi) {
  const std::string& text = plain_scalar(node, where, "an integer");
  std::string_view s = text;
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  long long x = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), x);
  if (r.ec == std::errc::result_out_of_range || (r.ec == std::errc() && (x < lo || x > hi))) {
    fail(where, text + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) +
                    "] of the integer type");
  }
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || !looks_numeric(text)) {
    fail(where, "expected an integer, got '" + text + "'");
  }
  return x;
}

unsigned long long parse_unsigned(const YAML::Node& node, const Location& where,
                                  unsigned long long hi) {
  const std::string& text = plain_scalar(node, where, "a non-negative integer");
  std::string_view s = text;
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  unsigned long long x = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), x);
  const bool negative = !s.empty() && s[0] == '-';
  if (negative || r.ec == std::errc::result_out_of_range || (r.ec == std::errc() && x > hi)) {
    double v;
    if (negative && !parse_double_text(text, &v)) {
      fail(where, "expected a non-negative integer, got '" + text + "'");
    }
    fail(where, text + " is out of range [0, " + std::to_string(hi) + "] of the integer type");
  }
  if (r.ec != std::errc() || r.ptr != s.data() + s.size() || !looks_numeric(text)) {
    fail(where, "expected a non-negative integer, got '" + text + "'");
  }
  return x;
}

bool parse_bool(const YAML::Node& node, const Location& where) {
  const std::string& text = plain_scalar(node, where, "true or false");
  if (text == "true" || text == "True" || text == "TRUE") return true;
  if (text == "false" || text == "False" || text == "FALSE") return false;
  fail(where, "expected true or false, got '" + text + "'");
}

std::string parse_string(const YAML::Node& node, const Location& where) {
  if (!node.IsScalar()) fail(where, "expected a string, got " + describe(node));
  return node.Scalar();
}

void check_range(double value, const Range& range, const YAML::Node& node, const Location& where) {
  if (range.contains(value)) return;
  const std::string text = node.IsScalar() ? node.Scalar() : number_text(value);
  fail(where, text + " is out of range " + range.describe() +
                  (std::isnan(value) ? " (NaN is never in range)" : ""));
}

void check_one_of(const std::string& value, const OneOf& one_of, const Location& where) {
  if (std::find(one_of.values.begin(), one_of.values.end(), value) != one_of.values.end()) return;
  std::string list;
  for (const std::string& v : one_of.values) list += (list.empty() ? "" : ", ") + v;
  fail(where, "'" + value + "' is not one of: " + list);
}

std::shared_ptr<MapState> make_map_state(std::shared_ptr<const std::string> file,
                                         const YAML::Node& node, const YAML::Mark& mark,
                                         std::string path) {
  auto s = std::make_shared<MapState>();
  s->file = std::move(file);
  s->path = std::move(path);
  s->mark = mark;
  const Location here = location_of(*s->file, mark, s->path);
  if (!node.IsDefined() || node.IsNull()) return s;  // empty value: empty map
  if (!node.IsMap()) fail(here, "expected a map, got " + describe(node));
  for (auto it = node.begin(); it != node.end(); ++it) {
    const YAML::Node key = it->first;
    if (!key.IsScalar()) {
      fail(location_of(*s->file, key.Mark(), s->path), "keys must be plain strings");
    }
    for (const Entry& e : s->entries) {
      if (e.key == key.Scalar()) {
        fail(location_of(*s->file, key.Mark(), join_path(s->path, e.key)),
             "duplicate key (first at line " + std::to_string(e.key_mark.line + 1) + ")");
      }
    }
    s->entries.push_back(Entry{key.Scalar(), key.Mark(), it->second, false});
  }
  return s;
}

}  // namespace detail

bool Reader::has(std::string_view key) const {
  return std::any_of(state_->entries.begin(), state_->entries.end(),
                     [&](const detail::Entry& e) { return e.key == key; });
}

std::vector<std::string> Reader::keys() const {
  std::vector<std::string> out;
  for (const detail::Entry& e : state_->entries) out.push_back(e.key);
  return out;
}

detail::Entry* Reader::take(std::string_view key) {
  if (std::find(state_->asked.begin(), state_->asked.end(), key) == state_->asked.end()) {
    state_->asked.emplace_back(key);
  }
  for (detail::Entry& e : state_->entries) {
    if (e.key == key) {
      e.read = true;
      return &e;
    }
  }
  return nullptr;
}

Location Reader::where(const detail::Entry& e) const {
  return detail::location_of(*state_->file, e.key_mark, detail::join_path(state_->path, e.key));
}

Error Reader::missing(std::string_view key) const {
  std::string detail = "missing required key";
  if (!state_->path.empty()) detail += " (in the map '" + state_->path + "')";
  return Error(
      detail::location_of(*state_->file, state_->mark, detail::join_path(state_->path, key)),
      detail);
}

Reader Reader::make_child(detail::Entry* e, std::string_view key) {
  const std::string path = detail::join_path(state_->path, key);
  // Taking the same child twice gives the same state (so reads through either count).
  for (const auto& c : state_->children) {
    if (c->path == path) return Reader(c);
  }
  auto child = e != nullptr
                   ? detail::make_map_state(state_->file, e->value, e->key_mark, path)
                   : detail::make_map_state(state_->file, YAML::Node(), state_->mark, path);
  state_->children.push_back(child);
  return Reader(child);
}

Reader Reader::child(std::string_view key) {
  detail::Entry* e = take(key);
  if (e == nullptr) throw missing(key);
  return make_child(e, key);
}

Reader Reader::optional_child(std::string_view key) { return make_child(take(key), key); }

std::vector<Reader> Reader::child_list(std::string_view key, bool required) {
  detail::Entry* e = take(key);
  std::vector<Reader> out;
  if (e == nullptr) {
    if (required) throw missing(key);
    return out;
  }
  const Location at = where(*e);
  if (e->value.IsNull()) return out;
  if (!e->value.IsSequence())
    detail::fail(at, "expected a sequence of maps, got " + detail::describe(e->value));
  for (std::size_t i = 0; i < e->value.size(); ++i) {
    const YAML::Node item = e->value[i];
    const Location item_at = detail::element_location(at, item, i);
    const auto same = std::find_if(state_->children.begin(), state_->children.end(),
                                   [&](const auto& c) { return c->path == item_at.key_path; });
    if (same != state_->children.end()) {
      out.push_back(Reader(*same));
      continue;
    }
    YAML::Mark mark = e->key_mark;
    if (item.Mark().line >= 0) mark = item.Mark();
    auto child = detail::make_map_state(state_->file, item, mark, item_at.key_path);
    state_->children.push_back(child);
    out.push_back(Reader(child));
  }
  return out;
}

void Reader::finish() const {
  std::vector<std::pair<Location, std::string>> unknown;
  collect_unknown(*state_, &unknown);
  if (unknown.empty()) return;
  std::sort(unknown.begin(), unknown.end(), [](const auto& a, const auto& b) {
    return std::tie(a.first.line, a.first.column) < std::tie(b.first.line, b.first.column);
  });
  // The first one is the Error's location; the others follow, one per line, in the same format.
  std::string detail = unknown.front().second;
  for (std::size_t i = 1; i < unknown.size(); ++i) {
    detail += "\n" + format_location(unknown[i].first) + unknown[i].second;
  }
  throw Error(unknown.front().first, detail);
}

Error Reader::error(std::string_view key, const std::string& detail) const {
  for (const detail::Entry& e : state_->entries) {
    if (e.key == key) return Error(where(e), detail);
  }
  return Error(
      detail::location_of(*state_->file, state_->mark, detail::join_path(state_->path, key)),
      detail);
}

}  // namespace kestrel::config
