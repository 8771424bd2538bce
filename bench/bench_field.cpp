// The danger field with both gradients: the paper's person, the analytic
// gradients against finite differences of the same code, closed form against
// quadrature, and the cost per link-point pair for point clouds.
#include <benchmark/benchmark.h>

#include "dangerfield/danger_field.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "test_util.hpp"

namespace {

using namespace dangerfield;

using testing::paper_person;

struct Setup {
  RobotModel model = io::load_robot("irb140");
  RobotData data{model};
  std::vector<VecX> qs, qds;
  explicit Setup(std::uint64_t seed) {
    testing::Rng rng(seed);
    for (int i = 0; i < 64; ++i) {
      qs.push_back(rng.config(model));
      VecX qd(model.dof());
      for (int k = 0; k < model.dof(); ++k) qd[k] = rng.uniform(-1.0, 1.0);
      qds.push_back(qd);
    }
  }
};

// The paper's person (6 primitives), and the same with legs (10: the
// default body): the legs' cost (state.range(0) = 1).
void BM_FieldSkeleton(benchmark::State& state) {
  Setup s(21);
  const auto person = state.range(0) == 0 ? paper_person() : testing::person_with_legs();
  const DangerField field(s.model, FieldParams{}, static_cast<int>(person.size()));
  FieldResult r = field.make_result();
  std::size_t i = 0;
  for (auto _ : state) {
    forward_kinematics(s.model, s.data, s.qs[i]);
    compute_link_jacobians(s.model, s.data);
    benchmark::DoNotOptimize(field.evaluate(s.data, s.qds[i], person, r));
    benchmark::DoNotOptimize(r.grad_sdf_q.data());
    i = (i + 1) & 63;
  }
}

// The baseline a user would write: plain quadrature (no closed forms, one
// Gauss-Legendre rule of the same order over the whole link is what the
// library does far from the link) and central differences for both gradients.
void BM_FieldNaive(benchmark::State& state) {
  Setup s(21);
  const auto person = paper_person();
  FieldParams p;
  p.use_closed_forms = false;
  const DangerField field(s.model, p, static_cast<int>(person.size()));
  FieldResult r = field.make_result();
  VecX grad_q(s.model.dof()), grad_qd(s.model.dof());
  constexpr double h = 1e-6;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto df = [&](const VecX& q, const VecX& qd, bool kinetic) {
      forward_kinematics(s.model, s.data, q);
      compute_link_jacobians(s.model, s.data);
      (void)field.evaluate(s.data, qd, person, r);
      return kinetic ? r.ddf : r.sdf;
    };
    for (int k = 0; k < s.model.dof(); ++k) {
      VecX qp = s.qs[i], qm = s.qs[i], vp = s.qds[i], vm = s.qds[i];
      qp[k] += h, qm[k] -= h, vp[k] += h, vm[k] -= h;
      grad_q[k] = (df(qp, s.qds[i], false) - df(qm, s.qds[i], false)) / (2 * h);
      grad_qd[k] = (df(s.qs[i], vp, true) - df(s.qs[i], vm, true)) / (2 * h);
    }
    benchmark::DoNotOptimize(df(s.qs[i], s.qds[i], false));
    benchmark::DoNotOptimize(grad_q.data());
    benchmark::DoNotOptimize(grad_qd.data());
    i = (i + 1) & 63;
  }
}

// One link against one point 0.1-0.6 m away: the static part alone.
void static_part(benchmark::State& state, bool closed) {
  testing::Rng rng(22);
  std::vector<Vec3> points;
  for (int i = 0; i < 256; ++i)
    points.push_back(Vec3(0.2, 0, 0) + rng.unit() * rng.uniform(0.1, 0.6));
  FieldParams p;
  p.use_closed_forms = closed;
  const GaussLegendre rule(p.quadrature_order);
  const Segment link{{0, 0, 0}, {0.4, 0, 0}};
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(link_field(link, Vec3::Zero(), Vec3::Zero(), points[i], p, rule).sdf);
    i = (i + 1) & 255;
  }
}
void BM_StaticClosedForm(benchmark::State& state) { static_part(state, true); }
void BM_StaticQuadrature(benchmark::State& state) { static_part(state, false); }

