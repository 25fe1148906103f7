// The Ant's controller conventions (entry.h).

#include "pldm/envs/ant_umaze/entry.h"

#include "pldm/envs/ant_umaze/env.h"

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>

namespace pldm
{
namespace envs
{
AntMpcEnv::AntMpcEnv(env::AntMaze maze) : maze_(std::move(maze))
{
  // An open floor, so that the settling steps touch no wall wherever the maze is.
  env::AntUMazeEnv e(env::AntMaze::fromRows({"#####", "#...#", "#...#", "#...#", "#####"}), 1, 0);
  env::BatchMatrix s = env::BatchMatrix::Zero(1, env::kAntStateDim);
  for (int k = 0; k < env::kAntNq; ++k)
    s(0, k) = e.model().model()->qpos0[k];
  s(0, 0) = s(0, 1) = 4.0;
  e.reset(s);
  const env::BatchMatrix zero = env::BatchMatrix::Zero(1, env::kAntNu);
  for (int t = 0; t < 20; ++t)
    e.step(zero);
  resting_.assign(e.states().row(0).data(), e.states().row(0).data() + env::kAntStateDim);
  std::fill(resting_.begin() + env::kAntNq, resting_.end(), 0.0);
}

double AntMpcEnv::defaultGoalTolerance() const
{
  return env::kAntSuccessDistance;
}

std::string AntMpcEnv::checkPosition(const Eigen::Vector2d& p) const
{
  if (!std::isfinite(p.x()) || !std::isfinite(p.y()))
    return "the position is not finite";
  const auto [i, j] = env::AntMaze::cellOf(p.x(), p.y());
  if (i < 0 || j < 0 || i >= maze_.rows() || j >= maze_.cols())
    return fmt::format("({:.2f}, {:.2f}) m is outside the maze", p.x(), p.y());
  if (maze_.isWall(i, j))
    return fmt::format("({:.2f}, {:.2f}) m is in a wall (cell {}, {})", p.x(), p.y(), i, j);
  return "";
}

std::vector<double> AntMpcEnv::actionToCommand(const std::vector<double>& action) const
{
  std::vector<double> c(action.size());
  std::transform(action.begin(), action.end(), c.begin(), [](double v) { return std::clamp(v, -1.0, 1.0); });
  return c;
}

std::string AntMpcEnv::checkModel(int, int, int action_dim, int proprio_dim) const
{
  if (action_dim == env::kAntNu && proprio_dim == env::kAntStateDim - 2)
    return "";
  return fmt::format("model takes {} proprio dims and {}-d actions; ant_umaze needs ant_mlp's 27 (the state but x, "
                     "y) and 8", proprio_dim, action_dim);
}

std::string AntMpcEnv::stateFromRobot(const plan::RobotState& r, std::vector<float>* state) const
{
  state->assign(env::kAntStateDim, 0.0f);
  const Eigen::Quaterniond q(r.orientation[0], r.orientation[1], r.orientation[2], r.orientation[3]);
  if (!std::isfinite(q.norm()) || q.norm() < 1e-9)
    return "the base orientation is not a rotation";
  const Eigen::Vector3d v_body(r.linear_velocity_body[0], r.linear_velocity_body[1], r.linear_velocity_body[2]);
  const Eigen::Vector3d v_world = q.normalized() * v_body;
  for (int k = 0; k < 3; ++k)
  {
    (*state)[static_cast<size_t>(k)] = static_cast<float>(r.position[static_cast<size_t>(k)]);
    (*state)[static_cast<size_t>(env::kAntNq + k)] = static_cast<float>(v_world[k]);
    (*state)[static_cast<size_t>(env::kAntNq + 3 + k)] = static_cast<float>(r.angular_velocity_body[static_cast<size_t>(k)]);
  }
  for (int k = 0; k < 4; ++k)
    (*state)[static_cast<size_t>(3 + k)] = static_cast<float>(r.orientation[static_cast<size_t>(k)]);
  if (r.joint_positions.size() != r.joint_names.size() || r.joint_velocities.size() != r.joint_names.size())
    return fmt::format("joint states of {} names, {} positions and {} velocities", r.joint_names.size(),
                       r.joint_positions.size(), r.joint_velocities.size());
  for (int j = 0; j < env::kAntNu; ++j)
  {
    const auto it = std::find(r.joint_names.begin(), r.joint_names.end(), env::kAntJointNames[static_cast<size_t>(j)]);
    if (it == r.joint_names.end())
      return fmt::format("the joint states have no {}", env::kAntJointNames[static_cast<size_t>(j)]);
    const size_t i = static_cast<size_t>(it - r.joint_names.begin());
    (*state)[static_cast<size_t>(7 + j)] = static_cast<float>(r.joint_positions[i]);
    (*state)[static_cast<size_t>(env::kAntNq + 6 + j)] = static_cast<float>(r.joint_velocities[i]);
  }
  for (float v : *state)
    if (!std::isfinite(v))
      return "a non-finite value in the robot's state";
  return "";
}

std::vector<float> AntMpcEnv::restingState(const Eigen::Vector2d& xy) const
{
  std::vector<float> s(resting_.begin(), resting_.end());
  s[0] = static_cast<float>(xy.x());
  s[1] = static_cast<float>(xy.y());
  return s;
}

nlohmann::json AntMpcEnv::summary() const
{
  return {{"maze", maze_.text()}, {"observation", "29-d state"}, {"command", "8 efforts in [-1, 1], actuator order"}};
}

}  // namespace envs
}  // namespace pldm
