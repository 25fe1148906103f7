#pragma once
/// @file sim.h
/// One PointMaze agent driven by actuator commands in real time: the ROS-free logic behind the `point_maze_sim`
/// node (layout loading, frame conversion, command clipping, the watchdog's brake, teleport and rendering; the
/// command validation and watchdog are RobotSimBase's, pldm/env/robot_sim.h). Lives in `pldm_mujoco` (it steps
/// PointMazeEnv).
///
/// Map frame: MuJoCo's world frame, in metres (x along the layout's row index i, y along its column index j; the
/// image shows +x to the right and +y up, so it is right-handed with z up as REP-103 wants). The agent's map position
/// is qpos + kBodyOffset (1.2, d4rl's body offset, see layout.h), so cell (i, j) is centred at map (i + 1, j + 1)
/// and the 6 x 6 grid spans map [0.5, 6.5]^2. Velocities are qvel, in m/s, in the same axes.
///
/// Command: the d4rl action, the two motor controls in [-1, 1] (gear 100 on the 4.19 kg point: one unit is about
/// 23.9 m/s^2 before damping). Each simulator step is one agent step: action_repeat (4) physics steps of 0.01 s.

#include "pldm/env/robot_sim.h"
#include "pldm/envs/point_maze/env.h"

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace pldm
{
namespace env
{
/// qpos -> map-frame metres.
Eigen::Vector2d mazeQposToMap(const Eigen::Vector2d& qpos);
/// Map-frame metres -> qpos.
Eigen::Vector2d mazeMapToQpos(const Eigen::Vector2d& map_xy);
/// Empty if the agent (a disc of `radius`) fits at map position `map_xy` inside open cells of `layout`; otherwise
/// the reason, in words (not finite, outside the grid, in a wall cell, or overlapping one).
std::string checkMazePosition(const MazeLayout& layout, const Eigen::Vector2d& map_xy, double radius);

/// The layout `index` of a shipped layout set: `dir`/`set`.yaml (e.g. set = "eval_40" in config/point_maze/layouts).
/// Throws std::invalid_argument naming the set (and the available ones) or the valid index range.
MazeLayout shippedLayout(const std::string& dir, const std::string& set, int index);

/// Settings of the simulated agent.
struct PointMazeSimConfig
{
  MazeLayout layout = MazeLayout::parse("OOOO/#O#O/#O#O/OOOO");  ///< eval_40 #4 by default
  PointMazePhysics physics;
  MazeCameraConfig camera;
  MazeRenderBackend backend = MazeRenderBackend::kFast;
  double rate_hz = 25.0;          ///< agent steps per second; 25 is real time (4 x 0.01 s of physics per step)
  double command_timeout_s = 0.5; ///< watchdog: with no command for this long the agent is braked to rest
  /// Reset position in the map frame; NaN = the centre of the layout's first open cell (row-major).
  Eigen::Vector2d start{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};

  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

/// A single PointMaze agent: a RobotSim whose command is the two actuator controls. Not thread-safe: the caller
/// serialises calls.
class PointMazeSim : public RobotSimBase
{
public:
  /// Throws std::invalid_argument on a bad config (including a start position that is not free space).
  explicit PointMazeSim(const PointMazeSimConfig& config);

  // RobotSim. setCommand (from RobotSimBase) clips each control to [-1, 1]; step applies the latest one, or, with
  // the watchdog engaged, brakes instead: control = clip(-qvel, -1, 1), which removes about 0.95 m/s per step, so
  // the agent comes to rest in a few steps rather than coasting for seconds on damping alone. teleport places the
  // agent at rest where it fits (not closer than its radius to a wall).
  double rateHz() const override { return cfg_.rate_hz; }
  double commandTimeout() const override { return cfg_.command_timeout_s; }
  /// Back to the start position (the configured one if it is free in the current layout, else the centre of the
  /// first open cell), at rest, with no command.
  void reset() override;
  Eigen::Vector2d positionMap() const override;
  /// qvel (velocity()).
  Eigen::Vector2d lastVelocity() const override { return velocity(); }
  /// The controls the last step applied (lastAction()).
  Eigen::Vector2d appliedCommand() const override { return lastAction(); }
  /// 3 x side x side, channels first (RGB).
  ObservationSpec observationSpec() const override { return env_->observationSpec(); }
  /// The current observation (CHW RGB, what the model sees).
  std::vector<uint8_t> observation() const override;
  /// qpos and qvel (PointMazeEnv's state).
  std::vector<double> state() const override;
  std::string describe() const override;

  /// Replaces the layout and resets (to the configured start if the agent fits there in the new layout, else to
  /// the centre of its first open cell).
  void loadLayout(const MazeLayout& layout);

  const MazeLayout& layout() const { return env_->layout(0); }
  /// qvel, m/s in the map axes.
  Eigen::Vector2d velocity() const;
  const PointMazeSimConfig& config() const { return cfg_; }
  /// Observation side (px).
  int imageSize() const { return cfg_.camera.out; }
  /// Distance (m) from the agent to a map-frame point.
  double distanceTo(const Eigen::Vector2d& map_xy) const { return (positionMap() - map_xy).norm(); }

protected:
  Eigen::Vector2d limitCommand(const Eigen::Vector2d& control, CommandResult* result) const override;
  Eigen::Vector2d advance(const Eigen::Vector2d& control, bool watchdog_stopped) override;
  std::string checkPosition(const Eigen::Vector2d& map_xy) const override;
  void placeAt(const Eigen::Vector2d& map_xy) override;
  void renderPose(const Eigen::Vector2d& map_xy, uint8_t* out) const override;

private:
  Eigen::Vector2d startFor(const MazeLayout& layout) const;

  PointMazeSimConfig cfg_;
  std::unique_ptr<PointMazeEnv> env_;
};

}  // namespace env
}  // namespace pldm
