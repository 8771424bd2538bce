#include "dangerfield/cell/joint_filter.hpp"

#include <algorithm>
#include <cmath>

namespace dangerfield::cell {

MeasuredJointFilter::MeasuredJointFilter(const RobotModel& model, double period_s,
                                         double tolerance_rad, int max_consecutive_invalid)
    : model_(&model),
      period_s_(period_s),
      tolerance_rad_(tolerance_rad),
      max_bad_(max_consecutive_invalid),
      lower_(model.lower_limits()),
      upper_(model.upper_limits()),
      v_max_(model.velocity_limits()),
      q_last_ok_(VecX::Zero(model.dof())) {}

void MeasuredJointFilter::note_malformed(long total) noexcept {
  bad_in_a_row_ += static_cast<int>(total - last_malformed_);
  last_malformed_ = total;
}

MeasuredJointFilter::Verdict MeasuredJointFilter::check(const RobotState& s,
                                                        Eigen::Ref<VecX> q) noexcept {
  const int n = model_->dof();
  // Within a session, against the last plausible state; a new one starts afresh.
  if (s.new_session) have_ok_ = false;
  const double since =
      static_cast<double>(static_cast<std::int32_t>(s.seqno - last_ok_seqno_)) * period_s_;
  bool ok = s.joints == n;
  for (int k = 0; k < n && ok; ++k) {
    q[k] = s.q_rad[static_cast<std::size_t>(k)];
    ok = q[k] >= lower_[k] - tolerance_rad_ && q[k] <= upper_[k] + tolerance_rad_ &&
         (!have_ok_ || std::abs(q[k] - q_last_ok_[k]) <=
                           2.0 * v_max_[k] * std::max(since, period_s_) + tolerance_rad_);
  }
  if (ok) {
    q_last_ok_ = q;
    last_ok_seqno_ = s.seqno;
    have_ok_ = true;
  } else {
    ++rejected_;
    ++bad_in_a_row_;
  }
  const Verdict v{ok, bad_in_a_row_ >= max_bad_};
  if (ok) bad_in_a_row_ = 0;
  return v;
}

}  // namespace dangerfield::cell
