// Synthetic images for the VIO tests: a textured plane seen through a camera model, rendered by
// intersecting each pixel's ray (unprojected once per camera) with the plane. The texture is the
// bilinear interpolation of a seeded random grid (cell size kCell_m), so it has corners for FAST
// and gradients for the photometric alignment.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/camera/camera_model.h"
#include "common/camera/camera_params.h"

namespace kestrel::vio::test {

inline camera::CameraIntrinsics small_radtan_camera() {
  camera::CameraIntrinsics c;
  c.model = camera::DistortionModel::kRadtan;
  c.width_px = 320;
  c.height_px = 240;
  c.fx_px = 200.0;
  c.fy_px = 201.0;
  c.cx_px = 161.0;
  c.cy_px = 119.5;
  c.distortion = {-0.05, 0.01, 1e-4, -2e-4};
  return c;
}

// The plane z_o = 0 with a texture, seen by a camera at T_o_c.
class TexturedPlane {
 public:
  static constexpr double kCell_m = 0.02;
  static constexpr int kGrid = 400;  // cells per side, centred on the origin (8 m)

  // periodic: the texture repeats every kGrid - 1 cells (7.98 m) instead of ending at +-4 m (its
  // border cells stretched), for flights longer than the tile.
  explicit TexturedPlane(uint32_t seed, bool periodic = false)
      : periodic_(periodic), values_(kGrid * kGrid) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(20.0, 235.0);
    for (double& v : values_) v = u(rng);
  }

  double intensity(double x_m, double y_m) const {
    double gx = x_m / kCell_m + kGrid / 2.0;
    double gy = y_m / kCell_m + kGrid / 2.0;
    if (periodic_) {
      constexpr double kPeriod = kGrid - 1.0;
      gx -= kPeriod * std::floor(gx / kPeriod);
      gy -= kPeriod * std::floor(gy / kPeriod);
    }
    const int ix = std::clamp(static_cast<int>(std::floor(gx)), 0, kGrid - 2);
    const int iy = std::clamp(static_cast<int>(std::floor(gy)), 0, kGrid - 2);
    const double ax = std::clamp(gx - ix, 0.0, 1.0), ay = std::clamp(gy - iy, 0.0, 1.0);
    auto at = [&](int x, int y) { return values_[static_cast<size_t>(y) * kGrid + x]; };
    const double top = at(ix, iy) + ax * (at(ix + 1, iy) - at(ix, iy));
    const double bottom = at(ix, iy + 1) + ax * (at(ix + 1, iy + 1) - at(ix, iy + 1));
    return top + ay * (bottom - top);
  }

 private:
  bool periodic_;
  std::vector<double> values_;
};

class Renderer {
 public:
  explicit Renderer(const camera::CameraIntrinsics& cam) : cam_(cam) {
    rays_.resize(static_cast<size_t>(cam.width_px) * cam.height_px);
    for (int y = 0; y < cam.height_px; ++y) {
      for (int x = 0; x < cam.width_px; ++x) {
        Eigen::Vector3d b;
        if (!camera::unproject(cam, Eigen::Vector2d(x, y), &b)) b = Eigen::Vector3d::UnitZ();
        rays_[static_cast<size_t>(y) * cam.width_px + x] = b;
      }
    }
  }

  // 8-bit image of the plane z_o = 0 from a camera at (q_o_c, p_o_c) (the camera above it).
  std::vector<uint8_t> render(const TexturedPlane& plane, const Eigen::Quaterniond& q_o_c,
                              const Eigen::Vector3d& p_o_c) const {
    std::vector<uint8_t> img(rays_.size(), 0);
    const Eigen::Matrix3d R = q_o_c.toRotationMatrix();
    for (size_t k = 0; k < rays_.size(); ++k) {
      const Eigen::Vector3d d = R * rays_[k];
      if (d.z() >= -1e-6) continue;
      const double t = -p_o_c.z() / d.z();
      const Eigen::Vector3d p = p_o_c + t * d;
      img[k] =
          static_cast<uint8_t>(std::lround(std::clamp(plane.intensity(p.x(), p.y()), 0.0, 255.0)));
    }
    return img;
  }

  const camera::CameraIntrinsics& camera() const { return cam_; }

 private:
  camera::CameraIntrinsics cam_;
  std::vector<Eigen::Vector3d> rays_;
};

}  // namespace kestrel::vio::test
