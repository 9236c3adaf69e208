#include "missions/trajectory/planner.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "missions/trajectory/min_derivative.h"

namespace kestrel::missions {
namespace {

constexpr int kPositionDegree = 9;     // minimum snap, C^4
constexpr int kPositionMinimised = 4;  // snap
constexpr int kPositionEnds = 5;       // derivatives 0..4 per vertex
constexpr int kYawDegree = 5;          // minimum jerk, C^2
constexpr int kYawMinimised = 3;       // jerk
constexpr int kYawEnds = 3;            // yaw, rate, acceleration per vertex
constexpr double kDuplicateDistance_m = 1e-6;
constexpr double kDuplicateYaw_rad = 1e-6;
constexpr double kChordMinDistance_m = 1e-3;
// Yaw acceleration assumed for the initial yaw-time guess: full yaw rate reached in 0.5 s.
constexpr double kYawRampTime_s = 0.5;
constexpr double kMaxPieceDuration_s = 1e5;  // stop stretching beyond this (limits unreachable)
constexpr double kRefineMinFraction = 0.1;   // refined segment times stay above this x initial

double wrap_pi(double angle_rad) {
  const double wrapped = std::remainder(angle_rad, 2.0 * std::numbers::pi);
  return wrapped >= std::numbers::pi ? wrapped - 2.0 * std::numbers::pi : wrapped;
}

struct PieceVertex {
  int waypoint = 0;
  Eigen::Vector3d p_w_m;
  std::optional<Eigen::Vector3d> v_w_mps;
  std::optional<Eigen::Vector3d> a_w_mps2;
  std::optional<double> given_yaw_rad;
};

struct Piece {
  std::vector<PieceVertex> vertices;  // >= 2 when there is motion
  std::vector<double> times_s;        // vertices.size() - 1
};

MinDerivativeProblem position_problem(const Piece& piece) {
  const int m = static_cast<int>(piece.times_s.size());
  MinDerivativeProblem p;
  p.degree = kPositionDegree;
  p.minimised_derivative = kPositionMinimised;
  p.segment_durations_s = piece.times_s;
  p.fixed.setConstant(m + 1, kPositionEnds, false);
  p.values.setZero((m + 1) * kPositionEnds, 3);
  for (int v = 0; v <= m; ++v) {
    const PieceVertex& pv = piece.vertices[v];
    p.fixed(v, 0) = true;
    p.values.row(v * kPositionEnds) = pv.p_w_m.transpose();
    if (v == 0 || v == m) {
      for (int j = 1; j < kPositionEnds; ++j) p.fixed(v, j) = true;  // at rest, values 0
      continue;
    }
    if (pv.v_w_mps) {
      p.fixed(v, 1) = true;
      p.values.row(v * kPositionEnds + 1) = pv.v_w_mps->transpose();
    }
    if (pv.a_w_mps2) {
      p.fixed(v, 2) = true;
      p.values.row(v * kPositionEnds + 2) = pv.a_w_mps2->transpose();
    }
  }
  return p;
}

MinDerivativeProblem yaw_problem(const Piece& piece, const std::vector<double>& yaws_rad) {
  const int m = static_cast<int>(piece.times_s.size());
  MinDerivativeProblem p;
  p.degree = kYawDegree;
  p.minimised_derivative = kYawMinimised;
  p.segment_durations_s = piece.times_s;
  p.fixed.setConstant(m + 1, kYawEnds, false);
  p.values.setZero((m + 1) * kYawEnds, 1);
  for (int v = 0; v <= m; ++v) {
    p.fixed(v, 0) = true;
    p.values(v * kYawEnds, 0) = yaws_rad[v];
    if (v == 0 || v == m) {
      for (int j = 1; j < kYawEnds; ++j) p.fixed(v, j) = true;
    }
  }
  return p;
}

// Heading of the horizontal chord from vertex a to vertex b, if it is long enough.
std::optional<double> chord_heading(const PieceVertex& a, const PieceVertex& b) {
  const Eigen::Vector2d d = (b.p_w_m - a.p_w_m).head<2>();
  if (d.norm() < kChordMinDistance_m) return std::nullopt;
  return std::atan2(d.y(), d.x());
}

// Yaw at every vertex of a piece, unwrapped; vertex 0 gets start_yaw_rad. `position_derivatives`
// (the solved vertex derivatives) gives the velocity for kFaceTravel; without it the chords are used.
std::vector<double> vertex_yaws(const Piece& piece, double start_yaw_rad, YawMode mode,
                                const Eigen::MatrixXd* position_derivatives,
                                double min_speed_mps) {
  const int n = static_cast<int>(piece.vertices.size());
  std::vector<double> yaws(n, start_yaw_rad);
  for (int v = 1; v < n; ++v) {
    const PieceVertex& pv = piece.vertices[v];
    double raw = yaws[v - 1];
    if (pv.given_yaw_rad) {
      raw = *pv.given_yaw_rad;
    } else if (mode == YawMode::kFaceTravel) {
      std::optional<double> heading;
      if (v < n - 1 && position_derivatives != nullptr) {
        const Eigen::Vector2d vel(
            (*position_derivatives)(v * kPositionEnds + 1, 0),
            (*position_derivatives)(v * kPositionEnds + 1, 1));
        if (vel.norm() > min_speed_mps) heading = std::atan2(vel.y(), vel.x());
      }
      for (int w = v + 1; !heading && v < n - 1 && w < n; ++w) {
        heading = chord_heading(pv, piece.vertices[w]);
      }
      for (int w = v - 1; !heading && w >= 0; --w) heading = chord_heading(piece.vertices[w], pv);
      if (heading) raw = *heading;
    }
    yaws[v] = yaws[v - 1] + wrap_pi(raw - yaws[v - 1]);
  }
  return yaws;
}

struct Peaks {
  double speed_mps = 0.0;
  double accel_mps2 = 0.0;
  double yaw_rate_radps = 0.0;
};

Peaks sample_peaks(const MinDerivativeSolution& position, const MinDerivativeSolution& yaw,
                   const std::vector<double>& times_s, int samples_per_segment) {
  Peaks peaks;
  for (size_t i = 0; i < times_s.size(); ++i) {
    for (int k = 0; k <= samples_per_segment; ++k) {
      const double t = times_s[i] * static_cast<double>(k) / samples_per_segment;
      Eigen::Vector3d v, a;
      for (int axis = 0; axis < 3; ++axis) {
        v(axis) = position.segments[axis][i].evaluate(t, 1);
        a(axis) = position.segments[axis][i].evaluate(t, 2);
      }
      peaks.speed_mps = std::max(peaks.speed_mps, v.norm());
      peaks.accel_mps2 = std::max(peaks.accel_mps2, a.norm());
      peaks.yaw_rate_radps =
          std::max(peaks.yaw_rate_radps, std::abs(yaw.segments[0][i].evaluate(t, 1)));
    }
  }
  return peaks;
}

void refine_times(Piece& piece, int iterations) {
  const int m = static_cast<int>(piece.times_s.size());
  if (m < 2) return;
  const std::vector<double> initial = piece.times_s;
  auto cost = [&](const std::vector<double>& t, std::vector<double>* gradient) {
    Piece trial = piece;
    trial.times_s = t;
    return min_derivative_cost(position_problem(trial), gradient);
  };
  std::vector<double> t = piece.times_s;
  std::vector<double> gradient;
  double j = cost(t, &gradient);
  for (int it = 0; it < iterations; ++it) {
    Eigen::VectorXd g = Eigen::Map<const Eigen::VectorXd>(gradient.data(), m);
    g.array() -= g.mean();  // keep the total time: project onto sum(dT) = 0
    const double g_max = g.cwiseAbs().maxCoeff();
    if (!(g_max > 0.0) || !std::isfinite(g_max)) break;
    const double t_min = *std::min_element(t.begin(), t.end());
    double alpha = 0.2 * t_min / g_max;
    bool accepted = false;
    bool converged = false;
    for (int back = 0; back < 12 && !accepted; ++back, alpha *= 0.5) {
      std::vector<double> trial = t;
      bool in_bounds = true;
      for (int i = 0; i < m; ++i) {
        trial[i] -= alpha * g(i);
        if (trial[i] < kRefineMinFraction * initial[i]) in_bounds = false;
      }
      if (!in_bounds) continue;
      std::vector<double> trial_gradient;
      const double jt = cost(trial, &trial_gradient);
      if (jt < j) {
        converged = (j - jt) / j < 1e-6;
        t = trial;
        j = jt;
        gradient = trial_gradient;
        accepted = true;
      }
    }
    if (!accepted || converged) break;
  }
  piece.times_s = t;
}

void check_waypoints(const std::vector<Waypoint>& waypoints) {
  if (waypoints.empty()) throw std::invalid_argument("plan_trajectory: no waypoints");
  const int n = static_cast<int>(waypoints.size());
  for (int i = 0; i < n; ++i) {
    const Waypoint& w = waypoints[i];
    const std::string where = "plan_trajectory: waypoint " + std::to_string(i) + ": ";
    if (!w.p_w_m.allFinite()) throw std::invalid_argument(where + "position is not finite");
    if (w.v_w_mps && !w.v_w_mps->allFinite()) {
      throw std::invalid_argument(where + "velocity is not finite");
    }
    if (w.a_w_mps2 && !w.a_w_mps2->allFinite()) {
      throw std::invalid_argument(where + "acceleration is not finite");
    }
    if (w.yaw_rad && !std::isfinite(*w.yaw_rad)) {
      throw std::invalid_argument(where + "yaw is not finite");
    }
    if (!std::isfinite(w.hold_s) || w.hold_s < 0.0) {
      throw std::invalid_argument(where + "hold_s must be finite and >= 0");
    }
    const bool fixed_derivative = w.v_w_mps.has_value() || w.a_w_mps2.has_value();
    if (fixed_derivative && (i == 0 || i == n - 1)) {
      throw std::invalid_argument(where +
                                  "velocity/acceleration cannot be fixed at the first or last "
                                  "waypoint (the trajectory starts and ends at rest)");
    }
    if (fixed_derivative && w.hold_s > 0.0) {
      throw std::invalid_argument(where +
                                  "velocity/acceleration cannot be fixed at a hold waypoint "
                                  "(holds are reached at rest)");
    }
  }
}

}  // namespace

double trapezoid_duration_s(double distance, double max_rate, double max_rate_derivative) {
  distance = std::abs(distance);
  if (distance <= 0.0) return 0.0;
  if (distance >= max_rate * max_rate / max_rate_derivative) {
    return distance / max_rate + max_rate / max_rate_derivative;
  }
  return 2.0 * std::sqrt(distance / max_rate_derivative);
}

std::vector<std::string> PlannerOptions::problems() const {
  std::vector<std::string> out;
  auto positive = [&](double value, const char* name) {
    if (!std::isfinite(value) || value <= 0.0) {
      out.push_back(std::string(name) + " must be finite and > 0, got " + std::to_string(value));
    }
  };
  positive(limits.max_speed_mps, "limits.max_speed_mps");
  positive(limits.max_accel_mps2, "limits.max_accel_mps2");
  positive(limits.max_yaw_rate_radps, "limits.max_yaw_rate_radps");
  positive(scaling_tolerance, "scaling_tolerance");
  positive(min_segment_s, "min_segment_s");
  positive(face_travel_min_speed_mps, "face_travel_min_speed_mps");
  if (refine_iterations < 0) out.push_back("refine_iterations must be >= 0");
  if (max_scaling_iterations < 1) out.push_back("max_scaling_iterations must be >= 1");
  if (samples_per_segment < 2) out.push_back("samples_per_segment must be >= 2");
  return out;
}

PlanResult plan_trajectory(const std::vector<Waypoint>& waypoints, const PlannerOptions& options) {
  if (const auto problems = options.problems(); !problems.empty()) {
    std::string message = "plan_trajectory: invalid options:";
    for (const auto& p : problems) message += " " + p + ";";
    throw std::invalid_argument(message);
  }
  check_waypoints(waypoints);
  const int n = static_cast<int>(waypoints.size());
  const TrajectoryLimits& lim = options.limits;

  // Approximate yaws along the whole list (chords for kFaceTravel), used for de-duplication and
  // the initial yaw times.
  Piece all;
  for (int i = 0; i < n; ++i) {
    all.vertices.push_back({i, waypoints[i].p_w_m, waypoints[i].v_w_mps, waypoints[i].a_w_mps2,
                            waypoints[i].yaw_rad});
  }
  double start_yaw_rad = 0.0;
  if (waypoints[0].yaw_rad) {
    start_yaw_rad = *waypoints[0].yaw_rad;
  } else if (options.yaw_mode == YawMode::kFaceTravel) {
    for (int w = 1; w < n; ++w) {
      if (auto h = chord_heading(all.vertices[0], all.vertices[w])) {
        start_yaw_rad = *h;
        break;
      }
    }
  }
  const std::vector<double> approx_yaws =
      vertex_yaws(all, start_yaw_rad, options.yaw_mode, nullptr, options.face_travel_min_speed_mps);

  PlanResult result;
  result.within_limits = true;
  std::vector<TrajectorySegment> segments;
  double current_yaw_rad = start_yaw_rad;

  auto add_hold = [&](int w) {
    if (waypoints[w].hold_s <= 0.0) return;
    TrajectorySegment hold;
    hold.duration_s = waypoints[w].hold_s;
    for (int axis = 0; axis < 3; ++axis) {
      hold.position[axis] = Polynomial::constant(waypoints[w].p_w_m(axis), kPositionDegree);
    }
    hold.yaw = Polynomial::constant(current_yaw_rad, kYawDegree);
    hold.is_hold = true;
    hold.end_waypoint = w;
    segments.push_back(std::move(hold));
  };

  add_hold(0);
  int piece_start = 0;
  while (piece_start < n - 1) {
    int piece_end = piece_start + 1;
    while (piece_end < n - 1 && waypoints[piece_end].hold_s <= 0.0) ++piece_end;

    // De-duplicate: drop a vertex that repeats the previous one in position and yaw.
    Piece piece;
    piece.vertices.push_back(all.vertices[piece_start]);
    std::vector<double> kept_yaws{approx_yaws[piece_start]};
    for (int v = piece_start + 1; v <= piece_end; ++v) {
      const bool duplicate =
          (all.vertices[v].p_w_m - piece.vertices.back().p_w_m).norm() < kDuplicateDistance_m &&
          std::abs(approx_yaws[v] - kept_yaws.back()) < kDuplicateYaw_rad;
      if (!duplicate) {
        piece.vertices.push_back(all.vertices[v]);
        kept_yaws.push_back(approx_yaws[v]);
      } else if (v == piece_end && piece.vertices.size() > 1) {
        piece.vertices.back() = all.vertices[v];  // the hold/end vertex replaces its duplicate
        piece.vertices.back().v_w_mps.reset();
        piece.vertices.back().a_w_mps2.reset();
        kept_yaws.back() = approx_yaws[v];
      }
    }

    if (piece.vertices.size() >= 2) {
      const int m = static_cast<int>(piece.vertices.size()) - 1;
      for (int i = 0; i < m; ++i) {
        const double d = (piece.vertices[i + 1].p_w_m - piece.vertices[i].p_w_m).norm();
        const double dyaw = kept_yaws[i + 1] - kept_yaws[i];
        const double t_pos = trapezoid_duration_s(d, lim.max_speed_mps, lim.max_accel_mps2);
        const double t_yaw = trapezoid_duration_s(dyaw, lim.max_yaw_rate_radps,
                                                  lim.max_yaw_rate_radps / kYawRampTime_s);
        piece.times_s.push_back(std::max({t_pos, t_yaw, options.min_segment_s}));
      }
      const double initial_cost = min_derivative_cost(position_problem(piece));
      result.initial_snap_cost += initial_cost;
      if (options.refine_times) refine_times(piece, options.refine_iterations);
      result.refined_snap_cost +=
          options.refine_times ? min_derivative_cost(position_problem(piece)) : initial_cost;

      MinDerivativeSolution position;
      MinDerivativeSolution yaw;
      Peaks peaks;
      bool within = false;
      for (int it = 0; it < options.max_scaling_iterations; ++it) {
        ++result.scaling_iterations;
        position = solve_min_derivative(position_problem(piece));
        const std::vector<double> yaws =
            vertex_yaws(piece, current_yaw_rad, options.yaw_mode, &position.vertex_derivatives,
                        options.face_travel_min_speed_mps);
        yaw = solve_min_derivative(yaw_problem(piece, yaws));
        peaks = sample_peaks(position, yaw, piece.times_s, options.samples_per_segment);
        const double s = std::max({peaks.speed_mps / lim.max_speed_mps,
                                   std::sqrt(peaks.accel_mps2 / lim.max_accel_mps2),
                                   peaks.yaw_rate_radps / lim.max_yaw_rate_radps});
        const double tol = options.scaling_tolerance;
        if (s <= 1.0 + tol && (!options.tighten || s >= 1.0 - tol)) {
          within = true;
          break;
        }
        if (!(s > 0.0) || !std::isfinite(s)) break;
        double total_s = 0.0;
        for (double& t : piece.times_s) {
          t *= s;
          total_s += t;
        }
        if (total_s > kMaxPieceDuration_s) break;
      }
      // The last solve may have been followed by a scaling without a re-solve: re-solve so the
      // trajectory matches piece.times_s whenever the loop ended without convergence.
      if (!within) {
        position = solve_min_derivative(position_problem(piece));
        const std::vector<double> yaws =
            vertex_yaws(piece, current_yaw_rad, options.yaw_mode, &position.vertex_derivatives,
                        options.face_travel_min_speed_mps);
        yaw = solve_min_derivative(yaw_problem(piece, yaws));
        peaks = sample_peaks(position, yaw, piece.times_s, options.samples_per_segment);
        const double tol = options.scaling_tolerance;
        within = peaks.speed_mps <= lim.max_speed_mps * (1.0 + tol) &&
                 peaks.accel_mps2 <= lim.max_accel_mps2 * (1.0 + tol) &&
                 peaks.yaw_rate_radps <= lim.max_yaw_rate_radps * (1.0 + tol);
      }
      result.within_limits = result.within_limits && within;
      result.peak_speed_mps = std::max(result.peak_speed_mps, peaks.speed_mps);
      result.peak_accel_mps2 = std::max(result.peak_accel_mps2, peaks.accel_mps2);
      result.peak_yaw_rate_radps = std::max(result.peak_yaw_rate_radps, peaks.yaw_rate_radps);

      for (int i = 0; i < m; ++i) {
        TrajectorySegment seg;
        seg.duration_s = piece.times_s[i];
        for (int axis = 0; axis < 3; ++axis) seg.position[axis] = position.segments[axis][i];
        seg.yaw = yaw.segments[0][i];
        seg.end_waypoint = piece.vertices[i + 1].waypoint;
        segments.push_back(std::move(seg));
      }
      current_yaw_rad = yaw.segments[0][m - 1].evaluate(piece.times_s[m - 1], 0);
    }
    add_hold(piece_end);
    piece_start = piece_end;
  }
  result.trajectory = Trajectory(std::move(segments));
  return result;
}

}  // namespace kestrel::missions
