#include "pldm/eval/evaluator.h"

#include "pldm/common/stopwatch.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <numeric>
#include <stdexcept>

namespace pldm
{
namespace eval
{
namespace
{
using Clock = SteadyClock;

void checkProtocol(const EvalProtocol& p)
{
  if (p.max_steps < 1 || p.replan_every < 1 || p.batch_envs < 1 || p.record_paths < 0 || p.max_episodes < 0 ||
      p.single_env_timing < 0)
    throw std::invalid_argument(fmt::format("evaluate: bad protocol (max_steps {}, replan_every {}, batch_envs {}, "
                                            "record_paths {}, max_episodes {}, single_env_timing {})",
                                            p.max_steps, p.replan_every, p.batch_envs, p.record_paths,
                                            p.max_episodes, p.single_env_timing));
}

/// One batch of episodes, run to its end: its scores go into report.records[first .. first + n).
class BatchRun
{
public:
  BatchRun(agent::Agent& agent, const env::TaskSuite& suite, const EvalProtocol& p, int first, int n, int total,
           EvalReport& report)
    : agent_(agent), suite_(suite), p_(p), first_(first), n_(n), total_(total), report_(report),
      batch_(suite.start(first, n)), avoid_(suite.objective() == env::Objective::kAvoid),
      min_dist_(static_cast<size_t>(n), 1e9), first_success_(static_cast<size_t>(n), -1),
      first_failure_(static_cast<size_t>(n), -1), actions_(n, suite.actionDim())
  {
    active_.resize(static_cast<size_t>(n));
    std::iota(active_.begin(), active_.end(), 0);
  }

  void run(const std::function<void(const EvalProgress&)>& progress)
  {
    startEpisodes();
    score(0);
    for (int t = 0; t < p_.max_steps; ++t)
    {
      if (p_.stop_on_success && !avoid_ && t > 0 && t % p_.replan_every == 0 && !dropDecided())
        break;  // every episode of the batch is decided
      step(t);
      score(t + 1);
      if (progress)
        progress(where(static_cast<int64_t>(first_) * p_.max_steps + static_cast<int64_t>(n_) * (t + 1)));
    }
    finish();
    if (progress)
      progress(where(static_cast<int64_t>(first_ + n_) * p_.max_steps, first_ + n_));
  }

private:
  void startEpisodes()
  {
    batch_->goals(obs_);
    std::vector<uint64_t> ids(static_cast<size_t>(n_));
    std::iota(ids.begin(), ids.end(), static_cast<uint64_t>(first_));  // streams follow episodes, not batches
    agent_.reset(ids);
    if (avoid_)
      agent_.setAvoidTargets(obs_);
    else
      agent_.setGoals(obs_);
  }

  bool recorded(int i) const { return first_ + i < p_.record_paths; }
  EpisodeRecord& record(int i) { return report_.records[static_cast<size_t>(first_ + i)]; }

  void score(int t)
  {
    const bool may_succeed = t > 0 || suite_.successAtStart();
    double& curve = curvePoint(t);
    for (int i = 0; i < n_; ++i)
    {
      const double d = batch_->goalDistance(i);
      curve += d / total_;
      auto& best = min_dist_[static_cast<size_t>(i)];
      best = std::min(best, d);
      // Reach: the first step within the distance succeeds. Avoid: the first step within it is the catch.
      auto& first = avoid_ ? first_failure_[static_cast<size_t>(i)] : first_success_[static_cast<size_t>(i)];
      if (may_succeed && d < suite_.successDistance() && first < 0)
        first = t;
      if (recorded(i))
      {
        const auto q = batch_->position(i);
        record(i).path.push_back({static_cast<float>(q[0]), static_cast<float>(q[1])});
        if (avoid_)
        {
          const auto c = batch_->targetPosition(i);
          record(i).target_path.push_back({static_cast<float>(c[0]), static_cast<float>(c[1])});
        }
      }
    }
  }

  /// The report's mean distance after step `t`, to which each batch adds its episodes' shares.
  double& curvePoint(int t)
  {
    auto& curve = report_.mean_distance_by_step;
    if (curve.size() <= static_cast<size_t>(t))
      curve.resize(static_cast<size_t>(t) + 1, 0.0);
    last_scored_ = t;
    return curve[static_cast<size_t>(t)];
  }

  /// Drops the decided episodes from the agent's batch; false when none is left.
  bool dropDecided()
  {
    std::vector<int64_t> keep_pos, keep_env;
    for (size_t j = 0; j < active_.size(); ++j)
      if (first_success_[static_cast<size_t>(active_[j])] < 0)
      {
        keep_pos.push_back(static_cast<int64_t>(j));
        keep_env.push_back(active_[j]);
      }
    if (keep_env.empty())
      return false;
    if (keep_env.size() < active_.size())
    {
      agent_.retain(keep_pos);
      active_ = keep_env;
    }
    return true;
  }

  /// One agent step: observe (if the agent looks), act, apply; decided episodes stand still.
  void step(int t)
  {
    const auto t0 = Clock::now();
    const int m = static_cast<int>(active_.size());
    const env::ObservationBatch* in = &none_;
    if (agent_.needsObservation(t))
    {
      batch_->observe(obs_);
      in = &obs_;
      if (m < n_)
      {
        obs_.select(active_, active_obs_);
        in = &active_obs_;
      }
    }
    if (avoid_ && t > 0)
      retarget();  // the target moved with the last step: the agent sees where it is now
    const double observe_ms = msSince(t0);
    const env::BatchMatrix a = agent_.act(*in, t, p_.max_steps - t);
    const auto& timing = agent_.lastTiming();
    if (timing.planned)
    {
      const double ms = msSince(t0);
      report_.encode_ms.push_back(observe_ms + timing.encode_ms);
      report_.replan_ms.push_back(ms);
      report_.replan_ms_per_env.push_back(ms / m);
    }
    if (a.rows() != m || a.cols() != suite_.actionDim())
      throw std::logic_error(fmt::format("evaluate: agent {} returned {} x {} actions for {} episodes of {}-d actions",
                                         agent_.method(), a.rows(), a.cols(), m, suite_.actionDim()));
    if (t == 0)
      keepPlannedPaths();
    actions_.setZero();
    for (int j = 0; j < m; ++j)
      actions_.row(active_[static_cast<size_t>(j)]) = a.row(j);
    batch_->step(actions_);
  }

