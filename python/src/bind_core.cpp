// Robots, obstacles, meshes, clouds and the danger field from Python.
#include <pybind11/stl.h>

#include <chrono>
#include <mutex>
#include <nlohmann/json.hpp>

#include "common.hpp"
#include "dangerfield/danger_field.hpp"
#include "dangerfield/io/field_json.hpp"
#include "dangerfield/io/mesh_loader.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "io/control_yaml.hpp"

namespace dangerfield::python {

namespace {

// A robot's kinematics at q: a workspace per call (these are offline calls).
struct Kinematics {
  RobotData data;
  Kinematics(const Robot& r, py::handle q) : data(*r.model) {
    const Array a = as_array(q, "q", {r.model->dof()});
    forward_kinematics(*r.model, data, Eigen::Map<const VecX>(a.data(), r.model->dof()));
  }
};

Array matrix_array(const Eigen::MatrixXd& m) {
  Array a = new_array({m.rows(), m.cols()});
  auto r = a.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) r(i, j) = m(i, j);
  return a;
}

int frame_of(const Robot& r, py::handle frame) {
  if (py::isinstance<py::str>(frame)) {
    const int f = r.model->frame_index(frame.cast<std::string>());
    if (f < 0) throw py::value_error("frame: no frame " + py::repr(frame).cast<std::string>());
    return f;
  }
  const int f = frame.cast<int>();
  if (f < 0 || f >= static_cast<int>(r.model->frames().size()))
    throw py::value_error("frame: expected an index in [0, " +
                          std::to_string(r.model->frames().size()) + ")");
  return f;
}

// A cloud's points where numpy keeps them: the rows of a (3, N) array or the
// columns of a Fortran-ordered (N, 3) one are used in place; an (N, 3) array
// in C order is copied once, into a (3, N) array, here.
struct PyCloud {
  py::array points;  // (3, N) C order or (N, 3) Fortran order, float64
  Array weights;     // (N,)
  PointCloudView view;
};

PyCloud make_cloud(py::handle points, py::handle weights) {
  PyCloud c;
  py::array a = py::isinstance<py::array>(points) ? py::reinterpret_borrow<py::array>(points)
                                                  : Array(as_array(points, "points", {-1, 3}));
  const bool f64 = a.dtype().is(py::dtype::of<double>());
  // (3, 3) is read as (N, 3), as everywhere else.
  bool rows = f64 && a.ndim() == 2 && a.shape(0) == 3 && a.shape(1) != 3 &&
              (a.flags() & py::array::c_style) != 0;
  const bool cols =
      f64 && a.ndim() == 2 && a.shape(1) == 3 && (a.flags() & py::array::f_style) != 0;
  if (rows || cols) {
    c.points = a;
  } else {
    const Array n3 = as_array(a, "points", {-1, 3});
    c.points = py::module_::import("numpy").attr("ascontiguousarray")(n3.attr("T"));
    rows = true;
  }
  const auto n = static_cast<std::size_t>(rows ? c.points.shape(1) : c.points.shape(0));
  const auto* base = static_cast<const double*>(c.points.data());
  if (weights.is_none()) {
    c.weights = new_array({static_cast<py::ssize_t>(n)});
    std::fill(c.weights.mutable_data(), c.weights.mutable_data() + n, 1.0);
  } else {
    c.weights = as_array(weights, "weights", {static_cast<py::ssize_t>(n)});
  }
  c.view = {base, base + n, base + 2 * n, c.weights.data(), n};
  if (!c.view.valid())
    throw py::value_error("points: expected finite coordinates and finite weights >= 0");
  return c;
}

// An optional PyCloud argument: taken as a handle, as pybind11 tries every
// argument's conversions again for a None pointer (twice the call's cost).
const PyCloud* cloud_of(py::handle cloud) {
  if (cloud.is_none()) return nullptr;
  if (!py::isinstance<PyCloud>(cloud))
    throw py::type_error("cloud: expected a PointCloud or None, got " +
                         py::str(py::type::of(cloud).attr("__name__")).cast<std::string>());
  return &cloud.cast<const PyCloud&>();
}

// The field's result copied out of the workspace; its arrays are made when
// first asked for (most callers read a few of them; numpy arrays cost more
// to make than the copy).
struct PyFieldResult {
  double sdf, ddf, df, min_clearance;
  int min_clearance_pair;
  VecX grad_sdf_q, grad_df_qd;
  std::vector<PairField> pairs;
  std::shared_ptr<const std::vector<std::string>> link_names;
  py::object grad_sdf_q_array, grad_df_qd_array, pairs_dict;  // made once, then kept
};

PyFieldResult copy_result(const FieldResult& r,
                          std::shared_ptr<const std::vector<std::string>> link_names) {
  return {r.sdf,
          r.ddf,
          r.df,
          r.min_clearance,
          r.min_clearance_pair,
          r.grad_sdf_q,
          r.grad_df_qd,
          r.pairs,
          std::move(link_names),
          {},
          {},
          {}};
}

std::shared_ptr<const std::vector<std::string>> link_names_of(const RobotModel& model) {
  auto names = std::make_shared<std::vector<std::string>>();
  for (const WireLink& l : model.links()) names->push_back(l.name);
  return names;
}

py::dict make_pairs_dict(const PyFieldResult& r) {
  const auto n = static_cast<py::ssize_t>(r.pairs.size());
  py::array_t<int> link(n), obstacle(n);
  Array point = new_array({n, 3}), distance = new_array({n}), clearance = new_array({n}),
        sdf = new_array({n}), ddf = new_array({n});
  for (py::ssize_t i = 0; i < n; ++i) {
    const PairField& p = r.pairs[static_cast<std::size_t>(i)];
    link.mutable_data()[i] = p.link;
    obstacle.mutable_data()[i] = p.obstacle;
    for (int k = 0; k < 3; ++k) point.mutable_data()[3 * i + k] = p.point[k];
    distance.mutable_data()[i] = p.distance;
    clearance.mutable_data()[i] = p.clearance;
    sdf.mutable_data()[i] = p.sdf;
    ddf.mutable_data()[i] = p.ddf;
  }
  py::list names;
  for (const PairField& p : r.pairs)
    names.append((*r.link_names)[static_cast<std::size_t>(p.link)]);
  py::dict d;
  d["link"] = link;
  d["link_name"] = names;
  d["obstacle"] = obstacle;
  d["point"] = point;
  d["distance"] = distance;
  d["clearance"] = clearance;
  d["sdf"] = sdf;
  d["ddf"] = ddf;
  return d;
}

FieldParams field_params(py::handle params) {
  FieldParams f;
  if (params.is_none()) return f;
  io::read_field(yaml_map(params, "params"), f);
  return f;
}

// A field with its own workspace; one call at a time on it (a lock taken
// with the GIL released: threads with their own fields run in parallel).
struct PyField {
  PyField(std::shared_ptr<const RobotModel> m, FieldParams params, int max_obstacles,
          int max_cloud_points)
      : model(std::move(m)),
        field(*model, params, max_obstacles),
        data(*model),
        result(field.make_result()),
        cloud_ws(static_cast<std::size_t>(max_cloud_points)),
        link_names(link_names_of(*model)) {}
  std::shared_ptr<const RobotModel> model;
  DangerField field;
  RobotData data;
  FieldResult result;
  CloudWorkspace cloud_ws;
  CloudStats stats;
  std::shared_ptr<const std::vector<std::string>> link_names;
  std::vector<Obstacle> obstacles;  // the last call's, reused
  std::mutex mutex;
};

// The field's lock, waited for without the GIL when another thread has it.
std::unique_lock<std::mutex> lock_field(PyField& f) {
  std::unique_lock<std::mutex> lock(f.mutex, std::try_to_lock);
  if (!lock.owns_lock()) {
    py::gil_scoped_release release;
    lock.lock();
  }
  return lock;
}

const char* status_text(FieldStatus s) {
  switch (s) {
    case FieldStatus::kOk:
      return "ok";
    case FieldStatus::kTooManyObstacles:
      return "too many obstacles";
    case FieldStatus::kNonFiniteInput:
      return "non-finite input";
  }
  return "?";
}

PyFieldResult evaluate(PyField& f, py::handle q, py::handle qd, py::handle obstacles,
                       const PyCloud* cloud, double growth_m, const CloudParams& cp) {
  const int n = f.model->dof();
  const Array qa = as_array(q, "q", {n});
  const Array qda = qd.is_none() ? zeros(n) : as_array(qd, "qd", {n});
  for (const auto& [a, what] : {std::pair{&qa, "q"}, std::pair{&qda, "qd"}})
    for (int k = 0; k < n; ++k)
      if (!std::isfinite(a->data()[k]))
        throw py::value_error(std::string(what) + ": expected finite values (non-finite input)");
  const auto lock = lock_field(f);
  std::vector<std::shared_ptr<const TriangleMesh>> keep;  // the meshes, for the call
  read_obstacles(obstacles, "obstacles", f.obstacles, &keep);
  FieldStatus status = FieldStatus::kOk;
  {
    py::gil_scoped_release release;
    const Eigen::Map<const VecX> qv(qa.data(), n), qdv(qda.data(), n);
    forward_kinematics(*f.model, f.data, qv);
    compute_link_jacobians(*f.model, f.data);
    status = f.field.evaluate(f.data, qdv, f.obstacles, f.result, growth_m);
    if (status == FieldStatus::kOk && cloud != nullptr)
      status = f.field.evaluate_cloud(f.data, qdv, cloud->view, cp, f.cloud_ws, f.result, true,
                                      &f.stats);
  }
  if (status == FieldStatus::kOk) return copy_result(f.result, f.link_names);
  if (status == FieldStatus::kTooManyObstacles)
    throw py::value_error("obstacles: " + std::to_string(py::len(obstacles)) +
                          " primitives (or the cloud's points), more than this field holds "
                          "(max_obstacles " +
                          std::to_string(f.field.max_obstacles()) + ", max_cloud_points " +
                          std::to_string(f.cloud_ws.capacity) + ")");
  throw py::value_error(std::string("q, qd, obstacles: ") + status_text(status) +
                        " (NaN/Inf, a negative radius or growth_m, or a non-rotation)");
}

}  // namespace

