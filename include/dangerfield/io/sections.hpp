// The control sections of scenario and cell files, for a file format of
// one's own: the same readers `dangerfield sim` and `run` use (the same keys,
// defaults, ranges and messages; docs/formats.md), from YAML text, with no
// YAML type in the interface. Setup only: they allocate and throw.
#pragma once

#include <string>

#include "dangerfield/generator.hpp"
#include "dangerfield/robot_model.hpp"
#include "dangerfield/ssm.hpp"
#include "dangerfield/supervisor.hpp"

namespace dangerfield::io {

/// What moves the arm, as a scenario or cell file gives it.
struct ControlSections {
  GeneratorParams generator;    ///< period_s, generator:, field:, ssm:
  SupervisorParams supervisor;  ///< supervisor:, controller:, zone:
  Task task;                    ///< task:
};

/// Reads the control keys of a mapping (`text`, a YAML document; `file`
/// names it in messages): period_s, generator, field, controller, ssm, zone,
/// supervisor and task (the last two required), for `model` (its dof for
/// the gains, its limits and kinematics for the waypoints). Other keys of
/// the mapping are the caller's: neither read nor refused. Throws
/// ConfigError naming the file, line and key of what is wrong.
ControlSections read_control_sections(const std::string& text, const std::string& file,
                                      const RobotModel& model);

/// One section from the text of its own mapping (what follows `generator:`,
/// and so on), over `defaults`; unknown keys are refused, the result is
/// checked (validate()). Throws ConfigError.
GeneratorParams read_generator_section(const std::string& text, const std::string& file,
                                       GeneratorParams defaults = {});
FieldParams read_field_section(const std::string& text, const std::string& file,
                               FieldParams defaults = {});
SsmParams read_ssm_section(const std::string& text, const std::string& file,
                           SsmParams defaults = {});
/// df_sup and df_inf are required, as in the files.
SupervisorParams read_supervisor_section(const std::string& text, const std::string& file,
                                         SupervisorParams defaults = {});
/// The waypoints of `model` (joint or Cartesian goals, inverse kinematics
/// for a pose with a branch), as the files' task: sections.
Task read_task_section(const std::string& text, const std::string& file, const RobotModel& model);

}  // namespace dangerfield::io
