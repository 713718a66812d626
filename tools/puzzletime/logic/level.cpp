#include "tools/puzzletime/logic/level.hpp"

#include <json/reader.h>
#include <json/writer.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <utility>

namespace cubexr::puzzletime {
namespace {

constexpr const char* kFormat = "cubexr-puzzletime-levels";
constexpr int kVersion = 1;

// list += ", " + item, except before the first (built piece by piece: GCC 12 warns falsely about
// "literal" + std::string temporaries).
void append_listed(std::string& list, std::string_view item) {
  if (!list.empty()) list += ", ";
  list += item;
}

// A JSON value as text for an error message (compact, one line).
std::string shown(const Json::Value& v) {
  Json::StreamWriterBuilder w;
  w["indentation"] = "";
  return Json::writeString(w, v);
}

// Reads one JSON object of the file, naming `path` (e.g. "levels[2].tiles[5]") in its errors.
class ObjectReader {
 public:
  ObjectReader(const Json::Value& v, const std::string& file, std::string path)
      : v_(v), file_(file), path_(std::move(path)) {
    if (!v_.isObject()) fail(path_, "an object", shown(v_));
  }

  [[noreturn]] void fail(const std::string& key_path, const std::string& expected,
                         const std::string& got) const {
    throw std::invalid_argument(file_ + ": " + key_path + ": expected " + expected + ", got " +
                                got);
  }
  std::string key_path(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  bool has(const char* key) {
    known_.insert(key);
    return v_.isMember(key);
  }
  const Json::Value& get(const char* key) {
    known_.insert(key);
    if (!v_.isMember(key)) fail(key_path(key), "a value (required)", "nothing");
    return v_[key];
  }
  double number(const char* key, double min, double max, bool open_min = false) {
    const Json::Value& x = get(key);
    std::ostringstream range;
    range << "a number in " << (open_min ? "(" : "[") << min << ", " << max << "]";
    if (!x.isNumeric() || x.isBool()) fail(key_path(key), range.str(), shown(x));
    const double d = x.asDouble();
    if (!std::isfinite(d) || d > max || d < min || (open_min && d == min)) {
      fail(key_path(key), range.str(), shown(x));
    }
    return d;
  }
  double number_or(const char* key, double fallback, double min, double max,
                   bool open_min = false) {
    return has(key) ? number(key, min, max, open_min) : fallback;
  }
  std::string string(const char* key) {
    const Json::Value& x = get(key);
    if (!x.isString()) fail(key_path(key), "a string", shown(x));
    return x.asString();
  }
  const Json::Value& array(const char* key) {
    const Json::Value& x = get(key);
    if (!x.isArray()) fail(key_path(key), "an array", shown(x));
    return x;
  }
  // Every key of the object was read: anything else is a typo.
  void finish() const {
    for (const std::string& key : v_.getMemberNames()) {
      if (known_.count(key) == 0) {
        std::string names;
        for (const std::string& k : known_) append_listed(names, k);
        fail(key_path(key), "a known key (" + names + ")", "\"" + key + "\"");
      }
    }
  }

 private:
  const Json::Value& v_;
  const std::string& file_;
  std::string path_;
  std::set<std::string> known_;
};

std::string angle_text(const char* axis, double deg) {
  std::ostringstream s;
  s << axis << " " << (deg > 0 ? "+" : "") << deg;
  return s.str();
}

// The target of an obstacle: rotations about the level's axes, or a quaternion.
void read_target(const Json::Value& v, const std::string& file, const std::string& path,
                 const std::vector<Axis>& axes, Bridge& bridge) {
  ObjectReader r(v, file, path);
  if (r.has("q")) {
    const Json::Value& q = r.array("q");
    if (q.size() != 4) r.fail(r.key_path("q"), "4 numbers (w, x, y, z)", shown(q));
    double c[4] = {};
    for (Json::ArrayIndex i = 0; i < 4; ++i) {
      if (!q[i].isNumeric() || q[i].isBool() || !std::isfinite(q[i].asDouble())) {
        r.fail(r.key_path("q"), "4 numbers (w, x, y, z)", shown(q));
      }
      c[i] = q[i].asDouble();
    }
    const Eigen::Quaterniond quat(c[0], c[1], c[2], c[3]);
    if (quat.norm() < 1e-9) r.fail(r.key_path("q"), "a non-zero quaternion", shown(q));
    bridge.q_target = quat.normalized();
    std::ostringstream text;
    text << "q " << c[0] << " " << c[1] << " " << c[2] << " " << c[3];
    bridge.target_text = text.str();
    r.finish();  // "q" excludes the angles
    return;
  }
  double deg[3] = {0.0, 0.0, 0.0};
  std::string text;
  for (Axis a : all_axes()) {
    const std::string key = std::string(axis_name(a)) + "_deg";
    if (!r.has(key.c_str())) continue;
    const double d = r.number(key.c_str(), -180.0, 180.0);
    const bool allowed = std::find(axes.begin(), axes.end(), a) != axes.end();
    if (d != 0.0 && !allowed) {
      std::string names;
      for (Axis b : axes) append_listed(names, axis_name(b));
      std::ostringstream got;
      got << d;
      r.fail(r.key_path(key), "0 (the level's axes are " + names + ")", got.str());
    }
    deg[static_cast<int>(a)] = d;
    if (d != 0.0) {
      if (!text.empty()) text += ' ';
      text += angle_text(axis_name(a).data(), d);
    }
  }
  r.finish();
  bridge.q_target = rotation_from_angles(deg[0], deg[1], deg[2]);
  bridge.target_text = text.empty() ? "neutral" : text;
}

Level read_level(const Json::Value& v, const std::string& file, const std::string& path) {
  ObjectReader r(v, file, path);
  Level level;
  level.name = r.string("name");
  level.speed_tiles_s = r.number("speed_tiles_s", 0.0, 20.0, true);
  const double lives = r.number("lives", 1.0, 99.0);
  if (lives != std::floor(lives)) r.fail(r.key_path("lives"), "a whole number", shown(v["lives"]));
  level.lives = static_cast<int>(lives);

  const Json::Value& axes = r.array("axes");
  std::string axis_names;
  for (Axis a : all_axes()) append_listed(axis_names, axis_name(a));
  if (axes.empty()) r.fail(r.key_path("axes"), "at least one of " + axis_names, shown(axes));
  for (Json::ArrayIndex i = 0; i < axes.size(); ++i) {
    const std::string p = r.key_path("axes") + "[" + std::to_string(i) + "]";
    const auto axis = axes[i].isString() ? axis_from_name(axes[i].asString()) : std::nullopt;
    if (!axis) r.fail(p, "one of " + axis_names, shown(axes[i]));
    if (std::find(level.axes.begin(), level.axes.end(), *axis) != level.axes.end()) {
      r.fail(p, "each axis once", shown(axes[i]));
    }
    level.axes.push_back(*axis);
  }
  const double tolerance_deg = r.number("tolerance_deg", 0.0, 90.0, true);
  const double time_limit_s = r.number("time_limit_s", 0.0, 600.0, true);

  const Json::Value& tiles = r.array("tiles");
  const std::string tiles_path = r.key_path("tiles");
  if (tiles.size() < 3)
    r.fail(tiles_path, "at least 3 tiles (ground, an obstacle, ground)", shown(tiles));
  const std::string kinds = "one of ground, hole, lava";
  for (Json::ArrayIndex i = 0; i < tiles.size(); ++i) {
    const std::string p = tiles_path + "[" + std::to_string(i) + "]";
    const Json::Value& t = tiles[i];
    const bool is_object = t.isObject();
    const Json::Value& kind_value = is_object ? t["kind"] : t;
    if (is_object && !t.isMember("kind")) r.fail(p + ".kind", kinds + " (required)", "nothing");
    const std::string kind_path = is_object ? p + ".kind" : p;
    if (!kind_value.isString()) r.fail(kind_path, kinds, shown(kind_value));
    const std::string kind = kind_value.asString();
    TileKind k = TileKind::kGround;
    if (kind == "ground") {
      k = TileKind::kGround;
    } else if (kind == "hole") {
      k = TileKind::kHole;
    } else if (kind == "lava") {
      k = TileKind::kLava;
    } else {
      r.fail(kind_path, kinds, shown(kind_value));
    }
    level.tiles.push_back(k);
    if (k == TileKind::kGround) {
      if (is_object) {
        ObjectReader tr(t, file, p);
        tr.get("kind");
        tr.finish();
      }
      continue;
    }
    if (!is_object) {
      r.fail(p,
             "an object {\"kind\": \"" + kind +
                 "\", \"target\": {...}} (an obstacle needs the "
                 "target of its bridge)",
             shown(t));
    }
    ObjectReader tr(t, file, p);
    tr.get("kind");
    Bridge b;
    b.tile = static_cast<int>(i);
    read_target(tr.get("target"), file, p + ".target", level.axes, b);
    b.tolerance_deg = tr.number_or("tolerance_deg", tolerance_deg, 0.0, 90.0, true);
    b.time_limit_s = tr.number_or("time_limit_s", time_limit_s, 0.0, 600.0, true);
    tr.finish();
    level.bridges.push_back(b);
  }
  if (level.tiles.front() != TileKind::kGround) {
    r.fail(tiles_path + "[0]", "ground (the character starts there)", shown(tiles[0]));
  }
  if (level.tiles.back() != TileKind::kGround) {
    r.fail(tiles_path + "[" + std::to_string(tiles.size() - 1) + "]",
           "ground (the level ends there)", shown(tiles[tiles.size() - 1]));
  }
  if (level.bridges.empty()) r.fail(tiles_path, "at least one hole or lava tile", "none");
  r.finish();
  return level;
}

}  // namespace

const char* tile_kind_name(TileKind kind) {
  switch (kind) {
    case TileKind::kGround:
      return "ground";
    case TileKind::kHole:
      return "hole";
    case TileKind::kLava:
      return "lava";
  }
  return "?";
}

int Level::bridge_at(int tile) const {
  for (size_t k = 0; k < bridges.size(); ++k) {
    if (bridges[k].tile == tile) return static_cast<int>(k);
  }
  return -1;
}

std::vector<Level> parse_levels(const Json::Value& root, const std::string& file) {
  ObjectReader r(root, file, "");
  const std::string format = r.string("format");
  if (format != kFormat)
    r.fail("format", std::string("\"") + kFormat + "\"", shown(root["format"]));
  const double version = r.number("version", 0.0, 1e9);
  if (version != kVersion) {
    r.fail("version", std::to_string(kVersion) + " (the version this build reads)",
           shown(root["version"]));
  }
  const Json::Value& levels = r.array("levels");
  if (levels.empty()) r.fail("levels", "at least one level", "[]");
  r.finish();
  std::vector<Level> out;
  for (Json::ArrayIndex i = 0; i < levels.size(); ++i) {
    out.push_back(read_level(levels[i], file, "levels[" + std::to_string(i) + "]"));
  }
  return out;
}

std::vector<Level> parse_levels_text(const std::string& text, const std::string& file) {
  Json::CharReaderBuilder builder;
  builder["collectComments"] = false;
  builder["rejectDupKeys"] = true;
  Json::Value root;
  std::string errors;
  std::istringstream in(text);
  if (!Json::parseFromStream(builder, in, &root, &errors)) {
    throw std::invalid_argument(file + ": not valid JSON: " + errors);
  }
  return parse_levels(root, file);
}

std::vector<Level> load_levels(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument(path + ": cannot open the levels file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_levels_text(text.str(), path);
}

}  // namespace cubexr::puzzletime
