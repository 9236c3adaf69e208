#include "gcs/client/mission_cli.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "gcs/client/exit_codes.h"

namespace kestrel::gcs {
namespace {

namespace ms = kestrel::missions;

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadToDeg = 180.0 / kPi;
constexpr double kStatsDt_s = 0.005;  // sampling of the per-segment statistics

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string waypoint_label(int index) {
  return index < 0 ? std::string("take-off") : "waypoints[" + std::to_string(index) + "]";
}

std::size_t error_count(const std::vector<ms::Diagnostic>& diagnostics) {
  return static_cast<std::size_t>(std::count_if(diagnostics.begin(), diagnostics.end(),
                                                [](const auto& d) { return !d.warning; }));
}

// {"errors": [...], "warnings": [...]}
void add_diagnostics(nlohmann::json& j, const std::vector<ms::Diagnostic>& diagnostics) {
  j["errors"] = nlohmann::json::array();
  j["warnings"] = nlohmann::json::array();
  for (const auto& d : diagnostics) j[d.warning ? "warnings" : "errors"].push_back(to_json(d));
}

void print_diagnostics(const std::vector<ms::Diagnostic>& diagnostics, std::ostream& os) {
  for (const auto& d : diagnostics) {
    os << (d.warning ? "warning: " : "") << d.to_string() << "\n";
  }
}

// One line: "file: valid: 4 waypoints x 3, 180.0 m, 190.5 s, max 1.00 m/s, ..."
std::string summary_line(const ms::Mission& m, const PlanSummary& s) {
  std::string line = std::to_string(s.waypoints) + (s.waypoints == 1 ? " waypoint" : " waypoints");
  if (s.repeat > 1) line += " x " + std::to_string(s.repeat);
  line += ", path " + fmt("%.2f", s.path_length_m) + " m, " + fmt("%.2f", s.duration_s) + " s";
  line += ", max " + fmt("%.2f", s.max_speed_mps) + " m/s, " + fmt("%.2f", s.max_accel_mps2) +
          " m/s^2, tilt " + fmt("%.1f", s.max_tilt_deg) + " deg";
  line += "; geofence height " + fmt("%g", m.geofence.max_height_m) + " m, distance " +
          fmt("%g", m.geofence.max_distance_m) + " m";
  if (!m.geofence.polygon_w_m.empty()) {
    line += ", polygon of " + std::to_string(m.geofence.polygon_w_m.size()) + " vertices";
  }
  line += ", breach " + std::string(ms::to_string(m.geofence.breach_action));
  return line;
}

// Loads and, when valid, plans. On success `plan` and `summary` are set.
struct Loaded {
  ms::MissionLoadResult result;
  std::optional<ms::MissionPlan> plan;
  PlanSummary summary;
  bool valid() const { return result.ok() && plan.has_value(); }
};

void plan_if_valid(Loaded& l) {
  if (!l.result.ok()) return;
  try {
    l.plan = ms::plan_mission(*l.result.mission);
    l.summary = summarize_plan(*l.result.mission, *l.plan);
  } catch (const std::exception& e) {
    // check_mission plans too and reports this; keep the file invalid if it happens anyway.
    ms::Diagnostic d;
    d.kind = ms::DiagnosticKind::kInfeasibleSegment;
    d.where = l.result.mission->location_of("waypoints");
    d.message = std::string("the trajectory cannot be planned: ") + e.what();
    l.result.diagnostics.push_back(d);
    l.plan.reset();
  }
}

}  // namespace

PlanSummary summarize_plan(const ms::Mission& mission, const ms::MissionPlan& plan) {
  PlanSummary s;
  s.waypoints = static_cast<int>(mission.waypoints.size());
  s.repeat = mission.repeat;
  const ms::Trajectory& traj = plan.trajectory;
  s.duration_s = traj.duration_s();
  const auto& segments = traj.segments();
  for (std::size_t k = 0; k < segments.size(); ++k) {
    SegmentSummary seg;
    seg.index = static_cast<int>(k);
    seg.to_waypoint = k < plan.segment_waypoint.size() ? plan.segment_waypoint[k] : -1;
    seg.from_waypoint = k == 0 ? -1 : plan.segment_waypoint[k - 1];
    seg.hold = segments[k].is_hold;
    seg.t_start_s = traj.segment_start_s(static_cast<int>(k));
    seg.t_end_s = seg.t_start_s + segments[k].duration_s;
    const int n = std::max(1, static_cast<int>(std::ceil(segments[k].duration_s / kStatsDt_s)));
    double prev_speed = 0.0;
    for (int i = 0; i <= n; ++i) {
      const double t = seg.t_start_s + segments[k].duration_s * i / n;
      const ms::TrajectorySample p = traj.sample(t);
      const double speed = p.v_w_mps.norm();
      if (i > 0) seg.length_m += 0.5 * (speed + prev_speed) * segments[k].duration_s / n;
      prev_speed = speed;
      seg.peak_speed_mps = std::max(seg.peak_speed_mps, speed);
      seg.peak_accel_mps2 = std::max(seg.peak_accel_mps2, p.a_w_mps2.norm());
      const double tilt_rad =
          std::atan2(p.a_w_mps2.head<2>().norm(), ms::kGravity_mps2 + p.a_w_mps2.z());
      seg.peak_tilt_deg = std::max(seg.peak_tilt_deg, tilt_rad * kRadToDeg);
      seg.peak_yaw_rate_degps =
          std::max(seg.peak_yaw_rate_degps, std::abs(p.yaw_rate_radps) * kRadToDeg);
    }
    if (mission.reference == ms::ReferenceMode::kStep) {
      // The step itself: the straight jump from the previous reference point (segment midpoints,
      // so that the sample is not taken at a boundary).
      auto mid = [&](std::size_t i) {
        return traj.sample(traj.segment_start_s(static_cast<int>(i)) + 0.5 * segments[i].duration_s)
            .p_w_m;
      };
      const Eigen::Vector3d from = k == 0
                                       ? Eigen::Vector3d(mission.home_w_m.x(), mission.home_w_m.y(),
                                                         mission.takeoff_height_m)
                                       : mid(k - 1);
      seg.length_m = (mid(k) - from).norm();
    }
    s.path_length_m += seg.length_m;
    s.max_speed_mps = std::max(s.max_speed_mps, seg.peak_speed_mps);
    s.max_accel_mps2 = std::max(s.max_accel_mps2, seg.peak_accel_mps2);
    s.max_tilt_deg = std::max(s.max_tilt_deg, seg.peak_tilt_deg);
    s.max_yaw_rate_degps = std::max(s.max_yaw_rate_degps, seg.peak_yaw_rate_degps);
    s.segments.push_back(seg);
  }
  return s;
}

nlohmann::json to_json(const ms::Diagnostic& d) {
  return {{"line", d.where.line},          {"column", d.where.column}, {"field", d.where.key_path},
          {"kind", ms::to_string(d.kind)}, {"message", d.message},     {"text", d.to_string()}};
}

nlohmann::json summary_json(const ms::Mission& m, const PlanSummary& s) {
  nlohmann::json fence = {{"max_height_m", m.geofence.max_height_m},
                          {"max_distance_m", m.geofence.max_distance_m},
                          {"polygon_vertices", m.geofence.polygon_w_m.size()},
                          {"breach_action", ms::to_string(m.geofence.breach_action)}};
  return {{"name", m.name},
          {"reference", ms::to_string(m.reference)},
          {"yaw_mode", ms::to_string(m.yaw_mode)},
          {"waypoints", s.waypoints},
          {"repeat", s.repeat},
          {"segments", s.segments.size()},
          {"takeoff_height_m", m.takeoff_height_m},
          {"end_action", ms::to_string(m.end_action)},
          {"duration_s", s.duration_s},
          {"path_length_m", s.path_length_m},
          {"max_speed_mps", s.max_speed_mps},
          {"max_accel_mps2", s.max_accel_mps2},
          {"max_tilt_deg", s.max_tilt_deg},
          {"max_yaw_rate_degps", s.max_yaw_rate_degps},
          {"limits",
           {{"max_speed_mps", m.limits.max_speed_mps},
            {"max_accel_mps2", m.limits.max_accel_mps2},
            {"max_yaw_rate_degps", m.limits.max_yaw_rate_degps}}},
          {"geofence", fence}};
}

std::size_t write_reference_csv(const ms::Trajectory& trajectory, double rate_hz,
                                const std::string& path) {
  if (!(rate_hz > 0)) throw std::invalid_argument("CSV rate must be > 0 Hz");
  std::ofstream os(path);
  if (!os) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  os << "t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,ax_mps2,ay_mps2,az_mps2,yaw_rad,yaw_rate_radps\n";
  std::size_t rows = 0;
  char line[512];
  for (const ms::TrajectorySample& s : trajectory.sample_uniform(1.0 / rate_hz)) {
    std::snprintf(
        line, sizeof line, "%.4f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", s.t_s,
        s.p_w_m.x(), s.p_w_m.y(), s.p_w_m.z(), s.v_w_mps.x(), s.v_w_mps.y(), s.v_w_mps.z(),
        s.a_w_mps2.x(), s.a_w_mps2.y(), s.a_w_mps2.z(), s.yaw_unwrapped_rad, s.yaw_rate_radps);
    os << line;
    ++rows;
  }
  os.flush();
  if (!os) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  return rows;
}

std::optional<ms::GeodeticOrigin> parse_origin(const std::string& text, std::string* error) {
  auto fail = [&](const std::string& why) -> std::optional<ms::GeodeticOrigin> {
    if (error) *error = "--origin '" + text + "': " + why;
    return std::nullopt;
  };
  std::vector<double> values;
  std::stringstream ss(text);
  for (std::string part; std::getline(ss, part, ',');) {
    const char* begin = part.c_str();
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(begin, &end);
    while (end && *end == ' ') ++end;
    if (end == begin || (end && *end != '\0') || errno != 0 || !std::isfinite(v)) {
      return fail("'" + part + "' is not a number");
    }
    values.push_back(v);
  }
  if (values.size() != 3 || (!text.empty() && text.back() == ',')) {
    return fail("expected LAT,LON,ALT (degrees, degrees, metres AMSL)");
  }
  if (std::abs(values[0]) > 90.0) return fail("latitude must be in [-90, 90] deg");
  if (std::abs(values[1]) > 180.0) return fail("longitude must be in [-180, 180] deg");
  if (values[2] < -500.0 || values[2] > 10000.0) {
    return fail("altitude must be in [-500, 10000] m AMSL");
  }
  return ms::GeodeticOrigin{values[0], values[1], values[2]};
}

int run_mission_validate(const MissionValidateArgs& args, std::ostream& out, std::ostream& err) {
  (void)err;
  Loaded l{ms::load_mission_file(args.file), std::nullopt, {}};
  plan_if_valid(l);
  const std::size_t errors = error_count(l.result.diagnostics);
  if (args.json) {
    nlohmann::json j = {{"file", args.file}, {"valid", l.valid()}};
    add_diagnostics(j, l.result.diagnostics);
    j["summary"] = l.valid() ? summary_json(*l.result.mission, l.summary) : nlohmann::json();
    out << j.dump() << std::endl;
  } else {
    print_diagnostics(l.result.diagnostics, out);
    if (l.valid()) {
      out << args.file << ": valid: " << summary_line(*l.result.mission, l.summary) << "\n";
    } else {
      out << args.file << ": invalid: " << errors << (errors == 1 ? " error" : " errors") << "\n";
    }
    out << std::flush;
  }
  return l.valid() ? kExitOk : kExitFailure;
}

int run_mission_plan(const MissionPlanArgs& args, std::ostream& out, std::ostream& err) {
  if (!(args.csv_rate_hz > 0 && args.csv_rate_hz <= 10000)) {
    err << "kestrel mission plan: --rate must be in (0, 10000] Hz\n";
    return kExitUsage;
  }
  Loaded l{ms::load_mission_file(args.file), std::nullopt, {}};
  plan_if_valid(l);
  if (!l.valid()) {
    if (args.json) {
      nlohmann::json j = {{"file", args.file}, {"valid", false}};
      add_diagnostics(j, l.result.diagnostics);
      out << j.dump() << std::endl;
    } else {
      print_diagnostics(l.result.diagnostics, err);
      const std::size_t errors = error_count(l.result.diagnostics);
      err << args.file << ": invalid (" << errors << (errors == 1 ? " error" : " errors")
          << "), not planned\n";
    }
    return kExitFailure;
  }
  if (!args.json) print_diagnostics(l.result.diagnostics, err);  // warnings
  std::size_t rows = 0;
  if (!args.csv_path.empty()) {
    try {
      rows = write_reference_csv(l.plan->trajectory, args.csv_rate_hz, args.csv_path);
    } catch (const std::exception& e) {
      err << "kestrel mission plan: " << e.what() << "\n";
      return kExitFailure;
    }
  }
  const ms::Mission& m = *l.result.mission;
  const PlanSummary& s = l.summary;
  if (args.json) {
    nlohmann::json j = {{"file", args.file}, {"valid", true}};
    add_diagnostics(j, l.result.diagnostics);
    j["summary"] = summary_json(m, s);
    j["segments"] = nlohmann::json::array();
    for (const SegmentSummary& g : s.segments) {
      j["segments"].push_back({{"index", g.index},
                               {"from", g.from_waypoint},
                               {"to", g.to_waypoint},
                               {"hold", g.hold},
                               {"t_start_s", g.t_start_s},
                               {"t_end_s", g.t_end_s},
                               {"duration_s", g.t_end_s - g.t_start_s},
                               {"length_m", g.length_m},
                               {"peak_speed_mps", g.peak_speed_mps},
                               {"peak_accel_mps2", g.peak_accel_mps2},
                               {"peak_tilt_deg", g.peak_tilt_deg},
                               {"peak_yaw_rate_degps", g.peak_yaw_rate_degps}});
    }
    if (!args.csv_path.empty()) {
      j["csv"] = {{"path", args.csv_path}, {"rows", rows}, {"rate_hz", args.csv_rate_hz}};
    }
    out << j.dump() << std::endl;
    return kExitOk;
  }
  out << args.file << ": " << m.name << " (" << ms::to_string(m.reference) << "), "
      << summary_line(m, s) << "\n";
  char line[256];
  std::snprintf(line, sizeof line, "%4s  %-15s %-15s %8s %8s %8s %8s %8s %9s %8s %9s\n", "seg",
                "from", "to", "t0_s", "t1_s", "T_s", "len_m", "v_mps", "a_mps2", "tilt_deg",
                "yawr_dps");
  out << line;
  for (const SegmentSummary& g : s.segments) {
    std::snprintf(
        line, sizeof line, "%4d  %-15s %-15s %8.2f %8.2f %8.2f %8.2f %8.2f %9.2f %8.1f %9.1f%s\n",
        g.index, waypoint_label(g.from_waypoint).c_str(), waypoint_label(g.to_waypoint).c_str(),
        g.t_start_s, g.t_end_s, g.t_end_s - g.t_start_s, g.length_m, g.peak_speed_mps,
        g.peak_accel_mps2, g.peak_tilt_deg, g.peak_yaw_rate_degps, g.hold ? "  hold" : "");
    out << line;
  }
  if (!args.csv_path.empty()) {
    out << "reference at " << fmt("%g", args.csv_rate_hz) << " Hz: " << rows << " rows in "
        << args.csv_path << "\n";
  }
  out << std::flush;
  return kExitOk;
}

int run_mission_import(const MissionImportArgs& args, std::ostream& out, std::ostream& err) {
  std::string origin_error;
  const auto origin = parse_origin(args.origin, &origin_error);
  if (!origin) {
    err << "kestrel mission import-plan: " << origin_error << "\n";
    return kExitUsage;
  }
  ms::PlanImportOptions options;
  options.origin = *origin;
  options.name = args.name;
  if (args.max_height_m) options.geofence.max_height_m = *args.max_height_m;
  if (args.max_distance_m) options.geofence.max_distance_m = *args.max_distance_m;
  ms::MissionLoadResult imported = ms::import_qgc_plan_file(args.file, options);

  // The YAML written must itself be a valid mission file: re-parse the text before writing it.
  std::string yaml;
  std::vector<ms::Diagnostic> yaml_diagnostics;
  Loaded check;
  if (imported.ok()) {
    yaml = ms::write_mission_yaml(*imported.mission);
    const std::string yaml_name = args.out_path.empty() ? "<imported yaml>" : args.out_path;
    check.result = ms::parse_mission_yaml(yaml, yaml_name);
    plan_if_valid(check);
    yaml_diagnostics = check.result.diagnostics;
  }
  const bool valid = imported.ok() && check.valid();
  bool written = false;
  std::string write_error;
  if (valid && !args.out_path.empty()) {
    std::ofstream os(args.out_path);
    if (os) os << yaml;
    if (os) os.flush();
    written = static_cast<bool>(os);
    if (!written) write_error = "cannot write " + args.out_path + ": " + std::strerror(errno);
  }
  std::vector<ms::Diagnostic> all = imported.diagnostics;
  all.insert(all.end(), yaml_diagnostics.begin(), yaml_diagnostics.end());
  const int rc = !valid ? kExitFailure : (!write_error.empty() ? kExitFailure : kExitOk);
  if (args.json) {
    nlohmann::json j = {{"file", args.file},
                        {"valid", valid},
                        {"origin",
                         {{"latitude_deg", origin->latitude_deg},
                          {"longitude_deg", origin->longitude_deg},
                          {"altitude_m", origin->altitude_m}}}};
    add_diagnostics(j, all);
    j["summary"] = valid ? summary_json(*check.result.mission, check.summary) : nlohmann::json();
    j["output"] = args.out_path.empty() ? nlohmann::json() : nlohmann::json(args.out_path);
    j["written"] = written;
    if (!write_error.empty()) j["write_error"] = write_error;
    if (valid && args.out_path.empty()) j["yaml"] = yaml;
    out << j.dump() << std::endl;
    return rc;
  }
  print_diagnostics(all, err);
  if (!valid) {
    const std::size_t errors = error_count(all);
    err << args.file << ": import failed (" << errors << (errors == 1 ? " error" : " errors")
        << "), nothing written\n";
    return rc;
  }
  if (!write_error.empty()) {
    err << "kestrel mission import-plan: " << write_error << "\n";
    return rc;
  }
  if (args.out_path.empty()) {
    out << yaml;
    if (!yaml.empty() && yaml.back() != '\n') out << "\n";
    err << args.file << ": imported, valid: " << summary_line(*check.result.mission, check.summary)
        << "\n";
  } else {
    out << args.file << " -> " << args.out_path
        << ": valid: " << summary_line(*check.result.mission, check.summary) << "\n";
  }
  out << std::flush;
  return rc;
}

MissionCommands::MissionCommands(CLI::App& app) {
  CLI::App* mission = app.add_subcommand(
      "mission", "Mission files: validate, plan the reference trajectory, import QGC .plan");
  mission->require_subcommand(1);
  mission->footer(kExitCodeHelp);

  validate_cmd_ = mission->add_subcommand(
      "validate", "Report every problem of a mission file (file:line:column: field: message)");
  validate_cmd_->add_option("file", validate_.file, "Mission file (YAML)")->required();
  validate_cmd_->add_flag("--json", validate_.json,
                          "One JSON object: file, valid, errors, warnings, summary");
  validate_cmd_->footer(
      "Exit codes:\n  0    the mission is valid\n  1    invalid or unreadable\n  2    usage "
      "error\n");

  plan_cmd_ = mission->add_subcommand(
      "plan", "Plan a mission: per-segment times, lengths and peak speed/accel/tilt");
  plan_cmd_->add_option("file", plan_.file, "Mission file (YAML)")->required();
  plan_cmd_->add_flag("--json", plan_.json, "One JSON object: summary and segments");
  plan_cmd_->add_option("--csv", plan_.csv_path,
                        "Write the sampled reference here: t_s, x_m, y_m, z_m, vx_mps, vy_mps, "
                        "vz_mps, ax_mps2, ay_mps2, az_mps2, yaw_rad, yaw_rate_radps");
  plan_cmd_->add_option("--rate", plan_.csv_rate_hz, "CSV sampling rate, Hz")
      ->capture_default_str();
  plan_cmd_->footer(
      "Exit codes:\n  0    planned\n  1    invalid mission, or the CSV cannot be written\n"
      "  2    usage error\n");

  import_cmd_ = mission->add_subcommand(
      "import-plan", "Import a QGroundControl .plan as a mission YAML file and validate it");
  import_cmd_->add_option("file", import_.file, "QGroundControl .plan file (JSON)")->required();
  import_cmd_
      ->add_option("--origin", import_.origin,
                   "World origin LAT,LON,ALT (deg, deg, m AMSL); x east, y north, z up")
      ->required();
  import_cmd_->add_option("-o,--output", import_.out_path,
                          "Mission YAML to write (default: print it)");
  import_cmd_->add_option("--name", import_.name, "Mission name (default: the file name)");
  import_cmd_->add_option("--max-height", import_.max_height_m,
                          "geofence.max_height_m of the mission, m");
  import_cmd_->add_option("--max-distance", import_.max_distance_m,
                          "geofence.max_distance_m of the mission, m");
  import_cmd_->add_flag("--json", import_.json, "One JSON object (with the YAML without -o)");
  import_cmd_->footer(
      "Exit codes:\n  0    imported and valid\n  1    the import or the mission is invalid, or "
      "the output cannot be written (nothing is written for an invalid mission)\n"
      "  2    usage error (e.g. a malformed --origin)\n");
}

std::optional<int> MissionCommands::run() const {
  if (validate_cmd_->parsed()) return run_mission_validate(validate_, std::cout, std::cerr);
  if (plan_cmd_->parsed()) return run_mission_plan(plan_, std::cout, std::cerr);
  if (import_cmd_->parsed()) return run_mission_import(import_, std::cout, std::cerr);
  return std::nullopt;
}

}  // namespace kestrel::gcs
