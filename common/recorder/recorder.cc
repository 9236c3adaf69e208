#include "common/recorder/recorder.h"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <ctime>
#include <stdexcept>
#include <utility>

#include "common/dds/error.h"
#include "common/dds/names.h"
#include "common/dds/sample.h"
#include "common/msgs/ros2_msg_definitions.h"
#include "common/msgs/types.h"
#include "common/time/clock.h"

namespace kestrel::log {
namespace {

#ifndef KESTREL_VERSION
#define KESTREL_VERSION "unknown"
#endif

struct TypeEntry {
  const char* ros_type;
  const dds_topic_descriptor_t* descriptor;
};

template <msgs::GeneratedType... T>
constexpr std::array<TypeEntry, sizeof...(T)> type_table() {
  return {TypeEntry{msgs::ros_type_name<T>(), msgs::descriptor<T>()}...};
}

// Every type a topic of the table can carry (and the rest of the generated messages).
const auto kTypes =
    type_table<msgs::VehicleStatus, msgs::LinkHealth, msgs::AutopilotState, msgs::Command,
               msgs::CommandAck, msgs::Imu, msgs::BatteryState, msgs::Odometry, msgs::PoseStamped,
               msgs::Path, msgs::DiagnosticArray, msgs::Image, msgs::CompressedImage,
               msgs::WrenchStamped, msgs::TwistStamped, msgs::PointStamped, msgs::Vector3Stamped,
               msgs::PoseWithCovarianceStamped, msgs::TransformStamped, msgs::CameraInfo,
               msgs::String, msgs::ViSensorStatus, msgs::EstimatorHealth, msgs::MissionChunk,
               msgs::MissionProgress, msgs::N1Setpoint, msgs::PointCloud2>();

std::string host_name() {
  std::array<char, 256> buf{};
  if (gethostname(buf.data(), buf.size() - 1) != 0) return "unknown";
  return buf.data();
}

std::string iso8601_utc(std::int64_t t_ns) {
  const std::time_t s = static_cast<std::time_t>(t_ns / time::kNsPerS);
  std::tm tm{};
  gmtime_r(&s, &tm);
  std::array<char, 64> buf{};
  std::snprintf(buf.data(), buf.size(), "%04d-%02d-%02dT%02d:%02d:%02d.%09lldZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<long long>(t_ns % time::kNsPerS));
  return buf.data();
}

std::int64_t wall_ns() { return time::WallClock().now_ns(); }

}  // namespace

const dds_topic_descriptor_t* descriptor_for_ros_type(std::string_view ros_type) {
  for (const TypeEntry& e : kTypes) {
    if (ros_type == e.ros_type) return e.descriptor;
  }
  return nullptr;
}

Ros2Qos ros2_qos(msgs::QosProfile profile) {
  using Q = Ros2Qos;
  switch (profile) {
    case msgs::QosProfile::kSensorData:
      return Q::sensor_data();
    case msgs::QosProfile::kLatched:
      return {Q::Reliability::kReliable, Q::Durability::kTransientLocal, Q::History::kKeepLast, 1};
    case msgs::QosProfile::kDefault:
      break;
  }
  return Q::default_profile();
}

std::optional<std::string> RecorderOptions::validate() const {
  if (!vehicle.empty()) {
    if (auto e = dds::vehicle_name_error(vehicle)) return "vehicle: " + *e;
  }
  try {
    writer.validate();
  } catch (const std::invalid_argument& e) {
    return std::string("writer options: ") + e.what();
  }
  if (flush_interval_ns <= 0) return "flush_interval_ns must be > 0";
  for (const auto& [name, text] : config) {
    if (name.empty()) return "config: an entry has an empty name";
  }
  return std::nullopt;
}

Recorder::Recorder(const dds::Participant& participant, RecorderOptions options)
    : participant_(participant), options_(std::move(options)) {
  if (auto e = options_.validate()) throw std::invalid_argument("recorder: " + *e);
}

Recorder::~Recorder() {
  if (writer_.is_open()) {
    try {
      close();
    } catch (...) {
    }
  }
  if (waitset_ > 0) dds_delete(waitset_);
}

void Recorder::open(const std::filesystem::path& path) {
  if (writer_.is_open()) throw std::logic_error("recorder: already open");
  path_ = path.string();
  writer_.open(path, "ros2", std::string("kestrel ") + KESTREL_VERSION, options_.writer);
  start_time_ns_ = wall_ns();
  end_time_ns_ = start_time_ns_;
  last_flush_ns_ = start_time_ns_;
  messages_ = 0;

  const std::string host = options_.host.empty() ? host_name() : options_.host;
  writer_.add_metadata("kestrel.recording",
                       {{"vehicle", options_.vehicle.empty() ? "*" : options_.vehicle},
                        {"start_time", iso8601_utc(start_time_ns_)},
                        {"start_time_ns", std::to_string(start_time_ns_)},
                        {"host", host},
                        {"kestrel_version", KESTREL_VERSION},
                        {"recorder", options_.recorder}});
  if (!options_.config.empty()) {
    mcap::KeyValueMap config;
    for (const auto& [name, text] : options_.config) {
      config[name] = text;
      writer_.add_attachment(
          name, "application/yaml",
          std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(text.data()),
                                        text.size()),
          start_time_ns_, start_time_ns_);
    }
    writer_.add_metadata("kestrel.config", config);
  }

