#pragma once
/// @file entry.h
/// Diverse PointMaze in the environment registry: its controller conventions (observation, units, commands), its
/// training data (its registry entry: registerPointMaze, envs/registry.h).

#include "pldm/envs/registry.h"
#include "pldm/plan/mpc_env.h"

#include <memory>
#include <string>

namespace pldm
{
namespace envs
{
/// Diverse PointMaze: 3 x 64 x 64 RGB frames (raw pixels: the maze's identity normaliser) plus the velocity,
/// qpos positions (map = qpos + 1.2 m), actuator-control commands. The layout is the simulator's business: the
/// controller only checks that a target lies inside the 6 x 6 grid's interior (the render service checks the rest).
class PointMazeMpcEnv : public plan::MpcEnv
{
public:
  /// `image_size` is the model's; `success_distance` the physics' (0.5).
  PointMazeMpcEnv(int image_size, double success_distance);
  std::string name() const override { return "point_maze"; }
  int channels() const override { return 3; }
  int imageSize() const override { return image_size_; }
  int proprioDim() const override { return 2; }
  plan::CommandKind commandKind() const override { return plan::CommandKind::kAcceleration; }
  int actionDim() const override { return 2; }
  Eigen::Vector2d mapToEnv(const Eigen::Vector2d& map_xy) const override;
  Eigen::Vector2d envToMap(const Eigen::Vector2d& env_xy) const override;
  double metresPerUnit() const override { return 1.0; }
  double defaultGoalTolerance() const override { return success_distance_; }
  std::string checkPosition(const Eigen::Vector2d& map_xy) const override;
  std::vector<double> actionToCommand(const std::vector<double>& action) const override;
  std::string checkTarget(const std::vector<uint8_t>& obs) const override;
  std::vector<uint8_t> sampleObservation() const override;
  void modelInput(const uint8_t* obs, float* out) const override;
  nlohmann::json summary() const override;

private:
  int image_size_;
  double success_distance_;
};

/// The Diverse-PointMaze training data: a maze .npz (or one generated from a maze dataset config into the run
/// folder), windows rendered on the fly with the fast renderer, the identity normaliser.
std::unique_ptr<train::TrainingDataSource> makePointMazeDataSource(const train::TrainConfig& cfg,
                                                                   const std::string& out_dir,
                                                                   const train::CheckpointMeta* prior);

}  // namespace envs
}  // namespace pldm
