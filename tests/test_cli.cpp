// The command-line tool, run as a user would.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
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

namespace dangerfield {
namespace {

using testing::run_cli;

const std::string kQuery = std::string(DANGERFIELD_SOURCE_DIR) + "/examples/eval_person.json";

TEST(CliEval, AnswersTheSchemaAndAgreesWithTheLibrary) {
  const auto r = run_cli("eval --input " + kQuery);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key :
       {"sdf", "ddf", "df", "grad_sdf_q", "grad_df_qd", "min_clearance", "links", "pairs"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["grad_sdf_q"].size(), 6u);
  EXPECT_EQ(j["grad_df_qd"].size(), 6u);
  EXPECT_EQ(j["links"].size(), 4u);
  EXPECT_EQ(j["pairs"].size(), 4u * 6u);  // every (link, obstacle) pair
  double sdf = 0, ddf = 0, min_clearance = 1e300;
  for (const auto& p : j["pairs"]) {
    sdf += p["sdf"].get<double>();
    ddf += p["ddf"].get<double>();
    min_clearance = std::min(min_clearance, p["clearance"].get<double>());
    EXPECT_GE(p["obstacle"].get<int>(), 0);
    EXPECT_LT(p["obstacle"].get<int>(), 6);
  }
  EXPECT_NEAR(sdf, j["sdf"].get<double>(), 1e-9 * sdf);
  EXPECT_NEAR(ddf, j["ddf"].get<double>(), 1e-9 * ddf);
  EXPECT_NEAR(j["df"].get<double>(), sdf + ddf, 1e-9 * (sdf + ddf));
  EXPECT_DOUBLE_EQ(j["min_clearance"].get<double>(), min_clearance);
  EXPECT_GT(j["ddf"].get<double>(), 0.0);
}

TEST(CliEval, DefaultsAndStdin) {
  // qd defaults to zero (no kinetic field), params to the documented defaults, no obstacles.
  const auto r = run_cli("eval", R"({"robot": "ur5e", "q": [0, -1, 1, 0, 0, 0]})");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["sdf"].get<double>(), 0.0);
  EXPECT_TRUE(j["min_clearance"].is_null());
  EXPECT_EQ(j["links"].size(), 6u);
  const auto k = nlohmann::json::parse(run_cli("eval", R"({"q": [0,0,0,0,0,0], "qd": [0,0,0,0,0,0],
      "obstacles": [{"type": "point", "p": [1, 0, 0.5]}]})")
                                           .out);
  EXPECT_EQ(k["ddf"].get<double>(), 0.0);
  EXPECT_GT(k["sdf"].get<double>(), 0.0);
}

void expect_bad(const std::string& input, const std::string& message) {
  const auto r = run_cli("eval", input);
  EXPECT_EQ(r.exit_code, 2) << input;
  EXPECT_NE(r.err.find(message), std::string::npos) << "stderr: " << r.err << "\ninput: " << input;
}

TEST(CliEval, BadInputExitsWithTwoAndNamesTheKey) {
  expect_bad(R"({"q": [0, 0, 0]})", "stdin: q: expected a list of 6 numbers, got 3");
  // JSON has no NaN or Inf; a number that overflows is how they arrive.
  expect_bad(R"({"q": [0, 0, 0, 0, 0, 1e999]})",
             "stdin: invalid JSON: [json.exception.out_of_range.406] number overflow");
  expect_bad(R"({"q": [0, 0, 0, 0, 0, "x"]})", "q[5]: expected a number, got string");
  expect_bad(R"({"qd": [0, 0, 0, 0, 0, 0]})", "q: required key is missing");
  expect_bad(R"({"q": [0,0,0,0,0,0], "obstacles": [{"type": "cube", "p": [0,0,0]}]})",
             "obstacles[0].type: unknown obstacle type 'cube'; expected point, segment, triangle, "
             "sphere or "
             "capsule");
  expect_bad(
      R"({"q": [0,0,0,0,0,0], "obstacles": [{"type": "sphere", "center": [0,0,1], "radius": -0.1}]})",
      "obstacles[0].radius: expected a radius >= 0 (m)");
  expect_bad(R"({"q": [0,0,0,0,0,0], "obstacles": [{"type": "segment", "a": [0,0,1]}]})",
             "obstacles[0].b: required key is missing");
  expect_bad(R"({"q": [0,0,0,0,0,0], "obstacles": [{"type": "point", "p": [0,0,1], "q": 1}]})",
             "obstacles[0].q: unknown key");
  expect_bad(R"({"robot": "kuka", "q": []})", "unknown robot");
  expect_bad(R"({"q": [0,0,0,0,0,0], "params": {"lambda2": 0}})",
             "params.lambda2: expected a finite number > 0");
  expect_bad(R"({"q": [0,0,0,0,0,0], "params": {"gamma": 1}})", "params.gamma: unknown key");
  expect_bad(R"({"q": [0,0,0,0,0,0], "speed": 1})", "speed: unknown key");
  expect_bad(R"({"q": [0,0,0,0,0,0],)", "stdin: invalid JSON");
  const auto r = run_cli("eval --input /nonexistent.json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/nonexistent.json: cannot open file"), std::string::npos) << r.err;
}

TEST(CliField, WritesVtkAndSlices) {
  const std::string out = ::testing::TempDir() + "/dangerfield_field_test";
  const auto r = run_cli("field --input " + kQuery + " --resolution 0.1 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream vtk(out + "/field.vtk");
  std::string line, text;
  int dims[3] = {0, 0, 0};
  while (std::getline(vtk, line)) {
    if (line.rfind("DIMENSIONS", 0) == 0)
      std::sscanf(line.c_str(), "DIMENSIONS %d %d %d", &dims[0], &dims[1], &dims[2]);
    if (line.rfind("SCALARS", 0) == 0) text += line + "\n";
  }
  EXPECT_GT(dims[0] * dims[1] * dims[2], 100);
  EXPECT_NE(text.find("SCALARS sdf float 1"), std::string::npos);
  EXPECT_NE(text.find("SCALARS ddf float 1"), std::string::npos);
  EXPECT_NE(text.find("SCALARS df float 1"), std::string::npos);
  const auto slices = nlohmann::json::parse(std::ifstream(out + "/field_slices.json"));
  EXPECT_EQ(slices["slices"].size(), 3u);
  EXPECT_EQ(slices["links"].size(), 4u);
  // The pictures, where the system interpreter has matplotlib.
  if (r.err.find("figures skipped") == std::string::npos) {
    for (const char* png : {"field_yz.png", "field_xz.png", "field_xy.png"})
      EXPECT_GT(std::filesystem::file_size(out + "/" + png), 1000u) << png;
  }
  std::filesystem::remove_all(out);
}

TEST(CliField, BadOptions) {
  auto r = run_cli("field --input " + kQuery + " --bounds 0,1,0,1,1,0 --out /tmp/df_bad");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--bounds: expected finite min < max"), std::string::npos) << r.err;
  r = run_cli("field --input " + kQuery + " --resolution 0.00001 --out /tmp/df_bad");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--resolution"), std::string::npos) << r.err;
  r = run_cli("field --input " + kQuery + " --through 1,2 --out /tmp/df_bad");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--through: expected 3 numbers"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace dangerfield
