// Loading robots: the shipped ones, and every kind of bad input with the
// message it must produce (file, line, element, what was expected).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "dangerfield/io/config_error.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "test_util.hpp"

namespace dangerfield {
namespace {
namespace fs = std::filesystem;

const char* kUrdf = R"(<?xml version="1.0"?>
<robot name="two">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="0" velocity="1"/>
  </joint>
  <link name="l1"/>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="0" velocity="1"/>
  </joint>
  <link name="l2"/>
  <joint name="tip" type="fixed">
    <parent link="l2"/><child link="flange"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
  </joint>
  <link name="flange"/>
</robot>
)";

const char* kYaml = R"(name: two
urdf: two.urdf
tool: {frame: flange}
links:
  - {name: a, from: l1, to: l2, radius: 0.1}
  - {name: b, from: l2, to: flange, radius: 0.05}
joints:
  j1: {acceleration: 5}
  j2: {acceleration: 5}
)";

class RobotFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dangerfield_loader_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  static std::string replace(std::string s, const std::string& from, const std::string& to) {
    const auto pos = s.find(from);
    EXPECT_NE(pos, std::string::npos) << from;
    return s.replace(pos, from.size(), to);
  }
  // Loads and returns the error message ("" if it loaded).
  std::string error_of(const std::string& urdf, const std::string& yaml) {
    write("two.urdf", urdf);
    const std::string path = write("two.yaml", yaml);
    try {
      io::load_robot(path);
    } catch (const io::ConfigError& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(RobotFiles, ValidFilesLoad) {
  EXPECT_EQ(error_of(kUrdf, kYaml), "");
  const RobotModel m = io::load_robot((dir_ / "two.yaml").string());
  EXPECT_EQ(m.dof(), 2);
  EXPECT_EQ(m.links().size(), 2u);
  EXPECT_EQ(m.joints()[0].limits.acceleration, 5.0);
  EXPECT_EQ(m.joints()[1].limits.lower, -1.0);
}

TEST_F(RobotFiles, MalformedUrdf) {
  const std::string e = error_of(replace(kUrdf, "</robot>", "</robt>"), kYaml);
  EXPECT_NE(e.find("two.urdf"), std::string::npos) << e;
  EXPECT_NE(e.find("malformed URDF"), std::string::npos) << e;
}

TEST_F(RobotFiles, UrdfJointWithMissingParentLink) {
  const std::string e =
      error_of(replace(kUrdf, "<parent link=\"l1\"/>", "<parent link=\"nowhere\"/>"), kYaml);
  EXPECT_NE(e.find("two.urdf: malformed URDF"), std::string::npos) << e;
  EXPECT_NE(e.find("nowhere"), std::string::npos) << e;
}

TEST_F(RobotFiles, YamlNamesAJointTheUrdfLacks) {
  const std::string e = error_of(kUrdf, std::string(kYaml) + "  j7: {acceleration: 5}\n");
  EXPECT_NE(e.find("two.yaml:10: joints.j7: no movable joint 'j7'"), std::string::npos) << e;
  EXPECT_NE(e.find("expected one of: j1, j2"), std::string::npos) << e;
}

TEST_F(RobotFiles, MissingAccelerationLimit) {
  const std::string e = error_of(kUrdf, replace(kYaml, "  j2: {acceleration: 5}\n", ""));
  EXPECT_NE(e.find("joints.j2: no acceleration limit"), std::string::npos) << e;
  EXPECT_NE(e.find("expected 'joints.j2.acceleration'"), std::string::npos) << e;
}

TEST_F(RobotFiles, YamlLinkFrameTheUrdfLacks) {
  const std::string e =
      error_of(kUrdf, replace(kYaml, "from: l2, to: flange", "from: l2, to: link_9"));
  EXPECT_NE(e.find("two.yaml:6: links[1].to: no link or frame 'link_9' in URDF"), std::string::npos)
      << e;
  EXPECT_NE(e.find("expected one of: base, flange, l1, l2"), std::string::npos) << e;
}

TEST_F(RobotFiles, ToolFrameTheUrdfLacks) {
  const std::string e = error_of(kUrdf, replace(kYaml, "frame: flange", "frame: tool0"));
  EXPECT_NE(e.find("two.yaml:3: tool.frame: no link 'tool0'"), std::string::npos) << e;
}

TEST_F(RobotFiles, NonSerialTree) {
  const std::string branch = R"(<joint name="side" type="revolute">
    <parent link="l1"/><child link="side_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="0" velocity="1"/>
  </joint>
  <link name="side_link"/>
</robot>)";
  const std::string e = error_of(replace(kUrdf, "</robot>", branch), kYaml);
  EXPECT_NE(e.find("two.urdf:21: joint 'side': robot is not a serial chain"), std::string::npos)
      << e;
  // A fixed side branch (a sensor frame) is fine.
  const std::string fixed = R"(<joint name="cam" type="fixed">
    <parent link="l1"/><child link="camera"/><origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="camera"/>
</robot>)";
  EXPECT_EQ(error_of(replace(kUrdf, "</robot>", fixed), kYaml), "");
}

