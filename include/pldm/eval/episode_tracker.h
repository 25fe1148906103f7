#pragma once
/// @file episode_tracker.h
/// Scores goal-reaching episodes one step at a time, with the same rules as evaluateTwoRooms (success when the
/// true position is ever within the success distance of the goal), for evaluations that do not own the loop, e.g.
/// the ROS experiment runner, which watches a simulator node.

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
  /// `record_path`: keep every observed position (and accept a planned path) in the record.
  EpisodeTracker(const std::array<double, 2>& start, const std::array<double, 2>& goal, double success_distance,
                 bool record_path);
  /// The true position after `step` steps (0 = the start); positions must come in step order.
  void observe(int step, const std::array<double, 2>& position);
  /// The first plan through the probe (pixels), for the report.
  void setPlannedPath(const std::vector<std::array<float, 2>>& path);
  bool success() const { return record_.success; }
  /// The record so far (final_distance is the last observed distance).
  const EpisodeRecord& record() const { return record_; }

private:
  EpisodeRecord record_;
  double success_distance_;
  bool record_path_;
};

/// Aggregates finished episodes into a report (success rate, mean steps to success, latency percentiles), as
/// evaluateTwoRooms fills it. `replan_ms` holds one latency per re-plan; `episode_seconds` one wall time per episode.
EvalReport summarizeEpisodes(std::vector<EpisodeRecord> records, std::vector<double> replan_ms,
                             const std::vector<double>& episode_seconds, int threads);

}  // namespace eval
}  // namespace pldm
