#pragma once
/// @file report.h
/// The one report type of every evaluation: any method, any environment, the core evaluator and the ROS
/// experiment runners alike (after OMPL's Benchmark, one results schema for every planner). Torch-free.

#include "pldm/env/task_suite.h"

#include <nlohmann/json.hpp>

#include <array>
#include <map>
#include <string>
#include <vector>

namespace pldm
{
namespace eval
{
/// The q-quantile (0..1) of `v` with linear interpolation; 0 for an empty vector.
double percentile(std::vector<double> v, double q);

/// One episode's outcome. Positions are in the environment's units (Two-Rooms pixels, maze qpos).
struct EpisodeRecord
{
  std::array<double, 2> start{}, goal{};
  std::string group;   ///< tallied separately in EvalReport::groups (maze: "heldout", "dmin_3"); empty: none
  /// The environment's description of the task, written into the report entry (maze: layout, ood_distance,
  /// block_distance); numeric fields are averaged per group as mean_<field>.
  nlohmann::json info = nlohmann::json::object();
  bool success = false;
  int steps_to_success = -1;  ///< first step within the success distance, -1 if never (kReach)
  int steps_to_failure = -1;  ///< first step within the catch distance, -1 if never (kAvoid: caught there)
  double min_distance = 0.0, final_distance = 0.0;
  std::vector<std::array<float, 2>> path;          ///< true positions (recorded episodes only)
  std::vector<std::array<float, 2>> planned_path;  ///< the agent's first plan (recorded episodes, if it has one)
  std::vector<std::array<float, 2>> target_path;   ///< the moving target's true positions (kAvoid, recorded episodes)
};

/// A record of `task` not yet run: its start, goal, group and info.
EpisodeRecord recordOf(const env::Task& task);

/// Success per group of episodes.
struct GroupResult
{
  int episodes = 0, successes = 0;
  double success_rate = 0.0;
  std::map<std::string, double> means;  ///< mean of each numeric info field over the group's episodes
};

/// The evaluation's results.
struct EvalReport
{
  std::string env, method;
  env::Objective objective = env::Objective::kReach;
  double success_rate = 0.0;
  int episodes = 0, successes = 0;
  double mean_steps_to_success = 0.0;  ///< kReach
  double mean_min_distance = 0.0;      ///< mean over the episodes of the closest approach to the goal (target)
  std::map<std::string, GroupResult> groups;
  std::vector<double> replan_ms;          ///< each planning call (observe + encode + plan), all envs of a batch
  std::vector<double> replan_ms_per_env;  ///< the same divided by the batch's environments
  std::vector<double> encode_ms;
  /// Mean over every episode of goalDistance() after each step (index 0: the start): the chase's distance curve.
  std::vector<double> mean_distance_by_step;
  std::vector<double> single_env_replan_ms;      ///< one environment, full horizon (EvalProtocol::single_env_timing)
  std::vector<double> single_env_replan_cpu_ms;  ///< the same as CPU time of the calling thread (load-independent)
  double seconds = 0.0;               ///< wall time of the whole evaluation
  double episode_seconds_mean = 0.0;  ///< batch wall time / environments
  int threads = 0;
  std::vector<EpisodeRecord> records;

  /// Recomputes episodes, successes, success_rate, mean_steps_to_success, mean_min_distance and the groups from `records` (the only
  /// source of truth).
  void tally();
  double replanMsMedian() const { return percentile(replan_ms, 0.5); }
  double replanMsP95() const { return percentile(replan_ms, 0.95); }
  /// `with_paths`: include the recorded paths.
  nlohmann::json toJson(bool with_paths = true) const;
};

}  // namespace eval
}  // namespace pldm
