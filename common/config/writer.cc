// YAML emitter for effective configurations; format documented in writer.h.
#include "common/config/writer.h"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace kestrel::config {
namespace detail {

namespace {
template <class F>
std::string shortest(F x) {
  if (std::isnan(x)) return ".nan";
  if (std::isinf(x)) return x > 0 ? ".inf" : "-.inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);  // shortest exact representation
  std::string s(buf, r.ptr);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";  // keep it visibly a float
  return s;
}
}  // namespace

std::string format_double(double x) { return shortest(x); }
std::string format_float(float x) { return shortest(x); }

std::string format_string(std::string_view s) {
  std::string out = "\"";
  for (const char ch : s) {
    switch (ch) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20) {
          char hex[8];
          std::snprintf(hex, sizeof hex, "\\x%02x",
                        static_cast<unsigned>(static_cast<unsigned char>(ch)));
          out += hex;
        } else {
          out += ch;
        }
    }
  }
  return out + "\"";
}

std::string format_seconds(long long count, long long num, long long den) {
  int digits = 0;
  long long p = 1;
  while (p < den && digits < 18) {
    p *= 10;
    ++digits;
  }
  if (num != 1 || p != den) {
    return format_double(static_cast<double>(count) * static_cast<double>(num) /
                         static_cast<double>(den));
  }
  // Exact decimal: count / 10^digits.
  const bool negative = count < 0;
  const unsigned long long magnitude = negative ? 0ULL - static_cast<unsigned long long>(count)
                                                : static_cast<unsigned long long>(count);
  const unsigned long long whole = magnitude / static_cast<unsigned long long>(den);
  unsigned long long frac = magnitude % static_cast<unsigned long long>(den);
  std::string s = (negative ? "-" : "") + std::to_string(whole) + ".";
  if (frac == 0) return s + "0";
  std::string f = std::to_string(frac);
  f.insert(0, static_cast<std::size_t>(digits) - f.size(), '0');
  while (!f.empty() && f.back() == '0') f.pop_back();
  return s + f;
}

namespace {

std::string format_key(const std::string& key) {
  bool plain = !key.empty();
  for (const char c : key) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) plain = false;
  }
  return plain ? key : format_string(key);
}

void render(const WriterNode& node, int indent, std::string* out) {
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  for (const auto& [key, child] : node.map) {
    *out += pad + format_key(key) + ":";
    switch (child->kind) {
      case WriterNode::Kind::kValue:
        *out += " " + child->value + "\n";
        break;
      case WriterNode::Kind::kMap:
        if (child->map.empty()) {
          *out += " {}\n";
        } else {
          *out += "\n";
          render(*child, indent + 2, out);
        }
        break;
      case WriterNode::Kind::kList:
        if (child->list.empty()) {
          *out += " []\n";
          break;
        }
        *out += "\n";
        for (const auto& item : child->list) {
          if (item->map.empty()) {
            *out += pad + "  - {}\n";
            continue;
          }
          std::string s;
          render(*item, indent + 4, &s);
          s.replace(static_cast<std::size_t>(indent) + 2, 2, "- ");  // first line: "  - key: value"
          *out += s;
        }
        break;
    }
  }
}

}  // namespace
}  // namespace detail

std::shared_ptr<detail::WriterNode> Writer::slot(std::string_view key,
                                                 detail::WriterNode::Kind kind) {
  for (auto& [k, n] : node_->map) {
    if (k == key) {
      if (n->kind != kind) {
        n = std::make_shared<detail::WriterNode>();
        n->kind = kind;
      }
      return n;
    }
  }
  auto n = std::make_shared<detail::WriterNode>();
  n->kind = kind;
  node_->map.emplace_back(std::string(key), n);
  return n;
}

Writer Writer::child(std::string_view key) {
  return Writer(slot(key, detail::WriterNode::Kind::kMap));
}

Writer Writer::append(std::string_view key) {
  auto list = slot(key, detail::WriterNode::Kind::kList);
  list->list.push_back(std::make_shared<detail::WriterNode>());
  return Writer(list->list.back());
}

std::string Writer::str() const {
  if (node_->map.empty()) return "{}\n";
  std::string out;
  detail::render(*node_, 0, &out);
  return out;
}

}  // namespace kestrel::config
