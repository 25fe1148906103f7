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
  /// trained with `checkpoint_config`; fills `protocol` (the section's run settings, with the environment's
  /// defaults) and `resolved` (every key, for the report). Leaves unknown keys to the caller's check.
  std::function<std::unique_ptr<env::TaskSuite>(const ConfigNode& eval, const std::string& base_dir,
                                                const nlohmann::json& checkpoint_config, env::EvalProtocol& protocol,
                                                nlohmann::json& resolved)>
      tasks;
};

using EnvRegistry = Registry<EnvEntry>;

/// The process-wide registry.
EnvRegistry& registry();

/// Registers Two-Rooms (library pldm_learning).
void registerTwoRooms();
/// Registers Diverse PointMaze (library pldm_maze_learning).
void registerPointMaze();

}  // namespace envs
}  // namespace pldm
