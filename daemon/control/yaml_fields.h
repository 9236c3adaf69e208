// Strict reading of the control options files (until common/config offers validated loading):
// every key is read through a YamlFields, which names the file and the key path in its errors
// and rejects keys nobody read (typos do not pass silently). Internal to daemon/control.
#pragma once

#include <set>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

#include "daemon/control/options_error.h"

namespace kestrel::control::detail {

using control::OptionsError;

class YamlFields {
 public:
  // node must be a map; where: "file.yaml" or "file.yaml: section".
  YamlFields(const YAML::Node& node, std::string where);

  bool has(const std::string& key) const;
  // Each getter leaves the default when the key is absent.
  void get(const std::string& key, double* value);
  void get(const std::string& key, int* value);
  void get(const std::string& key, bool* value);
  template <int N>
  void get(const std::string& key, Eigen::Matrix<double, N, 1>* value) {
    if (!has(key)) return;
    const YAML::Node n = take(key);
    if (!n.IsSequence() || n.size() != static_cast<std::size_t>(N)) {
      fail(key, "expected a list of " + std::to_string(N) + " numbers");
    }
    for (int i = 0; i < N; ++i) (*value)[i] = number(n[static_cast<std::size_t>(i)], key);
  }
  // A nested map.
  YamlFields section(const std::string& key);
  // Throws when the map holds a key that was not read.
  void finish() const;

  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  const std::string& where() const { return where_; }

 private:
  YAML::Node take(const std::string& key);
  double number(const YAML::Node& n, const std::string& key) const;

  YAML::Node node_;
  std::string where_;
  std::set<std::string> read_;
};

// Loads a file (or parses text) into a map node, with the file name in any error.
YAML::Node load_yaml_file(const std::string& path);
YAML::Node parse_yaml_text(const std::string& text, const std::string& source_name);

}  // namespace kestrel::control::detail
