#include "pldm/envs/point_maze/tasks.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace pldm
{
namespace envs
{
namespace
{
std::vector<env::MazeLayout> layoutsOf(const std::vector<env::MazeTrial>& trials, int first, int n)
{
  std::vector<env::MazeLayout> layouts;
  for (int i = 0; i < n; ++i)
    layouts.push_back(env::MazeLayout::parse(trials[static_cast<size_t>(first + i)].layout));
  return layouts;
}

/// A batch of maze trials, each on its own layout, with the fast renderer.
class PointMazeBatch : public env::EpisodeBatch
{
public:
  PointMazeBatch(const std::vector<env::MazeTrial>& trials, int first, int n, const env::PointMazePhysics& physics,
                 const env::MazeCameraConfig& camera)
    : env_(layoutsOf(trials, first, n), n, 0, physics, camera, env::MazeRenderBackend::kFast), goals_(n, 2),
      first_(first), actions_(n, 2)
  {
    env::BatchMatrix starts(n, 4);
    for (int i = 0; i < n; ++i)
    {
      const auto& tr = trials[static_cast<size_t>(first + i)];
      starts.row(i) << tr.start.x(), tr.start.y(), 0.0, 0.0;  // the reference zeroes the start velocity
      goals_.row(i) << tr.goal.x(), tr.goal.y();
    }
    env_.reset(starts);
  }
  int size() const override { return env_.numEnvs(); }
  void goals(env::ObservationBatch& out) override
  {
    // The agent rendered at the goal, zero velocity (the reference's goal observation).
    prepare(out);
    for (int i = 0; i < size(); ++i)
      env_.renderAt(i, goals_(i, 0), goals_(i, 1), out.pixelsOf(i));
    std::fill(out.proprio.begin(), out.proprio.end(), 0.f);
    for (int i = 0; i < size(); ++i)
    {
      double* st = out.state.data() + static_cast<size_t>(i) * 4;
      st[0] = goals_(i, 0);
      st[1] = goals_(i, 1);
      st[2] = st[3] = 0.0;
    }
  }
  void observe(env::ObservationBatch& out) override
  {
    prepare(out);
    env_.render(out.pixels.data());
    for (int i = 0; i < size(); ++i)
    {
      out.proprioOf(i)[0] = static_cast<float>(env_.states()(i, 2));
      out.proprioOf(i)[1] = static_cast<float>(env_.states()(i, 3));
      for (int k = 0; k < 4; ++k)
        out.state[static_cast<size_t>(i) * 4 + k] = env_.states()(i, k);
    }
  }
  void step(const env::BatchMatrix& actions) override
  {
    for (int i = 0; i < size(); ++i)
      for (int c = 0; c < 2; ++c)
      {
        const double v = actions(i, c);
        if (!std::isfinite(v))
          throw std::runtime_error(fmt::format("point_maze: a non-finite action (trial {})", first_ + i));
        actions_(i, c) = std::clamp(v, -1.0, 1.0);  // d4rl clips each component
      }
    env_.step(actions_);
  }
  std::array<double, 2> position(int i) const override { return {env_.states()(i, 0), env_.states()(i, 1)}; }
  double goalDistance(int i) const override { return (env_.states().row(i).head<2>() - goals_.row(i)).norm(); }

private:
  void prepare(env::ObservationBatch& out) const
  {
    out.image = env_.observationSpec();
    out.proprio_dim = 2;
    out.state_dim = 4;  // (qpos, qvel), for the true-simulator oracle
    out.resize(size());
  }

  env::PointMazeEnv env_;
  env::BatchMatrix goals_;
  int first_;
  env::BatchMatrix actions_;
};
}  // namespace

env::Task mazeTask(const env::MazeTrial& trial)
{
  env::Task t;
  t.start = {trial.start.x(), trial.start.y()};
  t.goal = {trial.goal.x(), trial.goal.y()};
  t.group = trial.group;
  t.info = {{"layout", trial.layout},
            {"ood_distance", trial.ood_distance},
            {"block_distance", trial.block_distance}};
  return t;
}

PointMazeTasks::PointMazeTasks(std::vector<env::MazeTrial> trials, const env::PointMazePhysics& physics,
                               const env::MazeCameraConfig& camera)
  : trials_(std::move(trials)), physics_(physics), camera_(camera)
{
  if (trials_.empty())
    throw std::invalid_argument("point_maze: no trials");
  for (const auto& t : trials_)
    tasks_.push_back(mazeTask(t));
}

std::unique_ptr<env::EpisodeBatch> PointMazeTasks::start(int first, int n) const
{
  return std::make_unique<PointMazeBatch>(trials_, first, n, physics_, camera_);
}

}  // namespace envs
}  // namespace pldm
