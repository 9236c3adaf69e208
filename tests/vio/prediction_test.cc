// IMU prediction (daemon/vio/prediction.h): F against numeric differentiation over the whole
// manifold state, the noise Jacobians, the structured covariance propagation against the dense
// formula, the landmark dynamics against geometry (a fixed point stays fixed in o) and the
// gyroscope noise's discretisation against Monte Carlo.
#include "daemon/vio/prediction.h"

#include <random>

#include <gtest/gtest.h>

#include "common/math/numeric_jacobian.h"
#include "common/math/so3.h"

namespace kestrel::vio {
namespace {

constexpr int kSlots = 4;
constexpr int kDim = StateIndex::dim(kSlots);
constexpr double kG = 9.81;

State random_state(uint32_t seed, bool with_inactive = true) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  auto v3 = [&](double s) { return Vec3(s * g(rng), s * g(rng), s * g(rng)); };
  State x;
  x.p_o_v_m = v3(1.0);
  x.v_v_mps = v3(1.0);
  x.q_o_v = math::exp_quat(v3(1.0));
  x.ba_v_mps2 = v3(0.1);
  x.bg_v_radps = v3(0.05);
  x.p_v_c_m = v3(0.1);
  x.q_v_c = math::exp_quat(v3(1.0));
  x.landmarks.resize(kSlots);
  for (int i = 0; i < kSlots; ++i) {
    Landmark& l = x.landmarks[i];
    l.active = !(with_inactive && i == 2);
    l.mu_c = Bearing::from_vector(Vec3(0.3 * g(rng), 0.3 * g(rng), 1.0))
                 .rotated(Quat(Eigen::AngleAxisd(g(rng), Vec3::UnitZ())));
    l.rho_per_m = 0.2 + std::abs(g(rng));
  }
  return x;
}

ImuReading random_imu(uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  ImuReading m;
  m.gyro_radps = Vec3(g(rng), g(rng), g(rng));
  m.accel_mps2 = Vec3(g(rng), g(rng), g(rng) + kG);
  return m;
}

const auto kStatePlus = [](const State& x, const Eigen::Matrix<double, kDim, 1>& d) {
  return boxplus(x, Eigen::VectorXd(d));
};
const auto kStateMinus = [](const State& a, const State& b) { return boxminus(a, b); };

TEST(Prediction, JacobianMatchesNumericDifferentiation) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    for (double dt : {0.005, 0.05}) {
      const State x = random_state(seed);
      const ImuReading m = random_imu(seed + 100);
      PredictionJacobian F;
      predict(x, m, dt, kG, &F);
      const Eigen::MatrixXd J = F.dense();
      const Eigen::MatrixXd Jn = math::numeric_jacobian_manifold<kDim>(
          [&](const State& s) { return predict(s, m, dt, kG); }, x, kStatePlus, kStateMinus);
      // Inactive slot: identity blocks by convention (numeric gives zero rows there).
      Eigen::MatrixXd Jn_fixed = Jn;
      const int o = StateIndex::landmark(2);
      Jn_fixed.block<3, 3>(o, o).setIdentity();
      const auto c = math::check_jacobian(J, Jn_fixed, 1e-6);
      EXPECT_TRUE(c.ok) << "seed " << seed << " dt " << dt << "\n" << c.message;
    }
  }
}

TEST(Prediction, NoiseEntersThroughTheMeasurements) {
  // d x' / d gyro = -F(:, bg), d x' / d accel = -F(:, ba).
  const State x = random_state(4);
  const ImuReading m = random_imu(5);
  const double dt = 0.01;
  PredictionJacobian F;
  const State x1 = predict(x, m, dt, kG, &F);
  const Eigen::MatrixXd J = F.dense();
  const auto n_gyro = math::numeric_jacobian(
      [&](const Vec3& w) {
        ImuReading mm = m;
        mm.gyro_radps = w;
        return boxminus(predict(x, mm, dt, kG), x1);
      },
      m.gyro_radps);
  const auto n_acc = math::numeric_jacobian(
      [&](const Vec3& a) {
        ImuReading mm = m;
        mm.accel_mps2 = a;
        return boxminus(predict(x, mm, dt, kG), x1);
      },
      m.accel_mps2);
  Eigen::MatrixXd Gg = -J.middleCols<3>(StateIndex::kGyroBias);
  Eigen::MatrixXd Ga = -J.middleCols<3>(StateIndex::kAccBias);
  Gg.middleRows<3>(StateIndex::kGyroBias).setZero();
  Ga.middleRows<3>(StateIndex::kAccBias).setZero();
  auto c = math::check_jacobian(Gg, n_gyro, 1e-6);
  EXPECT_TRUE(c.ok) << c.message;
  c = math::check_jacobian(Ga, n_acc, 1e-6);
  EXPECT_TRUE(c.ok) << c.message;
}

