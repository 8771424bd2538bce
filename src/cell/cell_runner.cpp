// CellRunner: the devices of a cell (the robot's link, by the cell file's
// protocol or the caller's; the F/T client; the tracker's thread) and the
// loop over CycleLoop::cycle() (cycle_loop.hpp). The cycle log is written by
// its own thread (recorder.hpp).
#include <memory>
#include <optional>
#include <stdexcept>

#include "cycle_loop.hpp"
#include "dangerfield/cell/cell.hpp"
#include "dangerfield/cell/robot_link.hpp"
#include "person_feed.hpp"

namespace dangerfield::cell {

using Clock = CycleLoop::Clock;

struct CellRunner::Impl {
  CellConfig config;
  std::shared_ptr<const RobotModel> model;
  Clock::time_point t0 = Clock::now();
  std::unique_ptr<RobotLink> robot;
  std::optional<drivers::NetFtClient> ft;
  std::unique_ptr<PersonFeed> person;
  std::string log_path;

  Impl(const CellConfig& c, std::unique_ptr<RobotLink> link, const std::string& log)
      : config(c), model(c.model), robot(std::move(link)), log_path(log) {
    if (model == nullptr)
      throw std::invalid_argument("CellRunner: no robot model (the cell file was not read)");
    if (robot == nullptr) throw std::invalid_argument("CellRunner: no robot link");
    if (c.force) {
      c.force->netft.calibration.validate();
      ft.emplace(c.force->netft);
    }
    if (c.tracker) person = std::make_unique<PersonFeed>(*c.tracker, t0);
  }
};

CellRunner::CellRunner(const CellConfig& config, const std::string& log_path)
    : CellRunner(config, open_robot_link(config), log_path) {}
CellRunner::CellRunner(const CellConfig& config, std::unique_ptr<RobotLink> robot,
                       const std::string& log_path)
    : impl_(std::make_unique<Impl>(config, std::move(robot), log_path)) {}
CellRunner::~CellRunner() = default;

std::uint16_t CellRunner::robot_port() const noexcept { return impl_->robot->port(); }
std::uint16_t CellRunner::tracker_port() const noexcept {
  return impl_->person ? impl_->person->port() : 0;
}
std::uint16_t CellRunner::force_port() const noexcept { return impl_->ft ? impl_->ft->port() : 0; }

RunStats CellRunner::run(const std::atomic<bool>& stop, const CellHooks& hooks) {
  Impl& m = *impl_;
  // Setup: everything the cycle touches is allocated here.
  CycleLoop loop(m.config, *m.model, *m.robot, m.ft ? &*m.ft : nullptr, m.person.get(),
                 robot_checks(m.config), m.log_path, hooks, m.t0);
  while (loop.cycle(stop)) {
  }
  return loop.finish();
}

}  // namespace dangerfield::cell
