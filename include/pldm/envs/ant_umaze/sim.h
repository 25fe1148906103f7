#pragma once
/// @file sim.h
/// The Ant as a simulated robot stepped in real time by effort commands (the `ant_umaze_sim` node's core, ROS-free):
/// command validation (length, finiteness, the [-1, 1] range), the command watchdog, reset and teleport with the
/// maze's position check, and the robot's state as a ROS robot reports it (joint states, the torso's pose and
/// velocity). The map frame is the maze's frame (metres, z up). docs/envs/ant_umaze.md#ros.

#include "pldm/envs/ant_umaze/env.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <string>
#include <vector>

namespace pldm
{
namespace env
{
struct AntSimConfig
{
  double rate_hz = 10.0;                 ///< the ant's control rate (5 physics steps of 0.02 s)
  double command_timeout_s = 0.5;        ///< no command for this long: the watchdog relaxes the motors (zero effort)
  Eigen::Vector2d start{0.0, 0.0};       ///< where reset() puts the torso (task A's start cell, (1, 1))
  uint64_t seed = 0;                     ///< the base resets' stream
  std::vector<std::string> maze = AntMaze::uMaze().text();
};

struct AntCommandResult
{
  bool accepted = false;  ///< false: ignored (wrong length or a non-finite value); the previous command stays
  bool clamped = false;   ///< a value outside [-1, 1] was clipped to it
  std::string message;    ///< why it was ignored or clipped; empty otherwise
};

struct AntStepInfo
{
  bool watchdog_stopped = false;        ///< no fresh command: zero effort this step
  std::array<double, kAntNu> applied{};  ///< the efforts this step applied, actuator order
  int64_t step = 0;                     ///< steps since the ant was last placed
};

class AntSim
{
public:
  explicit AntSim(const AntSimConfig& cfg);

  double rateHz() const { return cfg_.rate_hz; }
  double commandTimeout() const { return cfg_.command_timeout_s; }
  /// Sets the command received at `now_s`: 8 efforts in actuator order (model.h).
  AntCommandResult setCommand(const std::vector<double>& efforts, double now_s);
  /// One 10 Hz step with the latest command, or zero effort when the watchdog is engaged.
  AntStepInfo step(double now_s);
  bool watchdogActive(double now_s) const;
  /// A base reset (OGBench's, from the sim's stream) at the start position; no command.
  void reset();
  /// A base reset at map position (x, y); throws std::invalid_argument unless it lies in a free cell at least
  /// 0.5 m from every wall.
  void teleport(const Eigen::Vector2d& xy);
  /// Empty if the torso may be placed at (x, y), else why not.
  std::string checkPosition(const Eigen::Vector2d& xy) const;

  /// The 29-d state: qpos then qvel (model.h).
  const double* state() const { return env_.states().row(0).data(); }
  Eigen::Vector3d position() const;
  Eigen::Quaterniond orientation() const;
  /// The torso's linear velocity in the world (map) frame, and its angular velocity in the body frame, as MuJoCo's
  /// free joint reports them.
  Eigen::Vector3d linearVelocityWorld() const;
  Eigen::Vector3d angularVelocityBody() const;
  /// Joint angles and velocities in kAntJointNames order; the efforts last applied, mapped to that order.
  std::array<double, kAntNu> jointPositions() const;
  std::array<double, kAntNu> jointVelocities() const;
  std::array<double, kAntNu> jointEfforts() const;
  bool healthy() const { return env_.healthy(0); }
  const AntMaze& maze() const { return env_.maze(); }
  int64_t steps() const { return steps_; }
  std::string describe() const;

private:
  void place(const Eigen::Vector2d& xy);

  AntSimConfig cfg_;
  AntUMazeEnv env_;
  BatchMatrix command_, applied_;
  double command_time_s_ = 0.0;
  bool has_command_ = false;
  int64_t steps_ = 0;
};

}  // namespace env
}  // namespace pldm