TEST(Prediction, StructuredCovariancePropagationEqualsDense) {
  const State x = random_state(6);
  const ImuReading m = random_imu(7);
  const double dt = 0.005;
  PredictionJacobian F;
  predict(x, m, dt, kG, &F);
  std::mt19937 rng(8);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd A(kDim, kDim);
  for (int i = 0; i < kDim; ++i)
    for (int j = 0; j < kDim; ++j) A(i, j) = g(rng);
  Eigen::MatrixXd P = A * A.transpose();
  // The inactive slot is decoupled.
  const int o = StateIndex::landmark(2);
  P.middleRows<3>(o).setZero();
  P.middleCols<3>(o).setZero();
  P.block<3, 3>(o, o).setIdentity();

  ProcessNoise q;
  const Eigen::MatrixXd Fd = F.dense();
  Eigen::MatrixXd expected = Fd * P * Fd.transpose();
  Eigen::Matrix<double, Eigen::Dynamic, 6> G(kDim, 6);
  G << -Fd.middleCols<3>(StateIndex::kAccBias), -Fd.middleCols<3>(StateIndex::kGyroBias);
  G.block<3, 3>(StateIndex::kAccBias, 0).setZero();
  G.block<3, 3>(StateIndex::kGyroBias, 3).setZero();
  Eigen::Matrix<double, 6, 1> qm;
  qm << q.accel_m2ps3 / dt, q.gyro_rad2ps / dt;
  expected += G * qm.asDiagonal() * G.transpose();
  Eigen::VectorXd walk = Eigen::VectorXd::Zero(kDim);
  walk.segment<3>(StateIndex::kPos) = q.position_m2ps * dt;
  walk.segment<3>(StateIndex::kAccBias) = q.accel_bias_m2ps5 * dt;
  walk.segment<3>(StateIndex::kGyroBias) = q.gyro_bias_rad2ps3 * dt;
  walk.segment<3>(StateIndex::kExtPos).setConstant(q.extrinsic_position_m2ps * dt);
  walk.segment<3>(StateIndex::kExtAtt).setConstant(q.extrinsic_attitude_rad2ps * dt);
  for (int i = 0; i < kSlots; ++i) {
    if (!x.landmarks[i].active) continue;
    walk.segment<2>(StateIndex::bearing(i)).setConstant(q.bearing_rad2ps * dt);
    walk[StateIndex::inverse_distance(i)] = q.inverse_distance_per_m2ps * dt;
  }
  expected += walk.asDiagonal();

  propagate_covariance(x, F, q, dt, /*estimate_extrinsics=*/true, &P);
  EXPECT_LT((P - expected).norm() / expected.norm(), 1e-12);
  EXPECT_NEAR((P - P.transpose()).norm(), 0.0, 1e-12);
}

TEST(Prediction, FixedPointStaysFixedInTheOdometryFrame) {
  // GIVEN a landmark seen from the camera, WHEN the IMU rotates and accelerates in small steps,
  // THEN the landmark's position in o, from the predicted pose and its predicted bearing and
  // inverse distance, stays where it was (to the Euler discretisation's O(dt) error).
  State x = random_state(9, /*with_inactive=*/false);
  const ImuReading m = random_imu(10);
  auto landmark_o = [](const State& s, int i) {
    const Landmark& l = s.landmarks[i];
    const Vec3 p_c = l.mu_c.vector() / l.rho_per_m;
    return (s.q_o_v * (s.q_v_c * p_c + s.p_v_c_m) + s.p_o_v_m).eval();
  };
  std::vector<Vec3> before;
  for (int i = 0; i < kSlots; ++i) before.push_back(landmark_o(x, i));
  const double dt = 1e-5;
  const int steps = 20000;  // 0.2 s
  for (int k = 0; k < steps; ++k) x = predict(x, m, dt, kG);
  for (int i = 0; i < kSlots; ++i) {
    const double moved = (landmark_o(x, i) - before[i]).norm();
    EXPECT_LT(moved, 2e-3 * (1.0 / x.landmarks[i].rho_per_m + 1.0)) << "landmark " << i;
  }
}

