#pragma once
/// @file registry.h
/// The method registry: one entry per method (PLDM, and every baseline or toy method beside it). An entry turns a
/// checkpoint of its method into an Agent for the environment the checkpoint was trained on, so that the one
/// evaluator, the sweep runner and the ROS nodes run any method without knowing which. This header only names the
/// types it hands out, so every stage may include it.

#include "pldm/common/registry.h"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace pldm
{
class ConfigNode;
namespace agent
{
class Agent;
}
namespace plan
{
class MpcEnv;
}

namespace methods
{
/// What an agent is made from.
struct AgentRequest
{
  std::string checkpoint;                   ///< the method's checkpoint file
  const ConfigNode* config = nullptr;       ///< the eval config's root; a method reads its own section (`planner:`)
  std::shared_ptr<const plan::MpcEnv> io;   ///< the environment's conventions for this checkpoint
  int replan_every = 1;                     ///< the protocol's re-planning period (planners only)
};

struct MethodEntry
{
  std::string name;     ///< as checkpoints record it (`method`)
  std::string summary;  ///< one line for listings and errors
  std::function<std::unique_ptr<agent::Agent>(const AgentRequest& request)> make_agent;
};

using MethodRegistry = Registry<MethodEntry>;

/// The process-wide registry.
MethodRegistry& registry();

/// Registers PLDM (library pldm_learning).
void registerPldm();

}  // namespace methods
}  // namespace pldm
