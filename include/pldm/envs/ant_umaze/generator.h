#pragma once
/// @file generator.h
/// The Ant U-Maze "explore" data protocol (OGBench data_gen_scripts/generate_locomaze.py, dataset_type explore):
/// each episode starts from a base reset in a uniformly drawn free cell (plus U(-1, 1) m per axis); every 10 steps,
/// from step 0, a new direction d ~ N(0, I2) normalised; each step the expert's action for (state[2:], d) plus
/// Gaussian noise of std `noise`, clipped to [-1, 1]. The expert is not maze-aware and pushes into walls.
/// Episode e draws from its own stream (seed, e); the expert runs on `batch` ants at once, and since BLAS rounds a
/// row differently in batches of different sizes, a dataset is a deterministic function of its whole config, batch
/// included.

#include "pldm/common/params.h"
#include "pldm/envs/ant_umaze/dataset.h"
#include "pldm/envs/ant_umaze/expert.h"

#include <functional>
#include <string>

namespace pldm
{
namespace data
{
struct AntDatasetConfig
{
  AntDatasetConfig() { params().defaults(*this); }
  // Declared, with defaults, ranges and docs, in params().
  std::string name;
  int64_t transitions;
  int trajectory_length;
  double noise;
  int direction_every;
  uint64_t seed;
  std::string expert;
  int batch;
  bool store_physics;

  static const Params<AntDatasetConfig>& params();
  /// Reads a dataset config's root (`env: ant_umaze` already read); a relative `expert` is relative to `base_dir`,
  /// the config file's folder.
  static AntDatasetConfig fromConfig(const ConfigNode& node, const std::string& base_dir);
  nlohmann::json toJson() const { return params().toJson(*this); }
  /// ceil(transitions / trajectory_length): whole episodes, at least the transitions asked for.
  int64_t episodes() const { return (transitions + trajectory_length - 1) / trajectory_length; }
};

/// Collects the dataset with `expert`; `progress` (may be null) gets episodes done and the total.
AntDataset generateAntDataset(const AntDatasetConfig& cfg, const env::DirectionalExpert& expert,
                              const std::function<void(int64_t, int64_t)>& progress = nullptr);

}  // namespace data
}  // namespace pldm
