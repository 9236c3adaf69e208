#include "gcs/calib_cli/sysid_cli.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "calib/sysid/sysid.h"
#include "common/log/mcap_reader.h"
#include "gcs/client/exit_codes.h"
#include "gcs/calib_cli/sysid_report.h"
#include "gcs/recorder/ros2_decoder.h"

namespace kestrel::gcs {
namespace {

namespace sysid = calib::sysid;
constexpr double kRadToDeg = 57.29577951308232;
constexpr double kGravity_mps2 = 9.81;  // as the simulator and the thrust-map fit use it
constexpr double kMcapGrid_s = 0.005;   // MCAP with setpoints: the fits' sample period
constexpr double kMaxGap_s = 0.05;      // 2.5 periods of the 50 Hz streams: longer is a gap
constexpr double kMinKnownModelVaf_pct = 90.0;  // a known-unit model used to separate a stick scale
constexpr double kRcModeAHalfWidth = 4000.0;  // mode switch: F 8000, A 0, P -8000 (n1-protocol.md)

bool held_column(const std::string& name) {
  return name.find("_cmd_") != std::string::npos || name.rfind("rc_", 0) == 0 ||
         name == "throttle_pct";
}

// Resamples (t, columns) to a uniform grid at the median step: commands held (a command is in
// effect from its stamp on), responses linear. `hold_commands` false: commands too are linear,
// for commands that were themselves sampled (the remote's sticks as the N1 broadcasts them: a
// broadcast shows the sticks of its instant, which held since the previous broadcast's, so
// holding them would delay the input by up to a period).
SysidTable resample(const std::vector<double>& t, std::map<std::string, std::vector<double>> raw,
                    const std::string& path, bool hold_commands = true) {
  if (t.size() < 20) throw std::runtime_error(path + ": fewer than 20 samples");
  std::vector<double> d;
  for (size_t i = 1; i < t.size(); ++i) d.push_back(t[i] - t[i - 1]);
  std::nth_element(d.begin(), d.begin() + static_cast<long>(d.size() / 2), d.end());
  const double dt = d[d.size() / 2];
  if (!(dt > 0.0)) throw std::runtime_error(path + ": time does not increase");
  SysidTable out;
  out.dt_s = dt;
  const int n = static_cast<int>(std::floor((t.back() - t.front()) / dt)) + 1;
  for (auto& [name, v] : raw) {
    std::vector<double> r(static_cast<size_t>(n));
    size_t j = 0;
    const bool held = hold_commands && held_column(name);
    for (int i = 0; i < n; ++i) {
      const double ti = t.front() + i * dt;
      const double eps = 1e-3 * dt;  // printed times are rounded: a sample at ti is at ti
      while (j + 2 < t.size() && t[j + 1] <= ti + eps) ++j;
      if (held || t[j + 1] <= t[j]) {
        r[static_cast<size_t>(i)] = t[j + 1] <= ti + eps ? v[j + 1] : v[j];
      } else {
        const double a = std::clamp((ti - t[j]) / (t[j + 1] - t[j]), 0.0, 1.0);
        r[static_cast<size_t>(i)] = (1.0 - a) * v[j] + a * v[j + 1];
      }
    }
    out.columns[name] = std::move(r);
  }
  return out;
}

nlohmann::json quality_json(const sysid::FitQuality& q) {
  return {{"vaf_pct", q.vaf_pct}, {"rms", q.rms}, {"samples", q.samples}};
}

std::string quality_text(const sysid::FitQuality& q) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(2) << "VAF " << q.vaf_pct << " %, RMS " << std::setprecision(5)
    << q.rms;
  return s.str();
}

}  // namespace

