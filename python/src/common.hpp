// What the bindings share: numpy arrays checked by shape and dtype, the
// Python objects that hold the library's (robots, meshes, obstacles), and
// Python mappings read by the library's own YAML readers.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <initializer_list>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "dangerfield/obstacle.hpp"
#include "dangerfield/robot_model.hpp"
#include "io/yaml_map.hpp"

namespace dangerfield::python {

namespace py = pybind11;
/// What the bindings take and give: float64, C order.
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// An argument taken as any Python object and checked by the binding (as_array,
/// read_obstacles, yaml_text), named in signatures, docstrings and the type
/// stubs by `Tag::name` (PEP 484 text) rather than pybind11's `handle`.
template <typename Tag>
struct Typed : py::object {
  using py::object::object;
  Typed() = default;
  Typed(py::object o) : py::object(std::move(o)) {}  // NOLINT: as an object converts
  static bool check_(py::handle) { return true; }    // any object: the binding checks it
};
namespace tags {
#define DANGERFIELD_TYPE_TAG(tag, text)                        \
  struct tag {                                                 \
    static constexpr auto name = py::detail::const_name(text); \
  }
DANGERFIELD_TYPE_TAG(ArrayLike, "numpy.typing.ArrayLike");
DANGERFIELD_TYPE_TAG(OptionalArrayLike, "typing.Optional[numpy.typing.ArrayLike]");
DANGERFIELD_TYPE_TAG(Obstacles,
                     "typing.Optional[collections.abc.Sequence[typing.Union[Obstacle, Mesh]]]");
DANGERFIELD_TYPE_TAG(Config, "typing.Optional[collections.abc.Mapping[str, typing.Any]]");
DANGERFIELD_TYPE_TAG(Spec, "collections.abc.Mapping[str, typing.Any]");
DANGERFIELD_TYPE_TAG(
    ScenarioSource,
    "typing.Union[str, os.PathLike[str], collections.abc.Mapping[str, typing.Any]]");
DANGERFIELD_TYPE_TAG(Frame, "typing.Union[int, str]");
DANGERFIELD_TYPE_TAG(Cloud, "typing.Optional[typing.Union[PointCloud, numpy.typing.ArrayLike]]");
DANGERFIELD_TYPE_TAG(OptionalFloat, "typing.Optional[float]");
DANGERFIELD_TYPE_TAG(NDArray, "numpy.typing.NDArray[numpy.float64]");
DANGERFIELD_TYPE_TAG(
    ArrayPair, "tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]");
DANGERFIELD_TYPE_TAG(Dict, "dict[str, typing.Any]");
DANGERFIELD_TYPE_TAG(Namespace, "types.SimpleNamespace");
DANGERFIELD_TYPE_TAG(ObstacleList, "list[Obstacle]");
DANGERFIELD_TYPE_TAG(Tracked, "list[tuple[int, list[Obstacle]]]");
DANGERFIELD_TYPE_TAG(
    RunResult,
    "tuple[dict[str, typing.Any], typing.Optional[dict[str, numpy.typing.NDArray[typing.Any]]]]");
#undef DANGERFIELD_TYPE_TAG
}  // namespace tags
using ArrayArg = Typed<tags::ArrayLike>;
using OptionalArrayArg = Typed<tags::OptionalArrayLike>;
using ObstaclesArg = Typed<tags::Obstacles>;
using ConfigArg = Typed<tags::Config>;
using SpecArg = Typed<tags::Spec>;
using ScenarioArg = Typed<tags::ScenarioSource>;
using FrameArg = Typed<tags::Frame>;
using CloudArg = Typed<tags::Cloud>;
using OptionalFloatArg = Typed<tags::OptionalFloat>;
using NDArrayResult = Typed<tags::NDArray>;
using ArrayPairResult = Typed<tags::ArrayPair>;
using DictResult = Typed<tags::Dict>;
using NamespaceResult = Typed<tags::Namespace>;
using ObstacleListResult = Typed<tags::ObstacleList>;
using TrackedResult = Typed<tags::Tracked>;
using RunResult = Typed<tags::RunResult>;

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
/// The same for a long.
long long_in(const py::int_& value, const char* name, long lo, long hi, const char* hi_text);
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

namespace pybind11::detail {
// Typed<Tag>: any object (pybind11's object caster), named by its tag.
template <typename Tag>
struct handle_type_name<dangerfield::python::Typed<Tag>> {
  static constexpr auto name = Tag::name;
};
// Results: numpy.typing.NDArray[numpy.float64], as type checkers spell it
// (numpy.ndarray takes a shape and a dtype argument).
template <>
struct handle_type_name<dangerfield::python::Array> {
  static constexpr auto name = const_name("numpy.typing.NDArray[numpy.float64]");
};
}  // namespace pybind11::detail
