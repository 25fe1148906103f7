#include "pldm/envs/two_rooms/entry.h"

#include "pldm/envs/two_rooms/sim.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pldm
{
namespace envs
{
TwoRoomsMpcEnv::TwoRoomsMpcEnv(const env::TwoRoomsGeometry& geometry, const data::Normalizer& normalizer,
                               const plan::MpcUnits& units)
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

}  // namespace envs
}  // namespace pldm
