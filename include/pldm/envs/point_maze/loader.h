#pragma once
/// @file loader.h
/// Batches of T-frame windows from a Diverse-PointMaze dataset (docs/reference_implementation.md sections 5.4, 5.7). Frames are rendered on
/// the fly from the stored states with the fast renderer (MazeFrameRenderer), so memory is bounded by the states
/// and one batch, whatever the dataset's size. The maze uses the identity normaliser (section 9.13): raw 0..255
/// pixels, raw velocities, raw actions. Needs MuJoCo for the renderer's assets (pldm_mujoco).

#include "pldm/envs/point_maze/dataset.h"
#include "pldm/envs/point_maze/generator.h"
#include "pldm/data/loader_config.h"
#include "pldm/data/normalizer.h"

#include <memory>
#include <vector>

namespace pldm
{
namespace data
{
/// One batch, batch-major. Velocity is given separately (the model broadcasts it to planes or appends it).
struct MazeWindowBatch
{
  int batch = 0, window = 0, channels = 3, size = 0;
  std::vector<uint8_t> images;      ///< [B][T][3][H][W] raw RGB
  std::vector<float> velocities;    ///< [B][T][2] qvel
  std::vector<float> actions;       ///< [B][T-1][2] raw actions
  std::vector<float> positions;     ///< [B][T][2] qpos (for probes only; never a model input)
  std::vector<int64_t> window_ids;  ///< global window index of each sample
};

/// Iterates shuffled maze windows epoch by epoch. Buffers are allocated once; `next` only overwrites them.
class MazeWindowLoader
{
public:
  /// `cfg.normalize` must be false (the maze's reference normaliser is the identity); throws std::invalid_argument
  /// naming the knob otherwise, or when the window does not fit an episode or the set holds less than one batch.
  MazeWindowLoader(std::shared_ptr<const MazeDataset> ds, const env::MazeCameraConfig& cam,
                   const env::PointMazePhysics& physics, const LoaderConfig& cfg);

  /// Windows per episode: L + 1 - T (the reference never uses the last frame, e.g. 86 for L = 100, T = 15).
  int64_t windowsPerEpisode() const { return per_episode_; }
  int64_t numWindows() const { return total_windows_; }
  int64_t batchesPerEpoch() const;
  /// Starts epoch `epoch` (its permutation is a function of seed and epoch alone).
  void startEpoch(int64_t epoch);
  /// Skips `n` batches of the current epoch (resume mid-epoch).
  void skipBatches(int64_t n);
  /// Fills `out` with the next batch; returns false at the end of the epoch.
  bool next(MazeWindowBatch& out);
  /// Fills `out` with the given windows (no shuffling).
  void fill(const std::vector<int64_t>& window_ids, MazeWindowBatch& out) const;
  const MazeDataset& dataset() const { return *ds_; }
  const LoaderConfig& config() const { return cfg_; }

private:
  std::shared_ptr<const MazeDataset> ds_;
  LoaderConfig cfg_;
  MazeFrameRenderer renderer_;
  int side_ = 64;  // frame side (camera out)
  int64_t per_episode_ = 0, total_windows_ = 0;
  std::vector<uint32_t> order_;
  int64_t cursor_ = 0;
};

}  // namespace data
}  // namespace pldm
