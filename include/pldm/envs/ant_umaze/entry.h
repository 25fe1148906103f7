#pragma once
/// @file entry.h
/// Ant U-Maze in the environment registry (registerAntUMaze, envs/registry.h): its controller conventions, its
/// evaluation tasks and its training data. docs/envs/ant_umaze.md.

#include "pldm/common/params.h"
#include "pldm/common/rng.h"
#include "pldm/env/task_suite.h"
#include "pldm/envs/ant_umaze/model.h"
#include "pldm/envs/registry.h"
#include "pldm/plan/mpc_env.h"

#include <memory>
#include <string>
#include <vector>

namespace pldm
{
namespace envs
{
/// The Ant's conventions: the observation is the 29-d state alone (no image), positions are metres in the maze's
/// frame (the map frame), commands are the 8 motor efforts in [-1, 1] in actuator order (model.h).
class AntMpcEnv : public plan::MpcEnv
{
public:
  explicit AntMpcEnv(env::AntMaze maze = env::AntMaze::uMaze());
  std::string name() const override { return "ant_umaze"; }
  int channels() const override { return 0; }
  int imageSize() const override { return 0; }
  int proprioDim() const override { return env::kAntStateDim; }
  bool stateObservation() const override { return true; }
  plan::CommandKind commandKind() const override { return plan::CommandKind::kEffort; }
  Eigen::Vector2d mapToEnv(const Eigen::Vector2d& map_xy) const override { return map_xy; }
  Eigen::Vector2d envToMap(const Eigen::Vector2d& env_xy) const override { return env_xy; }
  double metresPerUnit() const override { return 1.0; }
  double defaultGoalTolerance() const override;
  /// A target must lie in a free cell of the maze (not in a wall, not outside).
  std::string checkPosition(const Eigen::Vector2d& map_xy) const override;
  int actionDim() const override { return env::kAntNu; }
  /// The efforts clipped to [-1, 1] (the motors' control range).
  std::vector<double> actionToCommand(const std::vector<double>& action) const override;
  std::string checkTarget(const std::vector<uint8_t>&) const override { return ""; }
  std::vector<uint8_t> sampleObservation() const override { return {}; }
  /// ant_mlp's proprio_dim counts the 27 dims it passes through (x, y are embedded): 27 + 2 = the state.
  std::string checkModel(int input_channels, int image_size, int action_dim, int proprio_dim) const override;
  void modelInput(const uint8_t*, float*) const override {}
  /// The 29-d state from odometry and joint states: joints by name (kAntJointNames), the body-frame linear
  /// velocity rotated back into the world frame, as MuJoCo's free joint holds it.
  std::string stateFromRobot(const plan::RobotState& robot, std::vector<float>* state) const override;
  /// The ant settled at rest: qpos0 (z 0.75, level, every joint 0) stepped 20 times with zero effort, moved to
  /// (x, y), velocities zero.
  std::vector<float> restingState(const Eigen::Vector2d& env_xy) const override;
  nlohmann::json summary() const override;

private:
  env::AntMaze maze_;
  std::vector<double> resting_;  // the settled posture (29), computed once
};

/// The evaluation (`eval:` of an Ant eval config): trials alternate between task A, (1, 1) -> (3, 3), and task B,
/// (1, 3) -> (3, 1), of the U-maze; trial k draws its start and goal points (cell centre + U(-1, 1) m) and its reset
/// (model.h's sequence, goal observation included) from stream (seed, k).
struct AntEvalConfig
{
  AntEvalConfig() { params().defaults(*this); }
  // Declared, with defaults, ranges and docs, in params().
  int trials;
  std::string tasks;
  uint64_t seed;
  bool goal_noise;
  int max_steps;
  int replan_every;
  int batch_envs;
  int record_paths;
  bool stop_on_success;
  int single_env_timing;

  static const Params<AntEvalConfig>& params();
  static AntEvalConfig fromConfig(const ConfigNode& node) { return params().make(node); }
  nlohmann::json toJson() const { return params().toJson(*this); }
  env::EvalProtocol protocol() const;
};

/// One trial: its task's cells and the drawn start and goal points.
struct AntTrial
{
  std::string task;  ///< "A" or "B"
  Eigen::Vector2d start, goal;
  Rng stream;        ///< the trial's stream after its point draws: its reset continues from here
};
std::vector<AntTrial> antTrials(const AntEvalConfig& cfg);

class AntTasks : public env::TaskSuite
{
public:
  explicit AntTasks(const AntEvalConfig& cfg);
  std::string env() const override { return "ant_umaze"; }
  int numTasks() const override { return static_cast<int>(tasks_.size()); }
  const env::Task& task(int k) const override { return tasks_.at(static_cast<size_t>(k)); }
  int actionDim() const override { return env::kAntNu; }
  std::unique_ptr<env::EpisodeBatch> start(int first, int n) const override;
  double successDistance() const override;
  bool successAtStart() const override { return false; }

private:
  AntEvalConfig cfg_;
  std::vector<AntTrial> trials_;
  std::vector<env::Task> tasks_;
};

/// The trainer's data (data_source.cpp).
std::unique_ptr<train::TrainingDataSource> makeAntDataSource(const train::TrainConfig& cfg, const std::string& out_dir,
                                                             const train::CheckpointMeta* prior);

}  // namespace envs
}  // namespace pldm
