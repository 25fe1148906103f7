// Ant U-Maze's evaluation: OGBench's evaluation reset (env.h), the two one-turn tasks of the U, success within
// 0.5 m after a step.

#include "pldm/envs/ant_umaze/entry.h"

#include "pldm/envs/ant_umaze/env.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace pldm
{
namespace envs
{
const Params<AntEvalConfig>& AntEvalConfig::params()
{
  using C = AntEvalConfig;
  static const auto table =
      Params<C>()
          .add("trials", &C::trials, 10, 1, 100000, "trials in all (the paper: 10); they alternate A, B, A, ...")
          .add("tasks", &C::tasks, "both", {"both", "A", "B"},
               "A: cell (1, 1) to (3, 3); B: cell (1, 3) to (3, 1); both: alternating")
          .add("seed", &C::seed, 0, 0, std::numeric_limits<int64_t>::max(),
               "trial k draws its points and its reset from stream (seed, k)")
          .add("goal_noise", &C::goal_noise, true, "add OGBench's U(-1, 1) m noise to the goal point too")
          .add("max_steps", &C::max_steps, 1000, 1, 1000000,
               "10 Hz steps per trial (OGBench's max_episode_steps; the task takes about 200 for a clean gait)")
          .add("replan_every", &C::replan_every, 1, 1, 1000, "the agent's re-planning period")
          .add("batch_envs", &C::batch_envs, 10, 1, 10000, "trials run together")
          .add("record_paths", &C::record_paths, 10, 0, 100000, "trials whose true paths go into the report")
          .add("stop_on_success", &C::stop_on_success, true,
               "end a trial at its first success (OGBench's terminate_at_goal)")
          .add("single_env_timing", &C::single_env_timing, 0, 0, 100000,
               "extra single-trial re-plans timed at the full horizon (the control-rate figure)");
  return table;
}

env::EvalProtocol AntEvalConfig::protocol() const
{
  env::EvalProtocol p = env::commonProtocol(*this);
  p.stop_on_success = stop_on_success;
  p.single_env_timing = single_env_timing;
  return p;
}

namespace
{
struct TaskCells
{
  int si, sj, gi, gj;
};
TaskCells cellsOf(const std::string& task)
{
  return task == "A" ? TaskCells{1, 1, 3, 3} : TaskCells{1, 3, 3, 1};
}

std::string taskOf(const AntEvalConfig& c, int k)
{
  return c.tasks == "both" ? (k % 2 == 0 ? "A" : "B") : c.tasks;
}

/// A cell's centre, with OGBench's noise when `noise`.
Eigen::Vector2d noisy(Rng& rng, int i, int j, bool noise)
{
  return noise ? env::noisyCellPoint(rng, i, j) : env::AntMaze::cellCentre(i, j);
}

Rng trialStream(const AntEvalConfig& c, int k)
{
  return Rng::derive(c.seed, static_cast<uint64_t>(k));
}

/// N trials of the U-maze, reset by OGBench's sequence from each trial's stream.
class AntBatch : public env::EpisodeBatch
{
public:
  AntBatch(const AntEvalConfig& cfg, const std::vector<AntTrial>& trials, int first, int n)
    : env_(env::AntMaze::uMaze(), n, cfg.seed), goal_states_(n, env::kAntStateDim), goal_xy_(n, 2), first_(first),
      actions_(n, env::kAntNu)
  {
    for (int i = 0; i < n; ++i)
    {
      const auto& tr = trials[static_cast<size_t>(first + i)];
      env_.rng(i) = tr.stream;  // after the draws that made the trial's points (antTrials)
      goal_states_.row(i) = env_.resetToTask(i, tr.start, tr.goal);
      goal_xy_.row(i) = tr.goal.transpose();
    }
  }
  int size() const override { return env_.numEnvs(); }
  void goals(env::ObservationBatch& out) override
  {
    prepare(out);
    for (int i = 0; i < size(); ++i)
      fill(out, i, goal_states_.row(i).data());
  }
  void observe(env::ObservationBatch& out) override
  {
    prepare(out);
    for (int i = 0; i < size(); ++i)
      fill(out, i, env_.states().row(i).data());
  }
  void step(const env::BatchMatrix& actions) override
  {
    if (actions.rows() != size() || actions.cols() != env::kAntNu)
      throw std::invalid_argument(fmt::format("ant_umaze: {} x 8 actions expected, got {} x {}", size(),
                                              actions.rows(), actions.cols()));
    for (int i = 0; i < size(); ++i)
      for (int c = 0; c < env::kAntNu; ++c)
      {
        const double v = actions(i, c);
        if (!std::isfinite(v))
          throw std::runtime_error(fmt::format("ant_umaze: a non-finite action (trial {})", first_ + i));
        actions_(i, c) = std::clamp(v, -1.0, 1.0);  // the agent's clip, as OGBench's agents do
      }
    env_.step(actions_);
  }
  std::array<double, 2> position(int i) const override { return {env_.states()(i, 0), env_.states()(i, 1)}; }
  double goalDistance(int i) const override
  {
    return std::hypot(env_.states()(i, 0) - goal_xy_(i, 0), env_.states()(i, 1) - goal_xy_(i, 1));
  }

private:
  void prepare(env::ObservationBatch& out) const
  {
    out.image = env::ObservationSpec{0, 0, 0};
    out.proprio_dim = env::kAntStateDim;
    out.state_dim = env::kAntStateDim;
    out.resize(size());
  }
  static void fill(env::ObservationBatch& out, int i, const double* s)
  {
    for (int k = 0; k < env::kAntStateDim; ++k)
    {
      out.proprioOf(i)[k] = static_cast<float>(s[k]);
      out.state[static_cast<size_t>(i) * env::kAntStateDim + k] = s[k];
    }
  }

  env::AntUMazeEnv env_;
  env::BatchMatrix goal_states_, goal_xy_;
  int first_;
  env::BatchMatrix actions_;
};
}  // namespace

std::vector<AntTrial> antTrials(const AntEvalConfig& cfg)
{
  if (const auto why = AntEvalConfig::params().check(cfg); !why.empty())
    throw std::invalid_argument("ant_umaze eval: " + why);
  std::vector<AntTrial> out;
  for (int k = 0; k < cfg.trials; ++k)
  {
    AntTrial t;
    t.task = taskOf(cfg, k);
    Rng r = trialStream(cfg, k);
    const auto c = cellsOf(t.task);
    t.start = noisy(r, c.si, c.sj, true);
    t.goal = noisy(r, c.gi, c.gj, cfg.goal_noise);
    t.stream = r;
    out.push_back(t);
  }
  return out;
}

AntTasks::AntTasks(const AntEvalConfig& cfg) : cfg_(cfg), trials_(antTrials(cfg))
{
  for (const auto& t : trials_)
  {
    env::Task task;
    task.start = {t.start.x(), t.start.y()};
    task.goal = {t.goal.x(), t.goal.y()};
    task.group = t.task;
    task.info = {{"task", t.task}};
    tasks_.push_back(task);
  }
}

std::unique_ptr<env::EpisodeBatch> AntTasks::start(int first, int n) const
{
  if (first < 0 || n < 1 || first + n > numTasks())
    throw std::out_of_range(fmt::format("ant_umaze: trials [{}, {}) outside [0, {})", first, first + n, numTasks()));
  return std::make_unique<AntBatch>(cfg_, trials_, first, n);
}

double AntTasks::successDistance() const
{
  return env::kAntSuccessDistance;
}

}  // namespace envs
}  // namespace pldm