// N points around the robot, each an obstacle point for every link.
// A cloud around the arm: each point an obstacle point for every link.
std::vector<Vec3> cloud_points(int n) {
  testing::Rng rng(24);
  std::vector<Vec3> points;
  for (int i = 0; i < n; ++i) points.push_back(Vec3(0.8, 0.0, 0.8) + rng.vec3(0.4));
  return points;
}

void set_pair_counters(benchmark::State& state, const RobotModel& model, int n) {
  state.SetItemsProcessed(state.iterations() * n * static_cast<long>(model.links().size()));
  state.counters["ns_per_pair"] = benchmark::Counter(
      static_cast<double>(n) * static_cast<double>(model.links().size()),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

// The cloud through evaluate_cloud(): the vectorised fixed rule, the graded
// integration near the links.
void field_cloud(benchmark::State& state, CloudPrecision precision) {
  Setup s(23);
  const int n = static_cast<int>(state.range(0));
  PointCloud cloud;
  for (const Vec3& p : cloud_points(n)) cloud.push_back(p);
  const DangerField field(s.model, FieldParams{}, 0);
  CloudWorkspace ws(cloud.size());
  FieldResult r = field.make_result();
  forward_kinematics(s.model, s.data, s.qs[0]);
  compute_link_jacobians(s.model, s.data);
  CloudStats st;
  CloudParams cp;
  cp.precision = precision;
  for (auto _ : state) {
    benchmark::DoNotOptimize(field.evaluate_cloud(s.data, s.qds[0], cloud, cp, ws, r, false, &st));
    benchmark::DoNotOptimize(r.grad_df_qd.data());
  }
  set_pair_counters(state, s.model, n);
  state.counters["exact_share"] =
      static_cast<double>(st.exact) / static_cast<double>(st.exact + st.fast + st.cut);
}

void BM_FieldCloud(benchmark::State& state) { field_cloud(state, CloudPrecision::kDouble); }
// The single-precision fast points (CloudPrecision::kFloat32): against
// BM_FieldCloud of the same run.
void BM_FieldCloudFloat32(benchmark::State& state) { field_cloud(state, CloudPrecision::kFloat32); }

// Baseline: the same points as Point primitives through evaluate().
void BM_FieldCloudAsPrimitives(benchmark::State& state) {
  Setup s(23);
  const int n = static_cast<int>(state.range(0));
  std::vector<Obstacle> cloud;
  for (const Vec3& p : cloud_points(n)) cloud.push_back(Point{p});
  const DangerField field(s.model, FieldParams{}, n);
  FieldResult r = field.make_result();
  forward_kinematics(s.model, s.data, s.qs[0]);
  compute_link_jacobians(s.model, s.data);
  for (auto _ : state) {
    benchmark::DoNotOptimize(field.evaluate(s.data, s.qds[0], cloud, r));
    benchmark::DoNotOptimize(r.grad_df_qd.data());
  }
  set_pair_counters(state, s.model, n);
}

BENCHMARK(BM_FieldSkeleton)->Arg(0)->Arg(1);
BENCHMARK(BM_FieldNaive);
BENCHMARK(BM_StaticClosedForm);
BENCHMARK(BM_StaticQuadrature);
BENCHMARK(BM_FieldCloud)
    ->Arg(100)
    ->Arg(1000)
    ->Arg(10000)
    ->Arg(100000)
    ->Arg(300000)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FieldCloudFloat32)
    ->Arg(100)
    ->Arg(1000)
    ->Arg(10000)
    ->Arg(100000)
    ->Arg(300000)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FieldCloudAsPrimitives)
    ->Arg(100)
    ->Arg(1000)
    ->Arg(10000)
    ->Unit(benchmark::kMicrosecond);

}  // namespace
