#include "pldm/plan/mpc_env.h"

#include "pldm/env/two_rooms_sim.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pldm
{
namespace plan
{
namespace
{
// d4rl's body offset (maze_layout.h kBodyOffset); repeated here so pldm_learning needs no maze headers.
constexpr double kMazeBodyOffset = 1.2;
}  // namespace

TwoRoomsMpcEnv::TwoRoomsMpcEnv(const env::TwoRoomsGeometry& geometry, const data::Normalizer& normalizer,
                               const MpcUnits& units)
  : geometry_(geometry), normalizer_(normalizer), units_(units)
{
  if (!std::isfinite(units.metres_per_pixel) || units.metres_per_pixel <= 0.0 || !std::isfinite(units.sim_rate) ||
      units.sim_rate <= 0.0)
    throw std::invalid_argument(fmt::format("metres_per_pixel ({}) and sim_rate ({}) must be positive numbers",
                                            units.metres_per_pixel, units.sim_rate));
}

Eigen::Vector2d TwoRoomsMpcEnv::mapToEnv(const Eigen::Vector2d& m) const
{
  return env::TwoRoomsFrame{geometry_, units_.metres_per_pixel}.toPixel(m);
}

Eigen::Vector2d TwoRoomsMpcEnv::envToMap(const Eigen::Vector2d& p) const
{
  return env::TwoRoomsFrame{geometry_, units_.metres_per_pixel}.toMap(p);
}

double TwoRoomsMpcEnv::defaultGoalTolerance() const
{
  return std::sqrt(2.0) * units_.metres_per_pixel;  // the evaluation's sqrt(2) px
}

std::string TwoRoomsMpcEnv::checkPosition(const Eigen::Vector2d& m) const
{
  return env::TwoRoomsFrame{geometry_, units_.metres_per_pixel}.checkPosition(m);
}

std::vector<double> TwoRoomsMpcEnv::actionToCommand(const std::vector<double>& a) const
{
  const Eigen::Vector2d v =
      env::TwoRoomsFrame{geometry_, units_.metres_per_pixel}.actionToVelocity({a.at(0), a.at(1)}, 1.0 / units_.sim_rate);
  return {v.x(), v.y()};
}

std::string TwoRoomsMpcEnv::checkTarget(const std::vector<uint8_t>& obs) const
{
  const size_t plane = static_cast<size_t>(geometry_.img_size) * geometry_.img_size;
  if (obs.size() < plane || *std::max_element(obs.begin(), obs.begin() + static_cast<std::ptrdiff_t>(plane)) == 0)
    return "the target observation's agent channel (channel 0) is empty: there is no robot to reach";
  return "";
}

std::vector<uint8_t> TwoRoomsMpcEnv::sampleObservation() const
{
  std::vector<uint8_t> obs(static_cast<size_t>(observationSize()));
  env::renderObservation(geometry_, {16.0, 32.0}, obs.data());
  return obs;
}

void TwoRoomsMpcEnv::modelInput(const uint8_t* obs, float* out) const
{
  normalizer_.normalizeObservation(obs, 2, static_cast<int64_t>(geometry_.img_size) * geometry_.img_size, out);
}

nlohmann::json TwoRoomsMpcEnv::summary() const
{
  return {{"geometry", geometry_.toJson()}, {"metres_per_pixel", units_.metres_per_pixel}};
}

PointMazeMpcEnv::PointMazeMpcEnv(int image_size, double success_distance)
  : image_size_(image_size), success_distance_(success_distance)
{
  if (image_size < 1 || !std::isfinite(success_distance) || success_distance <= 0.0)
    throw std::invalid_argument(fmt::format("maze image size {} and success distance {} must be positive",
                                            image_size, success_distance));
}

Eigen::Vector2d PointMazeMpcEnv::mapToEnv(const Eigen::Vector2d& m) const
{
  return m - Eigen::Vector2d(kMazeBodyOffset, kMazeBodyOffset);
}

Eigen::Vector2d PointMazeMpcEnv::envToMap(const Eigen::Vector2d& q) const
{
  return q + Eigen::Vector2d(kMazeBodyOffset, kMazeBodyOffset);
}

std::string PointMazeMpcEnv::checkPosition(const Eigen::Vector2d& m) const
{
  if (!std::isfinite(m.x()) || !std::isfinite(m.y()))
    return fmt::format("position ({}, {}) is not finite", m.x(), m.y());
  // The interior cells i, j = 1..4 span map [1.5, 5.5]; the border cells are always walls.
  if (m.x() <= 1.5 || m.x() >= 5.5 || m.y() <= 1.5 || m.y() >= 5.5)
    return fmt::format("position ({:.3f}, {:.3f}) m is outside the maze interior (map x, y in (1.5, 5.5) m)", m.x(),
                       m.y());
  return "";
}

std::vector<double> PointMazeMpcEnv::actionToCommand(const std::vector<double>& a) const
{
  // The planner bounds the action norm by 1; the clip is what d4rl (and the simulator) would do anyway.
  return {std::clamp(a.at(0), -1.0, 1.0), std::clamp(a.at(1), -1.0, 1.0)};
}

std::string PointMazeMpcEnv::checkTarget(const std::vector<uint8_t>& obs) const
{
  if (!obs.empty() && std::all_of(obs.begin(), obs.end(), [&](uint8_t v) { return v == obs.front(); }))
    return "the target observation is a uniform image: there is no maze in it";
  return "";
}

std::vector<uint8_t> PointMazeMpcEnv::sampleObservation() const
{
  // A mid-grey frame with a brighter square: any 3 x S x S image exercises the encoder.
  std::vector<uint8_t> obs(static_cast<size_t>(observationSize()), 100);
  for (int c = 0; c < 3; ++c)
    for (int y = image_size_ / 4; y < image_size_ / 2; ++y)
      for (int x = image_size_ / 4; x < image_size_ / 2; ++x)
        obs[static_cast<size_t>((c * image_size_ + y) * image_size_ + x)] = 200;
  return obs;
}

void PointMazeMpcEnv::modelInput(const uint8_t* obs, float* out) const
{
  // Raw pixel values: the maze's identity normaliser (the fast model scales by 1/255 inside).
  std::transform(obs, obs + observationSize(), out, [](uint8_t v) { return static_cast<float>(v); });
}

nlohmann::json PointMazeMpcEnv::summary() const
{
  return {{"image_size", image_size_}, {"success_distance", success_distance_}, {"map_minus_qpos", kMazeBodyOffset}};
}

std::shared_ptr<const MpcEnv> makeMpcEnv(const std::string& env, const nlohmann::json& config,
                                         const data::Normalizer& normalizer, int input_channels, int image_size,
                                         int action_dim, int proprio_dim, const MpcUnits& units)
{
  std::shared_ptr<const MpcEnv> e;
  if (env == "two_rooms")
  {
    const auto g = config.contains("geometry") ? env::TwoRoomsGeometry::fromJson(config.at("geometry"))
                                               : env::TwoRoomsGeometry();
    e = std::make_shared<TwoRoomsMpcEnv>(g, normalizer, units);
  }
  else if (env == "point_maze")
  {
    if (!config.contains("maze") || !config.at("maze").contains("physics"))
      throw std::runtime_error("a point_maze checkpoint without config.maze.physics");
    const auto& phys = config.at("maze").at("physics");
    const int out = config.at("maze").contains("camera") ? config.at("maze").at("camera").value("out", 64) : 64;
    e = std::make_shared<PointMazeMpcEnv>(out, phys.value("success_distance", 0.5));
  }
  else
    throw std::runtime_error(fmt::format("a checkpoint for env `{}`; the controller runs two_rooms and point_maze", env));
  if (input_channels != e->channels() || image_size != e->imageSize() || action_dim != e->actionDim() ||
      proprio_dim != e->proprioDim())
    throw std::runtime_error(fmt::format("model takes {}x{}x{} observations, {} proprio inputs and {}-d actions; {} "
                                         "needs {}x{}x{}, {} and {}-d", input_channels, image_size, image_size,
                                         proprio_dim, action_dim, env, e->channels(), e->imageSize(), e->imageSize(),
                                         e->proprioDim(), e->actionDim()));
  return e;
}

}  // namespace plan
}  // namespace pldm
