// A PuzzleTime level: a runner track of tiles, and the bridges the player places over its
// obstacles (seed §4.2.2: holes and harmful terrain; the player holds the cube in the pose shown
// for the next bridge tile, within a tolerance, and grips to place it).
//
// Track: tiles 0..n-1 from left to right, each one tile long; the character starts on tile 0 and
// the level is complete when it reaches the last tile (both must be ground). Every hole or lava
// tile is an obstacle that needs one bridge tile; bridge k is the k-th obstacle from the start,
// with its target attitude relative to the neutral pose (rotation_axes.hpp), its tolerance and its
// time limit (from the moment it becomes current: the character waits at its edge).
//
// The levels file (JSON, manifest/puzzletime/levels.json):
//   { "format": "cubexr-puzzletime-levels", "version": 1,
//     "levels": [ { "name": "First bridges",
//                   "speed_tiles_s": 1.5,        // the character's pace
//                   "lives": 5,                  // timeouts allowed before game over
//                   "axes": ["yaw"],             // the rotation axes its targets use (difficulty)
//                   "tolerance_deg": 30,         // default of its bridges
//                   "time_limit_s": 20,          // default of its bridges
//                   "tiles": [ "ground", "ground",
//                              { "kind": "hole", "target": { "yaw_deg": 90 } },
//                              { "kind": "lava", "target": { "q": [w, x, y, z] },
//                                "tolerance_deg": 25, "time_limit_s": 12 },
//                              "ground" ] } ] }
// A tile is a kind name or an object with "kind"; an obstacle's object has a "target", either
// rotations about named axes ("yaw_deg", "pitch_deg", "roll_deg", each optional, in [-180, 180],
// only about the level's axes) or a unit quaternion "q" (w, x, y, z; not checked against the
// axes), and may override the level's tolerance and time limit. Unknown keys, wrong types and
// out-of-range values are errors naming the file and the key:
//   "<file>: levels[2].tiles[5].kind: expected one of ground, hole, lava, got \"grass\"".
#pragma once

#include <json/value.h>

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "tools/puzzletime/logic/rotation_axes.hpp"

namespace cubexr::puzzletime {

enum class TileKind { kGround, kHole, kLava };

// "ground", "hole", "lava".
const char* tile_kind_name(TileKind kind);

struct Bridge {
  int tile = 0;  // index of the obstacle tile it spans
  Eigen::Quaterniond q_target = Eigen::Quaterniond::Identity();  // q_neutral^-1 q, unit
  std::string target_text;  // as the file gave it, for people: "yaw +90 pitch -30", "q 1 0 0 0"
  double tolerance_deg = 30.0;
  double time_limit_s = 20.0;
};

struct Level {
  std::string name;
  double speed_tiles_s = 1.5;
  int lives = 3;
  std::vector<Axis> axes;
  std::vector<TileKind> tiles;
  std::vector<Bridge> bridges;  // in track order: bridges[k].tile increases with k

  // The bridge over tile `tile`, or -1 (ground).
  int bridge_at(int tile) const;
};

// The levels of a levels file (text or parsed JSON); `file` names it in error messages.
// Throws std::invalid_argument.
std::vector<Level> parse_levels(const Json::Value& root, const std::string& file);
std::vector<Level> parse_levels_text(const std::string& text, const std::string& file);
std::vector<Level> load_levels(const std::string& path);

}  // namespace cubexr::puzzletime