SysidTable read_sysid_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path + ":1: empty file");
  std::vector<std::string> names;
  {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) {
      while (!c.empty() && (c.back() == '\r' || c.back() == ' ')) c.pop_back();
      names.push_back(c);
    }
  }
  const auto it = std::find(names.begin(), names.end(), "t_s");
  if (it == names.end()) throw std::runtime_error(path + ":1: no column t_s");
  const size_t ti = static_cast<size_t>(it - names.begin());
  std::vector<double> t;
  std::map<std::string, std::vector<double>> raw;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r") continue;
    std::stringstream ss(line);
    std::string c;
    std::vector<double> v;
    while (std::getline(ss, c, ',')) {
      try {
        v.push_back(std::stod(c));
      } catch (const std::exception&) {
        throw std::runtime_error(path + ":" + std::to_string(line_no) + ": '" + c +
                                 "' is not a number");
      }
    }
    if (v.size() != names.size()) {
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": " +
                               std::to_string(v.size()) + " values, header has " +
                               std::to_string(names.size()));
    }
    t.push_back(v[ti]);
    for (size_t k = 0; k < names.size(); ++k) {
      if (k != ti) raw[names[k]].push_back(v[k]);
    }
  }
  return resample(t, std::move(raw), path);
}

namespace {

// One topic of an MCAP log decoded into named columns (the first ros2msg schema seen on it).
struct TopicColumns {
  std::optional<MsgSchema> schema;
  uint16_t channel = 0;
  std::map<std::string, size_t> col;
  std::vector<std::vector<std::string>> rows;
  bool take(const log::MessageView& m, const std::string& suffix) {
    const std::string& topic = m.channel->topic;
    if (topic.size() < suffix.size() ||
        topic.compare(topic.size() - suffix.size(), suffix.size(), suffix) != 0) {
      return false;
    }
    if (!schema) {
      if (!m.schema || m.schema->encoding != "ros2msg") return true;
      schema.emplace(m.schema->name,
                     std::string_view(reinterpret_cast<const char*>(m.schema->data.data()),
                                      m.schema->data.size()));
      channel = m.channel->id;
      const std::vector<std::string> names = schema->columns();
      for (size_t i = 0; i < names.size(); ++i) col[names[i]] = i;
    }
    if (m.channel->id != channel) return true;
    try {
      rows.push_back(schema->decode(m.message->data));
    } catch (const std::exception&) {
    }
    return true;
  }
  double num(size_t row, const char* name) const { return std::stod(rows[row][col.at(name)]); }
  // header.stamp in seconds (the daemon's clock: the simulator's in lockstep).
  double stamp_s(size_t row) const { return num(row, "header.stamp"); }  // Time as seconds
  void require(const std::string& path, const std::string& topic,
               std::initializer_list<const char*> names) const {
    for (const char* need : names) {
      if (!col.count(need)) throw std::runtime_error(path + ": " + topic + " has no " + need);
    }
  }
};

}  // namespace

