#pragma once
/// @file goal_sampler.h
/// OGBench's goal-conditioned sampling over a dataset of trajectories (impls/utils/datasets.py: GCDataset and
/// HGCDataset, docs/baselines.md): current states, their successors, and goals that are the current state, a future
/// state of the same trajectory (uniform or geometric) or any state of the dataset, mixed with given probabilities.
/// Torch-free; every draw comes from the caller's Rng, so a batch is a function of its seed.

#include "pldm/common/rng.h"

#include <cstdint>
#include <string>
#include <vector>

namespace pldm
{
namespace methods
{
/// One goal distribution: the three probabilities sum to 1 (GoalMix::check).
struct GoalMix
{
  double p_curgoal = 0.0;     ///< the goal is the current state itself
  double p_trajgoal = 1.0;    ///< a future state of the current state's trajectory
  double p_randomgoal = 0.0;  ///< a uniformly drawn state of the dataset
  bool geom_sample = false;   ///< future offsets ~ Geometric(1 - discount) on {1, 2, ...}; else uniform over the future
  /// Empty if the probabilities are non-negative and sum to 1 (to 1e-6), else why not, naming `what`.
  std::string check(const std::string& what) const;
};

/// Index arithmetic over trajectories stored back to back; row r's successor is r + 1 within its trajectory.
class GoalSampler
{
public:
  /// `starts`: the first row of each trajectory, then the row count (TrajectoryDataset::starts). Throws
  /// std::invalid_argument if it is not increasing or no trajectory has two rows.
  explicit GoalSampler(std::vector<int64_t> starts);

  int64_t rows() const { return starts_.back(); }
  /// The last row of row `r`'s trajectory.
  int64_t finalRow(int64_t r) const;
  /// A uniformly drawn row that has a successor (not a trajectory's last row).
  int64_t sampleState(Rng& rng) const;
  /// A uniformly drawn row of the whole dataset.
  int64_t sampleAny(Rng& rng) const { return rng.uniformInt(0, rows() - 1); }
  /// A future row of `r`'s trajectory: r + k with k ~ Geometric(1 - discount) (P(k) = (1 - discount) discount^(k-1)),
  /// capped at the trajectory's last row, when `geom`; else uniform over [r + 1, last] (r itself when r is last).
  int64_t sampleFuture(int64_t r, bool geom, double discount, Rng& rng) const;
  /// A goal row for current row `r` from `mix` (OGBench's order of draws: the future or random goal first, then
  /// whether the goal is the current state).
  int64_t sampleGoal(int64_t r, const GoalMix& mix, double discount, Rng& rng) const;
  /// min(r + k, last row of r's trajectory).
  int64_t ahead(int64_t r, int64_t k) const;

private:
  std::vector<int64_t> starts_;
  std::vector<int64_t> valid_;  // rows with a successor, for sampleState
};

}  // namespace methods
}  // namespace pldm
