// `cubexr register-camera` in-process: a PAIRS.csv from a known T_S_C (with the controller's
// orientation and a grip offset), the configuration written with every other key kept, and the
// errors a user meets (bad rows, bad headers, degenerate holds, a broken configuration).
#include <gtest/gtest.h>
#include <json/reader.h>
#include <json/value.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/cli_runner.hpp"
#include "tests/support/temp_dir.hpp"

namespace cubexr::tools {
void register_register_camera(CLI::App& app);
}

namespace cubexr::tracker {
namespace {

int run(const std::vector<std::string>& args, std::string* err = nullptr,
        std::string* out = nullptr) {
  return cubexr::testing::run_cli_command(tools::register_register_camera, "register-camera",
                                          args, err, out);
}

Eigen::Isometry3d truth_T_S_C() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(2.0, Eigen::Vector3d(-0.2, 0.9, 0.4).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(-0.8, 1.4, 0.6);
  return T;
}

const Eigen::Vector3d kOffset_G(0.01, -0.03, 0.08);

// Rows p_C, p_S_G (the grip origin), q_S_G: the cube's centre p_S = p_S_G + R_S_G offset_G lies
// at T_S_C p_C (plus `noise_m` of noise per axis in the camera's measurement).
void write_pairs(const std::string& path, size_t n, double noise_m = 0.0, uint32_t seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> x(-0.5, 0.5), y(-0.3, 0.3), z(0.6, 1.6), u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::ofstream out(path);
  out << "p_C_x,p_C_y,p_C_z,p_S_x,p_S_y,p_S_z,q_S_G_w,q_S_G_x,q_S_G_y,q_S_G_z\n";
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p_C(x(rng), y(rng), z(rng));
    const Eigen::Quaterniond q_S_G = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
    const Eigen::Vector3d p_S_G = truth_T_S_C() * p_C - q_S_G * kOffset_G;
    const Eigen::Vector3d measured = p_C + noise_m * Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    char line[400];
    std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n",
                  measured.x(), measured.y(), measured.z(), p_S_G.x(), p_S_G.y(), p_S_G.z(),
                  q_S_G.w(), q_S_G.x(), q_S_G.y(), q_S_G.z());
    out << line;
  }
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

Json::Value parse(const std::string& text) {
  Json::CharReaderBuilder builder;
  Json::Value root;
  std::string errors;
  std::istringstream in(text);
  EXPECT_TRUE(Json::parseFromStream(builder, in, &root, &errors)) << errors << "\n" << text;
  return root;
}

Eigen::Isometry3d pose_from(const Json::Value& pose) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(pose["p"][0].asDouble(), pose["p"][1].asDouble(), pose["p"][2].asDouble());
  T.linear() = Eigen::Quaterniond(pose["q"][0].asDouble(), pose["q"][1].asDouble(),
                                  pose["q"][2].asDouble(), pose["q"][3].asDouble())
                   .toRotationMatrix();
  return T;
}

const char* kConfig = R"({
  // the user's own note
  "device": { "id": "a4cf12f0e1d2" },
  "camera": { "source": "http://10.0.0.2:8080/stream.mjpg", "intrinsics": "cam.yaml" },
  "hand": "right",
  "force_full_scale_n": 20.5,
  "emulate": ["khr/simple_controller", "valve/index_controller"],
  "log": { "level": "info", "file": "" },
  "registration": {
    "reference_space": "LOCAL",
    "T_S_C": { "p": [0, 0, 0], "q": [1, 0, 0, 0] }
  }
})";

