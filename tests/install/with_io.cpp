// The core and the file formats: a shipped robot from the install's data.
#include <cstdio>

#include "dangerfield/danger_field.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/io/sections.hpp"

int main() {
  using namespace dangerfield;
  // The package names its data directory (dangerfield_DATA_DIR).
  const std::string yaml = std::string(DATA_DIR) + "/robots/irb140/irb140.yaml";
  const RobotModel model = io::load_robot(yaml);
  RobotData data(model);
  forward_kinematics(model, data, VecX::Zero(model.dof()));
  compute_link_jacobians(model, data);
  const DangerField field(model, FieldParams{}, 1);
  FieldResult out = field.make_result();
  const std::vector<Obstacle> head{Sphere{Vec3(0.8, 0.2, 1.2), 0.1}};
  if (field.evaluate(data, VecX::Zero(model.dof()), head, out) != FieldStatus::kOk) return 1;
  // A section of a scenario file, read by the installed reader.
  const SsmParams ssm = io::read_ssm_section("human_speed: 2.0\n", "inline.yaml");
  if (ssm.human_speed != 2.0) return 1;
  std::printf("with_io: %s (%d joints) from %s, SDF %.6f\n", model.name().c_str(), model.dof(),
              yaml.c_str(), out.sdf);
  return 0;
}
