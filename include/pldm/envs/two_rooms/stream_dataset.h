#pragma once
/// @file stream_dataset.h
/// Builds a TrajectoryDataset from a time-stamped stream of robot states and applied actions, e.g. the topics a
/// rosbag recorded from `two_rooms_sim` holds. The ROS-free half of `pldm_bag_to_dataset`.
///
/// Convention (what two_rooms_sim publishes): every state has a stamp; an action carries the stamp of the state it
/// was applied from, and the next state in time is its result. A state without an action ends a trajectory (a
/// teleport, a reset or the end of the recording follows it); it is stored as the trajectory's last row with a
/// zero action, which no training window uses. A lost state message shows as an action whose stamp matches no
/// state, between two states: the trajectory is cut there too, so no action is ever joined to the wrong result.

#include "pldm/envs/two_rooms/dataset.h"
#include "pldm/envs/two_rooms/env.h"

#include <cstdint>
#include <string>
#include <vector>

namespace pldm
{
namespace data
{
/// A robot position (pixels) at a time (nanoseconds).
struct StampedPoint
{
  int64_t stamp_ns = 0;
  float x = 0.f, y = 0.f;
};

/// How the stream is cut into trajectories.
struct StreamDatasetOptions
{
  int64_t min_length = 2;        ///< trajectories with fewer rows are dropped
  int64_t split_length = 0;      ///< > 0: cut trajectories into pieces of at most this many rows
  double max_gap_s = 0.0;        ///< > 0: also cut where consecutive states are further apart in time (seconds)
};

/// What the conversion kept and dropped.
struct StreamDatasetStats
{
  int64_t states = 0, actions = 0, unmatched_actions = 0, gaps = 0, lost_states = 0, dropped_short = 0,
          trajectories = 0, rows = 0;
};

/// Joins `states` and `actions` by stamp (see the file comment). Throws DataError if nothing usable is left or any
/// value is non-finite. `geometry` goes into the metadata, so loaders render the right layout.
TrajectoryDataset datasetFromStream(std::vector<StampedPoint> states, const std::vector<StampedPoint>& actions,
                                    const env::TwoRoomsGeometry& geometry, const StreamDatasetOptions& options,
                                    StreamDatasetStats* stats = nullptr);

}  // namespace data
}  // namespace pldm
