// Obstacles from Python: the primitives, eval's obstacle dicts, meshes.
#include <pybind11/stl.h>

#include <cmath>
#include <utility>
#include <vector>

#include "common.hpp"
#include "dangerfield/detail/visit.hpp"
#include "dangerfield/io/field_json.hpp"
#include "dangerfield/io/mesh_loader.hpp"
#include "io/control_yaml.hpp"

namespace dangerfield::python {

namespace {

// A mesh's triangles as an (M, 3, 3) array (m): its picklable state.
Array triangles_array(const TriangleMesh& t) {
  const auto tris = t.triangles();
  Array a = new_array({static_cast<py::ssize_t>(tris.size()), 3, 3});
  double* out = a.mutable_data();
  for (const Triangle& tri : tris)
    for (const Vec3* v : {&tri.a, &tri.b, &tri.c})
      for (int k = 0; k < 3; ++k) *out++ = (*v)[k];
  return a;
}

std::shared_ptr<TriangleMesh> mesh_of_triangles(py::handle triangles) {
  const Array a = as_array(triangles, "triangles", {-1, 3, 3});
  std::vector<Triangle> tris(static_cast<std::size_t>(a.shape(0)));
  const double* p = a.data();
  for (Triangle& t : tris)
    for (Vec3* v : {&t.a, &t.b, &t.c}) {
      *v = Vec3(p[0], p[1], p[2]);
      p += 3;
    }
  py::gil_scoped_release release;  // the hierarchy's build
  return std::make_shared<TriangleMesh>(std::move(tris));
}

// A primitive's numbers by name, in its state's order: eval's JSON names
// (p; a, b, c; center, radius; box: center, half_extents, the rotation's rows).
using Fields = std::vector<std::pair<const char*, std::vector<double>>>;
Fields fields_of(const Obstacle& o) {
  Fields f;
  const auto put = [&](const char* name, const Vec3& v) {
    f.emplace_back(name, std::vector<double>{v.x(), v.y(), v.z()});
  };
  const auto num = [&](const char* name, double x) {
    f.emplace_back(name, std::vector<double>{x});
  };
  std::visit(
      [&](const auto& s) {
        using T = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<T, Point>) {
          put("p", s.p);
        } else if constexpr (std::is_same_v<T, Segment>) {
          put("a", s.a), put("b", s.b);
        } else if constexpr (std::is_same_v<T, Triangle>) {
          put("a", s.a), put("b", s.b), put("c", s.c);
        } else if constexpr (std::is_same_v<T, Sphere>) {
          put("center", s.center), num("radius", s.radius);
        } else if constexpr (std::is_same_v<T, Capsule>) {
          put("a", s.axis.a), put("b", s.axis.b), num("radius", s.radius);
        } else if constexpr (std::is_same_v<T, Box>) {
          put("center", s.center), put("half_extents", s.half_extents);
          std::vector<double> r;
          for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) r.push_back(s.rotation(i, j));
          f.emplace_back("rotation", std::move(r));
        } else if constexpr (std::is_same_v<T, MeshRef>) {
        } else {
          static_assert(detail::always_false<T>, "every obstacle type has its fields");
        }
      },
      o);
  return f;
}

// An obstacle's picklable state: (type, its numbers) or, for a mesh, (type, its triangles).
py::tuple obstacle_state(const PyObstacle& o) {
  const std::string type(type_name(o.value));
  if (type == "mesh") return py::make_tuple(type, triangles_array(*o.mesh));
  std::vector<double> x;
  for (const auto& [name, values] : fields_of(o.value))
    x.insert(x.end(), values.begin(), values.end());
  return py::make_tuple(type, x);
}

// Its geometry as a dict: type, then each field (a number, a (3,) or, for a
// box's rotation, a (3, 3) array; a mesh's (T, 3, 3) triangles).
py::dict obstacle_geometry(const PyObstacle& o) {
  py::dict d;
  d["type"] = std::string(type_name(o.value));
  if (o.mesh) {
    d["triangles"] = triangles_array(*o.mesh);
    return d;
  }
  for (const auto& [name, values] : fields_of(o.value)) {
    if (values.size() == 1) {
      d[name] = values.front();
      continue;
    }
    const py::ssize_t n = static_cast<py::ssize_t>(values.size());
    Array a = n == 9 ? new_array({3, 3}) : new_array({n});
    std::copy(values.begin(), values.end(), a.mutable_data());
    d[name] = read_only(a);
  }
  return d;
}

