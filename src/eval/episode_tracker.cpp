#include "pldm/eval/episode_tracker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace pldm
{
namespace eval
{
EpisodeTracker::EpisodeTracker(const std::array<double, 2>& start, const std::array<double, 2>& goal,
                               double success_distance, bool record_path, env::Objective objective)
  : success_distance_(success_distance), record_path_(record_path), objective_(objective)
{
  record_.start = start;
  record_.goal = goal;
  record_.min_distance = std::numeric_limits<double>::infinity();
  record_.success = objective_ == env::Objective::kAvoid;  // uncaught until a step within the distance
}

void EpisodeTracker::observe(int step, const std::array<double, 2>& p)
{
  if (objective_ == env::Objective::kAvoid)
    throw std::logic_error("EpisodeTracker: an avoid episode is observed with the target's position");
  const double d = std::hypot(p[0] - record_.goal[0], p[1] - record_.goal[1]);
  if (d < success_distance_ && !record_.success)
  {
    record_.success = true;
    record_.steps_to_success = step;
  }
  keep(p, d);
}

void EpisodeTracker::observe(int step, const std::array<double, 2>& p, const std::array<double, 2>& target)
{
  if (objective_ != env::Objective::kAvoid)
    throw std::logic_error("EpisodeTracker: a goal episode is observed without a target");
  const double d = std::hypot(p[0] - target[0], p[1] - target[1]);
  if (d < success_distance_ && record_.steps_to_failure < 0)
  {
    record_.success = false;
    record_.steps_to_failure = step;
  }
  if (record_path_)
    record_.target_path.push_back({static_cast<float>(target[0]), static_cast<float>(target[1])});
  keep(p, d);
}

void EpisodeTracker::keep(const std::array<double, 2>& p, double d)
{
  record_.min_distance = std::min(record_.min_distance, d);
  record_.final_distance = d;
  distances_.push_back(d);
  if (record_path_)
    record_.path.push_back({static_cast<float>(p[0]), static_cast<float>(p[1])});
}

void EpisodeTracker::setPlannedPath(const std::vector<std::array<float, 2>>& path)
{
  if (record_path_)
    record_.planned_path = path;
}

std::vector<double> meanDistanceByStep(const std::vector<std::vector<double>>& distances)
{
  std::vector<double> sum, count;
  for (const auto& episode : distances)
    for (size_t t = 0; t < episode.size(); ++t)
    {
      if (sum.size() <= t)
      {
        sum.resize(t + 1, 0.0);
        count.resize(t + 1, 0.0);
      }
      sum[t] += episode[t];
      count[t] += 1.0;
    }
  for (size_t t = 0; t < sum.size(); ++t)
    sum[t] /= count[t];
  return sum;
}

EvalReport summarizeEpisodes(std::vector<EpisodeRecord> records, std::vector<double> replan_ms,
                             const std::vector<double>& episode_seconds, int threads)
{
  EvalReport r;
  r.records = std::move(records);
  r.tally();
  r.replan_ms = std::move(replan_ms);
  r.episode_seconds_mean = episode_seconds.empty()
                               ? 0.0
                               : std::accumulate(episode_seconds.begin(), episode_seconds.end(), 0.0) /
                                     static_cast<double>(episode_seconds.size());
  r.threads = threads;
  return r;
}

}  // namespace eval
}  // namespace pldm
