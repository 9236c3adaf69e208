#include "daemon/fusion/fusion.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

namespace kestrel::fusion {
namespace {

constexpr double kSecondsPerNs = 1e-9;
constexpr double kQuaternionNormTolerance = 1e-3;  // |q| of a measurement must be 1 within this

double seconds(int64_t ns) { return kSecondsPerNs * static_cast<double>(ns); }

// Variance at the error-state block of a 3-vector (or only its z component).
void set_block_variance(Covariance& P, const Block& b, double sigma, bool z_only = false) {
  for (int i = 0; i < b.size; ++i) {
    P(b.offset + i, b.offset + i) = (!z_only || i == 2) ? sigma * sigma : 0.0;
  }
}

}  // namespace

const char* to_string(ImuStatus s) {
  switch (s) {
    case ImuStatus::kPropagated: return "propagated";
    case ImuStatus::kStored: return "stored (not initialised)";
    case ImuStatus::kRejectedInvalid: return "rejected: invalid sample";
    case ImuStatus::kRejectedOutOfOrder: return "rejected: out of order";
    case ImuStatus::kGapReset: return "gap: filter reset";
  }
  return "?";
}

const char* to_string(PoseStatus s) {
  switch (s) {
    case PoseStatus::kApplied: return "applied";
    case PoseStatus::kInitialised: return "initialised";
    case PoseStatus::kPending: return "pending (ahead of the IMU)";
    case PoseStatus::kRejectedNoImu: return "rejected: no IMU yet";
    case PoseStatus::kRejectedInvalid: return "rejected: invalid measurement";
    case PoseStatus::kRejectedOutOfOrder: return "rejected: out of order";
    case PoseStatus::kRejectedTooOld: return "rejected: too old";
    case PoseStatus::kRejectedAhead: return "rejected: too far ahead of the IMU";
    case PoseStatus::kRejectedGate: return "rejected: Mahalanobis gate";
  }
  return "?";
}

Fusion::Fusion(const FusionOptions& options)
    : options_(options),
      buffer_(static_cast<std::size_t>(options.state_buffer_entries)),
      pre_init_imu_(static_cast<std::size_t>(options.state_buffer_entries)) {
  options_.validate();
  fixed_measurement_covariance_.setZero();
  fixed_measurement_covariance_.diagonal().head<3>().setConstant(options_.position_noise_m *
                                                                 options_.position_noise_m);
  fixed_measurement_covariance_.diagonal().tail<3>().setConstant(options_.attitude_noise_rad *
                                                                 options_.attitude_noise_rad);
  // Random walk of the extrinsics (variance per second), in the layout of the error state's
  // auxiliary part (offset kCoreDim): p_w_o, theta_w_o, p_b_v, theta_b_v.
  const auto walk = [&](const ExtrinsicOptions& e, int at) {
    if (e.mode == EstimateMode::kFixed) return;
    const double qp = e.position_random_walk_m_sqrts * e.position_random_walk_m_sqrts;
    const double qa = e.attitude_random_walk_rad_sqrts * e.attitude_random_walk_rad_sqrts;
    aux_random_walk_.segment<3>(at).setConstant(qp);
    if (e.mode == EstimateMode::kPositionYaw) {
      aux_random_walk_(at + 5) = qa;
    } else {
      aux_random_walk_.segment<3>(at + 3).setConstant(qa);
    }
  };
  walk(options_.T_w_o, err::kPwo.offset - err::kCoreDim);
  walk(options_.T_b_v, err::kPbv.offset - err::kCoreDim);
  pending_.reserve(static_cast<std::size_t>(options_.max_pending_measurements));
}

void Fusion::reset() {
  initialised_ = false;
  buffer_.clear();
  pre_init_imu_.clear();
  pending_.clear();
  have_measurement_ = false;
  health_.initialised = false;
  health_.consecutive_rejections = 0;
}

// ---------------------------------------------------------------------------------------------
// IMU

ImuStatus Fusion::add_imu(const ImuSample& imu) {
  if (!imu.accel_b_mps2.allFinite() || !imu.gyro_b_radps.allFinite() ||
      imu.accel_b_mps2.norm() > options_.max_accel_mps2 ||
      imu.gyro_b_radps.norm() > options_.max_gyro_radps) {
    ++health_.imu_rejected_invalid;
    return ImuStatus::kRejectedInvalid;
  }
  if (have_imu_ && imu.t_ns <= last_imu_.t_ns) {
    ++health_.imu_rejected_out_of_order;
    return ImuStatus::kRejectedOutOfOrder;
  }
  ++health_.imu_samples;
  const bool gap = have_imu_ && seconds(imu.t_ns - last_imu_.t_ns) > options_.max_imu_gap_s;
  have_imu_ = true;
  last_imu_ = imu;
  if (gap) {
    ++health_.imu_gap_resets;
    reset();
    pre_init_imu_.clear();
    pre_init_imu_.push_back(imu);
    return ImuStatus::kGapReset;
  }
  if (!initialised_) {
    pre_init_imu_.push_back(imu);
    return ImuStatus::kStored;
  }
  // Propagate straight into the new slot (capacity >= 4, so it is never the newest entry's).
  const Entry& newest = buffer_.back();
  Entry& next = buffer_.append();
  propagate_entry(newest, imu, &next);
  if (!next.x.all_finite() || !next.P.allFinite()) {
    // Cannot happen with finite, bounded inputs; never hand out a NaN state.
    ++health_.imu_gap_resets;
    reset();
    return ImuStatus::kGapReset;
  }
  apply_pending();
  if (!initialised_) {
    // A waiting pose made the filter reset: keep the sample for the re-initialisation.
    pre_init_imu_.push_back(imu);
    return ImuStatus::kStored;
  }
  return ImuStatus::kPropagated;
}

void Fusion::propagate_entry(const Entry& from, const ImuSample& u1, Entry* to) const {
  constexpr int C = err::kCoreDim;
  constexpr int A = err::kDim - err::kCoreDim;
  CoreMatrix F;
  NoiseJacobian G;
  to->x = propagate(from.x, from.u, u1, options_.gravity_mps2, &F, &G);
  to->u = u1;
  const double dt = seconds(u1.t_ns - from.u.t_ns);
  const NoiseVec q = discrete_noise_variances(options_.imu_noise, dt);
  const Covariance& P = from.P;
  Covariance& Pn = to->P;
  // P' = Phi P Phi^T + Q with Phi = diag(F, I): only the core rows change.
  Pn.topLeftCorner<C, C>().noalias() = F * P.topLeftCorner<C, C>() * F.transpose();
  Pn.topLeftCorner<C, C>().noalias() += G * q.asDiagonal() * G.transpose();
  Pn.topRightCorner<C, A>().noalias() = F * P.topRightCorner<C, A>();
  Pn.bottomLeftCorner<A, C>() = Pn.topRightCorner<C, A>().transpose();
  Pn.bottomRightCorner<A, A>() = P.bottomRightCorner<A, A>();
  Pn.bottomRightCorner<A, A>().diagonal() += dt * aux_random_walk_;
}

// ---------------------------------------------------------------------------------------------
// Pose

bool Fusion::pose_valid(const PoseMeasurement& pose) const {
  const Quat& q = pose.T_o_v.rotation();
  // Transform normalises its quaternion; a NaN quaternion stays NaN.
  if (!q.coeffs().allFinite() || !pose.T_o_v.translation().allFinite()) return false;
  if (std::abs(q.norm() - 1.0) > kQuaternionNormTolerance) return false;
  if (options_.use_measurement_covariance) {
    const Mat6& R = pose.covariance;
    if (!R.allFinite()) return false;
    if ((R - R.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + R.cwiseAbs().maxCoeff())) {
      return false;
    }
    const Eigen::LLT<Mat6> llt(R);
    if (llt.info() != Eigen::Success) return false;  // not positive definite
  }
  return true;
}

void Fusion::note_rejection(PoseStatus s) {
  switch (s) {
    case PoseStatus::kRejectedNoImu: ++health_.poses_rejected_no_imu; break;
    case PoseStatus::kRejectedInvalid: ++health_.poses_rejected_invalid; break;
    case PoseStatus::kRejectedOutOfOrder: ++health_.poses_rejected_out_of_order; break;
    case PoseStatus::kRejectedTooOld: ++health_.poses_rejected_too_old; break;
    case PoseStatus::kRejectedAhead: ++health_.poses_rejected_ahead; break;
    case PoseStatus::kRejectedGate: ++health_.poses_rejected_gate; break;
    default: break;
  }
}

PoseStatus Fusion::add_pose(const PoseMeasurement& pose) {
  ++health_.poses_received;
  PoseStatus status = PoseStatus::kApplied;
  const int64_t t_meas_ns = pose.t_ns - options_.pose_delay_ns();
  if (!pose_valid(pose)) {
    status = PoseStatus::kRejectedInvalid;
  } else if (!have_imu_ || (!initialised_ && pre_init_imu_.empty())) {
    status = PoseStatus::kRejectedNoImu;
  } else if (!initialised_) {
    initialise(pose, t_meas_ns);
    return PoseStatus::kInitialised;
  } else {
    const int64_t newest_ns = buffer_.back().u.t_ns;
    const int64_t previous_ns = !pending_.empty() ? pending_.back().t_meas_ns
                                                  : (have_measurement_ ? last_measurement_t_ns_
                                                                       : INT64_MIN);
    if (t_meas_ns <= previous_ns) {
      status = PoseStatus::kRejectedOutOfOrder;
    } else if (seconds(newest_ns - t_meas_ns) > options_.max_measurement_age_s ||
               t_meas_ns < buffer_.front().u.t_ns) {
      status = PoseStatus::kRejectedTooOld;
    } else if (t_meas_ns > newest_ns) {
      if (seconds(t_meas_ns - newest_ns) > options_.max_measurement_ahead_s ||
          pending_.size() >= static_cast<std::size_t>(options_.max_pending_measurements)) {
        status = PoseStatus::kRejectedAhead;
      } else {
        pending_.push_back({t_meas_ns, pose});
        return PoseStatus::kPending;
      }
    } else {
      return apply(pose, t_meas_ns);
    }
  }
  note_rejection(status);
  return status;
}

void Fusion::apply_pending() {
  // One at a time and copied out first: apply() may reset the filter (clearing the queue).
  while (!pending_.empty() && initialised_ &&
         pending_.front().t_meas_ns <= buffer_.back().u.t_ns) {
    const Pending next = pending_.front();
    pending_.erase(pending_.begin());
    apply(next.pose, next.t_meas_ns);
  }
}

PoseStatus Fusion::apply(const PoseMeasurement& pose, int64_t t_meas_ns) {
  last_measurement_t_ns_ = t_meas_ns;
  have_measurement_ = true;
  health_.last_delay_s = seconds(buffer_.back().u.t_ns - t_meas_ns);
  health_.max_delay_s = std::max(health_.max_delay_s, health_.last_delay_s);
  const auto key = [](const Entry& e) { return e.u.t_ns; };
  long i = buffer_.last_at_or_before(t_meas_ns, key);
  if (i < 0) {
    note_rejection(PoseStatus::kRejectedTooOld);
    return PoseStatus::kRejectedTooOld;
  }
  std::size_t k = static_cast<std::size_t>(i);
  if (buffer_[k].u.t_ns != t_meas_ns) {
    // Between entries k and k + 1 (t_meas <= newest): a state at the measurement's own time.
    Entry at;
    propagate_entry(buffer_[k], interpolate(buffer_[k].u, buffer_[k + 1].u, t_meas_ns), &at);
    const long inserted = buffer_.insert(k + 1, at);
    if (inserted < 0) {
      note_rejection(PoseStatus::kRejectedTooOld);
      return PoseStatus::kRejectedTooOld;
    }
    k = static_cast<std::size_t>(inserted);
  }
  const PoseStatus status = update(buffer_[k], pose);
  health_.repropagated_steps = 0;
  if (status == PoseStatus::kApplied) {
    for (std::size_t j = k + 1; j < buffer_.size(); ++j) {
      const ImuSample u = buffer_[j].u;
      propagate_entry(buffer_[j - 1], u, &buffer_[j]);
      ++health_.repropagated_steps;
    }
    if (!buffer_.back().x.all_finite() || !buffer_.back().P.allFinite()) {
      reset();  // never hand out a NaN state
      note_rejection(PoseStatus::kRejectedInvalid);
      return PoseStatus::kRejectedInvalid;
    }
    ++health_.poses_applied;
    health_.last_applied_pose_t_ns = pose.t_ns;
    health_.consecutive_rejections = 0;
  } else {
    note_rejection(status);
    if (status == PoseStatus::kRejectedGate) {
      ++health_.consecutive_rejections;
      if (options_.max_consecutive_rejections > 0 &&
          health_.consecutive_rejections >= options_.max_consecutive_rejections) {
        ++health_.rejection_resets;
        reset();
      }
    }
  }
  return status;
}

PoseStatus Fusion::update(Entry& e, const PoseMeasurement& pose) {
  double nis = 0.0;
  Vec6 r = Vec6::Zero();
  const PoseStatus status = update_entry(e, pose, &nis, &r);
  if (status == PoseStatus::kRejectedInvalid) return status;
  health_.last_innovation = r;
  health_.last_nis = nis;
  if (status != PoseStatus::kApplied) return status;
  ++nis_count_;
  health_.mean_nis += (nis - health_.mean_nis) / static_cast<double>(nis_count_);
  const double w =
      1.0 / static_cast<double>(std::min<uint64_t>(nis_count_, FusionHealth::kRecentNisPoses));
  health_.recent_nis += w * (nis - health_.recent_nis);
  return PoseStatus::kApplied;
}

PoseStatus Fusion::update_entry(Entry& e, const PoseMeasurement& pose, double* nis_out,
                                Vec6* r_out) const {
  PoseJacobian H;
  const Transform h = predict_pose(e.x, &H);
  const Vec6 r = pose_minus(pose.T_o_v, h);
  const Mat6& R =
      options_.use_measurement_covariance ? pose.covariance : fixed_measurement_covariance_;
  const Eigen::Matrix<double, err::kDim, 6> PHt = e.P * H.transpose();
  const Mat6 S = H * PHt + R;
  const Eigen::LDLT<Mat6> ldlt(S);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return PoseStatus::kRejectedInvalid;
  const double nis = r.dot(ldlt.solve(r));
  if (!std::isfinite(nis)) return PoseStatus::kRejectedInvalid;
  *nis_out = nis;
  *r_out = r;
  if (options_.gating_enabled && nis > options_.gate_nis) return PoseStatus::kRejectedGate;
  // K = P H^T S^-1;  x <- x (+) K r;  P <- P - K H P (symmetrised).
  const Eigen::Matrix<double, err::kDim, 6> K = ldlt.solve(PHt.transpose()).transpose();
  e.x = boxplus(e.x, K * r);
  e.P.noalias() -= K * PHt.transpose();
  e.P = 0.5 * (e.P + e.P.transpose()).eval();
  return PoseStatus::kApplied;
}

// ---------------------------------------------------------------------------------------------
// Initialisation

void Fusion::initialise(const PoseMeasurement& pose, int64_t t_meas_ns) {
  const FusionOptions& o = options_;
  State x;
  x.q_w_o = o.T_w_o.value.rotation();
  x.p_w_o_m = o.T_w_o.value.translation();
  x.q_b_v = o.T_b_v.value.rotation();
  x.p_b_v_m = o.T_b_v.value.translation();
  x.b_g_radps = o.init_gyro_bias_radps;
  x.b_a_mps2 = o.init_accel_bias_mps2;
  // q_w_b = q_w_o q_o_v q_v_b.
  const Transform T_w_v = o.T_w_o.value * pose.T_o_v;
  Quat q_w_b = (T_w_v.rotation() * x.q_b_v.conjugate()).normalized();
  // The state starts at the newest stored IMU sample at or before the measurement (the first
  // one when the measurement is older than all) and is propagated through the later ones.
  const auto key = [](const ImuSample& u) { return u.t_ns; };
  const long start = std::max(0L, pre_init_imu_.last_at_or_before(t_meas_ns, key));
  if (o.init_attitude == InitAttitude::kGravity) {
    Vec3 f_b = Vec3::Zero();
    const long first = std::max(0L, start + 1 - o.gravity_init_samples);
    for (long i = first; i <= start; ++i) {
      f_b += pre_init_imu_[static_cast<std::size_t>(i)].accel_b_mps2;
    }
    f_b = f_b / static_cast<double>(start + 1 - first) - x.b_a_mps2;
    // At rest f_b = R_w_b^T (0, 0, g): roll and pitch of R_w_b (ZYX), yaw from the pose.
    math::EulerZyx e = math::euler_from_quat(q_w_b);
    e.roll_rad = std::atan2(f_b.y(), f_b.z());
    e.pitch_rad = std::atan2(-f_b.x(), std::hypot(f_b.y(), f_b.z()));
    q_w_b = math::quat_from_euler(e);
    if (o.T_w_o.mode == EstimateMode::kFull) {
      // Let the odometry frame absorb the difference: q_w_o = q_w_b q_b_v q_o_v^-1.
      x.q_w_o = (q_w_b * x.q_b_v * pose.T_o_v.rotation().conjugate()).normalized();
    }
  }
  x.q_w_b = q_w_b;
  // p_w_b = p_w_v - R_w_b p_b_v, with p_w_v from the (possibly re-oriented) T_w_o.
  x.p_w_b_m = x.q_w_o * pose.T_o_v.translation() + x.p_w_o_m - q_w_b * x.p_b_v_m;
  x.v_w_b_mps.setZero();

  Entry e;
  e.u = pre_init_imu_[static_cast<std::size_t>(start)];
  e.x = x;
  e.P.setZero();
  set_block_variance(e.P, err::kP, o.position_noise_m);
  set_block_variance(e.P, err::kV, o.init_velocity_sigma_mps);
  set_block_variance(e.P, err::kTheta, o.init_attitude_sigma_rad);
  set_block_variance(e.P, err::kBg, o.init_gyro_bias_sigma_radps);
  set_block_variance(e.P, err::kBa, o.init_accel_bias_sigma_mps2);
  if (o.T_w_o.mode != EstimateMode::kFixed) {
    set_block_variance(e.P, err::kPwo, o.T_w_o.position_sigma_m);
    set_block_variance(e.P, err::kThetaWo, o.T_w_o.attitude_sigma_rad,
                       o.T_w_o.mode == EstimateMode::kPositionYaw);
  }
  if (o.T_b_v.mode != EstimateMode::kFixed) {
    set_block_variance(e.P, err::kPbv, o.T_b_v.position_sigma_m);
    set_block_variance(e.P, err::kThetaBv, o.T_b_v.attitude_sigma_rad);
  }
  buffer_.clear();
  buffer_.push_back(e);
  for (std::size_t i = static_cast<std::size_t>(start) + 1; i < pre_init_imu_.size(); ++i) {
    const Entry& newest = buffer_.back();
    propagate_entry(newest, pre_init_imu_[i], &buffer_.append());
  }
  pre_init_imu_.clear();
  pending_.clear();
  initialised_ = true;
  health_.initialised = true;
  health_.consecutive_rejections = 0;
  ++health_.initialisations;
  last_measurement_t_ns_ = t_meas_ns;
  have_measurement_ = true;
}

// ---------------------------------------------------------------------------------------------
// Output

FusionOutput Fusion::output() const {
  if (!initialised_ || buffer_.empty()) return FusionOutput{};
  return output_of(buffer_.back(), newest_step_s());
}

double Fusion::newest_step_s() const {
  if (buffer_.size() < 2) return 0.0;
  return seconds(buffer_.back().u.t_ns - buffer_[buffer_.size() - 2].u.t_ns);
}

FusionOutput Fusion::output_with_pending(int64_t* last_pose_t_ns) const {
  if (last_pose_t_ns != nullptr) *last_pose_t_ns = health_.last_applied_pose_t_ns;
  if (!initialised_ || buffer_.empty()) return FusionOutput{};
  if (pending_.empty()) return output();
  Entry e = buffer_.back();
  for (const Pending& p : pending_) {
    ImuSample held = e.u;  // the newest IMU sample, held to the pose's time
    held.t_ns = p.t_meas_ns;
    Entry at;
    propagate_entry(e, held, &at);
    double nis = 0.0;
    Vec6 r = Vec6::Zero();
    if (update_entry(at, p.pose, &nis, &r) != PoseStatus::kApplied) continue;
    if (!at.x.all_finite() || !at.P.allFinite()) break;
    e = at;
    if (last_pose_t_ns != nullptr) *last_pose_t_ns = p.pose.t_ns;
  }
  return output_of(e, newest_step_s());
}

FusionOutput Fusion::output_of(const Entry& e, double step_s) const {
  FusionOutput out;
  out.valid = true;
  out.t_ns = e.u.t_ns;
  out.state = e.x;
  out.covariance = e.P;
  const Mat3 R = e.x.q_w_b.toRotationMatrix();
  out.omega_b_radps = e.u.gyro_b_radps - e.x.b_g_radps;
  out.v_b_mps = R.transpose() * e.x.v_w_b_mps;
  out.a_w_mps2 = R * (e.u.accel_b_mps2 - e.x.b_a_mps2) + Vec3(0.0, 0.0, -options_.gravity_mps2);
  // Pose: (p, theta) blocks.
  out.pose_covariance.topLeftCorner<3, 3>() = e.P.block<3, 3>(err::kP.offset, err::kP.offset);
  out.pose_covariance.topRightCorner<3, 3>() =
      e.P.block<3, 3>(err::kP.offset, err::kTheta.offset);
  out.pose_covariance.bottomLeftCorner<3, 3>() =
      e.P.block<3, 3>(err::kTheta.offset, err::kP.offset);
  out.pose_covariance.bottomRightCorner<3, 3>() =
      e.P.block<3, 3>(err::kTheta.offset, err::kTheta.offset);
  // Twist: v_b = R^T v (d v_b = R^T dv + [v_b]x dtheta), omega = gyro - b_g (d omega = -d b_g)
  // plus the gyro's white noise over one step.
  Eigen::Matrix<double, 6, err::kDim> J = Eigen::Matrix<double, 6, err::kDim>::Zero();
  J.block<3, 3>(0, err::kV.offset) = R.transpose();
  J.block<3, 3>(0, err::kTheta.offset) = math::hat(out.v_b_mps);
  J.block<3, 3>(3, err::kBg.offset) = -Mat3::Identity();
  out.twist_covariance = J * e.P * J.transpose();
  if (step_s > 0.0) {
    const double sg = options_.imu_noise.gyro_radps_sqrthz;
    out.twist_covariance.bottomRightCorner<3, 3>().diagonal().array() += sg * sg / step_s;
  }
  return out;
}

}  // namespace kestrel::fusion