void bind_core(py::module_& m) {
  // Robots.
  py::class_<Robot, std::shared_ptr<Robot>>(m, "Robot",
                                            "A robot model (immutable): joints, frames, the wire "
                                            "model's links. Units: m, rad, s.")
      .def_property_readonly("name", [](const Robot& r) { return r.model->name(); })
      .def_property_readonly("source", [](const Robot& r) { return r.source; })
      .def_property_readonly("dof", [](const Robot& r) { return r.model->dof(); })
      .def_property_readonly("joint_names",
                             [](const Robot& r) {
                               std::vector<std::string> v;
                               for (const Joint& j : r.model->joints()) v.push_back(j.name);
                               return v;
                             })
      .def_property_readonly("frame_names",
                             [](const Robot& r) {
                               std::vector<std::string> v;
                               for (const Frame& f : r.model->frames()) v.push_back(f.name);
                               return v;
                             })
      .def_property_readonly("link_names",
                             [](const Robot& r) {
                               std::vector<std::string> v;
                               for (const WireLink& l : r.model->links()) v.push_back(l.name);
                               return v;
                             })
      .def_property_readonly(
          "link_radii",
          [](const Robot& r) {
            VecX v(static_cast<Eigen::Index>(r.model->links().size()));
            for (std::size_t i = 0; i < r.model->links().size(); ++i)
              v[static_cast<Eigen::Index>(i)] = r.model->links()[i].radius;
            return to_array(v);
          },
          "The wire links' radii (m), for clearances.")
      .def_property_readonly(
          "tool_frame",
          [](const Robot& r) { return r.model->frames()[r.model->tool_frame()].name; })
      .def_property_readonly(
          "lower_limits", [](const Robot& r) { return to_array(r.model->lower_limits()); },
          "Position limits (rad or m).")
      .def_property_readonly("upper_limits",
                             [](const Robot& r) { return to_array(r.model->upper_limits()); })
      .def_property_readonly(
          "velocity_limits", [](const Robot& r) { return to_array(r.model->velocity_limits()); },
          "|qd| limits (rad/s or m/s).")
      .def_property_readonly(
          "acceleration_limits",
          [](const Robot& r) { return to_array(r.model->acceleration_limits()); },
          "|qdd| limits (rad/s^2 or m/s^2).")
      .def(
          "forward_kinematics",
          [](const Robot& r, py::handle q) {
            const Kinematics k(r, q);
            const auto nf = static_cast<py::ssize_t>(k.data.frame_poses.size());
            Array out = new_array({nf, 4, 4});
            auto o = out.mutable_unchecked<3>();
            for (py::ssize_t f = 0; f < nf; ++f)
              for (int i = 0; i < 4; ++i)
                for (int j = 0; j < 4; ++j)
                  o(f, i, j) = k.data.frame_poses[static_cast<std::size_t>(f)].matrix()(i, j);
            return out;
          },
          py::arg("q"),
          "The world (base) pose of every frame at q (size dof): an (F, 4, 4) array in "
          "frame_names' order.")
      .def(
          "frame_pose",
          [](const Robot& r, py::handle q, py::handle frame) {
            const Kinematics k(r, q);
            return to_array(k.data.frame_poses[static_cast<std::size_t>(frame_of(r, frame))]);
          },
          py::arg("q"), py::arg("frame"), "One frame's pose (4x4), by name or index.")
      .def(
          "tool_pose",
          [](const Robot& r, py::handle q) {
            const Kinematics k(r, q);
            return to_array(tool_pose(*r.model, k.data));
          },
          py::arg("q"), "The tool frame's pose (4x4, base frame) at q.")
      .def(
          "tool_jacobian",
          [](const Robot& r, py::handle q) {
            Kinematics k(r, q);
            compute_tool_jacobian(*r.model, k.data);
            return matrix_array(k.data.tool_jacobian);
          },
          py::arg("q"), "The tool point's geometric Jacobian [linear; angular] (6 x dof).")
      .def(
          "point_jacobian",
          [](const Robot& r, py::handle q, py::handle frame, py::handle point) {
            const Kinematics k(r, q);
            Matrix3X j(3, r.model->dof());
            point_jacobian(*r.model, k.data, frame_of(r, frame), as_vec3(point, "point"), j);
            return matrix_array(j);
          },
          py::arg("q"), py::arg("frame"), py::arg("point"),
          "Position Jacobian (3 x dof) of a world point (m) attached to a frame.")
      .def(
          "link_segments",
          [](const Robot& r, py::handle q) {
            const Kinematics k(r, q);
            const auto nl = static_cast<py::ssize_t>(k.data.link_segments.size());
            Array out = new_array({nl, 2, 3});
            auto o = out.mutable_unchecked<3>();
            for (py::ssize_t i = 0; i < nl; ++i)
              for (int c = 0; c < 3; ++c) {
                o(i, 0, c) = k.data.link_segments[static_cast<std::size_t>(i)].a[c];
                o(i, 1, c) = k.data.link_segments[static_cast<std::size_t>(i)].b[c];
              }
            return out;
          },
          py::arg("q"), "The wire links' end points a, b (m): an (L, 2, 3) array.")
      .def(
          "link_jacobians",
          [](const Robot& r, py::handle q) {
            Kinematics k(r, q);
            compute_link_jacobians(*r.model, k.data);
            const auto nl = static_cast<py::ssize_t>(k.data.link_segments.size());
            const py::ssize_t n = r.model->dof();
            Array out = new_array({nl, 2, 3, n});
            auto o = out.mutable_unchecked<4>();
            for (py::ssize_t i = 0; i < nl; ++i)
              for (int c = 0; c < 3; ++c)
                for (py::ssize_t j = 0; j < n; ++j) {
                  o(i, 0, c, j) = k.data.link_jacobian_a[static_cast<std::size_t>(i)](c, j);
                  o(i, 1, c, j) = k.data.link_jacobian_b[static_cast<std::size_t>(i)](c, j);
                }
            return out;
          },
          py::arg("q"),
          "Position Jacobians of both ends of every wire link: an (L, 2, 3, dof) array.")
      .def("__repr__", [](const Robot& r) {
        return "<dangerfield.Robot " + r.model->name() + ", " + std::to_string(r.model->dof()) +
               " joints>";
      });
  m.def(
      "load_robot",
      [](const std::string& name_or_path) {
        auto r = std::make_shared<Robot>();
        {
          py::gil_scoped_release release;  // URDF and YAML parsing: milliseconds
          r->model = std::make_shared<const RobotModel>(io::load_robot(name_or_path));
        }
        r->source = name_or_path;
        return r;
      },
      py::arg("name_or_path") = std::string(kDefaultRobot),
      "A shipped robot by name ('irb140') or a YAML side file with its URDF (docs/formats.md). "
      "Raises ConfigError naming the file, line and element.");
  m.def("shipped_robots", &io::shipped_robots, "The names of the shipped robots.");

  // Obstacles.
  py::class_<PyObstacle>(m, "Obstacle",
                         "An obstacle primitive (m, base frame); made by Point, Segment, "
                         "Triangle, Sphere, Capsule, Box or a Mesh.")
      .def_property_readonly("type",
                             [](const PyObstacle& o) { return std::string(type_name(o.value)); })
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
      "Point", [make](py::handle p) { return make(Point{as_vec3(p, "p")}); }, py::arg("p"));
  m.def(
      "Segment",
      [make](py::handle a, py::handle b) {
        return make(Segment{as_vec3(a, "a"), as_vec3(b, "b")});
      },
      py::arg("a"), py::arg("b"));
  m.def(
      "Triangle",
      [make](py::handle a, py::handle b, py::handle c) {
        return make(Triangle{as_vec3(a, "a"), as_vec3(b, "b"), as_vec3(c, "c")});
      },
      py::arg("a"), py::arg("b"), py::arg("c"));
  m.def(
      "Sphere",
      [make](py::handle center, double radius) {
        return make(Sphere{as_vec3(center, "center"), radius});
      },
      py::arg("center"), py::arg("radius"), "A solid ball (m).");
  m.def(
      "Capsule",
      [make](py::handle a, py::handle b, double radius) {
        return make(Capsule{{as_vec3(a, "a"), as_vec3(b, "b")}, radius});
      },
      py::arg("a"), py::arg("b"), py::arg("radius"), "The points within radius of segment ab (m).");
  m.def(
      "Box",
      [make](py::handle center, py::handle size, py::handle rotation) {
        Eigen::Matrix3d rot = Eigen::Matrix3d::Identity();
        if (!rotation.is_none()) {
          const Array r = as_array(rotation, "rotation", {3, 3});
          for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) rot(i, j) = r.data()[3 * i + j];
        }
        return make(Box{as_vec3(center, "center"), rot, 0.5 * as_vec3(size, "size")});
      },
      py::arg("center"), py::arg("size"), py::arg("rotation") = py::none(),
      "A solid oriented box: its centre, full size along its axes (m) and rotation (3x3, the "
      "box's axes in the base frame).");

  m.def(
      "obstacle",
      [](py::handle spec, const std::string& base_dir) {
        const std::string text =
            py::module_::import("json").attr("dumps")(spec).cast<std::string>();
        const nlohmann::json j = io::parse_json_strict(text, "obstacle");
        MeshStore store;
        const Obstacle o = io::parse_obstacle(j, "obstacle", "", &store, base_dir);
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

  py::class_<TriangleMesh, std::shared_ptr<TriangleMesh>>(
      m, "Mesh",
      "A triangle mesh obstacle (m, base frame) with its bounding-box hierarchy; put it in an "
      "obstacle list as it is. Fields keep the meshes of their calls alive.")
      .def(py::init([](py::handle vertices, py::handle faces) {
             const Array v = as_array(vertices, "vertices", {-1, 3});
             const auto f = py::array_t<int, py::array::c_style | py::array::forcecast>::ensure(
                 as_array(faces, "faces", {-1, 3}));
             std::vector<Vec3> vs(static_cast<std::size_t>(v.shape(0)));
             for (std::size_t i = 0; i < vs.size(); ++i)
               vs[i] = {v.data()[3 * i], v.data()[3 * i + 1], v.data()[3 * i + 2]};
             std::vector<std::array<int, 3>> fs(static_cast<std::size_t>(f.shape(0)));
             for (std::size_t i = 0; i < fs.size(); ++i)
               fs[i] = {f.data()[3 * i], f.data()[3 * i + 1], f.data()[3 * i + 2]};
             py::gil_scoped_release release;  // the hierarchy's build
             return std::make_shared<TriangleMesh>(vs, fs);
           }),
           py::arg("vertices"), py::arg("faces"),
           "From an (N, 3) array of vertices (m) and an (M, 3) array of vertex indices.")
      .def_static(
          "load",
          [](const std::string& file, double scale, py::handle position, py::handle rpy_deg) {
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
      .def_property_readonly("triangle_count",
                             [](const TriangleMesh& t) { return t.triangles().size(); })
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

  py::class_<PyCloud>(m, "PointCloud",
                      "Obstacle points (m, base frame) with weights. The rows of a (3, N) float64 "
                      "array in C order, or the columns of an (N, 3) one in Fortran order, are "
                      "used where they are (no copy, the array kept alive); an (N, 3) array in C "
                      "order is copied once, here. Evaluations then pass it without a copy.")
      .def(py::init(&make_cloud), py::arg("points"), py::arg("weights") = py::none())
      .def("__len__", [](const PyCloud& c) { return c.view.n; })
      .def_property_readonly(
          "points", [](const PyCloud& c) { return c.points; },
          "The array the points are read from (shares its memory).")
      .def_property_readonly("weights", [](const PyCloud& c) { return c.weights; });

  // The field.
  py::class_<PyFieldResult>(m, "FieldResult",
                            "The danger field of a robot state (paper eqs. 1-4): sdf, ddf, df; "
                            "grad_sdf_q = dSDF/dq, grad_df_qd = dDF/dqd (size dof); "
                            "min_clearance (m, inf without obstacles); pairs (per link and "
                            "obstacle primitive).")
      .def_readonly("sdf", &PyFieldResult::sdf)
      .def_readonly("ddf", &PyFieldResult::ddf)
      .def_readonly("df", &PyFieldResult::df)
      .def_property_readonly("grad_sdf_q",
                             [](PyFieldResult& r) {
                               if (!r.grad_sdf_q_array) r.grad_sdf_q_array = to_array(r.grad_sdf_q);
                               return r.grad_sdf_q_array;
                             })
      .def_property_readonly("grad_df_qd",
                             [](PyFieldResult& r) {
                               if (!r.grad_df_qd_array) r.grad_df_qd_array = to_array(r.grad_df_qd);
                               return r.grad_df_qd_array;
                             })
      .def_readonly("min_clearance", &PyFieldResult::min_clearance)
      .def_readonly("min_clearance_pair", &PyFieldResult::min_clearance_pair)
      .def_property_readonly(
          "pairs",
          [](PyFieldResult& r) {
            if (!r.pairs_dict) r.pairs_dict = make_pairs_dict(r);
            return r.pairs_dict;
          },
          "Per (link, primitive) pair: link, link_name, obstacle (its index), "
          "point (the obstacle's point closest to the link, m), distance "
          "(axis to point, m), clearance (m), sdf, ddf; arrays.")
      .def("__repr__", [](const PyFieldResult& r) {
        return "<dangerfield.FieldResult df=" + std::to_string(r.df) +
               " min_clearance=" + std::to_string(r.min_clearance) + ">";
      });

  py::class_<PyField>(m, "DangerField",
                      "The danger field of a robot with a workspace sized once. One call at a "
                      "time on one field (others wait); threads with their own fields run in "
                      "parallel (the GIL is released).")
      .def(py::init([](const std::shared_ptr<Robot>& robot, py::handle params, int max_obstacles,
                       int max_cloud_points) {
             if (max_obstacles < 0 || max_obstacles > 1000000)
               throw py::value_error("max_obstacles: expected 0 to 1000000");
             if (max_cloud_points < 0 || max_cloud_points > 100000000)
               throw py::value_error("max_cloud_points: expected 0 to 10^8");
             return std::make_unique<PyField>(robot->model, field_params(params), max_obstacles,
                                              max_cloud_points);
           }),
           py::arg("robot"), py::arg("params") = py::none(), py::arg("max_obstacles") = 64,
           py::arg("max_cloud_points") = 0,
           "params: a dict of the YAML `field:` keys (k1, k2, lambda1, lambda2, lambda3, d_min, "
           "quadrature_order); None: the defaults.")
      .def(
          "evaluate",
          [](PyField& f, py::handle q, py::handle qd, py::handle obstacles, py::handle cloud,
             double growth_m, double cutoff_m, double exact_ratio) {
            CloudParams cp;
            cp.cutoff_m = cutoff_m;
            cp.exact_ratio = exact_ratio;
            cp.validate();
            return evaluate(f, q, qd, obstacles, cloud_of(cloud), growth_m, cp);
          },
          py::arg("q"), py::arg("qd") = py::none(), py::arg("obstacles") = py::list(),
          py::arg("cloud") = py::none(), py::arg("growth_m") = 0.0,
          py::arg("cutoff_m") = std::numeric_limits<double>::infinity(),
          py::arg("exact_ratio") = CloudParams{}.exact_ratio,
          "The field at joints q (rad) and velocities qd (rad/s; None: zeros) against a list "
          "of obstacles and an optional PointCloud, every primitive grown by growth_m (m). "
          "Raises ValueError for NaN/Inf or more primitives than max_obstacles.")
      .def(
          "field_at",
          [](PyField& f, py::handle q, py::handle qd, py::handle points) {
            const int n = f.model->dof();
            const Array qa = as_array(q, "q", {n});
            VecX qdv = qd.is_none() ? VecX::Zero(n) : as_vec(qd, "qd", n);
            const Array p = as_array(points, "points", {-1, 3});
            const py::ssize_t np = p.shape(0);
            Array sdf = new_array({np}), ddf = new_array({np});
            double* s = sdf.mutable_data();
            double* d = ddf.mutable_data();
            const double* pp = p.data();
            const auto lock = lock_field(f);
            {
              py::gil_scoped_release release;
              forward_kinematics(*f.model, f.data, Eigen::Map<const VecX>(qa.data(), n));
              compute_link_jacobians(*f.model, f.data);
              for (py::ssize_t i = 0; i < np; ++i)
                f.field.field_at(f.data, qdv, Vec3(pp[3 * i], pp[3 * i + 1], pp[3 * i + 2]), s + i,
                                 d + i);
            }
            return py::make_tuple(sdf, ddf);
          },
          py::arg("q"), py::arg("qd"), py::arg("points"),
          "The robot's static and kinetic field at points of space (an (N, 3) array, m): "
          "(sdf, ddf), two (N,) arrays (Fig. 1 of the paper).")
      .def_property_readonly("robot_name", [](const PyField& f) { return f.model->name(); })
      .def_property_readonly("max_obstacles",
                             [](const PyField& f) { return f.field.max_obstacles(); });

  // The benchmark's baseline (bench/python_overhead.py): the C++ work of
  // DangerField.evaluate n times in a loop, without Python; seconds per call.
  m.def(
      "_evaluate_loop",
      [](PyField& f, py::handle q, py::handle qd, py::handle obstacles, py::handle cloud_arg,
         long n) {
        const PyCloud* cloud = cloud_of(cloud_arg);
        const int dof = f.model->dof();
        const VecX qv = as_vec(q, "q", dof), qdv = as_vec(qd, "qd", dof);
        std::vector<Obstacle> list;
        read_obstacles(obstacles, "obstacles", list);
        const auto lock = lock_field(f);
        py::gil_scoped_release release;
        const auto start = std::chrono::steady_clock::now();
        for (long i = 0; i < n; ++i) {
          forward_kinematics(*f.model, f.data, qv);
          compute_link_jacobians(*f.model, f.data);
          if (f.field.evaluate(f.data, qdv, list, f.result) != FieldStatus::kOk ||
              (cloud != nullptr &&
               f.field.evaluate_cloud(f.data, qdv, cloud->view, CloudParams{}, f.cloud_ws, f.result,
                                      true, &f.stats) != FieldStatus::kOk))
            throw std::runtime_error("_evaluate_loop: the field refused the input");
        }
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() /
               static_cast<double>(n);
      },
      py::arg("field"), py::arg("q"), py::arg("qd"), py::arg("obstacles"), py::arg("cloud"),
      py::arg("n"));

  m.def(
      "evaluate",
      [](const std::shared_ptr<Robot>& robot, py::handle q, py::handle qd, py::handle obstacles,
         py::handle params, py::handle cloud_arg) {
        const PyCloud* cloud = cloud_of(cloud_arg);
        PyField f(robot->model, field_params(params),
                  obstacles.is_none() ? 0 : static_cast<int>(py::len(obstacles)),
                  cloud == nullptr ? 0 : static_cast<int>(cloud->view.n));
        return evaluate(f, q, qd, obstacles, cloud, 0.0, CloudParams{});
      },
      py::arg("robot"), py::arg("q"), py::arg("qd") = py::none(), py::arg("obstacles") = py::list(),
      py::arg("params") = py::none(), py::arg("cloud") = py::none(),
      "The field of one state (a DangerField made for the call): see DangerField.evaluate.");

  m.def(
      "eval",
      [](py::handle query, const std::string& source) {
        const std::string text =
            py::module_::import("json").attr("dumps")(query).cast<std::string>();
        const nlohmann::json doc = io::parse_json_strict(text, source);
        std::string answer;
        {
          py::gil_scoped_release release;
          const auto e = io::evaluate_field_query(doc, source);
          answer = io::eval_answer_json(*e).dump();
        }
        return py::module_::import("json").attr("loads")(answer);
      },
      py::arg("query"), py::arg("source") = "query",
      "`dangerfield eval` on a query dict (docs/formats.md, 'Eval queries'): the same answer "
      "as a dict. Mesh files are relative to the working directory.");
}

}  // namespace dangerfield::python
