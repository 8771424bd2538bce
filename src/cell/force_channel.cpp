#include "dangerfield/cell/force_channel.hpp"

namespace dangerfield::cell {

ForceChannel::ForceChannel(const ForceSensorConfig& config)
    : config_(&config), tool_point_(config.sensor_in_tool.inverse().translation()) {}

void ForceChannel::add_record(const drivers::Wrench& w, double received_s) noexcept {
  if (w.head<3>().norm() <= config_->max_force_n && w.tail<3>().norm() <= config_->max_torque_nm) {
    good_ = w;
    good_t_ = received_s;
    ++good_readings_;
    bad_at_good_ = bad_records();
  } else {
    ++out_of_range_;
  }
}

bool ForceChannel::bias_sample(double t, bool robot_ok) noexcept {
  // From the first reading on, one sample per new reading.
  if (good_readings_ != bias_seen_ && robot_ok) {
    bias_seen_ = good_readings_;
    if (bias_start_ < 0.0) bias_start_ = t;
    bias_sum_ += good_;
    ++bias_samples_;
  }
  return bias_start_ >= 0.0 && t - bias_start_ >= config_->bias_s;
}

bool ForceChannel::start_timed_out(double t, double first_message_t) const noexcept {
  return bias_start_ < 0.0 && t - first_message_t > config_->start_timeout_s;
}

void ForceChannel::finish_bias(const Eigen::Matrix3d& sensor_rotation) noexcept {
  offset_ = drivers::sensor_offset(bias_sum_ / bias_samples_, config_->tool, sensor_rotation);
  biasing_ = false;
}

bool ForceChannel::stale(double t) const noexcept {
  return !fresh(t) && bad_records() - bad_at_good_ < kBadRecords;
}

Vec6 ForceChannel::external_wrench(const Eigen::Matrix3d& sensor_rotation) const noexcept {
  return drivers::external_wrench(good_, offset_, config_->tool, sensor_rotation, tool_point_);
}

}  // namespace dangerfield::cell