TEST(State, VelocityInOdometryFrameJacobian) {
  const State x = random_state(12);
  Eigen::Matrix<double, 3, 6> J;
  velocity_in_o(x, &J);
  const auto n = math::numeric_jacobian_manifold<kDim>(
      [](const State& s) { return velocity_in_o(s); }, x, kStatePlus, math::euclidean_minus);
  const auto c = math::check_jacobian(J, n.middleCols<6>(StateIndex::kVel), 1e-7);
  EXPECT_TRUE(c.ok) << c.message;
  EXPECT_LT(n.leftCols<3>().norm() + n.rightCols(kDim - 9).norm(), 1e-6);
}

TEST(Prediction, FixedExtrinsicsWithZeroCovarianceSkipTheirColumns) {
  // With estimate_extrinsics false the extrinsic columns are skipped: exact when their
  // covariance is zero (as the filter keeps it).
  const State x = random_state(13);
  const ImuReading m = random_imu(14);
  PredictionJacobian F;
  predict(x, m, 0.005, kG, &F);
  std::mt19937 rng(15);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd A(kDim, kDim);
  for (int i = 0; i < kDim; ++i)
    for (int j = 0; j < kDim; ++j) A(i, j) = g(rng);
  Eigen::MatrixXd P = A * A.transpose();
  const int o = StateIndex::landmark(2);
  P.middleRows<3>(o).setZero();
  P.middleCols<3>(o).setZero();
  P.block<3, 3>(o, o).setIdentity();
  P.middleRows<6>(StateIndex::kExtPos).setZero();
  P.middleCols<6>(StateIndex::kExtPos).setZero();
  Eigen::MatrixXd P_fixed = P, P_full = P;
  ProcessNoise q;
  q.extrinsic_position_m2ps = q.extrinsic_attitude_rad2ps = 0.0;
  propagate_covariance(x, F, q, 0.005, false, &P_fixed);
  propagate_covariance(x, F, q, 0.005, true, &P_full);
  EXPECT_LT((P_fixed - P_full).norm() / P_full.norm(), 1e-14);
  EXPECT_EQ(P_fixed.middleRows<6>(StateIndex::kExtPos).norm(), 0.0);
}

TEST(Prediction, StationaryImuWithGravityStaysPut) {
  State x = random_state(11);
  x.v_v_mps.setZero();
  x.ba_v_mps2.setZero();
  x.bg_v_radps.setZero();
  ImuReading m;
  m.accel_mps2 = x.q_o_v.conjugate() * Vec3(0, 0, kG);  // specific force of a resting IMU
  const State x0 = x;
  for (int k = 0; k < 200; ++k) x = predict(x, m, 0.005, kG);
  EXPECT_NEAR((x.p_o_v_m - x0.p_o_v_m).norm(), 0.0, 1e-12);
  EXPECT_NEAR(boxminus(x, x0).norm(), 0.0, 1e-12);
}

// The ZR300's gyroscope white noise (3.5e-6 rad^2/s) as the only process noise.
constexpr double kGyroNoise_rad2ps = 3.5e-6;
ProcessNoise gyro_noise_only() {
  ProcessNoise q;
  q.position_m2ps.setZero();
  q.accel_m2ps3.setZero();
  q.gyro_rad2ps.setConstant(kGyroNoise_rad2ps);
  q.accel_bias_m2ps5.setZero();
  q.gyro_bias_rad2ps3.setZero();
  q.inverse_distance_per_m2ps = 0.0;
  q.bearing_rad2ps = 0.0;
  return q;
}

// The linearised covariance after `steps` IMU steps of dt from a zero covariance at x; the
// nominal (noise-free) state then in *nominal.
Eigen::MatrixXd propagated_covariance(const State& x, const ImuReading& m, const ProcessNoise& q, double dt,
                                      int steps, State* nominal) {
  *nominal = x;
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(x.dim(), x.dim());
  for (int k = 0; k < steps; ++k) {
    PredictionJacobian F;
    const State next = predict(*nominal, m, dt, kG, &F);
    propagate_covariance(*nominal, F, q, dt, false, &P);
    *nominal = next;
  }
  return P;
}

