#pragma once
/// @file eval.h
/// The reference's Diverse-PointMaze MPC evaluation (docs/reference_implementation.md section 5.8): each trial starts at rest, at most
/// `max_steps` agent steps, re-planning every `replan_every` steps with horizon min(remaining, max_horizon); a trial
/// succeeds if after any agent step ||qpos - goal|| < success_distance (the physics' 0.5). Every trial of a batch
/// (each on its own layout) is planned together: one predictor call per horizon step for all environments and
/// samples. Ground truth is used only to score; the planner sees encoded observations and velocities.

#include "pldm/common/config.h"
#include "pldm/common/params.h"
#include "pldm/envs/point_maze/layout.h"
#include "pldm/envs/point_maze/render.h"
#include "pldm/envs/point_maze/env.h"
#include "pldm/envs/point_maze/trials.h"
#include "pldm/model/world_model.h"
#include "pldm/eval/evaluator.h"
#include "pldm/eval/report.h"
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
/// Evaluation protocol (`eval:` of config/point_maze/eval/mpc_*.yaml). Defaults are the reference's. The knobs are
/// declared once, in params() (eval.cpp).
struct MazeEvalConfig
{
  MazeEvalConfig() { params().defaults(*this); }
  std::string trials;       ///< trials JSON (pldm_maze_trials) or trial config YAML; relative to the config file
  int64_t trials_seed;      ///< >= 0 overrides a trial config's seed
  int max_trials;           ///< > 0: only the first N trials (reduced runs)
  int max_steps;            ///< agent steps per trial (reference 200 = 800 physics steps)
  int replan_every;         ///< reference 4
  int batch_envs;           ///< trials planned together (memory ~ batch_envs x samples x horizon)
  int record_paths;         ///< trials whose true paths go into the report
  int single_env_timing;    ///< extra single-environment re-plans timed at the full horizon (control-rate figure)
  /// A layout string or SET:INDEX (a shipped set in `layouts_dir`, e.g. eval_40:4): max_trials trials generated on
  /// this layout alone (the held-out protocol's starts and goals, seeded by trials_seed, else 0) instead of `trials`.
  std::string layout;
  std::string layouts_dir;    ///< the shipped sets `layout` and `train_layouts` name; relative to the config file
  std::string train_layouts;  ///< with `layout`: the set in layouts_dir that D_min is measured against
  double success_distance;    ///< > 0: scores with this distance instead of the physics' (0.5)

  static const Params<MazeEvalConfig>& params();
  /// Reads the table's knobs, then resolves `trials` and `layouts_dir` against `base_dir` (the config's folder).
  static MazeEvalConfig fromConfig(const ConfigNode& node, const std::string& base_dir);
  nlohmann::json toJson() const;
  EvalProtocol protocol() const;
  /// The trials this section names: those of `trials`, or, with `layout`, the ones generated on it.
  env::MazeTrialSet trialSet() const;
  /// `trained` (the checkpoint's physics) with this section's success distance, if it sets one.
  env::PointMazePhysics physics(const env::PointMazePhysics& trained) const;
};

/// Encodes uint8 RGB frames [N, 3, S, S] with velocities [N, 2] (raw values: the maze's identity normaliser).
torch::Tensor encodeMazeObservations(model::WorldModel& model, const uint8_t* frames, const float* velocities, int n,
                                     int size);

/// Runs the evaluation of `trials` with `planner` (reset per batch; each trial's random stream is seeded with its
/// index), through the one evaluator with the maze tasks and the PLDM agent. The planner's actions are in environment units
/// and are clipped to [-1, 1] per component before stepping, as d4rl does. `progress(done, total)` is called after
/// every agent step and counts agent steps over all trials (total = trials x max_steps).
EvalReport evaluateMaze(model::WorldModel model, plan::Planner& planner, const std::vector<env::MazeTrial>& trials,
                            const MazeEvalConfig& config, int max_horizon, const env::PointMazePhysics& physics,
                            const env::MazeCameraConfig& camera,
                            const std::function<void(int, int)>& progress = nullptr);

}  // namespace eval
}  // namespace pldm
