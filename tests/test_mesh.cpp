// Triangle meshes: the hierarchy's closest point against brute force over
// every triangle, ours and FCL's triangle distance, on soups (with
// degenerate triangles), closed spheres and height fields; the work a query
// does as the mesh grows; construction errors; meshes from files.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "dangerfield/danger_field.hpp"
#include "dangerfield/io/config_error.hpp"
#include "dangerfield/io/mesh_loader.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/mesh.hpp"
#include "fcl_reference.hpp"
#include "mesh_shapes.hpp"
#include "test_util.hpp"

namespace dangerfield {
namespace {

using testing::brute_force_closest;
using testing::Rng;
using testing::test_count;

// A segment near, through, inside or far from a mesh's bounds.
Segment random_query(Rng& rng, const TriangleMesh& mesh) {
  const Aabb& b = mesh.bounds();
  const Vec3 c = 0.5 * (b.lo + b.hi), h = 0.5 * (b.hi - b.lo);
  const Vec3 p = c + rng.vec3(1.5).cwiseProduct(h + Vec3::Constant(0.05));
  switch (rng.integer(0, 9)) {
    case 0:
      return {p, p};  // a point
    case 1: {         // on a triangle
      const Triangle& t =
          mesh.triangles()[rng.integer(0, static_cast<int>(mesh.triangles().size()) - 1)];
      return {t.a + 0.3 * (t.b - t.a) + 0.3 * (t.c - t.a), p};
    }
    default:
      return {p, p + rng.vec3(0.5)};
  }
}

void expect_matches_references(const std::vector<Triangle>& tris, Rng& rng, int queries) {
  const TriangleMesh mesh(tris);
  for (int i = 0; i < queries; ++i) {
    const Segment s = random_query(rng, mesh);
    MeshQueryStats stats;
    const ClosestPoints c = closest_points(s, mesh, &stats);
    const ClosestPoints brute = brute_force_closest(s, tris);
    // The same routine on the same triangle: equal up to a tie.
    EXPECT_NEAR(c.distance, brute.distance, 1e-12) << i;
    EXPECT_NEAR(c.distance, testing::fcl_segment_triangles(s, tris).distance, 1e-9) << i;
    EXPECT_NEAR(c.distance, (c.on_first - c.on_second).norm(), 1e-12);
    EXPECT_LE((s.a + c.s * (s.b - s.a) - c.on_first).norm(), 1e-12);
    EXPECT_LE(stats.triangles_tested, static_cast<int>(tris.size()));
    if (::testing::Test::HasFailure()) FAIL() << "query " << i;
  }
}

TEST(MeshClosest, MatchesBruteForceAndFclOnTriangleSoups) {
  Rng rng(401);
  for (const int t : {1, 2, 5, 37, 300}) {
    SCOPED_TRACE(t);
    expect_matches_references(testing::triangle_soup(rng, t), rng, test_count(400));
  }
}

TEST(MeshClosest, MatchesBruteForceAndFclOnClosedAndOpenSurfaces) {
  Rng rng(402);
  expect_matches_references(testing::sphere_triangles(Vec3(0.3, -0.2, 0.5), 0.4, 12, 24), rng,
                            test_count(1000));
  expect_matches_references(testing::height_field(20, 0.8, 0.1, 0.2), rng, test_count(1000));
}

// The hint (the last query's nearest triangle, or any index) changes the
// work, never the answer: the same minimum, and the hint out is a triangle at
// it. (What it saves is measured by BM_EpisodeDefaultScenario.)
TEST(MeshClosest, AHintedQueryFindsTheSameMinimum) {
  Rng rng(405);
  const auto tris = testing::sphere_triangles(Vec3(0.3, -0.2, 0.5), 0.4, 12, 24);
  const TriangleMesh mesh(tris);
  int hint = -1;
  Segment s = random_query(rng, mesh);
  for (int i = 0; i < test_count(2000); ++i) {
    // A segment that moves a little each query, as a link does; now and then a jump.
    const Vec3 step = rng.chance(0.05) ? rng.vec3(0.5) : rng.vec3(0.01);
    s = {s.a + step, s.b + step};
    if (rng.chance(0.02)) hint = rng.integer(-5, static_cast<int>(tris.size()) + 5);  // any index
    const ClosestPoints plain = closest_points(s, mesh);
    const ClosestPoints hinted = closest_points(s, mesh, nullptr, &hint);
    ASSERT_EQ(hinted.distance, plain.distance) << i;
    ASSERT_GE(hint, 0);
    ASSERT_EQ(closest_points(s, mesh.triangles()[static_cast<std::size_t>(hint)]).distance,
              plain.distance);  // an index of the mesh's (reordered) triangles
    ASSERT_NEAR(hinted.distance, (hinted.on_first - hinted.on_second).norm(), 1e-12);
  }
}

// Bit for bit: distance, parameter and both witnesses.
void expect_same_bits(const ClosestPoints& a, const ClosestPoints& b) {
  ASSERT_EQ(a.distance, b.distance);
  ASSERT_EQ(a.s, b.s);
  ASSERT_EQ(a.on_first, b.on_first);
  ASSERT_EQ(a.on_second, b.on_second);
}

// A link's path as a control loop sees it: steps of 0.1-10 mm turning as
// they go, now and then a jump (a new session), a standstill, a pass through
// the mesh (contact) or a point-like segment.
struct MovingLink {
  Segment s;
  Vec3 velocity = Vec3::Zero(), spin = Vec3::Zero();
  Segment next(Rng& rng, const TriangleMesh& mesh) {
    if (rng.chance(0.01)) {
      s = random_query(rng, mesh);
    } else if (!rng.chance(0.05)) {                     // else it stands still
      if (rng.chance(0.05)) velocity = rng.vec3(0.01);  // m per query
      if (rng.chance(0.05)) spin = rng.vec3(0.05);      // rad per query
      const Vec3 c = 0.5 * (s.a + s.b) + velocity, h = 0.5 * (s.b - s.a);
      const Vec3 ht = h + spin.cross(h);
      s = {c - ht, c + ht};
    }
    return s;
  }
};

// The cache changes the work, never the answer: along moving links, a query
// with it returns the very bits of the same query without it, and the same
// hint, on closed, open and degenerate meshes, and the box faces of a
// machine-like mesh whose nearest feature is mostly an edge or corner shared
// by several triangles (ties).
TEST(MeshQueryCache, AQueryWithItIsBitForBitTheQueryWithout) {
  Rng rng(406);
  std::vector<std::vector<Triangle>> meshes{
      testing::sphere_triangles(Vec3(0.3, -0.2, 0.5), 0.4, 12, 24),
      testing::height_field(20, 0.8, 0.1, 0.2), testing::triangle_soup(rng, 200)};
  std::vector<Triangle> boxes;
  for (const Box& b : {Box{Vec3(0.6, 0.5, 0.4), Eigen::Matrix3d::Identity(), Vec3(0.3, 0.2, 0.4)},
                       Box{Vec3(0.3, -0.5, 0.2), rng.rotation(), Vec3(0.2, 0.2, 0.2)}})
    for (const Triangle& t : box_triangles(b)) boxes.push_back(t);
  meshes.push_back(boxes);
  long with = 0, without = 0;
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    SCOPED_TRACE(m);
    const TriangleMesh mesh(meshes[m]);
    MeshQueryCache cache(mesh);
    ASSERT_TRUE(cache.is_for(mesh));
    MovingLink link{random_query(rng, mesh)};
    int hint_plain = -1, hint_cached = -1;
    for (int i = 0; i < test_count(20000); ++i) {
      const Segment s = link.next(rng, mesh);
      if (rng.chance(0.002)) hint_plain = hint_cached = rng.integer(-3, 400);  // any index
      if (rng.chance(0.001)) cache.clear();
      MeshQueryStats a, b;
      const ClosestPoints plain = closest_points(s, mesh, &a, &hint_plain);
      const ClosestPoints cached = closest_points(s, mesh, &b, &hint_cached, &cache);
      expect_same_bits(plain, cached);
      ASSERT_EQ(hint_plain, hint_cached) << i;
      without += a.nodes_visited + a.triangles_tested;
      with += b.nodes_visited + b.triangles_tested;
    }
  }
  // And it saves work, though these links move fast (up to 17 mm and 0.05 rad
  // a query) and jump (BM_MeshClosestMovingLink: the time at 4 mm a query).
  EXPECT_LT(with, 0.8 * without) << with << " against " << without;
}

// A link that travels far (the bounds re-based every 0.1 m) and back, and
// one that stays in contact: still the same bits.
TEST(MeshQueryCache, LongTravelAndContactKeepTheBits) {
  Rng rng(407);
  const TriangleMesh mesh(testing::sphere_triangles(Vec3::Zero(), 0.4, 10, 20));
  MeshQueryCache cache(mesh);
  int hp = -1, hc = -1;
  for (int i = 0; i < test_count(20000); ++i) {
    const double t = 0.004 * i;  // 40 m of travel in all, at 0.5 m/s
    const Vec3 c(0.7 * std::cos(0.7 * t), 0.7 * std::sin(0.7 * t), 0.1 * std::sin(3.0 * t));
    const Segment s = i % 4000 < 3000 ? Segment{c, 0.5 * c}         // outside, then
                                      : Segment{0.3 * c, 0.9 * c};  // through the surface
    expect_same_bits(closest_points(s, mesh, nullptr, &hp),
                     closest_points(s, mesh, nullptr, &hc, &cache));
    ASSERT_EQ(hp, hc);
  }
}

// A cache is its mesh's: one made for another mesh (or none) is ignored, a
// copy of the mesh shares it, a non-finite segment is answered as without
// it and then forgotten.
TEST(MeshQueryCache, IsUsedOnlyForItsOwnMesh) {
  Rng rng(408);
  const auto tris = testing::sphere_triangles(Vec3::Zero(), 0.4, 8, 16);
  const TriangleMesh mesh(tris), other(tris);
  const TriangleMesh copy = mesh;
  MeshQueryCache cache(mesh), none;
  EXPECT_TRUE(cache.is_for(mesh));
  EXPECT_TRUE(cache.is_for(copy));
  EXPECT_FALSE(cache.is_for(other));
  EXPECT_FALSE(none.is_for(mesh));
  EXPECT_NE(mesh.id(), other.id());
  MovingLink link{random_query(rng, mesh)};
  int h0 = -1, h1 = -1, h2 = -1;
  for (int i = 0; i < test_count(2000); ++i) {
    const Segment s = link.next(rng, mesh);
    const ClosestPoints plain = closest_points(s, mesh, nullptr, &h0);
    expect_same_bits(plain, closest_points(s, other, nullptr, &h1, &cache));  // ignored
    expect_same_bits(plain, closest_points(s, copy, nullptr, &h2, &none));
  }
  const Segment bad{Vec3(NAN, 0, 0), Vec3::Zero()};
  int hp = 0, hc = 0;
  const ClosestPoints p = closest_points(bad, mesh, nullptr, &hp);
  const ClosestPoints c = closest_points(bad, mesh, nullptr, &hc, &cache);
  EXPECT_EQ(std::isnan(p.distance), std::isnan(c.distance));
  EXPECT_EQ(hp, hc);
}

// The field with its meshes' bounds prepared is the field without them, bit
// for bit, along a moving arm; the preparation refuses more obstacles than
// the field holds.
TEST(MeshQueryCache, ThePreparedFieldIsTheFieldWithout) {
  const RobotModel model = io::load_robot("irb140");
  RobotData data(model);
  Rng rng(409);
  const TriangleMesh mesh(testing::sphere_triangles(Vec3(0.5, 0.3, 0.4), 0.2, 10, 20));
  const std::vector<Obstacle> cell{
      Box{Vec3(0.5, -0.4, 0.1), Eigen::Matrix3d::Identity(), Vec3(0.2, 0.2, 0.1)}, MeshRef{&mesh}};
  const DangerField field(model, FieldParams{}, 3);
  FieldResult plain = field.make_result(), prepared = field.make_result();
  field.prepare_mesh_queries(prepared, cell);
  EXPECT_THROW(field.prepare_mesh_queries(prepared, std::vector<Obstacle>(4, cell[0])), Error);
  VecX q = rng.config(model), qd = VecX::Zero(model.dof());
  for (int i = 0; i < test_count(2000); ++i) {
    if (i % 100 == 0) qd = VecX::Constant(model.dof(), rng.uniform(-1.0, 1.0));
    q = (q + 0.004 * qd).cwiseMax(model.lower_limits()).cwiseMin(model.upper_limits());
    forward_kinematics(model, data, q);
    compute_link_jacobians(model, data);
    ASSERT_EQ(field.evaluate(data, qd, cell, plain), FieldStatus::kOk);
    ASSERT_EQ(field.evaluate(data, qd, cell, prepared), FieldStatus::kOk);
    ASSERT_EQ(plain.sdf, prepared.sdf);
    ASSERT_EQ(plain.ddf, prepared.ddf);
    ASSERT_EQ(plain.grad_sdf_q, prepared.grad_sdf_q);
    ASSERT_EQ(plain.grad_df_qd, prepared.grad_df_qd);
    ASSERT_EQ(plain.min_clearance, prepared.min_clearance);
    ASSERT_EQ(plain.pairs.size(), prepared.pairs.size());
    for (std::size_t k = 0; k < plain.pairs.size(); ++k) {
      ASSERT_EQ(plain.pairs[k].point, prepared.pairs[k].point);
      ASSERT_EQ(plain.pairs[k].sdf, prepared.pairs[k].sdf);
    }
  }
}

TEST(MeshClosest, WorkGrowsFarSlowerThanTheTriangleCount) {
  // A segment 5 cm outside a sphere: the triangles tested stay a few dozen
  // while the mesh grows 1000x (the query cost is about log T plus the
  // triangles within reach of the nearest one).
  const Segment s{{0.0, 0.0, 0.65}, {0.3, 0.0, 0.7}};
  double first = 0.0;
  for (const int t : {100, 1000, 10000, 100000}) {
    const auto tris = testing::sphere_of_about(t, Vec3::Zero(), 0.6);
    const TriangleMesh mesh(tris);
    MeshQueryStats stats;
    const ClosestPoints c = closest_points(s, mesh, &stats);
    EXPECT_NEAR(c.distance, brute_force_closest(s, tris).distance, 1e-12);
    std::printf("T = %6zu: %4d nodes, %3d triangles tested, depth %d\n", tris.size(),
                stats.nodes_visited, stats.triangles_tested, mesh.depth());
    if (t == 100) first = stats.nodes_visited + stats.triangles_tested;
    EXPECT_LT(stats.triangles_tested, 100);
    EXPECT_LT(stats.nodes_visited + stats.triangles_tested, 8.0 * first);
    EXPECT_LE(
        mesh.depth(),
        static_cast<int>(std::ceil(std::log2(tris.size() / double(TriangleMesh::kLeafSize)))) + 2);
  }
}

TEST(MeshClosest, StopsAtContact) {
  const auto tris = testing::sphere_triangles(Vec3::Zero(), 0.5, 16, 32);
  const TriangleMesh mesh(tris);
  MeshQueryStats stats;
  const ClosestPoints c = closest_points(Segment{{0, 0, 0}, {0, 0, 1}}, mesh, &stats);
  EXPECT_EQ(c.distance, 0.0);
  EXPECT_NEAR(c.on_second.norm(), 0.5, 0.01);
  // A link inside the closed surface is at the distance of the nearest face.
  const ClosestPoints inside = closest_points(Segment{{0, 0, 0}, {0.1, 0, 0}}, mesh);
  EXPECT_NEAR(inside.distance, brute_force_closest(Segment{{0, 0, 0}, {0.1, 0, 0}}, tris).distance,
              1e-12);
  EXPECT_GT(inside.distance, 0.35);
}

TEST(MeshClosest, CapsuleIsTheAxisQueryShrunk) {
  const TriangleMesh mesh(testing::height_field(10, 1.0, 0.0, 0.0));  // the plane z = 0
  ClosestPoints c = closest_points(Capsule{{{0, 0, 0.3}, {0.2, 0, 0.5}}, 0.1}, mesh);
  EXPECT_NEAR(c.distance, 0.2, 1e-12);
  EXPECT_NEAR(c.on_first.z(), 0.2, 1e-12);  // the axis end 0.3 up, moved by the radius
  c = closest_points(Capsule{{{0, 0, 0.3}, {0.2, 0, 0.5}}, 0.4}, mesh);
  EXPECT_EQ(c.distance, 0.0);
}

TEST(MeshBuild, DegenerateMeshesAreValid) {
  // One triangle, one point-triangle, all triangles identical, all coplanar.
  for (const std::vector<Triangle>& tris :
       {std::vector<Triangle>{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}},
        std::vector<Triangle>{{{1, 1, 1}, {1, 1, 1}, {1, 1, 1}}},
        std::vector<Triangle>(50, Triangle{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}),
        testing::height_field(8, 1.0, 0.0, 0.0)}) {
    const TriangleMesh mesh(tris);
    Rng rng(403);
    for (int i = 0; i < 100; ++i) {
      const Segment s{rng.vec3(2.0), rng.vec3(2.0)};
      EXPECT_NEAR(closest_points(s, mesh).distance, brute_force_closest(s, tris).distance, 1e-12);
    }
  }
}