namespace {

// One table of an MCAP log: with_setpoints, the spans the onboard setpoints cover (the N1 flies
// the logged commands there); otherwise the spans with the remote in A (its sticks command
// attitude).
SysidTable mcap_table(const std::string& path, const TopicColumns& state, const TopicColumns& setpoint,
                      bool with_setpoints) {
  // With setpoints: the span they cover (the N1 flies the logged commands only there).
  double t_from = -1e300, t_to = 1e300;
  if (with_setpoints) {
    t_from = setpoint.stamp_s(0);
    t_to = setpoint.stamp_s(setpoint.rows.size() - 1);
  }
  std::vector<double> t;
  std::map<std::string, std::vector<double>> raw;
  for (size_t i = 0; i < state.rows.size(); ++i) {
    const double ti = state.stamp_s(i);
    if (ti < t_from || ti > t_to) continue;
    // Without setpoints: only where the remote flies in A (its sticks command attitude).
    if (!with_setpoints && std::abs(state.num(i, "rc_mode")) >= kRcModeAHalfWidth) continue;
    // With setpoints: only in F (out of F the N1 ignores them; the rows left out make a gap).
    if (with_setpoints && state.num(i, "rc_mode") < kRcModeAHalfWidth) continue;
    if (!t.empty() && ti <= t.back()) continue;  // duplicates / reordering
    const double w = state.num(i, "q_ned_frd.w"), x = state.num(i, "q_ned_frd.x"),
                 y = state.num(i, "q_ned_frd.y"), z = state.num(i, "q_ned_frd.z");
    // ZYX Euler of FRD in NED; FLU roll = FRD roll, FLU pitch = -FRD pitch, FLU yaw rate = -r.
    const double roll = std::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
    const double pitch = std::asin(std::clamp(2.0 * (w * y - z * x), -1.0, 1.0));
    t.push_back(ti);
    raw["roll_rad"].push_back(roll);
    raw["pitch_rad"].push_back(-pitch);
    raw["yaw_rate_radps"].push_back(-state.num(i, "w_frd_radps.z"));
    raw["rc_roll"].push_back(state.num(i, "rc_roll"));
    raw["rc_pitch"].push_back(state.num(i, "rc_pitch"));
    raw["rc_yaw"].push_back(state.num(i, "rc_yaw"));
    if (with_setpoints) {
      // Specific force (FRD body, as the N1 broadcasts it) turned into NED: its up component
      // minus gravity is the vertical acceleration.
      const Eigen::Quaterniond q_ned_frd(w, x, y, z);
      const Eigen::Vector3d f_frd(state.num(i, "acceleration.x"), state.num(i, "acceleration.y"),
                                  state.num(i, "acceleration.z"));
      const Eigen::Vector3d f_ned = q_ned_frd.normalized() * f_frd;
      raw["a_up_mps2"].push_back(-f_ned.z() - kGravity_mps2);
      raw["tilt_cos"].push_back(std::cos(roll) * std::cos(pitch));
    }
  }
  if (!with_setpoints) {
    // The spans in A (each contiguous, without lost samples), resampled, one after the other.
    if (t.size() < 20) {
      throw std::runtime_error(path + ": no onboard setpoints and fewer than 20 samples with the remote in A "
                               "(sticks commanding attitude): nothing to identify");
    }
    SysidTable out;
    out.from_mcap = true;
    size_t from = 0;
    for (size_t i = 1; i <= t.size(); ++i) {
      if (i < t.size() && t[i] - t[i - 1] <= kMaxGap_s) continue;
      if (i - from >= 20) {
        std::vector<double> ts(t.begin() + static_cast<long>(from), t.begin() + static_cast<long>(i));
        std::map<std::string, std::vector<double>> part;
        for (const auto& [name, v] : raw) {
          part[name] = std::vector<double>(v.begin() + static_cast<long>(from), v.begin() + static_cast<long>(i));
        }
        SysidTable seg = resample(ts, std::move(part), path, false);
        if (out.columns.empty()) {
          out.dt_s = seg.dt_s;
          out.columns = std::move(seg.columns);
        } else {
          out.restarts.push_back(static_cast<int>(out.columns.begin()->second.size()));
          for (auto& [name, v] : out.columns) {
            const std::vector<double>& add = seg.columns.at(name);
            v.insert(v.end(), add.begin(), add.end());
          }
        }
      } else {
        ++out.gaps;
      }
      from = i;
    }
    if (out.columns.empty()) throw std::runtime_error(path + ": no span of 20 samples in A without a gap");
    return out;
  }
  if (t.size() < 20) throw std::runtime_error(path + ": fewer than 20 autopilot samples under setpoints");
  // A grid finer than the 50 Hz broadcast: the setpoints (sent on the controller's own 50 Hz
  // schedule, not in phase with the broadcast) take effect at their own stamps, the responses
  // are interpolated linearly between broadcasts.
  // Samples lost by the recording (sensor-data QoS drops when the recorder falls behind): grid
  // points whose setpoint or broadcasts are more than kMaxGap_s away are left out, and the models
  // restart after them.
  SysidTable out;
  out.from_mcap = true;
  out.dt_s = kMcapGrid_s;
  const int n_all = static_cast<int>(std::floor((t.back() - t.front()) / kMcapGrid_s)) + 1;
  std::vector<int> kept;
  {
    size_t j = 0, k = 0;
    bool in_gap = false;
    for (int g = 0; g < n_all; ++g) {
      const double tg = t.front() + g * kMcapGrid_s;
      while (j + 2 < t.size() && t[j + 1] <= tg) ++j;
      while (k + 1 < setpoint.rows.size() && setpoint.stamp_s(k + 1) <= tg) ++k;
      const bool gap = t[j + 1] - t[j] > kMaxGap_s || tg - setpoint.stamp_s(k) > kMaxGap_s ||
                       (k + 1 < setpoint.rows.size() && setpoint.stamp_s(k + 1) - setpoint.stamp_s(k) > kMaxGap_s);
      if (gap) {
        if (!in_gap) ++out.gaps;
        in_gap = true;
        continue;
      }
      if (in_gap && !kept.empty()) out.restarts.push_back(static_cast<int>(kept.size()));
      in_gap = false;
      kept.push_back(g);
    }
  }
  const int n = static_cast<int>(kept.size());
  if (n < 20) throw std::runtime_error(path + ": fewer than 20 samples without gaps");
  for (auto& [name, v] : raw) {
    std::vector<double> r(static_cast<size_t>(n));
    size_t j = 0;
    for (int i = 0; i < n; ++i) {
      const double tg = t.front() + kept[static_cast<size_t>(i)] * kMcapGrid_s;
      while (j + 2 < t.size() && t[j + 1] <= tg) ++j;
      const double a = std::clamp((tg - t[j]) / (t[j + 1] - t[j]), 0.0, 1.0);
      r[static_cast<size_t>(i)] = (1.0 - a) * v[j] + a * v[j + 1];
    }
    out.columns[name] = std::move(r);
  }
  for (const auto& [column, field, scale] :
       {std::tuple{"roll_cmd_rad", "roll_deg", 1.0 / kRadToDeg},
        std::tuple{"pitch_cmd_rad", "pitch_deg", 1.0 / kRadToDeg},
        std::tuple{"yaw_rate_cmd_radps", "yaw_rate_degps", 1.0 / kRadToDeg},
        std::tuple{"throttle_pct", "thrust_pct", 1.0}}) {
    std::vector<double> r(static_cast<size_t>(n));
    size_t k = 0;  // the setpoint in effect
    for (int i = 0; i < n; ++i) {
      const double tg = t.front() + kept[static_cast<size_t>(i)] * kMcapGrid_s;
      while (k + 1 < setpoint.rows.size() && setpoint.stamp_s(k + 1) <= tg) ++k;
      r[static_cast<size_t>(i)] = setpoint.num(k, field) * scale;
    }
    out.columns[column] = std::move(r);
  }
  return out;
}

}  // namespace

