// The 3-D replay of a simulation: `dangerfield sim` writes DIR/replay.html,
// one self-contained page (the viewer of viewer/, three.js included, and the
// run's data) that works offline, opened from disk.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "dangerfield/sim/simulator.hpp"

namespace dangerfield::sim {

/// What the replay keeps of a run: frames at frame_dt_s, and a horizontal
/// slice of the danger field (SDF + DDF of the arm where it is) at
/// slice_dt_s on an nx x ny grid.
struct ReplayParams {
  double frame_dt_s = 0.04;  ///< 25 frames per second.
  double slice_dt_s = 0.25;
  double slice_z_m = 1.0;  ///< Height of the slice: a standing person's chest.
  double slice_x0 = -1.8, slice_x1 = 1.8, slice_y0 = -1.8, slice_y1 = 1.8;  ///< (m)
  int slice_nx = 48, slice_ny = 48;
  /// The slice's colours: log scale from df_min (transparent) to df_max;
  /// 0: 0.15 DF_inf and 2 DF_sup of the scenario.
  double slice_df_min = 0.0, slice_df_max = 0.0;
  /// The page's size whatever the run's length: at max_frames frames
  /// (max_slices slices) every other one is dropped and the interval
  /// doubles, so a long run is kept whole at a lower rate. Even, >= 2.
  std::size_t max_frames = 65536;  ///< 44 min at 25 frames/s, about 10 MB.
  std::size_t max_slices = 4096;   ///< 17 min at 4 slices/s, 9.4 MB at 48 x 48.
};

/// Collects the replay from CycleView observations (run_scenario's
/// on_cycle), then writes the page; its memory is bounded (ReplayParams).
class ReplayRecorder {
 public:
  /// Throws dangerfield::Error for max_frames or max_slices odd or < 2.
  ReplayRecorder(const RobotModel& model, const Scenario& scenario, ReplayParams params = {});
  void observe(const CycleView& cycle);
  std::size_t frames() const noexcept { return t_.size(); }
  std::size_t slices() const noexcept { return slice_count_; }
  double frame_dt_s() const noexcept { return p_.frame_dt_s; }
  double slice_dt_s() const noexcept { return p_.slice_dt_s; }
  /// Writes the page: the viewer template (built from viewer/ at build time)
  /// with the run's data in place of its marker. Throws std::runtime_error
  /// naming the file for a missing or malformed template or a failed write.
  void write_html(const std::string& path, const std::string& template_path,
                  const SimSummary& summary) const;

 private:
  const RobotModel& model_;
  const Scenario& scenario_;
  void drop_odd_frames();
  void drop_odd_slices();

  ReplayParams p_;
  DangerField field_;
  RobotData data_;
  double next_frame_t_ = 0.0, next_slice_t_ = 0.0;
  std::vector<float> t_, df_;
  std::vector<std::int16_t> links_mm_, person_mm_, ssm_mm_;
  std::vector<std::uint8_t> person_valid_, state_, waypoint_, share_, slices_, ssm_link_, ssm_s_;
  std::size_t slice_count_ = 0;
  std::size_t slots_ = 1;  // people drawn: a scenario's, or a recording's max_people
};

}  // namespace dangerfield::sim
