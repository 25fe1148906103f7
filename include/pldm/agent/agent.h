#pragma once
/// @file agent.h
/// The seam between a method and everything that runs one: the evaluator, the sweep runner and the ROS controller.
/// An Agent reaches goals in a batch of N environments from raw observations; PLDM (world model + MPPI) is one
/// implementation, a goal-conditioned policy another. Torch-free, so that tools and adapters include it cheaply.

#include "pldm/env/observation.h"

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace pldm
{
namespace agent
{
using env::ObservationBatch;

/// What the last act() call did.
struct ActTiming
{
  /// true: the call decided from the current observation (a re-plan, or a policy's forward pass), and its time is a
  /// decision latency (reports' replan_ms); false: the action came from a plan made earlier.
  bool planned = false;
  double encode_ms = 0.0;
  double total_ms = 0.0;  ///< the whole call
};

/// A goal-reaching agent for a batch of environments of one kind.
class Agent
{
public:
  virtual ~Agent() = default;
  /// The method's registry name ("pldm", "straight_line", ...).
  virtual std::string method() const = 0;
  /// Starts a batch of episodes. `episode_ids` seed per-episode random streams, so that an episode's actions do
  /// not depend on which episodes share its batch.
  virtual void reset(const std::vector<uint64_t>& episode_ids) = 0;
  /// Goal observations, one per episode.
  virtual void setGoals(const ObservationBatch& goals) = 0;
  /// Targets to keep away from instead of goals (the chase task), one observation per episode; called again
  /// whenever a target moves. Methods that can only reach goals refuse (the paper leaves them out of the chase).
  virtual void setAvoidTargets(const ObservationBatch& targets)
  {
    throw std::invalid_argument(method() + " reaches goals only: it cannot keep away from a target");
  }
  /// Whether act() at agent step `step` reads its observations; when false the evaluator passes an empty batch
  /// (a planner between re-plans executes its plan blind).
  virtual bool needsObservation(int step) const { return true; }
  /// Actions (one row per current episode, env units) for agent step `step` of the episodes, of which
  /// `steps_left` remain in their budget (a planner's horizon).
  virtual env::BatchMatrix act(const ObservationBatch& obs, int step, int steps_left) = 0;
  /// Keeps only the current episodes `rows` (indices into the current ones, in that order).
  virtual void retain(const std::vector<int64_t>& rows) = 0;
  virtual const ActTiming& lastTiming() const = 0;
  /// Where the agent expects each current episode to go (e.g. a plan through a position probe), in env position
  /// units; empty when it cannot tell.
  virtual std::vector<std::vector<std::array<float, 2>>> plannedPaths() const { return {}; }
  /// The method's settings, for reports.
  virtual nlohmann::json describe() const = 0;
};

}  // namespace agent
}  // namespace pldm
