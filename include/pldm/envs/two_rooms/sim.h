#pragma once
/// @file sim.h
/// One Two-Rooms robot driven by velocity commands in metric units: the ROS-free logic behind the `two_rooms_sim`
/// node (frame conversion, the action bound, teleport and rendering; the command validation and watchdog are
/// RobotSimBase's, pldm/env/robot_sim.h).
///
/// Frames (REP-103 / REP-105): the map frame is right-handed with x east and y north, in metres, and its origin at
/// the centre of the image's bottom-left pixel. Pixel (col, row) maps to (col * m, (img_size - 1 - row) * m), with
/// m = metres_per_pixel (default 0.1, so the 65 px world is 6.4 m across between the outermost pixel centres).
/// The robot is a holonomic point mass that never rotates, so base_link is axis-aligned with map.

#include "pldm/env/robot_sim.h"
#include "pldm/envs/two_rooms/env.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace pldm
{
namespace env
{
/// Conversion between the metric map frame and Two-Rooms pixel coordinates.
struct TwoRoomsFrame
{
  TwoRoomsGeometry geometry;
  double metres_per_pixel = 0.1;

  /// Map-frame metres -> pixel coordinates (x = column, y = row, y down).
  Eigen::Vector2d toPixel(const Eigen::Vector2d& map_xy) const;
  /// Pixel coordinates -> map-frame metres.
  Eigen::Vector2d toMap(const Eigen::Vector2d& px) const;
  /// A map-frame velocity (m/s) held for `dt` seconds -> a displacement in pixels (one environment action).
  Eigen::Vector2d velocityToAction(const Eigen::Vector2d& v_map, double dt) const;
  /// Inverse of velocityToAction.
  Eigen::Vector2d actionToVelocity(const Eigen::Vector2d& a_px, double dt) const;
  /// Empty if `map_xy` is a finite position in free space (inside the border, not in the wall outside the door);
  /// otherwise the reason, in words, with the allowed ranges in metres.
  std::string checkPosition(const Eigen::Vector2d& map_xy) const;
  /// Throws std::invalid_argument if the scale is not a positive finite number or the geometry is inconsistent.
  void validate() const;
};

/// Settings of the simulated robot.
struct TwoRoomsSimConfig
{
  TwoRoomsFrame frame;
  double rate_hz = 10.0;           ///< steps per second; one step applies one action
  double max_step_px = 2.5;        ///< action bound: commands are norm-clamped to this displacement per step
  double command_timeout_s = 0.5;  ///< watchdog: with no command for this long the robot stops
  CollisionModel collision = CollisionModel::kSlide;
  uint64_t seed = 0;
  Eigen::Vector2d start_px{16.0, 32.0};  ///< reset position (pixels); the centre of the left room by default

  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
  /// The speed (m/s) that max_step_px corresponds to at rate_hz.
  double maxSpeed() const { return max_step_px * frame.metres_per_pixel * rate_hz; }
};

/// A single Two-Rooms robot: a RobotSim whose command is a map-frame velocity (m/s). Not thread-safe: the caller
/// serialises calls.
class TwoRoomsSim : public RobotSimBase
{
public:
  /// Throws std::invalid_argument on a bad config (including a start position outside free space).
  explicit TwoRoomsSim(const TwoRoomsSimConfig& config);

  // RobotSim. setCommand (from RobotSimBase) takes a map-frame velocity (m/s), converts it to a displacement of
  // v / rate / metres_per_pixel px and norm-clamps that to max_step_px; step applies it, or, with the watchdog
  // engaged, holds the robot still.
  double rateHz() const override { return cfg_.rate_hz; }
  double commandTimeout() const override { return cfg_.command_timeout_s; }
  /// Back to the configured start position, with no command.
  void reset() override;
  Eigen::Vector2d positionMap() const override { return cfg_.frame.toMap(positionPx()); }
  /// The velocity the last step commanded (m/s, map frame).
  Eigen::Vector2d lastVelocity() const override;
  /// The same as lastVelocity: the command is a velocity.
  Eigen::Vector2d appliedCommand() const override { return lastVelocity(); }
  /// 2 x img_size x img_size, channels first: agent dot, then walls.
  ObservationSpec observationSpec() const override { return env_.observationSpec(); }
  std::vector<uint8_t> observation() const override;
  /// The position in pixels (TwoRoomsEnv's state).
  std::vector<double> state() const override;
  std::string describe() const override;

  Eigen::Vector2d positionPx() const;
  const TwoRoomsSimConfig& config() const { return cfg_; }

protected:
  Eigen::Vector2d limitCommand(const Eigen::Vector2d& v_map, CommandResult* result) const override;
  Eigen::Vector2d advance(const Eigen::Vector2d& action_px, bool watchdog_stopped) override;
  std::string checkPosition(const Eigen::Vector2d& map_xy) const override { return cfg_.frame.checkPosition(map_xy); }
  void placeAt(const Eigen::Vector2d& map_xy) override;
  void renderPose(const Eigen::Vector2d& map_xy, uint8_t* out) const override;

private:
  TwoRoomsSimConfig cfg_;
  TwoRoomsEnv env_;
};

/// Settings of RandomWalkTeleop; the defaults are the good-quality generator's action statistics.
struct RandomWalkConfig
{
  double kappa = 5.0;  ///< Von Mises concentration of the heading increments
  double step_mean = 1.0, step_std = 0.4, step_min = 0.2, step_max = 1.8;  ///< TruncNormal step size, px per step
  int reset_every = 90;  ///< commands between random restarts (0 = never), like the generator's trajectories
  uint64_t seed = 0;

  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

/// A random-walk teleop for recording datasets from the simulator: a persistent heading that turns by
/// VonMises(0, kappa) per command, truncated-normal step sizes, and (optionally) a restart at a uniform random
/// free position every `reset_every` commands (the caller teleports the robot there).
class RandomWalkTeleop
{
public:
  /// `step_rate` is the simulator's step rate: a step of s px becomes s * metres_per_pixel * step_rate m/s.
  RandomWalkTeleop(const TwoRoomsFrame& frame, double step_rate, const RandomWalkConfig& config);
  /// The next command, a map-frame velocity in m/s.
  Eigen::Vector2d nextVelocity();
  /// True when `reset_every` commands were issued since the last restart.
  bool resetDue() const { return cfg_.reset_every > 0 && since_reset_ >= cfg_.reset_every; }
  /// A uniform random free-space position (map frame, metres); also draws a new heading and restarts the count.
  Eigen::Vector2d randomStart();

private:
  TwoRoomsFrame frame_;
  double step_rate_;
  RandomWalkConfig cfg_;
  Rng rng_;
  double heading_ = 0.0;
  int since_reset_ = 0;
};

/// Converts a channels-first observation (C x H x W) to channels-last (H x W x C), e.g. for an 8UC2 image.
std::vector<uint8_t> toChannelsLast(const uint8_t* chw, int channels, int height, int width);
/// Inverse of toChannelsLast.
std::vector<uint8_t> toChannelsFirst(const uint8_t* hwc, int channels, int height, int width);
/// An RGB picture of a 2-channel observation for people (walls grey, agent red), H x W x 3.
std::vector<uint8_t> observationToRgb(const uint8_t* chw, int height, int width);

}  // namespace env
}  // namespace pldm