PyObstacle obstacle_of_state(const py::tuple& t) {
  if (t.size() != 2) throw py::value_error("Obstacle state: expected (type, values)");
  const std::string type = t[0].cast<std::string>();
  if (type == "mesh") {
    std::shared_ptr<const TriangleMesh> mesh = mesh_of_triangles(t[1]);
    return PyObstacle{MeshRef{mesh.get()}, mesh};
  }
  const std::vector<double> x = t[1].cast<std::vector<double>>();
  const auto v = [&](std::size_t i) { return Vec3(x.at(i), x.at(i + 1), x.at(i + 2)); };
  Obstacle o;
  if (type == "point")
    o = Point{v(0)};
  else if (type == "segment")
    o = Segment{v(0), v(3)};
  else if (type == "triangle")
    o = Triangle{v(0), v(3), v(6)};
  else if (type == "sphere")
    o = Sphere{v(0), x.at(3)};
  else if (type == "capsule")
    o = Capsule{Segment{v(0), v(3)}, x.at(6)};
  else if (type == "box") {
    Eigen::Matrix3d r;
    for (int i = 0; i < 3; ++i) r.row(i) = v(6 + 3 * static_cast<std::size_t>(i)).transpose();
    o = Box{v(0), r, v(3)};
  } else {
    throw py::value_error("Obstacle state: unknown type " + io::excerpt(type));
  }
  if (!is_valid(o)) throw py::value_error("Obstacle state: not a valid " + type);
  return PyObstacle{o, nullptr};
}

void bind_primitives(py::module_& m) {
  // Obstacles.
  py::class_<PyObstacle>(m, "Obstacle",
                         "An obstacle primitive (m, base frame); made by Point, Segment, "
                         "Triangle, Sphere, Capsule, Box or a Mesh.")
      .def_property_readonly(
          "type", [](const PyObstacle& o) { return std::string(type_name(o.value)); },
          "Its type as eval's JSON names it: point, segment, ..., mesh.")
      .def_property_readonly(
          "geometry", [](const PyObstacle& o) { return DictResult(obstacle_geometry(o)); },
          "Its numbers by name (m, base frame), with its type: p (point); a, b (segment); a, "
          "b, c (triangle); center, radius (sphere); a, b, radius (capsule); center, "
          "half_extents, rotation (box, a 3 x 3 array); triangles (mesh, T x 3 x 3). "
          "Read-only arrays.")
      .def(py::pickle(&obstacle_state, &obstacle_of_state))
      .def("__repr__", [](const PyObstacle& o) {
        return "<dangerfield.Obstacle " + std::string(type_name(o.value)) + ">";
      });
  const auto make = [](Obstacle o) {
    if (!is_valid(o))
      throw py::value_error(std::string(type_name(o)) +
                            ": expected finite coordinates, radii and extents >= 0");
    return PyObstacle{o, nullptr};
  };
  m.def(
      "Point", [make](ArrayArg p) { return make(Point{as_vec3(p, "p")}); }, py::arg("p"),
      "A point obstacle at p (m, base frame), as the paper's person's points.");
  m.def(
      "Segment",
      [make](ArrayArg a, ArrayArg b) {
        return make(Segment{as_vec3(a, "a"), as_vec3(b, "b")});
      },
      py::arg("a"), py::arg("b"), "The segment from a to b (m, base frame); a = b is a point.");
  m.def(
      "Triangle",
      [make](ArrayArg a, ArrayArg b, ArrayArg c) {
        return make(Triangle{as_vec3(a, "a"), as_vec3(b, "b"), as_vec3(c, "c")});
      },
      py::arg("a"), py::arg("b"), py::arg("c"),
      "The solid triangle abc (m, base frame); a degenerate one is its segment or point.");
  m.def(
      "Sphere",
      [make](ArrayArg center, double radius) {
        return make(Sphere{as_vec3(center, "center"), radius});
      },
      py::arg("center"), py::arg("radius"), "A solid ball (m).");
  m.def(
      "Capsule",
      [make](ArrayArg a, ArrayArg b, double radius) {
        return make(Capsule{{as_vec3(a, "a"), as_vec3(b, "b")}, radius});
      },
      py::arg("a"), py::arg("b"), py::arg("radius"), "The points within radius of segment ab (m).");
  m.def(
      "Box",
      [make](ArrayArg center, ArrayArg size, OptionalArrayArg rotation) {
        Eigen::Matrix3d rot = Eigen::Matrix3d::Identity();
        if (!rotation.is_none()) {
          const Array r = as_array(rotation, "rotation", {3, 3});
          for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) rot(i, j) = r.data()[3 * i + j];
          // Say which of is_rotation()'s conditions fails.
          if (rot.allFinite() && !is_rotation(rot)) {
            char what[128];
            if (rot.determinant() <= 0.0)
              std::snprintf(what, sizeof what, "a reflection (determinant %.6g)",
                            rot.determinant());
            else
              std::snprintf(what, sizeof what, "columns off orthonormal by %.3g (|R R^T - I|)",
                            (rot * rot.transpose() - Eigen::Matrix3d::Identity()).norm());
            throw py::value_error(std::string("rotation: expected a proper rotation (R R^T = I to "
                                              "1e-6, determinant +1), got ") +
                                  what);
          }
        }
        return make(Box{as_vec3(center, "center"), rot, 0.5 * as_vec3(size, "size")});
      },
      py::arg("center"), py::arg("size"), py::arg("rotation") = py::none(),
      "A solid oriented box: its centre, full size along its axes (m) and rotation (3x3, the "
      "box's axes in the base frame).");

  m.def(
      "obstacle",
      [](SpecArg spec, const std::string& base_dir) {
        const nlohmann::json j = io::parse_json_strict(json_text(spec, "obstacle"), "obstacle");
        MeshStore store;
        const Obstacle o = io::parse_obstacle(j, "obstacle", "", &store, base_dir, false);
        if (const auto* ref = std::get_if<MeshRef>(&o)) {
          // The store's mesh, moved into one the obstacle owns.
          auto mesh = std::make_shared<const TriangleMesh>(*ref->mesh);
          return PyObstacle{MeshRef{mesh.get()}, mesh};
        }
        return PyObstacle{o, nullptr};
      },
      py::arg("spec"), py::arg("base_dir") = "",
      "An obstacle from the dict of eval's JSON ({'type': 'sphere', 'center': [...], "
      "'radius': r}, any type but cloud; docs/formats.md), read by the same reader: mesh files "
      "relative to base_dir (default: the working directory).");
}

