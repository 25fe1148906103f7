#pragma once
/// @file trials.h
/// Planning-trial sets from files: a trial config (config/point_maze/eval/{ood_5maps,heldout_40}.yaml, generated
/// deterministically from its seed) or a trials JSON written by pldm_maze_trials. Shared by the tool and the
/// evaluator so that both read the same knobs.

#include "pldm/envs/point_maze/layout.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace pldm
{
namespace env
{
/// A resolved trial set and where it came from.
struct MazeTrialSet
{
  std::string mode;         ///< ood | heldout | file | layout
  uint64_t seed = 0;
  std::string source;       ///< the file it was read or generated from
  nlohmann::json trial_config = nlohmann::json::object();
  std::vector<MazeTrial> trials;
};

/// Generates the trials a trial config describes; `seed_override` >= 0 replaces its seed. Rejects unknown keys.
MazeTrialSet trialsFromConfigFile(const std::string& path, int64_t seed_override = -1);
/// Reads `path`: a .json trials file (pldm_maze_trials output) or a .yaml trial config (generated).
MazeTrialSet loadTrialSet(const std::string& path, int64_t seed_override = -1);
/// `n` trials (group "layout") on `layout` alone, with the held-out protocol's starts and goals (the trial
/// generator's defaults) drawn from `seed`; D_min is measured against `train`. Mode "layout".
MazeTrialSet trialsOnLayout(const MazeLayout& layout, const std::vector<MazeLayout>& train, int n, uint64_t seed);
/// The trials file pldm_maze_trials writes (mode, seed, config_file, trial_config, trials).
nlohmann::json trialSetToJson(const MazeTrialSet& set);

}  // namespace env
}  // namespace pldm
