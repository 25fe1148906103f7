#include "pldm/envs/two_rooms/sim.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace pldm
{
namespace env
{
Eigen::Vector2d TwoRoomsFrame::toPixel(const Eigen::Vector2d& m) const
{
  return {m.x() / metres_per_pixel, (geometry.img_size - 1) - m.y() / metres_per_pixel};
}

Eigen::Vector2d TwoRoomsFrame::toMap(const Eigen::Vector2d& px) const
{
  return {px.x() * metres_per_pixel, ((geometry.img_size - 1) - px.y()) * metres_per_pixel};
}

Eigen::Vector2d TwoRoomsFrame::velocityToAction(const Eigen::Vector2d& v, double dt) const
{
  // Image rows grow downward while map y grows north, hence the sign flip.
  return {v.x() * dt / metres_per_pixel, -v.y() * dt / metres_per_pixel};
}

Eigen::Vector2d TwoRoomsFrame::actionToVelocity(const Eigen::Vector2d& a, double dt) const
{
  return {a.x() * metres_per_pixel / dt, -a.y() * metres_per_pixel / dt};
}

std::string TwoRoomsFrame::checkPosition(const Eigen::Vector2d& m) const
{
  if (!std::isfinite(m.x()) || !std::isfinite(m.y()))
    return fmt::format("position ({}, {}) is not finite", m.x(), m.y());
  const Eigen::Vector2d p = toPixel(m);
  const double lo = geometry.borderLow(), hi = geometry.borderHigh();
  if (p.x() <= lo || p.x() >= hi || p.y() <= lo || p.y() >= hi)
  {
    const double a = lo * metres_per_pixel, b = (geometry.img_size - 1 - lo) * metres_per_pixel;
    const double c = (geometry.img_size - 1 - hi) * metres_per_pixel, d = hi * metres_per_pixel;
    return fmt::format("position ({:.3f}, {:.3f}) m is outside the map: x must lie in ({:.3f}, {:.3f}) m and y in "
                       "({:.3f}, {:.3f}) m", m.x(), m.y(), a, d, c, b);
  }
  if (roomOf(geometry, p.x()) == 0 && (p.y() < geometry.doorBottom() || p.y() > geometry.doorTop()))
    return fmt::format("position ({:.3f}, {:.3f}) m is inside the middle wall (x in [{:.3f}, {:.3f}] m, outside the "
                       "door)", m.x(), m.y(), geometry.wallLeft() * metres_per_pixel,
                       geometry.wallRight() * metres_per_pixel);
  return "";
}

void TwoRoomsFrame::validate() const
{
  if (!std::isfinite(metres_per_pixel) || metres_per_pixel <= 0.0)
    throw std::invalid_argument(fmt::format("metres_per_pixel must be a positive number, got {}", metres_per_pixel));
  try
  {
    geometry.validate();
  }
  catch (const std::exception& e)
  {
    throw std::invalid_argument(e.what());
  }
}

void TwoRoomsSimConfig::validate() const
{
  frame.validate();
  auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0)
      throw std::invalid_argument(fmt::format("{} must be a positive number, got {}", name, v));
  };
  positive(rate_hz, "rate");
  positive(max_step_px, "max_step_px");
  positive(command_timeout_s, "command_timeout");
  const std::string why = frame.checkPosition(frame.toMap(start_px));
  if (!why.empty())
    throw std::invalid_argument("start: " + why);
}

TwoRoomsSim::TwoRoomsSim(const TwoRoomsSimConfig& config)
  : cfg_((config.validate(), config)), env_(config.frame.geometry, 1, config.collision, config.seed)
{
  reset();
}

Eigen::Vector2d TwoRoomsSim::limitCommand(const Eigen::Vector2d& v, CommandResult* r) const
{
  const double dt = 1.0 / cfg_.rate_hz;
  Eigen::Vector2d a = cfg_.frame.velocityToAction(v, dt);
  double n = a.norm();
  if (!std::isfinite(n))  // a huge (finite) command overflows: keep its direction, and a length past any bound
  {
    a = cfg_.frame.velocityToAction(v / v.stableNorm(), dt);
    n = std::numeric_limits<double>::infinity();
  }
  if (n > cfg_.max_step_px)
  {
    a *= cfg_.max_step_px / a.norm();
    r->clamped = true;
    r->message = fmt::format("clamped a {:.4g} m/s command to the bound {:.3f} m/s ({} px per step)", v.stableNorm(),
                             cfg_.maxSpeed(), cfg_.max_step_px);
  }
  return a;
}

Eigen::Vector2d TwoRoomsSim::advance(const Eigen::Vector2d& action_px, bool watchdog_stopped)
{
  // Held still: the robot does not take even a zero step.
  if (watchdog_stopped)
    return Eigen::Vector2d::Zero();
  BatchMatrix a(1, 2);
  a << action_px.x(), action_px.y();
  env_.step(a);
  return action_px;
}

void TwoRoomsSim::placeAt(const Eigen::Vector2d& map_xy)
{
  const Eigen::Vector2d p = cfg_.frame.toPixel(map_xy);
  BatchMatrix s(1, 2);
  s << p.x(), p.y();
  env_.reset(s);
}

