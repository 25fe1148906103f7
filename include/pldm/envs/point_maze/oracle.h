#pragma once
/// @file oracle.h
/// A planner-only bound for the maze evaluation: the reference MPPI (the same samples, bound, temperature, warm start
/// and re-planning as the maze evaluation) with the true simulator as its model and a cost on the true state. It answers "how
/// well would this planner do with a perfect world model and a latent distance of this shape", which separates the
/// planner's failures from the model's. Nothing here is learned; the learned evaluation never uses it.

#include "pldm/envs/point_maze/layout.h"
#include "pldm/envs/point_maze/env.h"
#include "pldm/envs/point_maze/eval.h"
#include "pldm/plan/planner.h"

#include <Eigen/Core>

#include <functional>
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

/// Oracle settings (`oracle:` of an oracle eval config, or the pldm_maze_oracle flags).
struct MazeOracleConfig
{
  /// squared: ||q - g||^2 per step (the shape of the reference's squared latent cost for a latent linear in
  /// position); geodesic: the squared shortest-path distance around the walls (the ideal latent). The planner's
  /// goal_l2 (square root), goal_saturation and goal_reduction apply as in the learned planner.
  std::string cost = "squared";
  double grid_resolution = 0.05;  ///< geodesic field grid, qpos units

  static MazeOracleConfig fromConfig(const ConfigNode& node);
  nlohmann::json toJson() const;
};

/// Runs `trials` as the maze evaluation does (start at rest, max_steps, re-plan every replan_every with horizon
/// min(remaining, planner.max_horizon), success = within the success distance after any agent step), planning each
/// trial with MPPI whose rollouts are num_samples copies of the true simulator. `threads` trials run at once.
EvalReport evaluateMazeOracle(const std::vector<env::MazeTrial>& trials, const MazeEvalConfig& config,
                              const plan::MppiConfig& planner, const MazeOracleConfig& oracle,
                              const env::PointMazePhysics& physics, int threads = 1,
                              const std::function<void(int, int)>& progress = nullptr);

}  // namespace eval
}  // namespace pldm
