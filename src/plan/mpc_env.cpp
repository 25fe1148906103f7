#include "pldm/plan/mpc_env.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pldm
{
namespace plan
{
std::string MpcEnv::stateFromRobot(const RobotState&, std::vector<float>*) const
{
  return name() + " observes images, not a robot's joint state";
}

std::string MpcEnv::checkModel(int input_channels, int image_size, int action_dim, int proprio_dim) const
{
  if (input_channels == channels() && image_size == imageSize() && action_dim == actionDim() &&
      proprio_dim == proprioDim())
    return "";
  return fmt::format("model takes {}x{}x{} observations, {} proprio inputs and {}-d actions; {} needs {}x{}x{}, {} and "
                     "{}-d", input_channels, image_size, image_size, proprio_dim, action_dim, name(), channels(),
                     imageSize(), imageSize(), proprioDim(), actionDim());
}

}  // namespace plan
}  // namespace pldm