void TwoRoomsSim::reset()
{
  teleport(cfg_.frame.toMap(cfg_.start_px));
}

Eigen::Vector2d TwoRoomsSim::positionPx() const
{
  return {env_.states()(0, 0), env_.states()(0, 1)};
}

Eigen::Vector2d TwoRoomsSim::lastVelocity() const
{
  return cfg_.frame.actionToVelocity(lastAction(), 1.0 / cfg_.rate_hz);
}

std::vector<uint8_t> TwoRoomsSim::observation() const
{
  std::vector<uint8_t> out(static_cast<size_t>(observationSize()));
  env_.render(out.data());
  return out;
}

std::vector<double> TwoRoomsSim::state() const
{
  const Eigen::Vector2d p = positionPx();
  return {p.x(), p.y()};
}

void TwoRoomsSim::renderPose(const Eigen::Vector2d& map_xy, uint8_t* out) const
{
  renderObservation(cfg_.frame.geometry, cfg_.frame.toPixel(map_xy), out);
}

std::string TwoRoomsSim::describe() const
{
  return fmt::format("{} px world, {:.3f} m/px, {:.1f} Hz, action bound {:.2f} px/step ({:.3f} m/s), watchdog "
                     "{:.2f} s, collision {}", cfg_.frame.geometry.img_size, cfg_.frame.metres_per_pixel,
                     cfg_.rate_hz, cfg_.max_step_px, cfg_.maxSpeed(), cfg_.command_timeout_s,
                     toString(cfg_.collision));
}

void RandomWalkConfig::validate() const
{
  if (!std::isfinite(kappa) || kappa < 0.0)
    throw std::invalid_argument(fmt::format("kappa must be a non-negative number, got {}", kappa));
  if (!(step_min >= 0.0 && step_min < step_max && step_mean >= step_min && step_mean <= step_max && step_std > 0.0))
    throw std::invalid_argument(fmt::format("step sizes need 0 <= step_min ({}) <= step_mean ({}) <= step_max ({}) and "
                                            "step_std ({}) > 0", step_min, step_mean, step_max, step_std));
  if (reset_every < 0)
    throw std::invalid_argument(fmt::format("reset_every must be >= 0, got {}", reset_every));
}

RandomWalkTeleop::RandomWalkTeleop(const TwoRoomsFrame& frame, double step_rate, const RandomWalkConfig& config)
  : frame_(frame), step_rate_(step_rate), cfg_(config), rng_(config.seed)
{
  frame_.validate();
  cfg_.validate();
  if (!std::isfinite(step_rate) || step_rate <= 0.0)
    throw std::invalid_argument(fmt::format("step_rate must be a positive number, got {}", step_rate));
  heading_ = rng_.uniform(-M_PI, M_PI);
}

Eigen::Vector2d RandomWalkTeleop::nextVelocity()
{
  heading_ = std::fmod(heading_ + rng_.vonMises(0.0, cfg_.kappa), 2.0 * M_PI);
  const double step = rng_.truncatedNormal(cfg_.step_mean, cfg_.step_std, cfg_.step_min, cfg_.step_max);
  ++since_reset_;
  return frame_.actionToVelocity({step * std::cos(heading_), step * std::sin(heading_)}, 1.0 / step_rate_);
}

Eigen::Vector2d RandomWalkTeleop::randomStart()
{
  const TwoRoomsGeometry& g = frame_.geometry;
  const double lo = g.borderLow() + 0.5, hi = g.borderHigh() - 0.5;
  Eigen::Vector2d m;
  do
    m = frame_.toMap({rng_.uniform(lo, hi), rng_.uniform(lo, hi)});
  while (!frame_.checkPosition(m).empty());
  heading_ = rng_.uniform(-M_PI, M_PI);
  since_reset_ = 0;
  return m;
}

std::vector<uint8_t> toChannelsLast(const uint8_t* chw, int c, int h, int w)
{
  std::vector<uint8_t> out(static_cast<size_t>(c) * h * w);
  for (int k = 0; k < c; ++k)
    for (int i = 0; i < h * w; ++i)
      out[static_cast<size_t>(i) * c + k] = chw[static_cast<size_t>(k) * h * w + i];
  return out;
}

std::vector<uint8_t> toChannelsFirst(const uint8_t* hwc, int c, int h, int w)
{
  std::vector<uint8_t> out(static_cast<size_t>(c) * h * w);
  for (int k = 0; k < c; ++k)
    for (int i = 0; i < h * w; ++i)
      out[static_cast<size_t>(k) * h * w + i] = hwc[static_cast<size_t>(i) * c + k];
  return out;
}

std::vector<uint8_t> observationToRgb(const uint8_t* chw, int h, int w)
{
  const int plane = h * w;
  std::vector<uint8_t> out(static_cast<size_t>(plane) * 3);
  for (int i = 0; i < plane; ++i)
  {
    const uint8_t agent = chw[i], wall = chw[plane + i];
    const uint8_t grey = static_cast<uint8_t>(wall / 2);
    out[3 * i] = std::max(grey, agent);
    out[3 * i + 1] = grey;
    out[3 * i + 2] = grey;
  }
  return out;
}

}  // namespace env
}  // namespace pldm
