#pragma once
/// @file generator.h
/// Offline Two-Rooms dataset generation with every dataset knob of the paper (docs/reference_implementation.md sections 1.4-1.7).

#include "pldm/common/params.h"
#include "pldm/common/config.h"
#include "pldm/envs/two_rooms/dataset.h"
#include "pldm/envs/two_rooms/env.h"

#include <functional>
#include <optional>
#include <string>

namespace pldm
{
namespace data
{
/// Parameters of a Two-Rooms dataset. Defaults reproduce the reference's good-quality 3M dataset.
struct TwoRoomsDatasetConfig
{
  TwoRoomsDatasetConfig()
  {
    params().defaults(*this);
    actionParams().defaults(*this);
  }
  // The knobs are declared, with defaults, ranges and docs, in params() (top level) and actionParams() (`actions:`).
  std::string name;
  env::TwoRoomsGeometry geometry;
  int64_t transitions;
  uint64_t seed;
  int episode_length;
  int batch_size;
  double door_crossing_rate;
  double good_kappa, random_kappa;
  double step_mean, step_std, step_min, step_max;
  double non_random_fraction;
  std::optional<double> wall_crossing_rate;  ///< if set, select exactly this share of door-passing trajectories
  env::CollisionModel collision = env::CollisionModel::kReject;  ///< the reference generator rejects blocked moves

  static const Params<TwoRoomsDatasetConfig>& params();
  static const Params<TwoRoomsDatasetConfig>& actionParams();

  /// Rows stored per trajectory.
  int rowsPerTrajectory() const { return episode_length - 1; }
  /// Number of trajectories the dataset will hold.
  int64_t numTrajectories() const;
  /// Reads a dataset config (see config/two_rooms/datasets/*.yaml); rejects unknown keys and bad values.
  static TwoRoomsDatasetConfig fromConfig(const ConfigNode& root);
  nlohmann::json toJson() const;
};

/// Progress callback: (trajectories done, trajectories total).
using ProgressFn = std::function<void(int64_t, int64_t)>;

/// Generates the dataset described by `cfg`, deterministically for `cfg.seed`.
TrajectoryDataset generateTwoRoomsDataset(const TwoRoomsDatasetConfig& cfg, const ProgressFn& progress = nullptr);

/// One batch of the reference generator: `count` trajectories with headings of concentration `kappa`, the first
/// ceil(count * door_crossing_rate) of them built to pass the door. Appended to `out`.
void generateTwoRoomsBatch(const TwoRoomsDatasetConfig& cfg, double kappa, int64_t count, Rng& rng,
                           TrajectoryDataset& out);

/// The geometry recorded in a dataset's metadata, or the default (reference) layout for files without one.
env::TwoRoomsGeometry datasetGeometry(const TrajectoryDataset& ds);

/// Reference door-passing test: the trajectory's x range spans the whole wall (min x < left face, max x > right face).
bool passesDoor(const env::TwoRoomsGeometry& g, const float* locations, int64_t len);

}  // namespace data
}  // namespace pldm
