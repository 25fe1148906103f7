#pragma once
/// @file entry.h
/// Two-Rooms in the environment registry: its controller conventions (observation, units, commands), its training
/// data (its registry entry: registerTwoRooms, envs/registry.h).

#include "pldm/data/normalizer.h"
#include "pldm/envs/two_rooms/env.h"
#include "pldm/envs/registry.h"
#include "pldm/plan/mpc_env.h"

#include <memory>
#include <string>

namespace pldm
{
namespace envs
{
/// Two-Rooms: 2-channel 65 px observations normalised by the checkpoint's normaliser, pixel positions, velocity
/// commands.
class TwoRoomsMpcEnv : public plan::MpcEnv
{
public:
  TwoRoomsMpcEnv(const env::TwoRoomsGeometry& geometry, const data::Normalizer& normalizer, const plan::MpcUnits& units);
  std::string name() const override { return "two_rooms"; }
  int channels() const override { return 2; }
  int imageSize() const override { return geometry_.img_size; }
  plan::CommandKind commandKind() const override { return plan::CommandKind::kVelocity; }
  int actionDim() const override { return 2; }
  bool channelsLast() const override { return true; }
  Eigen::Vector2d mapToEnv(const Eigen::Vector2d& map_xy) const override;
  Eigen::Vector2d envToMap(const Eigen::Vector2d& env_xy) const override;
  double metresPerUnit() const override { return units_.metres_per_pixel; }
  double defaultGoalTolerance() const override;
  std::string checkPosition(const Eigen::Vector2d& map_xy) const override;
  std::vector<double> actionToCommand(const std::vector<double>& action) const override;
  std::string checkTarget(const std::vector<uint8_t>& obs) const override;
  std::vector<uint8_t> sampleObservation() const override;
  void modelInput(const uint8_t* obs, float* out) const override;
  nlohmann::json summary() const override;
  const env::TwoRoomsGeometry& geometry() const { return geometry_; }

private:
  env::TwoRoomsGeometry geometry_;
  data::Normalizer normalizer_;
  plan::MpcUnits units_;
};

/// The Two-Rooms training data: the .npz dataset (or one generated from its config), the reference normaliser,
/// rendered windows.
std::unique_ptr<train::TrainingDataSource> makeTwoRoomsDataSource(const train::TrainConfig& cfg,
                                                                  const std::string& out_dir,
                                                                  const train::CheckpointMeta* prior);

}  // namespace envs
}  // namespace pldm