// Monte Carlo of the same: x integrated `runs` times with one gyro draw per step (variance
// kGyroNoise_rad2ps / dt, shared by every state); the mean and covariance of the error to nominal.
void sampled_covariance(const State& x, const ImuReading& m, double dt, int steps, const State& nominal,
                        unsigned seed, int runs, Eigen::VectorXd* mean, Eigen::MatrixXd* S) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  *mean = Eigen::VectorXd::Zero(x.dim());
  *S = Eigen::MatrixXd::Zero(x.dim(), x.dim());
  for (int r = 0; r < runs; ++r) {
    State s = x;
    for (int k = 0; k < steps; ++k) {
      ImuReading mm = m;
      for (int j = 0; j < 3; ++j) mm.gyro_radps[j] += std::sqrt(kGyroNoise_rad2ps / dt) * g(rng);
      s = predict(s, mm, dt, kG);
    }
    const Eigen::VectorXd e = boxminus(s, nominal);
    *mean += e / runs;
    *S += e * e.transpose() / runs;
  }
  *S -= *mean * mean->transpose();
}

// The discretisation of the gyroscope's white noise (one constant sample per IMU step, variance
// q / dt, as kestrel-sim's ImuStream draws it) against Monte Carlo over one frame (7 steps) and one
// second (200): the linearised covariance of the landmark (bearing, inverse distance) and of the
// velocity is the sampled one, and the noise leaves no mean on the inverse distance (the scale).
TEST(Prediction, GyroNoiseCovarianceMatchesMonteCarlo) {
  // GIVEN one landmark 1.4 m below a camera cruising at 1 m/s, the ZR300's gyro noise density
  // (3.5e-6 rad^2/s) as the only process noise, 200 Hz IMU steps, a lever arm like the ZR300's
  State x;
  x.v_v_mps = Vec3(1.0, 0.0, 0.0);
  x.p_v_c_m = Vec3(0.02, -0.01, 0.106);
  x.q_v_c = Quat(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()));
  x.q_o_v = Quat(Eigen::AngleAxisd(M_PI, Vec3::UnitX()));
  x.landmarks.resize(1);
  x.landmarks[0].active = true;
  x.landmarks[0].mu_c = Bearing::from_vector(Vec3(0.3, 0.1, 1.0));
  x.landmarks[0].rho_per_m = 1.0 / 1.4;
  ImuReading m;
  m.gyro_radps = Vec3(0.01, -0.02, 0.005);
  m.accel_mps2 = x.q_o_v.conjugate() * Vec3(0.0, 0.0, kG);
  const ProcessNoise q = gyro_noise_only();
  const double dt = 0.005;
  for (int steps : {7, 200}) {
    // WHEN the covariance is propagated and the state is integrated with sampled gyro noise
    State nominal;
    const Eigen::MatrixXd P = propagated_covariance(x, m, q, dt, steps, &nominal);
    const int runs = 4000;
    Eigen::VectorXd mean;
    Eigen::MatrixXd S;
    sampled_covariance(x, m, dt, steps, nominal, 11, runs, &mean, &S);
    const int l = StateIndex::landmark(0);
    const Eigen::Matrix3d Pl = P.block<3, 3>(l, l), Sl = S.block<3, 3>(l, l);
    const Eigen::Matrix3d Pv = P.block<3, 3>(StateIndex::kVel, StateIndex::kVel);
    const Eigen::Matrix3d Sv = S.block<3, 3>(StateIndex::kVel, StateIndex::kVel);
    std::printf(
        "%d steps: landmark covariance rel. diff %.3f, velocity %.3f, rho mean %.2g (sigma %.2g)\n",
        steps, (Pl - Sl).norm() / Pl.norm(), (Pv - Sv).norm() / Pv.norm(), mean[l + 2],
        std::sqrt(Pl(2, 2)));
    // THEN the linearised covariance is the sampled one within Monte-Carlo error (~2/sqrt(runs))
    EXPECT_LT((Pl - Sl).norm() / Pl.norm(), 0.1);
    EXPECT_LT((Pv - Sv).norm() / Pv.norm(), 0.1);
    // and the noise leaves no mean bias on the inverse distance
    EXPECT_LT(std::abs(mean[l + 2]), 4.0 * std::sqrt(Pl(2, 2) / runs));
  }
}

