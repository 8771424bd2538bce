// The person: skeleton layouts and their primitives, the skeleton stream
// format, the synthetic person, the tracker model, replay; and the simulated arm.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <tuple>

#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/io/skeleton_json.hpp"
#include "dangerfield/sim/simulator.hpp"
#include "test_util.hpp"

namespace dangerfield {
namespace {

using sim::PersonAction;
using sim::SyntheticPerson;

std::string scenario_path(const std::string& name) {
  return std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/" + name + ".yaml";
}

// A person standing with the right hand reached out.
Skeleton nite_frame() {
  sim::PersonParams p;
  p.start = Vec3(1.0, 0.5, 0.0);
  PersonAction reach;
  reach.at_s = 0.0;
  reach.kind = PersonAction::Kind::kReach;
  reach.point = Vec3(0.6, 0.4, 1.2);
  reach.duration_s = 0.5;
  p.timeline = {reach};
  SyntheticPerson person(p);
  for (double t = 0.0; t < 1.0; t += 0.004) person.update(t, Vec3::Zero());
  return person.update(1.0, Vec3::Zero());
}

void expect_same(const Obstacle& a, const Obstacle& b) {
  ASSERT_EQ(a.index(), b.index());
  std::visit(
      [&](const auto& x) {
        using T = std::decay_t<decltype(x)>;
        const T& y = std::get<T>(b);
        if constexpr (std::is_same_v<T, Capsule>) {
          EXPECT_EQ(x.axis.a, y.axis.a);
          EXPECT_EQ(x.axis.b, y.axis.b);
          EXPECT_EQ(x.radius, y.radius);
        } else if constexpr (std::is_same_v<T, Triangle>) {
          EXPECT_EQ(x.a, y.a);
          EXPECT_EQ(x.b, y.b);
          EXPECT_EQ(x.c, y.c);
        } else if constexpr (std::is_same_v<T, Sphere>) {
          EXPECT_EQ(x.center, y.center);
          EXPECT_EQ(x.radius, y.radius);
        } else {
          FAIL() << "unexpected primitive";
        }
      },
      a);
}

TEST(Person, NiteAndAzureKinectLayoutsGiveTheSamePrimitives) {
  const SkeletonLayout nite = SkeletonLayout::nite15(), azure = SkeletonLayout::azure_kinect32();
  ASSERT_EQ(nite.joints.size(), 15u);
  ASSERT_EQ(azure.joints.size(), 32u);
  const Skeleton n = nite_frame();
  // The same body in the Azure Kinect layout (hands at the wrists).
  Skeleton a = Skeleton::for_layout(azure);
  const std::pair<const char*, const char*> table[] = {{"head", "HEAD"},
                                                       {"left_shoulder", "SHOULDER_LEFT"},
                                                       {"left_elbow", "ELBOW_LEFT"},
                                                       {"left_hand", "WRIST_LEFT"},
                                                       {"right_shoulder", "SHOULDER_RIGHT"},
                                                       {"right_elbow", "ELBOW_RIGHT"},
                                                       {"right_hand", "WRIST_RIGHT"},
                                                       {"left_hip", "HIP_LEFT"},
                                                       {"right_hip", "HIP_RIGHT"},
                                                       {"left_knee", "KNEE_LEFT"},
                                                       {"left_foot", "ANKLE_LEFT"},
                                                       {"right_knee", "KNEE_RIGHT"},
                                                       {"right_foot", "ANKLE_RIGHT"}};
  for (const auto& [from, to] : table) {
    const auto i = static_cast<std::size_t>(nite.index(from));
    const auto j = static_cast<std::size_t>(azure.index(to));
    a.position[j] = n.position[i];
    a.confidence[j] = 1.0;
  }
  const PersonModel pn(nite, PrimitiveJoints::nite15(), BodyRadii{}, 0.5);
  const PersonModel pa(azure, PrimitiveJoints::azure_kinect32(), BodyRadii{}, 0.5);
  PersonPrimitives on{}, oa{};
  PersonIntrusions cn{}, ca{};
  ASSERT_TRUE(pn.to_primitives(n, on, &cn));
  ASSERT_TRUE(pa.to_primitives(a, oa, &ca));
  ASSERT_EQ(pn.primitives(), 10);
  for (int k = 0; k < 10; ++k) {
    expect_same(on[static_cast<std::size_t>(k)], oa[static_cast<std::size_t>(k)]);
    EXPECT_EQ(cn[static_cast<std::size_t>(k)], 0.0);  // every part tracked: no C
  }
  // The paper's six (4 arm capsules, the torso triangle, the head sphere),
  // then the legs: thigh and shank capsules, hip -> knee -> foot.
  EXPECT_TRUE(std::holds_alternative<Capsule>(on[0]) && std::holds_alternative<Capsule>(on[3]));
  EXPECT_TRUE(std::holds_alternative<Triangle>(on[4]));
  EXPECT_EQ(std::get<Sphere>(on[5]).radius, BodyRadii{}.head);
  EXPECT_EQ(std::get<Capsule>(on[1]).radius, BodyRadii{}.forearm);
  const auto at = [&](const char* joint) {
    return n.position[static_cast<std::size_t>(nite.index(joint))];
  };
  EXPECT_EQ(std::get<Capsule>(on[6]).axis.a, at("left_hip"));
  EXPECT_EQ(std::get<Capsule>(on[6]).axis.b, at("left_knee"));
  EXPECT_EQ(std::get<Capsule>(on[6]).radius, BodyRadii{}.thigh);
  EXPECT_EQ(std::get<Capsule>(on[9]).axis.a, at("right_knee"));
  EXPECT_EQ(std::get<Capsule>(on[9]).axis.b, at("right_foot"));
  EXPECT_EQ(std::get<Capsule>(on[9]).radius, BodyRadii{}.shank);
}

// The paper's person: its six primitives as they were, and the legs it does
// not model counted as the torso's C (their reach from the hips).
TEST(Person, ThePapersPersonHasNoLegsAndCountsTheirReachAsC) {
  const SkeletonLayout nite = SkeletonLayout::nite15();
  const PersonModel full(nite, PrimitiveJoints::nite15(), BodyRadii{}, 0.5);
  const PersonModel paper(nite, PrimitiveJoints::nite15(), BodyRadii{}, 0.5, BodyParts::kPaper);
  EXPECT_EQ(paper.primitives(), 6);
  const Skeleton n = nite_frame();
  PersonPrimitives a{}, b{};
  PersonIntrusions ca{}, cb{};
  ASSERT_TRUE(full.to_primitives(n, a, &ca));
  ASSERT_TRUE(paper.to_primitives(n, b, &cb));
  for (int k = 0; k < 6; ++k)
    expect_same(a[static_cast<std::size_t>(k)], b[static_cast<std::size_t>(k)]);
  const double hips = (n.position[static_cast<std::size_t>(nite.index("left_hip"))] -
                       n.position[static_cast<std::size_t>(nite.index("right_hip"))])
                          .norm();
  EXPECT_DOUBLE_EQ(cb[4], BodyRadii{}.leg_reach + 0.5 * hips);
  for (const int k : {0, 1, 2, 3, 5}) EXPECT_EQ(cb[static_cast<std::size_t>(k)], 0.0);
  // A person without legs in the paper's model no longer holds a frame up
  // for a knee it does not use.
  Skeleton knee = n;
  knee.confidence[static_cast<std::size_t>(nite.index("left_knee"))] = 0.0;
  EXPECT_TRUE(paper.to_primitives(knee, b, &cb));
}

// A leg the tracker does not see (below confidence, or not in the layout)
// is where it can be: within its reach of its hip (or, the foot alone, of
// the knee), its C that reach; the frame stays usable.
TEST(Person, AnUntrackedLegIsItsReachFromTheHip) {
  const SkeletonLayout nite = SkeletonLayout::nite15();
  const PersonModel model(nite, PrimitiveJoints::nite15(), BodyRadii{}, 0.5);
  const Skeleton n = nite_frame();
  const auto at = [&](const char* joint) {
    return n.position[static_cast<std::size_t>(nite.index(joint))];
  };
  PersonPrimitives out{};
  PersonIntrusions c{};
  Skeleton knee = n;
  knee.confidence[static_cast<std::size_t>(nite.index("left_knee"))] = 0.2;
  ASSERT_TRUE(model.to_primitives(knee, out, &c));
  EXPECT_EQ(std::get<Capsule>(out[6]).axis.a, at("left_hip"));
  EXPECT_EQ(std::get<Capsule>(out[6]).axis.b, at("left_hip"));
  EXPECT_EQ(std::get<Capsule>(out[7]).axis.b, at("left_hip"));
  EXPECT_EQ(c[6], BodyRadii{}.leg_reach);
  EXPECT_EQ(c[7], BodyRadii{}.leg_reach);
  EXPECT_EQ(c[8], 0.0);  // the other leg is seen
  EXPECT_EQ(c[9], 0.0);
  Skeleton foot = n;
  foot.position[static_cast<std::size_t>(nite.index("right_foot"))].z() = NAN;
  ASSERT_TRUE(model.to_primitives(foot, out, &c));
  EXPECT_EQ(std::get<Capsule>(out[8]).axis.b, at("right_knee"));  // the thigh as seen
  EXPECT_EQ(c[8], 0.0);
  EXPECT_EQ(std::get<Capsule>(out[9]).axis.a, at("right_knee"));
  EXPECT_EQ(std::get<Capsule>(out[9]).axis.b, at("right_knee"));
  const double thigh = (at("right_knee") - at("right_hip")).norm();
  EXPECT_DOUBLE_EQ(c[9], std::max(BodyRadii{}.leg_reach - thigh, 0.5 * BodyRadii{}.leg_reach));
  // A layout without legs: never tracked, C every frame.
  PrimitiveJoints no_legs = PrimitiveJoints::nite15();
  no_legs.left_knee = no_legs.left_foot = no_legs.right_knee = no_legs.right_foot = "";
  const PersonModel legless(nite, no_legs, BodyRadii{}, 0.5);
  ASSERT_TRUE(legless.to_primitives(n, out, &c));
  for (const int k : {6, 7, 8, 9}) EXPECT_EQ(c[static_cast<std::size_t>(k)], BodyRadii{}.leg_reach);
  for (const int k : {0, 1, 2, 3, 4, 5}) EXPECT_EQ(c[static_cast<std::size_t>(k)], 0.0);
}

TEST(Person, LowConfidenceOrBrokenFramesAreAnUnknownPerson) {
  const SkeletonLayout nite = SkeletonLayout::nite15();
  const PersonModel model(nite, PrimitiveJoints::nite15(), BodyRadii{}, 0.5);
  PersonPrimitives out{};
  Skeleton s = nite_frame();
  ASSERT_TRUE(model.to_primitives(s, out));
  Skeleton low = s;
  low.confidence[static_cast<std::size_t>(nite.index("left_elbow"))] = 0.4;
  EXPECT_FALSE(model.to_primitives(low, out));
  Skeleton neck = s;  // a joint the primitives do not use does not matter
  neck.confidence[static_cast<std::size_t>(nite.index("neck"))] = 0.0;
  EXPECT_TRUE(model.to_primitives(neck, out));
  Skeleton hip = s;  // the hips hold the torso and the legs
  hip.confidence[static_cast<std::size_t>(nite.index("left_hip"))] = 0.0;
  EXPECT_FALSE(model.to_primitives(hip, out));
  Skeleton nan = s;
  nan.position[static_cast<std::size_t>(nite.index("head"))].x() = NAN;
  EXPECT_FALSE(model.to_primitives(nan, out));
  Skeleton small = s;
  small.position.pop_back();
  EXPECT_FALSE(model.to_primitives(small, out));
  PrimitiveJoints wrong = PrimitiveJoints::nite15();
  wrong.head = "HEAD";
  EXPECT_THROW(PersonModel(nite, wrong, BodyRadii{}, 0.5), std::invalid_argument);
  BodyRadii negative;
  negative.forearm = -0.1;
  EXPECT_THROW(PersonModel(nite, PrimitiveJoints::nite15(), negative, 0.5), std::invalid_argument);
}

TEST(SkeletonStream, RoundTripsAFrame) {
  const SkeletonLayout nite = SkeletonLayout::nite15();
  Skeleton s = nite_frame();
  s.t_s = 12.3456;
  s.frame = 42;
  s.person = 3;
  s.confidence[2] = 0.0;  // untracked: left out
  s.confidence[4] = 0.35;
  const std::string line = io::skeleton_json(s, nite);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  EXPECT_EQ(line.find("\"torso\""), std::string::npos);
  const Skeleton r = io::parse_skeleton_json(line, nite, "test", 1);
  EXPECT_NEAR(r.t_s, s.t_s, 1e-4);
  EXPECT_EQ(r.frame, 42);
  EXPECT_EQ(r.person, 3);
  for (std::size_t i = 0; i < nite.joints.size(); ++i) {
    EXPECT_NEAR(r.confidence[i], s.confidence[i], 0.005) << nite.joints[i];
    if (s.confidence[i] > 0.0) {
      EXPECT_LT((r.position[i] - s.position[i]).norm(), 1e-3);
    }
  }
}

TEST(SkeletonStream, MalformedFramesNameTheKey) {
  const SkeletonLayout nite = SkeletonLayout::nite15();
  const auto error = [&](const std::string& text) {
    try {
      (void)io::parse_skeleton_json(text, nite, "stream", 7);
    } catch (const io::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string ok = R"({"t":1,"layout":"nite15","joints":{"head":[0,0,1.7,0.9]}})";
  EXPECT_EQ(error(ok), "no error");
  EXPECT_NE(error(R"({"t":1,"layout":"nite15","joints":{)").find("stream:7: malformed JSON"),
            std::string::npos);
  EXPECT_NE(error(R"([1,2])").find("expected a JSON object"), std::string::npos);
  EXPECT_NE(error(R"({"t":1,"layout":"nite15","joints":{},"extra":0})")
                .find("stream:7: extra: unknown key"),
            std::string::npos);
  EXPECT_NE(error(R"({"layout":"nite15","joints":{}})").find("t: required key is missing"),
            std::string::npos);
  EXPECT_NE(error(R"({"t":1,"layout":"azure_kinect32","joints":{}})")
                .find("layout: expected 'nite15', got 'azure_kinect32'"),
            std::string::npos);
  EXPECT_NE(error(R"({"t":1,"layout":"nite15","joints":{"nose":[0,0,1,1]}})")
                .find("joints.nose: unknown joint of the nite15 layout"),
            std::string::npos);
  EXPECT_NE(error(R"({"t":1,"layout":"nite15","joints":{"head":[0,0,1]}})")
                .find("joints.head: expected [x, y, z, confidence]"),
            std::string::npos);
  EXPECT_NE(error(R"({"t":1,"layout":"nite15","joints":{"head":[0,"x",1,1]}})")
                .find("joints.head[1]: expected a number"),
            std::string::npos);
  EXPECT_NE(error(R"({"t":1,"layout":"nite15","joints":{"head":[0,0,1,1.5]}})")
                .find("joints.head[3]: expected a confidence in [0, 1]"),
            std::string::npos);
  EXPECT_NE(error(R"({"t":1e999,"layout":"nite15","joints":{}})").find("stream:7: malformed JSON"),
            std::string::npos);
}

TEST(SkeletonStream, RecordingErrorsNameTheLine) {
  const auto path = std::filesystem::temp_directory_path() / "dangerfield_test_recording.jsonl";
  std::ofstream(path) << R"({"t":1,"layout":"nite15","joints":{}})"
                      << "\n\n"
                      << R"({"t":0.5,"layout":"nite15","joints":{}})"
                      << "\n";
  try {
    (void)io::read_skeleton_file(path.string(), SkeletonLayout::nite15());
    FAIL() << "no error";
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string() +
                                         ":3: t: expected each person's times to increase"),
              std::string::npos)
        << e.what();
  }
  std::filesystem::remove(path);
}

TEST(SyntheticPerson, WalksAtItsSpeedWithAGaitAndStops) {
  sim::PersonParams p;
  p.start = Vec3(3.0, 0.0, 0.0);
  p.heading_deg = 180.0;
  PersonAction walk;
  walk.at_s = 1.0;
  walk.point = Vec3(0.6, 0.0, 0.0);
  walk.speed = 1.2;
  p.timeline = {walk};
  SyntheticPerson person(p);
  const SkeletonLayout& l = SyntheticPerson::layout();
  const auto at = [&](const Skeleton& s, const char* j) {
    return s.position[static_cast<std::size_t>(l.index(j))];
  };
  double arrived = -1.0, min_hand = 1e9, max_hand = -1e9, min_foot = 1e9, max_foot = -1e9;
  for (double t = 0.0; t < 6.0; t += 0.004) {
    const Skeleton& s = person.update(t, Vec3::Zero());
    const double x = at(s, "torso").x();
    if (arrived < 0.0 && x < 0.6 + 0.03) arrived = t;
    if (t > 1.5 && t < 2.5) {  // mid-walk: arms and legs swing along the walk
      const double hand = at(s, "right_hand").x() - at(s, "right_shoulder").x();
      const double foot = at(s, "left_foot").x() - at(s, "left_hip").x();
      min_hand = std::min(min_hand, hand);
      max_hand = std::max(max_hand, hand);
      min_foot = std::min(min_foot, foot);
      max_foot = std::max(max_foot, foot);
    }
  }
  EXPECT_NEAR(arrived, 1.0 + 2.4 / 1.2, 0.1);  // 2.4 m at 1.2 m/s, from t = 1 s
  EXPECT_GT(max_hand - min_hand, 0.2);
  EXPECT_GT(max_foot - min_foot, 0.3);
  // Standing: still, 1.65 m head height for 1.75 m, feet on the floor.
  const Skeleton& a = person.update(6.0, Vec3::Zero());
  const Vec3 head = at(a, "head");
  const Skeleton& b = person.update(7.0, Vec3::Zero());
  EXPECT_LT((at(b, "head") - head).norm(), 1e-9);
  EXPECT_NEAR(head.z(), 1.65, 0.03);
  EXPECT_NEAR(at(b, "left_foot").z(), 0.05, 0.01);
  // Limb lengths hold: upper arm 0.30 m, forearm 0.28 m.
  EXPECT_NEAR((at(b, "right_elbow") - at(b, "right_shoulder")).norm(), 0.30, 1e-6);
  EXPECT_NEAR((at(b, "right_hand") - at(b, "right_elbow")).norm(), 0.28, 1e-6);
}

// A robot on a bench: the person stands on the floor below the base
// (floor_z), walks on it and reaches to base-frame points as they are.
TEST(SyntheticPerson, StandsOnAFloorBelowTheBase) {
  sim::PersonParams p;
  p.start = Vec3(1.5, 0.3, 0.0);
  p.heading_deg = 180.0;
  p.floor_z = -1.0;
  PersonAction walk, reach;
  walk.at_s = 0.5;
  walk.point = Vec3(1.2, 0.3, 0.0);
  walk.speed = 1.0;
  reach.at_s = 2.0;
  reach.kind = PersonAction::Kind::kReach;
  reach.point = Vec3(0.9, 0.35, 0.1);  // just above a bench top at z = -0.1
  reach.duration_s = 1.0;
  p.timeline = {walk, reach};
  SyntheticPerson person(p);
  const SkeletonLayout& l = SyntheticPerson::layout();
  const auto at = [&](const Skeleton& s, const char* j) {
    return s.position[static_cast<std::size_t>(l.index(j))];
  };
  double lowest_foot = 1e9;
  for (double t = 0.0; t < 4.0; t += 0.004)
    lowest_foot = std::min(lowest_foot, at(person.update(t, Vec3::Zero()), "left_foot").z());
  const Skeleton& s = person.update(4.0, Vec3::Zero());
  EXPECT_NEAR(lowest_foot, -1.0 + 0.05, 0.01);  // on the floor while walking too
  EXPECT_NEAR(at(s, "head").z(), -1.0 + 1.65, 0.03);
  EXPECT_NEAR(at(s, "torso").x(), 1.2, 0.03);
  EXPECT_LT((at(s, "right_hand") - reach.point).norm(), 1e-9);  // within reach: exactly there
}

// A person 0.9 m from the base, facing it, who guides the tool with the
// right hand from 1 s to (0.5, 0.3, 1.1) over 2 s.
sim::PersonParams guiding_person(PersonAction* guide) {
  sim::PersonParams p;
  p.start = Vec3(0.9, 0.0, 0.0);
  p.heading_deg = 180.0;
  guide->at_s = 1.0;
  guide->kind = PersonAction::Kind::kGuide;
  guide->point = Vec3(0.5, 0.3, 1.1);
  guide->duration_s = 2.0;
  p.timeline = {*guide};
  return p;
}

TEST(SyntheticPerson, ReachesAndGuidesWithTheHand) {
  PersonAction guide;
  sim::PersonParams p = guiding_person(&guide);
  PersonAction release;
  release.at_s = 4.0;
  release.kind = PersonAction::Kind::kRelease;
  release.duration_s = 1.0;
  p.timeline = {guide, release};
  SyntheticPerson person(p);
  const auto hand = [&](const Skeleton& s) {
    return s.position[static_cast<std::size_t>(SyntheticPerson::layout().index("right_hand"))];
  };
  // A compliant arm: the tool goes where the hand holds it.
  Vec3 tool(0.5, 0.1, 1.0);
  const auto step = [&](double t) {
    person.update(t, tool);
    if (person.guide_anchor()) tool = *person.guide_anchor();
  };
  for (double t = 0.0; t < 1.6; t += 0.004) step(t);
  EXPECT_TRUE(person.touching_tool());
  ASSERT_TRUE(person.guide_anchor().has_value());
  EXPECT_TRUE(person.holding_tool());
  for (double t = 1.6; t < 3.6; t += 0.004) step(t);
  ASSERT_TRUE(person.guide_anchor().has_value());
  EXPECT_LT((*person.guide_anchor() - guide.point).norm(), 1e-9);  // carried to the target
  EXPECT_LT((hand(person.update(3.6, tool)) - guide.point).norm(), 1e-9);
  for (double t = 3.6; t < 4.5; t += 0.004) step(t);
  EXPECT_FALSE(person.guide_anchor().has_value());
  EXPECT_TRUE(person.touching_tool());  // letting go takes the release's duration
  for (double t = 4.5; t < 5.5; t += 0.004) step(t);
  EXPECT_FALSE(person.touching_tool());
  EXPECT_EQ(person.missed_grabs(), 0);
  EXPECT_EQ(person.lost_grips(), 0);
}

// A hand holds the tool only within the person's reach (0.58 m from the
// shoulder for 1.75 m) and while the tool stays within kLoseGrip of it.
TEST(SyntheticPerson, HoldsTheToolOnlyWithinReach) {
  PersonAction guide;
  const sim::PersonParams p = guiding_person(&guide);
  // Out of reach: 0.9 m from the shoulder. No grip, no pull, no touch.
  {
    SyntheticPerson person(p);
    for (double t = 0.0; t < 3.0; t += 0.004) {
      person.update(t, Vec3(0.0, 0.2, 1.0));
      EXPECT_FALSE(person.guide_anchor().has_value()) << t;
    }
    EXPECT_EQ(person.missed_grabs(), 1);
    EXPECT_FALSE(person.touching_tool());
  }
  // A tool that does not move (a stiff arm): the hand pulls away from it
  // and lets go once 0.2 m apart; every pull was within that.
  {
    SyntheticPerson person(p);
    const Vec3 tool(0.5, 0.1, 1.0);
    double widest = 0.0;
    for (double t = 0.0; t < 3.5; t += 0.004) {
      person.update(t, tool);
      if (person.guide_anchor()) widest = std::max(widest, (*person.guide_anchor() - tool).norm());
    }
    EXPECT_EQ(person.lost_grips(), 1);
    EXPECT_FALSE(person.guide_anchor().has_value());
    EXPECT_GT(widest, 0.19);
    EXPECT_LE(widest, SyntheticPerson::kLoseGrip);
  }
}

TEST(Tracker, DeliversAtItsRateLateNoisyAndSometimesNot) {
  sim::TrackerParams tp;
  tp.rate_hz = 30.0;
  tp.latency_s = 0.05;
  tp.noise_m = 0.01;
  tp.dropout = 0.1;
  tp.low_confidence = 0.05;
  const auto run = [&](std::uint64_t seed, std::vector<double>* first_x) {
    sim::PersonParams pp;
    SyntheticPerson person(pp);
    sim::Tracker tracker(tp, seed);
    std::set<long> frames;
    double max_age = 0.0, min_age = 1e9, sq = 0.0;
    int low = 0, joints = 0;
    for (double t = 0.0; t < 20.0; t += 0.004) {
      const Skeleton& truth = person.update(t, Vec3::Zero());
      const Skeleton* f = tracker.update(t, truth);
      if (f == nullptr) continue;
      if (frames.insert(f->frame).second) {
        const double age = t - f->t_s;
        min_age = std::min(min_age, age);
        max_age = std::max(max_age, age);
        for (std::size_t i = 0; i < f->position.size(); ++i) {
          sq += (f->position[i] - truth.position[i]).squaredNorm();
          low += f->confidence[i] < 0.5;
          ++joints;
        }
        if (first_x != nullptr && first_x->size() < 20) first_x->push_back(f->position[0].x());
      }
    }
    return std::tuple{static_cast<double>(frames.size()), min_age, max_age,
                      std::sqrt(sq / (3.0 * joints)), static_cast<double>(low) / joints};
  };
  std::vector<double> xa, xb, xc;
  const auto [n, min_age, max_age, rms, low] = run(1, &xa);
  (void)run(1, &xb);
  (void)run(2, &xc);
  EXPECT_NEAR(n, 600 * 0.9, 40);     // 20 s at 30 Hz, 10 % lost
  EXPECT_GE(min_age, 0.05 - 1e-9);   // never earlier than the latency
  EXPECT_LT(max_age, 0.05 + 0.005);  // delivered in the first cycle after it
  EXPECT_NEAR(rms, 0.01, 0.001);     // the noise it was given
  EXPECT_NEAR(low, 0.05, 0.01);
  EXPECT_EQ(xa, xb);  // seeded
  EXPECT_NE(xa, xc);
}

TEST(SimulatedArm, DelaysLagsAndKeepsItsLimits) {
  const RobotModel model = io::load_robot("irb140");
  sim::ArmParams p;
  p.delay_s = 0.012;
  sim::SimulatedArm arm(model, p, 0.004, VecX::Zero(6));
  VecX target = VecX::Zero(6);
  target[0] = 0.2;
  int first_move = -1;
  for (int k = 0; k < 250; ++k) {
    arm.step(target);
    if (first_move < 0 && arm.q()[0] != 0.0) first_move = k;
    ASSERT_LE(std::abs(arm.qd()[0]), model.velocity_limits()[0] + 1e-12);
  }
  EXPECT_EQ(first_move, 3);            // 12 ms = 3 periods of pure delay
  EXPECT_NEAR(arm.q()[0], 0.2, 1e-3);  // settled within a second
  target[1] = 100.0;                   // a reference far beyond the limit: the arm stops at it
  for (int k = 0; k < 2000; ++k) arm.step(target);
  EXPECT_LE(arm.q()[1], model.upper_limits()[1]);
}

TEST(Replay, ARecordedPersonReproducesTheRun) {
  // scenarios/recordings/head_on_person.jsonl was recorded from head_on.yaml.
  const sim::Scenario live = sim::load_scenario(scenario_path("head_on"));
  const sim::Scenario replay = sim::load_scenario(scenario_path("head_on_replay"));
  ASSERT_FALSE(replay.replay.empty());
  const sim::SimResult a = sim::run_scenario(live), b = sim::run_scenario(replay);
  ASSERT_EQ(a.summary.suspensions.size(), 1u);
  ASSERT_EQ(b.summary.suspensions.size(), 1u);
  // The same frames, rounded to 1 mm: the same outcome within a few cycles.
  EXPECT_NEAR(a.summary.suspensions[0].first, b.summary.suspensions[0].first, 0.2);
  EXPECT_NEAR(a.summary.suspensions[0].second, b.summary.suspensions[0].second, 0.2);
  EXPECT_NEAR(a.summary.min_clearance_m, b.summary.min_clearance_m, 0.02);
  EXPECT_EQ(b.summary.contacts, 0);
  EXPECT_EQ(b.summary.protective_stops, 0);
}

}  // namespace
}  // namespace dangerfield
