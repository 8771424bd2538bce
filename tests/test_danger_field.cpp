// The danger field: closed forms against adaptive quadrature, Gauss-Legendre
// convergence, analytic gradients against central differences, invariants and
// degenerate inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <vector>

#include "dangerfield/danger_field.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "field_reference.hpp"
#include "test_util.hpp"

namespace dangerfield {
namespace {

using testing::Rng;
using testing::test_count;
using namespace testing;  // the field references

Vec3 random_field_point(Rng& rng, const Segment& l) {
  const Vec3 e = l.b - l.a;
  switch (rng.integer(0, 5)) {
    case 0:  // near the link, inside or outside the clamp
      return l.a + rng.uniform() * e + rng.unit() * rng.uniform(0.0, 0.05);
    case 1:  // on the axis beyond an end (the l1 = 2 series)
      return l.a + (rng.chance(0.5) ? -rng.uniform(0.02, 1.0) : 1.0 + rng.uniform(0.02, 1.0)) * e;
    case 2:  // at an end point
      return rng.chance(0.5) ? l.a : l.b;
    default:
      return l.a + rng.vec3(1.0);
  }
}

TEST(GaussLegendre, IntegratesPolynomialsOfDegreeTwoNMinusOneExactly) {
  for (int n : {1, 2, 5, 16, 64}) {
    const GaussLegendre g(n);
    double wsum = 0.0;
    for (double w : g.weights) wsum += w;
    EXPECT_NEAR(wsum, 1.0, 1e-14) << n;
    const int deg = 2 * n - 1;
    double sum = 0.0;
    for (std::size_t i = 0; i < g.nodes.size(); ++i)
      sum += g.weights[i] * std::pow(g.nodes[i], deg);
    EXPECT_NEAR(sum, 1.0 / (deg + 1), 1e-13) << n;
  }
}

TEST(DangerFieldClosedForms, MatchAdaptiveQuadratureForLambda1OneAndTwo) {
  Rng rng(301);
  const int n = test_count(500);
  for (double lambda1 : {1.0, 2.0}) {
    FieldParams p;
    p.lambda1 = lambda1;
    const GaussLegendre rule(p.quadrature_order);
    for (int i = 0; i < n; ++i) {
      const Segment l{rng.vec3(), rng.vec3()};
      const Vec3 r = random_field_point(rng, l);
      const LinkField f = link_field(l, Vec3::Zero(), Vec3::Zero(), r, p, rule);
      const double ref = adaptive_pieces([&](double s) { return static_integrand(l, r, p, s); },
                                         kinks(l, r, p.d_min), 1e-14);
      ASSERT_NEAR(f.sdf, ref, 1e-10 * ref) << "lambda1 " << lambda1 << " case " << i;
    }
  }
}

TEST(DangerFieldQuadrature, ConvergesWithTheOrder) {
  // Kinetic part of a link 5 cm from a point, and a static part with l1 = 1.5.
  const Segment l{{0, 0, 0}, {0.4, 0, 0}};
  const Vec3 r(0.13, 0.05, 0.0), va(0.1, 0.3, 0), vb(-0.2, 0.6, 0.1);
  FieldParams p;
  p.lambda1 = 1.5;
  const double ref_s = adaptive_pieces([&](double s) { return static_integrand(l, r, p, s); },
                                       kinks(l, r, p.d_min), 1e-15);
  const double ref_k =
      adaptive_pieces([&](double s) { return kinetic_integrand(l, va, vb, r, p, s); },
                      with_velocity_kink(kinks(l, r, p.d_min), va, vb), 1e-15);
  double prev_s = 1e300, prev_k = 1e300;
  for (int order : {2, 4, 8, 16, 32}) {
    p.quadrature_order = order;
    const LinkField f = link_field(l, va, vb, r, p, GaussLegendre(order));
    const double es = std::abs(f.sdf - ref_s) / ref_s, ek = std::abs(f.ddf - ref_k) / ref_k;
    EXPECT_LE(es, std::max(prev_s, 1e-14)) << order;  // down to round-off
    EXPECT_LE(ek, std::max(prev_k, 1e-14)) << order;
    prev_s = es, prev_k = ek;
  }
  EXPECT_LT(prev_s, 1e-8);
  EXPECT_LT(prev_k, 1e-8);
}

TEST(DangerFieldQuadrature, KineticPartMatchesAdaptiveQuadratureAtDefaultOrder) {
  Rng rng(302);
  const FieldParams p;
  const GaussLegendre rule(p.quadrature_order);
  const int n = test_count(500);
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    const Segment l{rng.vec3(), rng.vec3()};
    Vec3 r = random_field_point(rng, l);
    if (rng.chance(0.3)) r = l.a + rng.vec3(1.0);
    const Vec3 va = rng.vec3(), vb = rng.vec3();
    const LinkField f = link_field(l, va, vb, r, p, rule);
    const double ref =
        adaptive_pieces([&](double s) { return kinetic_integrand(l, va, vb, r, p, s); },
                        with_velocity_kink(kinks(l, r, p.d_min), va, vb), 1e-13);
    worst = std::max(worst, std::abs(f.ddf - ref) / (ref + 1e-300));
    // The documented accuracy: 1e-8 relative, also where |v(s)| is least inside the link.
    EXPECT_NEAR(f.ddf, ref, 1e-8 * ref + 1e-13)
        << i << " a " << l.a.transpose() << " b " << l.b.transpose() << " r " << r.transpose()
        << " va " << va.transpose() << " vb " << vb.transpose();
  }
  RecordProperty("worst_relative_error", std::to_string(worst));
  std::printf("kinetic part, worst relative error over %d cases: %.3g\n", n, worst);
}

// Link velocities whose speed is least inside the link, at s_v, and there at
// most 1 mm/s: a link turning about a point on itself.
struct VanishingSpeed {
  Vec3 va, vb;
  double s_v;
};
VanishingSpeed vanishing_speed(Rng& rng) {
  const double s_v = rng.uniform(0.02, 0.98);
  const Vec3 dv = rng.unit() * rng.uniform(0.05, 3.0);
  Vec3 w = rng.unit();
  w = (w - w.dot(dv.normalized()) * dv.normalized());  // v(s_v) is perpendicular to dv
  w = w.norm() > 0 ? Vec3(w.normalized() * rng.uniform(0.0, 1e-3)) : Vec3::Zero();
  if (rng.chance(0.1)) w.setZero();  // exactly at rest there
  return {w - s_v * dv, w + (1.0 - s_v) * dv, s_v};
}

// The kinetic part where the speed nearly vanishes inside the link, for every
// l2 the tests use: within 1e-8 of the adaptive reference, and its gradient
// within 1e-6 of central differences of that reference (not of the library).
TEST(DangerFieldQuadrature, KineticPartIsAccurateWhereTheSpeedNearlyVanishesInsideALink) {
  Rng rng(312);
  const int n = test_count(300);
  for (const double lambda2 : {0.5, 1.0, 1.5, 2.0, 3.0}) {
    FieldParams p;
    p.lambda2 = lambda2;
    const GaussLegendre rule(p.quadrature_order);
    double worst = 0.0, worst_grad = 0.0;
    for (int i = 0; i < n; ++i) {
      const Segment l{rng.vec3(), rng.vec3()};
      const Vec3 r = rng.chance(0.5) ? random_field_point(rng, l) : Vec3(l.a + rng.vec3(1.0));
      const VanishingSpeed v = vanishing_speed(rng);
      const auto reference = [&](const Vec3& va, const Vec3& vb) {
        return adaptive_pieces([&](double s) { return kinetic_integrand(l, va, vb, r, p, s); },
                               with_velocity_kink(kinks(l, r, p.d_min), va, vb), 1e-13);
      };
      const LinkField f = link_field(l, v.va, v.vb, r, p, rule);
      const double ref = reference(v.va, v.vb);
      worst = std::max(worst, std::abs(f.ddf - ref) / (ref + 1e-300));
      ASSERT_NEAR(f.ddf, ref, 1e-8 * ref + 1e-13)
          << "l2 " << lambda2 << " case " << i << " s_v " << v.s_v << " a " << l.a.transpose()
          << " b " << l.b.transpose() << " r " << r.transpose() << " va " << v.va.transpose()
          << " vb " << v.vb.transpose();
      if (lambda2 < 1.0) continue;  // |v|^l2 has an unbounded derivative at v = 0
      // Central differences of the reference, step 2e-6 m/s: the kink of |v|
      // moves with v, so the truncation error grows with h; the reference's
      // own error (1e-13 relative) stays below 1e-7 at this step.
      constexpr double h = 2e-6;
      double scale = 1e-12;
      Eigen::Matrix<double, 6, 1> fd, an;
      for (int k = 0; k < 6; ++k) {
        Vec3 ap = v.va, am = v.va, bp = v.vb, bm = v.vb;
        (k < 3 ? ap : bp)[k % 3] += h;
        (k < 3 ? am : bm)[k % 3] -= h;
        fd[k] = (reference(ap, bp) - reference(am, bm)) / (2 * h);
        an[k] = k < 3 ? f.dddf_dva[k] : f.dddf_dvb[k - 3];
        scale = std::max(scale, std::abs(fd[k]));
      }
      const double eg = (an - fd).lpNorm<Eigen::Infinity>() / scale;
      worst_grad = std::max(worst_grad, eg);
      // For non-integer l2 the second derivative is unbounded at v = 0: the
      // differences' own truncation error there is ~1e-6.
      ASSERT_LT(eg, lambda2 == std::round(lambda2) ? 1e-6 : 1e-5)
          << "l2 " << lambda2 << " case " << i << " an " << an.transpose() << " fd "
          << fd.transpose();
    }
    std::printf("l2 = %.1f: worst relative error %.3g, gradient %.3g (%d cases)\n", lambda2, worst,
                worst_grad, n);
  }
}

// The state of the report that found the kink (eval input, l2 = 1): its DDF by
// composite Simpson with 2e6 intervals is 6.011008297733111; the library gave
// 6.009862765486072 when it did not split at the kink.
TEST(DangerFieldQuadrature, RegressionKinkInsideALinkOfTheIrb140) {
  const RobotModel model = io::load_robot("irb140");
  VecX q(6), qd(6);
  q << -0.02179645570018085, -1.489772887048576, -2.559524514944579, 0.7024116946041121,
      1.6311057712039547, 5.913945196544124;
  qd << 1.6499023116656415, -0.027268768575868976, 2.455907884728849, -0.42945081747856156,
      2.3593304174625613, 1.7636701509339232;
  FieldParams p;
  p.k1 = 0.7, p.k2 = 0.4, p.lambda1 = 2.0, p.lambda2 = 1.0, p.lambda3 = 2.0, p.d_min = 0.001;
  const std::vector<Obstacle> obstacles{
      Segment{{-0.4971290988047356, 0.20291525561984092, 0.6124273209062578},
              {-0.667205930632053, 0.3465444311352898, 1.0560115128283512}},
      Point{{0.7640340743559698, -0.05226074348087406, 0.7967564355215291}},
      Triangle{{0.7060628910171124, -0.25619598868234195, 1.1407649737736807},
               {0.6616201006990248, -0.3030614945110325, 1.1029797145513893},
               {1.0024948506616695, -0.5438726454980529, 1.2079765171686996}},
      Segment{{0.30860507992265995, -0.22441243764328256, 0.8777673137624268},
              {0.1115665021538953, 0.2155549781907235, 0.9059221843679449}}};
  const DangerField field(model, p, 4);
  RobotData data(model);
  forward_kinematics(model, data, q);
  compute_link_jacobians(model, data);
  FieldResult res = field.make_result();
  ASSERT_EQ(field.evaluate(data, qd, obstacles, res), FieldStatus::kOk);
  // The independent reference over the same pairs.
  double ref = 0.0;
  for (const PairField& pf : res.pairs) {
    const auto i = static_cast<std::size_t>(pf.link);
    const Segment& l = data.link_segments[i];
    const Vec3 va = data.link_jacobian_a[i] * qd, vb = data.link_jacobian_b[i] * qd;
    ref += adaptive_pieces([&](double s) { return kinetic_integrand(l, va, vb, pf.point, p, s); },
                           with_velocity_kink(kinks(l, pf.point, p.d_min), va, vb), 1e-13);
  }
  EXPECT_NEAR(res.ddf, ref, 1e-8 * ref);
  EXPECT_NEAR(res.ddf, 6.011008297733111, 1e-8 * 6.011008297733111);
  // dDF/dqd against central differences of that reference, the pairs' points held.
  constexpr double h = 1e-6;
  VecX fd(6);
  for (int k = 0; k < 6; ++k) {
    double sum[2] = {0.0, 0.0};
    for (int side = 0; side < 2; ++side) {
      VecX v = qd;
      v[k] += side == 0 ? h : -h;
      for (const PairField& pf : res.pairs) {
        const auto i = static_cast<std::size_t>(pf.link);
        const Segment& l = data.link_segments[i];
        const Vec3 va = data.link_jacobian_a[i] * v, vb = data.link_jacobian_b[i] * v;
        sum[side] +=
            adaptive_pieces([&](double s) { return kinetic_integrand(l, va, vb, pf.point, p, s); },
                            with_velocity_kink(kinks(l, pf.point, p.d_min), va, vb), 1e-13);
      }
    }
    fd[k] = (sum[0] - sum[1]) / (2 * h);
  }
  EXPECT_LT((res.grad_df_qd - fd).lpNorm<Eigen::Infinity>(), 1e-6 * fd.lpNorm<Eigen::Infinity>())
      << res.grad_df_qd.transpose() << "\n"
      << fd.transpose();
}

// The field of every pair with r_ij held fixed (docs/design.md sec. 2), for differences.
std::vector<Obstacle> random_person(Rng& rng, const RobotData& data) {
  // Primitives placed around random points of random links, near and far.
  std::vector<Obstacle> obs;
  const auto near_link = [&]() {
    const Segment& l = data.link_segments[static_cast<std::size_t>(
        rng.integer(0, static_cast<int>(data.link_segments.size()) - 1))];
    return Vec3(l.a + rng.uniform() * (l.b - l.a) + rng.unit() * rng.uniform(0.0, 0.4));
  };
  obs.push_back(Point{near_link()});
  const Vec3 s0 = near_link();
  obs.push_back(Segment{s0, s0 + rng.vec3(0.3)});
  const Vec3 t0 = near_link();
  obs.push_back(Triangle{t0, t0 + rng.vec3(0.3), t0 + rng.vec3(0.3)});
  obs.push_back(Sphere{near_link(), rng.uniform(0.0, 0.15)});
  const Vec3 c0 = near_link();
  obs.push_back(Capsule{{c0, c0 + rng.vec3(0.3)}, rng.uniform(0.0, 0.1)});
  obs.push_back(Box{near_link(), rng.rotation(), rng.vec3(0.15).cwiseAbs()});
  return obs;
}

// A random state of the robot: data at a random q (kinematics and link
// Jacobians done), and a random qd (rad/s) returned.
VecX random_state(Rng& rng, const RobotModel& model, RobotData& data) {
  const VecX q = rng.config(model);
  VecX qd(model.dof());
  for (int k = 0; k < model.dof(); ++k) qd[k] = rng.uniform(-2, 2);
  forward_kinematics(model, data, q);
  compute_link_jacobians(model, data);
  return qd;
}

double fixed_point_field(const RobotModel& model, const VecX& q, const VecX& qd,
                         const FieldResult& at, const DangerField& field, bool kinetic) {
  RobotData d(model);
  forward_kinematics(model, d, q);
  compute_link_jacobians(model, d);
  const GaussLegendre rule(field.params().quadrature_order);
  double sum = 0.0;
  for (const PairField& pf : at.pairs) {
    const auto i = static_cast<std::size_t>(pf.link);
    const LinkField f = link_field(d.link_segments[i], d.link_jacobian_a[i] * qd,
                                   d.link_jacobian_b[i] * qd, pf.point, field.params(), rule);
    sum += kinetic ? f.ddf : f.sdf;
  }
  return sum;
}

class FieldGradients : public ::testing::TestWithParam<std::string> {};

TEST_P(FieldGradients, MatchCentralDifferences) {
  const RobotModel model = io::load_robot(GetParam());
  const DangerField field(model, FieldParams{}, 8);
  RobotData data(model);
  FieldResult res = field.make_result();
  Rng rng(303);
  const int n = test_count(10000);
  // Step: the clamp makes SDF only C1 where a point sits at d_min from a link,
  // so central differences there err by O(h) (seen: 2e-6 relative at h = 1e-6,
  // 2e-8 at h = 1e-7); round-off at 1e-7 stays below 1e-7 relative.
  constexpr double h = 1e-7;
  double worst_sdf = 0.0, worst_df = 0.0;
  for (int i = 0; i < n; ++i) {
    const VecX q = rng.config(model);
    VecX qd = VecX::Zero(model.dof());
    if (!rng.chance(0.1))
      for (int k = 0; k < model.dof(); ++k)
        qd[k] = rng.uniform(-1, 1) * model.joints()[static_cast<std::size_t>(k)].limits.velocity;
    forward_kinematics(model, data, q);
    compute_link_jacobians(model, data);
    const auto obstacles = random_person(rng, data);
    ASSERT_EQ(field.evaluate(data, qd, obstacles, res), FieldStatus::kOk);
    VecX fd_q(model.dof()), fd_qd(model.dof());
    for (int k = 0; k < model.dof(); ++k) {
      VecX qp = q, qm = q, vp = qd, vm = qd;
      qp[k] += h, qm[k] -= h, vp[k] += h, vm[k] -= h;
      fd_q[k] = (fixed_point_field(model, qp, qd, res, field, false) -
                 fixed_point_field(model, qm, qd, res, field, false)) /
                (2 * h);
      fd_qd[k] = (fixed_point_field(model, q, vp, res, field, true) -
                  fixed_point_field(model, q, vm, res, field, true)) /
                 (2 * h);
    }
    const double es = (res.grad_sdf_q - fd_q).lpNorm<Eigen::Infinity>() /
                      std::max(1.0, fd_q.lpNorm<Eigen::Infinity>());
    const double ek = (res.grad_df_qd - fd_qd).lpNorm<Eigen::Infinity>() /
                      std::max(1.0, fd_qd.lpNorm<Eigen::Infinity>());
    worst_sdf = std::max(worst_sdf, es);
    worst_df = std::max(worst_df, ek);
    ASSERT_LT(es, 1e-6) << "case " << i << " q " << q.transpose();
    ASSERT_LT(ek, 1e-6) << "case " << i << " qd " << qd.transpose();
  }
  RecordProperty("worst_relative_error_grad_sdf_q", std::to_string(worst_sdf));
  RecordProperty("worst_relative_error_grad_df_qd", std::to_string(worst_df));
}

INSTANTIATE_TEST_SUITE_P(Robots, FieldGradients, ::testing::ValuesIn(testing::shipped_robots()));

TEST(FieldInvariants, RigidMotionSdfIndependentOfQdNonNegativeAndEuler) {
  const RobotModel model = io::load_robot("irb140");
  // The same robot with its base moved and turned.
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  t.translation() = Vec3(1.5, -0.3, 0.4);
  RobotDescription moved_d;
  moved_d.name = "moved";
  moved_d.joints = model.joints();
  moved_d.frames = model.frames();
  moved_d.frames[0].placement = t * moved_d.frames[0].placement;
  moved_d.links = model.links();
  moved_d.tool_frame = model.tool_frame();
  const RobotModel moved(moved_d);
  const DangerField f1(model, FieldParams{}, 8), f2(moved, FieldParams{}, 8);
  RobotData d1(model), d2(moved);
  FieldResult r1 = f1.make_result(), r2 = f2.make_result(), r0 = f1.make_result();
  Rng rng(304);
  const int n = test_count(2000);
  for (int i = 0; i < n; ++i) {
    const VecX q = rng.config(model);
    VecX qd(model.dof());
    for (int k = 0; k < model.dof(); ++k) qd[k] = rng.uniform(-2, 2);
    forward_kinematics(model, d1, q);
    compute_link_jacobians(model, d1);
    forward_kinematics(moved, d2, q);
    compute_link_jacobians(moved, d2);
    const auto obs = random_person(rng, d1);
    std::vector<Obstacle> obs_moved;
    for (const Obstacle& o : obs)
      obs_moved.push_back(std::visit(
          [&](const auto& x) -> Obstacle {
            using T = std::decay_t<decltype(x)>;
            if constexpr (std::is_same_v<T, Point>) return Point{t * x.p};
            if constexpr (std::is_same_v<T, Segment>) return Segment{t * x.a, t * x.b};
            if constexpr (std::is_same_v<T, Triangle>) return Triangle{t * x.a, t * x.b, t * x.c};
            if constexpr (std::is_same_v<T, Sphere>) return Sphere{t * x.center, x.radius};
            if constexpr (std::is_same_v<T, Capsule>)
              return Capsule{{t * x.axis.a, t * x.axis.b}, x.radius};
            if constexpr (std::is_same_v<T, Box>)
              return Box{t * x.center, t.linear() * x.rotation, x.half_extents};
            if constexpr (std::is_same_v<T, MeshRef>) {
              ADD_FAILURE() << "random_person() has no mesh";
              return x;
            }
          },
          o));
    ASSERT_EQ(f1.evaluate(d1, qd, obs, r1), FieldStatus::kOk);
    ASSERT_EQ(f2.evaluate(d2, qd, obs_moved, r2), FieldStatus::kOk);
    EXPECT_NEAR(r1.sdf, r2.sdf, 1e-9 * r1.sdf);
    EXPECT_NEAR(r1.ddf, r2.ddf, 1e-9 * r1.ddf + 1e-12);
    EXPECT_LT((r1.grad_sdf_q - r2.grad_sdf_q).norm(), 1e-8 * (1 + r1.grad_sdf_q.norm()));
    EXPECT_LT((r1.grad_df_qd - r2.grad_df_qd).norm(), 1e-8 * (1 + r1.grad_df_qd.norm()));
    EXPECT_NEAR(r1.min_clearance, r2.min_clearance, 1e-12);
    // SDF does not depend on qd; DDF >= 0; Euler: qd . dDF/dqd = l2 DDF.
    ASSERT_EQ(f1.evaluate(d1, VecX::Zero(model.dof()), obs, r0), FieldStatus::kOk);
    EXPECT_EQ(r0.sdf, r1.sdf);
    EXPECT_EQ(r0.ddf, 0.0);
    EXPECT_GE(r1.ddf, 0.0);
    EXPECT_NEAR(qd.dot(r1.grad_df_qd), f1.params().lambda2 * r1.ddf, 1e-9 * (1 + r1.ddf));
    if (::testing::Test::HasFailure()) FAIL() << "case " << i;
  }
}

// A static-only field is the full field's static part bit for bit (closed
// forms), and the same to rounding where the static part is integrated; its
// DDF and dDF/dqd are 0.
TEST(FieldInvariants, AStaticOnlyFieldIsTheFullFieldsStaticPart) {
  const RobotModel model = io::load_robot("irb140");
  RobotData data(model);
  Rng rng(305);
  const int n = test_count(1000);
  for (const bool closed : {true, false}) {
    FieldParams p;
    p.use_closed_forms = closed;
    const DangerField full(model, p, 8), still(model, p, 8, FieldTerms::kStaticOnly);
    FieldResult a = full.make_result(), b = still.make_result();
    for (int i = 0; i < n; ++i) {
      const VecX qd = random_state(rng, model, data);
      const auto obs = random_person(rng, data);
      ASSERT_EQ(full.evaluate(data, qd, obs, a), FieldStatus::kOk);
      ASSERT_EQ(still.evaluate(data, qd, obs, b), FieldStatus::kOk);
      if (closed) {
        EXPECT_EQ(a.sdf, b.sdf);
        EXPECT_EQ(a.grad_sdf_q, b.grad_sdf_q);
      } else {
        EXPECT_NEAR(a.sdf, b.sdf, 1e-12 * a.sdf);
        EXPECT_LT((a.grad_sdf_q - b.grad_sdf_q).norm(), 1e-12 * (1 + a.grad_sdf_q.norm()));
      }
      EXPECT_EQ(a.min_clearance, b.min_clearance);
      EXPECT_EQ(b.ddf, 0.0);
      EXPECT_EQ(b.df, b.sdf);
      EXPECT_TRUE(b.grad_df_qd.isZero(0.0));
      ASSERT_EQ(a.pairs.size(), b.pairs.size());
      for (std::size_t k = 0; k < a.pairs.size(); ++k) {
        EXPECT_EQ(a.pairs[k].point, b.pairs[k].point);
        EXPECT_EQ(b.pairs[k].ddf, 0.0);
      }
      if (::testing::Test::HasFailure()) FAIL() << "case " << i << (closed ? " closed" : "");
    }
  }
}

// pair_field_bound() over random links, points (inside the clamp, on the
// axis, at an end, anywhere), speeds and exponents, both terms, closed forms
// and quadrature: never below the pair's field.
TEST(FieldBound, IsNeverBelowThePairsField) {
  Rng rng(306);
  const int n = test_count(4000);
  double tightest = 0.0;  // the largest field / bound seen
  for (int i = 0; i < n; ++i) {
    FieldParams p;
    p.lambda1 = rng.chance(0.3) ? rng.uniform(0.5, 3.0) : (rng.chance(0.5) ? 1.0 : 2.0);
    p.lambda2 = rng.chance(0.5) ? 1.0 : rng.uniform(0.5, 3.0);
    p.lambda3 = rng.chance(0.5) ? 2.0 : rng.uniform(0.5, 4.0);
    p.d_min = rng.uniform(0.001, 0.05);
    p.use_closed_forms = rng.chance(0.8);
    const GaussLegendre rule(p.quadrature_order);
    const Segment l{rng.vec3(), rng.vec3()};
    const Vec3 va = rng.vec3(2.0), vb = rng.chance(0.2) ? Vec3(-va) : rng.vec3(2.0);
    const Vec3 r = random_field_point(rng, l);
    const double distance = closest_points(l, r).distance;
    const double vmax = std::max(va.norm(), vb.norm());
    for (const FieldTerms terms : {FieldTerms::kStaticAndKinetic, FieldTerms::kStaticOnly}) {
      const LinkField f = link_field(l, va, vb, r, p, rule, terms);
      const FieldBound b = pair_field_bound(distance, vmax, p, terms);
      ASSERT_GE(b.sdf, f.sdf) << "case " << i;
      ASSERT_GE(b.ddf, f.ddf) << "case " << i;
      if (terms == FieldTerms::kStaticOnly) {
        EXPECT_EQ(b.ddf, 0.0);
      }
      tightest = std::max(tightest, (f.sdf + f.ddf) / (b.sdf + b.ddf));
    }
  }
  // A point far from a short link: the bound is nearly the field.
  EXPECT_GT(tightest, 0.9);
}

// evaluate()'s exact_above: below the bound the field is exact, bit for bit
// the default's; at or above it the bounds stand in (out.bounded), the
// geometry unchanged; NaN is refused.
TEST(FieldBound, ExactAboveLeavesTheFieldAtItsBoundOnlyWhereThatSettlesIt) {
  const RobotModel model = io::load_robot("irb140");
  RobotData data(model);
  Rng rng(307);
  const int n = test_count(300);
  const DangerField field(model, FieldParams{}, 8);
  FieldResult exact = field.make_result(), cut = field.make_result();
  int bounded = 0;
  for (int i = 0; i < n; ++i) {
    const VecX qd = random_state(rng, model, data);
    const auto obs = random_person(rng, data);
    const double growth = rng.chance(0.5) ? 0.0 : rng.uniform(0.0, 0.3);
    ASSERT_EQ(field.evaluate(data, qd, obs, exact, growth), FieldStatus::kOk);
    ASSERT_FALSE(exact.bounded);
    // The bound of the whole: the pairs' bounds summed (what evaluate() compares).
    ASSERT_EQ(field.evaluate(data, qd, obs, cut, growth, std::numeric_limits<double>::infinity()),
              FieldStatus::kOk);
    ASSERT_TRUE(cut.bounded);
    ++bounded;
    const double bound = cut.df;
    EXPECT_GE(bound, exact.df);
    EXPECT_GE(cut.sdf, exact.sdf);
    EXPECT_TRUE(cut.grad_sdf_q.isZero(0.0) && cut.grad_df_qd.isZero(0.0));
    EXPECT_EQ(cut.min_clearance, exact.min_clearance);
    EXPECT_EQ(cut.min_clearance_pair, exact.min_clearance_pair);
    ASSERT_EQ(cut.pairs.size(), exact.pairs.size());
    for (std::size_t k = 0; k < cut.pairs.size(); ++k) {
      EXPECT_EQ(cut.pairs[k].point, exact.pairs[k].point);
      EXPECT_EQ(cut.pairs[k].clearance, exact.pairs[k].clearance);
      EXPECT_GE(cut.pairs[k].sdf + cut.pairs[k].ddf, exact.pairs[k].sdf + exact.pairs[k].ddf);
    }
    // At the bound: still bounded; just below it: exact, the same bits.
    ASSERT_EQ(field.evaluate(data, qd, obs, cut, growth, bound), FieldStatus::kOk);
    EXPECT_TRUE(cut.bounded || obs.empty());
    ASSERT_EQ(field.evaluate(data, qd, obs, cut, growth, std::nextafter(bound, -1.0)),
              FieldStatus::kOk);
    EXPECT_FALSE(cut.bounded);
    EXPECT_EQ(cut.sdf, exact.sdf);
    EXPECT_EQ(cut.ddf, exact.ddf);
    EXPECT_EQ(cut.grad_sdf_q, exact.grad_sdf_q);
    EXPECT_EQ(cut.grad_df_qd, exact.grad_df_qd);
    for (std::size_t k = 0; k < cut.pairs.size(); ++k) {
      EXPECT_EQ(cut.pairs[k].sdf, exact.pairs[k].sdf);
      EXPECT_EQ(cut.pairs[k].ddf, exact.pairs[k].ddf);
    }
    if (::testing::Test::HasFailure()) FAIL() << "case " << i;
  }
  EXPECT_EQ(bounded, n);
  const auto obs = random_person(rng, data);
  EXPECT_EQ(field.evaluate(data, VecX::Zero(model.dof()), obs, cut, 0.0,
                           std::numeric_limits<double>::quiet_NaN()),
            FieldStatus::kNonFiniteInput);
}

TEST(FieldInvariants, EulerHoldsForOtherExponents) {
  FieldParams p;
  p.lambda2 = 2.0;
  p.lambda3 = 1.5;
  const GaussLegendre rule(p.quadrature_order);
  Rng rng(305);
  for (int i = 0; i < test_count(1000); ++i) {
    const Segment l{rng.vec3(), rng.vec3()};
    const Vec3 r = random_field_point(rng, l), va = rng.vec3(), vb = rng.vec3();
    const LinkField f = link_field(l, va, vb, r, p, rule);
    EXPECT_NEAR(va.dot(f.dddf_dva) + vb.dot(f.dddf_dvb), 2.0 * f.ddf, 1e-9 * (1 + f.ddf));
  }
}

TEST(FieldInvariants, LinkMovingStraightAwayFromAPointHasNoKineticField) {
  const Segment l{{0, 0, 0}, {0.5, 0, 0}};
  const Vec3 away(1, 0, 0);  // along its axis, away from a point on the axis behind it
  const LinkField f =
      link_field(l, away, away, Vec3(-0.3, 0.0, 0.0), FieldParams{}, GaussLegendre(16));
  EXPECT_NEAR(f.ddf, 0.0, 1e-14);
  const LinkField g =
      link_field(l, -away, -away, Vec3(-0.3, 0.0, 0.0), FieldParams{}, GaussLegendre(16));
  EXPECT_GT(g.ddf, 0.0);
}

TEST(FieldDegenerate, FiniteForEveryFiniteInput) {
  const FieldParams p;
  const GaussLegendre rule(p.quadrature_order);
  const Segment l{{0, 0, 0}, {0.5, 0, 0}};
  const Vec3 v(0.1, 0.2, 0.3);
  for (const Vec3& r : {Vec3(0.2, 0, 0), Vec3(0, 0, 0), Vec3(0.5, 0, 0), Vec3(0.2, 0.005, 0),
                        Vec3(0.7, 0, 0), Vec3(-0.3, 0, 0), Vec3(0.5, 0.01, 0)}) {
    for (const auto& [va, vb] : {std::pair{Vec3::Zero().eval(), Vec3::Zero().eval()},
                                 std::pair{v, v}, std::pair{v, (-v).eval()}}) {
      for (double lambda1 : {1.0, 2.0, 1.5}) {
        FieldParams q = p;
        q.lambda1 = lambda1;
        const LinkField f = link_field(l, va, vb, r, q, rule);
        EXPECT_TRUE(std::isfinite(f.sdf) && std::isfinite(f.ddf)) << r.transpose();
        EXPECT_TRUE(f.dsdf_da.allFinite() && f.dsdf_db.allFinite() && f.dddf_dva.allFinite() &&
                    f.dddf_dvb.allFinite())
            << r.transpose();
        // The clamp bounds the static field by k1 / d_min^l1.
        EXPECT_LE(f.sdf, q.k1 / std::pow(q.d_min, lambda1) * (1 + 1e-12));
      }
    }
  }
  // Zero-length link: no contribution.
  const LinkField z = link_field(Segment{{1, 1, 1}, {1, 1, 1}}, v, v, Vec3(1, 1, 1.1), p, rule);
  EXPECT_EQ(z.sdf, 0.0);
  EXPECT_EQ(z.ddf, 0.0);
}

TEST(FieldDegenerate, CoincidentObstaclesAndBadInputs) {
  const RobotModel model = io::load_robot("irb140");
  const DangerField field(model, FieldParams{}, 3);
  RobotData data(model);
  forward_kinematics(model, data, VecX::Zero(6));
  compute_link_jacobians(model, data);
  FieldResult r = field.make_result();
  const Vec3 on_link = data.link_segments[1].a;
  std::vector<Obstacle> obs{Point{on_link}, Point{on_link}, Sphere{on_link, 0.0}};
  ASSERT_EQ(field.evaluate(data, VecX::Ones(6), obs, r), FieldStatus::kOk);
  EXPECT_TRUE(std::isfinite(r.df));
  EXPECT_TRUE(r.grad_sdf_q.allFinite() && r.grad_df_qd.allFinite());
  EXPECT_LT(r.min_clearance, 0.0);  // inside the link's capsule
  obs.push_back(Point{on_link});
  EXPECT_EQ(field.evaluate(data, VecX::Ones(6), obs, r), FieldStatus::kTooManyObstacles);
  obs.pop_back();
  obs[0] = Point{Vec3(std::nan(""), 0, 0)};
  EXPECT_EQ(field.evaluate(data, VecX::Ones(6), obs, r), FieldStatus::kNonFiniteInput);
  obs[0] = Sphere{Vec3::Zero(), -1.0};
  EXPECT_EQ(field.evaluate(data, VecX::Ones(6), obs, r), FieldStatus::kNonFiniteInput);
  obs[0] = Point{Vec3::Ones()};
  VecX qd = VecX::Ones(6);
  qd[2] = INFINITY;
  EXPECT_EQ(field.evaluate(data, qd, obs, r), FieldStatus::kNonFiniteInput);
}

TEST(FieldParamsValidation, RejectsNonPositiveAndNonFinite) {
  FieldParams p;
  p.lambda3 = 0.0;
  try {
    p.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("lambda3: expected an exponent in (0, 10]"),
              std::string::npos);
  }
  p = FieldParams{};
  p.d_min = std::nan("");
  EXPECT_THROW(p.validate(), std::invalid_argument);
  p = FieldParams{};
  p.quadrature_order = 0;
  EXPECT_THROW(p.validate(), std::invalid_argument);
}

TEST(FieldAtPoint, EqualsThePairFieldOfAPointObstacle) {
  const RobotModel model = io::load_robot("ur5e");
  const DangerField field(model, FieldParams{}, 1);
  RobotData data(model);
  Rng rng(306);
  FieldResult r = field.make_result();
  for (int i = 0; i < 100; ++i) {
    const VecX q = rng.config(model), qd = VecX::Constant(6, 0.5);
    forward_kinematics(model, data, q);
    compute_link_jacobians(model, data);
    const Vec3 p = rng.vec3(1.0);
    const std::vector<Obstacle> obs{Point{p}};
    ASSERT_EQ(field.evaluate(data, qd, obs, r), FieldStatus::kOk);
    double s = 0, k = 0;
    field.field_at(data, qd, p, &s, &k);
    EXPECT_NEAR(s, r.sdf, 1e-12 * s);
    EXPECT_NEAR(k, r.ddf, 1e-12 * (1 + k));
  }
}

}  // namespace
}  // namespace dangerfield