  /// The moving targets' current observations to the agent (every episode runs to the end: none is dropped).
  void retarget()
  {
    batch_->goals(target_obs_);
    agent_.setAvoidTargets(target_obs_);
  }

  void keepPlannedPaths()
  {
    const auto paths = agent_.plannedPaths();
    for (size_t j = 0; j < paths.size() && j < active_.size(); ++j)
      if (recorded(static_cast<int>(active_[j])))
        record(static_cast<int>(active_[j])).planned_path = paths[j];
  }

  void finish()
  {
    // A batch stopped early (every episode decided) stands still for its remaining steps: so does its curve.
    for (int t = last_scored_ + 1; t <= p_.max_steps; ++t)
    {
      double& curve = curvePoint(t);
      for (int i = 0; i < n_; ++i)
        curve += batch_->goalDistance(i) / total_;
    }
    for (int i = 0; i < n_; ++i)
    {
      EpisodeRecord& r = record(i);
      r.steps_to_success = first_success_[static_cast<size_t>(i)];  // never set for kAvoid
      r.steps_to_failure = first_failure_[static_cast<size_t>(i)];  // never set for kReach
      r.success = avoid_ ? r.steps_to_failure < 0 : r.steps_to_success >= 0;
      r.min_distance = min_dist_[static_cast<size_t>(i)];
      r.final_distance = batch_->goalDistance(i);
    }
  }

  EvalProgress where(int64_t steps, int decided = -1) const
  {
    EvalProgress e;
    e.episodes = total_;
    e.decided = decided >= 0 ? decided
                             : first_ + static_cast<int>(std::count_if(first_success_.begin(), first_success_.end(),
                                                                       [](int s) { return s >= 0; }));
    e.steps = steps;
    e.total_steps = static_cast<int64_t>(total_) * p_.max_steps;
    return e;
  }

  agent::Agent& agent_;
  const env::TaskSuite& suite_;
  const EvalProtocol& p_;
  int first_, n_, total_;
  int last_scored_ = -1;
  EvalReport& report_;
  std::unique_ptr<env::EpisodeBatch> batch_;
  bool avoid_;
  std::vector<double> min_dist_;
  std::vector<int> first_success_, first_failure_;
  std::vector<int64_t> active_;  // episodes still run, in the agent's order
  env::ObservationBatch obs_, active_obs_, none_, target_obs_;
  env::BatchMatrix actions_;
};

/// One environment at the full horizon, re-planned `calls` times from the first task's start: the latency a single
/// robot (the ROS node) sees.
void timeSingleEnvironment(agent::Agent& agent, const env::TaskSuite& suite, const EvalProtocol& p, EvalReport& report)
{
  auto batch = suite.start(0, 1);
  env::ObservationBatch obs;
  const bool avoid = suite.objective() == env::Objective::kAvoid;
  batch->goals(obs);
  agent.reset({0});
  if (!avoid)
    agent.setGoals(obs);
  for (int i = 0; i < p.single_env_timing + 1; ++i)
  {
    const auto t0 = Clock::now();
    const double c0 = threadCpuMs();
    if (avoid)  // a moving target is encoded anew every step: part of the step's latency
    {
      batch->goals(obs);
      agent.setAvoidTargets(obs);
    }
    batch->observe(obs);
    agent.act(obs, i * p.replan_every, p.max_steps);
    if (i > 0)  // the first call warms caches and the allocator
    {
      report.single_env_replan_ms.push_back(msSince(t0));
      report.single_env_replan_cpu_ms.push_back(threadCpuMs() - c0);
    }
  }
}
}  // namespace

EvalReport evaluate(agent::Agent& agent, const env::TaskSuite& suite, const EvalProtocol& p,
                    const std::function<void(const EvalProgress&)>& progress)
{
  checkProtocol(p);
  if (suite.numTasks() == 0)
    throw std::invalid_argument(fmt::format("evaluate: {} has no tasks", suite.env()));
  const auto t_start = Clock::now();
  EvalReport report;
  report.env = suite.env();
  report.method = agent.method();
  report.objective = suite.objective();
  const int total = p.max_episodes > 0 ? std::min(p.max_episodes, suite.numTasks()) : suite.numTasks();
  report.records.resize(static_cast<size_t>(total));
  for (int k = 0; k < total; ++k)
    report.records[static_cast<size_t>(k)] = recordOf(suite.task(k));
  double batch_seconds = 0.0;
  for (int first = 0; first < total; first += p.batch_envs)
  {
    const auto t_batch = Clock::now();
    BatchRun(agent, suite, p, first, std::min(p.batch_envs, total - first), total, report).run(progress);
    batch_seconds += std::chrono::duration<double>(Clock::now() - t_batch).count();
  }
  if (p.single_env_timing > 0)
    timeSingleEnvironment(agent, suite, p, report);
  report.tally();
  report.seconds = std::chrono::duration<double>(Clock::now() - t_start).count();
  report.episode_seconds_mean = batch_seconds / total;
  return report;
}

}  // namespace eval
}  // namespace pldm
