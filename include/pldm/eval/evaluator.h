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
using env::EvalProtocol;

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
