// Point clouds: the vectorised fixed rule against the exact graded
// integration, gradients against central differences, weights, the cut-off's
// error bound, voxel down-sampling, and degenerate inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "dangerfield/danger_field.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "field_reference.hpp"
#include "test_util.hpp"

namespace dangerfield {
namespace {

using testing::Rng;
using testing::test_count;
using namespace testing;  // the field references

const RobotModel& irb140() {
  static const RobotModel model = io::load_robot("irb140");
  return model;
}

struct State {
  RobotData data{irb140()};
  VecX q, qd;
  void at(const VecX& q_, const VecX& qd_) {
    q = q_;
    qd = qd_;
    forward_kinematics(irb140(), data, q);
    compute_link_jacobians(irb140(), data);
  }
};

State random_state(Rng& rng) {
  State s;
  VecX qd(6);
  for (int k = 0; k < 6; ++k)
    qd[k] = rng.uniform(-1, 1) * irb140().joints()[static_cast<std::size_t>(k)].limits.velocity;
  s.at(rng.config(irb140()), qd);
  return s;
}

// Points around the arm: a box from the base to beyond the reach.
PointCloud random_cloud(Rng& rng, int n) {
  PointCloud c;
  for (int i = 0; i < n; ++i) c.push_back(Vec3(0.3, 0.0, 0.6) + rng.vec3(0.9));
  return c;
}

double rel(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-12); }
double rel(const VecX& a, const VecX& b) {
  return (a - b).lpNorm<Eigen::Infinity>() / std::max(b.lpNorm<Eigen::Infinity>(), 1e-12);
}

TEST(PointCloud, AllExactIsTheFieldOfThePointsAsPrimitives) {
  Rng rng(1);
  const DangerField field(irb140(), FieldParams{}, 200);
  FieldResult a = field.make_result(), b = field.make_result();
  CloudWorkspace ws(200);
  CloudParams all_exact;
  all_exact.exact_ratio = 1e9;
  for (int c = 0; c < test_count(50); ++c) {
    const State s = random_state(rng);
    const PointCloud cloud = random_cloud(rng, 200);
    std::vector<Obstacle> points;
    for (std::size_t i = 0; i < cloud.size(); ++i) points.push_back(Point{cloud.point(i)});
    ASSERT_EQ(field.evaluate(s.data, s.qd, points, a), FieldStatus::kOk);
    CloudStats st;
    ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, cloud, all_exact, ws, b, false, &st),
              FieldStatus::kOk);
    EXPECT_EQ(st.fast, 0);
    EXPECT_LT(rel(b.sdf, a.sdf), 1e-12);
    EXPECT_LT(rel(b.ddf, a.ddf), 1e-12);
    EXPECT_LT(rel(b.grad_sdf_q, a.grad_sdf_q), 1e-12);
    EXPECT_LT(rel(b.grad_df_qd, a.grad_df_qd), 1e-12);
    EXPECT_NEAR(b.min_clearance, a.min_clearance, 1e-12);
  }
}

// The static part (qd = 0) against link_field()'s closed forms.
TEST(PointCloud, FixedRuleStaticPartMatchesTheClosedFormsAwayFromTheAxis) {
  Rng rng(2);
  const DangerField field(irb140(), FieldParams{}, 1);
  FieldResult fast = field.make_result(), exact = field.make_result();
  CloudWorkspace ws(1);
  CloudParams all_exact;
  all_exact.exact_ratio = 1e9;
  double worst = 0.0;
  long fast_pairs = 0;
  for (int c = 0; c < test_count(20000); ++c) {
    State s = random_state(rng);
    s.qd.setZero();
    PointCloud one;
    one.push_back(Vec3(0.3, 0.0, 0.6) + rng.vec3(0.9));
    CloudStats st;
    ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, one, {}, ws, fast, false, &st), FieldStatus::kOk);
    ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, one, all_exact, ws, exact), FieldStatus::kOk);
    fast_pairs += st.fast;
    const double e = std::max(rel(fast.sdf, exact.sdf), rel(fast.grad_sdf_q, exact.grad_sdf_q));
    worst = std::max(worst, e);
    ASSERT_LT(e, 1e-4) << "case " << c;
  }
  std::printf("static part: %ld fast pairs, worst relative error (SDF, dSDF/dq) %.2e\n", fast_pairs,
              worst);
  EXPECT_GT(fast_pairs, test_count(20000));  // most pairs took the fast path
}