  if (waitset_ <= 0) {
    waitset_ = dds::check_entity(dds_create_waitset(participant_.handle()), "dds_create_waitset");
  }
  if (options_.vehicle.empty()) {
    discovery_ = std::make_unique<dds::VehicleDiscovery>(participant_, "",
                                                         dds::VehicleDiscovery::Match::kAnyTopic);
    discover(0);
  } else {
    subscribe_vehicle(options_.vehicle);
  }
}

void Recorder::subscribe_vehicle(const std::string& vehicle) {
  if (!vehicles_.insert(vehicle).second) return;
  for (const msgs::TopicInfo& info : msgs::all_topics()) {
    if (options_.exclude_suffixes.count(std::string(info.suffix))) continue;
    const dds_topic_descriptor_t* descriptor = descriptor_for_ros_type(info.ros_type);
    if (descriptor == nullptr) {
      throw std::logic_error("recorder: no DDS type for " + std::string(info.ros_type));
    }
    auto sub = std::make_unique<Subscription>();
    sub->vehicle = vehicle;
    sub->info = &info;
    sub->ros_topic = "/" + vehicle + "/" + std::string(info.suffix);
    sub->reader = std::make_unique<dds::RawReader>(
        participant_, dds::topic_name(vehicle, info.suffix), descriptor, info.qos, options_.keep_all);
    sub->read_condition = dds::check_entity(
        dds_create_readcondition(sub->reader->endpoint().handle(), DDS_ANY_STATE),
        "dds_create_readcondition on " + sub->reader->topic_name());
    dds::check(dds_waitset_attach(waitset_, sub->read_condition, 0),
               "dds_waitset_attach on " + sub->reader->topic_name());
    subs_.push_back(std::move(sub));
  }
}

void Recorder::discover(std::int64_t timeout_ns) {
  if (!discovery_) return;
  for (const std::string& v : discovery_->poll(timeout_ns)) subscribe_vehicle(v);
  last_discovery_ns_ = wall_ns();
}

void Recorder::write_sample(Subscription& sub, const dds::SerializedSample& sample) {
  const std::int64_t now = wall_ns();
  if (sub.channel_id == 0) {
    const std::string type(sub.info->ros_type);
    auto it = schema_ids_.find(type);
    if (it == schema_ids_.end()) {
      const std::uint16_t id = writer_.add_schema(type, "ros2msg", msgs::ros2_msg_definition(type));
      it = schema_ids_.emplace(type, id).first;
    }
    sub.channel_id =
        writer_.add_channel(it->second, sub.ros_topic, "cdr",
                            {{"offered_qos_profiles", ros2_qos(sub.info->qos).to_offered_qos_yaml()}});
  }
  const std::int64_t publish_ns = sample.source_time_ns > 0 ? sample.source_time_ns : now;
  writer_.write(sub.channel_id, sub.sequence++, now, publish_ns, sample.cdr);
  ++sub.messages;
  sub.bytes += sample.cdr.size();
  ++messages_;
  if (sub.info->suffix == msgs::topics::kConfig) store_config(sub.vehicle, sample);
}

void Recorder::store_config(const std::string& vehicle, const dds::SerializedSample& sample) {
  std::string json;
  try {
    auto s = dds::deserialize<msgs::String>(sample.cdr);
    json = std::string(dds::str(s->data));
  } catch (const std::exception&) {
    return;  // recorded as a message anyway
  }
  auto& last = config_json_[vehicle];
  if (json == last) return;
  const auto config = parse_effective_config(json);
  if (!config) return;
  last = json;
  const std::int64_t now = wall_ns();
  for (const ConfigFile& f : config->files) {
    writer_.add_attachment(
        config_attachment_name(vehicle, f), "application/yaml",
        std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(f.text.data()),
                                      f.text.size()),
        now, now);
  }
  writer_.add_metadata(config_metadata_name(vehicle), config_metadata(*config));
}

