#include "dangerfield/io/sections.hpp"

#include "io/control_yaml.hpp"
#include "io/yaml_map.hpp"

namespace dangerfield::io {

namespace {

YamlMap mapping(const std::string& text, const std::string& file) {
  return YamlMap(file, load_yaml_text(text, file), "");
}

}  // namespace

ControlSections read_control_sections(const std::string& text, const std::string& file,
                                      const RobotModel& model) {
  ControlSections c;
  YamlMap root = mapping(text, file);
  read_control(root, model, c.generator, c.supervisor, c.task);
  validated(root, [&] { c.generator.validate(); });
  return c;
}

GeneratorParams read_generator_section(const std::string& text, const std::string& file,
                                       GeneratorParams p) {
  read_generator(mapping(text, file), p);  // validates p at the section's keys
  return p;
}

FieldParams read_field_section(const std::string& text, const std::string& file, FieldParams f) {
  read_field(mapping(text, file), f);  // validates f at the section's keys
  return f;
}

SsmParams read_ssm_section(const std::string& text, const std::string& file, SsmParams p) {
  read_ssm(mapping(text, file), p);
  return p;
}

SupervisorParams read_supervisor_section(const std::string& text, const std::string& file,
                                         SupervisorParams s) {
  read_supervisor(mapping(text, file), s);  // validates s at the section's keys
  return s;
}

Task read_task_section(const std::string& text, const std::string& file, const RobotModel& model) {
  Task task;
  read_task(mapping(text, file), model, task);
  return task;
}

}  // namespace dangerfield::io
