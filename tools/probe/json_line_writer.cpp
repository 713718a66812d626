#include "tools/probe/json_line_writer.hpp"

#include <array>

namespace cubexr::tools::probe {
namespace {

template <std::size_t N>
Json::Value array_or_null(const std::optional<std::array<double, N>>& a) {
  if (!a) return Json::Value(Json::nullValue);
  Json::Value v(Json::arrayValue);
  for (double x : *a) v.append(x);
  return v;
}

Json::Value pose_or_null(const std::optional<PoseSample>& pose) {
  if (!pose) return Json::Value(Json::nullValue);
  Json::Value v(Json::objectValue);
  v["p"] = array_or_null(pose->p);
  v["q"] = array_or_null(pose->q_wxyz);
  return v;
}

template <typename T>
Json::Value value_or_null(const std::optional<T>& x) {
  return x ? Json::Value(*x) : Json::Value(Json::nullValue);
}

}  // namespace

JsonLineWriter::JsonLineWriter(std::ostream& out, const JsonLineWriterParams& params) : out_(out) {
  Json::StreamWriterBuilder builder;
  builder["indentation"] = "";  // one object per line
  builder["precisionType"] = "decimal";
  builder["precision"] = params.decimals;
  writer_.reset(builder.newStreamWriter());
}

Json::Value JsonLineWriter::to_json(const ProbeSample& s) {
  Json::Value v(Json::objectValue);
  v["t"] = Json::Value(static_cast<Json::Int64>(s.t_ns));
  v["t_host_s"] = s.t_host_s;
  v["profile"] = s.profile ? Json::Value(*s.profile) : Json::Value(Json::nullValue);
  v["pose"] = pose_or_null(s.grip);
  v["aim"] = pose_or_null(s.aim);
  Json::Value& flags = v["flags"];
  flags["orientation_valid"] = s.flags.orientation_valid;
  flags["orientation_tracked"] = s.flags.orientation_tracked;
  flags["position_valid"] = s.flags.position_valid;
  flags["position_tracked"] = s.flags.position_tracked;
  Json::Value& velocity = v["velocity"];
  velocity["linear"] = array_or_null(s.linear);
  velocity["angular"] = array_or_null(s.angular);
  // Json::Value has no float constructor; widen explicitly.
  v["squeeze"] = s.squeeze ? Json::Value(static_cast<double>(*s.squeeze)) : Json::Value();
  v["force"] = s.force ? Json::Value(static_cast<double>(*s.force)) : Json::Value();
  v["click"] = value_or_null(s.click);
  v["select"] = value_or_null(s.select);
  Json::Value& active = v["active"];
  active["grip"] = s.active.grip;
  active["aim"] = s.active.aim;
  active["squeeze"] = s.active.squeeze;
  active["force"] = s.active.force;
  active["click"] = s.active.click;
  active["select"] = s.active.select;
  if (s.ahead) {
    Json::Value& ahead = v["ahead"];
    ahead["t"] = Json::Value(static_cast<Json::Int64>(s.ahead->t_ns));
    ahead["t_host_s"] = s.ahead->t_host_s;
    ahead["pose"] = pose_or_null(s.ahead->grip);
  }
  return v;
}

void JsonLineWriter::write_sample(const ProbeSample& sample) {
  write(to_json(sample));
}

void JsonLineWriter::write_profile_changed(const std::optional<std::string>& profile) {
  Json::Value v(Json::objectValue);
  v["event"] = "interaction_profile_changed";
  v["profile"] = profile ? Json::Value(*profile) : Json::Value(Json::nullValue);
  write(v);
}

void JsonLineWriter::write(const Json::Value& value) {
  writer_->write(value, &out_);
  out_ << '\n';
  out_.flush();
}

}  // namespace cubexr::tools::probe
