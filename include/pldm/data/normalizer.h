#pragma once
/// @file normalizer.h
/// Normalisation statistics of a dataset, stored with every checkpoint: any number of observation channels, action
/// components and position components. An empty vector means the identity for that quantity (mean 0, std 1), which
/// is what an environment without normalisation (the maze, proprioceptive states) records.

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace pldm
{
namespace data
{
/// States: per-frame per-channel min-max to [0, 1] ((x - min) / (max - min + 1e-6)) when `min_max`, then per channel
/// (x - mean) / (std + 1e-6). Actions and locations: per component (x - mean) / (std + 1e-6).
struct Normalizer
{
  bool min_max = true;
  std::vector<float> state_mean, state_std;
  std::vector<float> action_mean, action_std;
  std::vector<float> location_mean, location_std;

  float stateMean(int c) const { return at(state_mean, c, 0.f); }
  float stateStd(int c) const { return at(state_std, c, 1.f); }
  float actionMean(int k) const { return at(action_mean, k, 0.f); }
  float actionStd(int k) const { return at(action_std, k, 1.f); }
  float locationMean(int k) const { return at(location_mean, k, 0.f); }
  float locationStd(int k) const { return at(location_std, k, 1.f); }

  float normalizeAction(float a, int k) const { return (a - actionMean(k)) / (actionStd(k) + 1e-6f); }
  float denormalizeAction(float a, int k) const { return a * actionStd(k) + actionMean(k); }
  float normalizeLocation(float x, int k) const { return (x - locationMean(k)) / (locationStd(k) + 1e-6f); }
  /// Normalises one channels-first uint8 observation of `channels` planes of `plane` pixels into `out`.
  void normalizeObservation(const uint8_t* obs, int channels, int64_t plane, float* out) const;

  /// Throws std::invalid_argument if a non-empty statistic does not have the given size (a negative size is not
  /// checked); `what` names the caller.
  void checkDims(int state_channels, int action_dim, const std::string& what) const;

  nlohmann::json toJson() const;
  /// Reads toJson()'s output; missing statistics are the identity.
  static Normalizer fromJson(const nlohmann::json& j);
  /// The identity normaliser (raw pixel values, raw actions), used by the maze in the reference.
  static Normalizer identity();

private:
  static float at(const std::vector<float>& v, int i, float dflt)
  {
    return i >= 0 && static_cast<size_t>(i) < v.size() ? v[static_cast<size_t>(i)] : dflt;
  }
};

}  // namespace data
}  // namespace pldm
