// The error of loading or validating control options: "<file>: <section>: '<key>': <what>".
#pragma once

#include <stdexcept>

namespace kestrel::control {

class OptionsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace kestrel::control
