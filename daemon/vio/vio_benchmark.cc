// Speed of the VIO filter (run on one core: taskset -c 0 build/bench/kestrel_vio_benchmark).
//   BM_VioEurocFrame: the whole filter per camera frame on the EuRoC V1_01 excerpt
//     (../shared/data/euroc/V1_01_easy_micro, 752x480, 25 features, ROVIO's defaults); counters:
//     median and 99th-percentile time per frame [ms] and the mean number of tracked features.
//     Skipped with a message when ../shared is absent. (ROVIO: about 5 ms per frame here.)
//   BM_VioEurocFrame640x480: the same on the excerpt's images cropped to their central 640x480
//     (the ZR300's size; the principal point moved with the crop).
//   BM_VioSimFrame: the same on simulated ZR300 fisheye images (640x480): the first 300 frames of
//     the ASL folder in $KESTREL_VIO_BENCH_SIM, written by
//       kestrel-sim --scenario sim/scenarios/trajectory_gentle.yaml --duration 12
//         --export-euroc /tmp/gentle      (one line)
//     (extrinsics and timeshift from its camchain-imucam.yaml); skipped when unset.
//   BM_VioSimFlight: every frame of a whole simulated flight in $KESTREL_VIO_BENCH_FLIGHT, e.g. the
//     square (459 s, 13768 frames, ~4.6 min CPU to export, 3.5 GB):
//       kestrel-sim --scenario sim/scenarios/square_180m.yaml --export-euroc /tmp/square
//     with the outdoor set (or $KESTREL_VIO_BENCH_FLIGHT_CONFIG); one pass; skipped when unset.
//     The frames that run the feature detection (features leaving the image) are the tail.
//   BM_PredictionStep: one IMU prediction with covariance propagation, 25 active landmarks.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "calib/kalibr/kalibr_import.h"
#include "common/dataset/asl_dataset.h"
#include "daemon/vio/vio_filter.h"

