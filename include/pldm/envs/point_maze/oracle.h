#pragma once
/// @file oracle.h
/// A planner-only bound for the maze evaluation: the same MppiPlanner as the learned evaluation (samples, bound,
/// temperature, warm start, cost terms, re-planning), planning through the true simulator (a plan::Dynamics) with a
/// cost on the true state. It answers "how well would this planner do with a perfect world model and a latent
/// distance of this shape", which separates the planner's failures from the model's. Nothing here is learned; the
/// learned evaluation never uses it.

#include "pldm/envs/point_maze/layout.h"
#include "pldm/envs/point_maze/env.h"
#include "pldm/envs/point_maze/eval.h"
#include "pldm/plan/mpc_agent.h"
#include "pldm/plan/planner.h"

#include <Eigen/Core>

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace pldm
{
namespace eval
{
/// Shortest-path distance to a goal over the agent's free space (open cells shrunk by the agent radius), by
/// Dijkstra on a grid of `resolution` qpos units with 8-neighbour moves. Off-grid or blocked queries return the
/// distance of the nearest free grid node plus the way to it.
class GeodesicField
{
public:
  GeodesicField(const env::MazeLayout& layout, const Eigen::Vector2d& goal, double agent_radius,
                double resolution = 0.05);
  /// Geodesic distance from qpos (qx, qy) to the goal; +inf only if no free node can reach the goal.
  double operator()(double qx, double qy) const;
  double resolution() const { return res_; }

private:
  int rows_ = 0, cols_ = 0;
  double res_, x0_, y0_;
  std::vector<double> dist_;  // per node; +inf where blocked or unreachable
};

/// Oracle settings (the `oracle:` section of an eval config run with `pldm_eval --planner-model simulator`).
struct MazeOracleConfig
{
  /// squared: ||q - g||^2 per step (the shape of the reference's squared latent cost for a latent linear in
  /// position); geodesic: the squared shortest-path distance around the walls (the ideal latent). The goal cost
  /// term's l2 (square root), saturation and reduction apply as in the learned planner.
  std::string cost = "squared";
  double grid_resolution = 0.05;  ///< geodesic field grid, qpos units
  int batch_envs = 8;             ///< trials planned together (memory ~ batch_envs x num_samples simulators)

  static MazeOracleConfig fromConfig(const ConfigNode& node);
  nlohmann::json toJson() const;
};

/// The true PointMaze simulator as planning dynamics for a batch of trials. A state is (c, qx, qy, vx, vy), where c
/// is the distance of (qx, qy) to the trial's goal (straight, or geodesic round the walls) and the only value the
/// costs compare (costDims 1, against a goal state of 0): the goal term's per-step cost is then c^2, or c with l2.
/// Actions are d4rl's, clipped per component to [-1, 1]. Rows are environment-major: row r of a batch of B belongs
/// to trial r / (B / N).
class MazeSimulatorDynamics : public plan::Dynamics
{
public:
  /// `threads` simulator shards step in parallel.
  MazeSimulatorDynamics(const env::PointMazePhysics& physics, const MazeOracleConfig& oracle, int threads = 1);
  ~MazeSimulatorDynamics() override;
  std::string name() const override { return "simulator"; }
  int actionDim() const override { return 2; }
  std::vector<int64_t> stateShape() const override { return {5}; }
  int64_t costDims() const override { return 1; }
  torch::Tensor predict(int k, const torch::Tensor& z, const torch::Tensor& a) override;

  /// The trials being planned, one per environment.
  void setTrials(const std::vector<env::MazeTrial>& trials);
  /// Keeps the environments `rows` (indices into the current ones).
  void retain(const std::vector<int64_t>& rows);
  /// States [n, 5] of the (qpos, qvel) rows `q` (n x 4, row-major), one per current trial.
  torch::Tensor encode(const double* q, int n) const;

private:
  struct Trial;
  struct Shard;
  double distance(const Trial& t, double qx, double qy) const;
  std::vector<std::unique_ptr<Shard>>& shardsFor(int64_t rows);

  env::PointMazePhysics physics_;
  MazeOracleConfig oracle_;
  int threads_;
  std::vector<std::shared_ptr<const Trial>> trials_;
  std::map<int64_t, std::vector<std::unique_ptr<Shard>>> shards_;  // by batch size (samples, nominal path)
  torch::Tensor last_;  // the last prediction, which the simulators' state continues (held so it stays unique)
};

/// MPPI through the true simulator, as an agent ("simulator_mppi") on `trials` (episode ids index them); it plans
/// from the true state (ObservationBatch::state) and draws planned paths from the simulated positions.
std::unique_ptr<agent::Agent> makeMazeOracleAgent(const std::vector<env::MazeTrial>& trials,
                                                  const plan::MppiConfig& planner, const MazeOracleConfig& oracle,
                                                  const env::PointMazePhysics& physics, int replan_every,
                                                  int threads = 1);

/// The oracle's run settings: oracle.batch_envs trials together, no single-environment timing, a decided trial
/// dropped at once.
void applyOracleProtocol(const MazeOracleConfig& oracle, env::EvalProtocol& protocol);

/// Runs `trials` as the maze evaluation does (the one evaluator: start at rest, max_steps, re-plan every
/// replan_every with horizon min(remaining, planner.max_horizon), success = within the success distance after any
/// agent step) with the oracle agent, oracle.batch_envs trials at a time; `threads` simulator shards.
EvalReport evaluateMazeOracle(const std::vector<env::MazeTrial>& trials, const MazeEvalConfig& config,
                              const plan::MppiConfig& planner, const MazeOracleConfig& oracle,
                              const env::PointMazePhysics& physics, int threads = 1,
                              const std::function<void(int, int)>& progress = nullptr);

}  // namespace eval
}  // namespace pldm
