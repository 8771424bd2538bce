// Arrays, obstacles lists, mappings and errors of the bindings (common.hpp).
#include "common.hpp"

#include <cmath>
#include <sstream>

#include "dangerfield/io/config_error.hpp"

namespace dangerfield::python {

namespace {

std::string shape_text(std::initializer_list<py::ssize_t> shape) {
  std::string s = "(";
  std::size_t i = 0;
  for (const py::ssize_t d : shape) {
    if (i++ > 0) s += ", ";
    s += d < 0 ? (i == 1 ? "N" : "M") : std::to_string(d);
  }
  return s + (shape.size() == 1 ? ",)" : ")");
}

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i > 0 ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// True if `a` has `shape` (-1: any size).
bool has_shape(const py::array& a, std::initializer_list<py::ssize_t> shape) {
  if (a.ndim() != static_cast<py::ssize_t>(shape.size())) return false;
  py::ssize_t i = 0;
  for (const py::ssize_t d : shape) {
    if (d >= 0 && a.shape(i) != d) return false;
    ++i;
  }
  return true;
}

}  // namespace

Array as_array(py::handle obj, const char* name, std::initializer_list<py::ssize_t> shape) {
  // The usual case first: already float64 in C order of the shape.
  if (Array::check_(obj)) {
    auto a = py::reinterpret_borrow<Array>(obj);
    if (has_shape(a, shape)) return a;
  }
  py::array a;
  if (py::isinstance<py::array>(obj)) {
    a = py::reinterpret_borrow<py::array>(obj);
  } else {
    try {
      a = py::module_::import("numpy").attr("asarray")(obj);
    } catch (const py::error_already_set&) {
      throw py::value_error(std::string(name) + ": expected an array of shape " +
                            shape_text(shape) + ", got " +
                            py::str(py::type::of(obj).attr("__name__")).cast<std::string>());
    }
  }
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b')
    throw py::value_error(std::string(name) + ": expected float64 numbers of shape " +
                          shape_text(shape) + ", got dtype " +
                          py::str(a.dtype()).cast<std::string>());
  if (!has_shape(a, shape))
    throw py::value_error(std::string(name) + ": expected shape " + shape_text(shape) + ", got " +
                          shape_text(a));
  return Array::ensure(a);
}

VecX as_vec(py::handle obj, const char* name, py::ssize_t n) {
  const Array a = as_array(obj, name, {n});
  return Eigen::Map<const VecX>(a.data(), n);
}

Vec3 as_vec3(py::handle obj, const char* name) {
  const Array a = as_array(obj, name, {3});
  return {a.data()[0], a.data()[1], a.data()[2]};
}

Array new_array(std::initializer_list<py::ssize_t> shape) {
  return Array(std::vector<py::ssize_t>(shape));
}

Array zeros(py::ssize_t n) {
  Array a = new_array({n});
  std::fill(a.mutable_data(), a.mutable_data() + n, 0.0);
  return a;
}

std::string json_text(py::handle value, const std::string& source) {
  const py::cpp_function plain([source](py::handle o) -> py::object {
    if (py::hasattr(o, "tolist")) return o.attr("tolist")();  // numpy arrays and scalars
    throw py::type_error(source + ": a " +
                         py::str(py::type::of(o).attr("__name__")).cast<std::string>() +
                         " is not a JSON value (expected dicts, lists, numbers, strings, arrays)");
  });
  try {
    return py::module_::import("json")
        .attr("dumps")(value, py::arg("allow_nan") = false, py::arg("default") = plain)
        .cast<std::string>();
  } catch (py::error_already_set& e) {
    if (!e.matches(PyExc_ValueError)) throw;
    throw py::value_error(source + ": expected finite numbers (NaN or Inf in the query)");
  }
}

long long_in(const py::int_& value, const char* name, long lo, long hi, const char* hi_text) {
  const bool in = value >= py::int_(lo) && value <= py::int_(hi);
  if (!in)
    throw py::value_error(std::string(name) + ": expected " + std::to_string(lo) + " to " +
                          hi_text + ", got " + py::repr(value).cast<std::string>());
  return value.cast<long>();
}

int int_in(const py::int_& value, const char* name, int lo, int hi, const char* hi_text) {
  return static_cast<int>(long_in(value, name, lo, hi, hi_text));
}

py::array read_only(py::array a) {
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

Array to_array(const VecX& v) {
  Array a = new_array({v.size()});
  std::copy(v.data(), v.data() + v.size(), a.mutable_data());
  return a;
}

Array to_array(const Vec3& v) {
  Array a = new_array({3});
  std::copy(v.data(), v.data() + 3, a.mutable_data());
  return a;
}

Array to_array(const Eigen::Isometry3d& pose) {
  Array a = new_array({4, 4});
  auto r = a.mutable_unchecked<2>();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) r(i, j) = pose.matrix()(i, j);
  return a;
}

Eigen::Isometry3d as_pose(py::handle obj, const char* name) {
  const Array a = as_array(obj, name, {4, 4});
  const auto r = a.unchecked<2>();
  Eigen::Matrix4d m;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) m(i, j) = r(i, j);
  if (!m.allFinite() || m.row(3) != Eigen::RowVector4d(0, 0, 0, 1))
    throw py::value_error(std::string(name) +
                          ": expected a homogeneous 4x4 pose (finite, last row 0 0 0 1)");
  Eigen::Isometry3d pose;
  pose.matrix() = m;
  return pose;
}