// The kinetic part and dDF/dqd against an independent adaptive integration
// that splits where |v(s)| is least (fast points only: exact_ratio 0.2).
TEST(PointCloud, FixedRuleKineticPartMatchesAdaptiveIntegration) {
  Rng rng(8);
  const FieldParams fp;
  const DangerField field(irb140(), fp, 1);
  FieldResult fast = field.make_result(), graded = field.make_result();
  CloudWorkspace ws(1);
  CloudParams never_exact;
  never_exact.exact_ratio = 0.0;
  CloudParams all_exact;
  all_exact.exact_ratio = 1e9;
  double worst_fast = 0.0, worst_graded = 0.0;
  int cases = 0;
  while (cases < test_count(2000)) {
    const State s = random_state(rng);
    const Vec3 r = Vec3(0.3, 0.0, 0.6) + rng.vec3(0.9);
    // Only points the fixed rule takes for every link.
    bool far = true;
    for (const Segment& l : s.data.link_segments)
      far = far && closest_points(l, r).distance >= 0.2 * (l.b - l.a).norm();
    if (!far) continue;
    ++cases;
    double ref = 0.0;
    VecX ref_grad = VecX::Zero(6);
    for (std::size_t i = 0; i < s.data.link_segments.size(); ++i) {
      const Segment& l = s.data.link_segments[i];
      const Vec3 va = s.data.link_jacobian_a[i] * s.qd, vb = s.data.link_jacobian_b[i] * s.qd;
      const auto k = with_velocity_kink(kinks(l, r, fp.d_min), va, vb);
      ref += adaptive_pieces([&](double t) { return kinetic_integrand(l, va, vb, r, fp, t); }, k,
                             1e-12);
      // d/dv of k2 |d|^-2 (|v| + u.v) is k2 |d|^-2 (v/|v| + u); v = (1 - s) va + s vb.
      Vec3 dva, dvb;
      for (int c = 0; c < 3; ++c) {
        const auto dg = [&, c](double t, bool b_end) {
          const Vec3 d = r - (l.a + t * (l.b - l.a));
          const Vec3 v = (1 - t) * va + t * vb;
          const double nv = v.norm();
          const double g = (nv > 0.0 ? v[c] / nv : 0.0) + d[c] / d.norm();
          return fp.k2 * g / d.squaredNorm() * (b_end ? t : 1 - t);
        };
        dva[c] = adaptive_pieces([&](double t) { return dg(t, false); }, k, 1e-12);
        dvb[c] = adaptive_pieces([&](double t) { return dg(t, true); }, k, 1e-12);
      }
      ref_grad +=
          s.data.link_jacobian_a[i].transpose() * dva + s.data.link_jacobian_b[i].transpose() * dvb;
    }
    PointCloud one;
    one.push_back(r);
    ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, one, never_exact, ws, fast), FieldStatus::kOk);
    ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, one, all_exact, ws, graded), FieldStatus::kOk);
    const double e_fast = std::max(rel(fast.ddf, ref), rel(fast.grad_df_qd, ref_grad));
    const double e_graded = std::max(rel(graded.ddf, ref), rel(graded.grad_df_qd, ref_grad));
    worst_fast = std::max(worst_fast, e_fast);
    worst_graded = std::max(worst_graded, e_graded);
    // link_field()'s own standard near a velocity kink (test_danger_field.cpp).
    ASSERT_LT(e_fast, 2e-3) << "case " << cases;
  }
  std::printf("kinetic part and dDF/dqd, worst relative error: fixed rule %.2e, graded %.2e\n",
              worst_fast, worst_graded);
}

