#include "pldm/envs/point_maze/entry.h"

#include "pldm/envs/point_maze/layout.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pldm
{
namespace envs
{
PointMazeMpcEnv::PointMazeMpcEnv(int image_size, double success_distance)
  : image_size_(image_size), success_distance_(success_distance)
{
  if (image_size < 1 || !std::isfinite(success_distance) || success_distance <= 0.0)
    throw std::invalid_argument(fmt::format("maze image size {} and success distance {} must be positive",
                                            image_size, success_distance));
}

Eigen::Vector2d PointMazeMpcEnv::mapToEnv(const Eigen::Vector2d& m) const
{
  return m - Eigen::Vector2d(env::kBodyOffset, env::kBodyOffset);
}

Eigen::Vector2d PointMazeMpcEnv::envToMap(const Eigen::Vector2d& q) const
{
  return q + Eigen::Vector2d(env::kBodyOffset, env::kBodyOffset);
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
  return {{"image_size", image_size_}, {"success_distance", success_distance_}, {"map_minus_qpos", env::kBodyOffset}};
}

}  // namespace envs
}  // namespace pldm
