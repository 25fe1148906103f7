#pragma once
/// @file generator.h
/// Diverse-PointMaze offline data (docs/reference_implementation.md section 5.4, reference `UniformDataGenerator`): per episode a uniformly
/// random open cell with jitter, a random initial velocity (norm ~ U[0, max_start_speed], uniform angle) and a fresh
/// uniform-random action every agent step (norm ~ U[0, max_action_norm], uniform angle), held for action_repeat
/// physics steps. Every episode draws from its own stream Rng::derive(seed, episode), so the data does not depend
/// on batching. Needs MuJoCo (pldm_mujoco).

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
  std::string name = "maze_5maps";
  std::string layouts_file;          ///< resolved path of the layout file
  int num_layouts = 0;               ///< use the first N layouts of the file (0 = all)
  std::vector<env::MazeLayout> layouts;  ///< loaded from layouts_file
  int64_t transitions = 1000000;     ///< agent steps in total: episodes = transitions / episode_length, split evenly
  int episode_length = 100;          ///< agent steps per episode (101 states)
  uint64_t seed = 0;
  double start_jitter = 0.1;         ///< d4rl reset: qpos = cell index + U(-jitter, jitter)
  double max_start_speed = 5.0;      ///< initial |qvel| ~ U[0, this]
  double max_action_norm = 1.0;      ///< |action| ~ U[0, this]
  bool store_images = false;         ///< also render and store every frame (only for small sets)
  double max_image_gib = 2.0;        ///< refuse store_images beyond this many GiB of frames
  int batch_envs = 256;              ///< environments stepped together
  env::PointMazePhysics physics;
  env::MazeCameraConfig camera;
  env::MazeRenderBackend backend = env::MazeRenderBackend::kFast;  ///< renderer of stored images

  int64_t numEpisodes() const { return transitions / episode_length; }
  int64_t episodesPerLayout() const { return numEpisodes() / static_cast<int64_t>(layouts.size()); }
  /// Reads a config; `layouts` paths are relative to the config file's folder. Rejects unknown keys, bad values and
  /// transition counts that do not split into whole episodes per layout.
  static MazeDatasetConfig fromConfig(const ConfigNode& root, const std::string& config_dir);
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
