// `zone_stop`: the task's nominal path, slowed or stopped by a laser
// scanner's zones about the base (ZoneParams).
#include "controllers.hpp"

namespace dangerfield::controllers {
namespace {

class ZoneStopController : public PathController {
 public:
  const char* name() const noexcept override { return "zone_stop"; }
  bool uses_ssm_monitor() const noexcept override { return false; }
  Zone zone() const noexcept override { return zone_; }

 protected:
  // Stopped in the protective zone, the tool at the reduced speed in the warning one.
  double scale(MotionStep& s, const RobotData& data, const VecX& qd) noexcept override {
    if (s.in.obstacles.empty()) {
      zone_ = Zone::kClear;
      return 1.0;
    }
    const ZoneParams& zp = s.params.zone;
    zone_ = next_zone(zp, zone_, distance_from_base_axis(s.in.obstacles, s.obstacle_info));
    if (zone_ == Zone::kProtective) return 0.0;
    if (zone_ == Zone::kClear) return 1.0;
    const double tool_speed = (data.tool_jacobian.topRows<3>() * qd).norm();
    return tool_speed > zp.reduced_speed ? zp.reduced_speed / tool_speed : 1.0;
  }

 private:
  Zone zone_ = Zone::kClear;
};

}  // namespace

std::unique_ptr<MotionController> make_zone_stop() {
  return std::make_unique<ZoneStopController>();
}

}  // namespace dangerfield::controllers
