// The Python module `dangerfield` (its compiled part, dangerfield._dangerfield):
// robots, obstacles and the field; the generator and the supervisor; the
// simulator and the campaigns. numpy arrays in and out, float64, C order.
#include "common.hpp"
#include "dangerfield/io/resources.hpp"

PYBIND11_MODULE(_dangerfield, m) {
  namespace py = pybind11;
  m.doc() =
      "The danger field, the sensor-based trajectory generator and its simulator "
      "(docs/python.md). Units: m, rad, s, N.";
  dangerfield::python::register_errors(m);
  dangerfield::python::bind_robot(m);
  dangerfield::python::bind_obstacles(m);
  dangerfield::python::bind_field(m);
  dangerfield::python::bind_control(m);
  dangerfield::python::bind_sim(m);
  m.def("_set_data_dir", &dangerfield::io::set_data_dir_fallback, py::arg("dir"),
        "Where the shipped robots and scenarios are when $DANGERFIELD_DATA_DIR is not set.");
  m.def("data_dir", &dangerfield::io::data_dir,
        "The data directory in use (robots/, scenarios/, campaigns/).");
}