std::vector<SysidTable> read_sysid_mcap_tables(const std::string& path) {
  log::FileSource source(path);
  log::StreamReader reader(source);
  log::MessageView m;
  TopicColumns state, setpoint;
  while (reader.next_message(m)) {
    if (!state.take(m, "autopilot/state")) setpoint.take(m, "control/n1_setpoint");
  }
  if (reader.error() && state.rows.empty()) throw std::runtime_error(path + ": " + reader.error()->message());
  if (state.rows.empty()) throw std::runtime_error(path + ": no autopilot/state messages");
  state.require(path, "autopilot/state",
                {"header.stamp", "q_ned_frd.w", "q_ned_frd.x",
                 "q_ned_frd.y", "q_ned_frd.z", "w_frd_radps.z", "acceleration.x", "acceleration.y",
                 "acceleration.z", "rc_roll", "rc_pitch", "rc_yaw", "rc_mode"});
  const bool with_setpoints = setpoint.rows.size() >= 20;
  if (with_setpoints) {
    setpoint.require(path, "control/n1_setpoint",
                     {"header.stamp", "roll_deg", "pitch_deg",
                      "thrust_pct", "yaw_rate_degps"});
  }
  size_t in_a = 0;
  for (size_t i = 0; i < state.rows.size(); ++i) {
    if (std::abs(state.num(i, "rc_mode")) < kRcModeAHalfWidth) ++in_a;
  }
  std::vector<SysidTable> out;
  std::string why;
  if (with_setpoints) {
    try {
      out.push_back(mcap_table(path, state, setpoint, true));
    } catch (const std::runtime_error& e) {
      why = e.what();
    }
  }
  if (in_a >= 20 || !with_setpoints) {
    try {
      out.push_back(mcap_table(path, state, setpoint, false));
    } catch (const std::runtime_error& e) {
      if (!why.empty()) why += "; ";
      why += e.what();
    }
  }
  if (out.empty()) throw std::runtime_error(why);
  return out;
}

SysidTable read_sysid_mcap(const std::string& path) { return read_sysid_mcap_tables(path).front(); }

std::vector<SysidTable> read_sysid_inputs(const std::string& path) {
  const bool csv = path.size() >= 4 && path.compare(path.size() - 4, 4, ".csv") == 0;
  return csv ? std::vector<SysidTable>{read_sysid_csv(path)} : read_sysid_mcap_tables(path);
}