TEST_F(RobotFiles, LimitsOutOfOrder) {
  std::string e = error_of(
      kUrdf, replace(kYaml, "j2: {acceleration: 5}", "j2: {acceleration: 5, position: [1, -1]}"));
  EXPECT_NE(e.find("two.yaml:9: joints.j2.position: position limits out of order"),
            std::string::npos)
      << e;
  e = error_of(replace(kUrdf, "lower=\"-1\" upper=\"1\"", "lower=\"1\" upper=\"-1\""), kYaml);
  EXPECT_NE(e.find("two.urdf:10: joint 'j2' <limit>: position limits out of order"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("expected lower < upper"), std::string::npos) << e;
  e = error_of(kUrdf, replace(kYaml, "j1: {acceleration: 5}", "j1: {acceleration: -5}"));
  EXPECT_NE(e.find("two.yaml:8: joints.j1.acceleration: expected a limit > 0"), std::string::npos)
      << e;
}

TEST_F(RobotFiles, BothUnitsForOneLimit) {
  const std::string e = error_of(kUrdf, replace(kYaml, "j1: {acceleration: 5}",
                                                "j1: {acceleration: 5, acceleration_deg: 300}"));
  EXPECT_NE(e.find("joints.j1.acceleration_deg: give either 'acceleration' or 'acceleration_deg'"),
            std::string::npos)
      << e;
}

TEST_F(RobotFiles, UnknownMissingAndMistypedKeys) {
  std::string e = error_of(kUrdf, std::string(kYaml) + "colour: red\n");
  EXPECT_NE(e.find("two.yaml:10: colour: unknown key; expected one of:"), std::string::npos) << e;
  e = error_of(kUrdf, replace(kYaml, "tool: {frame: flange}\n", ""));
  EXPECT_NE(e.find("two.yaml:1: tool: required key is missing"), std::string::npos) << e;
  e = error_of(kUrdf, replace(kYaml, "radius: 0.1", "radius: thick"));
  EXPECT_NE(e.find("two.yaml:5: links[0].radius: expected a number, got a scalar 'thick'"),
            std::string::npos)
      << e;
  e = error_of(kUrdf, replace(kYaml, "radius: 0.1", "radius: -0.1"));
  EXPECT_NE(e.find("links[0].radius: expected a radius >= 0"), std::string::npos) << e;
  e = error_of(kUrdf, replace(kYaml, "links:", "links: 3\nx:"));
  EXPECT_NE(e.find("links: expected a list"), std::string::npos) << e;
}

TEST_F(RobotFiles, YamlSyntaxErrorHasLine) {
  const std::string e = error_of(kUrdf, replace(kYaml, "links:", "links: [\n"));
  EXPECT_NE(e.find("two.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("YAML syntax"), std::string::npos) << e;
}

TEST_F(RobotFiles, MissingFiles) {
  std::string e = error_of(kUrdf, replace(kYaml, "urdf: two.urdf", "urdf: three.urdf"));
  EXPECT_NE(e.find("two.yaml:2: urdf: URDF file"), std::string::npos) << e;
  EXPECT_NE(e.find("does not exist"), std::string::npos) << e;
  try {
    io::load_robot("no_such_robot");
    FAIL();
  } catch (const io::ConfigError& err) {
    std::string names;
    for (const std::string& n : testing::shipped_robots()) names += (names.empty() ? "" : ", ") + n;
    EXPECT_NE(std::string(err.what())
                  .find("unknown robot; expected a path to a robot YAML or one of: " + names),
              std::string::npos)
        << err.what();
  }
}

TEST(ShippedRobots, AllLoad) {
  const auto names = io::shipped_robots();
  EXPECT_GE(names.size(), 2u);
  for (const auto& n : names) {
    const RobotModel m = io::load_robot(n);
    EXPECT_EQ(m.name(), n);
    EXPECT_EQ(m.dof(), testing::robot_expectations(n).dof) << n;
  }
}

TEST(RobotModelValidation, ProgrammaticDescriptionsAreValidated) {
  RobotDescription d;
  d.name = "bad";
  d.joints = {{"j", JointType::kRevolute, Vec3::UnitZ(), {1.0, -1.0, 1.0, 1.0}}};
  d.frames = {{"base", -1, Eigen::Isometry3d::Identity(), -1, 0},
              {"l1", 0, Eigen::Isometry3d::Identity(), 0, 0}};
  d.links = {{"a", {0, Vec3::Zero()}, {1, Vec3::UnitX()}, 0.1}};
  d.tool_frame = 1;
  try {
    RobotModel m(d);
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_EQ(e.element(), "joint 'j'");
    EXPECT_NE(std::string(e.what()).find("expected lower < upper"), std::string::npos);
  }
  d.joints[0].limits = {-1.0, 1.0, 1.0, 1.0};
  d.joints[0].axis = Vec3::Zero();
  EXPECT_THROW(RobotModel{d}, ModelError);
  d.joints[0].axis = Vec3(0, 0, 2);
  const RobotModel m(d);
  EXPECT_DOUBLE_EQ(m.joints()[0].axis.norm(), 1.0);  // normalised
}

// Issue-style hostile robot files: each refused at load with its place.
TEST_F(RobotFiles, JointsFormingACycleAreAnErrorNotAHang) {
  // base -> x, and l1 -> l2 -> l1: a loop that hangs off nothing.
  const std::string urdf = R"(<?xml version="1.0"?>
<robot name="loop">
  <link name="base"/>
  <joint name="j0" type="fixed"><parent link="base"/><child link="x"/></joint>
  <link name="x"/>
  <link name="l1"/>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="0" velocity="1"/>
  </joint>
  <link name="l2"/>
  <joint name="back" type="fixed"><parent link="l2"/><child link="l1"/></joint>
</robot>
)";
  const std::string yaml = R"(name: loop
urdf: two.urdf
tool: {frame: TOOL}
links:
  - {name: a, from: l1, to: l2, radius: 0.1}
)";
  // The tool on the loop: the walk to the root would never end.
  std::string e = error_of(urdf, replace(yaml, "TOOL", "l2"));
  EXPECT_NE(e.find("two.urdf:11: link 'l2': the joints form a cycle through this link"),
            std::string::npos)
      << e;
  // The tool off it: the loop's links are not connected to the root.
  e = error_of(urdf, replace(yaml, "TOOL", "x"));
  EXPECT_NE(e.find("two.urdf:6: link 'l1': not connected to the root link 'base'"),
            std::string::npos)
      << e;
}

TEST_F(RobotFiles, UrdfVelocityOfZeroOrBelowIsAnError) {
  for (const char* v : {"0", "-1"}) {
    const std::string e = error_of(replace(kUrdf, R"(effort="0" velocity="1"/>
  </joint>
  <link name="l2"/>)",
                                           std::string(R"(effort="0" velocity=")") + v + R"("/>
  </joint>
  <link name="l2"/>)"),
                                   kYaml);
    EXPECT_NE(e.find("two.urdf:10: joint 'j2' <limit>: velocity"), std::string::npos) << e;
    EXPECT_NE(e.find("expected a finite value > 0"), std::string::npos) << e;
  }
}

TEST_F(RobotFiles, UrdfOriginFarAwayIsAnError) {
  const std::string e = error_of(replace(kUrdf, "0.5 0 0", "1e300 0 0"), kYaml);
  EXPECT_NE(e.find("two.urdf:10: joint 'j2' <origin>: expected a finite offset within 100 m"),
            std::string::npos)
      << e;
}

TEST_F(RobotFiles, DuplicateLinkNamesKeysAndDocumentsAreErrors) {
  std::string e = error_of(kUrdf, replace(kYaml, "{name: b,", "{name: a,"));
  EXPECT_NE(e.find("two.yaml:6: links[1].name: a name not used by another link, got 'a'"),
            std::string::npos)
      << e;
  e = error_of(kUrdf,
               replace(kYaml, "tool: {frame: flange}\n", "tool: {frame: flange}\nname: x\n"));
  EXPECT_NE(e.find("two.yaml:4: name: duplicate key (first at line 1)"), std::string::npos) << e;
  e = error_of(kUrdf, std::string(kYaml) + "---\nname: other\n");
  EXPECT_NE(e.find("two.yaml:10: a second YAML document"), std::string::npos) << e;  // its ---
}

TEST_F(RobotFiles, AnOversizedOrNonFileYamlIsRefusedBeforeParsing) {
  const std::string big = write("big.yaml", std::string(5u << 20, '#'));
  try {
    io::load_robot(big);
    ADD_FAILURE() << "loaded";
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("larger than the limit of 4194304 bytes"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(io::load_robot(dir_.string()), io::ConfigError);
}

// A value in a message: printable UTF-8 (a user's path in their language)
// as it is, every other byte as \xNN; cut by characters, not bytes.
TEST(Excerpt, KeepsPrintableUtf8AndEscapesTheRest) {
  EXPECT_EQ(io::excerpt("/tmp/n\xc3\xb6_such_\xe8\xb7\xaf\xe5\xbe\x84/r.yaml"),
            "'/tmp/n\xc3\xb6_such_\xe8\xb7\xaf\xe5\xbe\x84/r.yaml'");
  EXPECT_EQ(io::excerpt("a\x01"
                        "b\\"),
            "'a\\x01b\\x5c'");
  EXPECT_EQ(io::excerpt("\xff\xfe"), "'\\xff\\xfe'");           // not UTF-8
  EXPECT_EQ(io::excerpt("\xc0\xaf"), "'\\xc0\\xaf'");           // an overlong '/'
  EXPECT_EQ(io::excerpt("\xed\xa0\x80"), "'\\xed\\xa0\\x80'");  // a surrogate
  EXPECT_EQ(io::excerpt("x\xe2\x80\xae"
                        "y"),
            "'x\\xe2\\x80\\xaey'");                    // a bidirectional override
  EXPECT_EQ(io::excerpt("\xc2\x85"), "'\\xc2\\x85'");  // a C1 control
  EXPECT_EQ(io::excerpt("\xe8\xb7"), "'\\xe8\\xb7'");  // cut short
  EXPECT_EQ(io::excerpt("\xc3\xb6\xc3\xb6\xc3\xb6", 2), "'\xc3\xb6\xc3\xb6'... (6 bytes)");
  EXPECT_EQ(io::excerpt("abc", 3, false), "abc");
}

}  // namespace
}  // namespace dangerfield
