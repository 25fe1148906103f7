// The Ant's controller conventions (entry.h).

#include "pldm/envs/ant_umaze/entry.h"

#include "pldm/envs/ant_umaze/env.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace pldm
{
namespace envs
{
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

nlohmann::json AntMpcEnv::summary() const
{
  return {{"maze", maze_.text()}, {"observation", "29-d state"}, {"command", "8 efforts in [-1, 1], actuator order"}};
}

}  // namespace envs
}  // namespace pldm
