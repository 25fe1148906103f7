#pragma once
/// @file maze_data_source.h
/// The Diverse-PointMaze training data (pldm_reference.md 5.4, 5.7): a maze .npz (or one generated from a maze dataset
/// config into the run folder), windows rendered on the fly with the fast renderer, the identity normaliser. In the
/// pldm_maze_learning library (it needs MuJoCo for the renderer's assets).

#include "pldm/train/data_source.h"

namespace pldm
{
namespace train
{
/// The maze's data source. The checkpoint records {"maze": {layouts, camera, physics, dataset}} for evaluators.
std::unique_ptr<TrainingDataSource> makeMazeDataSource(const TrainConfig& cfg, const std::string& out_dir,
                                                       const CheckpointMeta* prior);

/// Every environment this build knows: two_rooms and point_maze (what pldm_train passes to Trainer).
std::unique_ptr<TrainingDataSource> makeAnyDataSource(const TrainConfig& cfg, const std::string& out_dir,
                                                      const CheckpointMeta* prior);

}  // namespace train
}  // namespace pldm
