// Real-time discipline: the per-cycle calls allocate nothing. Global operator
// new and malloc are replaced in this test binary and count while a guard is
// active.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <new>
#include <thread>

#include "dangerfield/cell/cell.hpp"
#include "dangerfield/danger_field.hpp"
#include "dangerfield/drivers/egm.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/peers/fake_robot.hpp"
#include "dangerfield/peers/fake_sensors.hpp"
#include "dangerfield/peers/fake_ur.hpp"
#include "dangerfield/people.hpp"
#include "dangerfield/supervisor.hpp"
#include "egm.pb.h"
#include "mesh_shapes.hpp"
#include "test_util.hpp"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
thread_local bool t_counted = false;  // only the threads being audited count
}  // namespace

// Eigen's dynamic matrices allocate with malloc, not operator new: malloc
// is replaced too (glibc's own underneath; not in sanitizer builds, whose
// runtime replaces malloc itself), and each allocation counts once.
#if !defined(__SANITIZE_ADDRESS__) && defined(__GLIBC__)
#define DANGERFIELD_COUNT_MALLOC 1
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
}
#endif

namespace {
void count_allocation() {
  if (t_counted && g_counting.load(std::memory_order_relaxed))
    g_allocations.fetch_add(1, std::memory_order_relaxed);
}
void* raw_malloc(std::size_t size) {
#ifdef DANGERFIELD_COUNT_MALLOC
  return __libc_malloc(size);
#else
  count_allocation();
  return std::malloc(size);
#endif
}
}  // namespace

#ifdef DANGERFIELD_COUNT_MALLOC
extern "C" {
void* malloc(std::size_t size) {
  count_allocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  count_allocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  count_allocation();
  return __libc_realloc(p, size);
}
}
#endif

// A replacement allocator on malloc/free: GCC's pairing check does not know
// that these are the replacements of each other.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
#ifdef DANGERFIELD_COUNT_MALLOC
  count_allocation();
