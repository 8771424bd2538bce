// The cell's loop from an install, without the simulator: a cell file read
// and run to its task's end on a virtual clock against a robot link of our own (a
// perfect servo answering at once).
#include <atomic>
#include <cstdio>
#include <memory>

#include "dangerfield/cell/cell.hpp"
#include "dangerfield/cell/robot_link.hpp"

namespace {

class Servo final : public dangerfield::cell::RobotLink {
 public:
  Servo(const dangerfield::VecX& q0, double& clock) : q_(q0), clock_(clock) {}
  bool receive(dangerfield::cell::RobotState& out, double, double) noexcept override {
    clock_ += 0.004;
    out.seqno = ++seqno_;
    out.joints = static_cast<int>(q_.size());
    for (int k = 0; k < out.joints; ++k) out.q_rad[static_cast<std::size_t>(k)] = q_[k];
    out.may_move = true;
    out.new_session = seqno_ == 1;
    return true;
  }
  bool reply(const Eigen::Ref<const dangerfield::VecX>& q) noexcept override {
    q_ = q;
    return true;
  }
  long malformed() const noexcept override { return 0; }
  std::uint16_t port() const noexcept override { return 0; }
  void report(dangerfield::cell::RunStats&) const override {}

 private:
  dangerfield::VecX q_;
  double& clock_;
  std::uint32_t seqno_ = 0;
};

}  // namespace

int main() {
  using namespace dangerfield;
  const std::string robot = std::string(DATA_DIR) + "/robots/irb140/irb140.yaml";
  const cell::CellConfig config = cell::parse_cell_config(
      "robot: " + robot +
          "\nperiod_s: 0.004\nduration_s: 2\negm: {bind: 127.0.0.1:0, allowed: [127.0.0.1]}\n"
          "supervisor: {df_sup: 42, df_inf: 30}\n"
          "task:\n  waypoints:\n    - {name: a, q_deg: [0, 20, -10, 0, 70, 0]}\n"
          "    - {name: b, q_deg: [30, 20, -10, 0, 70, 0]}\n",
      "inline_cell.yaml");
  double clock = 0.0;
  VecX q0(6);
  q0 << 0.0, 0.349, -0.175, 0.0, 1.222, 0.0;
  cell::CellRunner runner(config, std::make_unique<Servo>(q0, clock));
  cell::CellHooks hooks;
  hooks.clock = [&clock] { return clock; };
  const std::atomic<bool> stop{false};
  const cell::RunStats stats = runner.run(stop, hooks);
  std::printf("with_cell: %ld cycles, %d task cycles, %s after %.3f s\n", stats.cycles,
              stats.cycles_completed, to_string(stats.final_state), stats.duration_s);
  return stats.cycles_completed == 1 ? 0 : 1;
}
