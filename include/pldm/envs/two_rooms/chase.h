#pragma once
/// @file chase.h
/// The chase (the paper's zero-shot avoidance task): a chaser pursues the agent through Two-Rooms along the
/// shortest path, and the agent must keep away from it. The agent's model sees the chaser rendered as its target
/// observation every step; an episode succeeds if the agent never comes within `catch_distance` of the chaser.
/// docs/chase.md states the protocol and the choices the paper leaves open. Torch-free.

#include "pldm/common/config.h"
#include "pldm/common/params.h"
#include "pldm/env/task_suite.h"
#include "pldm/envs/two_rooms/env.h"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <string>
#include <utility>
#include <vector>

namespace pldm
{
namespace envs
{
/// `eval:` of a chase config (`task: chase`).
struct ChaseConfig
{
  ChaseConfig() { params().defaults(*this); }
  std::string task;
  int episodes;
  int max_steps;
  int replan_every;
  uint64_t seed;
  double chaser_speed;
  double catch_distance;
  std::string starts;
  double start_distance_min, start_distance_max;
  int batch_envs;
  int record_paths;
  int single_env_timing;

  static const Params<ChaseConfig>& params();
  static ChaseConfig fromConfig(const ConfigNode& node);
  nlohmann::json toJson() const;
  env::EvalProtocol protocol() const;
};

/// The chaser's policy: the shortest path to the agent over the free pixels (8-connected, Dijkstra), cut short to
/// the farthest point of it in straight sight, so that the chaser runs straight whenever it sees the agent.
class Pursuit
{
public:
  explicit Pursuit(const env::TwoRoomsGeometry& g);
  /// The chaser's move (px) toward `agent` from `chaser`: along the shortest path, of length min(speed, distance).
  Eigen::Vector2d move(const Eigen::Vector2d& chaser, const Eigen::Vector2d& agent, double speed);
  /// Whether a pixel centre is free space (inside the border, outside the wall or in the door).
  bool freeCell(int x, int y) const { return free_[index(x, y)] != 0; }
  /// The geodesic distance (px) from the last move()'s agent to cell (x, y); infinity where unreachable. Valid only
  /// after a move() that had no straight sight of the agent.
  double field(int x, int y) const { return field_[index(x, y)]; }

private:
  size_t index(int x, int y) const { return static_cast<size_t>(y) * size_ + static_cast<size_t>(x); }
  bool sees(const Eigen::Vector2d& from, const Eigen::Vector2d& to) const;
  /// The free cells within two pixels of `p` that `p` sees, with their distances, in row order.
  std::vector<std::pair<int, double>> cellsSeenNear(const Eigen::Vector2d& p) const;
  /// The free cell nearest `p` that `p` sees (-1 if none within two pixels).
  int nearestCell(const Eigen::Vector2d& p) const;
  /// The geodesic field from the agent, seeded at the cells it sees.
  void computeField(const Eigen::Vector2d& agent);
  /// The neighbour of `cell` lowest in the field (`cell` itself at a minimum).
  int downhill(int cell) const;
  /// Where a chaser that cannot see the agent heads: the farthest point of its shortest path it sees.
  Eigen::Vector2d waypoint(const Eigen::Vector2d& chaser, const Eigen::Vector2d& agent);

  env::TwoRoomsGeometry g_;
  int size_;
  std::vector<uint8_t> free_;
  std::vector<double> field_;
};

/// The chase tasks of a config: agent and chaser starts drawn up front from the seed.
class ChaseTasks : public env::TaskSuite
{
public:
  ChaseTasks(const env::TwoRoomsGeometry& geometry, const ChaseConfig& config);
  std::string env() const override { return "two_rooms"; }
  int numTasks() const override { return static_cast<int>(tasks_.size()); }
  const env::Task& task(int k) const override { return tasks_.at(static_cast<size_t>(k)); }
  int actionDim() const override { return 2; }
  std::unique_ptr<env::EpisodeBatch> start(int first, int n) const override;
  env::Objective objective() const override { return env::Objective::kAvoid; }
  double successDistance() const override { return cfg_.catch_distance; }
  bool successAtStart() const override { return true; }

private:
  env::TwoRoomsGeometry geometry_;
  ChaseConfig cfg_;
  std::vector<env::Task> tasks_;
};

}  // namespace envs
}  // namespace pldm
