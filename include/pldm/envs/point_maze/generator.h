#pragma once
/// @file generator.h
/// Diverse-PointMaze offline data (docs/reference_implementation.md section 5.4, reference `UniformDataGenerator`): per episode a uniformly
/// random open cell with jitter, a random initial velocity (norm ~ U[0, max_start_speed], uniform angle) and a fresh
/// uniform-random action every agent step (norm ~ U[0, max_action_norm], uniform angle), held for action_repeat
/// physics steps. Every episode draws from its own stream Rng::derive(seed, episode), so the data does not depend
/// on batching. Needs MuJoCo (pldm_mujoco).

#include "pldm/common/params.h"
#include "pldm/common/config.h"
#include "pldm/envs/point_maze/dataset.h"
#include "pldm/envs/point_maze/layout.h"
#include "pldm/envs/point_maze/render.h"
#include "pldm/envs/point_maze/env.h"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace pldm
{
namespace data
{
/// A maze dataset's recipe (config/point_maze/datasets/*.yaml). Defaults are the paper's 5-layout set.
struct MazeDatasetConfig
{
  MazeDatasetConfig() { params().defaults(*this); }
  // The knobs are declared, with defaults, ranges and docs, in params(); `layouts` (a path) is read beside them.
  std::string name;
  std::string layouts_file;          ///< resolved path of the layout file
  int num_layouts;
  std::vector<env::MazeLayout> layouts;  ///< loaded from layouts_file
  int64_t transitions;
  int episode_length;
  uint64_t seed;
  double start_jitter;
  double max_start_speed;
  double max_action_norm;
  bool store_images;
  double max_image_gib;
  int batch_envs;
  env::PointMazePhysics physics;
  env::MazeCameraConfig camera;
  env::MazeRenderBackend backend = env::MazeRenderBackend::kFast;  ///< renderer of stored images

  int64_t numEpisodes() const { return transitions / episode_length; }
  int64_t episodesPerLayout() const { return numEpisodes() / static_cast<int64_t>(layouts.size()); }
  /// Reads a config; `layouts` paths are relative to the config file's folder. Rejects unknown keys, bad values and
  /// transition counts that do not split into whole episodes per layout.
  static MazeDatasetConfig fromConfig(const ConfigNode& root, const std::string& config_dir);
  static const Params<MazeDatasetConfig>& params();
  /// Re-checks the cross-field constraints (after command-line overrides).
  void validate(const std::string& source) const;
  nlohmann::json toJson() const;
};

/// Progress callback: (episodes done, episodes total).
using MazeProgressFn = std::function<void(int64_t, int64_t)>;

/// Generates the dataset (states and actions; images too if cfg.store_images), deterministically for cfg.seed.
MazeDataset generateMazeDataset(const MazeDatasetConfig& cfg, const MazeProgressFn& progress = nullptr);

/// Renders every stored state of `ds` into ds.images.
void renderMazeImages(MazeDataset& ds, const env::MazeCameraConfig& cam, const env::PointMazePhysics& physics,
                      env::MazeRenderBackend backend, const MazeProgressFn& progress = nullptr);

/// Deterministic re-rendering of a state-only dataset's frames (what a training loader calls per window).
class MazeFrameRenderer
{
public:
  MazeFrameRenderer(const MazeDataset& ds, const env::MazeCameraConfig& cam, const env::PointMazePhysics& physics);
  /// Frame t (0..L) of episode e, CHW uint8.
  void render(int64_t episode, int t, uint8_t* out) const;
  int64_t frameBytes() const { return 3LL * cam_.out * cam_.out; }

private:
  const MazeDataset& ds_;
  env::MazeCameraConfig cam_;
  std::unique_ptr<env::FastMazeRenderer> fast_;
  std::vector<std::shared_ptr<const env::MazeBackground>> backgrounds_;
};

}  // namespace data
}  // namespace pldm