TEST(MeshBuild, RejectsEmptyNonFiniteAndOutOfRange) {
  EXPECT_THROW(TriangleMesh(std::vector<Triangle>{}), std::invalid_argument);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(TriangleMesh(std::vector<Triangle>{{{0, 0, 0}, {1, 0, 0}, {0, nan, 0}}}),
               std::invalid_argument);
  const std::vector<Vec3> v{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const std::vector<std::array<int, 3>> ok{{0, 1, 2}}, bad{{0, 1, 2}, {0, 3, 1}};
  EXPECT_EQ(TriangleMesh(v, ok).triangles().size(), 1u);
  try {
    TriangleMesh m(v, bad);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mesh face 1: vertex index 3"), std::string::npos)
        << e.what();
  }
}

TEST(MeshField, OneClosestPointPerLinkAsForAPrimitive) {
  // A mesh obstacle is evaluated at its point closest to each link: the same
  // field as Point obstacles at those points, link by link; a box equals its
  // 12-triangle mesh when the arm is outside.
  const RobotModel model = io::load_robot("irb140");
  RobotData data(model);
  Rng rng(404);
  const TriangleMesh mesh(testing::sphere_triangles(Vec3(0.6, 0.3, 0.4), 0.15, 10, 20));
  const Box box{{0.5, -0.4, 0.3}, rng.rotation(), {0.1, 0.2, 0.15}};
  const auto box_tris = box_triangles(box);
  const TriangleMesh box_mesh(std::vector<Triangle>(box_tris.begin(), box_tris.end()));
  const DangerField field(model, FieldParams{}, 4);
  FieldResult r = field.make_result(), rp = field.make_result(), rb = field.make_result();
  int compared = 0;
  for (int i = 0; i < test_count(300); ++i) {
    const VecX q = rng.config(model);
    VecX qd(model.dof());
    for (int k = 0; k < model.dof(); ++k) qd[k] = rng.uniform(-1, 1);
    forward_kinematics(model, data, q);
    compute_link_jacobians(model, data);
    const std::vector<Obstacle> obs{MeshRef{&mesh}, box};
    ASSERT_EQ(field.evaluate(data, qd, obs, r), FieldStatus::kOk);
    double sdf = 0.0;
    for (const PairField& p : r.pairs) {
      const Segment& l = data.link_segments[static_cast<std::size_t>(p.link)];
      if (p.obstacle == 0)
        EXPECT_NEAR(p.distance, brute_force_closest(l, mesh.triangles()).distance, 1e-12);
      else
        EXPECT_NEAR(p.distance, closest_points(l, box).distance, 1e-12);
      sdf += p.sdf;
    }
    EXPECT_NEAR(sdf, r.sdf, 1e-12 * r.sdf);
    if (r.pairs.empty()) continue;
    // The box alone and its mesh alone, when every link is outside the box.
    bool outside = true;
    for (const Segment& l : data.link_segments)
      outside = outside && closest_points(l, box).distance > 0.0;
    if (!outside) continue;
    ASSERT_EQ(field.evaluate(data, qd, std::vector<Obstacle>{box}, rp), FieldStatus::kOk);
    ASSERT_EQ(field.evaluate(data, qd, std::vector<Obstacle>{MeshRef{&box_mesh}}, rb),
              FieldStatus::kOk);
    EXPECT_NEAR(rp.sdf, rb.sdf, 1e-9 * rp.sdf);
    EXPECT_NEAR(rp.ddf, rb.ddf, 1e-9 * rp.ddf + 1e-12);
    ++compared;
  }
  EXPECT_GT(compared, 10);
}

TEST(MeshField, InvalidBoxesAndMissingMeshesAreRejected) {
  const RobotModel model = io::load_robot("irb140");
  RobotData data(model);
  forward_kinematics(model, data, VecX::Zero(model.dof()));
  compute_link_jacobians(model, data);
  const DangerField field(model, FieldParams{}, 1);
  FieldResult r = field.make_result();
  const VecX qd = VecX::Zero(model.dof());
  const auto status = [&](const Obstacle& o) {
    return field.evaluate(data, qd, std::vector<Obstacle>{o}, r);
  };
  EXPECT_EQ(status(Box{{1, 0, 0}, Eigen::Matrix3d::Identity(), {0.1, -0.1, 0.1}}),
            FieldStatus::kNonFiniteInput);
  EXPECT_EQ(status(Box{{1, 0, 0}, 2.0 * Eigen::Matrix3d::Identity(), {0.1, 0.1, 0.1}}),
            FieldStatus::kNonFiniteInput);
  EXPECT_EQ(status(Box{{1, 0, NAN}, Eigen::Matrix3d::Identity(), {0.1, 0.1, 0.1}}),
            FieldStatus::kNonFiniteInput);
  EXPECT_EQ(status(MeshRef{nullptr}), FieldStatus::kNonFiniteInput);
  EXPECT_EQ(status(Box{{1, 0, 0}, Eigen::Matrix3d::Identity(), {0.1, 0.1, 0.1}}), FieldStatus::kOk);
}

// --- Files -------------------------------------------------------------------

std::filesystem::path write_temp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("dangerfield_test_" + name);
  std::ofstream(path) << text;
  return path;
}

