#pragma once
/// @file robot_sim.h
/// One simulated planar robot stepped in real time by commands: what a generic simulator node needs of it
/// (`RobotSim`), and the command bookkeeping every such robot shares (`RobotSimBase`: validation, the action bound,
/// the command watchdog, teleport and render-at-a-pose checks). ROS-free; the ROS side is src/ros/sim_node_base.h.
///
/// Positions are map-frame metres (REP-103: right-handed, z up); each robot documents its own map frame and what a
/// command means (Two-Rooms: a velocity in m/s, PointMaze: two actuator controls).

#include "pldm/env/env.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace pldm
{
namespace env
{
/// Outcome of RobotSim::setCommand.
struct CommandResult
{
  bool accepted = false;  ///< false: non-finite, ignored (the previous command stays, and so does its age)
  /// The command exceeded the action bound and was limited to it, as the robot limits (Two-Rooms scales the norm
  /// down keeping the direction; PointMaze clips each component to [-1, 1]).
  bool clamped = false;
  std::string message;  ///< why it was rejected or clamped; empty otherwise
};

/// What one step did.
struct SimStepInfo
{
  /// The environment action this step applied, after the bound and the watchdog, in the environment's own units
  /// (Two-Rooms: a displacement in px; PointMaze: the controls).
  Eigen::Vector2d action{0.0, 0.0};
  /// No fresh command: the watchdog stopped the robot its own way (Two-Rooms holds it still, PointMaze brakes).
  bool watchdog_stopped = false;
  int64_t step = 0;  ///< steps done since the robot was last placed (reset, teleport, layout load)
};

/// One simulated planar robot as a simulator node drives it: commands in, one step per timer tick, the state and
/// observation out, teleport and render-at-a-pose for services. Not thread-safe: the caller serialises calls.
class RobotSim
{
public:
  virtual ~RobotSim() = default;

  /// Steps per second the robot is meant to be stepped at.
  virtual double rateHz() const = 0;
  /// Seconds without a command after which the watchdog stops the robot.
  virtual double commandTimeout() const = 0;

  /// Sets the command received at time `now_s` (in the robot's command units, map axes). Rejects non-finite
  /// values (the previous command stays) and limits the command to the action bound.
  virtual CommandResult setCommand(const Eigen::Vector2d& command, double now_s) = 0;
  /// Advances one step at time `now_s` with the latest command, unless there is none or it is older than
  /// commandTimeout(): then the watchdog stops the robot.
  virtual SimStepInfo step(double now_s) = 0;
  /// Moves the robot to a map-frame position at rest; the command is cleared. Throws std::invalid_argument with
  /// the reason if the robot may not be there.
  virtual void teleport(const Eigen::Vector2d& map_xy) = 0;
  /// Back to the start position, at rest, with no command.
  virtual void reset() = 0;

  /// Map-frame position (m).
  virtual Eigen::Vector2d positionMap() const = 0;
  /// Map-frame velocity (m/s) as of the last step: what odometry reports.
  virtual Eigen::Vector2d lastVelocity() const = 0;
  /// The command the last step applied (after the bound and the watchdog), in setCommand's units.
  virtual Eigen::Vector2d appliedCommand() const = 0;

  /// Shape of one observation: a square channels-first uint8 image.
  virtual ObservationSpec observationSpec() const = 0;
  /// The current observation, observationSpec().size() bytes, channels first.
  virtual std::vector<uint8_t> observation() const = 0;
  /// The robot's true simulator state (empty where the environment exposes none).
  virtual std::vector<double> state() const { return {}; }
  /// The observation the robot would give at a map-frame position (at rest), without moving it. Throws
  /// std::invalid_argument as teleport does.
  virtual std::vector<uint8_t> renderAt(const Eigen::Vector2d& map_xy) const = 0;

  /// One line for a startup log: the world, the rate, the bounds, the watchdog.
  virtual std::string describe() const = 0;

  /// Observation size in bytes.
  int64_t observationSize() const { return observationSpec().size(); }
};

/// The part of a RobotSim that does not depend on the physics: command validation and bookkeeping, the watchdog,
/// the step count, and the position check in front of teleport and renderAt. A robot supplies its action bound,
/// its physics step, its position check, placement and rendering through the protected hooks.
class RobotSimBase : public RobotSim
{
public:
  CommandResult setCommand(const Eigen::Vector2d& command, double now_s) override;
  SimStepInfo step(double now_s) override;
  void teleport(const Eigen::Vector2d& map_xy) override;
  std::vector<uint8_t> renderAt(const Eigen::Vector2d& map_xy) const override;

  /// True if a step at `now_s` would be stopped by the watchdog (no command yet, or one older than the timeout).
  bool watchdogActive(double now_s) const;
  /// Steps done since the robot was last placed.
  int64_t steps() const { return steps_; }
  /// The environment action the last step applied (SimStepInfo::action).
  Eigen::Vector2d lastAction() const { return last_action_; }

protected:
  /// The environment action for a finite `command`, limited to the action bound; sets `result->clamped` and
  /// `result->message` when it had to limit.
  virtual Eigen::Vector2d limitCommand(const Eigen::Vector2d& command, CommandResult* result) const = 0;
  /// One physics step with the environment action `action`, or, when `watchdog_stopped`, stopping the robot the
  /// robot's own way instead. Returns the action it applied.
  virtual Eigen::Vector2d advance(const Eigen::Vector2d& action, bool watchdog_stopped) = 0;
  /// Empty if the robot may be at map position `map_xy`; otherwise why not, in words.
  virtual std::string checkPosition(const Eigen::Vector2d& map_xy) const = 0;
  /// Puts the robot at rest at a position checkPosition accepted.
  virtual void placeAt(const Eigen::Vector2d& map_xy) = 0;
  /// Renders the observation at a position checkPosition accepted into `out` (observationSize() bytes).
  virtual void renderPose(const Eigen::Vector2d& map_xy, uint8_t* out) const = 0;

private:
  /// Throws std::invalid_argument with checkPosition's reason if `map_xy` is refused.
  void requirePosition(const Eigen::Vector2d& map_xy) const;

  Eigen::Vector2d command_{0.0, 0.0};  ///< the latest command as an environment action, already bounded
  double command_time_s_ = 0.0;
  bool has_command_ = false;
  Eigen::Vector2d last_action_{0.0, 0.0};
  int64_t steps_ = 0;
};

}  // namespace env
}  // namespace pldm
