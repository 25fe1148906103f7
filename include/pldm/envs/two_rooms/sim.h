#pragma once
/// @file sim.h
/// One Two-Rooms robot driven by velocity commands in metric units: the ROS-free logic behind the `two_rooms_sim`
/// node (frame conversion, command validation and clamping, the command watchdog, teleport and rendering).
///
/// Frames (REP-103 / REP-105): the map frame is right-handed with x east and y north, in metres, and its origin at
/// the centre of the image's bottom-left pixel. Pixel (col, row) maps to (col * m, (img_size - 1 - row) * m), with
/// m = metres_per_pixel (default 0.1, so the 65 px world is 6.4 m across between the outermost pixel centres).
/// The robot is a holonomic point mass that never rotates, so base_link is axis-aligned with map.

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

/// Outcome of TwoRoomsSim::setCommand.
struct CommandResult
{
  bool accepted = false;  ///< false: non-finite, ignored (the previous command stays, and so does its age)
  bool clamped = false;   ///< the command exceeded the action bound and was scaled down (direction kept)
  std::string message;    ///< why it was rejected or clamped; empty otherwise
};

/// What one step did.
struct SimStepInfo
{
  Eigen::Vector2d action_px{0.0, 0.0};  ///< the displacement commanded for this step (after clamp and watchdog)
  Eigen::Vector2d from_px{0.0, 0.0};    ///< position before the step
  bool watchdog_stopped = false;        ///< no fresh command: the robot was held still
  int64_t step = 0;                     ///< steps done since the last reset or teleport
};

/// A single Two-Rooms robot. Not thread-safe: the caller serialises calls.
class TwoRoomsSim
{
public:
  /// Throws std::invalid_argument on a bad config (including a start position outside free space).
  explicit TwoRoomsSim(const TwoRoomsSimConfig& config);

  /// Sets the commanded map-frame velocity (m/s) received at time `now_s`. Rejects non-finite values and clamps
  /// the norm to the action bound.
  CommandResult setCommand(const Eigen::Vector2d& v_map, double now_s);
  /// Advances one step at time `now_s`, applying the latest command unless it is older than the watchdog timeout
  /// (or there is none), in which case the robot stays still.
  SimStepInfo step(double now_s);
  /// Moves the robot to a map-frame position; the command is cleared. Throws std::invalid_argument (with the
  /// reason) if the position is not finite free space.
  void teleport(const Eigen::Vector2d& map_xy);
  /// Back to the configured start position, with no command.
  void reset();

  Eigen::Vector2d positionPx() const;
  Eigen::Vector2d positionMap() const { return cfg_.frame.toMap(positionPx()); }
  /// The velocity the last step commanded (m/s, map frame).
  Eigen::Vector2d lastVelocity() const { return last_velocity_; }
  bool watchdogActive(double now_s) const;
  int64_t steps() const { return steps_; }
  const TwoRoomsSimConfig& config() const { return cfg_; }
  /// Observation size in bytes (2 x img_size x img_size, channels first).
  int64_t observationSize() const;

  /// The current observation (channels first: agent dot, then walls).
  std::vector<uint8_t> observation() const;
  /// The observation the robot would see at a map-frame position. Throws std::invalid_argument as teleport does.
  std::vector<uint8_t> renderAt(const Eigen::Vector2d& map_xy) const;

private:
  TwoRoomsSimConfig cfg_;
  TwoRoomsEnv env_;
  Eigen::Vector2d command_px_{0.0, 0.0};
  double command_time_s_ = 0.0;
  bool has_command_ = false;
  Eigen::Vector2d last_velocity_{0.0, 0.0};
  int64_t steps_ = 0;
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
