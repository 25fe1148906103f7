#include "pldm/data/normalizer.h"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>

namespace pldm
{
namespace data
{
void Normalizer::normalizeObservation(const uint8_t* obs, int channels, int64_t plane, float* out) const
{
  for (int c = 0; c < channels; ++c)
  {
    const uint8_t* src = obs + c * plane;
    float* dst = out + c * plane;
    float lo = 0.f, scale = 1.f;
    if (min_max)
    {
      const auto mm = std::minmax_element(src, src + plane);
      lo = *mm.first;
      scale = 1.f / (static_cast<float>(*mm.second) - lo + 1e-6f);
    }
    const float mean = stateMean(c), inv_std = 1.f / (stateStd(c) + 1e-6f);
    for (int64_t i = 0; i < plane; ++i)
      dst[i] = ((static_cast<float>(src[i]) - lo) * scale - mean) * inv_std;
  }
}

void Normalizer::checkDims(int state_channels, int action_dim, const std::string& what) const
{
  auto check = [&](const std::vector<float>& v, int n, const char* name) {
    if (n >= 0 && !v.empty() && static_cast<int>(v.size()) != n)
      throw std::invalid_argument(fmt::format("{}: the normaliser's {} has {} entries, expected {}", what, name,
                                              v.size(), n));
  };
  check(state_mean, state_channels, "state_mean");
  check(state_std, state_channels, "state_std");
  check(action_mean, action_dim, "action_mean");
  check(action_std, action_dim, "action_std");
}

nlohmann::json Normalizer::toJson() const
{
  return {{"min_max", min_max},           {"state_mean", state_mean},       {"state_std", state_std},
          {"action_mean", action_mean},   {"action_std", action_std},       {"location_mean", location_mean},
          {"location_std", location_std}};
}

Normalizer Normalizer::fromJson(const nlohmann::json& j)
{
  Normalizer n;
  n.min_max = j.at("min_max").get<bool>();
  auto read = [&](const char* key, std::vector<float>& v) {
    if (j.contains(key))
      v = j.at(key).get<std::vector<float>>();
  };
  read("state_mean", n.state_mean);
  read("state_std", n.state_std);
  read("action_mean", n.action_mean);
  read("action_std", n.action_std);
  read("location_mean", n.location_mean);
  read("location_std", n.location_std);
  return n;
}

Normalizer Normalizer::identity()
{
  Normalizer n;
  n.min_max = false;
  return n;
}

}  // namespace data
}  // namespace pldm
