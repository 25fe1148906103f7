#pragma once
/// @file loader.h
/// Batches of T-frame windows from a trajectory dataset, with observations rendered on the fly (so memory stays
/// bounded by the locations and actions) and the reference's normalisation (docs/reference_implementation.md section 2.4).

#include "pldm/common/config.h"
#include "pldm/common/rng.h"
#include "pldm/data/loader_config.h"
#include "pldm/data/normalizer.h"
#include "pldm/envs/two_rooms/dataset.h"
#include "pldm/envs/two_rooms/env.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <memory>
#include <vector>

namespace pldm
{
namespace data
{
/// Estimates a Normalizer from `ds`: action and location statistics over every row, pixel statistics over
/// `sample_frames` rows drawn with `seed` (the reference uses 100 batches x 64 windows x 16 frames = 102,400).
Normalizer fitNormalizer(const TrajectoryDataset& ds, const env::TwoRoomsGeometry& g, int64_t sample_frames = 102400,
                         uint64_t seed = 0);

/// One batch, batch-major: states [B][T][2][H][W], actions [B][T-1][2], locations [B][T][2] (pixels, never
/// normalised: the evaluator and probes want true positions).
struct WindowBatch
{
  int batch = 0, window = 0, channels = 2, height = 0, width = 0;
  std::vector<float> states, actions, locations;
  std::vector<int64_t> window_ids;  ///< global window index of each sample (for reproducibility checks)
};

/// Iterates shuffled windows epoch by epoch. Buffers are allocated once; `next` only overwrites them.
class WindowLoader
{
public:
  WindowLoader(std::shared_ptr<const TrajectoryDataset> ds, const env::TwoRoomsGeometry& g, const LoaderConfig& cfg,
               const Normalizer& normalizer);

  /// Windows in the dataset (trajectories shorter than T contribute none).
  int64_t numWindows() const { return total_windows_; }
  int64_t batchesPerEpoch() const;
  /// Starts epoch `epoch` (its permutation is a function of seed and epoch alone).
  void startEpoch(int64_t epoch);
  /// Skips `n` batches of the current epoch without producing them (used to resume mid-epoch).
  void skipBatches(int64_t n) { cursor_ = std::min<int64_t>(total_windows_, cursor_ + n * cfg_.batch_size); }
  /// Fills `out` with the next batch of the current epoch; returns false at the end of the epoch.
  bool next(WindowBatch& out);
  /// Fills `out` with the given windows (no shuffling), e.g. for a fixed validation batch.
  void fill(const std::vector<int64_t>& window_ids, WindowBatch& out) const;
  /// Renders the dataset rows `rows` as single frames, [n][2][H][W] floats into `out` (normalised as windows are).
  void frames(const std::vector<int64_t>& rows, float* out) const;
  const Normalizer& normalizer() const { return normalizer_; }

private:
  /// One frame of the agent at (x, y) into `frame` (2 planes); `dot` is scratch of one plane.
  void renderFrame(float x, float y, std::vector<uint8_t>& dot, float* frame) const;
  void locate(int64_t window_id, int64_t& traj, int64_t& offset) const;
  void prepare(WindowBatch& out, int batch) const;

  std::shared_ptr<const TrajectoryDataset> ds_;
  env::TwoRoomsGeometry geometry_;
  LoaderConfig cfg_;
  Normalizer normalizer_;
  std::vector<int64_t> window_starts_;  // prefix sums of windows per trajectory
  int64_t total_windows_ = 0;
  std::vector<uint32_t> order_;
  int64_t cursor_ = 0;
  std::vector<float> wall_plane_;  // the static wall channel, already normalised
};

}  // namespace data
}  // namespace pldm