std::size_t Recorder::drain() {
  std::size_t n = 0;
  for (auto& sub : subs_) {
    while (auto sample = sub->reader->take()) {
      write_sample(*sub, *sample);
      ++n;
    }
  }
  return n;
}

std::size_t Recorder::spin_once(std::int64_t timeout_ns) {
  if (!writer_.is_open()) throw std::logic_error("recorder: spin_once before open");
  if (discovery_ && wall_ns() - last_discovery_ns_ > 100 * time::kNsPerMs) discover(0);
  if (!subs_.empty() && timeout_ns > 0) {
    // Waits for any reader; returns early when one has data.
    dds::check(dds_waitset_wait(waitset_, nullptr, 0, timeout_ns), "dds_waitset_wait");
  } else if (timeout_ns > 0) {
    discover(timeout_ns);
  }
  const std::size_t n = drain();
  const std::int64_t now = wall_ns();
  end_time_ns_ = now;
  if (now - last_flush_ns_ >= options_.flush_interval_ns) {
    writer_.flush();
    last_flush_ns_ = now;
  }
  bytes_written_ = writer_.bytes_written();
  return n;
}

RecordingSummary Recorder::close() {
  if (!writer_.is_open()) return summary();
  drain();
  end_time_ns_ = wall_ns();
  writer_.close();
  bytes_written_ = std::filesystem::exists(path_) ? std::filesystem::file_size(path_) : 0;
  return summary();
}

RecordingSummary Recorder::summary() const {
  RecordingSummary s;
  s.path = path_;
  s.vehicle = options_.vehicle;
  s.vehicles.assign(vehicles_.begin(), vehicles_.end());
  s.start_time_ns = start_time_ns_;
  s.end_time_ns = end_time_ns_;
  s.messages = messages_;
  s.bytes_written = writer_.is_open() ? writer_.bytes_written() : bytes_written_;
  s.topics_subscribed = subs_.size();
  for (const auto& [vehicle, json] : config_json_) {
    if (!json.empty()) s.configs_stored.push_back(vehicle);
  }
  for (const auto& sub : subs_) {
    if (sub->messages == 0) continue;
    s.channels.push_back({sub->ros_topic, std::string(sub->info->ros_type), sub->messages, sub->bytes});
  }
  std::sort(s.channels.begin(), s.channels.end(),
            [](const ChannelCount& a, const ChannelCount& b) { return a.topic < b.topic; });
  return s;
}

nlohmann::json to_json(const RecordingSummary& s) {
  nlohmann::json channels = nlohmann::json::array();
  for (const ChannelCount& c : s.channels) {
    channels.push_back(
        {{"topic", c.topic}, {"type", c.ros_type}, {"messages", c.messages}, {"bytes", c.bytes}});
  }
  return {{"path", s.path},
          {"vehicle", s.vehicle.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.vehicle)},
          {"vehicles", s.vehicles},
          {"start_time_ns", s.start_time_ns},
          {"end_time_ns", s.end_time_ns},
          {"duration_s", time::to_s(s.end_time_ns - s.start_time_ns)},
          {"messages", s.messages},
          {"file_bytes", s.bytes_written},
          {"topics_subscribed", s.topics_subscribed},
          {"channels", channels},
          {"configs_stored", s.configs_stored}};
}

std::string format_summary(const RecordingSummary& s) {
  const double duration_s = time::to_s(s.end_time_ns - s.start_time_ns);
  std::size_t width = 5;
  for (const ChannelCount& c : s.channels) width = std::max(width, c.topic.size());
  std::string out;
  std::array<char, 512> line{};
  std::snprintf(line.data(), line.size(), "%-*s %10s %9s  %s\n", static_cast<int>(width), "topic",
                "messages", "rate_hz", "type");
  out += line.data();
  for (const ChannelCount& c : s.channels) {
    std::snprintf(line.data(), line.size(), "%-*s %10llu %9.1f  %s\n", static_cast<int>(width),
                  c.topic.c_str(), static_cast<unsigned long long>(c.messages),
                  duration_s > 0 ? static_cast<double>(c.messages) / duration_s : 0.0,
                  c.ros_type.c_str());
    out += line.data();
  }
  std::snprintf(line.data(), line.size(),
                "%llu messages on %zu channels in %.1f s, %llu bytes written to %s\n",
                static_cast<unsigned long long>(s.messages), s.channels.size(), duration_s,
                static_cast<unsigned long long>(s.bytes_written), s.path.c_str());
  out += line.data();
  return out;
}

}  // namespace kestrel::log