// CloudPrecision::kFloat32 against the double path on the same clouds: the
// bound of docs/benchmarks.md ("Point clouds in single precision"), with
// and without a cut-off, weights, points near the links (exact in both) and
// a cloud far from the base (its coordinates made relative in double first).
TEST(PointCloud, SinglePrecisionStaysWithinItsBoundOfTheDoublePath) {
  Rng rng(32);
  const DangerField field(irb140(), FieldParams{}, 0);
  CloudWorkspace ws(20000);
  FieldResult d = field.make_result(), f = field.make_result();
  double worst_sdf = 0.0, worst_ddf = 0.0, worst_gs = 0.0, worst_gd = 0.0, worst_clear = 0.0;
  for (int c = 0; c < test_count(60); ++c) {
    const State s = random_state(rng);
    const int n = rng.integer(1, 20000);
    PointCloud cloud = random_cloud(rng, n);
    if (c % 3 == 1)
      for (double& w : cloud.w) w = rng.uniform(0.0, 5.0);
    CloudParams dp;
    if (c % 2 == 1) dp.cutoff_m = rng.uniform(0.2, 1.5);
    CloudParams fp = dp;
    fp.precision = CloudPrecision::kFloat32;
    CloudStats ds, fs;
    ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, cloud, dp, ws, d, false, &ds), FieldStatus::kOk);
    ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, cloud, fp, ws, f, false, &fs), FieldStatus::kOk);
    // The same points are exact, fast and cut but at the boundaries' rounding.
    EXPECT_LE(std::abs(fs.exact - ds.exact), 2 + ds.exact / 1000) << c;
    EXPECT_LE(std::abs(fs.cut - ds.cut), 2 + ds.cut / 1000) << c;
    worst_sdf = std::max(worst_sdf, rel(f.sdf, d.sdf));
    worst_ddf = std::max(worst_ddf, rel(f.ddf, d.ddf));
    worst_gs = std::max(worst_gs, rel(f.grad_sdf_q, d.grad_sdf_q));
    worst_gd = std::max(worst_gd, rel(f.grad_df_qd, d.grad_df_qd));
    if (std::isfinite(d.min_clearance))
      worst_clear = std::max(worst_clear, std::abs(f.min_clearance - d.min_clearance));
  }
  std::printf(
      "float32 against double, worst relative error: SDF %.2e, DDF %.2e, dSDF/dq %.2e, "
      "dDF/dqd %.2e; least clearance %.2e m\n",
      worst_sdf, worst_ddf, worst_gs, worst_gd, worst_clear);
  // Seen: 1.8e-8, 3.2e-8, 1.7e-7, 3.2e-8 and 6.6e-9 m over 60 clouds.
  EXPECT_LT(worst_sdf, 1e-6);
  EXPECT_LT(worst_ddf, 1e-6);
  EXPECT_LT(worst_gs, 1e-5);
  EXPECT_LT(worst_gd, 1e-5);
  EXPECT_LT(worst_clear, 1e-7);
  // Far from the base (10 km): the points' digits survive.
  const Vec3 far(1e4, -1e4, 0.0);
  RobotData moved(irb140());
  const State s = random_state(rng);
  PointCloud cloud = random_cloud(rng, 5000);
  for (std::size_t k = 0; k < cloud.size(); ++k) {
    cloud.x[k] += far.x();
    cloud.y[k] += far.y();
  }
  moved = s.data;
  for (Segment& l : moved.link_segments) l = {l.a + far, l.b + far};
  CloudParams fp;
  fp.precision = CloudPrecision::kFloat32;
  ASSERT_EQ(field.evaluate_cloud(moved, s.qd, cloud, {}, ws, d), FieldStatus::kOk);
  ASSERT_EQ(field.evaluate_cloud(moved, s.qd, cloud, fp, ws, f), FieldStatus::kOk);
  EXPECT_LT(rel(f.sdf, d.sdf), 1e-6);
  EXPECT_LT(rel(f.ddf, d.ddf), 1e-6);
  // Beyond float's range (a point 1e35 m away, a weight of 1e31) the call
  // takes the double path: the same bits, no undefined conversion.
  for (const bool weight : {false, true}) {
    PointCloud odd = random_cloud(rng, 100);
    (weight ? odd.w[7] : odd.x[7]) = weight ? 1e31 : 1e35;
    ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, odd, {}, ws, d), FieldStatus::kOk);
    ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, odd, fp, ws, f), FieldStatus::kOk);
    EXPECT_EQ(f.sdf, d.sdf);
    EXPECT_EQ(f.ddf, d.ddf);
    EXPECT_EQ(f.grad_df_qd, d.grad_df_qd);
  }
  // An invalid cloud is refused as in double: NaN, infinity, a negative weight.
  for (int bad = 0; bad < 3; ++bad) {
    PointCloud odd = random_cloud(rng, 100);
    if (bad == 0) odd.y[3] = std::numeric_limits<double>::quiet_NaN();
    if (bad == 1) odd.z[3] = std::numeric_limits<double>::infinity();
    if (bad == 2) odd.w[3] = -1.0;
    EXPECT_EQ(field.evaluate_cloud(s.data, s.qd, odd, fp, ws, f), FieldStatus::kNonFiniteInput);
  }
}

