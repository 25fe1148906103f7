#include "pldm/eval/episode_tracker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace pldm
{
namespace eval
{
EpisodeTracker::EpisodeTracker(const std::array<double, 2>& start, const std::array<double, 2>& goal,
                               double success_distance, bool record_path)
  : success_distance_(success_distance), record_path_(record_path)
{
  record_.start = start;
  record_.goal = goal;
  record_.min_distance = std::numeric_limits<double>::infinity();
}

void EpisodeTracker::observe(int step, const std::array<double, 2>& p)
{
  const double d = std::hypot(p[0] - record_.goal[0], p[1] - record_.goal[1]);
  record_.min_distance = std::min(record_.min_distance, d);
  record_.final_distance = d;
  if (d < success_distance_ && !record_.success)
  {
    record_.success = true;
    record_.steps_to_success = step;
  }
  if (record_path_)
    record_.path.push_back({static_cast<float>(p[0]), static_cast<float>(p[1])});
}

void EpisodeTracker::setPlannedPath(const std::vector<std::array<float, 2>>& path)
{
  if (record_path_)
    record_.planned_path = path;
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
