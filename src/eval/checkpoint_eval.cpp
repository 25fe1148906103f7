#include "pldm/eval/checkpoint_eval.h"

#include "pldm/agent/agent.h"
#include "pldm/common/hash.h"
#include "pldm/env/task_suite.h"
#include "pldm/envs/registry.h"
#include "pldm/methods/registry.h"
#include "pldm/plan/mpc_env.h"
#include "pldm/train/checkpoint.h"

#include <ATen/Parallel.h>
#include <yaml-cpp/yaml.h>


namespace pldm
{
namespace eval
{
ConfigNode loadEvalConfig(const std::string& path, const EvalOverrides& o)
{
  if (o.samples <= 0 && o.trials.empty())
    return path.empty() ? ConfigNode::empty("<defaults>") : ConfigNode::loadFile(path);
  // Overrides edit the document, so that the edited keys are validated like the file's own.
  YAML::Node y(YAML::NodeType::Map);
  if (!path.empty())
  {
    ConfigNode::loadFile(path);  // names the file on I/O and syntax errors
    y = YAML::LoadFile(path);
  }
  if (o.samples > 0)
    y["planner"]["num_samples"] = o.samples;
  if (!o.trials.empty())
    y["eval"]["trials"] = o.trials;
  YAML::Emitter out;
  out << y;
  return ConfigNode::loadString(out.c_str(), path.empty() ? "<defaults + overrides>" : path);
}

namespace
{
/// The protocol overrides that do not change how an agent is built (the re-planning period does).
void applyRunOverrides(const EvalOverrides& o, EvalProtocol& protocol)
{
  if (o.max_episodes > 0)
    protocol.max_episodes = o.max_episodes;
  if (o.batch_envs > 0)
    protocol.batch_envs = o.batch_envs;
}

/// Runs `agent` on `tasks` and returns the report with the tasks' provenance and the agent's settings.
nlohmann::json runAndReport(agent::Agent& agent, const env::TaskSuite& tasks, const EvalProtocol& protocol,
                            const nlohmann::json& provenance,
                            const std::function<void(const EvalProgress&)>& progress)
{
  EvalReport report = evaluate(agent, tasks, protocol, progress);
  report.threads = at::get_num_threads();
  nlohmann::json j = report.toJson();
  for (auto it = provenance.begin(); it != provenance.end(); ++it)
    j[it.key()] = it.value();
  j["agent"] = agent.describe();
  if (!provenance.value("trials_source", std::string()).empty())
    j["trials_hash"] = fileHash(provenance.at("trials_source").get<std::string>());
  return j;
}
}  // namespace

nlohmann::json evaluateCheckpoint(const std::string& checkpoint, const ConfigNode& root, const std::string& base_dir,
                                  const EvalOverrides& o, const std::function<void(const EvalProgress&)>& progress)
{
  const auto meta = train::readCheckpointMeta(checkpoint);
  const auto& environment = envs::registry().at(meta.env);
  const auto& method = methods::registry().at(meta.method);

  // The environment's tasks and protocol, then the method's agent; every key is read before anything runs. A
  // config error names the checkpoint's environment, since a config for another one fails here.
  EvalProtocol protocol;
  nlohmann::json provenance = nlohmann::json::object();
  std::unique_ptr<env::TaskSuite> tasks;
  std::unique_ptr<agent::Agent> agent;
  try
  {
    tasks = environment.tasks(root.child("eval"), base_dir, meta.config, protocol, provenance);
    if (o.replan_every > 0)
      protocol.replan_every = o.replan_every;
    applyRunOverrides(o, protocol);
    methods::AgentRequest request;
    request.checkpoint = checkpoint;
    request.config = &root;
    request.io = environment.io(meta.config, meta.normalizer, plan::MpcUnits{});
    request.replan_every = protocol.replan_every;
    request.action_dim = tasks->actionDim();
    agent = method.make_agent(request);
    methods::checkEvalSections(root);
    root.checkNoUnknownKeys();
  }
  catch (const ConfigError& e)
  {
    throw ConfigError(fmt::format("{} is a {} checkpoint of {}: {}", checkpoint, meta.env, meta.method, e.what()));
  }

  nlohmann::json j = runAndReport(*agent, *tasks, protocol, provenance, progress);
  j["checkpoint"] = checkpoint;
  j["checkpoint_hash"] = fileHash(checkpoint);
  j["training_step"] = meta.step;
  if (meta.config.contains("model"))
    j["model"] = meta.config.at("model");
  return j;
}

namespace
{
/// The environment's tasks for a run with no model (its defaults stand in for a checkpoint's training config), with
/// the command line's re-planning period.
std::unique_ptr<env::TaskSuite> tasksWithoutModel(const envs::EnvEntry& environment, const ConfigNode& root,
                                                  const std::string& base_dir, const EvalOverrides& o,
                                                  EvalProtocol& protocol, nlohmann::json& provenance)
{
  auto tasks = environment.tasks(root.child("eval"), base_dir, nlohmann::json(), protocol, provenance);
  if (o.replan_every > 0)
    protocol.replan_every = o.replan_every;
  return tasks;
}
}  // namespace

nlohmann::json evaluateScripted(const std::string& method_name, const std::string& env_name, const ConfigNode& root,
                                const std::string& base_dir, const EvalOverrides& o,
                                const std::function<void(const EvalProgress&)>& progress)
{
  const auto& environment = envs::registry().at(env_name);
  const auto& method = methods::registry().at(method_name);
  if (method.needs_checkpoint)
    throw std::invalid_argument(fmt::format("method `{}` needs a checkpoint (--checkpoint)", method_name));
  EvalProtocol protocol;
  nlohmann::json provenance = nlohmann::json::object();
  auto tasks = tasksWithoutModel(environment, root, base_dir, o, protocol, provenance);
  applyRunOverrides(o, protocol);
  methods::AgentRequest request;
  request.config = &root;
  request.replan_every = protocol.replan_every;
  request.action_dim = tasks->actionDim();
  auto agent = method.make_agent(request);
  methods::checkEvalSections(root);
  root.checkNoUnknownKeys();
  return runAndReport(*agent, *tasks, protocol, provenance, progress);
}

nlohmann::json evaluateSimulator(const std::string& env_name, const ConfigNode& root, const std::string& base_dir,
                                 const EvalOverrides& o, int threads,
                                 const std::function<void(const EvalProgress&)>& progress)
{
  const auto& environment = envs::registry().at(env_name);
  if (!environment.simulator_agent)
    throw std::invalid_argument(fmt::format("env `{}` has no simulator planner (--planner-model simulator)", env_name));
  EvalProtocol protocol;
  nlohmann::json provenance = nlohmann::json::object();
  auto tasks = tasksWithoutModel(environment, root, base_dir, o, protocol, provenance);
  envs::SimulatorRequest request;
  request.config = &root;
  request.tasks = tasks.get();
  request.replan_every = protocol.replan_every;
  request.threads = threads;
  auto agent = environment.simulator_agent(request, protocol, provenance);
  applyRunOverrides(o, protocol);  // after the agent's own run settings, so that the command line wins
  root.checkNoUnknownKeys();
  nlohmann::json j = runAndReport(*agent, *tasks, protocol, provenance, progress);
  j["threads"] = threads;  // simulator shards; the planner itself runs on the torch threads
  return j;
}

}  // namespace eval
}  // namespace pldm
