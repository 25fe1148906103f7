#pragma once
/// @file mpc_env.h
/// The environment-specific part of the MPC controller, one small class per environment: what an observation is,
/// how it becomes the model's input, which units positions and actions have, and what command a planned action
/// becomes. Each environment implements it in its own folder (envs/<name>/) and hands it out through the registry
/// (envs/registry.h), so neither the controller, the agents nor the `pldm_controller` node branch on the environment.
/// Torch-free (adapters include it).
///
/// Positions: the controller works in the environment's own units (Two-Rooms pixels with y down, maze qpos); the
/// map frame is metres (REP-103). Commands: Two-Rooms plans displacements per step and commands a velocity (m/s);
/// the maze plans actuator controls in [-1, 1] and commands them as they are; the Ant commands its 8 motor efforts.


#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pldm
{
namespace plan
{
/// What the robot's command means.
enum class CommandKind
{
  kVelocity,      ///< geometry_msgs/Twist linear x, y in m/s (map axes)
  kAcceleration,  ///< geometry_msgs/Accel linear x, y: the actuator controls in [-1, 1] (map axes)
  kEffort,        ///< std_msgs/Float64MultiArray: one effort per actuator in [-1, 1] (the Ant's 8 motors)
};

/// A legged or articulated robot's state as a robot reports it (odometry and joint states), from which a state
/// environment builds its model's observation. Pose and velocities of the base in the map frame; the twist in the
/// base frame (REP-105).
struct RobotState
{
  std::array<double, 3> position{};
  std::array<double, 4> orientation{1.0, 0.0, 0.0, 0.0};  ///< w, x, y, z
  std::array<double, 3> linear_velocity_body{}, angular_velocity_body{};
  std::vector<std::string> joint_names;
  std::vector<double> joint_positions, joint_velocities;
};

/// Scales the Two-Rooms controller needs from the robot's side (the maze has fixed units).
struct MpcUnits
{
  double metres_per_pixel = 0.1;  ///< Two-Rooms map scale (must equal the simulator's)
  double sim_rate = 10.0;         ///< Two-Rooms simulator steps per second: px per step -> m/s
};

/// One environment's conventions for the controller. Immutable once built.
class MpcEnv
{
public:
  virtual ~MpcEnv() = default;
  /// The checkpoint's `env` ("two_rooms", "point_maze").
  virtual std::string name() const = 0;
  /// Observation channels and side (channels first, uint8).
  virtual int channels() const = 0;
  virtual int imageSize() const = 0;
  int64_t observationSize() const { return static_cast<int64_t>(channels()) * imageSize() * imageSize(); }
  /// Proprioceptive inputs the model takes beside the image (the maze: the velocity, 2), 0 if none.
  virtual int proprioDim() const { return 0; }
  virtual CommandKind commandKind() const = 0;
  /// Map metres -> environment position units, and back.
  virtual Eigen::Vector2d mapToEnv(const Eigen::Vector2d& map_xy) const = 0;
  virtual Eigen::Vector2d envToMap(const Eigen::Vector2d& env_xy) const = 0;
  /// Metres per environment position unit (for distances).
  virtual double metresPerUnit() const = 0;
  /// The goal tolerance (m) when none is configured: the environment's success distance.
  virtual double defaultGoalTolerance() const = 0;
  /// Empty if a target at this map position is acceptable as far as the controller can tell, else why not.
  virtual std::string checkPosition(const Eigen::Vector2d& map_xy) const = 0;
  /// Components of one action (the model's action_dim).
  virtual int actionDim() const = 0;
  /// A planned action (actionDim() components, environment units) -> the command to publish (see CommandKind).
  virtual std::vector<double> actionToCommand(const std::vector<double>& action) const = 0;
  /// Empty if `obs` (observationSize() bytes) can be a target, else why not (e.g. no robot in it).
  virtual std::string checkTarget(const std::vector<uint8_t>& obs) const = 0;
  /// An observation the model must encode to finite latents (the load-time dry run).
  virtual std::vector<uint8_t> sampleObservation() const = 0;
  /// True when an observation is a state vector alone (proprioDim() floats, no image): the model encodes it as its
  /// observation input (e.g. the Ant's 29-d state).
  virtual bool stateObservation() const { return false; }
  /// A state environment's observation (proprioDim() floats) from a robot's reported state; empty on success, else
  /// why not (a joint missing, a non-finite value). The default: not a state environment.
  virtual std::string stateFromRobot(const RobotState& robot, std::vector<float>* state) const;
  /// A state environment's goal for a position alone (set_goal with a pose): the robot at rest there, in its
  /// standing posture. Empty for an image environment, whose goal is an image.
  virtual std::vector<float> restingState(const Eigen::Vector2d& env_xy) const { return {}; }
  /// Empty if a model of this input, proprio and action size can run here, else why not. The default compares them
  /// with channels(), imageSize(), proprioDim() and actionDim().
  virtual std::string checkModel(int input_channels, int image_size, int action_dim, int proprio_dim) const;
  /// Whether a batch of model inputs is encoded in channels-last memory format (faster CPU convolutions).
  virtual bool channelsLast() const { return false; }
  /// Fills the model's image input (observationSize() floats) from a channels-first uint8 observation.
  virtual void modelInput(const uint8_t* obs, float* out) const = 0;
  /// What to put in the checkpoint summary about the environment (geometry, layout conventions).
  virtual nlohmann::json summary() const = 0;
};

}  // namespace plan
}  // namespace pldm