TEST(MeshLoader, ReadsObjAndStlScaledAndPlaced) {
  // A unit square in millimetres as two OBJ triangles, and one quad face.
  const auto obj = write_temp("square.obj",
                              "v 0 0 0\nv 1000 0 0\nv 1000 1000 0\nv 0 1000 0\n"
                              "f 1 2 3\nf 1 3 4\n");
  const auto quad = write_temp("quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
  const auto stl = write_temp("tri.stl",
                              "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
                              "vertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n");
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Vec3(0.5, 0.0, 0.2);
  pose.linear() = io::rotation_rpy(Vec3(0.0, 0.0, M_PI / 2));
  const TriangleMesh m = io::load_mesh(obj, 0.001, pose);
  ASSERT_EQ(m.triangles().size(), 2u);
  EXPECT_NEAR((m.bounds().lo - Vec3(-0.5, 0.0, 0.2)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((m.bounds().hi - Vec3(0.5, 1.0, 0.2)).norm(), 0.0, 1e-12);
  EXPECT_EQ(io::load_mesh(quad, 1.0, Eigen::Isometry3d::Identity()).triangles().size(), 2u);
  const TriangleMesh t = io::load_mesh(stl, 1.0, Eigen::Isometry3d::Identity());
  ASSERT_EQ(t.triangles().size(), 1u);
  EXPECT_NEAR(closest_points(Segment{{0.2, 0.2, 1}, {0.2, 0.2, 2}}, t).distance, 1.0, 1e-12);
}

TEST(MeshLoader, NamesTheFileAndTheProblem) {
  const auto expect_error = [](const std::filesystem::path& p, double scale, const char* what) {
    try {
      (void)io::load_mesh(p, scale, Eigen::Isometry3d::Identity());
      ADD_FAILURE() << "expected an error for " << p;
    } catch (const io::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect_error("/nonexistent/part.stl", 1.0, "no such mesh file");
  expect_error(write_temp("garbage.stl", "this is not a mesh\n"), 1.0, "cannot read the mesh");
  expect_error(write_temp("points.obj", "v 0 0 0\nv 1 0 0\np 1\np 2\n"), 1.0,
               "got a face of 1 vertices");
  expect_error(write_temp("lines.obj", "v 0 0 0\nv 1 0 0\nl 1 2\n"), 1.0,
               "got a face of 2 vertices");
  expect_error(write_temp("ok.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), 0.0,
               "expected a finite scale > 0");
}

}  // namespace
}  // namespace dangerfield
