// What the bindings share: numpy arrays checked by shape and dtype, the
// Python objects that hold the library's (robots, meshes, obstacles), and
// Python mappings read by the library's own YAML readers.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

#include "dangerfield/obstacle.hpp"
#include "dangerfield/robot_model.hpp"
#include "io/yaml_map.hpp"

namespace dangerfield::python {

namespace py = pybind11;
/// What the bindings take and give: float64, C order.
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// `obj` as a float64 C-contiguous array of `shape` (-1: any size): the same
/// array without a copy if it is one, else converted (lists, other number
/// dtypes). A ValueError naming `name`, the expected and the given shape or
/// dtype otherwise.
Array as_array(py::handle obj, const char* name, std::initializer_list<py::ssize_t> shape);
/// A vector of size n (an Eigen map would do for const input; this is for storage).
VecX as_vec(py::handle obj, const char* name, py::ssize_t n);
Vec3 as_vec3(py::handle obj, const char* name);
/// A new float64 array of `shape`, C order.
Array new_array(std::initializer_list<py::ssize_t> shape);
Array zeros(py::ssize_t n);
/// A dict of eval's JSON as JSON text: numpy arrays and numbers as lists and
/// numbers; NaN or Inf a ValueError naming `source`, another value a TypeError.
std::string json_text(py::handle value, const std::string& source);
/// A Python int in [lo, hi], or ValueError "name: expected lo to hi_text".
int int_in(const py::int_& value, const char* name, int lo, int hi, const char* hi_text);
/// The array made read-only (a cached result a caller must not change), returned.
py::array read_only(py::array a);
Array to_array(const VecX& v);
Array to_array(const Vec3& v);
/// A 4x4 homogeneous matrix.
Array to_array(const Eigen::Isometry3d& pose);
Eigen::Isometry3d as_pose(py::handle obj, const char* name);

/// A robot model shared by everything built from it (a field keeps its
/// robot alive).
struct Robot {
  std::shared_ptr<const RobotModel> model;
  std::string source;  ///< The name or file it was loaded from.
};

/// An obstacle with the mesh it points to kept alive.
struct PyObstacle {
  Obstacle value;
  std::shared_ptr<const TriangleMesh> mesh;
};

/// A list of obstacles (PyObstacle or Mesh objects) as the library's
/// primitives, the meshes they need held by `keep`. A TypeError naming
/// `name` and the index of anything else.
void read_obstacles(py::handle list, const char* name, std::vector<Obstacle>& out,
                    std::vector<std::shared_ptr<const TriangleMesh>>* keep = nullptr);

/// A Python mapping (or None: empty) as YAML text, for the library's readers:
/// str keys, numbers, bools, str, None, lists, tuples and arrays. A TypeError
/// naming the key path of anything else.
std::string yaml_text(py::handle mapping, const char* name);
/// The same parsed: the root mapping of `source` (messages name it).
io::YamlMap yaml_map(py::handle mapping, const std::string& source);

/// Registers dangerfield.Error (a ValueError) and dangerfield.ConfigError
/// with file, line, key, expected, context as attributes.
void register_errors(py::module_& m);

void bind_robot(py::module_& m);      // robots and their kinematics
void bind_obstacles(py::module_& m);  // primitives, eval's obstacle dicts, meshes
void bind_field(py::module_& m);      // clouds, the danger field, eval
void bind_control(py::module_& m);    // the generator and the supervisor
void bind_sim(py::module_& m);        // scenarios, the simulator, campaigns

}  // namespace dangerfield::python
