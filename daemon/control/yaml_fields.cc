#include "daemon/control/yaml_fields.h"

#include <cmath>

namespace kestrel::control::detail {

YamlFields::YamlFields(const YAML::Node& node, std::string where)
    : node_(node), where_(std::move(where)) {
  if (!node_.IsMap()) throw OptionsError(where_ + ": expected a map of options");
}

bool YamlFields::has(const std::string& key) const { return node_[key].IsDefined(); }

YAML::Node YamlFields::take(const std::string& key) {
  read_.insert(key);
  return node_[key];
}

void YamlFields::fail(const std::string& key, const std::string& what) const {
  throw OptionsError(where_ + ": '" + key + "': " + what);
}

double YamlFields::number(const YAML::Node& n, const std::string& key) const {
  if (!n.IsScalar()) fail(key, "expected a number");
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    fail(key, "expected a number, got '" + n.Scalar() + "'");
  }
  if (!std::isfinite(v)) fail(key, "not a finite number");
  return v;
}

void YamlFields::get(const std::string& key, double* value) {
  if (!has(key)) return;
  *value = number(take(key), key);
}

void YamlFields::get(const std::string& key, int* value) {
  if (!has(key)) return;
  const YAML::Node n = take(key);
  try {
    *value = n.as<int>();
  } catch (const YAML::Exception&) {
    fail(key, "expected an integer");
  }
}

void YamlFields::get(const std::string& key, bool* value) {
  if (!has(key)) return;
  const YAML::Node n = take(key);
  try {
    *value = n.as<bool>();
  } catch (const YAML::Exception&) {
    fail(key, "expected true or false");
  }
}

YamlFields YamlFields::section(const std::string& key) {
  if (!has(key)) return YamlFields(YAML::Node(YAML::NodeType::Map), where_ + ": " + key);
  return YamlFields(take(key), where_ + ": " + key);
}

void YamlFields::finish() const {
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    if (read_.count(key) == 0) throw OptionsError(where_ + ": unknown key '" + key + "'");
  }
}

YAML::Node load_yaml_file(const std::string& path) {
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw OptionsError(path + ": cannot open file");
  } catch (const YAML::Exception& e) {
    throw OptionsError(path + ": YAML error at line " + std::to_string(e.mark.line + 1) + ": " +
                       e.msg);
  }
}

YAML::Node parse_yaml_text(const std::string& text, const std::string& source_name) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw OptionsError(source_name + ": YAML error at line " + std::to_string(e.mark.line + 1) +
                       ": " + e.msg);
  }
}

}  // namespace kestrel::control::detail
