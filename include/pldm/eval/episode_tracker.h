#pragma once
/// @file episode_tracker.h
/// Scores episodes one step at a time with the core evaluator's rules, for evaluations that do not own the loop,
/// e.g. the ROS experiment runner, which watches a simulator node. kReach: success once the true position comes
/// within the distance of the goal. kAvoid (the chase): the goal is a moving target, given with every position;
/// the first step within the distance of it is the catch, and the episode succeeds if there is none.

#include "pldm/eval/report.h"

#include <array>
#include <vector>

namespace pldm
{
namespace eval
{
/// One episode's scorer.
class EpisodeTracker
{
public:
  /// `record_path`: keep every observed position (and accept a planned path) in the record. For kAvoid, `goal` is
  /// the target's start.
  EpisodeTracker(const std::array<double, 2>& start, const std::array<double, 2>& goal, double success_distance,
                 bool record_path, env::Objective objective = env::Objective::kReach);
  /// The true position after `step` steps (0 = the start); positions must come in step order (kReach).
  void observe(int step, const std::array<double, 2>& position);
  /// The true position and the moving target's after `step` steps (kAvoid; the target is then recorded too).
  void observe(int step, const std::array<double, 2>& position, const std::array<double, 2>& target);
  /// The first plan through the probe (pixels), for the report.
  void setPlannedPath(const std::vector<std::array<float, 2>>& path);
  bool success() const { return record_.success; }
  /// Whether the outcome is settled: kReach once it succeeded; kAvoid never before its last step (as the core
  /// evaluator, which runs every chase to its end).
  bool decided() const { return objective_ == env::Objective::kReach && record_.success; }
  /// The record so far (final_distance is the last observed distance).
  const EpisodeRecord& record() const { return record_; }
  /// The distance after each observed step, in order (the report's mean_distance_by_step).
  const std::vector<double>& distances() const { return distances_; }

private:
  void keep(const std::array<double, 2>& position, double distance);

  EpisodeRecord record_;
  std::vector<double> distances_;
  double success_distance_;
  bool record_path_;
  env::Objective objective_;
};

/// The mean over episodes of their distance after each step (index 0: the start), each step over the episodes
/// that reached it: EvalReport::mean_distance_by_step from EpisodeTracker::distances().
std::vector<double> meanDistanceByStep(const std::vector<std::vector<double>>& distances);

/// Aggregates finished episodes into a report (success rate, mean steps to success, latency percentiles), as
/// evaluateTwoRooms fills it. `replan_ms` holds one latency per re-plan; `episode_seconds` one wall time per episode.
EvalReport summarizeEpisodes(std::vector<EpisodeRecord> records, std::vector<double> replan_ms,
                             const std::vector<double>& episode_seconds, int threads);

}  // namespace eval
}  // namespace pldm
