#pragma once
/// @file checkpoint_eval.h
/// What `pldm_eval` does for a checkpoint, for any registered method on any registered environment: the method's
/// agent (methods/registry.h) runs the environment's tasks (envs/registry.h) through the one evaluator. The tool
/// adds only argument parsing, the seed aggregate and the file; tests call this directly.

#include "pldm/common/config.h"
#include "pldm/eval/evaluator.h"
#include "pldm/eval/report.h"

#include <nlohmann/json.hpp>

#include <functional>
#include <string>

namespace pldm
{
namespace eval
{
/// Command-line overrides of an eval config (0 / empty: keep the file's value).
struct EvalOverrides
{
  int max_episodes = 0;  ///< only the first N tasks
  int replan_every = 0;
  int batch_envs = 0;
  int samples = 0;       ///< planner.num_samples
  std::string trials;    ///< eval.trials (environments whose tasks come from a file)
};

/// The eval config `path` (planner: and eval:; empty = every default) with the file-level overrides applied.
ConfigNode loadEvalConfig(const std::string& path, const EvalOverrides& overrides);

/// One checkpoint's evaluation. `root` is loadEvalConfig's result (its unknown keys are rejected before anything
/// runs); relative paths in it resolve against `base_dir`. Returns the report: EvalReport's JSON plus the
/// checkpoint's provenance (file hash, training step, model, method) and the tasks' (`trials_source`, geometry, ...).
nlohmann::json evaluateCheckpoint(const std::string& checkpoint, const ConfigNode& root, const std::string& base_dir,
                                  const EvalOverrides& overrides,
                                  const std::function<void(const EvalProgress&)>& progress = nullptr);

/// A method that takes no checkpoint (the scripted floors `zero` and `random`) on environment `env`'s tasks
/// (`pldm_eval --method`); the same report as evaluateCheckpoint, without the checkpoint's fields. Throws
/// std::invalid_argument for a method that needs a checkpoint.
nlohmann::json evaluateScripted(const std::string& method, const std::string& env, const ConfigNode& root,
                                const std::string& base_dir, const EvalOverrides& overrides,
                                const std::function<void(const EvalProgress&)>& progress = nullptr);

/// The planner of the eval config through environment `env`'s true simulator instead of a learned model
/// (`pldm_eval --planner-model simulator`): the bound a perfect model would give this planner. Throws for an
/// environment without one. `threads` simulator shards step in parallel. Returns the same report as
/// evaluateCheckpoint, without the checkpoint's fields.
nlohmann::json evaluateSimulator(const std::string& env, const ConfigNode& root, const std::string& base_dir,
                                 const EvalOverrides& overrides, int threads,
                                 const std::function<void(const EvalProgress&)>& progress = nullptr);

}  // namespace eval
}  // namespace pldm
