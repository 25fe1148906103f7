#pragma once
/// @file evaluator.h
/// The one evaluator: any agent (agent/agent.h) on any environment's tasks (env/task_suite.h), batched so that
/// every episode of a batch is one agent call per step. Ground truth is used only to score; the agent sees the
/// observations the environment renders. Torch-free.

#include "pldm/agent/agent.h"
#include "pldm/env/task_suite.h"
#include "pldm/eval/report.h"

#include <cstdint>
#include <functional>

namespace pldm
{
namespace eval
{
/// The protocol's settings that do not depend on the environment.
struct EvalProtocol
{
  int max_steps = 200;      ///< agent steps per episode
  int replan_every = 1;     ///< the agent's re-planning period; decided episodes are dropped only at its multiples
  int batch_envs = 100;     ///< episodes run together
  int record_paths = 8;     ///< episodes whose true paths go into the report
  int max_episodes = 0;     ///< > 0: only the first N tasks
  /// Drop an episode once it has succeeded (success and steps to success are unchanged; the final distance is the
  /// one at which it stopped). The reference runs every step (false).
  bool stop_on_success = false;
  int single_env_timing = 0;  ///< extra single-environment calls timed at the full horizon (control-rate figure)
};

/// Where an evaluation stands: decided episodes (succeeded, or their batch finished) and agent steps done.
struct EvalProgress
{
  int decided = 0, episodes = 0;
  int64_t steps = 0, total_steps = 0;
};

/// Runs every task of `suite` (or the first protocol.max_episodes) with `agent`; `progress` is called after every
/// agent step. Throws std::invalid_argument on an empty suite or bad protocol, std::logic_error if the agent returns
/// actions of the wrong shape.
EvalReport evaluate(agent::Agent& agent, const env::TaskSuite& suite, const EvalProtocol& protocol,
                    const std::function<void(const EvalProgress&)>& progress = nullptr);

}  // namespace eval
}  // namespace pldm
