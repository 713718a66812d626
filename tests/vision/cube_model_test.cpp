// Cube model: the default file is exactly CONVENTIONS.md's, geometry of faces and corners, and
// errors that name file, key and expectation.
#include "core/vision/cube_model.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <json/reader.h>

#include <sstream>
#include <string>

namespace cubexr::vision {
namespace {

Json::Value parse(const std::string& text) {
  Json::Value v;
  std::istringstream in(text);
  Json::CharReaderBuilder b;
  std::string err;
  EXPECT_TRUE(Json::parseFromStream(b, in, &v, &err)) << err;
  return v;
}

std::string error_of(const Json::Value& v) {
  try {
    cube_model_from_json(v, "cube.json");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(CubeModel, DefaultFileIsTheConventionsModel) {
  const CubeModel m = load_cube_model((std::filesystem::path(CUBEXR_MANIFEST_DIR) / "cube-default.json").string());
  EXPECT_EQ(m.name, "cubexr-default");
  EXPECT_DOUBLE_EQ(m.edge_m, 0.060);
  EXPECT_EQ(m.family.spec(), "aruco:DICT_4X4_50");
  EXPECT_EQ(m.family.cells(), 6);
  EXPECT_DOUBLE_EQ(m.marker_size_m, 0.040);
  const CubeModel d = CubeModel::default_model();
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(m.faces[i].marker_id, static_cast<int>(i));
    EXPECT_EQ(m.faces[i].name, d.faces[i].name);
  }
  ASSERT_EQ(m.force_sensors.size(), 3u);
  EXPECT_EQ(m.force_sensors[2].face, "+z");
  EXPECT_TRUE(m.T_B_I.isApprox(Eigen::Isometry3d::Identity()));
  // Round trip through JSON.
  const CubeModel r = cube_model_from_json(cube_model_to_json(m), "roundtrip");
  EXPECT_EQ(r.family, m.family);
  EXPECT_EQ(r.faces[3].marker_id, 3);
}

TEST(CubeModel, FaceAxesFollowTheConventionsTable) {
  const CubeModel m = CubeModel::default_model();
  for (const CubeFace& f : m.faces) {
    EXPECT_TRUE(f.u_B.cross(f.v_B).isApprox(f.normal_B)) << f.name;
    const auto c = m.marker_corners_B(f);
    // Corners on the face plane, 40 mm apart, clockwise seen from outside: (c1 - c0) x (c3 - c0)
    // points into the cube for OpenCV's order (top-left, top-right, bottom-right, bottom-left).
    for (const auto& p : c) EXPECT_NEAR(p.dot(f.normal_B), 0.030, 1e-12) << f.name;
    EXPECT_NEAR((c[1] - c[0]).norm(), 0.040, 1e-12);
    EXPECT_TRUE(((c[1] - c[0]).normalized()).isApprox(f.u_B)) << f.name;  // top edge: right
    EXPECT_TRUE(((c[0] - c[3]).normalized()).isApprox(f.v_B)) << f.name;  // left edge: up
  }
  // The marker frame maps the marker's corners (±s/2, ±s/2, 0) onto the face's corners.
  for (const CubeFace& f : m.faces) {
    const Eigen::Isometry3d T = m.T_B_M(f);
    const auto c = m.marker_corners_B(f);
    EXPECT_TRUE((T * Eigen::Vector3d(-0.02, 0.02, 0)).isApprox(c[0])) << f.name;
    EXPECT_TRUE((T * Eigen::Vector3d(0.02, -0.02, 0)).isApprox(c[2])) << f.name;
    EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-12) << f.name;
  }
  // +y face: u = -x, v = +z (CONVENTIONS.md).
  EXPECT_TRUE(m.faces[2].u_B.isApprox(-Eigen::Vector3d::UnitX()));
  EXPECT_EQ(m.face_for_marker(4)->name, "+z");
  EXPECT_EQ(m.face_for_marker(17), nullptr);
}

TEST(CubeModel, ErrorsNameFileKeyAndExpectation) {
  const std::string good = R"({"name": "c", "edge_m": 0.06,
    "marker": {"family": "aruco:DICT_4X4_50", "size_m": 0.04},
    "faces": {"+x": 0, "-x": 1, "+y": 2, "-y": 3, "+z": 4, "-z": 5}})";
  EXPECT_EQ(error_of(parse(good)), "(no error)");
  Json::Value v = parse(good);
  v["marker"]["family"] = "aruco:DICT_9X9_1";
  std::string e = error_of(v);
  EXPECT_NE(e.find("cube.json"), std::string::npos) << e;
  EXPECT_NE(e.find("marker.family"), std::string::npos) << e;
  v = parse(good);
  v["faces"]["-z"] = 50;  // DICT_4X4_50 has ids 0..49
  e = error_of(v);
  EXPECT_NE(e.find("faces.-z"), std::string::npos) << e;
  EXPECT_NE(e.find("0..49"), std::string::npos) << e;
  v = parse(good);
  v["faces"]["-z"] = 4;  // duplicate
  EXPECT_NE(error_of(v).find("another face"), std::string::npos);
  v = parse(good);
  v["edge_m"] = "60mm";
  EXPECT_NE(error_of(v).find("'edge_m'"), std::string::npos);
  v = parse(good);
  v["colour"] = "red";
  EXPECT_NE(error_of(v).find("'colour'"), std::string::npos);
  v = parse(good);
  v["marker"]["size_m"] = 0.07;
  EXPECT_NE(error_of(v).find("marker.size_m"), std::string::npos);
  v = parse(good);
  v["T_B_I"] = parse(R"({"p": [0, 0, 0], "q": [2, 0, 0, 0]})");
  EXPECT_NE(error_of(v).find("T_B_I.q"), std::string::npos);
  v = parse(good);
  v.removeMember("faces");
  EXPECT_NE(error_of(v).find("'faces'"), std::string::npos);
  EXPECT_THROW(load_cube_model("/nonexistent/cube.json"), std::runtime_error);
}

TEST(MarkerFamily, ParsesTheThreeKinds) {
  EXPECT_EQ(parse_marker_family("apriltag:36h11").cells(), 8);
  EXPECT_EQ(parse_marker_family("apriltag:36h11").id_count(), 587);
  EXPECT_EQ(parse_marker_family("seed:cubexr256").cells(), 10);
  EXPECT_EQ(parse_marker_family("aruco:DICT_6X6_250").cells(), 8);
  EXPECT_THROW(parse_marker_family("qr:v1"), std::invalid_argument);
  EXPECT_THROW(parse_marker_family("apriltag:16h5"), std::invalid_argument);
}

}  // namespace
}  // namespace cubexr::vision
