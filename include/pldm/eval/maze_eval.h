#pragma once
/// @file maze_eval.h
/// The reference's Diverse-PointMaze MPC evaluation (pldm_reference.md 5.8): each trial starts at rest, at most
/// `max_steps` agent steps, re-planning every `replan_every` steps with horizon min(remaining, max_horizon); a trial
/// succeeds if after any agent step ||qpos - goal|| < success_distance (the physics' 0.5). Every trial of a batch
/// (each on its own layout) is planned together: one predictor call per horizon step for all environments and
/// samples. Ground truth is used only to score; the planner sees encoded observations and velocities.

#include "pldm/common/config.h"
#include "pldm/env/maze_layout.h"
#include "pldm/env/maze_render.h"
#include "pldm/env/point_maze.h"
#include "pldm/model/world_model.h"
#include "pldm/plan/planner.h"

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include <array>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace pldm
{
namespace eval
{
/// Evaluation protocol (`eval:` of config/point_maze/eval/mpc_*.yaml). Defaults are the reference's.
struct MazeEvalConfig
{
  std::string trials;       ///< trials JSON (pldm_maze_trials) or trial config YAML; relative to the config file
  int64_t trials_seed = -1; ///< >= 0 overrides a trial config's seed
  int max_trials = 0;       ///< > 0: only the first N trials (reduced runs)
  int max_steps = 200;      ///< agent steps per trial (reference 200 = 800 physics steps)
  int replan_every = 4;     ///< reference 4
  int batch_envs = 200;     ///< trials planned together (memory ~ batch_envs x samples x horizon)
  int record_paths = 1000;  ///< trials whose true paths go into the report
  int single_env_timing = 10;  ///< extra single-environment re-plans timed at the full horizon (control-rate figure)

  static MazeEvalConfig fromConfig(const ConfigNode& node, const std::string& base_dir);
  nlohmann::json toJson() const;
};

/// One trial's outcome.
struct MazeTrialRecord
{
  env::MazeTrial trial;
  bool success = false;
  int steps_to_success = -1;  ///< first agent step within the success distance, -1 if never
  double min_distance = 0.0, final_distance = 0.0;
  std::vector<std::array<float, 2>> path;  ///< true qpos after every agent step (recorded trials only)
};

/// Success per group (e.g. "heldout", "train", "dmin_3").
struct MazeGroupResult
{
  int trials = 0, successes = 0;
  double success_rate = 0.0;
  double mean_ood_distance = 0.0;
};

/// The evaluation's results.
struct MazeEvalReport
{
  double success_rate = 0.0;
  int trials = 0, successes = 0;
  std::map<std::string, MazeGroupResult> groups;
  std::vector<double> replan_ms;         ///< each batched planner call (encode + plan), all environments of a batch
  std::vector<double> replan_ms_per_env; ///< the same divided by the batch's environments
  std::vector<double> single_env_replan_ms;  ///< one environment, full horizon (MazeEvalConfig::single_env_timing)
  std::vector<double> single_env_replan_cpu_ms;  ///< the same as CPU time of the calling thread (load-independent)
  std::vector<double> encode_ms;
  double seconds = 0.0;
  int threads = 0;
  std::vector<MazeTrialRecord> records;

  /// Recomputes trials, successes, success_rate and the per-group results from `records` (the only source of truth).
  void tallyRecords();
  nlohmann::json toJson() const;
};

/// Encodes uint8 RGB frames [N, 3, S, S] with velocities [N, 2] (raw values: the maze's identity normaliser).
torch::Tensor encodeMazeObservations(model::WorldModel& model, const uint8_t* frames, const float* velocities, int n,
                                     int size);

/// Runs the evaluation of `trials` with `planner` (reset per batch). The planner's actions are in environment units
/// and are clipped to [-1, 1] per component before stepping, as d4rl does. `progress(done, total)` is called after
/// every agent step and counts agent steps over all trials (total = trials x max_steps).
MazeEvalReport evaluateMaze(model::WorldModel model, plan::Planner& planner, const std::vector<env::MazeTrial>& trials,
                            const MazeEvalConfig& config, int max_horizon, const env::PointMazePhysics& physics,
                            const env::MazeCameraConfig& camera,
                            const std::function<void(int, int)>& progress = nullptr);

}  // namespace eval
}  // namespace pldm
