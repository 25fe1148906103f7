#include "pldm/envs/ant_umaze/env.h"

#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pldm
{
namespace env
{
namespace
{
constexpr double kResetNoise = 0.1;  // OGBench ant.py reset_noise_scale

/// qpos0 + U(-0.1, 0.1) on all 15 entries (the quaternion too, unnormalised, as Gymnasium does), then
/// qvel = 0.1 N(0, 1): the uniforms are drawn first, in qpos order.
void drawBaseState(const mjModel* m, Rng& rng, double* s)
{
  for (int k = 0; k < kAntNq; ++k)
    s[k] = m->qpos0[k] + rng.uniform(-kResetNoise, kResetNoise);
  for (int k = 0; k < kAntNv; ++k)
    s[kAntNq + k] = kResetNoise * rng.normal();
}

void checkFinite(const double* v, int n, const char* what, int row)
{
  for (int k = 0; k < n; ++k)
    if (!std::isfinite(v[k]))
      throw std::invalid_argument(fmt::format("ant_umaze: {} of ant {} has a non-finite entry {}", what, row, k));
}
}  // namespace

// ------------------------------------------------------------------------------------------------------------
AntUMazeEnv::AntUMazeEnv(const AntMaze& maze, int num_envs, uint64_t seed)
  : model_(std::make_shared<AntModel>(&maze)), states_(num_envs, kAntStateDim)
{
  if (num_envs < 1)
    throw std::invalid_argument("AntUMazeEnv: num_envs must be >= 1");
  for (int k = 0; k < num_envs; ++k)
  {
    data_.push_back(mj_makeData(model_->model()));
    rngs_.push_back(Rng::derive(seed, static_cast<uint64_t>(k)));
    syncState(k);
  }
}

AntUMazeEnv::~AntUMazeEnv()
{
  for (auto* d : data_)
    mj_deleteData(d);
}

void AntUMazeEnv::syncState(int k)
{
  antGetState(data_[static_cast<size_t>(k)], states_.row(k).data());
}

void AntUMazeEnv::reset(const BatchMatrix& states)
{
  if (states.rows() != numEnvs() || states.cols() != kAntStateDim)
    throw std::invalid_argument(fmt::format("ant_umaze: reset takes {} x {} states, got {} x {}", numEnvs(),
                                            kAntStateDim, states.rows(), states.cols()));
  for (int k = 0; k < numEnvs(); ++k)
    checkFinite(states.row(k).data(), kAntStateDim, "the state", k);
  for (int k = 0; k < numEnvs(); ++k)
  {
    antSetState(*model_, data_[static_cast<size_t>(k)], states.row(k).data());
    syncState(k);
  }
}

void AntUMazeEnv::step(const BatchMatrix& actions)
{
  if (actions.rows() != numEnvs() || actions.cols() != kAntNu)
    throw std::invalid_argument(fmt::format("ant_umaze: step takes {} x {} actions, got {} x {}", numEnvs(), kAntNu,
                                            actions.rows(), actions.cols()));
  for (int k = 0; k < numEnvs(); ++k)
  {
    checkFinite(actions.row(k).data(), kAntNu, "the action", k);
    for (int a = 0; a < kAntNu; ++a)
      if (std::abs(actions(k, a)) > 1.0)
        throw std::invalid_argument(
            fmt::format("ant_umaze: action {} of ant {} is {}, outside [-1, 1]", a, k, actions(k, a)));
  }
  for (int k = 0; k < numEnvs(); ++k)
  {
    antStep(*model_, data_[static_cast<size_t>(k)], actions.row(k).data());
    syncState(k);
  }
}

void AntUMazeEnv::render(uint8_t*) const
{
  throw std::logic_error("ant_umaze has no image observation (its observation is the 29-d state)");
}

void AntUMazeEnv::baseReset(int k)
{
  double s[kAntStateDim];
  drawBaseState(model_->model(), rng(k), s);
  antSetState(*model_, data_[static_cast<size_t>(k)], s);
  syncState(k);
}

void AntUMazeEnv::setXy(int k, double x, double y)
{
  double s[kAntStateDim];
  antGetState(data_[static_cast<size_t>(k)], s);
  s[0] = x;
  s[1] = y;
  antSetState(*model_, data_[static_cast<size_t>(k)], s);
  syncState(k);
}

Eigen::Matrix<double, 1, kAntStateDim> AntUMazeEnv::resetToTask(int k, const Eigen::Vector2d& start,
                                                                 const Eigen::Vector2d& goal)
{
  mjData* d = data_[static_cast<size_t>(k)];
  baseReset(k);
  // A few random steps settle the legs into their joint ranges before the goal pose is recorded.
  double a[kAntNu];
  for (int step = 0; step < 5; ++step)
  {
    for (double& v : a)
      v = rng(k).uniform(-1.0, 1.0);
    antStep(*model_, d, a);
  }
  setXy(k, goal.x(), goal.y());
  Eigen::Matrix<double, 1, kAntStateDim> goal_state = states_.row(k);
  baseReset(k);
  setXy(k, start.x(), start.y());
  return goal_state;
}

Eigen::Vector2d noisyCellPoint(Rng& rng, int i, int j)
{
  const Eigen::Vector2d c = AntMaze::cellCentre(i, j);
  const double noise = 0.25 * kAntMazeUnit;
  const double dx = rng.uniform(-noise, noise);
  const double dy = rng.uniform(-noise, noise);
  return {c.x() + dx, c.y() + dy};
}

Eigen::Vector2d randomUnitDirection(Rng& rng)
{
  for (;;)
  {
    const double x = rng.normal();
    const double y = rng.normal();
    const double n = std::hypot(x, y);
    if (n > 1e-12)
      return {x / n, y / n};
  }
}

std::vector<bool> AntUMazeEnv::goalReached(const BatchMatrix& goals) const
{
  if (goals.rows() != numEnvs() || goals.cols() < 2)
    throw std::invalid_argument("ant_umaze: goalReached takes N x 2 goals");
  std::vector<bool> out(static_cast<size_t>(numEnvs()));
  for (int k = 0; k < numEnvs(); ++k)
    out[static_cast<size_t>(k)] =
        std::hypot(states_(k, 0) - goals(k, 0), states_(k, 1) - goals(k, 1)) <= kAntSuccessDistance;
  return out;
}

bool AntUMazeEnv::healthy(int k) const
{
  return antHealthy(states_.row(k).data());
}

int AntUMazeEnv::warnings() const
{
  int n = 0;
  for (const auto* d : data_)
    for (int w = 0; w < mjNWARNING; ++w)
      if (w != mjWARN_INERTIA)
        n += d->warning[w].number;
  return n;
}

// ------------------------------------------------------------------------------------------------------------
void directionalInput(const double* s, const Eigen::Vector2d& z, float* out)
{
  for (int k = 2; k < kAntStateDim; ++k)
    out[k - 2] = static_cast<float>(s[k]);
  out[kAntStateDim - 2] = static_cast<float>(z.x());
  out[kAntStateDim - 1] = static_cast<float>(z.y());
}

DirectionalAnt::DirectionalAnt(uint64_t seed) : model_(nullptr), rng_(Rng::derive(seed, 0x5AC))
{
  d_ = mj_makeData(model_.model());
  reset();
}

DirectionalAnt::~DirectionalAnt()
{
  mj_deleteData(d_);
}

void DirectionalAnt::drawDirection()
{
  z_ = randomUnitDirection(rng_);
}

void DirectionalAnt::reset()
{
  drawBaseState(model_.model(), rng_, state_.data());
  antSetState(model_, d_, state_.data());
  antGetState(d_, state_.data());
  steps_ = 0;
  hold_ = false;
  drawDirection();
}

DirectionalAnt::Step DirectionalAnt::step(const double* action)
{
  double a[kAntNu];
  for (int k = 0; k < kAntNu; ++k)
  {
    if (!std::isfinite(action[k]))
      throw std::invalid_argument(fmt::format("DirectionalAnt: action {} is not finite", k));
    a[k] = std::clamp(action[k], -1.0, 1.0);
  }
  const double x0 = state_[0], y0 = state_[1];
  antStep(model_, d_, a);
  antGetState(d_, state_.data());
  Step out;
  out.reward = (state_[0] - x0) * z_.x() + (state_[1] - y0) * z_.y();
  ++steps_;
  out.terminated = !antHealthy(state_.data());
  out.truncated = !out.terminated && steps_ >= kMaxSteps;
  if (steps_ % kResampleEvery == 0 && !hold_)
    drawDirection();
  return out;
}

void DirectionalAnt::observation(float* out) const
{
  directionalInput(state_.data(), z_, out);
}

std::vector<double> DirectionalAnt::snapshot() const
{
  std::vector<double> s(d_->qpos, d_->qpos + kAntNq);
  s.insert(s.end(), d_->qvel, d_->qvel + kAntNv);
  s.insert(s.end(), d_->qacc_warmstart, d_->qacc_warmstart + kAntNv);
  s.insert(s.end(), {d_->time, static_cast<double>(steps_), z_.x(), z_.y(), hold_ ? 1.0 : 0.0});
  return s;
}

void DirectionalAnt::restore(const std::vector<double>& s)
{
  if (s.size() != static_cast<size_t>(kAntNq + 2 * kAntNv + 5))
    throw std::invalid_argument("DirectionalAnt::restore: not a snapshot of this task");
  const mjModel* m = model_.model();
  mj_resetData(m, d_);
  std::copy_n(s.begin(), kAntNq, d_->qpos);
  std::copy_n(s.begin() + kAntNq, kAntNv, d_->qvel);
  std::copy_n(s.begin() + kAntNq + kAntNv, kAntNv, d_->qacc_warmstart);
  const size_t t = static_cast<size_t>(kAntNq + 2 * kAntNv);
  d_->time = s[t];
  mj_forward(m, d_);
  // MuJoCo 2.2's forward pass overwrites the warm start with its own solution; the next step must start from the
  // saved one, as the uninterrupted run's does.
  std::copy_n(s.begin() + kAntNq + kAntNv, kAntNv, d_->qacc_warmstart);
  antGetState(d_, state_.data());
  steps_ = static_cast<int>(s[t + 1]);
  z_ = {s[t + 2], s[t + 3]};
  hold_ = s[t + 4] != 0.0;
}

void DirectionalAnt::setDirection(const Eigen::Vector2d& z, bool hold)
{
  const double n = z.norm();
  if (!(n > 1e-9) || !std::isfinite(n))
    throw std::invalid_argument("DirectionalAnt: the direction must be a finite non-zero vector");
  z_ = z / n;
  hold_ = hold;
}

}  // namespace env
}  // namespace pldm
