#pragma once
/// @file dataset_stats.h
/// Summary statistics of a Two-Rooms dataset, as the paper describes its datasets (door passing, spread).

#include "pldm/envs/two_rooms/dataset.h"
#include "pldm/envs/two_rooms/env.h"

#include <nlohmann/json.hpp>

namespace pldm
{
namespace data
{
/// Dataset statistics. `transitions` counts rows, the reference's (and the paper's) dataset-size unit.
struct DatasetStats
{
  int64_t transitions = 0;
  int64_t trajectories = 0;
  int64_t min_length = 0, max_length = 0;
  double door_passing_fraction = 0.0;        ///< min x < left face and max x > right face (reference select_wc.py)
  double endpoint_crossing_fraction = 0.0;   ///< start and end in different rooms (what generate_data.py prints)
  /// Trajectories with a state strictly inside the wall's x span (in the doorway), whether they pass or not: how
  /// much the two rooms' data overlap even when no trajectory passes (the `wc0` set).
  double doorway_entering_fraction = 0.0;
  double doorway_state_fraction = 0.0;       ///< rows whose state lies strictly inside the wall's x span
  double mean_max_pairwise_distance_px = 0.0;  ///< mean over trajectories of the largest distance between two states
  double mean_action_norm = 0.0;
  double action_mean[2] = {0, 0}, action_std[2] = {0, 0};
  double location_mean[2] = {0, 0}, location_std[2] = {0, 0};

  nlohmann::json toJson() const;
};

/// Computes every statistic in one pass (the spread uses each trajectory's convex hull, so it is exact and fast).
DatasetStats computeStats(const TrajectoryDataset& ds, const env::TwoRoomsGeometry& g);

/// Largest distance between any two of the `n` points (x, y pairs).
double maxPairwiseDistance(const float* xy, int64_t n);

}  // namespace data
}  // namespace pldm
