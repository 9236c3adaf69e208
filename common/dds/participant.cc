#include "common/dds/participant.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <utility>

#include "common/dds/error.h"

namespace kestrel::dds {
namespace {

constexpr std::uint32_t kMaxRosDomainId = 232;  // ROS 2's upper bound for ROS_DOMAIN_ID
constexpr const char* kConfigFile = "cyclonedds-loopback.xml";

std::mutex& config_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace

std::uint32_t domain_id_from_environment() {
  const char* value = std::getenv("ROS_DOMAIN_ID");
  if (value == nullptr || *value == '\0') return 0;
  errno = 0;
  char* end = nullptr;
  const long parsed = std::strtol(value, &end, 10);
  if (errno != 0 || end == value || *end != '\0' || parsed < 0 ||
      parsed > static_cast<long>(kMaxRosDomainId)) {
    throw std::invalid_argument(std::string("ROS_DOMAIN_ID='") + value +
                                "' is not an integer in 0.." + std::to_string(kMaxRosDomainId));
  }
  return static_cast<std::uint32_t>(parsed);
}

std::string default_config_path() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path candidate = exe.parent_path() / ".." / ".." / "config" / kConfigFile;
    if (fs::is_regular_file(candidate, ec)) return fs::weakly_canonical(candidate, ec).string();
  }
#ifdef KESTREL_DDS_SOURCE_CONFIG
  if (fs::is_regular_file(KESTREL_DDS_SOURCE_CONFIG, ec)) return KESTREL_DDS_SOURCE_CONFIG;
#endif
  return {};
}

std::string ensure_default_config() {
  std::lock_guard lock(config_mutex());
  if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri != nullptr) return uri;
  const std::string path = default_config_path();
  if (path.empty()) {
    static bool warned = false;
    if (!warned) {
      std::fprintf(stderr,
                   "kestrel: warning: %s not found (beside the program or in the source tree) and "
                   "CYCLONEDDS_URI is unset: using Cyclone DDS defaults (all interfaces)\n",
                   kConfigFile);
      warned = true;
    }
    return {};
  }
  const std::string uri = "file://" + path;
  ::setenv("CYCLONEDDS_URI", uri.c_str(), 0);
  return uri;
}

Participant::Participant(const ParticipantOptions& options) {
  if (options.default_loopback_config) ensure_default_config();
  domain_id_ = options.domain_id.value_or(domain_id_from_environment());
  handle_ = check_entity(dds_create_participant(domain_id_, nullptr, nullptr),
                         "dds_create_participant on domain " + std::to_string(domain_id_));
}

Participant::~Participant() {
  if (handle_ > 0) dds_delete(handle_);
}

Participant::Participant(Participant&& other) noexcept
    : handle_(std::exchange(other.handle_, 0)), domain_id_(other.domain_id_) {}

Participant& Participant::operator=(Participant&& other) noexcept {
  std::swap(handle_, other.handle_);
  std::swap(domain_id_, other.domain_id_);
  return *this;
}

}  // namespace kestrel::dds
