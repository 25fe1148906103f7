#include "pldm/env/robot_sim.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace pldm
{
namespace env
{
CommandResult RobotSimBase::setCommand(const Eigen::Vector2d& command, double now_s)
{
  CommandResult r;
  if (!std::isfinite(command.x()) || !std::isfinite(command.y()))
  {
    r.message = fmt::format("ignored a non-finite command ({}, {})", command.x(), command.y());
    return r;
  }
  command_ = limitCommand(command, &r);
  r.accepted = true;
  command_time_s_ = now_s;
  has_command_ = true;
  return r;
}

bool RobotSimBase::watchdogActive(double now_s) const
{
  return !has_command_ || now_s - command_time_s_ > commandTimeout();
}

SimStepInfo RobotSimBase::step(double now_s)
{
  SimStepInfo info;
  info.watchdog_stopped = watchdogActive(now_s);
  info.action = advance(command_, info.watchdog_stopped);
  last_action_ = info.action;
  info.step = ++steps_;
  return info;
}

void RobotSimBase::teleport(const Eigen::Vector2d& map_xy)
{
  requirePosition(map_xy);
  placeAt(map_xy);
  // A command given before the jump was meant for another place.
  has_command_ = false;
  command_.setZero();
  last_action_.setZero();
  steps_ = 0;
}

std::vector<uint8_t> RobotSimBase::renderAt(const Eigen::Vector2d& map_xy) const
{
  requirePosition(map_xy);
  std::vector<uint8_t> out(static_cast<size_t>(observationSize()));
  renderPose(map_xy, out.data());
  return out;
}

void RobotSimBase::requirePosition(const Eigen::Vector2d& map_xy) const
{
  const std::string why = checkPosition(map_xy);
  if (!why.empty())
    throw std::invalid_argument(why);
}

}  // namespace env
}  // namespace pldm