#endif
  if (void* p = raw_malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace dangerfield {
namespace {

// Counts the allocations made while it lives.
struct AllocationCounter {
  AllocationCounter() {
    g_allocations = 0;
    t_counted = true;
    g_counting = true;
  }
  ~AllocationCounter() {
    g_counting = false;
    t_counted = false;
  }
  long count() const { return g_allocations.load(); }
};

TEST(RealTime, CounterSeesAllocations) {
  AllocationCounter counter;
  auto* v = new std::vector<double>(100);
  EXPECT_GE(counter.count(), 2);  // the vector and its buffer: the counter works
  delete v;
#ifdef DANGERFIELD_COUNT_MALLOC
  // And Eigen's heap (malloc): one dynamic vector is one allocation.
  const long before = counter.count();
  const Eigen::VectorXd w = Eigen::VectorXd::Constant(100, 1.0);
  EXPECT_EQ(counter.count(), before + 1);
  EXPECT_EQ(w.sum(), 100.0);
#endif
}

TEST(RealTime, KinematicsAndFieldCycleAllocatesNothing) {
  for (const std::string& robot : testing::shipped_robots()) {
    const RobotModel model = io::load_robot(robot);
    RobotData data(model);
    const DangerField field(model, FieldParams{}, 6);
    FieldResult result = field.make_result();
    testing::Rng rng(401);
    const std::vector<Obstacle> person = testing::paper_person();
    const TriangleMesh mesh(testing::sphere_of_about(5000, Vec3(0.5, 0.0, 0.5), 0.3));
    const Box box{Vec3(0.4, 0.4, 0.2), Eigen::Matrix3d::Identity(), Vec3(0.2, 0.2, 0.2)};
    std::vector<VecX> qs, qds;
    for (int i = 0; i < 100; ++i) {
      qs.push_back(rng.config(model));
      qds.push_back(VecX::Constant(model.dof(), rng.uniform(-1, 1)));
    }
    double sink = 0.0;
    AllocationCounter counter;
    for (std::size_t i = 0; i < qs.size(); ++i) {
      forward_kinematics(model, data, qs[i]);
      compute_tool_jacobian(model, data);
      compute_link_jacobians(model, data);
      if (field.evaluate(data, qds[i], person, result) != FieldStatus::kOk) sink += 1e9;
      double s = 0, k = 0;
      field.field_at(data, qds[i], Vec3(0.5, 0.5, 0.5), &s, &k);
      sink += result.df + s + k + check_limits(model, qs[i], qds[i], VecX()).joint;
      sink +=
          closest_points(data.link_segments[0], Triangle{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}).distance;
      sink += closest_points(data.link_segments[1], mesh).distance +
              closest_points(data.link_segments[2], box).distance;
    }
    EXPECT_EQ(counter.count(), 0) << robot;
    EXPECT_TRUE(std::isfinite(sink));
  }
}

// The generator's cycle on a redundant arm, the null-space projection of mu
// in it (a 6 x 6 solve of fixed size), toward a pose beside a person.
TEST(RealTime, NullSpaceEvasionAllocatesNothing) {
  const RobotModel model = io::load_robot("iiwa14");
  GeneratorParams gp;
  ASSERT_TRUE(gp.gains.null_space_evasion);
  TrajectoryGenerator gen(model, gp);
  GeneratorInput in = gen.make_input();
  GeneratorOutput out = gen.make_output();
  const VecX q0 = (VecX(7) << 0.3, 0.7, 0.2, -1.4, 0.1, 0.9, 0.0).finished();
  RobotData data(model);
  forward_kinematics(model, data, q0);
  Eigen::Isometry3d target = tool_pose(model, data);
  target.translation() += Vec3(0.0, 0.3, -0.1);
  in.target = target;
  const std::vector<Obstacle> person = testing::paper_person(Vec3(-0.4, 0.0, -0.5));
  in.obstacles = person;
  ASSERT_EQ(gen.reset(q0, VecX::Zero(7)), GeneratorStatus::kOk);
  long projected = 0;
  AllocationCounter counter;
  for (int k = 0; k < 1000; ++k) {
    if (gen.update(in, out) != GeneratorStatus::kOk) break;
    projected += out.mu_tool.squaredNorm() > 0.0;
  }
  EXPECT_EQ(counter.count(), 0);
  EXPECT_GT(projected, 0);  // the projection ran
}

TEST(RealTime, CloudFieldAndVoxelFilterAllocateNothing) {
  const RobotModel model = io::load_robot("irb140");
  RobotData data(model);
  const DangerField field(model, FieldParams{}, 6);
  FieldResult result = field.make_result();
  testing::Rng rng(402);
  PointCloud cloud, filtered;
  for (int i = 0; i < 3000; ++i) cloud.push_back(Vec3(0.4, 0.0, 0.6) + rng.vec3(0.6));
  filtered.reserve(cloud.size());
  CloudWorkspace ws(cloud.size());
  VoxelFilter voxels(0.03, cloud.size());
  const std::vector<Obstacle> person = testing::paper_person();
  double sink = 0.0;
  // The states drawn before counting: drawing allocates, the cycle may not.
  std::vector<VecX> qs, qds;
  for (int i = 0; i < 20; ++i) {
    qs.push_back(rng.config(model));
    qds.push_back(VecX::Constant(6, rng.uniform(-1, 1)));
  }
  AllocationCounter counter;
  for (int i = 0; i < 20; ++i) {
    const VecX& q = qs[static_cast<std::size_t>(i)];
    const VecX& qd = qds[static_cast<std::size_t>(i)];
    forward_kinematics(model, data, q);
    compute_link_jacobians(model, data);
    if (!voxels.filter(cloud, filtered)) sink += 1e9;
    CloudStats st;
    CloudParams cp;  // both precisions, in turn
    cp.precision = i % 2 == 0 ? CloudPrecision::kDouble : CloudPrecision::kFloat32;
    if (field.evaluate(data, qd, person, result) != FieldStatus::kOk ||
        field.evaluate_cloud(data, qd, filtered, cp, ws, result, true, &st) != FieldStatus::kOk)
      sink += 1e9;
    sink += result.df + static_cast<double>(st.exact);
  }
  EXPECT_EQ(counter.count(), 0);
  EXPECT_TRUE(std::isfinite(sink) && sink < 1e9);
}

// The home configuration of these tests, and the tool pose there.
VecX home_q() {
  VecX q0(6);
  q0 << 0.0, 0.3, -0.3, 0.0, 0.8, 0.0;
  return q0;
}
Eigen::Isometry3d tool_at(const RobotModel& model, const VecX& q) {
  RobotData data(model);
  forward_kinematics(model, data, q);
  return tool_pose(model, data);
}

TEST(RealTime, SupervisorCycleAllocatesNothingInAnyState) {
  // Every path of update(): start, running, suspended (hand guiding),
  // protective stop on NaN and on stale data, recovery, done, a static
  // contact guided out by hand; and the log.
  const RobotModel model = io::load_robot("irb140");
  const VecX q0 = home_q();
  Task task;
  Eigen::Isometry3d goal = tool_at(model, q0);
  // A joint goal, then a Cartesian one: both kinds of attraction.
  task.waypoints = {{"a", goal, 0.1, 0.005, 0.02, 1.745e-3, q0}};
  goal.translation().y() += 0.1;
  task.waypoints.push_back({"b", goal, 0.1, 0.005, 0.02, 1.745e-3, VecX()});
  SupervisorParams sp;
  sp.df_sup = 40.0;
  sp.df_inf = 20.0;
  sp.recovery_hold_s = 0.2;
  sp.min_suspension_s = 0.2;
  GeneratorParams gp;
  gp.max_static_obstacles = 2;
  Supervisor sup(model, gp, sp, task);
  SupervisorInput in = sup.make_input();
  // The cell: a table (box) and a machine (a 1000-triangle mesh), its
  // queries' bounds in the output (the cycle updates them in place).
  const TriangleMesh machine(testing::sphere_of_about(1000, Vec3(0.3, 0.6, 0.4), 0.25));
  const std::vector<Obstacle> cell{
      Box{Vec3(0.5, 0.0, 0.1), Eigen::Matrix3d::Identity(), Vec3(0.3, 0.4, 0.1)},
      MeshRef{&machine}};
  SupervisorOutput out = sup.make_output(cell);
  in.static_obstacles = cell;
  // Phase 6: a fixture around the tool (a static contact), pushed into.
  const std::vector<Obstacle> fixture{
      Box{task.waypoints[0].pose.translation(), Eigen::Matrix3d::Identity(), Vec3(0.2, 0.2, 0.2)}};
  const std::vector<Obstacle> far = testing::paper_person(Vec3(2.0, 0.0, 0.0));
  const std::vector<Obstacle> near = testing::paper_person(Vec3(-0.2, -0.1, -0.4));
  const std::vector<Obstacle> broken{Sphere{Vec3(NAN, 0, 0), 0.1}};
  in.measured_q = q0;
  in.has_measured = true;
  bool seen[5] = {};
  Transition tr;
  long popped = 0, static_stops = 0;
  AllocationCounter counter;
  for (int k = 0; k < 4000; ++k) {
    in.t_s = 0.004 * k;
    const int phase = k / 500;  // 2 s per phase
    in.obstacles = phase == 1 ? near : phase == 3 ? broken : far;
    in.obstacles_age_s = phase == 5 ? 1.0 : 0.0;
    in.h_ext.setZero();
    if (phase == 1) in.h_ext[2] = 20.0;
    in.static_obstacles = phase == 6 ? std::span<const Obstacle>(fixture) : cell;
    if (phase == 6) in.h_ext[2] = -20.0;
    const SupervisorState s = sup.update(in, out);
    seen[static_cast<int>(s)] = true;
    if (out.reference_valid) in.measured_q = out.generator.q;
    while (sup.pop_transition(tr)) {
      ++popped;
      static_stops += tr.reason == TransitionReason::kStaticContact;
    }
  }
  EXPECT_EQ(counter.count(), 0);
  EXPECT_GE(static_stops, 1);
  for (SupervisorState s : {SupervisorState::kRunning, SupervisorState::kSuspended,
                            SupervisorState::kProtectiveStop, SupervisorState::kDone})
    EXPECT_TRUE(seen[static_cast<int>(s)]) << to_string(s) << " not exercised";
  EXPECT_GE(popped, 6);
}

// The comparison's controllers (the SSM guard, the ssm and zone_stop path
// controllers) through running, slowing for a person, stopping, stale and
// broken data and recovery: nothing allocated either.
TEST(RealTime, SsmAndZoneControllersAllocateNothing) {
  const RobotModel model = io::load_robot("irb140");
  VecX qa(6), qb(6);
  qa << -0.6, 0.3, -0.3, 0.0, 0.8, 0.0;
  qb << 0.6, 0.5, -0.1, 0.0, 0.8, 0.0;
  Task task;
  task.waypoints = {{"a", Eigen::Isometry3d::Identity(), 0.1, 0.005, 0.02, 1.745e-3, qa},
                    {"b", Eigen::Isometry3d::Identity(), 0.1, 0.005, 0.02, 1.745e-3, qb}};
  task.cycles = 100;
  const std::vector<Obstacle> broken{Sphere{Vec3(NAN, 0, 0), 0.1}};
  for (Controller c : {Controller::kDangerFieldSsm, Controller::kSsm, Controller::kZoneStop}) {
    SupervisorParams sp;
    sp.df_sup = 40.0;
    sp.df_inf = 20.0;
    sp.recovery_hold_s = 0.2;
    sp.controller = c;
    Supervisor sup(model, GeneratorParams{}, sp, task);
    SupervisorInput in = sup.make_input();
    SupervisorOutput out = sup.make_output();
    in.measured_q = qa;
    in.has_measured = true;
    // The person at 0.3 .. 2.5 m, 1 cm apart (made here: the loop only picks one).
    std::vector<std::vector<Obstacle>> people;
    for (int i = 0; i <= 220; ++i)
      people.push_back(testing::paper_person(Vec3(0.3 + 0.01 * i - 0.5, 0.0, -0.3)));
    double least_scale = 1.0;
    int bounded = 0;
    Transition tr;
    AllocationCounter counter;
    for (int k = 0; k < 3000; ++k) {
      in.t_s = 0.004 * k;
      const int phase = k / 500;
      // Every other cycle a path controller's field only above a value (a campaign's).
      in.field_exact_above = k % 2 == 0 ? 25.0 : -std::numeric_limits<double>::infinity();
      // The person walks in from 2.5 m to 0.3 m and back; then stale, then broken data.
      const double x = 0.3 + 2.2 * std::abs(2.0 * std::fmod(in.t_s, 4.0) / 4.0 - 1.0);
      const auto& person = people[static_cast<std::size_t>(std::lround((x - 0.3) / 0.01))];
      in.obstacles = phase == 4 ? std::span<const Obstacle>(broken) : person;
      in.obstacles_age_s = phase == 3 ? (k % 500 < 250 ? 1.0 : 3.0) : 0.05;  // degraded, blind
      (void)sup.update(in, out);
      least_scale = std::min(least_scale, out.speed_scale);
      if (out.generator.field.bounded) ++bounded;
      if (out.reference_valid) in.measured_q = out.generator.q;
      while (sup.pop_transition(tr)) {
      }
    }
    EXPECT_EQ(counter.count(), 0) << to_string(c);
    EXPECT_LT(least_scale, 1.0) << to_string(c) << ": the person slowed it";
    // Only the path controllers, whose motion does not use the field, see bounds.
    if (c == Controller::kDangerFieldSsm) {
      EXPECT_EQ(bounded, 0);
    } else {
      EXPECT_GT(bounded, 100) << to_string(c);
    }
    EXPECT_GE(sup.faults().stale_obstacles, 1) << to_string(c);
    EXPECT_GE(sup.faults().invalid_input, 1) << to_string(c);
  }
}

// Six people with legs, fed frame by frame through the one frames -> tracks
// path (PersonModel, PeopleTracks::see_frame: a person leaving and coming
// back, one unusable now and then, a leg unseen, an identity jump), their
// own C and a guide's hand on the tool, under danger_field+ssm: nothing
// allocates, in the tracks, the projection of the guide nor the supervisor.
TEST(RealTime, SeveralPeopleAllocateNothing) {
  const RobotModel model = io::load_robot("irb140");
  const VecX q0 = home_q();
  Task task;
  task.waypoints = {{"a", tool_at(model, q0), 1e6, 0.005, 0.02, 1.745e-3, q0}};
  SupervisorParams sp;
  sp.df_sup = 1e6;
  sp.df_inf = 1e5;
  sp.controller = Controller::kDangerFieldSsm;
  GeneratorParams gp;
  gp.max_obstacles = 2 * PeopleTracks::kDefaultMaxPeople * PersonModel::kMaxPrimitives;
  Supervisor sup(model, gp, sp, task);
  SupervisorParams suspended_sp = sp;  // suspended at once, for good: the hand guides it
  suspended_sp.df_sup = 1e-6;
  suspended_sp.df_inf = 1e-7;
  Supervisor suspended(model, gp, suspended_sp, task);
  SupervisorOutput suspended_out = suspended.make_output();
  SupervisorInput in = sup.make_input(), suspended_in = suspended.make_input();
  SupervisorOutput out = sup.make_output();
  in.measured_q = suspended_in.measured_q = q0;
  in.has_measured = true;
  const PersonModel body(SkeletonLayout::nite15(), PrimitiveJoints::nite15(), BodyRadii{}, 0.5);
  std::vector<TrackerFrame> frames(4);
  for (std::size_t f = 0; f < frames.size(); ++f) {
    frames[f].lists_everyone = true;
    for (int i = 0; i < 6; ++i)
      frames[f].bodies.push_back(testing::standing_person(i, 1.0 + 0.3 * i, 0.5 * i - 1.0));
  }
  frames[1].bodies.pop_back();               // person 5 leaves, comes back
  frames[2].bodies[2].confidence[0] = 0.0;   // person 2 unusable: their head unseen
  frames[2].bodies[3].confidence[10] = 0.0;  // person 3's left knee unseen: C for that leg
  frames[3].bodies[4] = testing::standing_person(4, -1.5, 1.5);  // person 4 jumps: two bodies
  PeopleTracks tracks, handed;  // the tracker thread's, the loop's copy
  const int guide[1] = {1};
  VecX q_suspended = q0;
  AllocationCounter counter;
  for (int k = 0; k < 2000; ++k) {
    const double t = 0.004 * k;
    if (k % 8 == 0) {  // a 30 Hz-like frame: a full list
      const TrackerFrame& f = frames[static_cast<std::size_t>((k / 8) % 4)];
      tracks.see_frame(f, body, t - 0.05);
      handed = tracks;
    }
    in.t_s = t;
    in.obstacles = handed.obstacles();
    in.obstacle_info = handed.obstacle_info(t, guide);
    in.obstacles_age_s = handed.age(t);
    in.person_primitives = handed.primitives_per_person();  // each person's DF for the thresholds
    in.h_ext.head<3>() = Vec3(0.0, (k / 100) % 2 == 0 ? 40.0 : 0.0, 0.0);  // a push on and off
    (void)handed.nearest_hand(Vec3(1.0, 0.0, 0.9), 0.3);
    (void)sup.update(in, out);
    q_suspended = suspended_in.measured_q;
    suspended_in = in;  // the same people and push, its own arm
    suspended_in.measured_q = q_suspended;
    (void)suspended.update(suspended_in, suspended_out);
    if (out.reference_valid) in.measured_q = out.generator.q;
    if (suspended_out.reference_valid) suspended_in.measured_q = suspended_out.generator.q;
    Transition tr;
    while (sup.pop_transition(tr) || suspended.pop_transition(tr)) {
    }
  }
  EXPECT_EQ(counter.count(), 0);
  EXPECT_GT(tracks.unknown_frames(), 0);
  EXPECT_GT(tracks.identity_jumps(), 0);
  EXPECT_EQ(suspended.state(), SupervisorState::kSuspended);
}

// A stall (the tool's way is the long way round joint 1, whose limit stops
// it): detecting it and writing what it found allocates nothing either.
TEST(RealTime, AStallAllocatesNothing) {
  const RobotModel model = io::load_robot("irb140");
  VecX from(6), to(6);
  from << 170 * M_PI / 180, 0.3, -0.3, 0.0, 0.8, 0.0;
  to << -170 * M_PI / 180, 0.3, -0.3, 0.0, 0.8, 0.0;
  RobotData data(model);
  forward_kinematics(model, data, to);
  Task task;
  task.waypoints = {{"round", tool_pose(model, data), 0.0, 0.005, 0.02, 1.745e-3, VecX()}};
  SupervisorParams sp;
  sp.df_sup = 40.0;
  sp.df_inf = 20.0;
  Supervisor sup(model, GeneratorParams{}, sp, task);
  SupervisorInput in = sup.make_input();
  SupervisorOutput out = sup.make_output();
  in.measured_q = from;
  in.has_measured = true;
  Transition tr;
  int stalls = 0;
  AllocationCounter counter;
  for (int k = 0; k < 2500; ++k) {
    in.t_s = 0.004 * k;
    (void)sup.update(in, out);
    if (out.reference_valid) in.measured_q = out.generator.q;
    while (sup.pop_transition(tr)) stalls += tr.reason == TransitionReason::kStalled;
  }
  EXPECT_EQ(counter.count(), 0);
  EXPECT_EQ(stalls, 1);
}

TEST(RealTime, EgmCodecAllocatesNothingAfterWarmUp) {
  // The reused protobuf messages keep their capacity: after the first
  // messages, parsing a datagram and writing a reply allocate nothing.
  std::vector<std::string> datagrams;
  for (std::uint32_t seq = 0; seq < 50; ++seq) {
    abb::egm::EgmRobot r;
    r.mutable_header()->set_seqno(seq);
    for (int k = 0; k < 6; ++k) r.mutable_feedback()->mutable_joints()->add_joints(0.1 * seq + k);
    r.mutable_motorstate()->set_state(abb::egm::EgmMotorState::MOTORS_ON);
    r.mutable_mcistate()->set_state(abb::egm::EgmMCIState::MCI_RUNNING);
    r.set_utilizationrate(40.0);
    datagrams.push_back(r.SerializeAsString());
  }
  drivers::EgmCodec codec;
  drivers::EgmRobotState state;
  std::uint8_t reply[512];
  VecX q = VecX::Zero(6);
  const auto cycle = [&](const std::string& d, std::uint32_t seq) {
    const auto p = codec.parse(reinterpret_cast<const std::uint8_t*>(d.data()), d.size(), state);
    for (int k = 0; k < 6; ++k) q[k] = state.q_rad[static_cast<std::size_t>(k)];
    return p == drivers::EgmParse::kOk && codec.write_reply(seq, 0, q, reply, sizeof reply) > 0;
  };
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(cycle(datagrams[static_cast<std::size_t>(i)], 0));
  int ok = 0;
  AllocationCounter counter;
  for (std::uint32_t i = 0; i < datagrams.size(); ++i) ok += cycle(datagrams[i], i);
  EXPECT_EQ(counter.count(), 0);
  EXPECT_EQ(ok, 50);
}

// The whole cycle of `dangerfield run` (EGM in and out, F/T, the tracker's
// newest person, supervisor, statistics, the cycle log) in steady state,
// against the fake devices on loopback: only the loop thread is audited.
TEST(RealTime, CellLoopAllocatesNothingInSteadyState) {
  cell::CellConfig config = cell::load_cell_config(DANGERFIELD_TEST_DATA "/cells/loopback.yaml");
  config.egm.server.session.timeout_s = 1.0;
  peers::FakeFtParams ft;
  ft.bind = {"127.0.0.1", 0};
  ft.duration_s = 6.0;
  peers::FakeFtSensor sensor(ft);
  config.force.emplace();
  config.force->netft.sensor = {"127.0.0.1", sensor.port()};
  config.force->netft.bind = {"127.0.0.1", 0};
  config.force->netft.max_age_s = 0.5;
  config.force->max_force_n = 500.0;
  config.force->max_torque_nm = 50.0;
  config.tracker.emplace();
  config.tracker->bind = {"127.0.0.1", 0};
  config.tracker->allowed = {"127.0.0.1"};
  config.tracker->layout = SkeletonLayout::nite15();
  config.tracker->joints = PrimitiveJoints::nite15();
  config.supervisor.max_obstacle_age_s = 1.0;
  const std::string log = ::testing::TempDir() + "/realtime_cycles.csv";
  cell::CellRunner runner(config, log);

  const RobotModel model = io::load_robot("irb140");
  std::atomic<bool> stop{false};
  std::thread sensor_thread([&] { (void)sensor.run(&stop); });
  std::thread person_thread([&] {
    peers::FakePersonParams p;
    p.to = {"127.0.0.1", runner.tracker_port()};
    p.duration_s = 6.0;
    (void)peers::run_fake_person(p, &stop);
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::thread robot_thread([&] {
    peers::FakeRobotParams p;
    p.pc = {"127.0.0.1", runner.egm_port()};
    p.duration_s = 6.0;
    p.q0 = VecX(6);
    p.q0 << 0.0, 20.0, -10.0, 0.0, 70.0, 0.0;
    p.q0 *= M_PI / 180.0;
    (void)peers::run_fake_robot(model, p, &stop);
  });
  long audited = 0, allocations = -1;
  cell::CellHooks hooks;
  hooks.after_cycle = [&](long cycle) {
    if (cycle == 300) {  // warmed up: every code path of a moving cycle has run
      g_allocations = 0;
      t_counted = true;
      g_counting = true;
    } else if (cycle == 500) {
      // One deliberate allocation (kept by the volatile): the counter is live here.
      static int* volatile sink = nullptr;
      sink = new int(1);
      delete sink;
    } else if (cycle == 1000 && t_counted) {
      g_counting = false;
      t_counted = false;
      allocations = g_allocations.load();
      audited = 700;
      stop = true;
    }
  };
  const cell::RunStats stats = runner.run(stop, hooks);
  robot_thread.join();
  person_thread.join();
  sensor_thread.join();
  std::printf("%s", stats.to_text().c_str());
  ASSERT_EQ(audited, 700) << "the loop did not reach 1000 cycles";
  EXPECT_EQ(allocations, 1);  // the deliberate one; the cycles made none
  EXPECT_GT(stats.force->records, 1000);
  EXPECT_GT(stats.tracker->accepted, 50);
}

// The same loop on Universal Robots' RTDE against fake-ur (500 Hz).
TEST(RealTime, RtdeCellLoopAllocatesNothingInSteadyState) {
  const RobotModel model = io::load_robot("ur5e");
  peers::FakeUrParams p;
  p.rtde = {"127.0.0.1", 0};
  p.script = {"127.0.0.1", 0};
  p.duration_s = 10.0;
  p.q0 = VecX(6);
  p.q0 << 70.0, -90.0, 90.0, -90.0, -90.0, 0.0;
  p.q0 *= M_PI / 180.0;
  peers::FakeUrController fake(model, p);
  std::atomic<bool> stop{false};
  std::thread controller([&] { (void)fake.run(&stop); });
  cell::CellConfig config =
      cell::load_cell_config(DANGERFIELD_SOURCE_DIR "/cells/ur5e_rtde_fake_cell.yaml");
  config.rtde.client.controller.port = fake.rtde_port();
  config.rtde.client.script_port = fake.script_port();
  config.force.reset();
  config.tracker.reset();
  config.realtime = {};
  cell::CellRunner runner(config, ::testing::TempDir() + "/realtime_rtde_cycles.csv");
  long allocations = -1;
  bool audited = false;
  cell::CellHooks hooks;
  hooks.after_cycle = [&](long cycle) {
    if (cycle == 300) {  // warmed up: the task is moving
      g_allocations = 0;
      t_counted = true;
      g_counting = true;
    } else if (cycle == 500) {
      static int* volatile sink = nullptr;  // the counter is live here
      sink = new int(1);
      delete sink;
    } else if (cycle == 1300 && t_counted) {
      g_counting = false;
      t_counted = false;
      allocations = g_allocations.load();
      audited = true;
      stop = true;
    }
  };
  const cell::RunStats stats = runner.run(stop, hooks);
  controller.join();
  std::printf("%s", stats.to_text().c_str());
  ASSERT_TRUE(audited) << "the loop did not reach 1300 cycles";
  EXPECT_EQ(allocations, 1);  // the deliberate one; 1000 cycles made none
  EXPECT_EQ(stats.link.protocol, "rtde");
}

}  // namespace
}  // namespace dangerfield
