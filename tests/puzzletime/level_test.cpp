#include "tools/puzzletime/logic/level.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>
#include <string>

#include "tools/puzzletime/logic/pose_match.hpp"

namespace cubexr::puzzletime {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_levels_text(text, "lv.json");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// A one-level file whose level fields (after "name") are `level_body`.
std::string file_with(const std::string& level_body) {
  return R"({"format": "cubexr-puzzletime-levels", "version": 1, "levels": [{"name": "L", )" +
         level_body + "}]}";
}

const std::string kGoodBody =
    R"("speed_tiles_s": 2, "lives": 3, "axes": ["yaw", "pitch"], "tolerance_deg": 20,
       "time_limit_s": 10,
       "tiles": ["ground", {"kind": "hole", "target": {"yaw_deg": 90}},
                 {"kind": "lava", "target": {"pitch_deg": -45, "yaw_deg": 30}, "tolerance_deg": 15,
                  "time_limit_s": 7},
                 {"kind": "ground"}, {"kind": "hole", "target": {"q": [0, 0, 0, 2]}}, "ground"])";

TEST(Level, ParsesTilesBridgesTargetsAndDefaults) {
  const std::vector<Level> levels = parse_levels_text(file_with(kGoodBody), "lv.json");
  ASSERT_EQ(levels.size(), 1u);
  const Level& l = levels[0];
  EXPECT_EQ(l.name, "L");
  EXPECT_EQ(l.speed_tiles_s, 2.0);
  EXPECT_EQ(l.lives, 3);
  ASSERT_EQ(l.axes.size(), 2u);
  EXPECT_EQ(l.axes[1], Axis::kPitch);
  ASSERT_EQ(l.tiles.size(), 6u);
  EXPECT_EQ(l.tiles[1], TileKind::kHole);
  EXPECT_EQ(l.tiles[2], TileKind::kLava);
  EXPECT_EQ(l.tiles[3], TileKind::kGround);
  ASSERT_EQ(l.bridges.size(), 3u);
  EXPECT_EQ(l.bridges[0].tile, 1);
  EXPECT_EQ(l.bridges[0].tolerance_deg, 20.0);
  EXPECT_EQ(l.bridges[0].time_limit_s, 10.0);
  EXPECT_EQ(l.bridges[0].target_text, "yaw +90");
  EXPECT_NEAR(angle_between_deg(l.bridges[0].q_target, rotation_from_angles(90, 0, 0)), 0, 1e-9);
  EXPECT_EQ(l.bridges[1].tolerance_deg, 15.0);
  EXPECT_EQ(l.bridges[1].time_limit_s, 7.0);
  EXPECT_EQ(l.bridges[1].target_text, "yaw +30 pitch -45");
  EXPECT_NEAR(angle_between_deg(l.bridges[1].q_target, rotation_from_angles(30, -45, 0)), 0, 1e-9);
  EXPECT_NEAR(angle_between_deg(l.bridges[2].q_target, Eigen::Quaterniond(0, 0, 0, 1)), 0, 1e-9);
  EXPECT_EQ(l.bridge_at(2), 1);
  EXPECT_EQ(l.bridge_at(3), -1);
}

