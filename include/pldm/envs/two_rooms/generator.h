#pragma once
/// @file generator.h
/// Offline Two-Rooms dataset generation with every dataset knob of the paper (docs/reference_implementation.md sections 1.4-1.7).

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
  std::string name = "two_rooms";
  env::TwoRoomsGeometry geometry;
  int64_t transitions = 3000000;  ///< target row count; the set holds round(transitions / (episode_length-1)) trajectories
  uint64_t seed = 0;
  int episode_length = 91;        ///< states generated per trajectory (reference n_steps); episode_length-1 rows are stored
  int batch_size = 1024;          ///< the door-crossing quota applies per batch of this many trajectories
  double door_crossing_rate = 0.6;  ///< fraction of each batch constructed to pass the door (reference cross_wall_rate)
  double good_kappa = 5.0;        ///< Von Mises concentration of the heading increments ("good quality")
  double random_kappa = 1e-6;     ///< ... of the "uniform random" generator (i.i.d. uniform headings)
  double step_mean = 1.0, step_std = 0.4, step_min = 0.2, step_max = 1.8;  ///< TruncNormal step size, px
  double non_random_fraction = 1.0;  ///< share of trajectories from the good generator; the rest are random
  std::optional<double> wall_crossing_rate;  ///< if set, select exactly this share of door-passing trajectories
  env::CollisionModel collision = env::CollisionModel::kReject;  ///< the reference generator rejects blocked moves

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