TEST(RegisterCameraCli, WritesTheConfigurationKeepingEveryOtherKey) {
  const cubexr::testing::TempDir dir("cubexr_register_camera");
  write_pairs(dir.file("pairs.csv"), 6);
  write_text(dir.file("config.json"), kConfig);
  std::string err, out;
  const int code = run({"--pairs", dir.file("pairs.csv"), "--offset", "0.01,-0.03,0.08", "--config",
                        dir.file("config.json"), "--write", "--json"},
                       &err, &out);
  ASSERT_EQ(code, 0) << err;
  EXPECT_EQ(err.find("warning"), std::string::npos) << err;

  const Json::Value result = parse(out);
  EXPECT_EQ(result["pairs"].asUInt(), 6u);
  EXPECT_EQ(result["pairs_used"].asUInt(), 6u);
  EXPECT_LT(result["rms_mm"].asDouble(), 1e-6);
  EXPECT_EQ(result["residuals_mm"].size(), 6u);
  EXPECT_EQ(result["rejected"].size(), 0u);
  EXPECT_EQ(result["reference_space"].asString(), "LOCAL");
  EXPECT_LT((pose_from(result["T_S_C"]).matrix() - truth_T_S_C().matrix()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GE(result["T_S_C"]["q"][0].asDouble(), 0.0);

  const Json::Value before = parse(kConfig);
  const std::string written = read_text(dir.file("config.json"));
  const Json::Value after = parse(written);
  for (const std::string& key : before.getMemberNames()) {
    if (key != "registration") {
      EXPECT_EQ(after[key], before[key]) << key;
    }
  }
  EXPECT_EQ(after.getMemberNames().size(), before.getMemberNames().size());
  EXPECT_EQ(after["registration"].getMemberNames().size(), 2u);
  EXPECT_EQ(after["registration"]["reference_space"].asString(), "LOCAL");
  EXPECT_EQ(after["registration"]["T_S_C"], result["T_S_C"]);
  EXPECT_LT((pose_from(after["registration"]["T_S_C"]).matrix() - truth_T_S_C().matrix())
                .cwiseAbs()
                .maxCoeff(),
            1e-9);
  EXPECT_NE(written.find("the user's own note"), std::string::npos) << written;
  EXPECT_NE(written.find("20.5"), std::string::npos) << written;  // numbers as the user wrote them
  // Replaced through a temporary file that is gone now.
  size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 2u);
}

TEST(RegisterCameraCli, CreatesTheRegistrationWithStage) {
  const cubexr::testing::TempDir dir("cubexr_register_camera");
  write_pairs(dir.file("pairs.csv"), 5);
  write_text(dir.file("config.json"), R"({"hand": "left"})");
  std::string err, out;
  ASSERT_EQ(run({"--pairs", dir.file("pairs.csv"), "--offset", "0.01,-0.03,0.08", "--config",
                 dir.file("config.json"), "--write"},
                &err, &out),
            0)
      << err;
  const Json::Value after = parse(read_text(dir.file("config.json")));
  EXPECT_EQ(after["hand"].asString(), "left");
  EXPECT_EQ(after["registration"]["reference_space"].asString(), "STAGE");
  EXPECT_LT((pose_from(after["registration"]["T_S_C"]).matrix() - truth_T_S_C().matrix())
                .cwiseAbs()
                .maxCoeff(),
            1e-9);
  EXPECT_NE(out.find("T_S_C {\"p\":["), std::string::npos) << out;
  EXPECT_NE(out.find("over 5 of 5 pairs"), std::string::npos) << out;
  EXPECT_NE(out.find("wrote registration.T_S_C (STAGE)"), std::string::npos) << out;

  // A configuration that does not exist yet is created.
  ASSERT_EQ(run({"--pairs", dir.file("pairs.csv"), "--offset", "0.01,-0.03,0.08", "--config",
                 dir.file("new.json"), "--write"},
                &err, &out),
            0)
      << err;
  EXPECT_EQ(parse(read_text(dir.file("new.json")))["registration"]["reference_space"].asString(),
            "STAGE");
}

TEST(RegisterCameraCli, PrintsWithoutWritingAndWarnsOnLargeResiduals) {
  const cubexr::testing::TempDir dir("cubexr_register_camera");
  write_pairs(dir.file("pairs.csv"), 8);
  std::string err, out;
  // Without --offset the grip origin is taken as the cube's centre: 8 cm off, in directions
  // that vary with the controller's orientation.
  ASSERT_EQ(run({"--pairs", dir.file("pairs.csv"), "--json"}, &err, &out), 0) << err;
  EXPECT_NE(err.find("warning: rms residual"), std::string::npos) << err;
  EXPECT_GT(parse(out)["rms_mm"].asDouble(), 5.0);

  write_pairs(dir.file("noisy.csv"), 8, 0.001, 3);
  ASSERT_EQ(run({"--pairs", dir.file("noisy.csv"), "--offset", "0.01,-0.03,0.08"}, &err, &out), 0)
      << err;
  EXPECT_EQ(err.find("warning"), std::string::npos) << err;
}

TEST(RegisterCameraCli, ReportsARejectedPairByLine) {
  const cubexr::testing::TempDir dir("cubexr_register_camera");
  write_pairs(dir.file("pairs.csv"), 8, 0.0005, 4);
  // Move the cube of the fourth row (line 5) by 20 cm in the camera.
  std::string text = read_text(dir.file("pairs.csv"));
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  const size_t comma = lines[4].find(',');
  lines[4] = std::to_string(std::stod(lines[4].substr(0, comma)) + 0.2) + lines[4].substr(comma);
  text.clear();
  for (const std::string& l : lines) text += l + "\n";
  write_text(dir.file("pairs.csv"), text);
  std::string err, out;
  ASSERT_EQ(run({"--pairs", dir.file("pairs.csv"), "--offset", "0.01,-0.03,0.08", "--json"}, &err, &out),
            0)
      << err;
  const Json::Value result = parse(out);
  ASSERT_EQ(result["rejected"].size(), 1u) << out;
  EXPECT_EQ(result["rejected"][0]["line"].asUInt(), 5u);
  EXPECT_GT(result["rejected"][0]["residual_mm"].asDouble(), 150.0);
  EXPECT_EQ(result["pairs_used"].asUInt(), 7u);
  ASSERT_EQ(run({"--pairs", dir.file("pairs.csv"), "--offset", "0.01,-0.03,0.08"}, &err, &out), 0);
  EXPECT_NE(out.find("rejected " + dir.file("pairs.csv") + ":5: residual"), std::string::npos) << out;
}

TEST(RegisterCameraCli, BadCsvNamesTheFileLineAndColumn) {
  const cubexr::testing::TempDir dir("cubexr_register_camera");
  const std::string csv = dir.file("pairs.csv");
  const std::string header = "p_C_x,p_C_y,p_C_z,p_S_x,p_S_y,p_S_z\n";
  std::string err;

  write_text(csv, header + "0,0,1,0,0,1\n# a comment\n0.1,0,1,0.1,abc,1\n");
  EXPECT_EQ(run({"--pairs", csv}, &err), 4);
  EXPECT_NE(err.find(csv + ":4: column 'p_S_y'"), std::string::npos) << err;

  write_text(csv, header + "0,0,1,0,0,1\n0,0,1,0,0\n");
  EXPECT_EQ(run({"--pairs", csv}, &err), 4);
  EXPECT_NE(err.find(csv + ":3: expected 6 fields"), std::string::npos) << err;

  write_text(csv, header + "0,0,1,0,inf,1\n");
  EXPECT_EQ(run({"--pairs", csv}, &err), 4);
  EXPECT_NE(err.find(csv + ":2: column 'p_S_y': not a finite number"), std::string::npos) << err;

  write_text(csv, "p_C_x,p_C_y,p_C_z,p_S_x,p_S_y,p_Sz\n");
  EXPECT_EQ(run({"--pairs", csv}, &err), 4);
  EXPECT_NE(err.find(csv + ":1: header: unknown column 'p_Sz'"), std::string::npos) << err;

  write_text(csv, "p_C_x,p_C_y,p_C_z,p_S_x,p_S_y,p_S_z,q_S_G_w,q_S_G_x\n");
  EXPECT_EQ(run({"--pairs", csv}, &err), 4);
  EXPECT_NE(err.find(csv + ":1: header: no column 'q_S_G_y'"), std::string::npos) << err;

  write_text(csv, "p_C_x,p_C_y,p_C_z,p_S_x,p_S_y,p_S_z,q_S_G_w,q_S_G_x,q_S_G_y,q_S_G_z\n"
                  "0,0,1,0,0,1,1,1,0,0\n");
  EXPECT_EQ(run({"--pairs", csv}, &err), 4);
  EXPECT_NE(err.find(csv + ":2: columns q_S_G_w..q_S_G_z: not a unit quaternion"), std::string::npos)
      << err;

  write_text(csv, "");
  EXPECT_EQ(run({"--pairs", csv}, &err), 4);
  EXPECT_NE(err.find(csv + ": empty"), std::string::npos) << err;

  EXPECT_EQ(run({"--pairs", dir.file("missing.csv")}, &err), 4);
  EXPECT_NE(err.find("missing.csv: cannot open"), std::string::npos) << err;
}

TEST(RegisterCameraCli, RefusesWhatCannotBeRegistered) {
  const cubexr::testing::TempDir dir("cubexr_register_camera");
  const std::string csv = dir.file("pairs.csv");
  const std::string header = "p_C_x,p_C_y,p_C_z,p_S_x,p_S_y,p_S_z\n";
  std::string err;

  write_text(csv, header + "0,0,1,0,0,1\n0.2,0,1,0.2,0,1\n");
  EXPECT_EQ(run({"--pairs", csv}, &err), 1);
  EXPECT_NE(err.find("too few pairs: 2"), std::string::npos) << err;

  write_text(csv, header + "0,0,1,0,0,1\n0.2,0,1,0.2,0,1\n0.4,0,1,0.4,0,1\n0.6,0,1,0.6,0,1\n");
  EXPECT_EQ(run({"--pairs", csv}, &err), 1);
  EXPECT_NE(err.find("collinear"), std::string::npos) << err;

  // --offset needs the orientation columns.
  write_text(csv, header + "0,0,1,0,0,1\n0.3,0,1,0.3,0,1\n0,0.3,1,0,0.3,1\n");
  EXPECT_EQ(run({"--pairs", csv, "--offset", "0,0,0.05"}, &err), 4);
  EXPECT_NE(err.find("--offset needs the controller's orientation"), std::string::npos) << err;
  EXPECT_EQ(run({"--pairs", csv, "--offset", "0,0.05"}, &err), 4);
  EXPECT_NE(err.find("--offset '0,0.05'"), std::string::npos) << err;
  // --write without --config (and the other way round) is an argument error.
  EXPECT_NE(run({"--pairs", csv, "--write"}, &err), 0);
  EXPECT_NE(run({"--pairs", csv, "--config", dir.file("c.json")}, &err), 0);
  EXPECT_FALSE(std::filesystem::exists(dir.file("c.json")));
}

TEST(RegisterCameraCli, ABrokenConfigurationIsLeftAlone) {
  const cubexr::testing::TempDir dir("cubexr_register_camera");
  write_pairs(dir.file("pairs.csv"), 5);
  const std::string config = dir.file("config.json");
  const std::vector<std::string> args = {"--pairs", dir.file("pairs.csv"), "--offset", "0.01,-0.03,0.08",
                                         "--config", config, "--write"};
  std::string err, out;

  write_text(config, R"({"hand": "left",})");
  EXPECT_EQ(run(args, &err, &out), 4);
  EXPECT_NE(err.find(config + ": not valid JSON"), std::string::npos) << err;
  EXPECT_TRUE(out.empty()) << out;  // refused before any result
  EXPECT_EQ(read_text(config), R"({"hand": "left",})");

  write_text(config, R"({"registration": [1, 2]})");
  EXPECT_EQ(run(args, &err, &out), 4);
  EXPECT_NE(err.find("key 'registration': expected an object"), std::string::npos) << err;

  write_text(config, R"({"registration": {"reference_space": 3}})");
  EXPECT_EQ(run(args, &err, &out), 4);
  EXPECT_NE(err.find("key 'registration.reference_space': expected a string"), std::string::npos)
      << err;

  write_text(config, "[1]");
  EXPECT_EQ(run(args, &err, &out), 4);
  EXPECT_NE(err.find("expected a JSON object"), std::string::npos) << err;
  EXPECT_EQ(read_text(config), "[1]");
}

TEST(RegisterCameraCli, WritesThroughALink) {
  const cubexr::testing::TempDir dir("cubexr_register_camera");
  write_pairs(dir.file("pairs.csv"), 5);
  write_text(dir.file("real.json"), R"({"hand": "right"})");
  std::filesystem::create_symlink(dir.file("real.json"), dir.file("link.json"));
  std::string err, out;
  ASSERT_EQ(run({"--pairs", dir.file("pairs.csv"), "--offset", "0.01,-0.03,0.08", "--config",
                 dir.file("link.json"), "--write"},
                &err, &out),
            0)
      << err;
  EXPECT_TRUE(std::filesystem::is_symlink(dir.file("link.json")));
  EXPECT_TRUE(parse(read_text(dir.file("real.json"))).isMember("registration"));
}

}  // namespace
}  // namespace cubexr::tracker
