// Robots from Python: the model's joints, frames, links and limits, and its
// kinematics at q (forward, the tool's and points' Jacobians, the wire model).
#include <pybind11/stl.h>

#include <filesystem>

#include "common.hpp"
#include "dangerfield/io/robot_loader.hpp"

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

// What a model is: names, sizes, limits.
void def_robot_model(py::class_<Robot, std::shared_ptr<Robot>>& robot) {
  robot
      .def_property_readonly(
          "name", [](const Robot& r) { return r.model->name(); }, "The robot's name (its YAML's).")
      // Pickled as its source (a file's path made absolute): a process pool's
      // workers load the same robot.
      .def(py::pickle(
          [](const Robot& r) {
            const bool file = r.source.find('/') != std::string::npos ||
                              std::filesystem::path(r.source).has_extension();
            return py::make_tuple(file ? std::filesystem::absolute(r.source).string() : r.source);
          },
          [](const py::tuple& t) {
            if (t.size() != 1) throw py::value_error("Robot state: expected (source,)");
            auto r = std::make_shared<Robot>();
            r->source = t[0].cast<std::string>();
            py::gil_scoped_release release;
            r->model = std::make_shared<const RobotModel>(io::load_robot(r->source));
            return r;
          }))
      .def_property_readonly(
          "source", [](const Robot& r) { return r.source; },
          "A shipped robot's name or the YAML file's path it was loaded from.")
      .def_property_readonly(
          "dof", [](const Robot& r) { return r.model->dof(); }, "Its movable joints.")
      .def_property_readonly(
          "joint_names",
          [](const Robot& r) {
            std::vector<std::string> v;
            for (const Joint& j : r.model->joints()) v.push_back(j.name);
            return v;
          },
          "The movable joints' names, in q's order.")
      .def_property_readonly(
          "frame_names",
          [](const Robot& r) {
            std::vector<std::string> v;
            for (const Frame& f : r.model->frames()) v.push_back(f.name);
            return v;
          },
          "Every frame's name (URDF links, and `tool` with a TCP offset).")
      .def_property_readonly(
          "link_names",
          [](const Robot& r) {
            std::vector<std::string> v;
            for (const WireLink& l : r.model->links()) v.push_back(l.name);
            return v;
          },
          "The wire model's links (segments with a radius), in the field's order.")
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
          [](const Robot& r) { return r.model->frames()[r.model->tool_frame()].name; },
          "The frame whose pose the task's Cartesian goals set (the TCP).")
      .def_property_readonly(
          "lower_limits", [](const Robot& r) { return to_array(r.model->lower_limits()); },
          "Position limits (rad or m).")
      .def_property_readonly(
          "upper_limits", [](const Robot& r) { return to_array(r.model->upper_limits()); },
          "Position limits (rad or m).")
      .def_property_readonly(
          "velocity_limits", [](const Robot& r) { return to_array(r.model->velocity_limits()); },
          "|qd| limits (rad/s or m/s).")
      .def_property_readonly(
          "acceleration_limits",
          [](const Robot& r) { return to_array(r.model->acceleration_limits()); },
          "|qdd| limits (rad/s^2 or m/s^2).");
}

// Its kinematics at q: a workspace per call.
void def_robot_kinematics(py::class_<Robot, std::shared_ptr<Robot>>& robot) {
  robot
      .def(
          "forward_kinematics",
          [](const Robot& r, ArrayArg q) {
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
          [](const Robot& r, ArrayArg q, FrameArg frame) {
            const Kinematics k(r, q);
            return to_array(k.data.frame_poses[static_cast<std::size_t>(frame_of(r, frame))]);
          },
          py::arg("q"), py::arg("frame"), "One frame's pose (4x4), by name or index.")
      .def(
          "tool_pose",
          [](const Robot& r, ArrayArg q) {
            const Kinematics k(r, q);
            return to_array(tool_pose(*r.model, k.data));
          },
          py::arg("q"), "The tool frame's pose (4x4, base frame) at q.")
      .def(
          "tool_jacobian",
          [](const Robot& r, ArrayArg q) {
            Kinematics k(r, q);
            compute_tool_jacobian(*r.model, k.data);
            return matrix_array(k.data.tool_jacobian);
          },
          py::arg("q"), "The tool point's geometric Jacobian [linear; angular] (6 x dof).")
      .def(
          "point_jacobian",
          [](const Robot& r, ArrayArg q, FrameArg frame, ArrayArg point) {
            const Kinematics k(r, q);
            Matrix3X j(3, r.model->dof());
            point_jacobian(*r.model, k.data, frame_of(r, frame), as_vec3(point, "point"), j);
            return matrix_array(j);
          },
          py::arg("q"), py::arg("frame"), py::arg("point"),
          "Position Jacobian (3 x dof) of a world point (m) attached to a frame.")
      .def(
          "link_segments",
          [](const Robot& r, ArrayArg q) {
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
          [](const Robot& r, ArrayArg q) {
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
  ;
}

}  // namespace

void bind_robot(py::module_& m) {
  py::class_<Robot, std::shared_ptr<Robot>> robot(
      m, "Robot",
      "A robot model (immutable): joints, frames, the wire "
      "model's links. Units: m, rad, s.");
  def_robot_model(robot);
  def_robot_kinematics(robot);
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
}

}  // namespace dangerfield::python
