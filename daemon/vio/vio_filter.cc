#include "daemon/vio/vio_filter.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

#include "common/camera/camera_model.h"
#include "common/math/so3.h"
#include "daemon/vio/photometric.h"

namespace kestrel::vio {
namespace {

using I = StateIndex;
constexpr double kNsPerS = 1e9;
// Alignment iterations per level (gating only).
constexpr int kAlignIterations = 10;
// Features younger than this many frames are judged against tracking_upper_bound only after
// they have had this many chances.
constexpr int kMinFramesForQuality = 3;
// Features tracked this many frames count as established for the scene-depth initialisation.
constexpr int kMinFramesForDepth = 10;
// The smallest optical-axis component of a bearing used for it [-].
constexpr double kMinBearingZ = 0.1;
// options.rest_zero_rotation: an interval is a rest when its mean gyro reading is the bias within
// this chi^2 (3 dof, 99.9 %).
constexpr double kRestGateChi2 = 16.27;

}  // namespace

VioFilter::VioFilter(const VioOptions& options, const camera::CameraIntrinsics& camera)
    : options_(options), camera_(camera) {
  options_.validate();
  x_.landmarks.resize(options_.max_features);
  x_.q_v_c = options_.q_v_c;
  x_.p_v_c_m = options_.p_v_c_m;
  tracks_.resize(options_.max_features);
  P_ = Eigen::MatrixXd::Identity(x_.dim(), x_.dim());
}

void VioFilter::set_extrinsics(const Eigen::Quaterniond& q_v_c, const Eigen::Vector3d& p_v_c_m) {
  x_.q_v_c = q_v_c.normalized();
  x_.p_v_c_m = p_v_c_m;
}

void VioFilter::add_imu(const ImuSample& sample) {
  if (!imu_.empty() && sample.t_ns <= imu_.back().t_ns) return;  // out of order: dropped
  imu_.push_back(sample);
}

int VioFilter::active_count() const {
  int n = 0;
  for (const Landmark& l : x_.landmarks) n += l.active ? 1 : 0;
  return n;
}

void VioFilter::clear_slot(int i) {
  x_.landmarks[i].active = false;
  const int o = I::landmark(i);
  P_.middleRows<3>(o).setZero();
  P_.middleCols<3>(o).setZero();
  P_.block<3, 3>(o, o).setIdentity();
  tracks_[i] = FeatureTrack{};
}

bool VioFilter::initialise(int64_t t_ns) {
  const int64_t window_ns = static_cast<int64_t>(options_.init_static_window_s * kNsPerS);
  Vec3 acc = Vec3::Zero(), gyro = Vec3::Zero();
  int n = 0;
  double max_rate = 0.0;
  int64_t first_ns = 0, last_ns = 0;
  for (const ImuSample& s : imu_) {
    if (s.t_ns > t_ns || s.t_ns < t_ns - window_ns) continue;
    acc += s.accel_mps2;
    gyro += s.gyro_radps;
    max_rate = std::max(max_rate, s.gyro_radps.norm());
    if (n == 0) first_ns = s.t_ns;
    last_ns = s.t_ns;
    ++n;
  }
  if (n < 2) return false;
  // The span the n samples cover (n periods).
  const double span_s =
      static_cast<double>(last_ns - first_ns) / kNsPerS * n / static_cast<double>(n - 1);
  acc /= n;
  gyro /= n;
  x_.p_o_v_m.setZero();
  x_.v_v_mps.setZero();
  // The specific force of a resting IMU points up: R_o_v acc = |acc| e_z.
  x_.q_o_v = Eigen::Quaterniond::FromTwoVectors(acc, Vec3::UnitZ()).normalized();
  x_.ba_v_mps2.setZero();
  x_.bg_v_radps = max_rate < options_.inertial_rate_threshold_radps ? gyro : Vec3::Zero();
  P_.setZero();
  P_.block<3, 3>(I::kPos, I::kPos) = options_.init_position_var_m2.asDiagonal();
  P_.block<3, 3>(I::kVel, I::kVel) = options_.init_velocity_var_m2ps2.asDiagonal();
  // Attitude: the options' variances for the tilt only. o's yaw is defined by this attitude (a
  // gauge freedom: FromTwoVectors picks it), so its error is zero by construction and the yaw
  // component, about g_v = R_o_v^T e_z (the right perturbation is in v), starts at zero variance.
  // With ROVIO's 0.1 rad^2 on all three axes the yaw, which no measurement sees, took most of every
  // tilt correction's leakage (the gains scale with its variance): the 180 m square's yaw error
  // swung 6 deg in the first 30 s (daemon/vio/README.md, "Yaw").
  P_.block<3, 3>(I::kAccBias, I::kAccBias) = options_.init_accel_bias_var_m2ps4.asDiagonal();
  if (options_.tilt_from_gravity) {
    // options.tilt_from_gravity: the tilt is the gravity measurement's. The truth satisfies
    // R_true^T e_z = (a - ba - n) / g and R_true = R_o_v Exp(dtheta), so to first order
    // u x dtheta = -((dba + n) / g) orthogonal to u, i.e. dtheta = [u]x (dba + n) / g (no yaw
    // component: [u]x maps onto the plane orthogonal to u = g_v). Cov n = accel_m2ps3 / span.
    const Vec3 u = acc.normalized();
    const Mat3 J = math::hat(u) / acc.norm();
    const Mat3 P_ba = options_.init_accel_bias_var_m2ps4.asDiagonal();
    const Mat3 Q_n = (options_.process_noise.accel_m2ps3 / std::max(span_s, 1e-3)).asDiagonal();
    P_.block<3, 3>(I::kAtt, I::kAtt) = J * (P_ba + Q_n) * J.transpose();
    P_.block<3, 3>(I::kAtt, I::kAccBias) = J * P_ba;
    P_.block<3, 3>(I::kAccBias, I::kAtt) = P_ba * J.transpose();
  } else {
    const Vec3 g_v = x_.q_o_v.conjugate() * Vec3::UnitZ();
    const Mat3 tilt = Mat3::Identity() - g_v * g_v.transpose();
    P_.block<3, 3>(I::kAtt, I::kAtt) =
        tilt * options_.init_attitude_var_rad2.asDiagonal() * tilt;
  }
  P_.block<3, 3>(I::kGyroBias, I::kGyroBias) = options_.init_gyro_bias_var_rad2ps2.asDiagonal();
  if (!x_.bg_v_radps.isZero()) {
    // The resting mean carries the gyroscope's white noise, variance q / span (q its density):
    // when the first image comes ~1 frame after the IMU starts (an export), ~7 samples, 0.01 rad/s
    // on the ZR300, five times the turn-on bias's 0.002 rad/s; it was taken with the prior's
    // variance alone (overconfident: gentle seed 2 drifted 53 % of the distance, now 6 %, ZUPT
    // off). Fusing the mean with the zero-mean prior instead did worse in the loop test.
    P_.block<3, 3>(I::kGyroBias, I::kGyroBias).diagonal() +=
        options_.process_noise.gyro_rad2ps / std::max(span_s, 1e-3);
  }
  if (options_.estimate_extrinsics) {
    P_.block<3, 3>(I::kExtPos, I::kExtPos) =
        options_.init_extrinsic_position_var_m2 * Mat3::Identity();
    P_.block<3, 3>(I::kExtAtt, I::kExtAtt) =
        options_.init_extrinsic_attitude_var_rad2 * Mat3::Identity();
  }
  for (int i = 0; i < x_.slots(); ++i) clear_slot(i);
  t_ns_ = t_ns;
  while (!imu_.empty() && imu_.front().t_ns <= t_ns) {
    last_imu_ = imu_.front();
    have_last_imu_ = true;
    imu_.pop_front();
  }
  initialised_ = true;
  rest_ = options_.rest_zero_rotation;  // the initialisation takes the IMU as resting
  return true;
}

void VioFilter::predict_to(int64_t t_ns, bool* inertial_static, bool* zero_rotation) {
  *inertial_static = true;
  *zero_rotation = false;
  // The interval's steps: every queued sample up to t_ns (each integrated up to its own stamp),
  // then the remainder with the next sample, or the last one held when none has arrived yet.
  struct Step {
    ImuSample s;
    int64_t t_end;
  };
  std::vector<Step> steps;
  size_t consumed = 0;
  for (; consumed < imu_.size() && imu_[consumed].t_ns <= t_ns; ++consumed) {
    steps.push_back({imu_[consumed], imu_[consumed].t_ns});
  }
  const int64_t t_last = steps.empty() ? t_ns_ : std::max(t_ns_, steps.back().t_end);
  if (t_last < t_ns) {
    if (consumed < imu_.size()) {
      steps.push_back({imu_[consumed], t_ns});
    } else if (consumed > 0) {
      steps.push_back({imu_[consumed - 1], t_ns});
    } else if (have_last_imu_) {
      steps.push_back({last_imu_, t_ns});
    }
  }
  // options.rest_zero_rotation: before take-off, an interval whose mean gyro reading z is the bias
  // within its noise is a rest: the true rotation is zero, so the gyro informs the bias only,
  //   z = bg + n,  Cov n = q / T  (q the gyro noise density, T the interval),
  // and the attitude and the bearings do not move (ROVIO's prediction would rotate them by the
  // reading's noise and the bias error: on a weakly exciting flight that random walk, correlated
  // across all bearings, is what the scale absorbs; daemon/vio/README.md, session 7).
  Vec3 z = Vec3::Zero();
  double T = 0.0;
  bool rest = false;
  if (rest_) {
    int64_t t = t_ns_;
    for (const Step& st : steps) {
      const double dt = static_cast<double>(st.t_end - t) / kNsPerS;
      if (dt <= 0.0) continue;
      z += dt * st.s.gyro_radps;
      T += dt;
      t = st.t_end;
    }
    if (T > 0.0) {
      z /= T;
      const Vec3 r = z - x_.bg_v_radps;
      const Mat3 S = P_.block<3, 3>(I::kGyroBias, I::kGyroBias) +
                     Mat3(options_.process_noise.gyro_rad2ps.asDiagonal()) / T;
      rest = r.dot(S.ldlt().solve(r)) < kRestGateChi2;
    }
  }
  PredictionJacobian F;
  for (const Step& st : steps) {
    const double dt = static_cast<double>(st.t_end - t_ns_) / kNsPerS;
    if (dt <= 0.0) continue;
    const ImuSample& s = st.s;
    ImuReading m{rest ? x_.bg_v_radps : s.gyro_radps, s.accel_mps2};
    const State next = predict(x_, m, dt, options_.gravity_mps2, &F);
    if (rest) {
      // No rotation: nothing but the bias itself depends on the bias, and (G = -F(:, bg)) the
      // gyro's noise enters nowhere.
      F.imu.block<I::kImuDim, 3>(0, I::kGyroBias).setZero();
      F.imu.block<3, 3>(I::kGyroBias, I::kGyroBias).setIdentity();
      for (Mat3x21& B : F.lm_imu) B.middleCols<3>(I::kGyroBias).setZero();
    }
    propagate_covariance(x_, F, options_.process_noise, dt, options_.estimate_extrinsics, &P_);
    x_ = next;
    t_ns_ = st.t_end;
    const double rate = (s.gyro_radps - x_.bg_v_radps).norm();
    const double acc = std::abs((s.accel_mps2 - x_.ba_v_mps2).norm() - options_.gravity_mps2);
    if (rate > options_.inertial_rate_threshold_radps ||
        acc > options_.inertial_accel_threshold_mps2) {
      *inertial_static = false;
    }
  }
  for (size_t k = 0; k < consumed; ++k) {
    last_imu_ = imu_.front();
    have_last_imu_ = true;
    imu_.pop_front();
  }
  if (t_ns_ < t_ns && steps.empty()) t_ns_ = t_ns;
  if (rest) {
    // The bias update: H = [0 .. I (bg) .. 0], R = q / T.
    const Mat3 S = P_.block<3, 3>(I::kGyroBias, I::kGyroBias) +
                   Mat3(options_.process_noise.gyro_rad2ps.asDiagonal()) / T;
    const Eigen::LDLT<Mat3> ldlt(S);
    const Eigen::MatrixXd PHt = P_.middleCols<3>(I::kGyroBias);
    const Eigen::MatrixXd K = ldlt.solve(PHt.transpose()).transpose();
    x_ = boxplus(x_, K * (z - x_.bg_v_radps));
    P_.noalias() -= K * PHt.transpose();
    P_ = 0.5 * (P_ + P_.transpose()).eval();
    *zero_rotation = true;
  }
}

void VioFilter::update(FrameReport* report, int* moving, int* measured, int* rest_moving) {
  const int first = options_.end_level;
  const int last = options_.start_level;
  const double sigma2 = options_.intensity_noise_var;
  const double huber = options_.huber_threshold;
  const double s2_px = options_.alignment_noise_px * options_.alignment_noise_px;
  const int n = x_.dim();
  *moving = 0;
  *rest_moving = 0;
  *measured = 0;

  // Gate every active feature with a patch alignment around its predicted pixel.
  std::vector<int> inliers;
  double nis_sum = 0.0;
  for (int i = 0; i < x_.slots(); ++i) {
    Landmark& l = x_.landmarks[i];
    FeatureTrack& tr = tracks_[i];
    if (!l.active) continue;
    tr.tracked_this_frame = false;
    ++tr.age_frames;
    Vec2 uv;
    Mat2 J;
    Alignment al;
    predict_warp(i);
    if (!project_bearing(camera_, l.mu_c, &uv, &J) ||
        !patch_in_image(pyramid_, uv, options_.patch_size_px, first, last) ||
        !align_patch(pyramid_, tr.patch, uv, first, last, huber, kAlignIterations, &al,
                     options_.intensity_offset, tr.warp)) {
      ++report->lost;
      continue;
    }
    const Mat2 Pmu = P_.block<2, 2>(I::bearing(i), I::bearing(i));
    Mat2 S = J * Pmu * J.transpose();
    Eigen::LLT<Mat2> info(al.information);
    if (info.info() != Eigen::Success) {
      ++report->lost;
      continue;
    }
    S += sigma2 * al.information.inverse() + s2_px * Mat2::Identity();
    const Vec2 d = al.uv - uv;
    const double m2 = d.dot(S.ldlt().solve(d));
    // The residual left after alignment, as chi^2 with (samples - 2) dof at the photometric
    // noise; its 1 - alpha quantile by Wilson-Hilferty (k (1 - 2/9k + z sqrt(2/9k))^3).
    bool residual_ok = true;
    if (options_.residual_quantile_z > 0.0 && al.samples > 2) {
      const double k = al.samples - 2.0;
      const double c = 2.0 / (9.0 * k);
      const double q = k * std::pow(1.0 - c + options_.residual_quantile_z * std::sqrt(c), 3.0);
      residual_ok = al.sum_sq_error / sigma2 <= q;
    }
    ++report->gated;
    if (!std::isfinite(m2) || m2 > options_.mahalanobis_threshold || !residual_ok ||
        al.mean_abs_error > options_.patch_rejection_threshold) {
      ++report->outliers;
      continue;
    }
    nis_sum += m2;
    report->max_gate_nis = std::max(report->max_gate_nis, m2);
    if (tr.age_frames > 1) {
      ++*measured;
      // Moved since the current run of static frames began, not only since the last frame: a
      // slow start (0.1 m/s at 1 m is 1 px per frame at 30 Hz) stayed "static" frame by frame
      // and the zero-velocity updates then held the velocity at zero while flying
      // (trajectory_gentle: 75 % of the distance lost).
      if ((al.uv - tr.static_anchor_uv_px).norm() > options_.pixel_motion_threshold_px) {
        ++*moving;
      }
      if ((al.uv - tr.static_anchor_uv_px).norm() > options_.rest_pixel_motion_threshold_px) {
        ++*rest_moving;
      }
    }
    tr.last_uv_px = al.uv;
    inliers.push_back(i);
  }
  if (inliers.empty()) return;
  report->mean_gate_nis = nis_sum / static_cast<double>(inliers.size());

  // Iterated update.
  const State prior = x_;
  const int m = 2 * static_cast<int>(inliers.size());
  Eigen::VectorXd y(m);
  Eigen::MatrixXd HP(m, n);  // H P (H is block-sparse: bearing columns only)
  std::vector<Mat2> Hs(inliers.size());
  Eigen::MatrixXd S(m, m), K(n, m);
  Eigen::VectorXd dx_prev = Eigen::VectorXd::Zero(n);
  std::vector<bool> ok(inliers.size(), true);
  std::vector<double> errors(inliers.size(), 0.0);
  State xj = prior;
  double error_sum = 0.0;
  int iterations = 0;
  for (int it = 0; it < options_.max_iterations; ++it) {
    ++iterations;
    error_sum = 0.0;
    // x_j (-) x_prior: the iterate's offset from the prior, in the prior's tangent coordinates
    // (in which P and the correction dx are expressed).
    const Eigen::VectorXd delta = boxminus(xj, prior);
    for (size_t k = 0; k < inliers.size(); ++k) {
      const int i = inliers[k];
      Vec2 uv;
      Mat2 J;
      PatchError pe;
      ReducedError re;
      const bool good = project_bearing(camera_, xj.landmarks[i].mu_c, &uv, &J) &&
                        patch_error(pyramid_, tracks_[i].patch, uv, first, last, &pe,
                                    options_.intensity_offset, tracks_[i].warp) &&
                        reduce(pe, huber, &re);
      if (!good) {
        ok[k] = false;
        y.segment<2>(2 * k).setZero();
        Hs[k].setZero();
        continue;
      }
      error_sum += pe.mean_abs_error;
      errors[k] = pe.mean_abs_error;
      if (s2_px > 0.0) {
        // The pixel measurement du* = R^-1 y with covariance C = sigma2 (R^T R)^-1 + s^2 I
        // (options.alignment_noise_px), whitened to noise sigma2 I: y' = sigma W R^-1 y,
        // H' = sigma W J with W^T W = C^-1.
        const Mat2 Rinv = re.R.inverse();
        const Mat2 C = sigma2 * Rinv * Rinv.transpose() + s2_px * Mat2::Identity();
        const Mat2 W = Eigen::LLT<Mat2>(C.inverse()).matrixU();
        const double sigma = std::sqrt(sigma2);
        y.segment<2>(2 * k) = sigma * W * (Rinv * re.y);
        Hs[k] = sigma * W * J;
      } else {
        y.segment<2>(2 * k) = re.y;
        Hs[k] = re.R * J;
      }
      // The measurement as a function of the correction, h(x_prior (+) dx), linearised at the
      // iterate dx = delta: J is d/d mu in the iterate's tangent, so H = J d(mu_prior (+) d)/d d
      // (identity at the first iteration; was taken as identity at every iteration).
      Mat2 D;
      prior.landmarks[i].mu_c.boxplus(delta.segment<2>(I::bearing(i)), nullptr, &D);
      Hs[k] = Hs[k] * D;
    }
    // H P and H Delta.
    Eigen::VectorXd Hd(m);
    for (size_t k = 0; k < inliers.size(); ++k) {
      const int o = I::bearing(inliers[k]);
      HP.middleRows<2>(2 * k).noalias() = Hs[k] * P_.middleRows<2>(o);
      Hd.segment<2>(2 * k) = Hs[k] * delta.segment<2>(o);
    }
    for (size_t k = 0; k < inliers.size(); ++k) {
      const int o = I::bearing(inliers[k]);
      S.middleCols<2>(2 * k).noalias() = HP.middleCols<2>(o) * Hs[k].transpose();
    }
    S.diagonal().array() += sigma2;
    const Eigen::LLT<Eigen::MatrixXd> llt(S);
    K = llt.solve(HP).transpose();  // P H^T S^-1 (S symmetric)
    const Eigen::VectorXd dx = K * (Hd - y);
    xj = boxplus(prior, dx);
    const double change = (dx - dx_prev).norm();
    dx_prev = dx;
    if (change < options_.termination_norm) break;
  }
  x_ = xj;
  P_.noalias() -= K * HP;
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  report->iterations = iterations;
  int used = 0;
  for (size_t k = 0; k < inliers.size(); ++k) {
    FeatureTrack& tr = tracks_[inliers[k]];
    if (!ok[k]) continue;
    ++used;
    tr.tracked_this_frame = true;
    tr.last_patch_error = errors[k];
    ++tr.tracked_frames;
  }
  report->tracked = used;
  report->mean_patch_error = used > 0 ? error_sum / used : 0.0;
}

void VioFilter::set_patch_anchor(int i) {
  FeatureTrack& tr = tracks_[i];
  tr.q_o_c_anchor = (x_.q_o_v * x_.q_v_c).normalized();
  tr.p_o_c_anchor_m = x_.p_o_v_m + x_.q_o_v * x_.p_v_c_m;
  tr.patch_t_ns = t_ns_;
  tr.warp.setIdentity();
}

void VioFilter::predict_warp(int i) {
  FeatureTrack& tr = tracks_[i];
  tr.warp.setIdentity();
  const Landmark& l = x_.landmarks[i];
  if (!options_.patch_warping || !(l.rho_per_m > 0.0)) return;
  // The landmark in the current camera, in o, in the anchor camera.
  const Eigen::Quaterniond q_o_c = x_.q_o_v * x_.q_v_c;
  const Vec3 p_o_c = x_.p_o_v_m + x_.q_o_v * x_.p_v_c_m;
  const Vec3 p_c = l.mu_c.vector() / l.rho_per_m;
  const Vec3 p_a = tr.q_o_c_anchor.conjugate() * (q_o_c * p_c + p_o_c - tr.p_o_c_anchor_m);
  const Mat3 R_c_a = (q_o_c.conjugate() * tr.q_o_c_anchor).toRotationMatrix();
  Mat2 W;
  if (predict_patch_warp(camera_, p_a, R_c_a, p_c, &W)) tr.warp = W;
}

void VioFilter::refresh_patches(FrameReport* report) {
  if (options_.patch_update_min_time_s <= 0.0) return;
  const int64_t min_ns = static_cast<int64_t>(options_.patch_update_min_time_s * kNsPerS);
  for (int i = 0; i < x_.slots(); ++i) {
    const Landmark& l = x_.landmarks[i];
    FeatureTrack& tr = tracks_[i];
    if (!l.active || !tr.tracked_this_frame || t_ns_ - tr.patch_t_ns < min_ns ||
        tr.last_patch_error > options_.patch_update_max_error) {
      continue;
    }
    // At the pixel the old patch aligned to in this image (the same point of the scene), not at
    // the updated bearing's pixel: with alignment_noise_px the update moves the bearing only part
    // of the way from the predicted to the aligned pixel, so on a moving camera the updated pixel
    // lags the scene point, and a patch taken there slides the landmark against the flow at every
    // refresh (the flow, hence velocity and inverse distances, came out low: the 180 m square's
    // landmark distances 7-22 % short; daemon/vio/README.md, "Re-extraction").
    const Vec2 uv = tr.last_uv_px;
    MultilevelPatch patch;
    if (!extract_patch(pyramid_, uv, options_.patch_size_px, options_.pyramid_levels, &patch) ||
        shi_tomasi_score(patch, options_.end_level, options_.start_level) <
            options_.min_absolute_shi_tomasi) {
      continue;
    }
    tr.patch = std::move(patch);
    set_patch_anchor(i);
    ++report->patches_refreshed;
  }
}

Eigen::Matrix<double, 3, 2> tilt_basis(const Vec3& u) {
  const Vec3 a = std::abs(u.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  Eigen::Matrix<double, 3, 2> B;
  B.col(0) = u.cross(a).normalized();
  B.col(1) = u.cross(B.col(0));
  return B;
}

Eigen::Vector2d tilt_residual(const Eigen::Quaterniond& q_o_v, const Vec3& up_v,
                              const Eigen::Matrix<double, 3, 2>& B) {
  return B.transpose() * (up_v.normalized() - q_o_v.conjugate() * Vec3::UnitZ());
}

Eigen::Matrix<double, 2, 3> tilt_jacobian(const Eigen::Quaterniond& q_o_v,
                                          const Eigen::Matrix<double, 3, 2>& B) {
  // R(dtheta)^T e_z = Exp(-dtheta) u ~ u + [u]x dtheta.
  return -B.transpose() * math::hat(q_o_v.conjugate() * Vec3::UnitZ());
}

bool VioFilter::tilt_update(const Vec3& up_v, double sigma_rad) {
  if (!initialised_ || !(sigma_rad > 0.0) || !std::isfinite(sigma_rad) || !up_v.allFinite() ||
      !(up_v.norm() > 1e-9)) {
    return false;
  }
  const Eigen::Matrix<double, 3, 2> B = tilt_basis(x_.q_o_v.conjugate() * Vec3::UnitZ());
  const Eigen::Vector2d r = tilt_residual(x_.q_o_v, up_v, B);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(2, P_.rows());
  H.block<2, 3>(0, I::kAtt) = -tilt_jacobian(x_.q_o_v, B);
  const Eigen::MatrixXd PHt = P_ * H.transpose();
  const Mat2 S = H * PHt + sigma_rad * sigma_rad * Mat2::Identity();
  const Eigen::LDLT<Mat2> ldlt(S);
  const Eigen::MatrixXd K = ldlt.solve(PHt.transpose()).transpose();
  x_ = boxplus(x_, K * r);
  P_.noalias() -= K * PHt.transpose();
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  return true;
}

void VioFilter::zero_velocity_update(FrameReport* report) {
  const Mat3 S =
      P_.block<3, 3>(I::kVel, I::kVel) + options_.zero_velocity_var_m2ps2 * Mat3::Identity();
  const Vec3 r = -x_.v_v_mps;  // measured 0 minus predicted
  const Eigen::LDLT<Mat3> ldlt(S);
  if (r.dot(ldlt.solve(r)) > options_.zero_velocity_mahalanobis) return;
  const Eigen::MatrixXd PHt = P_.middleCols<3>(I::kVel);  // P H^T
  const Eigen::MatrixXd K = ldlt.solve(PHt.transpose()).transpose();
  x_ = boxplus(x_, K * r);
  P_.noalias() -= K * PHt.transpose();
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  report->zero_velocity_update = true;
}

void VioFilter::remove_features(FrameReport* report) {
  for (int i = 0; i < x_.slots(); ++i) {
    Landmark& l = x_.landmarks[i];
    if (!l.active) continue;
    FeatureTrack& tr = tracks_[i];
    tr.recent.push_back(tr.tracked_this_frame);
    while (static_cast<int>(tr.recent.size()) > options_.local_quality_range_frames) {
      tr.recent.pop_front();
    }
    const double quality =
        static_cast<double>(std::count(tr.recent.begin(), tr.recent.end(), true)) /
        static_cast<double>(tr.recent.size());
    // Adaptive bound: new features must track well (upper bound); established ones may dip to
    // the lower bound (ROVIO's global-quality-dependent threshold, simplified to the age).
    const double maturity = std::min(
        1.0, static_cast<double>(tr.tracked_frames) / options_.min_global_quality_range_frames);
    const double bound = options_.tracking_upper_bound -
                         maturity * (options_.tracking_upper_bound - options_.tracking_lower_bound);
    Vec2 uv;
    const bool visible = project_bearing(camera_, l.mu_c, &uv) &&
                         patch_in_image(pyramid_, uv, options_.patch_size_px, options_.end_level,
                                        options_.start_level);
    const bool poor = static_cast<int>(tr.recent.size()) >= kMinFramesForQuality && quality < bound;
    if (!visible || poor || !(l.rho_per_m > 0.0) || !std::isfinite(l.rho_per_m)) {
      clear_slot(i);
      ++report->removed;
    }
  }
}

void VioFilter::add_features(const ImageView& image, FrameReport* report) {
  const int active = active_count();
  if (active >= options_.start_detection_threshold * options_.max_features) return;
  const int wanted = options_.max_features - active;
  report->detected = true;

  const cv::Mat im(image.height_px, image.width_px, CV_8UC1, const_cast<uint8_t*>(image.pixels),
                   static_cast<size_t>(image.stride_bytes));
  // Current features' pixels.
  std::vector<Vec2> existing;
  for (int i = 0; i < x_.slots(); ++i) {
    Vec2 uv;
    if (x_.landmarks[i].active && project_bearing(camera_, x_.landmarks[i].mu_c, &uv)) {
      existing.push_back(uv);
    }
  }
  // Bucketing: a grid of about detection_buckets cells; per cell the strongest FAST corner (level
  // 0, non-maximum suppressed, threshold fast_threshold) that is not within min_feature_distance
  // of a feature and whose patch fits on every level ("eligible"). Pixel u is in column
  // floor(u gx / w_px) (the last one clamped), rows alike.
  const int w_px = image.width_px, h_px = image.height_px;
  const double aspect = static_cast<double>(w_px) / h_px;
  const int gx =
      std::max(1, static_cast<int>(std::round(std::sqrt(options_.detection_buckets * aspect))));
  const int gy = std::max(1, options_.detection_buckets / gx);
  std::vector<cv::KeyPoint> corners;
  std::vector<int> best(static_cast<size_t>(gx) * gy, -1);
  const double min_d2 = options_.min_feature_distance_px * options_.min_feature_distance_px;
  const auto consider = [&](int c) {
    const Vec2 uv(corners[c].pt.x, corners[c].pt.y);
    bool near = false;
    for (const Vec2& e : existing) near = near || (e - uv).squaredNorm() < min_d2;
    if (near) return;
    if (!patch_in_image(pyramid_, uv, options_.patch_size_px, 0, options_.pyramid_levels - 1)) {
      return;
    }
    const int bx = std::min(gx - 1, static_cast<int>(uv.x() * gx / w_px));
    const int by = std::min(gy - 1, static_cast<int>(uv.y() * gy / h_px));
    int& b = best[static_cast<size_t>(by) * gx + bx];
    if (b < 0 || corners[c].response > corners[b].response) b = c;
  };
  // Two passes with the result of one (vio_options.h, fast_prepass_threshold): the whole image at
  // the higher threshold, then only the cells left without an eligible corner at fast_threshold.
  // A cell's winner at fast_threshold scores at least the pre-pass threshold when the pre-pass
  // found an eligible corner there, and a corner under that score can neither win nor suppress
  // it, so the pre-pass finds the same winner; cells run again get a 4-pixel margin (3 for the
  // FAST circle, 1 for the suppression's neighbours), so their corners and scores are those of
  // the whole image. Among equal scores the first in raster order wins, in both.
  const int first_threshold = std::max(options_.fast_threshold, options_.fast_prepass_threshold);
  cv::FAST(im, corners, first_threshold, /*nonmaxSuppression=*/true);
  for (int c = 0; c < static_cast<int>(corners.size()); ++c) consider(c);
  if (first_threshold > options_.fast_threshold) {
    constexpr int kMargin_px = 4;
    std::vector<cv::KeyPoint> cell_corners;
    for (int by = 0; by < gy; ++by) {
      for (int bx = 0; bx < gx; ++bx) {
        if (best[static_cast<size_t>(by) * gx + bx] >= 0) continue;
        // Pixels of the cell: ceil(bx w_px / gx) <= u < ceil((bx + 1) w_px / gx), the last to w_px.
        const int x0 = (bx * w_px + gx - 1) / gx;
        const int x1 = bx + 1 == gx ? w_px : ((bx + 1) * w_px + gx - 1) / gx;
        const int y0 = (by * h_px + gy - 1) / gy;
        const int y1 = by + 1 == gy ? h_px : ((by + 1) * h_px + gy - 1) / gy;
        if (x1 <= x0 || y1 <= y0) continue;
        const cv::Rect roi(
            cv::Point(std::max(0, x0 - kMargin_px), std::max(0, y0 - kMargin_px)),
            cv::Point(std::min(w_px, x1 + kMargin_px), std::min(h_px, y1 + kMargin_px)));
        cell_corners.clear();
        cv::FAST(im(roi), cell_corners, options_.fast_threshold, /*nonmaxSuppression=*/true);
        for (cv::KeyPoint kp : cell_corners) {
          kp.pt.x += static_cast<float>(roi.x);
          kp.pt.y += static_cast<float>(roi.y);
          const int u = static_cast<int>(kp.pt.x), v = static_cast<int>(kp.pt.y);
          if (u < x0 || u >= x1 || v < y0 || v >= y1) continue;
          corners.push_back(kp);
          consider(static_cast<int>(corners.size()) - 1);
        }
      }
    }
  }
  struct Candidate {
    Vec2 uv;
    double score;
    MultilevelPatch patch;
  };
  std::vector<Candidate> cands;
  for (int b : best) {
    if (b < 0) continue;
    Candidate cd;
    cd.uv = Vec2(corners[b].pt.x, corners[b].pt.y);
    if (!extract_patch(pyramid_, cd.uv, options_.patch_size_px, options_.pyramid_levels,
                       &cd.patch)) {
      continue;
    }
    cd.score = shi_tomasi_score(cd.patch, options_.end_level, options_.start_level);
    cands.push_back(std::move(cd));
  }
  // Relative threshold against the median candidate of this frame (our reading of ROVIO's
  // minRelativeSTScore; against the best candidate it kept too few on textured scenes).
  std::vector<double> scores;
  for (const Candidate& cd : cands) scores.push_back(cd.score);
  double median = 0.0;
  if (!scores.empty()) {
    std::nth_element(scores.begin(), scores.begin() + scores.size() / 2, scores.end());
    median = scores[scores.size() / 2];
  }
  const double threshold =
      std::max(options_.min_absolute_shi_tomasi, options_.min_relative_shi_tomasi * median);
  std::sort(cands.begin(), cands.end(),
            [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
  // Greedy selection with a distance penalty: a candidate's score is scaled down by
  // (d / penalty_distance)^score_detection_exponent for the nearest already chosen feature.
  // Scene depth for new features (options.init_depth_from_scene): the median optical-axis depth of
  // the established features.
  double scene_depth_m = 0.0;
  if (options_.init_depth_from_scene) {
    std::vector<double> depths;
    for (int i = 0; i < x_.slots(); ++i) {
      const Landmark& l = x_.landmarks[i];
      if (l.active && tracks_[i].tracked_frames >= kMinFramesForDepth && l.rho_per_m > 0.0) {
        depths.push_back(std::max(kMinBearingZ, l.mu_c.vector().z()) / l.rho_per_m);
      }
    }
    if (!depths.empty()) {
      std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
      scene_depth_m = depths[depths.size() / 2];
    }
  }
  int added = 0;
  for (Candidate& cd : cands) {
    if (added >= wanted) break;
    double nearest = options_.penalty_distance_px;
    for (const Vec2& e : existing) nearest = std::min(nearest, (e - cd.uv).norm());
    const double penalty =
        options_.penalty_distance_px > 0.0
            ? std::pow(nearest / options_.penalty_distance_px, options_.score_detection_exponent)
            : 1.0;
    if (cd.score * penalty < threshold || nearest < options_.min_feature_distance_px) continue;
    Vec3 bearing;
    if (!camera::unproject(camera_, cd.uv, &bearing)) continue;
    int slot = -1;
    for (int i = 0; i < x_.slots() && slot < 0; ++i) {
      if (!x_.landmarks[i].active) slot = i;
    }
    if (slot < 0) break;
    clear_slot(slot);
    Landmark& l = x_.landmarks[slot];
    l.active = true;
    l.mu_c = Bearing::from_vector(bearing);
    l.rho_per_m = options_.init_inverse_distance_per_m;
    const double mu_z = std::max(kMinBearingZ, l.mu_c.vector().z());
    const bool at_start = start_depth_m_ > 0.0 && !moved_;
    if (options_.init_depth_from_scene) {
      l.rho_per_m = scene_depth_m > 0.0 ? mu_z / scene_depth_m
                    : at_start          ? mu_z / start_depth_m_
                                        : mu_z * options_.init_inverse_distance_per_m;
    } else if (at_start) {
      l.rho_per_m = mu_z / start_depth_m_;
    }
    const int o = I::landmark(slot);
    P_.block<3, 3>(o, o).setZero();
    P_(o, o) = P_(o + 1, o + 1) = options_.init_bearing_var_rad2;
    P_(o + 2, o + 2) = options_.init_inverse_distance_rel_var * l.rho_per_m * l.rho_per_m;
    FeatureTrack& tr = tracks_[slot];
    tr.id = next_id_++;
    tr.patch = std::move(cd.patch);
    tr.last_uv_px = cd.uv;
    tr.static_anchor_uv_px = cd.uv;
    tr.shi_tomasi = cd.score;
    set_patch_anchor(slot);
    existing.push_back(cd.uv);
    ++added;
  }
  report->added = added;
}

const char* tracking_state_name(TrackingState s) {
  switch (s) {
    case TrackingState::kUninitialised: return "uninitialised";
    case TrackingState::kTracking: return "tracking";
    case TrackingState::kDegraded: return "degraded";
    case TrackingState::kLost: return "lost";
  }
  return "?";
}

std::vector<LandmarkOutput> VioFilter::landmarks() const {
  std::vector<LandmarkOutput> out;
  const Mat3 R_o_v = x_.q_o_v.toRotationMatrix();
  for (int i = 0; i < x_.slots(); ++i) {
    const Landmark& l = x_.landmarks[i];
    if (!l.active) continue;
    const FeatureTrack& tr = tracks_[i];
    LandmarkOutput o;
    o.id = tr.id;
    o.slot = i;
    o.bearing_c = l.mu_c.vector();
    o.inverse_distance_per_m = l.rho_per_m;
    o.inverse_distance_var = P_(I::inverse_distance(i), I::inverse_distance(i));
    o.bearing_cov = P_.block<2, 2>(I::bearing(i), I::bearing(i));
    o.uv_px = tr.last_uv_px;
    if (l.rho_per_m > 0.0) {
      o.p_o_m = x_.p_o_v_m + R_o_v * (x_.p_v_c_m + x_.q_v_c * (o.bearing_c / l.rho_per_m));
    }
    o.age_frames = tr.age_frames;
    o.tracked_frames = tr.tracked_frames;
    o.tracked = tr.tracked_this_frame;
    out.push_back(o);
  }
  return out;
}

VioHealth VioFilter::health() const {
  VioHealth h;
  const FrameReport& r = last_report_;
  h.t_ns = r.t_ns;
  h.frames = frames_;
  h.active_features = r.active_features;
  h.tracked = r.tracked;
  h.outliers = r.outliers;
  h.outlier_ratio = r.gated > 0 ? static_cast<double>(r.outliers) / r.gated : 0.0;
  h.mean_patch_error = r.mean_patch_error;
  h.mean_gate_nis = r.mean_gate_nis;
  h.max_gate_nis = r.max_gate_nis;
  h.iterations = r.iterations;
  h.is_static = r.is_static;
  h.zero_velocity_update = r.zero_velocity_update;
  if (!initialised_) {
    h.state = TrackingState::kUninitialised;
  } else if (r.tracked >= VioHealth::kMinGoodFeatures) {
    h.state = TrackingState::kTracking;
  } else if (r.tracked > 0) {
    h.state = TrackingState::kDegraded;
  } else {
    h.state = frames_ <= 1 ? TrackingState::kDegraded : TrackingState::kLost;
  }
  if (initialised_) {
    h.position_sigma_m = std::sqrt(P_.block<3, 3>(I::kPos, I::kPos).trace());
    // Attitude is the right perturbation in v: the yaw about o's z is e_z^T R_o_v dtheta.
    const Vec3 a = x_.q_o_v.toRotationMatrix().transpose() * Vec3::UnitZ();
    h.yaw_sigma_rad = std::sqrt(std::max(0.0, a.dot(P_.block<3, 3>(I::kAtt, I::kAtt) * a)));
  }
  return h;
}

Odometry VioFilter::odometry() const {
  Odometry od;
  od.t_ns = t_ns_;
  od.p_o_v_m = x_.p_o_v_m;
  od.q_o_v = x_.q_o_v;
  Eigen::Matrix<double, 3, 6> J;
  od.v_o_mps = velocity_in_o(x_, &J);
  od.omega_v_radps = have_last_imu_ ? (last_imu_.gyro_radps - x_.bg_v_radps).eval() : Vec3::Zero();
  od.pose_cov.topLeftCorner<3, 3>() = P_.block<3, 3>(I::kPos, I::kPos);
  od.pose_cov.topRightCorner<3, 3>() = P_.block<3, 3>(I::kPos, I::kAtt);
  od.pose_cov.bottomLeftCorner<3, 3>() = P_.block<3, 3>(I::kAtt, I::kPos);
  od.pose_cov.bottomRightCorner<3, 3>() = P_.block<3, 3>(I::kAtt, I::kAtt);
  const Eigen::Matrix<double, 6, 6> Pvt = P_.block<6, 6>(I::kVel, I::kVel);  // v then theta
  od.velocity_cov = J * Pvt * J.transpose();
  return od;
}

FrameReport VioFilter::add_image(const ImageView& image) {
  last_report_ = process_image(image);
  if (last_report_.initialised) ++frames_;
  return last_report_;
}

FrameReport VioFilter::process_image(const ImageView& image) {
  FrameReport report;
  report.t_ns = image.t_ns;
  if (image.pixels == nullptr || image.width_px <= 0 || image.height_px <= 0 ||
      image.stride_bytes < image.width_px) {
    return report;  // no usable frame
  }
  pyramid_.build(image.pixels, image.width_px, image.height_px, image.stride_bytes,
                 options_.pyramid_levels);
  if (!initialised_) {
    if (!initialise(image.t_ns)) return report;
    report.initialised = true;
    add_features(image, &report);
    report.active_features = active_count();
    return report;
  }
  if (image.t_ns <= t_ns_) return report;  // stale image
  const double dt_s = static_cast<double>(image.t_ns - t_ns_) / kNsPerS;
  bool inertial_static = true;
  predict_to(image.t_ns, &inertial_static, &report.zero_rotation_update);
  report.initialised = true;
  int moving = 0, measured = 0, rest_moving = 0;
  update(&report, &moving, &measured, &rest_moving);

  // Static detection (ROVIO's image motion detection): with at least min_feature_count_for_static
  // measured features, static when fewer than moving_features_ratio of them moved more than
  // pixel_motion_threshold_px since the last frame; with fewer features, when the IMU is quiet
  // (rates and |specific force| - g below the inertial thresholds over the whole interval).
  const bool vision_static =
      static_cast<double>(moving) < options_.moving_features_ratio * measured;
  report.is_static =
      options_.motion_detection &&
      (measured >= options_.min_feature_count_for_static ? vision_static : inertial_static);
  no_motion_time_s_ = report.is_static ? no_motion_time_s_ + dt_s : 0.0;
  if (!report.is_static) moved_ = true;
  // options.rest_zero_rotation: the next interval is a rest only while the image holds still to
  // the stricter rest_pixel_motion_threshold_px (a slow start stays "static" to the 1 px of the
  // static detection for seconds while it already turns by a few mrad/s, which the zero-rotation
  // prediction would miss and the bias would absorb: trajectory_gentle, daemon/vio/README.md).
  // With too few measured features (the first frames) the image does not judge: the rest goes on
  // while the static detection (then inertial) holds.
  rest_ = rest_ && !moved_ &&
          (measured < options_.min_feature_count_for_static ||
           static_cast<double>(rest_moving) < options_.moving_features_ratio * measured);
  if (!report.is_static) {
    for (FeatureTrack& tr : tracks_) tr.static_anchor_uv_px = tr.last_uv_px;
  }
  if (options_.zero_velocity_update && no_motion_time_s_ >= options_.min_no_motion_time_s) {
    zero_velocity_update(&report);
  }
  // Not while static: the image does not change, so a new patch only restarts the template at
  // the aligned pixel's noise, a random walk of every landmark while hovering (hover_60s: position
  // RMS 6.0 mm with re-extraction while static, 2.9 mm without; the 180 m square 0.96 -> 0.66 %;
  // skipping only after min_no_motion_time_s still: 1.00 %).
  if (!report.is_static) refresh_patches(&report);
  remove_features(&report);
  add_features(image, &report);
  report.active_features = active_count();
  return report;
}

}  // namespace kestrel::vio
