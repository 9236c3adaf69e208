// kestrel_test_vehicle: a stand-in vehicle for tests of the DDS layer and of `kestrel` (a separate
// process, so the samples cross real DDS over loopback). It publishes VehicleStatus_ / LinkHealth_
// (latched, 5 Hz) and AutopilotState_ (sensor data, 50 Hz) for --vehicle, and answers Command_
// with CommandAck_: takeoff climbs at 1 m/s to the target height (flight status 2 then 3), land
// descends (4, then 1), hold is done at once in the air. It is not the daemon: no N1, no pty.
//
// Usage: kestrel_test_vehicle [--vehicle NAME] [--duration S] [--no-authority] [--ignore-commands]
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "common/dds/names.h"
#include "common/dds/participant.h"
#include "common/dds/reader.h"
#include "common/dds/sample.h"
#include "common/dds/writer.h"
#include "common/msgs/topics.h"
#include "common/msgs/types.h"

namespace {

namespace dds = kestrel::dds;
namespace msgs = kestrel::msgs;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

constexpr double kClimbRateMps = 1.0;
constexpr double kDefaultTakeoffHeightM = 1.2;
constexpr double kTickS = 0.02;        // 50 Hz
constexpr int kStatusEveryTicks = 10;  // 5 Hz

}  // namespace

