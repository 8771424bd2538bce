// Point clouds and the danger field from Python: DangerField with its own
// workspace, its results copied out, evaluate() and eval().
#include <pybind11/stl.h>

#include <chrono>
#include <mutex>
#include <nlohmann/json.hpp>

#include "common.hpp"
#include "dangerfield/danger_field.hpp"
#include "dangerfield/io/field_json.hpp"
#include "io/control_yaml.hpp"

namespace dangerfield::python {

namespace {

// A cloud's points where numpy keeps them: the rows of a (3, N) array or the
// columns of a Fortran-ordered (N, 3) one are used in place; an (N, 3) array
// in C order is copied once, into a (3, N) array, here.
struct PyCloud {
  py::array points;  // (3, N) C order or (N, 3) Fortran order, float64
  Array weights;     // (N,)
  PointCloudView view;
};

PyCloud make_cloud(ArrayArg points, OptionalArrayArg weights) {
  PyCloud c;
  py::array a = py::isinstance<py::array>(points) ? py::reinterpret_borrow<py::array>(points)
                                                  : Array(as_array(points, "points", {-1, 3}));
  // Equal, not the same object: an unpickled array has its own float64 dtype.
  const bool f64 = a.dtype().equal(py::dtype::of<double>());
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

// A result's array, made read-only on first reading and then kept.
NDArrayResult cached_array(py::object& slot, const VecX& values) {
  if (!slot) slot = read_only(to_array(values));
  return NDArrayResult(slot);
}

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

// A result's picklable state: its numbers, its pairs' numbers and the link names.
py::tuple result_state(const PyFieldResult& r) {
  std::vector<double> pairs;
  for (const PairField& p : r.pairs)
    pairs.insert(pairs.end(),
                 {static_cast<double>(p.link), static_cast<double>(p.obstacle), p.point.x(),
                  p.point.y(), p.point.z(), p.distance, p.clearance, p.sdf, p.ddf});
  return py::make_tuple(py::make_tuple(r.sdf, r.ddf, r.df, r.min_clearance, r.min_clearance_pair),
                        to_array(r.grad_sdf_q), to_array(r.grad_df_qd), pairs, *r.link_names);
}

PyFieldResult result_of_state(const py::tuple& t) {
  constexpr std::size_t kPairNumbers = 9;
  if (t.size() != 5) throw py::value_error("FieldResult state: expected 5 parts");
  const py::tuple head = t[0].cast<py::tuple>();
  PyFieldResult r{head[0].cast<double>(),
                  head[1].cast<double>(),
                  head[2].cast<double>(),
                  head[3].cast<double>(),
                  head[4].cast<int>(),
                  {},
                  {},
                  {},
                  nullptr,
                  {},
                  {},
                  {}};
  const Array gs = as_array(t[1], "grad_sdf_q", {-1}), gd = as_array(t[2], "grad_df_qd", {-1});
  r.grad_sdf_q = Eigen::Map<const VecX>(gs.data(), gs.shape(0));
  r.grad_df_qd = Eigen::Map<const VecX>(gd.data(), gd.shape(0));
  const std::vector<double> x = t[3].cast<std::vector<double>>();
  auto names = std::make_shared<std::vector<std::string>>(t[4].cast<std::vector<std::string>>());
  if (x.size() % kPairNumbers != 0) throw py::value_error("FieldResult state: bad pairs");
  for (std::size_t i = 0; i < x.size(); i += kPairNumbers) {
    const PairField p{static_cast<int>(x[i]),
                      static_cast<int>(x[i + 1]),
                      Vec3(x[i + 2], x[i + 3], x[i + 4]),
                      x[i + 5],
                      x[i + 6],
                      x[i + 7],
                      x[i + 8]};
    if (p.link < 0 || static_cast<std::size_t>(p.link) >= names->size())
      throw py::value_error("FieldResult state: a pair's link outside the link names");
    r.pairs.push_back(p);
  }
  r.link_names = std::move(names);
  return r;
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
  d["link"] = read_only(link);
  d["link_name"] = py::tuple(names);
  d["obstacle"] = read_only(obstacle);
  d["point"] = read_only(point);
  d["distance"] = read_only(distance);
  d["clearance"] = read_only(clearance);
  d["sdf"] = read_only(sdf);
  d["ddf"] = read_only(ddf);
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

// The joints q and velocities qd (None: zeros) of a field query: finite and
// within eval's ranges, or ValueError naming the element.
std::pair<Array, Array> query_state(const PyField& f, py::handle q, py::handle qd) {
  const int n = f.model->dof();
  Array qa = as_array(q, "q", {n});
  Array qda = qd.is_none() ? zeros(n) : as_array(qd, "qd", {n});
  const auto num = [](double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", v);
    return std::string(text);
  };
  for (const auto& [a, what, bound, unit] :
       {std::tuple{&qa, "q", io::kMaxQueryJoint, "rad or m"},
        std::tuple{&qda, "qd", io::kMaxQueryJointVelocity, "rad/s or m/s"}})
    for (int k = 0; k < n; ++k) {
      const double v = a->data()[k];
      const std::string where = std::string(what) + "[" + std::to_string(k) + "]: ";
      if (!std::isfinite(v))
        throw py::value_error(where + "expected finite values (non-finite input)");
      if (!(std::abs(v) <= bound))
        throw py::value_error(where + "expected |" + what + "| <= " + num(bound) + " (" + unit +
                              "), got " + num(v));
    }
  return {std::move(qa), std::move(qda)};
}

PyFieldResult evaluate(PyField& f, py::handle q, py::handle qd, py::handle obstacles,
                       const PyCloud* cloud, double growth_m, const CloudParams& cp) {
  const int n = f.model->dof();
  const auto [qa, qda] = query_state(f, q, qd);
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
  // Within the ranges the field is finite; an overflow is an error, not an answer.
  if (status == FieldStatus::kOk &&
      !(std::isfinite(f.result.df) && std::isfinite(f.result.ddf) &&
        f.result.grad_df_qd.allFinite() && f.result.grad_sdf_q.allFinite()))
    throw py::value_error("q, qd, obstacles: the field overflowed (not finite)");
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

void bind_cloud_and_result(py::module_& m) {
  py::class_<PyCloud>(m, "PointCloud",
                      "Obstacle points (m, base frame) with weights. The rows of a (3, N) float64 "
                      "array in C order, or the columns of an (N, 3) one in Fortran order, are "
                      "used where they are (no copy, the array kept alive); an (N, 3) array in C "
                      "order is copied once, here. Evaluations then pass it without a copy.")
      .def(py::init(&make_cloud), py::arg("points"), py::arg("weights") = py::none(),
           "points: (3, N) or (N, 3) obstacle points (m, base frame); weights: (N,) each "
           "point's weight in the field (None: 1 each), finite and >= 0.")
      .def(py::pickle([](const PyCloud& c) { return py::make_tuple(c.points, c.weights); },
                      [](const py::tuple& t) {
                        if (t.size() != 2)
                          throw py::value_error("PointCloud state: expected (points, weights)");
                        return make_cloud(py::object(t[0]), py::object(t[1]));
                      }))
      .def("__len__", [](const PyCloud& c) { return c.view.n; })
      .def_property_readonly(
          "points", [](const PyCloud& c) { return c.points; },
          "The array the points are read from (shares its memory).")
      .def_property_readonly(
          "weights", [](const PyCloud& c) { return c.weights; },
          "Each point's weight in the field, an (N,) array.");

  // The field.
  py::class_<PyFieldResult>(m, "FieldResult",
                            "The danger field of a robot state (paper eqs. 1-4): sdf, ddf, df; "
                            "grad_sdf_q = dSDF/dq, grad_df_qd = dDF/dqd (size dof); "
                            "min_clearance (m, inf without obstacles); pairs (per link and "
                            "obstacle primitive).")
      .def(py::pickle(&result_state, &result_of_state))
      .def_readonly("sdf", &PyFieldResult::sdf, "The static field (eq. 2), summed over the pairs.")
      .def_readonly("ddf", &PyFieldResult::ddf, "The kinetic field (eq. 3), summed over the pairs.")
      .def_readonly("df", &PyFieldResult::df, "The danger field sdf + ddf (eq. 4).")
      .def_property_readonly(
          "grad_sdf_q",
          [](PyFieldResult& r) { return cached_array(r.grad_sdf_q_array, r.grad_sdf_q); },
          "dSDF/dq (per rad or m), a read-only (dof,) array.")
      .def_property_readonly(
          "grad_df_qd",
          [](PyFieldResult& r) { return cached_array(r.grad_df_qd_array, r.grad_df_qd); },
          "dDF/dqd (per rad/s or m/s), a read-only (dof,) array.")
      .def_readonly("min_clearance", &PyFieldResult::min_clearance,
                    "The least clearance, link surface to obstacle surface (m; inf: none).")
      .def_readonly("min_clearance_pair", &PyFieldResult::min_clearance_pair,
                    "The index in pairs of the least clearance's pair (-1: none).")
      .def_property_readonly(
          "pairs",
          [](PyFieldResult& r) {
            if (!r.pairs_dict) r.pairs_dict = make_pairs_dict(r);
            return DictResult(r.pairs_dict);
          },
          "Per (link, primitive) pair: link, link_name, obstacle (its index), "
          "point (the obstacle's point closest to the link, m), distance "
          "(axis to point, m), clearance (m), sdf, ddf; arrays.")
      .def("__repr__", [](const PyFieldResult& r) {
        return "<dangerfield.FieldResult df=" + std::to_string(r.df) +
               " min_clearance=" + std::to_string(r.min_clearance) + ">";
      });
}

void bind_danger_field(py::module_& m) {
  py::class_<PyField>(m, "DangerField",
                      "The danger field of a robot with a workspace sized once. One call at a "
                      "time on one field (others wait); threads with their own fields run in "
                      "parallel (the GIL is released).")
      // Sizes as Python ints of any size: out of range is the named ValueError.
      .def(py::init([](const std::shared_ptr<Robot>& robot, ConfigArg params,
                       const py::int_& max_obstacles, const py::int_& max_cloud_points) {
             const int obstacles = int_in(max_obstacles, "max_obstacles", 0, 1000000, "1000000");
             const int cloud = int_in(max_cloud_points, "max_cloud_points", 0, 100000000, "10^8");
             return std::make_unique<PyField>(robot->model, field_params(params), obstacles, cloud);
           }),
           py::arg("robot"), py::arg("params") = py::none(), py::arg("max_obstacles") = 64,
           py::arg("max_cloud_points") = 0,
           "params: a dict of the YAML `field:` keys (k1, k2, lambda1, lambda2, lambda3, d_min, "
           "quadrature_order); None: the defaults.")
      .def(
          "evaluate",
          [](PyField& f, ArrayArg q, OptionalArrayArg qd, ObstaclesArg obstacles, CloudArg cloud,
             double growth_m, double cutoff_m, double exact_ratio,
             const std::string& cloud_precision) {
            CloudParams cp;
            cp.cutoff_m = cutoff_m;
            cp.exact_ratio = exact_ratio;
            if (!cloud_precision_from_string(cloud_precision, cp.precision))
              throw Error("cloud_precision",
                          "\"double\" or \"float32\", got " + io::excerpt(cloud_precision));
            cp.validate();
            return evaluate(f, q, qd, obstacles, cloud_of(cloud), growth_m, cp);
          },
          py::arg("q"), py::arg("qd") = py::none(), py::arg("obstacles") = py::list(),
          py::arg("cloud") = py::none(), py::arg("growth_m") = 0.0,
          py::arg("cutoff_m") = std::numeric_limits<double>::infinity(),
          py::arg("exact_ratio") = CloudParams{}.exact_ratio, py::arg("cloud_precision") = "double",
          "The field at joints q (rad) and velocities qd (rad/s; None: zeros) against a list "
          "of obstacles and an optional PointCloud, every primitive grown by growth_m (m); the "
          "cloud's far points in \"double\" (the reference) or \"float32\" (about 3x faster, "
          "relative error below 1e-6 on the field, 1e-5 on its gradients). "
          "Raises ValueError for NaN/Inf or more primitives than max_obstacles.")
      .def(
          "field_at",
          [](PyField& f, ArrayArg q, OptionalArrayArg qd, ArrayArg points) {
            const int n = f.model->dof();
            const auto [qa, qda] = query_state(f, q, qd);
            const Eigen::Map<const VecX> qdv(qda.data(), n);
            const Array p = as_array(points, "points", {-1, 3});
            for (py::ssize_t i = 0; i < 3 * p.shape(0); ++i)
              if (!std::isfinite(p.data()[i]))
                throw py::value_error("points: expected finite values (non-finite input)");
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
            return ArrayPairResult(py::make_tuple(sdf, ddf));
          },
          py::arg("q"), py::arg("qd"), py::arg("points"),
          "The robot's static and kinetic field at points of space (an (N, 3) array, m) for "
          "joints q (rad) and velocities qd (rad/s; None: zeros): (sdf, ddf), two (N,) arrays "
          "(Fig. 1 of the paper). Raises ValueError for NaN/Inf or |q| > 100, |qd| > 1000, as "
          "evaluate.")
      .def_property_readonly(
          "robot_name", [](const PyField& f) { return f.model->name(); },
          "The name of the robot it was made for.")
      .def_property_readonly(
          "max_obstacles", [](const PyField& f) { return f.field.max_obstacles(); },
          "The most obstacle primitives one evaluation takes (its workspace's size).");

  // The benchmark's baseline (bench/python_overhead.py): the C++ work of
  // DangerField.evaluate n times in a loop, without Python; seconds per call.
}

void bind_field_functions(py::module_& m) {
  m.def(
      "_evaluate_loop",
      [](PyField& f, ArrayArg q, OptionalArrayArg qd, ObstaclesArg obstacles, CloudArg cloud_arg,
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
      [](const std::shared_ptr<Robot>& robot, ArrayArg q, OptionalArrayArg qd,
         ObstaclesArg obstacles, ConfigArg params, CloudArg cloud_arg) {
        const PyCloud* cloud = cloud_of(cloud_arg);
        PyField f(robot->model, field_params(params),
                  obstacles.is_none() ? 0 : static_cast<int>(py::len(obstacles)),
                  cloud == nullptr ? 0 : static_cast<int>(cloud->view.n));
        return evaluate(f, q, qd, obstacles, cloud, 0.0, CloudParams{});
      },
      py::arg("robot"), py::arg("q"), py::arg("qd") = py::none(), py::arg("obstacles") = py::list(),
      py::arg("params") = py::none(), py::arg("cloud") = py::none(),
      "The field of robot at joints q (rad) and velocities qd (rad/s; None: zeros) against a "
      "list of obstacles and an optional PointCloud, with params a dict of the YAML `field:` "
      "keys (None: the defaults): a FieldResult, from a DangerField made for the call. Raises "
      "ValueError as DangerField.evaluate.");

  m.def(
      "eval",
      [](SpecArg query, const std::string& source) {
        const nlohmann::json doc = io::parse_json_strict(json_text(query, source), source);
        std::string answer;
        {
          py::gil_scoped_release release;
          const auto e = io::evaluate_field_query(doc, source);
          answer = io::eval_answer_json(*e).dump();
        }
        return DictResult(py::module_::import("json").attr("loads")(answer));
      },
      py::arg("query"), py::arg("source") = "query",
      "`dangerfield eval` on a query dict (docs/formats.md, 'Eval queries'): the same answer "
      "as a dict. Mesh files are relative to the working directory.");
}

}  // namespace

void bind_field(py::module_& m) {
  bind_cloud_and_result(m);
  bind_danger_field(m);
  bind_field_functions(m);
}

}  // namespace dangerfield::python