TEST(PointCloud, GradientsMatchCentralDifferences) {
  Rng rng(3);
  const DangerField field(irb140(), FieldParams{}, 300);
  FieldResult r = field.make_result(), p = field.make_result(), m = field.make_result();
  CloudWorkspace ws(300);
  const CloudParams cp;
  constexpr double h = 1e-7;
  for (int c = 0; c < test_count(100); ++c) {
    State s = random_state(rng);
    PointCloud cloud = random_cloud(rng, 300);
    for (double& w : cloud.w) w = rng.uniform(0.5, 2.0);
    ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, cloud, cp, ws, r), FieldStatus::kOk);
    VecX fd_q(6), fd_qd(6);
    for (int k = 0; k < 6; ++k) {
      State t = s;
      VecX q = s.q, qd = s.qd;
      q[k] += h;
      t.at(q, s.qd);
      ASSERT_EQ(field.evaluate_cloud(t.data, t.qd, cloud, cp, ws, p), FieldStatus::kOk);
      q[k] -= 2 * h;
      t.at(q, s.qd);
      ASSERT_EQ(field.evaluate_cloud(t.data, t.qd, cloud, cp, ws, m), FieldStatus::kOk);
      fd_q[k] = (p.sdf - m.sdf) / (2 * h);
      qd[k] += h;
      ASSERT_EQ(field.evaluate_cloud(s.data, qd, cloud, cp, ws, p), FieldStatus::kOk);
      qd[k] -= 2 * h;
      ASSERT_EQ(field.evaluate_cloud(s.data, qd, cloud, cp, ws, m), FieldStatus::kOk);
      fd_qd[k] = (p.df - m.df) / (2 * h);
    }
    // A point changing sides of the exact/fast boundary between the two
    // evaluations would show as a 1e-4 jump: none did at these steps. The
    // fixed rule splits where |v(s)| is least, which moves with qd: its
    // dDF/dqd is the integral's derivative (to 8e-4, the test above) and
    // differs from the rule's own by up to ~6e-6.
    EXPECT_LT((r.grad_sdf_q - fd_q).lpNorm<Eigen::Infinity>() /
                  std::max(1.0, fd_q.lpNorm<Eigen::Infinity>()),
              1e-6)
        << "case " << c;
    EXPECT_LT((r.grad_df_qd - fd_qd).lpNorm<Eigen::Infinity>() /
                  std::max(1.0, fd_qd.lpNorm<Eigen::Infinity>()),
              2e-5)
        << "case " << c;
  }
}

TEST(PointCloud, AWeightIsThatManyCopies) {
  Rng rng(4);
  const DangerField field(irb140(), FieldParams{}, 30);
  FieldResult a = field.make_result(), b = field.make_result();
  CloudWorkspace ws(30);
  const State s = random_state(rng);
  const PointCloud base = random_cloud(rng, 10);
  PointCloud weighted = base, copies;
  for (std::size_t i = 0; i < base.size(); ++i) {
    weighted.w[i] = 3.0;
    for (int c = 0; c < 3; ++c) copies.push_back(base.point(i));
  }
  ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, weighted, {}, ws, a), FieldStatus::kOk);
  ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, copies, {}, ws, b), FieldStatus::kOk);
  EXPECT_LT(rel(a.df, b.df), 1e-12);
  EXPECT_LT(rel(a.grad_sdf_q, b.grad_sdf_q), 1e-12);
  EXPECT_LT(rel(a.grad_df_qd, b.grad_df_qd), 1e-12);
}

