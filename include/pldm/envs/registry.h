#pragma once
/// @file registry.h
/// The environment registry (after mujoco_mpc's task list): one entry per environment, holding every factory the
/// generic stages need from it. Generic code looks an environment up by the name a config or a checkpoint records;
/// no code outside an environment's folder compares environment names. This header only names the types it hands
/// out, so every stage may include it.
///
/// Adding an environment: write its folder (include/pldm/envs/<name>/, src/envs/<name>/), give it an entry, and
/// register the entry (pldm::registerBuiltins() for shipped ones, builtins.h; registry().add for a program's own). docs/architecture.md
/// walks through a toy one.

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
namespace data
{
struct Normalizer;
}
namespace env
{
class TaskSuite;
struct EvalProtocol;
}  // namespace env
namespace plan
{
class MpcEnv;
struct MpcUnits;
}  // namespace plan
namespace train
{
struct TrainConfig;
struct CheckpointMeta;
class TrainingDataSource;
}  // namespace train

namespace envs
{
/// What `pldm_generate` asks of an environment: a dataset written from the dataset config `config`.
struct GenerateRequest
{
  const ConfigNode* config = nullptr;  ///< the dataset config's root (its `env:` key already read)
  std::string config_file;             ///< recorded in the dataset's metadata
  std::string base_dir;                ///< resolves the config's relative paths
  std::string output;                  ///< the .npz to write (atomically)
  int64_t seed = -1;                   ///< >= 0: overrides the config's seed
  int64_t transitions = -1;            ///< > 0: overrides the config's transition count
  bool store_images = false;           ///< also store rendered frames (environments that render on load)
  std::function<void(int64_t done, int64_t total)> progress;  ///< in the unit `EnvEntry::generate_unit` names
  std::function<void(const std::string& line)> log;           ///< what is about to be generated (may be null)
};

/// What an environment's planner-with-the-true-simulator is made from (`pldm_eval --planner-model simulator`).
struct SimulatorRequest
{
  const ConfigNode* config = nullptr;      ///< the eval config's root: `planner:` and the environment's own sections
  const env::TaskSuite* tasks = nullptr;   ///< the tasks it will run (made by `tasks` with no checkpoint config)
  int replan_every = 1;
  int threads = 1;                         ///< simulator shards stepped in parallel
};

/// Everything the generic stages need from one environment.
struct EnvEntry
{
  std::string name;     ///< as configs (`env:`) and checkpoints record it
  std::string summary;  ///< one line for listings and errors
  /// Config-time checks of a training config: throws ConfigError (via `root`) naming a knob the environment cannot
  /// take, before anything is generated or trained.
  std::function<void(const train::TrainConfig& cfg, const ConfigNode& root)> check_training;
  /// The trainer's data; may generate the dataset into `out_dir`. `prior` is the checkpoint being resumed, or null.
  std::function<std::unique_ptr<train::TrainingDataSource>(const train::TrainConfig& cfg, const std::string& out_dir,
                                                           const train::CheckpointMeta* prior)>
      data_source;
  /// The environment's conventions for a model trained on it (observation -> model input, units, commands), from
  /// the checkpoint's resolved config and normaliser.
  std::function<std::shared_ptr<const plan::MpcEnv>(const nlohmann::json& checkpoint_config,
                                                    const data::Normalizer& normalizer, const plan::MpcUnits& units)>
      io;
  /// The evaluation tasks of an eval config's `eval:` section (`base_dir` resolves its relative paths) for a model
  /// trained with `checkpoint_config` (null for a run with no model: the environment's defaults); fills `protocol` (the section's run settings, with the environment's
  /// defaults) and `resolved` (every key, for the report). Leaves unknown keys to the caller's check.
  std::function<std::unique_ptr<env::TaskSuite>(const ConfigNode& eval, const std::string& base_dir,
                                                const nlohmann::json& checkpoint_config, env::EvalProtocol& protocol,
                                                nlohmann::json& resolved)>
      tasks;
  /// Writes a dataset from a dataset config (`pldm_generate`); returns a summary for the tool's JSON line.
  std::function<nlohmann::json(const GenerateRequest& request)> generate;
  /// The resolved dataset config `generate` would write from (the request's seed and transitions applied), without
  /// generating anything: what a sweep compares to tell whether two runs train on the same data.
  std::function<nlohmann::json(const GenerateRequest& request)> dataset_config;
  /// The unit `generate` reports progress in ("trajectories", "episodes").
  std::string generate_unit = "episodes";
  /// Optional: MPC through the true simulator instead of a learned model, the planner's bound. May adjust the
  /// protocol (its batching, early stop) and add to `resolved`. Null when the environment offers none.
  std::function<std::unique_ptr<agent::Agent>(const SimulatorRequest& request, env::EvalProtocol& protocol,
                                              nlohmann::json& resolved)>
      simulator_agent;
};

using EnvRegistry = Registry<EnvEntry>;

/// The process-wide registry.
EnvRegistry& registry();

/// Registers Two-Rooms (library pldm_learning).
void registerTwoRooms();
/// Registers Diverse PointMaze (library pldm_maze_learning).
void registerPointMaze();
/// Registers Ant U-Maze (library pldm_ant_learning).
void registerAntUMaze();

}  // namespace envs
}  // namespace pldm
