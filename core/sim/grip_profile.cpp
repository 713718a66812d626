#include "core/sim/grip_profile.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

#include "core/sim/rng.hpp"

namespace cubexr::sim {
namespace {

// 0 -> 1 with zero slope at both ends.
double raised_cosine(double u) {
  return 0.5 * (1.0 - std::cos(std::numbers::pi * u));
}

}  // namespace

GripProfile::GripProfile(Kind kind, const Params& params, uint64_t seed)
    : kind_(kind), params_(params), seed_(seed) {
  if (kind == Kind::kScripted) {
    throw std::invalid_argument(
        "GripProfile: a scripted profile needs its keys (GripProfile::scripted)");
  }
  const Params& p = params;
  const bool ordered = p.peak_min_n <= p.peak_max_n && p.rise_min_s <= p.rise_max_s &&
                       p.hold_min_s <= p.hold_max_s && p.release_min_s <= p.release_max_s;
  const bool positive = p.channels > 0 && p.peak_min_n >= 0.0 && p.rise_min_s > 0.0 &&
                        p.hold_min_s >= 0.0 && p.release_min_s > 0.0 && p.constant_force_n >= 0.0;
  if (!ordered || !positive || p.rise_max_s + p.hold_max_s + p.release_max_s > p.slot_s) {
    throw std::invalid_argument(
        "GripProfile: inconsistent Params (need min <= max, positive ramps, and the longest cycle "
        "within slot_s)");
  }
}

GripProfile GripProfile::scripted(std::vector<GripKey> keys, const Params& params) {
  GripProfile g(Kind::kNone, params, 0);  // validates params
  if (keys.empty()) throw std::invalid_argument("GripProfile::scripted: no keys");
  for (size_t k = 0; k < keys.size(); ++k) {
    const GripKey& key = keys[k];
    if (!std::isfinite(key.t_s) || !std::isfinite(key.total_n) || key.total_n < 0.0) {
      throw std::invalid_argument("GripProfile::scripted: key " + std::to_string(k) +
                                  " is not finite or negative");
    }
    if (k > 0 && !(key.t_s > keys[k - 1].t_s)) {
      throw std::invalid_argument("GripProfile::scripted: key times must increase strictly (key " +
                                  std::to_string(k) + ")");
    }
  }
  g.kind_ = Kind::kScripted;
  g.keys_ = std::move(keys);
  return g;
}

double GripProfile::scripted_total_n(double t_s) const {
  if (t_s <= keys_.front().t_s) return keys_.front().total_n;
  if (t_s >= keys_.back().t_s) return keys_.back().total_n;
  // The last key at or before t, and the one after it.
  const auto next = std::upper_bound(keys_.begin(), keys_.end(), t_s,
                                     [](double t, const GripKey& k) { return t < k.t_s; });
  const GripKey& b = *next;
  const GripKey& a = *(next - 1);
  return a.total_n + (b.total_n - a.total_n) * raised_cosine((t_s - a.t_s) / (b.t_s - a.t_s));
}

const std::vector<std::string_view>& GripProfile::names() {
  static const std::vector<std::string_view> kNames = {"none", "constant", "squeeze"};
  return kNames;
}

GripProfile GripProfile::from_name(std::string_view name, const Params& params, uint64_t seed) {
  if (name == "none") return GripProfile(Kind::kNone, params, seed);
  if (name == "constant") return GripProfile(Kind::kConstant, params, seed);
  if (name == "squeeze") return GripProfile(Kind::kSqueeze, params, seed);
  std::string valid;
  for (std::string_view n : names()) {
    if (!valid.empty()) valid += ", ";
    valid += n;
  }
  throw std::invalid_argument("unknown grip profile '" + std::string(name) + "' (valid: " + valid +
                              ")");
}

double GripProfile::force_n(int channel, double t_s) const {
  if (channel < 0 || channel >= params_.channels) {
    throw std::out_of_range("GripProfile: channel " + std::to_string(channel) + " not in 0.." +
                            std::to_string(params_.channels - 1));
  }
  switch (kind_) {
    case Kind::kNone:
      return 0.0;
    case Kind::kConstant:
      return params_.constant_force_n;
    case Kind::kScripted:
      return scripted_total_n(t_s) / params_.channels;
    case Kind::kSqueeze:
      break;
  }
  const Params& p = params_;
  const double slot = std::floor(t_s / p.slot_s);
  const double local_s = t_s - slot * p.slot_s;
  Rng rng(mix_seed(seed_, static_cast<uint64_t>(static_cast<int64_t>(slot))));
  // Fixed draw order: timing first, then one peak per channel.
  const double rise_s = rng.uniform(p.rise_min_s, p.rise_max_s);
  const double hold_s = rng.uniform(p.hold_min_s, p.hold_max_s);
  const double release_s = rng.uniform(p.release_min_s, p.release_max_s);
  const double start_s = rng.uniform(0.0, p.slot_s - (rise_s + hold_s + release_s));
  double peak_n = 0.0;
  for (int c = 0; c <= channel; ++c) peak_n = rng.uniform(p.peak_min_n, p.peak_max_n);

  const double u = local_s - start_s;
  if (u <= 0.0) return 0.0;
  if (u < rise_s) return peak_n * raised_cosine(u / rise_s);
  if (u < rise_s + hold_s) return peak_n;
  if (u < rise_s + hold_s + release_s) {
    return peak_n * (1.0 - raised_cosine((u - rise_s - hold_s) / release_s));
  }
  return 0.0;
}

}  // namespace cubexr::sim