TEST(PointCloud, CutOffErrsWithinItsBound) {
  Rng rng(5);
  const DangerField field(irb140(), FieldParams{}, 2000);
  FieldResult all = field.make_result(), cut = field.make_result();
  CloudWorkspace ws(2000);
  const FieldParams fp;
  for (const double radius : {0.3, 0.6, 1.0}) {
    CloudParams cp;
    cp.cutoff_m = radius;
    for (int c = 0; c < test_count(20); ++c) {
      const State s = random_state(rng);
      const PointCloud cloud = random_cloud(rng, 2000);
      CloudStats st;
      ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, cloud, {}, ws, all), FieldStatus::kOk);
      ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, cloud, cp, ws, cut, false, &st),
                FieldStatus::kOk);
      // The bound of CloudParams::cutoff_m, with the fastest link end.
      double v_max = 0.0;
      for (std::size_t i = 0; i < irb140().links().size(); ++i)
        v_max = std::max({v_max, (s.data.link_jacobian_a[i] * s.qd).norm(),
                          (s.data.link_jacobian_b[i] * s.qd).norm()});
      const double sdf_bound = static_cast<double>(st.cut) * fp.k1 / radius;
      const double ddf_bound =
          static_cast<double>(st.cut) * 2.0 * fp.k2 * v_max / (radius * radius);
      EXPECT_GE(all.sdf - cut.sdf, -1e-12);
      EXPECT_LE(all.sdf - cut.sdf, sdf_bound + 1e-12);
      EXPECT_LE(std::abs(all.ddf - cut.ddf), ddf_bound + 1e-12);
      EXPECT_GT(st.cut, 0);
    }
  }
}

TEST(VoxelFilter, KeepsTheWeightAndMovesPointsLessThanAVoxelDiagonal) {
  Rng rng(6);
  const double voxel = 0.05;
  VoxelFilter filter(voxel, 20000);
  PointCloud in = random_cloud(rng, 20000), out;
  out.reserve(20000);
  ASSERT_TRUE(filter.filter(in, out));
  double w_in = 0.0, w_out = 0.0;
  for (const double w : in.w) w_in += w;
  for (const double w : out.w) w_out += w;
  EXPECT_NEAR(w_out, w_in, 1e-9);
  EXPECT_LT(out.size(), in.size());
  // Every input point is within sqrt(3) voxels of its voxel's centroid.
  for (std::size_t i = 0; i < in.size(); i += 97) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < out.size(); ++j)
      best = std::min(best, (out.point(j) - in.point(i)).norm());
    EXPECT_LE(best, std::sqrt(3.0) * voxel + 1e-12);
  }
  // The field of the filtered cloud stays close to the original's.
  const DangerField field(irb140(), FieldParams{}, 20000);
  FieldResult a = field.make_result(), b = field.make_result();
  CloudWorkspace ws(20000);
  const State s = random_state(rng);
  ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, in, {}, ws, a), FieldStatus::kOk);
  ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, out, {}, ws, b), FieldStatus::kOk);
  std::printf("voxel %.2f m: %zu -> %zu points, DF %.4g -> %.4g (%.2f %%)\n", voxel, in.size(),
              out.size(), a.df, b.df, 100.0 * (b.df - a.df) / a.df);
  EXPECT_LT(rel(b.df, a.df), 0.05);
  // Too many points, or too far: refused.
  VoxelFilter small(voxel, 10);
  EXPECT_FALSE(small.filter(in, out));
  EXPECT_TRUE(out.empty());
  PointCloud far;
  far.push_back(Vec3(1e6, 0, 0));
  EXPECT_FALSE(filter.filter(far, out));
  EXPECT_THROW(VoxelFilter(0.0, 10), std::invalid_argument);
}

