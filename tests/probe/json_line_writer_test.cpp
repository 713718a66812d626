// The probe's JSON lines: one compact object per line, every documented key, quaternions w first,
// and null for whatever OpenXR reports invalid or inactive.
#include "tools/probe/json_line_writer.hpp"

#include <gtest/gtest.h>
#include <json/json.h>

#include <sstream>
#include <string>

namespace {

using cubexr::tools::probe::JsonLineWriter;
using cubexr::tools::probe::PoseSample;
using cubexr::tools::probe::ProbeSample;

Json::Value parse_line(const std::string& line) {
  Json::Value v;
  std::string errors;
  std::istringstream in(line);
  Json::CharReaderBuilder reader;
  EXPECT_TRUE(Json::parseFromStream(reader, in, &v, &errors)) << errors << "\n" << line;
  return v;
}

ProbeSample full_sample() {
  ProbeSample s;
  s.t_ns = 1234567890123456789;
  s.t_host_s = 98765.4321;
  s.profile = "/interaction_profiles/khr/simple_controller";
  s.grip =
      PoseSample{std::array<double, 3>{0.2, 1.2, -0.3}, std::array<double, 4>{0.5, 0.5, -0.5, 0.5}};
  s.aim = PoseSample{std::array<double, 3>{0.2, 1.2, -0.35}, std::nullopt};
  s.flags = {true, true, true, false};
  s.linear = std::array<double, 3>{0.1, 0.0, -0.1};
  s.angular = std::nullopt;
  s.squeeze = 0.25f;
  s.force = 0.0f;
  s.click = false;
  s.select = true;
  s.active = {true, true, true, true, true, true};
  return s;
}

TEST(JsonLineWriter, OneCompactLinePerSample) {
  std::ostringstream out;
  JsonLineWriter writer(out);
  writer.write_sample(full_sample());
  writer.write_sample(ProbeSample{});
  const std::string text = out.str();
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  std::istringstream lines(text);
  std::string line;
  int n = 0;
  while (std::getline(lines, line)) {
    ++n;
    EXPECT_EQ(line.find(' '), std::string::npos) << "no indentation: " << line;
    EXPECT_TRUE(parse_line(line).isObject());
  }
  EXPECT_EQ(n, 2);
}

TEST(JsonLineWriter, EveryKeyOfAFullSample) {
  std::ostringstream out;
  JsonLineWriter writer(out);
  writer.write_sample(full_sample());
  const Json::Value v = parse_line(out.str());
  EXPECT_EQ(v["t"].asInt64(), 1234567890123456789);  // exact, not through a double
  EXPECT_NEAR(v["t_host_s"].asDouble(), 98765.4321, 1e-6);
  EXPECT_EQ(v["profile"].asString(), "/interaction_profiles/khr/simple_controller");
  ASSERT_EQ(v["pose"]["p"].size(), 3u);
  EXPECT_DOUBLE_EQ(v["pose"]["p"][1].asDouble(), 1.2);
  ASSERT_EQ(v["pose"]["q"].size(), 4u);
  // w, x, y, z as given
  EXPECT_DOUBLE_EQ(v["pose"]["q"][0].asDouble(), 0.5);
  EXPECT_DOUBLE_EQ(v["pose"]["q"][2].asDouble(), -0.5);
  EXPECT_DOUBLE_EQ(v["aim"]["p"][2].asDouble(), -0.35);
  EXPECT_TRUE(v["aim"]["q"].isNull());
  EXPECT_TRUE(v["flags"]["orientation_valid"].asBool());
  EXPECT_FALSE(v["flags"]["position_tracked"].asBool());
  EXPECT_DOUBLE_EQ(v["velocity"]["linear"][2].asDouble(), -0.1);
  EXPECT_TRUE(v["velocity"]["angular"].isNull());
  EXPECT_DOUBLE_EQ(v["squeeze"].asDouble(), 0.25);
  EXPECT_TRUE(v["force"].isDouble() || v["force"].isIntegral());
  EXPECT_TRUE(v["click"].isBool());
  EXPECT_TRUE(v["select"].asBool());
  for (const char* k : {"grip", "aim", "squeeze", "force", "click", "select"})
    EXPECT_TRUE(v["active"][k].asBool()) << k;
}

TEST(JsonLineWriter, AheadOnlyWhenAsked) {
  EXPECT_FALSE(JsonLineWriter::to_json(full_sample()).isMember("ahead"));
  ProbeSample s = full_sample();
  s.ahead = ProbeSample::Ahead{s.t_ns + 40'000'000, s.t_host_s + 0.04,
                               PoseSample{std::array<double, 3>{0.21, 1.2, -0.3}, std::nullopt}};
  const Json::Value v = JsonLineWriter::to_json(s);
  EXPECT_EQ(v["ahead"]["t"].asInt64(), 1234567890163456789);
  EXPECT_NEAR(v["ahead"]["t_host_s"].asDouble(), 98765.4721, 1e-6);
  EXPECT_DOUBLE_EQ(v["ahead"]["pose"]["p"][0].asDouble(), 0.21);
  EXPECT_TRUE(v["ahead"]["pose"]["q"].isNull());
  s.ahead->grip.reset();
  EXPECT_TRUE(JsonLineWriter::to_json(s)["ahead"]["pose"].isNull());
}

TEST(JsonLineWriter, InvalidAndInactiveAreNull) {
  const Json::Value v = JsonLineWriter::to_json(ProbeSample{});
  for (const char* k : {"profile", "pose", "aim", "squeeze", "force", "click", "select"}) {
    ASSERT_TRUE(v.isMember(k)) << k;
    EXPECT_TRUE(v[k].isNull()) << k;
  }
  EXPECT_TRUE(v["velocity"]["linear"].isNull());
  EXPECT_TRUE(v["velocity"]["angular"].isNull());
  for (const char* k :
       {"orientation_valid", "orientation_tracked", "position_valid", "position_tracked"})
    EXPECT_FALSE(v["flags"][k].asBool()) << k;
  for (const char* k : {"grip", "aim", "squeeze", "force", "click", "select"})
    EXPECT_FALSE(v["active"][k].asBool()) << k;
}

TEST(JsonLineWriter, ProfileChangedEvent) {
  std::ostringstream out;
  JsonLineWriter writer(out);
  writer.write_profile_changed(std::string("/interaction_profiles/cubexr/instrumented_cube"));
  writer.write_profile_changed(std::nullopt);
  std::istringstream lines(out.str());
  std::string line;
  ASSERT_TRUE(std::getline(lines, line));
  Json::Value v = parse_line(line);
  EXPECT_EQ(v["event"].asString(), "interaction_profile_changed");
  EXPECT_EQ(v["profile"].asString(), "/interaction_profiles/cubexr/instrumented_cube");
  EXPECT_FALSE(v.isMember("t"));
  ASSERT_TRUE(std::getline(lines, line));
  v = parse_line(line);
  EXPECT_TRUE(v["profile"].isNull());
}

TEST(JsonLineWriter, DecimalPrecision) {
  std::ostringstream out;
  JsonLineWriter writer(out);
  ProbeSample s;
  s.grip = PoseSample{std::array<double, 3>{0.2f, 1.0 / 3.0, 0.0}, std::nullopt};
  writer.write_sample(s);
  // A float's 0.2 (0.20000000298...) is written to 6 decimals, not as 17 digits.
  EXPECT_NE(out.str().find("[0.2,0.333333,0"), std::string::npos) << out.str();
}

}  // namespace
