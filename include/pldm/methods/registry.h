#pragma once
/// @file registry.h
/// The method registry: one entry per method (PLDM, and every baseline or toy method beside it). An entry turns a
/// checkpoint of its method into an Agent for the environment the checkpoint was trained on, so that the one
/// evaluator, the sweep runner and the ROS nodes run any method without knowing which. This header only names the
/// types it hands out, so every stage may include it.

#include "pldm/common/registry.h"

#include <nlohmann/json.hpp>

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
namespace train
{
struct TrainConfig;
class Learner;
class TrainingDataSource;
}  // namespace train

namespace methods
{
/// What an agent is made from.
struct AgentRequest
{
  std::string checkpoint;                   ///< the method's checkpoint file
  const ConfigNode* config = nullptr;       ///< the eval config's root; a method reads its own section (`planner:`)
  std::shared_ptr<const plan::MpcEnv> io;   ///< the environment's conventions for this checkpoint
  int replan_every = 1;                     ///< the protocol's re-planning period (planners only)
  int action_dim = 0;                       ///< the tasks' action dimension
};

struct MethodEntry
{
  std::string name;     ///< as checkpoints record it (`method`)
  std::string summary;  ///< one line for listings and errors
  std::function<std::unique_ptr<agent::Agent>(const AgentRequest& request)> make_agent;
  /// false: the agent is made without a checkpoint (request.checkpoint and request.io are empty), e.g. the scripted
  /// floors `zero` and `random` (`pldm_eval --method`).
  bool needs_checkpoint = true;
  /// Whether its checkpoints are world models (train::loadModel reads them). The controller then plans through the
  /// model itself (avoidance, latent distances, probe paths, live planner knobs); for any other method it runs
  /// make_agent's agent, one observation per tick.
  bool world_model = false;
  /// The method's own sections of an eval config, resolved and validated without a checkpoint (PLDM: `planner`),
  /// as {section: settings}; a sweep validates and keys its runs with them before anything is trained. Null: none.
  std::function<nlohmann::json(const ConfigNode& root)> resolve_eval;
  /// Reads the method's own sections of a training config (PLDM: model, loss, probe) into `cfg`, with its checks;
  /// the config's generic sections (data, loader, optim, run) are already read. Null: the method reads none.
  std::function<void(const ConfigNode& root, train::TrainConfig& cfg)> read_training;
  /// The method's learner for a training run on `data` (`pldm_train` trains the config's `method:`). Null: the
  /// method is not trained (an oracle, a scripted agent).
  std::function<std::unique_ptr<train::Learner>(const train::TrainConfig& cfg, train::TrainingDataSource& data)>
      make_learner;
};

using MethodRegistry = Registry<MethodEntry>;

/// The process-wide registry.
MethodRegistry& registry();

/// Validates the sections of every registered method in an eval config (each method's resolve_eval), so that one
/// eval config serves every method and a typo in any section fails whichever method it evaluates.
void checkEvalSections(const ConfigNode& root);

/// Registers PLDM (library pldm_learning). The goal-conditioned baselines register by registerGcMethod with their
/// specs (gcrl/method.h; docs/baselines.md).
void registerPldm();
/// Registers the scripted floors `zero` and `random` (methods/scripted/scripted.h).
void registerScripted();

}  // namespace methods
}  // namespace pldm
