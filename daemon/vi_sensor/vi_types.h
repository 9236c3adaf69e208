// The VI sensor's output into the estimator: synchronised images and IMU samples in ONE clock
// domain (the host / estimator clock, see vi_driver.h), through bounded in-process queues.
//
// Queue policy: drop-oldest with a counter. The producer (the driver, fed by the device) cannot be
// slowed down by the estimator without losing device data anyway, and a VIO wants the newest
// image, not an old one; the IMU queue is sized for seconds of samples so that it drops only when
// the estimator has stalled. Thread-safe: the driver runs in kestreld's loop, the estimator may
// consume from another thread (pop_wait).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>

#include <Eigen/Core>

#include "common/vi/raw_stream.h"

namespace kestrel::vi_sensor {

/// One camera frame with the instant it shows: the device's stamp (the ZR300's: the exposure start)
/// plus the calibration's timeshift_cam_imu (Kalibr: t_imu = t_cam + shift).
struct SyncedImage {
  int64_t t_ns = 0;      // that instant on the host / estimator clock
  int64_t t_imu_ns = 0;  // the same instant on the VI sensor's IMU clock (sync event + time shift)
  uint32_t seq = 0;      // the device's frame sequence number
  std::shared_ptr<const vi::RawImage> image;  // 8-bit mono pixels (shared: no copy per consumer)
};

/// One IMU sample at a gyroscope stamp, intrinsically corrected, in the VI-sensor IMU frame v.
struct ImuSample {
  int64_t t_ns = 0;      // host / estimator clock
  int64_t t_imu_ns = 0;  // the VI sensor's IMU clock (after the gyro stream delay)
  Eigen::Vector3d gyro_v_radps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_v_mps2 = Eigen::Vector3d::Zero();  // specific force, interpolated
};

/// A bounded FIFO; when full, push() drops the oldest item and counts it.
template <class T>
class BoundedQueue {
 public:
  explicit BoundedQueue(size_t capacity) : capacity_(capacity == 0 ? 1 : capacity) {}

  /// Returns false when an old item was dropped to make room.
  bool push(T item) {
    bool dropped = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (items_.size() >= capacity_) {
        items_.pop_front();
        ++dropped_;
        dropped = true;
      }
      items_.push_back(std::move(item));
      ++pushed_;
    }
    ready_.notify_one();
    return !dropped;
  }

  std::optional<T> try_pop() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (items_.empty()) return std::nullopt;
    T item = std::move(items_.front());
    items_.pop_front();
    return item;
  }

  /// Waits up to `timeout` for an item.
  std::optional<T> pop_wait(std::chrono::nanoseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!ready_.wait_for(lock, timeout, [&] { return !items_.empty(); })) return std::nullopt;
    T item = std::move(items_.front());
    items_.pop_front();
    return item;
  }

  /// The stamp of the oldest item, if any (T must have t_ns).
  std::optional<int64_t> front_t_ns() const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (items_.empty()) return std::nullopt;
    return items_.front().t_ns;
  }

  size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return items_.size();
  }
  size_t capacity() const { return capacity_; }
  uint64_t dropped() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return dropped_;
  }
  uint64_t pushed() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return pushed_;
  }

 private:
  const size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<T> items_;
  uint64_t dropped_ = 0;
  uint64_t pushed_ = 0;
};

/// The estimator's input path: the driver and the dataset replay both write here.
struct EstimatorInput {
  static constexpr size_t kDefaultImageCapacity = 8;   // ~0.27 s at 30 fps
  static constexpr size_t kDefaultImuCapacity = 2000;  // 10 s at 200 Hz
  explicit EstimatorInput(size_t image_capacity = kDefaultImageCapacity,
                          size_t imu_capacity = kDefaultImuCapacity)
      : images(image_capacity), imu(imu_capacity) {}
  BoundedQueue<SyncedImage> images;
  BoundedQueue<ImuSample> imu;
};

}  // namespace kestrel::vi_sensor