SysidTable read_sysid_input(const std::string& path) { return read_sysid_inputs(path).front(); }

int run_sysid(const SysidArgs& args, std::ostream& out, std::ostream& err) {
  std::ostringstream txt;
  try {
    if (args.logs.empty()) {
      err << "kestrel calib sysid: no log given\n";
      return kExitUsage;
    }
    // One table per log; each fit takes the logs that hold its columns, one after the other
    // (the model restarts at each log's start), so a stick log of the remote in A and a log of
    // onboard commands in known units can be given together.
    std::vector<SysidTable> tables;
    std::vector<std::string> table_logs;  // the log of each table
    for (const std::string& log : args.logs) {
      for (SysidTable& t : read_sysid_inputs(log)) {
        tables.push_back(std::move(t));
        table_logs.push_back(log);
      }
    }
    std::optional<SysidTable> val;
    if (!args.validate_log.empty()) val = read_sysid_input(args.validate_log);
    const SysidTable& first = tables.front();
    const double neutral = args.stick_neutral >= 0.0 ? args.stick_neutral
                                                     : (first.from_mcap ? 0.0 : 1024.0);
    const double half = args.stick_half_range > 0.0 ? args.stick_half_range
                                                    : (first.from_mcap ? 10000.0 : 660.0);
    auto has = [](const SysidTable& t, const char* a, const char* b) {
      return t.columns.count(a) && t.columns.count(b);
    };
    auto moves = [](const SysidTable& t, const char* column) {
      const auto it = t.columns.find(column);
      if (it == t.columns.end() || it->second.empty()) return false;
      const auto [lo, hi] = std::minmax_element(it->second.begin(), it->second.end());
      return *hi - *lo >= 1.0;  // the sticks did not move (onboard control) otherwise
    };
    auto series = [](const SysidTable& t, const char* u, const char* y, double u_off = 0.0,
                     double u_scale = 1.0) {
      sysid::Series s;
      s.dt_s = t.dt_s;
      for (double v : t.columns.at(u)) s.u.push_back((v - u_off) * u_scale);
      s.y = t.columns.at(y);
      s.restarts = t.restarts;
      return s;
    };
    // The logs that hold (u, y) [and whose column `moving` moves], concatenated; nullopt if none.
    auto gather = [&](const std::vector<SysidTable>& from, const char* u, const char* y,
                      const char* moving = nullptr, double u_off = 0.0,
                      double u_scale = 1.0) -> std::optional<sysid::Series> {
      std::optional<sysid::Series> all;
      for (size_t i = 0; i < from.size(); ++i) {
        const SysidTable& t = from[i];
        if (!has(t, u, y) || (moving && !moves(t, moving))) continue;
        const sysid::Series s = series(t, u, y, u_off, u_scale);
        if (!all) {
          all = s;
          continue;
        }
        if (std::abs(s.dt_s - all->dt_s) > 1e-3 * all->dt_s) {
          throw std::runtime_error(table_logs[i] + ": sampled every " + std::to_string(s.dt_s) +
                                   " s, the other logs of " + u + " every " + std::to_string(all->dt_s) +
                                   " s: give them in separate calls");
        }
        const int offset = static_cast<int>(all->u.size());
        all->restarts.push_back(offset);
        for (int r : s.restarts) all->restarts.push_back(offset + r);
        all->u.insert(all->u.end(), s.u.begin(), s.u.end());
        all->y.insert(all->y.end(), s.y.begin(), s.y.end());
      }
      return all;
    };
    sysid::FitOptions fo;
    sysid::FitOptions fo_delay;
    fo_delay.fit_dead_time = args.dead_time;
    nlohmann::json j;
    j["inputs"] = args.logs;
    int gaps = 0;
    for (const SysidTable& t : tables) gaps += t.gaps;
    j["sample_period_s"] = first.dt_s;
    j["gaps"] = gaps;
    if (gaps > 0) {
      txt << gaps << " gap(s) in the log (samples the recording lost): the models restart after each\n";
    }
    sysid::Identification id;
    bool any = false;
    std::vector<SysidPlot> plots;
    auto plot = [&](const std::string& name, const std::string& title, const std::string& ylabel,
                    const std::vector<double>& y, std::vector<double> model, double scale,
                    const sysid::FitQuality& q, double dt_s) {
      std::ostringstream t;
      t << title << std::fixed << std::setprecision(2) << " (VAF " << q.vaf_pct << " %)";
      plots.push_back(SysidPlot{name, t.str(), ylabel, dt_s, y, std::move(model), scale});
    };
    txt << std::fixed;
    for (const auto& [axis, cmd, resp] :
         {std::tuple{"roll", "roll_cmd_rad", "roll_rad"},
          std::tuple{"pitch", "pitch_cmd_rad", "pitch_rad"}}) {
      const std::optional<sysid::Series> gathered = gather(tables, cmd, resp);
      if (!gathered) continue;
      any = true;
      const sysid::Series& s = *gathered;
      const sysid::FirstOrderFit f1 = sysid::fit_first_order(s, fo_delay);
      const sysid::SecondOrderFit f2 = sysid::fit_second_order(s, fo);
      (std::string(axis) == "roll" ? id.roll_first : id.pitch_first) = f1;
      (std::string(axis) == "roll" ? id.roll_second : id.pitch_second) = f2;
      plot(std::string(axis) + "_first_order", std::string(axis) + ", first order",
           std::string(axis) + " [deg]", s.y, sysid::simulate_first_order(f1, s),
           kRadToDeg, f1.quality, s.dt_s);
      plot(std::string(axis) + "_second_order", std::string(axis) + ", second order",
           std::string(axis) + " [deg]", s.y,
           sysid::simulate_second_order(f2, s),
           kRadToDeg, f2.quality, s.dt_s);
      nlohmann::json a;
      a["first_order"] = {{"time_constant_s", f1.time_constant_s},
                          {"time_constant_std_s", f1.time_constant_std_s},
                          {"gain", f1.gain}, {"gain_std", f1.gain_std},
                          {"dead_time_s", f1.dead_time_s}, {"quality", quality_json(f1.quality)}};
      a["second_order"] = {{"natural_frequency_radps", f2.natural_frequency_radps},
                           {"natural_frequency_std_radps", f2.natural_frequency_std_radps},
                           {"damping", f2.damping}, {"damping_std", f2.damping_std},
                           {"gain", f2.gain}, {"gain_std", f2.gain_std},
                           {"quality", quality_json(f2.quality)}};
      txt << std::setprecision(4) << axis << ": first order tau " << f1.time_constant_s << " +- "
          << f1.time_constant_std_s << " s, k " << f1.gain << " +- " << f1.gain_std
          << ", dead time " << f1.dead_time_s << " s (" << quality_text(f1.quality) << ")\n"
          << "       second order wn " << f2.natural_frequency_radps << " +- "
          << f2.natural_frequency_std_radps << " rad/s, damping " << f2.damping << " +- "
          << f2.damping_std << ", gain " << f2.gain << " +- " << f2.gain_std << " ("
          << quality_text(f2.quality) << ")\n";
      if (val && has(*val, cmd, resp)) {
        const sysid::Series vs = series(*val, cmd, resp);
        const auto q1 = sysid::validate_first_order(f1, vs);
        const auto q2 = sysid::validate_second_order(f2, vs);
        a["validation"] = {{"first_order", quality_json(q1)}, {"second_order", quality_json(q2)}};
        txt << "       validation: first order " << quality_text(q1) << ", second order "
            << quality_text(q2) << "\n";
      }
      j["axes"][axis] = a;
    }
    // Sticks against attitude (logs where they move: the remote in A): with a known-unit fit of
    // the attitude, the scale; otherwise second order on the normalised stick (gain = attitude per
    // full stick x the N1's gain).
    for (const auto& [axis, rc, resp] : {std::tuple{"roll", "rc_roll", "roll_rad"},
                                         std::tuple{"pitch", "rc_pitch", "pitch_rad"}}) {
      const std::optional<sysid::Series> gathered = gather(tables, rc, resp, rc);
      if (!gathered) continue;
      any = true;
      const sysid::Series& s = *gathered;
      const sysid::SecondOrderFit& att =
          std::string(axis) == "roll" ? id.roll_second : id.pitch_second;
      // The attitude model in known units separates the N1's gain from the stick scale only if
      // it explains its own data (a log whose setpoints only held a hover does not).
      const bool known = j.contains("axes") && j["axes"].contains(axis) &&
                         j["axes"][axis].contains("second_order") && att.converged &&
                         att.quality.vaf_pct >= kMinKnownModelVaf_pct;
      if (!known && j.contains("axes") && j["axes"].contains(axis) && j["axes"][axis].contains("second_order")) {
        txt << std::setprecision(2) << axis << ": the known-unit attitude fit explains too little (VAF "
            << att.quality.vaf_pct << " % < " << kMinKnownModelVaf_pct << " %) to separate the stick scale\n";
      }
      sysid::StickScaleFit st;
      if (known) {
        st = sysid::fit_stick_scale(s, att, fo, neutral, half);
        sysid::SecondOrderFit m = att;
        m.gain = att.gain * st.full_stick_rad / half;
        m.bias = st.bias;
        sysid::Series centred = s;
        for (double& u : centred.u) u -= neutral;
        plot(std::string(axis) + "_stick", std::string(axis) + ", stick through the attitude model",
             std::string(axis) + " [deg]", s.y, sysid::simulate_second_order(m, centred), kRadToDeg,
             st.quality, s.dt_s);
      } else {
        sysid::SecondOrderFit init;
        init.gain = 0.5;
        const sysid::Series normalised = *gather(tables, rc, resp, rc, neutral, 1.0 / half);
        const sysid::SecondOrderFit f = sysid::fit_second_order(normalised, fo, init);
        st.neutral_counts = neutral;
        st.half_range_counts = half;
        st.full_stick_rad = f.gain;
        st.full_stick_std_rad = f.gain_std;
        st.quality = f.quality;
        st.converged = f.converged;
        plot(std::string(axis) + "_stick", std::string(axis) + ", stick, second order",
             std::string(axis) + " [deg]", s.y, sysid::simulate_second_order(f, normalised), kRadToDeg,
             f.quality, s.dt_s);
        txt << std::setprecision(4) << axis << " (sticks only): second order wn "
            << f.natural_frequency_radps << " rad/s, damping " << f.damping << "\n";
      }
      (std::string(axis) == "roll" ? id.roll_stick : id.pitch_stick) = st;
      txt << std::setprecision(4) << axis << " stick: full stick (" << half << " counts) "
          << st.full_stick_rad * kRadToDeg << " +- " << st.full_stick_std_rad * kRadToDeg
          << " deg" << (known ? "" : " x the N1's attitude gain") << " ("
          << quality_text(st.quality) << ")\n";
      j["axes"][axis]["stick"] = {{"full_stick_deg", st.full_stick_rad * kRadToDeg},
                                  {"full_stick_std_deg", st.full_stick_std_rad * kRadToDeg},
                                  {"includes_attitude_gain", !known},
                                  {"quality", quality_json(st.quality)}};
    }
    if (const std::optional<sysid::Series> gathered = gather(tables, "yaw_rate_cmd_radps", "yaw_rate_radps")) {
      any = true;
      const sysid::Series& s = *gathered;
      id.yaw_rate = sysid::fit_first_order(s, fo);
      plot("yaw_rate", "yaw rate, first order", "yaw rate [deg/s]", s.y,
           sysid::simulate_first_order(id.yaw_rate, s), kRadToDeg, id.yaw_rate.quality, s.dt_s);
      txt << std::setprecision(4) << "yaw rate: tau " << id.yaw_rate.time_constant_s << " +- "
          << id.yaw_rate.time_constant_std_s << " s, k " << id.yaw_rate.gain << " +- "
          << id.yaw_rate.gain_std << " (" << quality_text(id.yaw_rate.quality) << ")\n";
      j["axes"]["yaw_rate"] = {{"time_constant_s", id.yaw_rate.time_constant_s},
                               {"gain", id.yaw_rate.gain},
                               {"quality", quality_json(id.yaw_rate.quality)}};
    }
    // The yaw stick against the yaw rate (first order on the normalised stick; clockwise stick =
    // negative FLU rate): with the yaw-rate fit's gain, the yaw rate per full stick.
    if (const std::optional<sysid::Series> gathered =
            gather(tables, "rc_yaw", "yaw_rate_radps", "rc_yaw", neutral, -1.0 / half)) {
      any = true;
      sysid::FirstOrderFit init;
      init.gain = 1.0;
      const sysid::FirstOrderFit f = sysid::fit_first_order(*gathered, fo_delay, init);
      const bool known = j.contains("axes") && j["axes"].contains("yaw_rate") && id.yaw_rate.converged &&
                         id.yaw_rate.quality.vaf_pct >= kMinKnownModelVaf_pct;
      const double k = known ? id.yaw_rate.gain : 1.0;
      const double full = f.gain / k, full_std = f.gain_std / k;
      plot("yaw_stick", "yaw stick, first order", "yaw rate [deg/s]", gathered->y,
           sysid::simulate_first_order(f, *gathered), kRadToDeg, f.quality, gathered->dt_s);
      txt << std::setprecision(4) << "yaw stick: full stick (" << half << " counts) " << full * kRadToDeg
          << " +- " << full_std * kRadToDeg << " deg/s" << (known ? "" : " x the N1's yaw-rate gain")
          << ", tau " << f.time_constant_s << " s (" << quality_text(f.quality) << ")\n";
      j["axes"]["yaw_rate"]["stick"] = {{"full_stick_degps", full * kRadToDeg},
                                        {"full_stick_std_degps", full_std * kRadToDeg},
                                        {"time_constant_s", f.time_constant_s},
                                        {"includes_yaw_rate_gain", !known},
                                        {"quality", quality_json(f.quality)}};
    }
    const std::optional<sysid::Series> throttle = gather(tables, "throttle_pct", "a_up_mps2");
    const std::optional<sysid::Series> tilt = gather(tables, "tilt_cos", "a_up_mps2");
    if (throttle && tilt) {
      if (!(args.mass_kg > 0.0)) {
        err << "kestrel calib sysid: the thrust map needs --mass KG; skipped\n";
      } else {
        any = true;
        sysid::ThrustSeries ts;
        ts.dt_s = throttle->dt_s;
        ts.throttle_pct = throttle->u;
        ts.a_up_mps2 = throttle->y;
        ts.tilt_cos = tilt->u;
        ts.restarts = throttle->restarts;
        id.thrust = sysid::fit_thrust_map(ts, args.mass_kg);
        id.has_thrust = true;
        plot("thrust_map", "thrust map: vertical acceleration", "a_up [m/s^2]", ts.a_up_mps2,
             sysid::simulate_thrust_map(id.thrust, ts), 1.0, id.thrust.quality, ts.dt_s);
        txt << std::setprecision(4) << "thrust map: throttle_pct = " << id.thrust.offset_pct
            << " + " << id.thrust.slope_pct_per_N << " thrust_N; hover "
            << id.thrust.hover_throttle_pct << " % (" << quality_text(id.thrust.quality) << ")\n";
        j["thrust_map"] = {{"offset_pct", id.thrust.offset_pct},
                           {"slope_pct_per_N", id.thrust.slope_pct_per_N},
                           {"hover_throttle_pct", id.thrust.hover_throttle_pct},
                           {"motor_time_constant_s", id.thrust.motor_time_constant_s},
                           {"quality", quality_json(id.thrust.quality)}};
      }
    }
    if (!any) {
      err << "kestrel calib sysid: " << args.logs.front()
          << ": none of the command/response columns the fits need\n";
      return kExitFailure;
    }
    const std::string yaml = sysid::parameters_yaml(id);
    if (!args.out_path.empty()) {
      std::ofstream f(args.out_path, std::ios::trunc);
      if (!(f << yaml)) {
        err << "kestrel calib sysid: " << args.out_path << ": cannot write\n";
        return kExitFailure;
      }
      txt << "wrote " << args.out_path << "\n";
    }
    if (!args.report_dir.empty()) {
      const SysidReportResult rep = write_sysid_report(args.report_dir, plots);
      j["report"] = {{"dir", args.report_dir}, {"plots", rep.plots}, {"error", rep.error}};
      txt << "report: " << rep.plots.size() << " plot(s) in " << args.report_dir << "\n";
      if (!rep.error.empty()) err << "kestrel calib sysid: report: " << rep.error << "\n";
    }
    if (args.json) {
      out << j.dump(2) << "\n";
    } else {
      out << txt.str();
    }
    return kExitOk;
  } catch (const std::exception& e) {
    err << "kestrel calib sysid: " << e.what() << "\n";
    return kExitFailure;
  }
}

}  // namespace kestrel::gcs
