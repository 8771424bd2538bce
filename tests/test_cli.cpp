// The command-line tool, run as a user would.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_util.hpp"

namespace dangerfield {
namespace {

using testing::run_cli;

// Without a data directory every command says so and exits 2 (the options'
// defaults are looked up there before the command line is parsed).
TEST(CliRobot, NoDataDirectoryIsAnErrorNotAnAbort) {
  namespace fs = std::filesystem;
  if (fs::exists("/usr/local/share/dangerfield")) GTEST_SKIP() << "an installed data directory";
  const fs::path dir = fs::temp_directory_path() / ("df_nodata_" + std::to_string(::getpid()));
  fs::create_directories(dir / "bin");
  fs::copy_file(DANGERFIELD_CLI, dir / "bin" / "dangerfield", fs::copy_options::overwrite_existing);
  const std::string cmd = "env -u DANGERFIELD_DATA_DIR " + (dir / "bin" / "dangerfield").string() +
                          " --help >" + (dir / "out").string() + " 2>" + (dir / "err").string();
  const int status = std::system(cmd.c_str());
  std::ifstream f(dir / "err");
  const std::string err((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  fs::remove_all(dir);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by a signal: " << err;
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_NE(err.find("error: data directory"), std::string::npos) << err;
}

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
  EXPECT_TRUE(j["within_limits"].get<bool>());
  // Outside the limits the field is still answered, and flagged.
  const auto out = nlohmann::json::parse(run_cli("eval", R"({"q": [0, 3, 0, 0, 0, 0]})").out);
  EXPECT_FALSE(out["within_limits"].get<bool>());
  EXPECT_EQ(out["joints_outside_limits"], nlohmann::json::array({1}));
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

// Boxes and meshes through the CLI: a box equals its 12-triangle mesh from an
// OBJ file (placed by position and rpy_deg), and the pairs name the closest
// points; file errors name the key and the file.
TEST(CliEval, BoxesAndMeshFilesAnswerAlike) {
  const auto dir = std::filesystem::temp_directory_path() / "dangerfield_test_eval_mesh";
  std::filesystem::create_directories(dir);
  // A 0.2 x 0.3 x 0.4 m box about the origin, as an OBJ (12 triangles).
  std::ofstream obj(dir / "box.obj");
  for (int k = 0; k < 8; ++k)
    obj << "v " << ((k & 1) ? 0.1 : -0.1) << " " << ((k & 2) ? 0.15 : -0.15) << " "
        << ((k & 4) ? 0.2 : -0.2) << "\n";
  for (const char* f : {"1 5 7 3", "2 4 8 6", "1 2 6 5", "3 7 8 4", "1 3 4 2", "5 6 8 7"})
    obj << "f " << f << "\n";
  obj.close();
  const std::string head = R"({"q":[0.2,0.3,-0.2,0.1,0.6,0],"qd":[0.5,-0.3,0.4,0.2,0.1,0.3],)";
  const std::string pose = R"("rpy_deg":[10,-20,30])";
  const auto with_box = run_cli(
      "eval", head + R"("obstacles":[{"type":"box","center":[0.7,0.1,0.4],"size":[0.2,0.3,0.4],)" +
                  pose + "}]}");
  ASSERT_EQ(with_box.exit_code, 0) << with_box.err;
  std::ofstream(dir / "query.json")
      << head + R"("obstacles":[{"type":"mesh","file":"box.obj","position":[0.7,0.1,0.4],)" + pose +
             "}]}";
  const auto with_mesh = run_cli("eval --input " + (dir / "query.json").string());
  ASSERT_EQ(with_mesh.exit_code, 0) << with_mesh.err;
  const auto b = nlohmann::json::parse(with_box.out), m = nlohmann::json::parse(with_mesh.out);
  for (const auto& p : b["pairs"])  // the links' axes outside the box: the surface is as near
    ASSERT_GT(p["distance"].get<double>(), 0.0);
  // The mesh's vertices pass through assimp in single precision (~1e-8 m here).
  EXPECT_NEAR(b["sdf"].get<double>(), m["sdf"].get<double>(), 1e-6 * b["sdf"].get<double>());
  EXPECT_NEAR(b["ddf"].get<double>(), m["ddf"].get<double>(), 1e-6 * b["ddf"].get<double>());
  EXPECT_NEAR(b["min_clearance"].get<double>(), m["min_clearance"].get<double>(), 1e-7);
  ASSERT_EQ(b["pairs"].size(), 4u);
  for (std::size_t i = 0; i < 4; ++i)
    for (std::size_t k = 0; k < 3; ++k)
      EXPECT_NEAR(b["pairs"][i]["point"][k].get<double>(), m["pairs"][i]["point"][k].get<double>(),
                  1e-7);
  // Errors: the file relative to the query, a bad scale, a box of negative size.
  std::ofstream(dir / "missing.json") << head + R"("obstacles":[{"type":"mesh","file":"no.stl"}]})";
  const auto missing = run_cli("eval --input " + (dir / "missing.json").string());
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(
      missing.err.find("obstacles[0].file: " + (dir / "no.stl").string() + ": no such mesh file"),
      std::string::npos)
      << missing.err;
  expect_bad(head + R"("obstacles":[{"type":"mesh","file":"x.obj","scale":-1}]})",
             "obstacles[0].scale: expected a scale > 0");
  expect_bad(head + R"("obstacles":[{"type":"box","center":[1,0,0],"size":[1,-1,1]}]})",
             "obstacles[0].size: expected edge lengths >= 0 (m)");
  expect_bad(head + R"("obstacles":[{"type":"box","center":[1,0,0]}]})", "obstacles[0]");
  std::filesystem::remove_all(dir);
}

// A pair's `obstacle` is its index in the input list, clouds counted
// (docs/formats.md): the sphere after a cloud and a point is obstacle 2.
TEST(CliEval, APairNamesItsObstacleByItsPlaceInTheList) {
  const std::string head = R"({"q":[0.2,0.3,-0.2,0.1,0.6,0],"obstacles":[)";
  const auto r = run_cli("eval", head + R"({"type":"cloud","points":[[0.6,0.2,0.9]]},)" +
                                     R"({"type":"point","p":[0.7,-0.2,0.8]},)" +
                                     R"({"type":"cloud","points":[[0.5,0.0,1.0]]},)" +
                                     R"({"type":"sphere","center":[0.6,0.1,0.7],"radius":0.1}]})");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json answer = nlohmann::json::parse(r.out);
  std::set<int> named;
  for (const auto& p : answer["pairs"]) named.insert(p["obstacle"].get<int>());
  EXPECT_EQ(named, (std::set<int>{1, 3}));
}

// A cloud through the CLI: the same field as its points given one by one
// (all exact), and close to it with the fast rule.
TEST(CliEval, CloudsAnswerLikeTheirPointsAndAreCounted) {
  std::string points, singles;
  for (int i = 0; i < 50; ++i) {
    const double x = 0.5 + 0.02 * i, y = -0.4 + 0.017 * i, z = 0.9 - 0.01 * i;
    // Appends only: GCC 12 at -O3 warns falsely (-Wrestrict) on chains of operator+.
    std::string p = "[";
    p.append(std::to_string(x)).append(",").append(std::to_string(y)).append(",");
    p.append(std::to_string(z)).append("]");
    points.append(i ? "," : "").append(p);
    singles.append(i ? "," : "").append(R"({"type":"point","p":)").append(p).append("}");
  }
  const std::string head = R"({"q":[0.2,0.3,-0.2,0.1,0.6,0],"qd":[0.5,-0.3,0.4,0.2,0.1,0.3],)";
  const auto cloud =
      run_cli("eval", head + R"("obstacles":[{"type":"cloud","points":[)" + points + "]}]}");
  const auto exact =
      run_cli("eval", head + R"("cloud_params":{"exact_ratio":1e9},)" +
                          R"("obstacles":[{"type":"cloud","points":[)" + points + "]}]}");
  const auto one_by_one = run_cli("eval", head + R"("obstacles":[)" + singles + "]}");
  ASSERT_EQ(cloud.exit_code, 0) << cloud.err;
  ASSERT_EQ(exact.exit_code, 0) << exact.err;
  ASSERT_EQ(one_by_one.exit_code, 0) << one_by_one.err;
  const auto c = nlohmann::json::parse(cloud.out), e = nlohmann::json::parse(exact.out),
             o = nlohmann::json::parse(one_by_one.out);
  EXPECT_EQ(c["cloud"]["points"], 50);
  EXPECT_EQ(c["cloud"]["pairs_fast"].get<long>() + c["cloud"]["pairs_exact"].get<long>() +
                c["cloud"]["pairs_cut"].get<long>(),
            200);
  EXPECT_GT(c["cloud"]["pairs_fast"].get<long>(), 0);
  EXPECT_EQ(e["cloud"]["pairs_fast"], 0);
  EXPECT_TRUE(c["pairs"].empty());  // no per-pair detail for clouds
  const double df = o["df"].get<double>();
  EXPECT_NEAR(e["df"].get<double>(), df, 1e-12 * df);
  EXPECT_NEAR(c["df"].get<double>(), df, 2e-3 * df);
  EXPECT_NEAR(e["min_clearance"].get<double>(), o["min_clearance"].get<double>(), 1e-12);
  // Single precision: the same pairs, the field within its bound of the double path.
  const auto single =
      run_cli("eval", head + R"("cloud_params":{"precision":"float32"},)" +
                          R"("obstacles":[{"type":"cloud","points":[)" + points + "]}]}");
  ASSERT_EQ(single.exit_code, 0) << single.err;
  const auto f = nlohmann::json::parse(single.out);
  EXPECT_EQ(f["cloud"], c["cloud"]);
  EXPECT_NEAR(f["df"].get<double>(), c["df"].get<double>(), 1e-6 * c["df"].get<double>());
  EXPECT_NE(f["df"].get<double>(), c["df"].get<double>());  // it did run in float
  // A voxel filter merges them: the weight is kept.
  const auto voxel = run_cli(
      "eval", head + R"("obstacles":[{"type":"cloud","voxel_m":0.1,"points":[)" + points + "]}]}");
  ASSERT_EQ(voxel.exit_code, 0) << voxel.err;
  const auto v = nlohmann::json::parse(voxel.out);
  EXPECT_LT(v["cloud"]["points"].get<int>(), 50);
  EXPECT_DOUBLE_EQ(v["cloud"]["weight"].get<double>(), 50.0);
}

TEST(CliEval, BadInputExitsWithTwoAndNamesTheKey) {
  expect_bad(R"({"q":[0,0,0,0,0,0],"obstacles":[{"type":"cloud","points":[[0,0,1],[0,1]]}]})",
             "obstacles[0].points[1]: expected a list of 3 numbers, got 2");
  expect_bad(
      R"({"q":[0,0,0,0,0,0],"obstacles":[{"type":"cloud","points":[[0,0,1]],"weights":[-1]}]})",
      "obstacles[0].weights[0]: expected a weight >= 0");
  expect_bad(R"({"q":[0,0,0,0,0,0],"obstacles":[{"type":"cloud","points":[[0,0,1]],"voxel_m":0}]})",
             "obstacles[0].voxel_m: expected a voxel edge > 0 (m)");
  expect_bad(R"({"q":[0,0,0,0,0,0],"obstacles":[{"type":"cloud","points":{}}]})",
             "obstacles[0].points: expected a list of [x, y, z] (m)");
  expect_bad(R"({"q":[0,0,0,0,0,0],"cloud_params":{"cutoff_m":-1}})",
             "cloud_params.cutoff_m: expected a distance > 0 (m)");
  expect_bad(R"({"q":[0,0,0,0,0,0],"cloud_params":{"precision":"half"}})",
             "cloud_params.precision: expected \"double\" or \"float32\"");
  expect_bad(R"({"q":[0,0,0,0,0,0],"cloud_params":{"precision":32}})",
             "cloud_params.precision: expected \"double\" or \"float32\"");
  expect_bad(R"({"q": [0, 0, 0]})", "stdin: q: expected a list of 6 numbers, got 3");
  // JSON has no NaN or Inf; a number that overflows is how they arrive.
  expect_bad(R"({"q": [0, 0, 0, 0, 0, 1e999]})",
             "stdin: invalid JSON: [json.exception.out_of_range.406] number overflow");
  expect_bad(R"({"q": [0, 0, 0, 0, 0, "x"]})", "q[5]: expected a number, got string");
  // Strict: a key twice is an error (the parser would keep the last one).
  expect_bad(R"({"q": [0, 0, 0, 0, 0, 0], "q": [1, 1, 1, 1, 1, 1]})",
             "stdin: 'q': duplicate key; each key may appear once");
  expect_bad(R"({"q": [0,0,0,0,0,0], "params": {"k1": 1, "k1": 25}})", "'k1': duplicate key");
  // Overflow is an error, never a null; magnitudes past sense are refused.
  expect_bad(R"({"q": [0,0,0,0,0,0], "qd": [1e308,0,0,0,0,0]})",
             "qd[0]: expected |qd| <= 1000 (rad/s or m/s)");
  expect_bad(R"({"q": [1e300,0,0,0,0,0]})", "q[0]: expected |q| <= 100 (rad or m)");
  expect_bad(R"({"q": [0,0,0,0,0,0], "params": {"lambda3": 1e300}})",
             "lambda3: expected an exponent in (0, 10]");
  // A hostile robot name is quoted short.
  const auto name =
      run_cli("eval", R"({"robot": ")" + std::string(100000, 'r') + R"(", "q": [0]})");
  EXPECT_EQ(name.exit_code, 2);
  EXPECT_LT(name.err.size(), 1000u);
  // Past the size limit: refused before parsing, exit 2.
  const auto big = run_cli(
      "eval", R"({"q": [0,0,0,0,0,0], "pad": ")" + std::string((64u << 20) + 16, ' ') + "\"}");
  EXPECT_EQ(big.exit_code, 2);
  EXPECT_NE(big.err.find("stdin: larger than the limit of 67108864 bytes"), std::string::npos)
      << big.err.substr(0, 300);
  expect_bad(R"({"qd": [0, 0, 0, 0, 0, 0]})", "q: required key is missing");
  expect_bad(R"({"q": [0,0,0,0,0,0], "obstacles": [{"type": "cube", "p": [0,0,0]}]})",
             "obstacles[0].type: unknown obstacle type 'cube'; expected point, segment, triangle, "
             "sphere, capsule, box, mesh or cloud");
  expect_bad(
      R"({"q": [0,0,0,0,0,0], "obstacles": [{"type": "sphere", "center": [0,0,1], "radius": -0.1}]})",
      "obstacles[0].radius: expected a radius >= 0 (m)");
  expect_bad(R"({"q": [0,0,0,0,0,0], "obstacles": [{"type": "segment", "a": [0,0,1]}]})",
             "obstacles[0].b: required key is missing");
  expect_bad(R"({"q": [0,0,0,0,0,0], "obstacles": [{"type": "point", "p": [0,0,1], "q": 1}]})",
             "obstacles[0].q: unknown key");
  expect_bad(R"({"robot": "kuka", "q": []})", "unknown robot");
  expect_bad(R"({"q": [0,0,0,0,0,0], "params": {"lambda2": 0}})",
             "params.lambda2: expected an exponent in (0, 10]");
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

// `dangerfield fake-robot` and `dangerfield run`, two processes on loopback,
// as the README shows them.
TEST(CliRun, FakeRobotAndRunEndToEnd) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "dangerfield_test_run";
  fs::remove_all(dir);
  fs::create_directories(dir);
  // A free port for the cell (the test's cell binds port 0).
  std::uint16_t port = 0;
  {
    const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    socklen_t len = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    port = ntohs(a.sin_port);
    ::close(fd);
  }
  std::ifstream in(std::string(DANGERFIELD_TEST_DATA) + "/cells/loopback.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string cell = text.str();
  cell.replace(cell.find("127.0.0.1:0"), 11, "127.0.0.1:" + std::to_string(port));
  std::ofstream((dir / "cell.yaml").string()) << cell;

  const std::string cli = DANGERFIELD_CLI, d = dir.string();
  const std::string cmd =
      "(sleep 0.5; " + cli + " fake-robot --pc 127.0.0.1:" + std::to_string(port) +
      " --bind 127.0.0.1:0 --q0-deg 0,20,-10,0,70,0 --duration 3 " + "--loss 0.1 --report " + d +
      "/report.json > " + d + "/robot.out 2>&1) & " + cli + " run --config " + d +
      "/cell.yaml --duration 2 --log " + d + "/log > " + d + "/run.out 2> " + d +
      "/run.err; echo $? > " + d + "/run.rc; wait";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const auto slurp = [&](const std::string& name) {
    std::ifstream f(d + "/" + name);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  };
  EXPECT_EQ(slurp("run.rc"), "0\n") << slurp("run.err");
  const std::string out = slurp("run.out");
  std::printf("%s%s", slurp("run.err").c_str(), out.c_str());
  for (const char* row : {"compute", "jitter", "missed cycles", "egm:", "faults:"})
    EXPECT_NE(out.find(row), std::string::npos) << row;
  const auto report = nlohmann::json::parse(slurp("report.json"));
  for (const char* key : {"packets_sent", "replies_received", "max_step_rad", "max_speed_ratio",
                          "limit_violations", "malformed_replies"})
    EXPECT_TRUE(report.contains(key)) << key;
  EXPECT_GT(report["replies_received"].get<long>(), 300);
  EXPECT_GT(report["max_step_rad"].get<double>(), 0.0);
  EXPECT_LE(report["max_speed_ratio"].get<double>(), 1.0 + 1e-9);
  EXPECT_EQ(report["limit_violations"].get<long>(), 0);
  EXPECT_EQ(report["malformed_replies"].get<long>(), 0);
  const auto stats = nlohmann::json::parse(slurp("log/run_stats.json"));
  EXPECT_GT(stats["cycles"].get<long>(), 300);
  EXPECT_GT(stats["egm"]["lost"].get<long>(), 0);
  EXPECT_EQ(stats["final_state"], "PROTECTIVE_STOP");  // braked on the end of --duration
  EXPECT_GT(stats["compute"]["p99_us"].get<double>(), 0.0);
  const std::string cycles = slurp("log/cycles.csv");
  EXPECT_EQ(cycles.rfind("t_s,seqno,state,gamma,waypoint,df,", 0), 0u);
  EXPECT_GT(std::count(cycles.begin(), cycles.end(), '\n'), 300);
  EXPECT_NE(slurp("log/transitions.csv").find("stop requested"), std::string::npos);
  fs::remove_all(dir);
}

TEST(CliRun, BadConfigAndOptionsExitWithTwoAndNameTheProblem) {
  const auto missing = run_cli("run --config /nonexistent/cell.yaml");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("/nonexistent/cell.yaml"), std::string::npos) << missing.err;
  const auto no_config = run_cli("run");
  EXPECT_EQ(no_config.exit_code, 2);
  EXPECT_NE(no_config.err.find("--config"), std::string::npos) << no_config.err;
  const auto loss = run_cli("fake-robot --loss 2");
  EXPECT_EQ(loss.exit_code, 2);
  EXPECT_NE(loss.err.find("--loss"), std::string::npos) << loss.err;
  const auto pc = run_cli("fake-robot --pc localhost");
  EXPECT_EQ(pc.exit_code, 2);
  EXPECT_NE(pc.err.find("--pc"), std::string::npos) << pc.err;
  EXPECT_NE(pc.err.find("ADDRESS:PORT"), std::string::npos) << pc.err;
  const auto q0 = run_cli("fake-robot --q0-deg 1,2,3");
  EXPECT_EQ(q0.exit_code, 2);
  EXPECT_NE(q0.err.find("expected 6 values, got 3"), std::string::npos) << q0.err;
  const auto push = run_cli("fake-ft --push 1,2,3");
  EXPECT_EQ(push.exit_code, 2);
  EXPECT_NE(push.err.find("FROM_S,TO_S,fx,fy,fz"), std::string::npos) << push.err;
  const auto person = run_cli("fake-person /nonexistent.jsonl");
  EXPECT_EQ(person.exit_code, 2);
  EXPECT_NE(person.err.find("/nonexistent.jsonl"), std::string::npos) << person.err;
  const auto ur_q0 = run_cli("fake-ur --q0-deg 1,2");
  EXPECT_EQ(ur_q0.exit_code, 2);
  EXPECT_NE(ur_q0.err.find("expected 6 values, got 2"), std::string::npos) << ur_q0.err;
  const auto ur_arm = run_cli("fake-ur --robot iiwa14");
  EXPECT_EQ(ur_arm.exit_code, 2);
  EXPECT_NE(ur_arm.err.find("a UR arm has 6"), std::string::npos) << ur_arm.err;
  const auto slider = run_cli("fake-ur --speed-scaling 1.5");
  EXPECT_EQ(slider.exit_code, 2);
  EXPECT_NE(slider.err.find("--speed-scaling"), std::string::npos) << slider.err;
}

}  // namespace
}  // namespace dangerfield