// The gyroscope's noise is one sample per IMU step shared by the attitude, the velocity and every
// landmark's bearing: its covariance must couple them (a rank-3 G Q G^T), not enter each landmark
// as its own independent noise. Two landmarks on either side of the nadir of a camera cruising at
// 1 m/s: the propagated cross-covariances attitude-bearing and bearing-bearing against Monte Carlo.
TEST(Prediction, GyroNoiseCouplesAttitudeAndAllBearingsLikeMonteCarlo) {
  // GIVEN two landmarks, the ZR300's gyro density as the only process noise, 200 Hz steps
  State x;
  x.v_v_mps = Vec3(1.0, 0.0, 0.0);
  x.q_o_v = Quat(Eigen::AngleAxisd(M_PI, Vec3::UnitX()));
  x.landmarks.resize(2);
  const Vec3 dirs[2] = {Vec3(0.4, 0.2, 1.0), Vec3(-0.3, -0.25, 1.0)};
  for (int i = 0; i < 2; ++i) {
    x.landmarks[i].active = true;
    x.landmarks[i].mu_c = Bearing::from_vector(dirs[i]);
    x.landmarks[i].rho_per_m = dirs[i].normalized().z() / 1.4;
  }
  ImuReading m;
  m.accel_mps2 = x.q_o_v.conjugate() * Vec3(0.0, 0.0, kG);
  const ProcessNoise q = gyro_noise_only();
  const double dt = 0.005;
  const int steps = 7;  // one camera frame
  State nominal;
  const Eigen::MatrixXd P = propagated_covariance(x, m, q, dt, steps, &nominal);
  // WHEN the state is integrated 4000 times with one gyro draw per step (shared by all states)
  Eigen::VectorXd mean;
  Eigen::MatrixXd S;
  sampled_covariance(x, m, dt, steps, nominal, 5, 4000, &mean, &S);
  // THEN attitude, bearing 0 and bearing 1 (7 x 7) have the sampled covariance, the two bearings
  // are almost fully correlated (one rotation moves both), and the cross blocks match
  using I = StateIndex;
  const int idx[7] = {I::kAtt,        I::kAtt + 1,       I::kAtt + 2,      I::bearing(0),
                      I::bearing(0) + 1, I::bearing(1), I::bearing(1) + 1};
  Eigen::MatrixXd Pj(7, 7), Sj(7, 7);
  for (int a = 0; a < 7; ++a) {
    for (int b = 0; b < 7; ++b) {
      Pj(a, b) = P(idx[a], idx[b]);
      Sj(a, b) = S(idx[a], idx[b]);
    }
  }
  const Eigen::Matrix2d P01 = P.block<2, 2>(I::bearing(0), I::bearing(1));
  const Eigen::Matrix2d S01 = S.block<2, 2>(I::bearing(0), I::bearing(1));
  const Eigen::Matrix<double, 3, 2> Pa0 = P.block<3, 2>(I::kAtt, I::bearing(0));
  const Eigen::Matrix<double, 3, 2> Sa0 = S.block<3, 2>(I::kAtt, I::bearing(0));
  // The correlation of the two bearings' first tangent coordinates.
  const double corr_P = P01(0, 0) / std::sqrt(P(I::bearing(0), I::bearing(0)) *
                                              P(I::bearing(1), I::bearing(1)));
  std::printf("joint rel. diff %.3f, bearing-bearing %.3f, attitude-bearing %.3f, corr %.3f\n",
              (Pj - Sj).norm() / Pj.norm(), (P01 - S01).norm() / P01.norm(),
              (Pa0 - Sa0).norm() / Pa0.norm(), corr_P);
  EXPECT_LT((Pj - Sj).norm() / Pj.norm(), 0.1);
  EXPECT_LT((P01 - S01).norm() / P01.norm(), 0.1);
  EXPECT_LT((Pa0 - Sa0).norm() / Pa0.norm(), 0.1);
  EXPECT_GT(std::abs(corr_P), 0.5);
}

}  // namespace
}  // namespace kestrel::vio
