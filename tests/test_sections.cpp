// The installed section readers (dangerfield/io/sections.hpp): what a
// scenario file's reader reads, from text, with its messages.
#include <gtest/gtest.h>

#include <string>

#include "dangerfield/io/config_error.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/io/sections.hpp"
#include "dangerfield/sim/simulator.hpp"
#include "test_util.hpp"

namespace dangerfield::io {
namespace {

const RobotModel& irb140() {
  static const RobotModel model = load_robot("irb140");
  return model;
}

// The ConfigError of f(), or a failure.
template <class F>
ConfigError error_of(F&& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "no error";
  return ConfigError("", 0, "", "");
}

TEST(Sections, ReadAScenarioFilesControlAsItsReaderDoes) {
  const std::string file = std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/machine_tending.yaml";
  const std::string text = testing::read_file(file);
  const ControlSections c = read_control_sections(text, file, irb140());
  const sim::Scenario sc = sim::load_scenario(file);
  EXPECT_EQ(c.generator.period_s, sc.generator.period_s);
  EXPECT_EQ(c.generator.gains.k_p, sc.generator.gains.k_p);
  EXPECT_EQ(c.generator.field.k1, sc.generator.field.k1);
  EXPECT_EQ(c.generator.ssm.human_speed, sc.generator.ssm.human_speed);
  EXPECT_EQ(c.supervisor.df_sup, sc.supervisor.df_sup);
  EXPECT_EQ(c.supervisor.df_inf, sc.supervisor.df_inf);
  EXPECT_EQ(c.supervisor.controller, sc.supervisor.controller);
  EXPECT_EQ(c.task.cycles, sc.task.cycles);
  ASSERT_EQ(c.task.waypoints.size(), sc.task.waypoints.size());
  for (std::size_t k = 0; k < c.task.waypoints.size(); ++k) {
    EXPECT_EQ(c.task.waypoints[k].name, sc.task.waypoints[k].name);
    EXPECT_EQ(c.task.waypoints[k].q, sc.task.waypoints[k].q);
    EXPECT_EQ(c.task.waypoints[k].dwell_s, sc.task.waypoints[k].dwell_s);
  }
  // The mapping's other keys are the caller's; the control's own are checked.
  const ConfigError e = error_of([&] {
    (void)read_control_sections("my_key: 3\nsupervisor: {df_sup: 42, df_inf: 30}\n", "mine.yaml",
                                irb140());
  });
  EXPECT_EQ(e.file(), "mine.yaml");
  EXPECT_EQ(e.key(), "task");
}

TEST(Sections, EachSectionAloneWithItsDefaultsAndItsChecks) {
  const SsmParams ssm = read_ssm_section("human_speed: 2.0\nreaction_s: 0.05\n", "ssm.yaml");
  EXPECT_EQ(ssm.human_speed, 2.0);
  EXPECT_EQ(ssm.reaction_s, 0.05);
  EXPECT_EQ(ssm.stop_delay_s, SsmParams{}.stop_delay_s);  // the default kept
  const GeneratorParams g = read_generator_section("k_p: 3.5\n", "g.yaml");
  EXPECT_EQ(g.gains.k_p, 3.5);
  EXPECT_EQ(g.gains.k_d, GeneratorParams{}.gains.k_d);
  FieldParams base;
  base.k1 = 2.0;
  EXPECT_EQ(read_field_section("lambda1: 0.5\n", "f.yaml", base).k1, 2.0);
  const SupervisorParams s = read_supervisor_section("df_sup: 40\ndf_inf: 25\n", "s.yaml");
  EXPECT_EQ(s.df_sup, 40.0);
  const Task t = read_task_section(
      "cycles: 2\nwaypoints:\n  - {name: a, q_deg: [0, 20, -10, 0, 70, 0]}\n"
      "  - {name: b, q_deg: [30, 20, -10, 0, 70, 0], dwell_s: 0.5}\n",
      "t.yaml", irb140());
  ASSERT_EQ(t.waypoints.size(), 2u);
  EXPECT_EQ(t.cycles, 2);
  EXPECT_NEAR(t.waypoints[1].q[0], 30.0 * M_PI / 180.0, 1e-15);
  EXPECT_EQ(t.waypoints[1].dwell_s, 0.5);

  // Unknown keys, wrong types, out of range, missing: file, line and key.
  const ConfigError unknown =
      error_of([] { (void)read_ssm_section("\nhuman_sped: 2\n", "ssm.yaml"); });
  EXPECT_EQ(unknown.file(), "ssm.yaml");
  EXPECT_EQ(unknown.line(), 2);
  EXPECT_EQ(unknown.key(), "human_sped");
  const ConfigError type = error_of([] { (void)read_generator_section("k_p: fast\n", "g.yaml"); });
  EXPECT_EQ(type.key(), "k_p");
  const ConfigError range =
      error_of([] { (void)read_ssm_section("human_speed: -1\n", "ssm.yaml"); });
  EXPECT_NE(std::string(range.what()).find("human_speed"), std::string::npos) << range.what();
  const ConfigError missing =
      error_of([] { (void)read_supervisor_section("df_inf: 25\n", "s.yaml"); });
  EXPECT_EQ(missing.key(), "df_sup");
  const ConfigError limit = error_of([] {
    (void)read_task_section("waypoints:\n  - {name: a, q_deg: [0, 200, 0, 0, 0, 0]}\n", "t.yaml",
                            irb140());
  });
  EXPECT_NE(std::string(limit.what()).find("outside its limits"), std::string::npos)
      << limit.what();
}

}  // namespace
}  // namespace dangerfield::io
