#include "pldm/envs/ant_umaze/sim.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pldm
{
namespace env
{
namespace
{
constexpr double kPlacementClearance = 0.5;  // m: the torso (0.25) and a leg's reach off a wall
}

AntSim::AntSim(const AntSimConfig& cfg)
  : cfg_(cfg), env_(AntMaze::fromRows(cfg.maze), 1, cfg.seed), command_(BatchMatrix::Zero(1, kAntNu)),
    applied_(BatchMatrix::Zero(1, kAntNu))
{
  if (!(cfg.rate_hz > 0.0) || !(cfg.command_timeout_s > 0.0))
    throw std::invalid_argument("ant_umaze_sim: rate and command_timeout must be positive");
  if (const auto why = checkPosition(cfg.start); !why.empty())
    throw std::invalid_argument("ant_umaze_sim: the start " + why);
  reset();
}

std::string AntSim::checkPosition(const Eigen::Vector2d& xy) const
{
  if (!std::isfinite(xy.x()) || !std::isfinite(xy.y()))
    return "position is not finite";
  if (!maze().isClearPoint(xy.x(), xy.y(), kPlacementClearance))
  {
    const auto [i, j] = AntMaze::cellOf(xy.x(), xy.y());
    return fmt::format("({:.2f}, {:.2f}) m is not in a free cell at least {} m from a wall (cell {}, {})", xy.x(),
                       xy.y(), kPlacementClearance, i, j);
  }
  return "";
}

AntCommandResult AntSim::setCommand(const std::vector<double>& efforts, double now_s)
{
  AntCommandResult r;
  if (efforts.size() != static_cast<size_t>(kAntNu))
  {
    r.message = fmt::format("ignored a command of {} values: the ant takes {} efforts (actuator order hip_4, ankle_4, "
                            "hip_1, ankle_1, hip_2, ankle_2, hip_3, ankle_3)",
                            efforts.size(), kAntNu);
    return r;
  }
  for (size_t k = 0; k < efforts.size(); ++k)
    if (!std::isfinite(efforts[k]))
    {
      r.message = fmt::format("ignored a command with a non-finite effort {} (actuator {})", efforts[k], k);
      return r;
    }
  for (int k = 0; k < kAntNu; ++k)
  {
    const double v = efforts[static_cast<size_t>(k)];
    command_(0, k) = std::clamp(v, -1.0, 1.0);
    r.clamped = r.clamped || v != command_(0, k);
  }
  if (r.clamped)
    r.message = "clipped efforts outside [-1, 1] to the motors' range";
  r.accepted = true;
  command_time_s_ = now_s;
  has_command_ = true;
  return r;
}

bool AntSim::watchdogActive(double now_s) const
{
  return !has_command_ || now_s - command_time_s_ > cfg_.command_timeout_s;
}

AntStepInfo AntSim::step(double now_s)
{
  AntStepInfo info;
  info.watchdog_stopped = watchdogActive(now_s);
  applied_ = info.watchdog_stopped ? BatchMatrix::Zero(1, kAntNu) : command_;
  env_.step(applied_);
  for (int k = 0; k < kAntNu; ++k)
    info.applied[static_cast<size_t>(k)] = applied_(0, k);
  info.step = ++steps_;
  return info;
}

void AntSim::place(const Eigen::Vector2d& xy)
{
  env_.baseReset(0);
  env_.setXy(0, xy.x(), xy.y());
  has_command_ = false;
  command_.setZero();
  applied_.setZero();
  steps_ = 0;
}

void AntSim::reset()
{
  place(cfg_.start);
}

void AntSim::teleport(const Eigen::Vector2d& xy)
{
  if (const auto why = checkPosition(xy); !why.empty())
    throw std::invalid_argument(why);
  place(xy);
}

Eigen::Vector3d AntSim::position() const
{
  return {state()[0], state()[1], state()[2]};
}

Eigen::Quaterniond AntSim::orientation() const
{
  return Eigen::Quaterniond(state()[3], state()[4], state()[5], state()[6]).normalized();
}

Eigen::Vector3d AntSim::linearVelocityWorld() const
{
  return {state()[kAntNq], state()[kAntNq + 1], state()[kAntNq + 2]};
}

Eigen::Vector3d AntSim::angularVelocityBody() const
{
  return {state()[kAntNq + 3], state()[kAntNq + 4], state()[kAntNq + 5]};
}

std::array<double, kAntNu> AntSim::jointPositions() const
{
  std::array<double, kAntNu> q{};
  for (int k = 0; k < kAntNu; ++k)
    q[static_cast<size_t>(k)] = state()[7 + k];
  return q;
}

std::array<double, kAntNu> AntSim::jointVelocities() const
{
  std::array<double, kAntNu> v{};
  for (int k = 0; k < kAntNu; ++k)
    v[static_cast<size_t>(k)] = state()[kAntNq + 6 + k];
  return v;
}

std::array<double, kAntNu> AntSim::jointEfforts() const
{
  std::array<double, kAntNu> e{};
  for (int a = 0; a < kAntNu; ++a)
    e[static_cast<size_t>(kAntActuatorJoint[static_cast<size_t>(a)])] = kAntGear * applied_(0, a);
  return e;
}

std::string AntSim::describe() const
{
  return fmt::format("Ant U-Maze ({} free cells, 4 m each), {} Hz, 8 effort commands in [-1, 1] (torque 30 x), "
                     "watchdog {} s (zero effort), start ({:.2f}, {:.2f}) m",
                     maze().freeCells().size(), cfg_.rate_hz, cfg_.command_timeout_s, cfg_.start.x(), cfg_.start.y());
}

}  // namespace env
}  // namespace pldm
