// Several people at once (docs/skeleton_stream.md, "Several people"): each a
// track with its own age; a person a full list no longer names is gone, one
// whose frame is unusable (hidden, low confidence) is unknown and ages; the
// field of several people is the sum of theirs; a person's data grown by
// their age; the simulator and the stream carry everyone.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "dangerfield/danger_field.hpp"
#include "dangerfield/drivers/skeleton_receiver.hpp"
#include "dangerfield/io/config_error.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/io/skeleton_json.hpp"
#include "dangerfield/people.hpp"
#include "dangerfield/sim/simulator.hpp"
#include "dangerfield/supervisor.hpp"
#include "test_util.hpp"

namespace dangerfield {
namespace {

const RobotModel& irb140() {
  static const RobotModel model = io::load_robot("irb140");
  return model;
}

// A person as the paper's six primitives about a floor point (x, y) (the
// tracks below hold people of six).
PersonPrimitives person_at(double x, double y) {
  const Vec3 c(x, y, 0.0);
  const Vec3 ls = c + Vec3(0, 0.2, 1.45), rs = c + Vec3(0, -0.2, 1.45);
  const Vec3 le = ls + Vec3(0, 0.05, -0.3), re = rs + Vec3(0, -0.05, -0.3);
  return {Capsule{{ls, le}, 0.06},
          Capsule{{le, le + Vec3(0, 0, -0.28)}, 0.05},
          Capsule{{rs, re}, 0.06},
          Capsule{{re, re + Vec3(0, 0, -0.28)}, 0.05},
          Triangle{ls, rs, c + Vec3(0, 0, 0.95)},
          Sphere{c + Vec3(0, 0, 1.65), 0.12}};
}

// A random pose of the IRB 140 into data (kinematics and link Jacobians),
// and a random joint velocity in [-1, 1] rad/s.
VecX random_state(testing::Rng& rng, RobotData& data) {
  forward_kinematics(irb140(), data, rng.config(irb140()));
  compute_link_jacobians(irb140(), data);
  VecX qd(6);
  for (int k = 0; k < 6; ++k) qd[k] = rng.uniform(-1.0, 1.0);
  return qd;
}

TEST(PeopleTracks, TwoPeopleAreTwoTracksEachWithItsAge) {
  PeopleTracks tracks(6, PersonModel::kPaperPrimitives);
  EXPECT_FALSE(std::isfinite(tracks.age(0.0)));  // no frame yet: unknown
  const PersonPrimitives near = person_at(0.8, 0.0), far = person_at(3.0, 1.0);
  tracks.see(7, &near, 1.00);
  tracks.see(2, &far, 1.03);
  ASSERT_EQ(tracks.obstacles().size(), 12u);
  EXPECT_EQ(tracks.count(), 2);
  EXPECT_EQ(tracks.person_of(0), 7);
  EXPECT_EQ(tracks.person_of(11), 2);
  EXPECT_EQ(tracks.person_of(12), -1);
  // The oldest person's data decide the age.
  EXPECT_NEAR(tracks.age(1.1), 0.1, 1e-12);
  // A newer frame of one person moves only theirs, in place.
  const PersonPrimitives moved = person_at(0.9, 0.0);
  tracks.see(7, &moved, 1.06);
  EXPECT_NEAR(tracks.age(1.1), 1.1 - 1.03, 1e-12);
  EXPECT_DOUBLE_EQ(std::get<Sphere>(tracks.obstacles()[5]).center.x(), 0.9);
  EXPECT_DOUBLE_EQ(std::get<Sphere>(tracks.obstacles()[11]).center.x(), 3.0);
}

TEST(PeopleTracks, OneGoesStaleWhileTheOtherIsFresh) {
  PeopleTracks tracks(6, PersonModel::kPaperPrimitives);
  const PersonPrimitives a = person_at(0.8, 0.0), b = person_at(2.0, 1.0);
  tracks.see(0, &a, 0.0);
  tracks.see(1, &b, 0.0);
  // Person 0 keeps coming, person 1 is seen no more (and not listed as gone).
  for (double t = 0.03; t < 0.5; t += 0.03) tracks.see(0, &a, t);
  EXPECT_NEAR(tracks.age(0.5), 0.5, 1e-12);   // person 1's data are 0.5 s old
  EXPECT_EQ(tracks.obstacles().size(), 12u);  // and still where last seen
}

TEST(PeopleTracks, APersonAFullListNoLongerNamesIsGone) {
  PeopleTracks tracks(6, PersonModel::kPaperPrimitives);
  const PersonPrimitives a = person_at(0.8, 0.0), b = person_at(2.0, 1.0);
  tracks.see(4, &a, 0.0);
  tracks.see(5, &b, 0.0);
  tracks.see(4, &a, 0.5);
  const int listed[] = {4};
  tracks.keep_only(listed, 0.5);
  ASSERT_EQ(tracks.obstacles().size(), 6u);
  EXPECT_EQ(tracks.person_of(0), 4);
  EXPECT_NEAR(tracks.age(0.6), 0.1, 1e-12);  // person 5's old data no longer count
  // Nobody in view: an empty, fresh cell.
  tracks.keep_only({}, 0.7);
  EXPECT_TRUE(tracks.obstacles().empty());
  EXPECT_NEAR(tracks.age(0.75), 0.05, 1e-12);
}

TEST(PeopleTracks, AHiddenPersonIsUnknownNotGone) {
  PeopleTracks tracks(6, PersonModel::kPaperPrimitives);
  const PersonPrimitives front = person_at(1.0, 0.0), behind = person_at(1.6, 0.0);
  tracks.see(0, &front, 0.0);
  tracks.see(1, &behind, 0.0);
  // Person 1 steps behind person 0: still listed, nothing usable.
  for (double t = 0.03; t < 0.4; t += 0.03) {
    tracks.see(0, &front, t);
    tracks.see(1, nullptr, t);
    const int listed[] = {0, 1};
    tracks.keep_only(listed, t);
  }
  EXPECT_EQ(tracks.obstacles().size(), 12u);  // their last good primitives stay
  EXPECT_NEAR(tracks.age(0.4), 0.4, 1e-12);   // and age: the supervisor will stop
  EXPECT_GT(tracks.unknown_frames(), 10);
  // A newcomer never seen usable is unknown from their first frame: no
  // primitives, and their age grows from it.
  PeopleTracks fresh(6, PersonModel::kPaperPrimitives);
  fresh.see(3, nullptr, 1.0);
  fresh.see(3, nullptr, 1.1);
  EXPECT_TRUE(fresh.obstacles().empty());
  EXPECT_NEAR(fresh.age(1.25), 0.25, 1e-12);
}

TEST(PeopleTracks, MorePeopleThanMaxPeopleAreUnknownData) {
  PeopleTracks tracks(2, PersonModel::kPaperPrimitives);
  const PersonPrimitives p = person_at(1.0, 0.0);
  tracks.see(0, &p, 0.0);
  tracks.see(1, &p, 0.0);
  tracks.see(2, &p, 0.0);  // no room: someone is in the cell untracked
  EXPECT_EQ(tracks.too_many(), 1);
  EXPECT_FALSE(std::isfinite(tracks.age(0.0)));
  const int listed[] = {0, 1};  // a list that fits: known again
  tracks.keep_only(listed, 0.1);
  EXPECT_NEAR(tracks.age(0.1), 0.1, 1e-12);
  EXPECT_THROW(PeopleTracks(0), Error);
  EXPECT_THROW(PeopleTracks(PeopleTracks::kMaxPeople + 1), Error);
}

// The field of two people is the sum of each one's.
TEST(PeopleTracks, TheFieldOfTwoPeopleIsTheSum) {
  testing::Rng rng(18);
  const DangerField field(irb140(), FieldParams{}, 12);
  RobotData data(irb140());
  FieldResult both = field.make_result(), one = field.make_result(), two = field.make_result();
  for (int trial = 0; trial < std::max(6, testing::test_count(50)); ++trial) {
    const VecX qd = random_state(rng, data);
    PeopleTracks tracks(6, PersonModel::kPaperPrimitives);
    const PersonPrimitives a = person_at(rng.uniform(0.5, 1.5), rng.uniform(-1.0, 1.0));
    const PersonPrimitives b = person_at(rng.uniform(-2.0, -0.5), rng.uniform(-1.0, 1.0));
    tracks.see(0, &a, 0.0);
    tracks.see(1, &b, 0.0);
    const double g = rng.uniform(0.0, 0.2);
    ASSERT_EQ(field.evaluate(data, qd, tracks.obstacles(), both, g), FieldStatus::kOk);
    ASSERT_EQ(field.evaluate(data, qd, std::span<const Obstacle>(a.data(), 6), one, g),
              FieldStatus::kOk);
    ASSERT_EQ(field.evaluate(data, qd, std::span<const Obstacle>(b.data(), 6), two, g),
              FieldStatus::kOk);
    EXPECT_NEAR(both.sdf, one.sdf + two.sdf, 1e-12 * both.sdf);
    EXPECT_NEAR(both.ddf, one.ddf + two.ddf, 1e-12 * (1.0 + std::abs(both.ddf)));
    EXPECT_LE((both.grad_sdf_q - one.grad_sdf_q - two.grad_sdf_q).norm(),
              1e-11 * (1.0 + both.grad_sdf_q.norm()));
    EXPECT_LE((both.grad_df_qd - one.grad_df_qd - two.grad_df_qd).norm(),
              1e-11 * (1.0 + both.grad_df_qd.norm()));
    EXPECT_DOUBLE_EQ(both.min_clearance, std::min(one.min_clearance, two.min_clearance));
  }
}

// Growing the obstacles by g is the field of the grown spheres and capsules
// (their closest point moves g toward the link), and g less clearance for any
// primitive.
TEST(PeopleTracks, GrowthIsTheFieldOfTheGrownPrimitives) {
  testing::Rng rng(19);
  const DangerField field(irb140(), FieldParams{}, 1);
  RobotData data(irb140());
  FieldResult grown = field.make_result(), bigger = field.make_result();
  for (int trial = 0; trial < std::max(6, testing::test_count(100)); ++trial) {
    const VecX qd = random_state(rng, data);
    const Vec3 c = rng.vec3(1.5) + Vec3(0, 0, 0.8);
    const double r = rng.uniform(0.02, 0.15), g = rng.uniform(0.0, 0.3);
    const Obstacle shapes[][2] = {
        {Sphere{c, r}, Sphere{c, r + g}},
        {Capsule{{c, c + rng.vec3(0.4)}, r}, Capsule{{c, c + rng.vec3(0.4)}, r + g}}};
    for (int kind = 0; kind < 2; ++kind) {
      Obstacle small = shapes[kind][0], large = shapes[kind][1];
      if (kind == 1) std::get<Capsule>(large).axis = std::get<Capsule>(small).axis;
      ASSERT_EQ(field.evaluate(data, qd, std::span<const Obstacle>(&small, 1), grown, g),
                FieldStatus::kOk);
      ASSERT_EQ(field.evaluate(data, qd, std::span<const Obstacle>(&large, 1), bigger),
                FieldStatus::kOk);
      // Where the grown shape reaches a link's axis the closest point stops
      // there (the field's d_min clamp): compare only clear cases.
      bool clear = true;
      for (const PairField& p : bigger.pairs) clear = clear && p.distance > 1e-6;
      if (!clear) continue;
      EXPECT_NEAR(grown.sdf, bigger.sdf, 1e-9 * bigger.sdf) << kind;
      EXPECT_NEAR(grown.ddf, bigger.ddf, 1e-9 * (1.0 + std::abs(bigger.ddf))) << kind;
      EXPECT_NEAR(grown.min_clearance, bigger.min_clearance, 1e-12) << kind;
      EXPECT_LE((grown.grad_sdf_q - bigger.grad_sdf_q).norm(),
                1e-8 * (1.0 + bigger.grad_sdf_q.norm()));
    }
  }
  // A negative or non-finite growth is refused, not used.
  forward_kinematics(irb140(), data, VecX::Zero(6));
  compute_link_jacobians(irb140(), data);
  const Obstacle o = Sphere{Vec3(1, 0, 1), 0.1};
  for (double bad : {-0.1, std::nan(""), std::numeric_limits<double>::infinity()})
    EXPECT_EQ(field.evaluate(data, VecX::Zero(6), std::span<const Obstacle>(&o, 1), grown, bad),
              FieldStatus::kNonFiniteInput);
}

// The supervisor grows the people by age_growth_mps x age: an older picture
// of the same person is a larger field; with 0, the paper's field.
TEST(PeopleTracks, TheSupervisorGrowsThePeopleByTheirAge) {
  GeneratorParams gp;
  SupervisorParams sp;
  sp.df_sup = 1e6;
  sp.df_inf = 1e5;
  Task task;
  VecX q0(6);
  q0 << 0.0, 0.3, -0.3, 0.0, 0.8, 0.0;
  RobotData data(irb140());
  forward_kinematics(irb140(), data, q0);
  task.waypoints = {{"home", tool_pose(irb140(), data), 1e6, 0.005, 0.02, 1.745e-3, q0}};
  const PersonPrimitives p = person_at(1.0, 0.0);
  const auto df_at_age = [&](double growth_mps, double age) {
    sp.age_growth_mps = growth_mps;
    Supervisor sup(irb140(), gp, sp, task);
    SupervisorInput in = sup.make_input();
    SupervisorOutput out = sup.make_output();
    in.has_measured = true;
    in.measured_q = q0;
    in.obstacles = p;
    in.obstacles_age_s = age;
    (void)sup.update(in, out);
    in.t_s = gp.period_s;
    (void)sup.update(in, out);
    return out.generator;
  };
  const GeneratorOutput fresh = df_at_age(1.6, 0.0), old = df_at_age(1.6, 0.15),
                        paper = df_at_age(0.0, 0.15);
  EXPECT_GT(old.sdf, fresh.sdf * 1.05);
  EXPECT_DOUBLE_EQ(paper.sdf, fresh.sdf);
  EXPECT_NEAR(old.min_clearance, fresh.min_clearance - 1.6 * 0.15, 1e-9);
  // Left out, the growth is the controller's own: the paper's field alone
  // grows (its only defence against latency); the SSM controllers take the
  // age in T_r, zone_stop does not move by the field.
  SupervisorParams automatic;
  EXPECT_EQ(automatic.age_growth_mps, SupervisorParams::kAutoGrowth);
  EXPECT_EQ(automatic.growth_speed(), 1.6);
  for (Controller c : {Controller::kDangerFieldSsm, Controller::kSsm, Controller::kZoneStop}) {
    automatic.controller = c;
    EXPECT_EQ(automatic.growth_speed(), 0.0) << to_string(c);
  }
  automatic.age_growth_mps = 0.8;
  EXPECT_EQ(automatic.growth_speed(), 0.8);
}

// The stream: a full list of bodies, one-person frames of one capture, and
// their errors.
TEST(PeopleTracks, TheStreamCarriesAFullListOfBodies) {
  const SkeletonLayout layout = SkeletonLayout::nite15();
  TrackerFrame f;
  f.t_s = 2.5;
  f.frame = 9;
  f.lists_everyone = true;
  for (int id : {3, 8}) {
    Skeleton s = Skeleton::for_layout(layout);
    s.person = id;
    s.position[0] = Vec3(1.0 + id, 0.5, 1.6);
    s.confidence[0] = 0.9;
    f.bodies.push_back(s);
  }
  const std::string text = io::tracker_frame_json(f, layout);
  const TrackerFrame back = io::parse_tracker_frame(text, layout, "udp", 0, 6);
  EXPECT_TRUE(back.lists_everyone);
  ASSERT_EQ(back.bodies.size(), 2u);
  EXPECT_EQ(back.bodies[1].person, 8);
  EXPECT_DOUBLE_EQ(back.bodies[1].position[0].x(), 9.0);
  EXPECT_EQ(back.bodies[1].t_s, 2.5);
  // The one-person frame stays valid; person -1 is an empty full list.
  const TrackerFrame one =
      io::parse_tracker_frame(io::skeleton_json(f.bodies[0], layout), layout, "udp", 0, 6);
  EXPECT_FALSE(one.lists_everyone);
  ASSERT_EQ(one.bodies.size(), 1u);
  EXPECT_EQ(one.bodies[0].person, 3);
  const TrackerFrame nobody = io::parse_tracker_frame(
      R"({"t":1,"person":-1,"layout":"nite15","joints":{}})", layout, "udp", 0, 6);
  EXPECT_TRUE(nobody.lists_everyone);
  EXPECT_TRUE(nobody.bodies.empty());
  // Errors name the body and the key.
  const auto error = [&](const std::string& t, int max_bodies = 6) {
    try {
      (void)io::parse_tracker_frame(t, layout, "udp", 0, max_bodies);
    } catch (const io::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string two =
      R"({"t":1,"layout":"nite15","bodies":[{"person":1,"joints":{}},{"person":1,"joints":{}}]})";
  EXPECT_NE(error(two).find("bodies[1].person: expected distinct ids"), std::string::npos)
      << error(two);
  EXPECT_NE(error(text, 1).find("bodies: at most max_people = 1 bodies, got 2"), std::string::npos);
  EXPECT_NE(error(R"({"t":1,"layout":"nite15","bodies":[{"person":1,"joint":{}}]})")
                .find("bodies[0].joint: unknown key"),
            std::string::npos);
  EXPECT_NE(
      error(R"({"t":1,"layout":"nite15","bodies":[{"person":1,"joints":{"nose":[0,0,0,1]}}]})")
          .find("bodies[0].joints.nose: unknown joint"),
      std::string::npos);
  EXPECT_NE(
      error(R"({"t":1,"layout":"nite15","person":2,"bodies":[]})").find("person: unknown key"),
      std::string::npos);
}

TEST(PeopleTracks, TheReceiverKeepsEveryPersonOfOneCapture) {
  const SkeletonLayout layout = SkeletonLayout::nite15();
  drivers::SkeletonReceiver rx({"127.0.0.1", 0}, {"127.0.0.1"}, layout, 8192, 6);
  drivers::UdpSocket tx({"127.0.0.1", 0});
  const sockaddr_in to = drivers::to_sockaddr({"127.0.0.1", rx.port()});
  const auto send = [&](const std::string& s) {
    ASSERT_TRUE(tx.send_to(reinterpret_cast<const std::uint8_t*>(s.data()), s.size(), to));
  };
  // One capture as a frame per person, then a repeat of person 1 (reordered).
  send(R"({"t":5,"person":0,"layout":"nite15","joints":{}})");
  send(R"({"t":5,"person":1,"layout":"nite15","joints":{}})");
  send(R"({"t":5,"person":1,"layout":"nite15","joints":{}})");
  send(R"({"t":6,"layout":"nite15","bodies":[{"person":0,"joints":{}}]})");
  int got = 0;
  for (int i = 0; i < 100 && got < 3; ++i) {
    if (rx.wait(0.05)) got += rx.poll();
  }
  EXPECT_EQ(got, 3);
  EXPECT_EQ(rx.counters().accepted, 3);
  EXPECT_EQ(rx.counters().reordered, 1);
  ASSERT_TRUE(rx.newest().has_value());
  EXPECT_TRUE(rx.newest()->lists_everyone);
}

// The simulator: two people, everyone reported; one hidden from the start
// (never usable) stops the arm as unknown, even with the other in plain view.
TEST(PeopleTracks, TheSimulatorTracksEveryPersonAndReportsTheNearest) {
  using namespace sim;
  Scenario sc = load_scenario(std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/two_people.yaml");
  ASSERT_EQ(sc.people.size(), 2u);
  sc.duration_s = 25.0;
  const SimResult both = run_scenario(sc);
  // The passer-by (1) crosses nearer the arm than the operator (0) stands.
  EXPECT_EQ(both.summary.min_clearance_person, 1);
  bool saw[2] = {false, false};
  for (const CycleRecord& r : both.records)
    if (r.nearest_person >= 0) saw[r.nearest_person] = true;
  EXPECT_TRUE(saw[0] && saw[1]);
  // The first cycle's field is the sum of each person's alone (the same q).
  Scenario first = sc, second = sc;
  first.people = {sc.people[0]};
  second.people = {sc.people[1]};
  first.duration_s = second.duration_s = sc.generator.period_s;
  const double df0 = run_scenario(first).records.at(0).df;
  const double df1 = run_scenario(second).records.at(0).df;
  EXPECT_NEAR(both.records.at(0).df, df0 + df1, 1e-9 * (df0 + df1));
  // Person 1 is hidden all the while (every joint below confidence).
  Scenario hidden = sc;
  hidden.people[1].tracker.low_confidence = 1.0;
  hidden.duration_s = 5.0;
  const SimResult h = run_scenario(hidden);
  ASSERT_FALSE(h.summary.transitions.empty());
  bool stale = false;
  for (const Transition& t : h.summary.transitions)
    stale = stale || t.reason == TransitionReason::kStaleObstacles;
  EXPECT_TRUE(stale);
  EXPECT_EQ(h.summary.cycles_completed, 0);
}

// A 0.25 s tracker: the stale bound follows it, and the arm works and SSM
// holds for the controllers that promise it. A stale stop takes three
// unusable frames in a row (0.2 s at 15 Hz), which this tracker's dropouts
// and low-confidence joints give once in the run (at 89.1 s).
TEST(PeopleTracks, AQuarterSecondTrackerWorksWithEveryController) {
  using namespace sim;
  const Scenario base =
      load_scenario(std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/slow_tracker.yaml");
  EXPECT_NEAR(base.supervisor.max_obstacle_age_s, 0.25 + 3.0 / 15.0 + 0.004, 1e-12);
  for (Controller c : {Controller::kDangerField, Controller::kDangerFieldSsm, Controller::kSsm,
                       Controller::kZoneStop}) {
    Scenario sc = base;
    sc.supervisor.controller = c;
    RunOptions o;
    o.keep_records = false;
    const SimResult r = run_scenario(sc, o);
    EXPECT_TRUE(r.summary.done) << to_string(c);
    EXPECT_EQ(r.summary.contacts, 0) << to_string(c);
    int stale = 0;
    for (const Transition& t : r.summary.transitions)
      stale += t.reason == TransitionReason::kStaleObstacles ? 1 : 0;
    EXPECT_LE(stale, 1) << to_string(c);
    if (c == Controller::kSsm || c == Controller::kDangerFieldSsm) {
      EXPECT_EQ(r.summary.ssm_violation_s, 0.0) << to_string(c);
    }
    // The paper's controller knows the age only through its field's growth,
    // not the person's possible approach during T_r + T_s: the person is
    // inside S_p for seconds, while its suspension holds the arm at rest (it
    // was 6.96 s "moving" while the brake's uncapped step chattered in the
    // suspension: docs/generator.md, "Its step is capped").
    if (c == Controller::kDangerField) {
      EXPECT_GT(r.summary.ssm_violation_standstill_s, 1.0);
      EXPECT_EQ(r.summary.ssm_violation_s, 0.0);
    }
  }
}

// People standing still at distance r from the base, at these bearings (deg).
std::vector<sim::ScenarioPerson> standing(double r, std::initializer_list<double> bearings) {
  std::vector<sim::ScenarioPerson> people;
  for (double deg : bearings) {
    sim::ScenarioPerson p;
    p.id = static_cast<int>(people.size());
    p.motion.start = Vec3(r * std::cos(deg * M_PI / 180), r * std::sin(deg * M_PI / 180), 0);
    p.motion.heading_deg = deg + 180.0;
    people.push_back(p);
  }
  return people;
}

// The field is summed over everyone, but each person's danger is their own:
// the thresholds see the largest person's DF. Four people at 3 m sum above
// df_sup, which would suspend the arm for good; each alone is far below.
TEST(PeopleTracks, TheThresholdsSeeEachPersonsOwnField) {
  using namespace sim;
  Scenario sc =
      load_scenario(std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/machine_tending.yaml");
  sc.people = standing(3.0, {-100, -40, 20, 80});
  sc.duration_s = 90.0;
  sc.supervisor.age_growth_mps = 0.0;  // the people as tracked, not grown by their age
  const RobotModel& model = irb140();
  RobotData data(model);
  DangerField field(model, sc.generator.field, PersonModel::kMaxPrimitives);
  FieldResult alone = field.make_result();
  double worst_gap = 0.0, worst_sum_gap = 0.0, largest_sum = 0.0;
  long checked = 0;
  VecX q, qd;  // the state the cycle's field is of: the reference before its step
  RunOptions o;
  o.keep_records = false;
  o.on_cycle = [&](const CycleView& v) {
    const GeneratorOutput& g = v.output.generator;
    if (g.field_valid && v.tracked.size() == 40 && q.size() == 6 && checked < 400 &&
        v.record.state == SupervisorState::kRunning) {
      // Each person's DF by an evaluation of their ten primitives alone.
      forward_kinematics(model, data, q);
      compute_link_jacobians(model, data);
      double largest = 0.0, sum = 0.0;
      for (std::size_t k = 0; k < 4; ++k) {
        ASSERT_EQ(field.evaluate(data, qd, v.tracked.subspan(10 * k, 10), alone), FieldStatus::kOk);
        largest = std::max(largest, alone.df);
        sum += alone.df;
      }
      worst_sum_gap = std::max(worst_sum_gap, std::abs(g.df - sum) / sum);
      worst_gap = std::max(worst_gap, std::abs(v.output.threshold_df - largest) / largest);
      largest_sum = std::max(largest_sum, g.df);
      ++checked;
    }
    q = g.q;
    qd = g.qd;
  };
  const SimResult r = run_scenario(sc, o);
  EXPECT_GT(checked, 100);
  EXPECT_LT(worst_sum_gap, 1e-12);  // the same state as the cycle's
  EXPECT_LT(worst_gap, 1e-12);
  EXPECT_GT(largest_sum, sc.supervisor.df_sup);  // the sum would have suspended the arm
  EXPECT_TRUE(r.summary.done);
  EXPECT_EQ(r.summary.suspensions_total, 0);
}

// A path controller restarts from a stop on its own rule (its speed scale
// starts at 0 while S < S_p), not the field's: with df_inf below the DF of a
// person standing 3 m away, ssm still recovers from each stale stop and
// finishes the task.
TEST(PeopleTracks, APathControllerRecoversWhileTheFieldIsHigh) {
  using namespace sim;
  Scenario sc =
      load_scenario(std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/machine_tending.yaml");
  sc.people = standing(3.0, {-60});
  sc.people[0].tracker.loss_per_min = 4.0;  // occluded for 2.5 s, 4 times a minute
  sc.people[0].tracker.loss_s = 2.5;        // (longer than max_blind_s: a stop each)
  sc.supervisor.df_inf = 4.0;
  sc.supervisor.df_sup = 5.0;
  sc.supervisor.controller = Controller::kSsm;
  RunOptions o;
  o.keep_records = false;
  const SimResult r = run_scenario(sc, o);
  EXPECT_GT(r.summary.max_df, sc.supervisor.df_inf);
  int stops = 0, recovered = 0;
  for (const Transition& t : r.summary.transitions) {
    stops += t.to == SupervisorState::kProtectiveStop ? 1 : 0;
    recovered += t.reason == TransitionReason::kRecovered ? 1 : 0;
  }
  EXPECT_GE(stops, 2);
  EXPECT_EQ(recovered, stops);
  EXPECT_TRUE(r.summary.done);
}

// Periods of loss: Poisson starts at loss_per_min, each loss_s long, every
// frame captured in them lost; without them the frames are as before.
TEST(PeopleTracks, ATrackersPeriodsOfLossLoseEveryFrameInThem) {
  using namespace sim;
  SyntheticPerson person(PersonParams{});
  TrackerParams p;
  p.rate_hz = 30.0;
  p.loss_per_min = 6.0;
  p.loss_s = 1.0;
  Tracker lossy(p, 5), plain(TrackerParams{}, 5);
  const double minutes = 10.0;
  double last = 0.0;
  int gaps = 0;
  long frames = 0;
  for (long k = 0; k < static_cast<long>(minutes * 60 / 0.004); ++k) {
    const double t = k * 0.004;
    const Skeleton& truth = person.update(t, Vec3::Zero());
    const Skeleton* f = lossy.update(t, truth);
    ASSERT_NE(plain.update(t, truth), nullptr);
    if (f == nullptr || f->t_s == last) continue;
    ++frames;
    if (f->t_s - last > 0.9) ++gaps;  // a period of loss (1 s) between two frames
    EXPECT_TRUE(f->t_s - last < 1.0 / 30 + 1e-9 || f->t_s - last > 0.9) << f->t_s;
    last = f->t_s;
  }
  // 60 periods expected (some overlap into one): within 5 sigma.
  EXPECT_NEAR(gaps, 60.0, 5.0 * std::sqrt(60.0));
  EXPECT_NEAR(frames, 30.0 * 60 * minutes * (1.0 - gaps / (60.0 * minutes)), 40.0);
}

// An Azure Kinect tracker sees the same body with its own joints: the arms,
// torso and head primitives as NiTE's, the forearm ending at the wrist, 0.07 m
// x height / 1.75 short of the hand, along the forearm.
TEST(PeopleTracks, AnAzureKinectTrackerSeesTheBodyWithTheForearmEndingAtTheWrist) {
  using namespace sim;
  PersonParams body;
  body.start = Vec3(1.5, -1.0, 0.0);
  body.height = 1.9;
  PersonAction reach;
  reach.at_s = 0.5;
  reach.kind = PersonAction::Kind::kReach;
  reach.point = Vec3(0.8, -0.6, 1.0);
  reach.duration_s = 1.0;
  PersonAction walk;
  walk.at_s = 3.0;
  walk.point = Vec3(0.0, -2.0, 0.0);
  body.timeline = {reach, walk};
  SyntheticPerson person(body);
  TrackerParams azure;
  azure.layout = SkeletonLayout::azure_kinect32();
  Tracker tracker(azure, 3);
  const PersonModel nite(SkeletonLayout::nite15(), PrimitiveJoints::nite15(), BodyRadii{}, 0.5);
  const PersonModel kinect(azure.layout, PrimitiveJoints::azure_kinect32(), BodyRadii{}, 0.5);
  const double k = body.height / 1.75;
  PersonPrimitives a, b;
  int frames = 0;
  long last_frame = -1;
  for (double t = 0.0; t < 6.0; t += 0.004) {
    const Skeleton& truth = person.update(t, Vec3::Zero());
    const Skeleton* f = tracker.update(t, truth);
    ASSERT_NE(f, nullptr);
    if (f->frame == last_frame) continue;  // a frame captured now: the same body
    last_frame = f->frame;
    ++frames;
    ASSERT_EQ(f->position.size(), 32u);
    for (std::size_t i = 0; i < 32; ++i) {
      EXPECT_TRUE(f->position[i].allFinite()) << azure.layout.joints[i];
      EXPECT_EQ(f->confidence[i], 1.0) << azure.layout.joints[i];
    }
    ASSERT_TRUE(nite.to_primitives(truth, a));
    ASSERT_TRUE(kinect.to_primitives(*f, b));
    for (const int i : {0, 2}) {
      EXPECT_EQ(std::get<Capsule>(a[i]).axis.a, std::get<Capsule>(b[i]).axis.a);
      EXPECT_EQ(std::get<Capsule>(a[i]).axis.b, std::get<Capsule>(b[i]).axis.b);
    }
    EXPECT_EQ(std::get<Triangle>(a[4]).a, std::get<Triangle>(b[4]).a);
    EXPECT_EQ(std::get<Triangle>(a[4]).c, std::get<Triangle>(b[4]).c);
    EXPECT_EQ(std::get<Sphere>(a[5]).center, std::get<Sphere>(b[5]).center);
    for (const int i : {1, 3}) {
      const Segment& hand = std::get<Capsule>(a[i]).axis;
      const Segment& wrist = std::get<Capsule>(b[i]).axis;
      EXPECT_EQ(hand.a, wrist.a);  // the elbow
      const Vec3 along = (hand.b - hand.a).normalized();
      EXPECT_LT((wrist.b - (hand.b - 0.07 * k * along)).norm(), 1e-12);
    }
    // The hand tip past the hand, the pelvis between the hips.
    const auto at = [&](const char* j) { return f->position[azure.layout.index(j)]; };
    EXPECT_NEAR((at("HANDTIP_RIGHT") - at("HAND_RIGHT")).norm(), 0.07 * k, 1e-12);
    EXPECT_LT((at("PELVIS") - 0.5 * (at("HIP_LEFT") + at("HIP_RIGHT"))).norm(), 1e-12);
  }
  EXPECT_GT(frames, 150);
  EXPECT_THROW((void)tracked_joints(person.update(6.0, Vec3::Zero()), SkeletonLayout{"coco17", {}}),
               Error);
  // The Azure Kinect's name with joints in another order: refused, not misplaced.
  SkeletonLayout shuffled = SkeletonLayout::azure_kinect32();
  std::swap(shuffled.joints[0], shuffled.joints[1]);
  EXPECT_THROW((void)tracked_joints(person.update(6.0, Vec3::Zero()), shuffled), Error);
}

// The compile-time joint indices are the layouts' own.
TEST(SkeletonLayout, CompileTimeIndicesAreTheLayoutsOwn) {
  static_assert(joint_index(kNite15Joints, "head") == 0);
  static_assert(joint_index(kAzureKinect32Joints, "EAR_RIGHT") == 31);
  const SkeletonLayout nite = SkeletonLayout::nite15(), azure = SkeletonLayout::azure_kinect32();
  ASSERT_EQ(nite.joints.size(), kNite15Joints.size());
  ASSERT_EQ(azure.joints.size(), kAzureKinect32Joints.size());
  for (std::size_t i = 0; i < kNite15Joints.size(); ++i)
    EXPECT_EQ(nite.index(std::string(kNite15Joints[i])), static_cast<int>(i));
  for (std::size_t i = 0; i < kAzureKinect32Joints.size(); ++i)
    EXPECT_EQ(azure.index(std::string(kAzureKinect32Joints[i])), static_cast<int>(i));
}

// Each obstacle's age is its own person's: a fresh frame of one person
// leaves the other's age growing; age() is the oldest.
TEST(PeopleTracks, EachObstacleIsAsOldAsItsOwnPersonsFrame) {
  PeopleTracks tracks(3, PersonModel::kPaperPrimitives);
  PersonPrimitives a{}, b{};
  for (auto* p : {&a, &b})
    for (Obstacle& o : *p) o = Sphere{Vec3(2, 0, 1), 0.1};
  tracks.see(4, &a, 1.0);
  tracks.see(7, &b, 1.5);
  ASSERT_EQ(tracks.obstacles().size(), 12u);
  for (int j = 0; j < 12; ++j) {
    const double own = tracks.person_of(j) == 4 ? 1.0 : 0.5;
    EXPECT_EQ(tracks.age_of(j, 2.0), own) << j;
  }
  EXPECT_EQ(tracks.age(2.0), 1.0);
  EXPECT_TRUE(std::isinf(tracks.age_of(12, 2.0)));
  EXPECT_TRUE(std::isinf(tracks.age_of(-1, 2.0)));
}

// tracker.layout in a scenario: a shipped layout, the same for everyone.
TEST(PeopleTracks, AScenarioNamesItsTrackersLayout) {
  using namespace sim;
  // The bystander's cell and task, its person replaced.
  const std::string file = std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/bystander.yaml";
  std::string head = testing::read_file(file);
  const std::size_t from = head.find("\nperson:");
  ASSERT_NE(from, std::string::npos);
  head.erase(from, std::min(head.find("\n\n", from + 1), head.size()) - from);
  head += "\n";
  head.replace(head.find("duration_s: 60"), 14, "duration_s: 5");
  head += "people:\n";
  const std::string one = "  - {start: [2, 0], timeline: [], tracker: {layout: azure_kinect32}}\n";
  const Scenario sc = parse_scenario(head + one, file);
  EXPECT_EQ(sc.people.at(0).tracker.layout.name, "azure_kinect32");
  EXPECT_EQ(parse_scenario(head + "  - {start: [2, 0], timeline: []}\n", file)
                .people.at(0)
                .tracker.layout.name,
            "nite15");
  const auto error = [&](const std::string& people) {
    try {
      (void)parse_scenario(head + people, file);
    } catch (const io::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error(one + "  - {start: [3, 0], timeline: []}\n")
                .find("people[1].tracker.layout: expected the first person's (azure_kinect32)"),
            std::string::npos)
      << error(one + "  - {start: [3, 0], timeline: []}\n");
  EXPECT_NE(error("  - {start: [2, 0], timeline: [], tracker: {layout: kinect1}}\n")
                .find("expected nite15 or azure_kinect32"),
            std::string::npos);
  // It runs: the arm sees the tracked (Azure) person.
  RunOptions o;
  o.keep_records = false;
  EXPECT_NO_THROW((void)run_scenario(sc, o));
}

}  // namespace
}  // namespace dangerfield
