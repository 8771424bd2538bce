// The command-line tool, run as a user would.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli_util.hpp"

namespace dangerfield {
namespace {

using testing::run_cli;

TEST(CliRobot, PrintsKinematicsAtZero) {
  const auto r = run_cli("robot irb140");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["dof"], 6);
  const auto p = j["tool"]["position"];
  EXPECT_NEAR(p[0].get<double>(), 0.515, 1e-12);
  EXPECT_NEAR(p[1].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(p[2].get<double>(), 0.712, 1e-12);
  EXPECT_EQ(j["links"].size(), 4u);
  EXPECT_EQ(j["tool_jacobian"].size(), 6u);
  EXPECT_TRUE(j["within_limits"].get<bool>());
}

TEST(CliRobot, DegreesAndLimits) {
  const auto r = run_cli("robot irb140 --deg --q 0,120,0,0,0,0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["q"][1].get<double>(), 120 * M_PI / 180, 1e-15);
  EXPECT_FALSE(j["within_limits"].get<bool>());  // joint 2 stops at 110 deg
}

TEST(CliRobot, BadInputExitsWithTwoAndNamesTheProblem) {
  auto r = run_cli("robot irb140 --q 0,0,0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--q: expected 6 joint values, got 3"), std::string::npos) << r.err;
  r = run_cli("robot irb140 --q 0,0,0,0,0,nan");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--q[5]: expected a finite number"), std::string::npos) << r.err;
  r = run_cli("robot kuka");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("unknown robot"), std::string::npos) << r.err;
  r = run_cli("frobnicate");
  EXPECT_EQ(r.exit_code, 2);
}

}  // namespace
}  // namespace dangerfield
