#pragma once
/// @file tasks.h
/// Diverse PointMaze evaluation tasks: planning trials (trials.h), each on its own layout, started at rest;
/// success is ||qpos - goal|| below the physics' success distance after an agent step (d4rl's test). Actions are
/// clipped per component to [-1, 1] before stepping, as d4rl does.

#include "pldm/envs/point_maze/layout.h"
#include "pldm/envs/point_maze/render.h"
#include "pldm/envs/point_maze/env.h"
#include "pldm/env/task_suite.h"

#include <vector>

namespace pldm
{
namespace envs
{
/// A trial as an evaluation task (its layout and distances go into the task's info).
env::Task mazeTask(const env::MazeTrial& trial);

class PointMazeTasks : public env::TaskSuite
{
public:
  PointMazeTasks(std::vector<env::MazeTrial> trials, const env::PointMazePhysics& physics,
                 const env::MazeCameraConfig& camera);
  std::string env() const override { return "point_maze"; }
  int numTasks() const override { return static_cast<int>(tasks_.size()); }
  const env::Task& task(int k) const override { return tasks_.at(static_cast<size_t>(k)); }
  int actionDim() const override { return 2; }
  std::unique_ptr<env::EpisodeBatch> start(int first, int n) const override;
  double successDistance() const override { return physics_.success_distance; }
  bool successAtStart() const override { return false; }
  const std::vector<env::MazeTrial>& trials() const { return trials_; }
  const env::PointMazePhysics& physics() const { return physics_; }

private:
  std::vector<env::MazeTrial> trials_;
  std::vector<env::Task> tasks_;
  env::PointMazePhysics physics_;
  env::MazeCameraConfig camera_;
};

}  // namespace envs
}  // namespace pldm