int main(int argc, char** argv) {
  std::string vehicle = std::string(msgs::kDefaultVehicle);
  double duration_s = 30.0;
  bool authority = true;
  bool ignore_commands = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--vehicle" && i + 1 < argc) {
      vehicle = argv[++i];
    } else if (a == "--duration" && i + 1 < argc) {
      duration_s = std::atof(argv[++i]);
    } else if (a == "--no-authority") {
      authority = false;
    } else if (a == "--ignore-commands") {
      ignore_commands = true;
    } else {
      std::fprintf(stderr, "kestrel_test_vehicle: unknown argument '%s'\n", a.c_str());
      return 2;
    }
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  try {
    dds::Participant participant;
    dds::Writer<msgs::VehicleStatus> status_w(
        participant, dds::topic_name(vehicle, msgs::topics::kStatus), msgs::QosProfile::kLatched);
    dds::Writer<msgs::LinkHealth> link_w(participant, dds::topic_name(vehicle, msgs::topics::kLink),
                                         msgs::QosProfile::kLatched);
    dds::Writer<msgs::AutopilotState> state_w(
        participant, dds::topic_name(vehicle, msgs::topics::kAutopilotState),
        msgs::QosProfile::kSensorData);
    dds::Writer<msgs::CommandAck> ack_w(participant,
                                        dds::topic_name(vehicle, msgs::topics::kCommandAck));
    dds::Reader<msgs::Command> cmd_r(participant, dds::topic_name(vehicle, msgs::topics::kCommand));

    std::uint8_t flight_status =
        kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_STANDBY;
    double height_m = 0.0;
    double target_m = 0.0;
    struct Pending {
      bool active = false;
      std::uint64_t id = 0;
      std::string source;
      std::uint8_t kind = 0;
    } pending;
    std::uint64_t frames = 0;
    const std::int64_t start_ns = wall_ns();

    auto send_ack = [&](std::uint64_t id, const std::string& source, std::uint8_t kind,
                        std::uint8_t state, const std::string& reason) {
      dds::Sample<msgs::CommandAck> ack;
      ack->header.stamp = dds::to_ros_time(wall_ns());
      ack->request_id = id;
      dds::set_string(ack->source, source);
      ack->kind = kind;
      ack->state = state;
      dds::set_string(ack->reason, reason);
      ack_w.write(*ack);
    };

    for (int tick = 0; !g_stop && tick * kTickS < duration_s; ++tick) {
      // Commands.
      while (auto cmd = cmd_r.take()) {
        if (ignore_commands) continue;
        const std::uint64_t id = (*cmd)->request_id;
        const std::string source(dds::str((*cmd)->source));
        const std::uint8_t kind = (*cmd)->kind;
        using namespace std::string_literals;
        if (kind == kestrel_msgs_msg_dds__Command_Constants_KIND_TAKEOFF) {
          if (flight_status !=
              kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_STANDBY) {
            send_ack(id, source, kind, kestrel_msgs_msg_dds__CommandAck_Constants_STATE_REJECTED,
                     "not on the ground");
            continue;
          }
          target_m = std::isnan((*cmd)->target_height_m) ? kDefaultTakeoffHeightM
                                                         : (*cmd)->target_height_m;
          flight_status = kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_TAKING_OFF;
        } else if (kind == kestrel_msgs_msg_dds__Command_Constants_KIND_LAND) {
          if (flight_status != kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_IN_AIR) {
            send_ack(id, source, kind, kestrel_msgs_msg_dds__CommandAck_Constants_STATE_REJECTED,
                     "not in the air");
            continue;
          }
          flight_status = kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_LANDING;
        } else if (kind == kestrel_msgs_msg_dds__Command_Constants_KIND_HOLD) {
          if (flight_status != kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_IN_AIR) {
            send_ack(id, source, kind, kestrel_msgs_msg_dds__CommandAck_Constants_STATE_REJECTED,
                     "not in the air");
          } else {
            send_ack(id, source, kind, kestrel_msgs_msg_dds__CommandAck_Constants_STATE_ACCEPTED,
                     "");
            send_ack(id, source, kind, kestrel_msgs_msg_dds__CommandAck_Constants_STATE_DONE,
                     "holding");
          }
          continue;
        } else {
          send_ack(id, source, kind, kestrel_msgs_msg_dds__CommandAck_Constants_STATE_REJECTED,
                   "test vehicle: unsupported command '"s +
                       std::string(dds::str((*cmd)->kind_name)) + "'");
          continue;
        }
        send_ack(id, source, kind, kestrel_msgs_msg_dds__CommandAck_Constants_STATE_ACCEPTED, "");
        pending = {true, id, source, kind};
      }

      // Motion.
      if (flight_status == kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_TAKING_OFF) {
        height_m = std::min(target_m, height_m + kClimbRateMps * kTickS);
        if (height_m >= target_m)
          flight_status = kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_IN_AIR;
      } else if (flight_status ==
                 kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_LANDING) {
        height_m = std::max(0.0, height_m - kClimbRateMps * kTickS);
        if (height_m <= 0.0)
          flight_status = kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_STANDBY;
      }
      if (pending.active &&
          ((pending.kind == kestrel_msgs_msg_dds__Command_Constants_KIND_TAKEOFF &&
            flight_status == kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_IN_AIR) ||
           (pending.kind == kestrel_msgs_msg_dds__Command_Constants_KIND_LAND &&
            flight_status ==
                kestrel_msgs_msg_dds__VehicleStatus_Constants_FLIGHT_STATUS_STANDBY))) {
        send_ack(pending.id, pending.source, pending.kind,
                 kestrel_msgs_msg_dds__CommandAck_Constants_STATE_DONE, "");
        pending.active = false;
      }

      // Telemetry.
      ++frames;
      const std::int64_t now_ns = wall_ns();
      dds::Sample<msgs::AutopilotState> st;
      st->header.stamp = dds::to_ros_time(now_ns);
      dds::set_string(st->header.frame_id, "ned");
      st->presence = 0xfff;
      st->broadcast_seq = static_cast<std::uint16_t>(frames);
      st->q_ned_frd.w = 1.0;
      st->height_m = static_cast<float>(height_m);
      st->flight_status = flight_status;
      st->battery_pct = 87;
      st->control_device =
          authority ? kestrel_msgs_msg_dds__VehicleStatus_Constants_CONTROL_DEVICE_ONBOARD
                    : kestrel_msgs_msg_dds__VehicleStatus_Constants_CONTROL_DEVICE_REMOTE;
      st->rc_mode = 8000;
      state_w.write(*st);

      if (tick % kStatusEveryTicks == 0) {
        dds::Sample<msgs::VehicleStatus> s;
        s->header.stamp = dds::to_ros_time(now_ns);
        dds::set_string(s->vehicle, vehicle);
        s->link_state = kestrel_msgs_msg_dds__VehicleStatus_Constants_LINK_UP;
        s->authority_state = authority
                                 ? kestrel_msgs_msg_dds__VehicleStatus_Constants_AUTHORITY_OBTAINED
                                 : kestrel_msgs_msg_dds__VehicleStatus_Constants_AUTHORITY_REFUSED;
        dds::set_string(s->driver_state, authority ? "in_control" : "authority_refused");
        s->flight_status = flight_status;
        s->battery_pct = 87.0f;
        s->control_device = st->control_device;
        s->control_mode = 0;
        s->mode_switch = kestrel_msgs_msg_dds__VehicleStatus_Constants_MODE_SWITCH_F;
        s->broadcast_rate_hz = 50.0f;
        s->setpoint_rate_hz = 50.0f;
        dds::set_string(s->estimator_state, "off");
        dds::set_string(s->controller_state, "autopilot_task");
        dds::set_string(s->firmware_version, "test vehicle");
        s->uptime_ns = now_ns - start_ns;
        status_w.write(*s);

        dds::Sample<msgs::LinkHealth> l;
        l->header.stamp = dds::to_ros_time(now_ns);
        dds::set_string(l->vehicle, vehicle);
        dds::set_string(l->port, "/dev/null");
        l->broadcast_rate_hz = 50.0f;
        l->setpoint_rate_hz = 50.0f;
        l->frames_ok = frames;
        l->frames_sent = frames;
        l->last_frame_age_ns = 0;
        link_w.write(*l);
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(kTickS));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kestrel_test_vehicle: %s\n", e.what());
    return 1;
  }
  return 0;
}