TEST(PointCloud, DegenerateInputs) {
  Rng rng(7);
  const DangerField field(irb140(), FieldParams{}, 10);
  FieldResult r = field.make_result();
  CloudWorkspace ws(10);
  const State s = random_state(rng);
  // Empty: no field, no clearance.
  ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, PointCloud{}, {}, ws, r), FieldStatus::kOk);
  EXPECT_EQ(r.df, 0.0);
  EXPECT_TRUE(std::isinf(r.min_clearance));
  // A point on a link's axis and one at a link end: clamped, finite.
  PointCloud on;
  on.push_back(0.5 * (s.data.link_segments[1].a + s.data.link_segments[1].b));
  on.push_back(s.data.link_segments[2].b);
  ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, on, {}, ws, r), FieldStatus::kOk);
  EXPECT_TRUE(std::isfinite(r.df) && r.grad_sdf_q.allFinite() && r.grad_df_qd.allFinite());
  EXPECT_LT(r.min_clearance, 0.0);
  // Zero weight: nothing.
  PointCloud zero = on;
  zero.w.assign(zero.size(), 0.0);
  ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, zero, {}, ws, r), FieldStatus::kOk);
  EXPECT_EQ(r.df, 0.0);
  // NaN, Inf, a negative weight, mismatched arrays, too many points.
  for (int bad = 0; bad < 4; ++bad) {
    PointCloud c = on;
    if (bad == 0) c.x[0] = std::numeric_limits<double>::quiet_NaN();
    if (bad == 1) c.z[1] = std::numeric_limits<double>::infinity();
    if (bad == 2) c.w[0] = -1.0;
    if (bad == 3) c.y.pop_back();
    EXPECT_EQ(field.evaluate_cloud(s.data, s.qd, c, {}, ws, r), FieldStatus::kNonFiniteInput)
        << bad;
  }
  EXPECT_EQ(field.evaluate_cloud(s.data, s.qd, random_cloud(rng, 11), {}, ws, r),
            FieldStatus::kTooManyObstacles);
  // Accumulating onto the primitives' field adds.
  FieldResult prim = field.make_result();
  const std::vector<Obstacle> ball{Sphere{Vec3(0.6, 0.2, 0.7), 0.1}};
  ASSERT_EQ(field.evaluate(s.data, s.qd, ball, prim), FieldStatus::kOk);
  const double df_ball = prim.df;
  ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, on, {}, ws, r), FieldStatus::kOk);
  ASSERT_EQ(field.evaluate_cloud(s.data, s.qd, on, {}, ws, prim, true), FieldStatus::kOk);
  EXPECT_NEAR(prim.df, df_ball + r.df, 1e-9 * prim.df);
  EXPECT_THROW((CloudParams{0.0, 0.15}).validate(), std::invalid_argument);
}

TEST(SampleSurfaces, PointsLieOnTheSurfacesWithTheWeightOfOnePrimitiveEach) {
  const Capsule arm{{Vec3(0.2, 0.1, 1.0), Vec3(0.5, 0.3, 0.8)}, 0.05};
  const Sphere head{Vec3(0.1, 0.2, 1.6), 0.12};
  const Triangle torso{Vec3(0, 0, 1.4), Vec3(0.4, 0, 1.4), Vec3(0.2, 0.05, 0.9)};
  const Segment stick{Vec3(0, 0, 0), Vec3(0, 0, 0.3)};
  const std::vector<Obstacle> prims{arm, head, torso, stick, Point{Vec3(1, 1, 1)}};
  PointCloud cloud;
  sample_surfaces(prims, 0.02, cloud, 2.0);
  ASSERT_TRUE(cloud.valid());
  std::vector<double> weight(prims.size(), 0.0);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3 p = cloud.point(i);
    // Which primitive: the one it lies on.
    const double on_arm = std::abs(closest_points(arm.axis, p).distance - arm.radius);
    const double on_head = std::abs((p - head.center).norm() - head.radius);
    const double on_torso = closest_points(Segment{p, p}, torso).distance;
    const double on_stick = closest_points(stick, p).distance;
    const double on_point = (p - Vec3(1, 1, 1)).norm();
    const double d[] = {on_arm, on_head, on_torso, on_stick, on_point};
    const auto k = static_cast<std::size_t>(std::min_element(d, d + 5) - d);
    EXPECT_LT(d[k], 1e-12) << "point " << i << " " << p.transpose();
    weight[k] += cloud.w[i];
  }
  for (std::size_t k = 0; k < prims.size(); ++k) EXPECT_NEAR(weight[k], 2.0, 1e-9) << k;
  // Finer spacing, more points: about 1/spacing^2 on surfaces.
  PointCloud fine;
  sample_surfaces(std::vector<Obstacle>{head}, 0.01, fine);
  PointCloud coarse;
  sample_surfaces(std::vector<Obstacle>{head}, 0.02, coarse);
  EXPECT_NEAR(static_cast<double>(fine.size()) / static_cast<double>(coarse.size()), 4.0, 0.1);
}

}  // namespace
}  // namespace dangerfield
