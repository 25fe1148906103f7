#include "pldm/envs/point_maze/sim.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

namespace pldm
{
namespace env
{
Eigen::Vector2d mazeQposToMap(const Eigen::Vector2d& q)
{
  return q + Eigen::Vector2d(kBodyOffset, kBodyOffset);
}

Eigen::Vector2d mazeMapToQpos(const Eigen::Vector2d& m)
{
  return m - Eigen::Vector2d(kBodyOffset, kBodyOffset);
}

std::string checkMazePosition(const MazeLayout& layout, const Eigen::Vector2d& m, double radius)
{
  if (!std::isfinite(m.x()) || !std::isfinite(m.y()))
    return fmt::format("position ({}, {}) is not finite", m.x(), m.y());
  const Eigen::Vector2d q = mazeMapToQpos(m);
  const Cell c = cellOf(q);
  if (!layout.inside(c.i, c.j))
    return fmt::format("position ({:.3f}, {:.3f}) m is outside the {}x{} maze (map x, y in [0.5, {:.1f}] m)", m.x(),
                       m.y(), layout.rows(), layout.cols(), layout.rows() + 0.5);
  if (layout.isWall(c.i, c.j))
    return fmt::format("position ({:.3f}, {:.3f}) m is inside wall cell ({}, {}) of layout {}", m.x(), m.y(), c.i,
                       c.j, layout.compact());
  // The agent is a disc: its extreme points must lie in open cells too (no start in penetration with a wall).
  for (int k = 0; k < 8; ++k)
  {
    const double a = k * M_PI / 4.0;
    const Cell e = cellOf(q + radius * Eigen::Vector2d(std::cos(a), std::sin(a)));
    if (!layout.inside(e.i, e.j) || layout.isWall(e.i, e.j))
      return fmt::format("position ({:.3f}, {:.3f}) m is closer than the agent radius {} m to wall cell ({}, {})",
                         m.x(), m.y(), radius, e.i, e.j);
  }
  return "";
}

MazeLayout shippedLayout(const std::string& dir, const std::string& set, int index)
{
  namespace fs = std::filesystem;
  const fs::path path = fs::path(dir) / (set + ".yaml");
  if (set.empty() || set.find('/') != std::string::npos || !fs::is_regular_file(path))
  {
    std::vector<std::string> names;
    if (fs::is_directory(dir))
      for (const auto& e : fs::directory_iterator(dir))
        if (e.path().extension() == ".yaml")
          names.push_back(e.path().stem().string());
    std::sort(names.begin(), names.end());
    std::string list;
    for (const auto& n : names)
      list += (list.empty() ? "" : ", ") + n;
    throw std::invalid_argument(fmt::format("no layout set `{}` in {} (available: {})", set, dir,
                                            list.empty() ? "none" : list));
  }
  const auto layouts = loadLayoutFile(path.string());
  if (index < 0 || index >= static_cast<int>(layouts.size()))
    throw std::invalid_argument(fmt::format("layout index {} is out of range for set `{}` (0..{})", index, set,
                                            static_cast<int>(layouts.size()) - 1));
  return layouts[static_cast<size_t>(index)];
}

void PointMazeSimConfig::validate() const
{
  auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0)
      throw std::invalid_argument(fmt::format("{} must be a positive number, got {}", name, v));
  };
  positive(rate_hz, "rate");
  positive(command_timeout_s, "command_timeout");
  camera.validate("point_maze_sim camera");
  const bool no_start = std::isnan(start.x()) && std::isnan(start.y());
  if (!no_start)
  {
    const std::string why = checkMazePosition(layout, start, physics.agent_radius);
    if (!why.empty())
      throw std::invalid_argument("start: " + why);
  }
}

PointMazeSim::PointMazeSim(const PointMazeSimConfig& config) : cfg_((config.validate(), config))
{
  env_ = std::make_unique<PointMazeEnv>(std::vector<MazeLayout>{cfg_.layout}, 1, 0, cfg_.physics, cfg_.camera,
                                        cfg_.backend);
  reset();
}

Eigen::Vector2d PointMazeSim::startFor(const MazeLayout& layout) const
{
  if (!std::isnan(cfg_.start.x()) && checkMazePosition(layout, cfg_.start, cfg_.physics.agent_radius).empty())
    return cfg_.start;
  return mazeQposToMap(cellCentre(layout.openCells().front()));
}

Eigen::Vector2d PointMazeSim::limitCommand(const Eigen::Vector2d& u, CommandResult* r) const
{
  // Per component, as d4rl clips its actions (the action space is the box [-1, 1]^2).
  const Eigen::Vector2d c = u.cwiseMax(-1.0).cwiseMin(1.0);
  if (c != u)
  {
    r->clamped = true;
    r->message = fmt::format("clipped the command ({:.3f}, {:.3f}) to ({:.3f}, {:.3f}): controls are in [-1, 1]",
                             u.x(), u.y(), c.x(), c.y());
  }
  return c;
}

Eigen::Vector2d PointMazeSim::advance(const Eigen::Vector2d& control, bool watchdog_stopped)
{
  // One unit of control changes the velocity by gear / mass * 0.04 s = 0.95 m/s per step, so -v brakes to rest.
  const Eigen::Vector2d u = watchdog_stopped ? (-velocity()).cwiseMax(-1.0).cwiseMin(1.0).eval() : control;
  BatchMatrix a(1, 2);
  a << u.x(), u.y();
  env_->step(a);
  return u;
}

std::string PointMazeSim::checkPosition(const Eigen::Vector2d& map_xy) const
{
  return checkMazePosition(layout(), map_xy, cfg_.physics.agent_radius);
}

void PointMazeSim::placeAt(const Eigen::Vector2d& map_xy)
{
  const Eigen::Vector2d q = mazeMapToQpos(map_xy);
  BatchMatrix s(1, 4);
  s << q.x(), q.y(), 0.0, 0.0;
  env_->reset(s);
}

void PointMazeSim::reset()
{
  teleport(startFor(layout()));
}

void PointMazeSim::loadLayout(const MazeLayout& layout)
{
  env_->setLayout(0, layout);
  teleport(startFor(layout));
}

Eigen::Vector2d PointMazeSim::positionMap() const
{
  return mazeQposToMap({env_->states()(0, 0), env_->states()(0, 1)});
}

Eigen::Vector2d PointMazeSim::velocity() const
{
  return {env_->states()(0, 2), env_->states()(0, 3)};
}

std::vector<uint8_t> PointMazeSim::observation() const
{
  std::vector<uint8_t> out(static_cast<size_t>(observationSize()));
  env_->render(out.data());
  return out;
}

std::vector<double> PointMazeSim::state() const
{
  const auto& s = env_->states();
  return {s(0, 0), s(0, 1), s(0, 2), s(0, 3)};
}

void PointMazeSim::renderPose(const Eigen::Vector2d& map_xy, uint8_t* out) const
{
  const Eigen::Vector2d q = mazeMapToQpos(map_xy);
  env_->renderAt(0, q.x(), q.y(), out);
}

std::string PointMazeSim::describe() const
{
  const double real_time = cfg_.rate_hz * cfg_.physics.timestep * cfg_.physics.action_repeat;
  return fmt::format("layout {}, {:.1f} agent steps/s ({:.1f}x real time), watchdog {:.2f} s, {} renderer",
                     layout().compact(), cfg_.rate_hz, real_time, cfg_.command_timeout_s, toString(cfg_.backend));
}

}  // namespace env
}  // namespace pldm