void read_obstacles(py::handle list, const char* name, std::vector<Obstacle>& out,
                    std::vector<std::shared_ptr<const TriangleMesh>>* keep) {
  out.clear();
  if (list.is_none()) return;
  if (py::isinstance<py::str>(list) || !py::isinstance<py::sequence>(list))
    throw py::type_error(std::string(name) + ": expected a list of obstacles");
  const auto seq = py::reinterpret_borrow<py::sequence>(list);
  out.reserve(seq.size());
  std::size_t i = 0;
  // The obstacles' own type, looked up once: most lists hold nothing else.
  static PyTypeObject* const obstacle_type =
      reinterpret_cast<PyTypeObject*>(py::type::of<PyObstacle>().ptr());
  for (const py::handle item : seq) {
    if (Py_TYPE(item.ptr()) == obstacle_type) {
      auto* inst = reinterpret_cast<py::detail::instance*>(item.ptr());
      const PyObstacle& o = *inst->get_value_and_holder().value_ptr<PyObstacle>();
      out.push_back(o.value);
      if (keep != nullptr && o.mesh) keep->push_back(o.mesh);
    } else if (py::isinstance<PyObstacle>(item)) {
      const PyObstacle& o = item.cast<const PyObstacle&>();
      out.push_back(o.value);
      if (keep != nullptr && o.mesh) keep->push_back(o.mesh);
    } else if (py::isinstance<TriangleMesh>(item)) {
      // A Mesh object itself: held by a shared_ptr (its holder type).
      auto mesh = item.cast<std::shared_ptr<TriangleMesh>>();
      out.push_back(MeshRef{mesh.get()});
      if (keep != nullptr) keep->push_back(std::move(mesh));
    } else {
      throw py::type_error(std::string(name) + "[" + std::to_string(i) +
                           "]: expected an obstacle (Point, Segment, Triangle, Sphere, Capsule, "
                           "Box or Mesh), got " +
                           py::str(py::type::of(item).attr("__name__")).cast<std::string>());
    }
    ++i;
  }
}

namespace {

void emit(YAML::Emitter& e, py::handle v, const std::string& path, int depth) {
  if (depth > io::kMaxYamlDepth) throw py::value_error(path + ": nested too deep");
  if (v.is_none()) {
    e << YAML::Null;
  } else if (py::isinstance<py::bool_>(v)) {
    e << v.cast<bool>();
  } else if (py::isinstance<py::int_>(v)) {
    e << v.cast<long long>();
  } else if (py::isinstance<py::array>(v)) {
    emit(e, v.attr("tolist")(), path, depth);  // nested lists, or a scalar for 0-d
  } else if (py::isinstance<py::float_>(v) || py::hasattr(v, "__float__")) {
    const double d = v.cast<double>();
    if (std::isnan(d))
      e << ".nan";
    else if (std::isinf(d))
      e << (d > 0 ? ".inf" : "-.inf");
    else
      e << d;
  } else if (py::isinstance<py::str>(v)) {
    e << YAML::DoubleQuoted << v.cast<std::string>();
  } else if (py::isinstance<py::dict>(v)) {
    e << YAML::BeginMap;
    for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(v)) {
      if (!py::isinstance<py::str>(key))
        throw py::type_error(path + ": expected str keys, got " +
                             py::repr(key).cast<std::string>());
      const std::string k = key.cast<std::string>();
      e << YAML::Key << k << YAML::Value;
      emit(e, value, path.empty() ? k : path + "." + k, depth + 1);
    }
    e << YAML::EndMap;
  } else if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    const py::list items(py::reinterpret_borrow<py::object>(v));
    e << YAML::Flow << YAML::BeginSeq;
    for (std::size_t i = 0; i < items.size(); ++i)
      emit(e, items[i], path + "[" + std::to_string(i) + "]", depth + 1);
    e << YAML::EndSeq;
  } else {
    throw py::type_error((path.empty() ? std::string("value") : path) +
                         ": expected a number, bool, str, None, list or dict, got " +
                         py::str(py::type::of(v).attr("__name__")).cast<std::string>());
  }
}

}  // namespace

std::string yaml_text(py::handle mapping, const char* name) {
  if (mapping.is_none()) return "{}\n";
  if (!py::isinstance<py::dict>(mapping))
    throw py::type_error(std::string(name) + ": expected a dict (the keys of the YAML files)");
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  emit(e, mapping, "", 0);
  return std::string(e.c_str()) + "\n";
}

io::YamlMap yaml_map(py::handle mapping, const std::string& source) {
  return io::YamlMap(source, io::load_yaml_text(yaml_text(mapping, source.c_str()), source), "");
}

namespace {

PyObject* g_error = nullptr;
PyObject* g_config_error = nullptr;

void raise(PyObject* type, const Error& e) {
  py::object inst = py::reinterpret_borrow<py::object>(type)(e.what());
  inst.attr("file") = e.file();
  inst.attr("line") = e.line();
  inst.attr("key") = e.key();
  inst.attr("expected") = e.expected();
  inst.attr("context") = e.context();
  PyErr_SetObject(type, inst.ptr());
}

}  // namespace

void register_errors(py::module_& m) {
  static py::exception<Error> error(m, "Error", PyExc_ValueError);
  static py::exception<io::ConfigError> config_error(m, "ConfigError", error.ptr());
  g_error = error.ptr();
  g_config_error = config_error.ptr();
  error.doc() =
      "A bad input (a parameter, a robot, a file): str(e) is the library's message; "
      "e.file, e.line (0: unknown), e.key, e.expected and e.context are its parts.";
  config_error.doc() = "A bad input in a file or mapping, named by e.file, e.line and e.key.";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const io::ConfigError& e) {
      raise(g_config_error, e);
    } catch (const Error& e) {
      raise(g_error, e);
    }
  });
}

}  // namespace dangerfield::python
