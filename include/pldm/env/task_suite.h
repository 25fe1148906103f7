#pragma once
/// @file task_suite.h
/// An environment's evaluation tasks, as the one evaluator (eval/evaluator.h) runs them for any agent: where each
/// episode starts, what it must reach, the observations an agent sees and the distance that scores it. One
/// implementation per environment; nothing here knows about methods. Torch-free.

#include "pldm/env/env.h"
#include "pldm/env/observation.h"

#include <nlohmann/json.hpp>

#include <array>
#include <memory>
#include <string>

namespace pldm
{
namespace env
{
/// What an episode asks of the agent.
enum class Objective
{
  kReach,  ///< reach the goal: success once goalDistance() falls below successDistance()
  kAvoid   ///< keep away from a moving target (the chase): success if goalDistance() never falls below it
};

/// One evaluation task. Positions are in the environment's units (for kAvoid, `goal` is the target's start).
struct Task
{
  std::array<double, 2> start{}, goal{};
  std::string group;  ///< tallied separately (maze: "heldout", "dmin_3"); empty: none
  nlohmann::json info = nlohmann::json::object();  ///< the environment's description (maze: layout, distances)
};

/// N tasks being run, one environment each.
class EpisodeBatch
{
public:
  virtual ~EpisodeBatch() = default;
  virtual int size() const = 0;
  /// Every episode's goal observation (the agent rendered at its goal, at rest); for kAvoid, the target's current
  /// observation (it moves with every step()).
  virtual void goals(ObservationBatch& out) = 0;
  /// Every episode's current observation.
  virtual void observe(ObservationBatch& out) = 0;
  /// Applies one action per episode (size() x action dim, env units), then moves a moving target. Throws on a
  /// non-finite action.
  virtual void step(const BatchMatrix& actions) = 0;
  /// The agent's true position (env units).
  virtual std::array<double, 2> position(int i) const = 0;
  /// The true distance to the goal (kAvoid: to the target) that scores the episode (env units).
  virtual double goalDistance(int i) const = 0;
  /// The moving target's true position, for the report's paths (kAvoid only; read for no other objective).
  virtual std::array<double, 2> targetPosition(int i) const { return {0.0, 0.0}; }
};

/// How tasks are run, whatever the environment and the agent (`eval:` of an eval config).
struct EvalProtocol
{
  int max_steps = 200;      ///< agent steps per episode
  int replan_every = 1;     ///< the agent's re-planning period; decided episodes are dropped only at its multiples
  int batch_envs = 100;     ///< episodes run together
  int record_paths = 8;     ///< episodes whose true paths go into the report
  int max_episodes = 0;     ///< > 0: only the first N tasks
  /// Drop an episode once it has succeeded (kReach only; success and steps to success are unchanged, the final
  /// distance is the one at which it stopped). The reference runs every step (false).
  bool stop_on_success = false;
  int single_env_timing = 0;  ///< extra single-environment calls timed at the full horizon (control-rate figure)
};

/// The run settings every environment's eval section names alike (max_steps, replan_every, batch_envs,
/// record_paths), copied from its config `c`; the environment sets the rest.
template <class C>
EvalProtocol commonProtocol(const C& c)
{
  EvalProtocol p;
  p.max_steps = c.max_steps;
  p.replan_every = c.replan_every;
  p.batch_envs = c.batch_envs;
  p.record_paths = c.record_paths;
  return p;
}

/// An environment's task set.
class TaskSuite
{
public:
  virtual ~TaskSuite() = default;
  virtual std::string env() const = 0;
  virtual int numTasks() const = 0;
  virtual const Task& task(int k) const = 0;
  virtual int actionDim() const = 0;
  /// Starts tasks first .. first + n - 1 (each batch is a function of its tasks and `first` alone).
  virtual std::unique_ptr<EpisodeBatch> start(int first, int n) const = 0;
  virtual Objective objective() const { return Objective::kReach; }
  /// kReach: an episode succeeds when goalDistance() falls below this; kAvoid: it fails (is caught) when it does.
  virtual double successDistance() const = 0;
  /// Whether the start itself may count as success (Two-Rooms: yes; the maze: only after a step, as d4rl).
  virtual bool successAtStart() const = 0;
};

}  // namespace env
}  // namespace pldm
