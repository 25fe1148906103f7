#include "pldm/eval/report.h"

#include <algorithm>
#include <cmath>

namespace pldm
{
namespace eval
{
double percentile(std::vector<double> v, double q)
{
  if (v.empty())
    return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos)), hi = static_cast<size_t>(std::ceil(pos));
  return v[lo] + (v[hi] - v[lo]) * (pos - static_cast<double>(lo));
}

EpisodeRecord recordOf(const env::Task& task)
{
  EpisodeRecord r;
  r.start = task.start;
  r.goal = task.goal;
  r.group = task.group;
  r.info = task.info;
  return r;
}

void EvalReport::tally()
{
  episodes = static_cast<int>(records.size());
  successes = 0;
  groups.clear();
  double steps = 0.0;
  mean_min_distance = 0.0;
  for (const auto& r : records)
  {
    mean_min_distance += r.min_distance / static_cast<double>(records.size());
    if (r.success)
    {
      ++successes;
      if (objective == env::Objective::kReach)
        steps += r.steps_to_success;
    }
    if (r.group.empty())
      continue;
    auto& g = groups[r.group];
    ++g.episodes;
    g.successes += r.success ? 1 : 0;
    for (auto it = r.info.begin(); it != r.info.end(); ++it)
      if (it.value().is_number())
        g.means[it.key()] += it.value().get<double>();
  }
  for (auto& kv : groups)
  {
    kv.second.success_rate = static_cast<double>(kv.second.successes) / kv.second.episodes;
    for (auto& m : kv.second.means)
      m.second /= kv.second.episodes;
  }
  success_rate = episodes ? static_cast<double>(successes) / episodes : 0.0;
  mean_steps_to_success = successes ? steps / successes : 0.0;
}

nlohmann::json EvalReport::toJson(bool with_paths) const
{
  nlohmann::json eps = nlohmann::json::array();
  for (const auto& r : records)
  {
    nlohmann::json e = r.info;
    if (!r.group.empty())
      e["group"] = r.group;
    e["start"] = r.start;
    e["goal"] = r.goal;
    e["success"] = r.success;
    if (objective == env::Objective::kAvoid)
      e["steps_to_failure"] = r.steps_to_failure;
    else
      e["steps_to_success"] = r.steps_to_success;
    e["min_distance"] = r.min_distance;
    e["final_distance"] = r.final_distance;
    if (with_paths && !r.path.empty())
      e["path"] = r.path;
    if (with_paths && !r.planned_path.empty())
      e["planned_path"] = r.planned_path;
    if (with_paths && !r.target_path.empty())
      e["target_path"] = r.target_path;
    eps.push_back(e);
  }
  nlohmann::json g = nlohmann::json::object();
  for (const auto& kv : groups)
  {
    nlohmann::json gj = {{"episodes", kv.second.episodes},
                         {"successes", kv.second.successes},
                         {"success_rate", kv.second.success_rate}};
    for (const auto& m : kv.second.means)
      gj["mean_" + m.first] = m.second;
    g[kv.first] = gj;
  }
  return {{"env", env},
          {"method", method},
          {"objective", objective == env::Objective::kAvoid ? "avoid" : "reach"},
          {"mean_distance_by_step", mean_distance_by_step},
          {"success_rate", success_rate},
          {"episodes", episodes},
          {"successes", successes},
          {"mean_steps_to_success", mean_steps_to_success},
          {"mean_min_distance", mean_min_distance},
          {"groups", g},
          // Explicit names: a call plans every robot of a batch together; per robot is a call over its robots.
          {"replan_ms_per_call_median", percentile(replan_ms, 0.5)},
          {"replan_ms_per_call_p95", percentile(replan_ms, 0.95)},
          {"replan_ms_per_robot_median", percentile(replan_ms_per_env, 0.5)},
          {"replan_ms_per_robot_p95", percentile(replan_ms_per_env, 0.95)},
          // The same figures under their earlier names (per call, per env), which existing reports and scripts read.
          {"replan_ms_median", percentile(replan_ms, 0.5)},
          {"replan_ms_p95", percentile(replan_ms, 0.95)},
          {"replan_ms_per_env_median", percentile(replan_ms_per_env, 0.5)},
          {"replan_ms_per_env_p95", percentile(replan_ms_per_env, 0.95)},
          {"encode_ms_median", percentile(encode_ms, 0.5)},
          {"replan_calls", replan_ms.size()},
          {"single_env_replan_ms_median", percentile(single_env_replan_ms, 0.5)},
          {"single_env_replan_ms_p95", percentile(single_env_replan_ms, 0.95)},
          {"single_env_replan_ms", single_env_replan_ms},
          {"single_env_replan_cpu_ms_median", percentile(single_env_replan_cpu_ms, 0.5)},
          {"single_env_replan_cpu_ms_p95", percentile(single_env_replan_cpu_ms, 0.95)},
          {"seconds", seconds},
          {"episode_seconds_mean", episode_seconds_mean},
          {"threads", threads},
          {"episode_results", eps}};
}

}  // namespace eval
}  // namespace pldm
