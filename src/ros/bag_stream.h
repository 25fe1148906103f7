#pragma once
// Reads the state and applied-action streams that two_rooms_sim publishes out of a rosbag, for
// pldm::data::datasetFromStream (the bag half of pldm_bag_to_dataset and of world_model_trainer).

#include "pldm/envs/two_rooms/stream_dataset.h"
#include "pldm/envs/two_rooms/sim.h"

#include <string>
#include <vector>

namespace pldm_ros
{
/// Topics and scale of a recording.
struct BagTopics
{
  std::string odom = "/odom";                ///< nav_msgs/Odometry, map-frame positions (odom == map in the sim)
  std::string applied_cmd = "/applied_cmd";  ///< geometry_msgs/TwistStamped, stamped with the state it left
};

/// Message counts per topic, and the streams converted to pixels.
struct BagStream
{
  std::vector<pldm::data::StampedPoint> states, actions;
};

/// Reads `path` (throws std::runtime_error naming the file and topic on any problem, e.g. a missing topic).
/// Velocities become per-step pixel displacements with `frame` and `sim_rate` (steps per second).
BagStream readBagStream(const std::string& path, const BagTopics& topics, const pldm::env::TwoRoomsFrame& frame,
                        double sim_rate);

/// Converts bag files into one dataset (trajectories of all bags, in order).
pldm::data::TrajectoryDataset bagsToDataset(const std::vector<std::string>& paths, const BagTopics& topics,
                                            const pldm::env::TwoRoomsFrame& frame, double sim_rate,
                                            const pldm::data::StreamDatasetOptions& options, std::string* report);

}  // namespace pldm_ros