namespace kestrel::vio {
namespace {

struct Excerpt {
  camera::CameraIntrinsics intrinsics;
  Eigen::Matrix4d T_b_c = Eigen::Matrix4d::Identity();  // camera -> IMU (EuRoC's body = IMU)
  int64_t timeshift_ns = 0;
  std::vector<dataset::AslImageEntry> entries;
  std::vector<dataset::Mono8Image> images;
  std::vector<dataset::AslImuSample> imu;
};

const Excerpt* excerpt() {
  static std::unique_ptr<Excerpt> data = [] {
    const std::string root = std::string(KESTREL_SHARED_DIR) + "/data/euroc/V1_01_easy_micro";
    if (!std::filesystem::exists(root + "/mav0")) return std::unique_ptr<Excerpt>();
    auto e = std::make_unique<Excerpt>();
    const dataset::AslReader reader = dataset::AslReader::open(root);
    e->intrinsics = reader.camera(0).info.intrinsics;
    e->T_b_c = reader.camera(0).info.T_b_s;
    e->entries = reader.camera(0).images;
    for (const auto& en : e->entries) e->images.push_back(reader.load_image(0, en));
    const int64_t t_end = e->entries.back().t_ns + 10'000'000;
    for (const auto& s : reader.imu()) {
      if (s.t_ns <= t_end) e->imu.push_back(s);
    }
    return e;
  }();
  return data.get();
}

// The excerpt cropped to its central width_px x height_px.
const Excerpt* excerpt_cropped() {
  constexpr int kWidth_px = 640, kHeight_px = 480;
  static std::unique_ptr<Excerpt> data = []() -> std::unique_ptr<Excerpt> {
    const Excerpt* full = excerpt();
    if (full == nullptr) return nullptr;
    auto e = std::make_unique<Excerpt>(*full);
    const int x0 = (full->intrinsics.width_px - kWidth_px) / 2;
    const int y0 = (full->intrinsics.height_px - kHeight_px) / 2;
    e->intrinsics.width_px = kWidth_px;
    e->intrinsics.height_px = kHeight_px;
    e->intrinsics.cx_px -= x0;
    e->intrinsics.cy_px -= y0;
    for (dataset::Mono8Image& im : e->images) {
      dataset::Mono8Image c;
      c.width_px = kWidth_px;
      c.height_px = kHeight_px;
      c.stride_bytes = kWidth_px;
      c.pixels.resize(static_cast<size_t>(kWidth_px) * kHeight_px);
      for (int v = 0; v < kHeight_px; ++v) {
        std::copy_n(im.pixels.data() + static_cast<size_t>(v + y0) * im.stride_bytes + x0,
                    kWidth_px, c.pixels.data() + static_cast<size_t>(v) * kWidth_px);
      }
      im = std::move(c);
    }
    return e;
  }();
  return data.get();
}

// The first frames of a simulated export ($KESTREL_VIO_BENCH_SIM).
constexpr size_t kSimFrames = 300;
const Excerpt* simulated() {
  static std::unique_ptr<Excerpt> data = []() -> std::unique_ptr<Excerpt> {
    const char* dir = std::getenv("KESTREL_VIO_BENCH_SIM");
    if (dir == nullptr || !std::filesystem::exists(std::string(dir) + "/camchain-imucam.yaml")) {
      return nullptr;
    }
    auto e = std::make_unique<Excerpt>();
    const dataset::AslReader reader = dataset::AslReader::open(dir);
    const calib::ImportedCameras cams =
        calib::import_kalibr_camchain(std::string(dir) + "/camchain-imucam.yaml");
    e->intrinsics = cams.cameras.at(0).intrinsics;
    e->T_b_c = cams.cameras.at(0).T_c_v.inverse().matrix();
    e->timeshift_ns = std::llround(cams.cameras.at(0).timeshift_cam_imu_s * 1e9);
    const auto& entries = reader.camera(0).images;
    for (size_t k = 0; k < std::min(kSimFrames, entries.size()); ++k) {
      e->entries.push_back(entries[k]);
      e->images.push_back(reader.load_image(0, entries[k]));
    }
    const int64_t t_end = e->entries.back().t_ns + e->timeshift_ns + 10'000'000;
    for (const auto& s : reader.imu()) {
      if (s.t_ns <= t_end) e->imu.push_back(s);
    }
    return e;
  }();
  return data.get();
}

// Runs the filter over frames 0 .. count-1 (image(k) gives frame k; it is called outside the
// timed region) with the IMU samples up to each frame's time; counters: median, 99th percentile and
// maximum time per frame [ms] after the first two (initialisation), mean tracked features, the
// share of frames that ran the feature detection, features added per frame, update iterations.
template <typename ImageAt>
void run_frames(benchmark::State& state, const Excerpt& ex, size_t count, const VioOptions& options,
                ImageAt&& image) {
  std::vector<double> frame_ms;
  double tracked_sum = 0.0;
  double iterations_sum = 0.0;
  int added_sum = 0;
  int detection_frames = 0;
  int timed_frames = 0;
  for (auto _ : state) {
    VioFilter filter(options, ex.intrinsics);
    filter.set_extrinsics(Eigen::Quaterniond(Eigen::Matrix3d(ex.T_b_c.topLeftCorner<3, 3>())),
                          ex.T_b_c.topRightCorner<3, 1>());
    size_t next_imu = 0;
    for (size_t k = 0; k < count; ++k) {
      const int64_t t = ex.entries[k].t_ns + ex.timeshift_ns;
      const dataset::Mono8Image& im = image(k);
      const auto start = std::chrono::steady_clock::now();
      while (next_imu < ex.imu.size() && ex.imu[next_imu].t_ns <= t + 5'000'000) {
        const auto& s = ex.imu[next_imu++];
        filter.add_imu({s.t_ns, s.gyro_radps, s.accel_mps2});
      }
      const FrameReport rep =
          filter.add_image({t, im.width_px, im.height_px, im.stride_bytes, im.pixels.data()});
      const auto stop = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(filter.state().p_o_v_m.data());
      if (k >= 2) {  // after initialisation
        frame_ms.push_back(std::chrono::duration<double, std::milli>(stop - start).count());
        tracked_sum += rep.tracked;
        iterations_sum += rep.iterations;
        added_sum += rep.added;
        detection_frames += rep.detected ? 1 : 0;
        ++timed_frames;
      }
    }
  }
  std::sort(frame_ms.begin(), frame_ms.end());
  if (!frame_ms.empty()) {
    const double n = static_cast<double>(std::max(1, timed_frames));
    state.counters["median_ms"] = frame_ms[frame_ms.size() / 2];
    state.counters["p99_ms"] = frame_ms[std::min(frame_ms.size() - 1, frame_ms.size() * 99 / 100)];
    state.counters["max_ms"] = frame_ms.back();
    state.counters["features"] = tracked_sum / n;
    state.counters["detect_share"] = detection_frames / n;
    state.counters["added_per_frame"] = added_sum / n;
    state.counters["iterations"] = iterations_sum / n;
  }
  state.counters["frames"] = static_cast<double>(count);
  state.counters["width_px"] = ex.intrinsics.width_px;
  state.counters["height_px"] = ex.intrinsics.height_px;
}

void run_frames(benchmark::State& state, const Excerpt* ex, const VioOptions& options) {
  run_frames(state, *ex, ex->entries.size(), options,
             [ex](size_t k) -> const dataset::Mono8Image& { return ex->images[k]; });
}

void BM_VioEurocFrame(benchmark::State& state) {
  const Excerpt* ex = excerpt();
  if (ex == nullptr) {
    state.SkipWithError("../shared/data/euroc/V1_01_easy_micro absent");
    return;
  }
  run_frames(state, ex, VioOptions{});
}
BENCHMARK(BM_VioEurocFrame)->Unit(benchmark::kMillisecond);

void BM_VioEurocFrame640x480(benchmark::State& state) {
  const Excerpt* ex = excerpt_cropped();
  if (ex == nullptr) {
    state.SkipWithError("../shared/data/euroc/V1_01_easy_micro absent");
    return;
  }
  run_frames(state, ex, VioOptions{});
}
BENCHMARK(BM_VioEurocFrame640x480)->Unit(benchmark::kMillisecond);

void BM_VioSimFrame(benchmark::State& state) {
  const Excerpt* ex = simulated();
  if (ex == nullptr) {
    state.SkipWithError("KESTREL_VIO_BENCH_SIM unset or not an export (see the file comment)");
    return;
  }
  run_frames(state, ex, load_vio_options(KESTREL_SOURCE_DIR "/config/vio_indoor.yaml"));
}
BENCHMARK(BM_VioSimFrame)->Unit(benchmark::kMillisecond);

// A whole simulated flight ($KESTREL_VIO_BENCH_FLIGHT), every frame, images read from disk one at
// a time outside the timed region, with the parameter set $KESTREL_VIO_BENCH_FLIGHT_CONFIG
// (default config/vio_outdoor.yaml, the square's). The frames of a moving flight, where features
// leave the image and detection runs, unlike the excerpts above (see the file comment).
void BM_VioSimFlight(benchmark::State& state) {
  const char* dir = std::getenv("KESTREL_VIO_BENCH_FLIGHT");
  if (dir == nullptr || !std::filesystem::exists(std::string(dir) + "/camchain-imucam.yaml")) {
    state.SkipWithError("KESTREL_VIO_BENCH_FLIGHT unset or not an export (see the file comment)");
    return;
  }
  const char* config = std::getenv("KESTREL_VIO_BENCH_FLIGHT_CONFIG");
  const VioOptions options = load_vio_options(
      config != nullptr ? std::string(config) : KESTREL_SOURCE_DIR "/config/vio_outdoor.yaml");
  Excerpt ex;
  const dataset::AslReader reader = dataset::AslReader::open(dir);
  const calib::ImportedCameras cams =
      calib::import_kalibr_camchain(std::string(dir) + "/camchain-imucam.yaml");
  ex.intrinsics = cams.cameras.at(0).intrinsics;
  ex.T_b_c = cams.cameras.at(0).T_c_v.inverse().matrix();
  ex.timeshift_ns = std::llround(cams.cameras.at(0).timeshift_cam_imu_s * 1e9);
  ex.entries = reader.camera(0).images;
  ex.imu = reader.imu();
  dataset::Mono8Image current;
  run_frames(state, ex, ex.entries.size(), options,
             [&](size_t k) -> const dataset::Mono8Image& {
               current = reader.load_image(0, ex.entries[k]);
               return current;
             });
}
BENCHMARK(BM_VioSimFlight)->Unit(benchmark::kSecond)->Iterations(1);

void BM_PredictionStep(benchmark::State& state) {
  const int slots = 25;
  State x;
  x.landmarks.resize(slots);
  for (int i = 0; i < slots; ++i) {
    x.landmarks[i].active = true;
    x.landmarks[i].mu_c = Bearing::from_vector(Eigen::Vector3d(0.01 * i, -0.02 * i, 1.0));
    x.landmarks[i].rho_per_m = 0.5;
  }
  x.v_v_mps = Eigen::Vector3d(0.1, 0.2, -0.1);
  Eigen::MatrixXd P = 1e-2 * Eigen::MatrixXd::Identity(x.dim(), x.dim());
  const ImuReading m{Eigen::Vector3d(0.1, -0.2, 0.05), Eigen::Vector3d(0.1, 0.2, 9.8)};
  const ProcessNoise q;
  PredictionJacobian F;
  for (auto _ : state) {
    const State next = predict(x, m, 0.005, 9.81, &F);
    propagate_covariance(x, F, q, 0.005, false, &P);
    benchmark::DoNotOptimize(next.p_o_v_m.data());
    benchmark::DoNotOptimize(P.data());
  }
}
BENCHMARK(BM_PredictionStep)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace kestrel::vio