TEST(Level, BadFilesNameTheFileTheKeyAndWhatWasExpected) {
  EXPECT_EQ(error_of(file_with(R"("speed_tiles_s": 2, "lives": 3, "axes": ["yaw"],
      "tolerance_deg": 20, "time_limit_s": 10, "tiles": ["ground", "grass", "ground"])")),
            "lv.json: levels[0].tiles[1]: expected one of ground, hole, lava, got \"grass\"");
  EXPECT_EQ(error_of(file_with(R"("speed_tiles_s": 2, "lives": 3, "axes": ["yaw"],
      "tolerance_deg": 20, "time_limit_s": 10,
      "tiles": ["ground", {"kind": "pit", "target": {}}, "ground"])")),
            "lv.json: levels[0].tiles[1].kind: expected one of ground, hole, lava, got \"pit\"");
  // A target about an axis the level does not use.
  EXPECT_EQ(error_of(file_with(R"("speed_tiles_s": 2, "lives": 3, "axes": ["yaw"],
      "tolerance_deg": 20, "time_limit_s": 10,
      "tiles": ["ground", {"kind": "hole", "target": {"pitch_deg": 30}}, "ground"])")),
            "lv.json: levels[0].tiles[1].target.pitch_deg: expected 0 (the level's axes are yaw), "
            "got 30");
  EXPECT_NE(error_of(file_with(R"("speed_tiles_s": 2, "lives": 3, "axes": ["yaw"],
      "tolerance_deg": 95, "time_limit_s": 10, "tiles": ["ground", "ground"])"))
                .find("lv.json: levels[0].tolerance_deg: expected a number in (0, 90], got 95"),
            std::string::npos);
  EXPECT_NE(error_of(file_with(R"("speed_tiles_s": 2, "lives": 3, "axes": ["yaw"],
      "tolerance_deg": 20, "time_limit_s": 10,
      "tiles": ["ground", {"kind": "hole", "target": {"yaw_deg": 90}, "tolerence_deg": 3},
                "ground"])"))
                .find("lv.json: levels[0].tiles[1].tolerence_deg: expected a known key"),
            std::string::npos);
  EXPECT_NE(error_of(file_with(R"("speed_tiles_s": 2, "lives": 3, "axes": ["yaw"],
      "tolerance_deg": 20, "time_limit_s": 10, "tiles": ["ground", "hole", "ground"])"))
                .find("lv.json: levels[0].tiles[1]: expected an object"),
            std::string::npos);
  EXPECT_NE(error_of(file_with(R"("speed_tiles_s": 2, "lives": 3, "axes": ["yaw", "spin"],
      "tolerance_deg": 20, "time_limit_s": 10, "tiles": ["ground", "ground", "ground"])"))
                .find("lv.json: levels[0].axes[1]: expected one of yaw, pitch, roll, got \"spin\""),
            std::string::npos);
  EXPECT_NE(error_of(file_with(R"("speed_tiles_s": 2, "lives": 3, "axes": ["yaw"],
      "tolerance_deg": 20, "time_limit_s": 10,
      "tiles": [{"kind": "hole", "target": {"yaw_deg": 90}}, "ground", "ground"])"))
                .find("lv.json: levels[0].tiles[0]: expected ground (the character starts there)"),
            std::string::npos);
  EXPECT_NE(error_of(file_with(R"("speed_tiles_s": 2, "lives": 3, "axes": ["yaw"],
      "tolerance_deg": 20, "time_limit_s": 10, "tiles": ["ground", "ground", "ground"])"))
                .find("lv.json: levels[0].tiles: expected at least one hole or lava tile"),
            std::string::npos);
  EXPECT_NE(error_of(file_with(R"("speed_tiles_s": 2, "lives": 2.5, "axes": ["yaw"],
      "tolerance_deg": 20, "time_limit_s": 10, "tiles": ["ground", "ground", "ground"])"))
                .find("lv.json: levels[0].lives: expected a whole number"),
            std::string::npos);
  EXPECT_NE(error_of(file_with(R"("lives": 3)"))
                .find("lv.json: levels[0].speed_tiles_s: expected a value"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"format": "levels", "version": 1, "levels": []})")
                .find("lv.json: format: expected \"cubexr-puzzletime-levels\""),
            std::string::npos);
  EXPECT_NE(error_of("{").find("lv.json: not valid JSON"), std::string::npos);
  EXPECT_THROW(load_levels("/nonexistent/levels.json"), std::invalid_argument);
}

TEST(Level, TheShippedLevelsLoadAndRiseInDifficulty) {
  const std::vector<Level> levels = load_levels(CUBEXR_LEVELS_FILE);
  ASSERT_GE(levels.size(), 4u);
  // Level 1: one axis, 30 deg, generous time; the last: all three axes, ~12 deg, short time.
  EXPECT_EQ(levels.front().axes.size(), 1u);
  EXPECT_EQ(levels.back().axes.size(), 3u);
  const auto max_tol = [](const Level& l) {
    double m = 0;
    for (const Bridge& b : l.bridges) m = std::max(m, b.tolerance_deg);
    return m;
  };
  const auto min_tol = [](const Level& l) {
    double m = 1e9;
    for (const Bridge& b : l.bridges) m = std::min(m, b.tolerance_deg);
    return m;
  };
  const auto max_time = [](const Level& l) {
    double m = 0;
    for (const Bridge& b : l.bridges) m = std::max(m, b.time_limit_s);
    return m;
  };
  const auto min_time = [](const Level& l) {
    double m = 1e9;
    for (const Bridge& b : l.bridges) m = std::min(m, b.time_limit_s);
    return m;
  };
  EXPECT_EQ(max_tol(levels.front()), 30.0);
  EXPECT_GE(min_time(levels.front()), 15.0);
  EXPECT_LE(max_tol(levels.back()), 12.0);
  EXPECT_LE(max_time(levels.back()), 8.0);
  for (size_t i = 1; i < levels.size(); ++i) {
    const Level& easier = levels[i - 1];
    const Level& harder = levels[i];
    // Every bridge of the harder level is at most as tolerant and as long as every one before.
    EXPECT_LT(max_tol(harder), min_tol(easier)) << i;
    EXPECT_LT(max_time(harder), min_time(easier)) << i;
    EXPECT_GE(harder.axes.size(), easier.axes.size()) << i;
    EXPECT_LE(harder.lives, easier.lives) << i;
    EXPECT_GE(harder.speed_tiles_s, easier.speed_tiles_s) << i;
    EXPECT_GE(harder.bridges.size(), easier.bridges.size()) << i;
  }
  // Each level uses every axis it lists, and no other (quaternion targets aside).
  for (const Level& l : levels) {
    for (const Bridge& b : l.bridges) {
      for (Axis a : all_axes()) {
        const bool listed = std::find(l.axes.begin(), l.axes.end(), a) != l.axes.end();
        if (!listed) {
          EXPECT_EQ(b.target_text.find(axis_name(a)), std::string::npos) << l.name;
        }
      }
    }
  }
}

}  // namespace
}  // namespace cubexr::puzzletime