void bind_mesh(py::module_& m) {
  py::class_<TriangleMesh, std::shared_ptr<TriangleMesh>>(
      m, "Mesh",
      "A triangle mesh obstacle (m, base frame) with its bounding-box hierarchy; put it in an "
      "obstacle list as it is. Fields keep the meshes of their calls alive.")
      .def(py::pickle([](const TriangleMesh& t) { return py::make_tuple(triangles_array(t)); },
                      [](const py::tuple& t) {
                        if (t.size() != 1)
                          throw py::value_error("Mesh state: expected (triangles,)");
                        return mesh_of_triangles(t[0]);
                      }))
      .def_property_readonly(
          "triangles", &triangles_array,
          "Its triangles' corners, an (M, 3, 3) array (m, base frame), in the hierarchy's order.")
      .def(py::init([](ArrayArg vertices, ArrayArg faces) {
             const Array v = as_array(vertices, "vertices", {-1, 3});
             // Indices as numbers, each a whole one: 1.9 is not vertex 1.
             const Array f = as_array(faces, "faces", {-1, 3});
             std::vector<Vec3> vs(static_cast<std::size_t>(v.shape(0)));
             for (std::size_t i = 0; i < vs.size(); ++i)
               vs[i] = {v.data()[3 * i], v.data()[3 * i + 1], v.data()[3 * i + 2]};
             std::vector<std::array<int, 3>> fs(static_cast<std::size_t>(f.shape(0)));
             for (std::size_t i = 0; i < fs.size(); ++i)
               for (std::size_t k = 0; k < 3; ++k) {
                 const double x = f.data()[3 * i + k];
                 // The range is the mesh's own check (Error naming the face).
                 if (!(x == std::floor(x) && std::abs(x) <= 1e9))
                   throw py::value_error("faces[" + std::to_string(i) + "][" + std::to_string(k) +
                                         "]: expected a whole vertex index, got " +
                                         py::str(py::float_(x)).cast<std::string>());
                 fs[i][k] = static_cast<int>(x);
               }
             py::gil_scoped_release release;  // the hierarchy's build
             return std::make_shared<TriangleMesh>(vs, fs);
           }),
           py::arg("vertices"), py::arg("faces"),
           "From an (N, 3) array of vertices (m) and an (M, 3) array of vertex indices.")
      .def_static(
          "load",
          [](const std::string& file, double scale, OptionalArrayArg position,
             OptionalArrayArg rpy_deg) {
            Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
            if (!position.is_none()) pose.translation() = as_vec3(position, "position");
            if (!rpy_deg.is_none())
              pose.linear() = io::rotation_rpy(as_vec3(rpy_deg, "rpy_deg") * (M_PI / 180.0));
            py::gil_scoped_release release;
            return std::make_shared<TriangleMesh>(io::load_mesh(file, scale, pose));
          },
          py::arg("file"), py::arg("scale") = 1.0, py::arg("position") = py::none(),
          py::arg("rpy_deg") = py::none(),
          "A mesh file (STL, OBJ, ...) scaled (0.001 for mm) and placed in the base frame.")
      .def_property_readonly(
          "triangle_count", [](const TriangleMesh& t) { return t.triangles().size(); },
          "Its triangles.")
      .def_property_readonly(
          "bounds",
          [](const TriangleMesh& t) {
            Array a = new_array({2, 3});
            for (int k = 0; k < 3; ++k) {
              a.mutable_data()[k] = t.bounds().lo[k];
              a.mutable_data()[3 + k] = t.bounds().hi[k];
            }
            return a;
          },
          "[[lo], [hi]] of its bounding box (m).");
}

}  // namespace

void bind_obstacles(py::module_& m) {
  bind_primitives(m);
  bind_mesh(m);
}

}  // namespace dangerfield::python
