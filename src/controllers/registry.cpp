// The controllers by name: each at its Controller's index. A fifth
// controller is its file and its line here (docs/architecture.md).
#include <array>
#include <string>
#include <string_view>

#include "controllers.hpp"
#include "dangerfield/error.hpp"

namespace dangerfield {
namespace {

constexpr std::array<ControllerEntry, 4> kRegistry{{
    {"danger_field", &controllers::make_danger_field},
    {"danger_field+ssm", &controllers::make_danger_field_ssm},
    {"ssm", &controllers::make_ssm},
    {"zone_stop", &controllers::make_zone_stop},
}};

constexpr bool named(Controller c, std::string_view name) {
  return std::string_view(kRegistry[static_cast<std::size_t>(c.index())].name) == name;
}
static_assert(named(Controller::kDangerField, "danger_field") &&
                  named(Controller::kDangerFieldSsm, "danger_field+ssm") &&
                  named(Controller::kSsm, "ssm") && named(Controller::kZoneStop, "zone_stop"),
              "Controller's constants name their registry entries");

const ControllerEntry& entry(Controller c) {
  if (c.index() < 0 || static_cast<std::size_t>(c.index()) >= kRegistry.size())
    throw Error("controller", "an index of the registry, 0 to " +
                                  std::to_string(kRegistry.size() - 1) + ", not " +
                                  std::to_string(c.index()));
  return kRegistry[static_cast<std::size_t>(c.index())];
}

}  // namespace

std::span<const ControllerEntry> controller_registry() noexcept { return kRegistry; }

std::unique_ptr<MotionController> make_motion_controller(Controller c, const RobotModel& model) {
  std::unique_ptr<MotionController> controller = entry(c).make();
  controller->setup(model);
  return controller;
}

const MotionController& motion_controller(Controller c) {
  static const auto shared = [] {
    std::array<std::unique_ptr<MotionController>, kRegistry.size()> all;
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = kRegistry[i].make();
    return all;
  }();
  (void)entry(c);  // in range
  return *shared[static_cast<std::size_t>(c.index())];
}

}  // namespace dangerfield
