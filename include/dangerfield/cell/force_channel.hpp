// The wrist force sensor as the cell loop uses it (docs/drivers.md, fault
// policy): readings beyond the rated range are not used; at start the arm is
// held while bias_s of readings are averaged into the offset of the tool's
// weight; afterwards each cycle gets the person's wrench at the tool, or, when
// no usable reading is younger than max_age_s, "stale" (a silent sensor) or
// "unknown" (one that streams only bad records). No sockets: the loop feeds
// it the driver's records.
#pragma once

#include "dangerfield/cell/cell.hpp"

namespace dangerfield::cell {

class ForceChannel {
 public:
  explicit ForceChannel(const ForceSensorConfig& config);

  /// A new record of the sensor (its frame, SI) that arrived at received_s.
  /// Real-time safe.
  void add_record(const drivers::Wrench& w, double received_s) noexcept;
  /// The sensor's malformed and faulty records so far (the driver's counts),
  /// after each poll. Real-time safe.
  void note_bad_records(long total) noexcept { sensor_bad_ = total; }

  /// Bias: one robot message at t while the arm is held and plausible
  /// (robot_ok). True once bias_s of readings are in; then finish_bias().
  bool bias_sample(double t, bool robot_ok) noexcept;
  /// No reading at all yet, start_timeout_s after `first_message_t`.
  bool start_timed_out(double t, double first_message_t) const noexcept;
  /// The offset from the readings averaged, the sensor rotated by R (base frame).
  void finish_bias(const Eigen::Matrix3d& sensor_rotation) noexcept;
  bool biasing() const noexcept { return biasing_; }

  /// A usable reading younger than max_age_s at t.
  bool fresh(double t) const noexcept { return t - good_t_ <= config_->netft.max_age_s; }
  /// Without a fresh reading: stale (fewer than kBadRecords bad records since
  /// the last good one, a silent sensor) rather than unknown.
  bool stale(double t) const noexcept;
  /// The person's wrench at the tool point (base frame) from the newest usable
  /// reading, the sensor rotated by R. Real-time safe.
  Vec6 external_wrench(const Eigen::Matrix3d& sensor_rotation) const noexcept;

  long out_of_range() const noexcept { return out_of_range_; }
  static constexpr long kBadRecords = 3;

 private:
  long bad_records() const noexcept { return sensor_bad_ + out_of_range_; }
  const ForceSensorConfig* config_;
  Vec3 tool_point_;
  bool biasing_ = true;
  double bias_start_ = -1.0;
  int bias_samples_ = 0;
  long good_readings_ = 0, bias_seen_ = 0, out_of_range_ = 0, sensor_bad_ = 0, bad_at_good_ = 0;
  drivers::Wrench bias_sum_ = drivers::Wrench::Zero(), offset_ = drivers::Wrench::Zero();
  drivers::Wrench good_ = drivers::Wrench::Zero();
  double good_t_ = -std::numeric_limits<double>::infinity();
};

}  // namespace dangerfield::cell
