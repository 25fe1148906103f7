// pldm_eval_maze: the reference's Diverse-PointMaze MPC evaluation (pldm_reference.md 5.8) of a point_maze checkpoint
// on held-out layouts or OOD groups. Writes a JSON report: success rate (overall and per group / D_min), per-trial
// records with paths, re-plan latency (batched, per environment, single environment), threads, resolved config,
// seeds and hashes of the checkpoint and the trials.

#include "pldm/env/maze_trials.h"
#include "pldm/eval/maze_eval.h"
#include "pldm/runtime/torch_runtime.h"
#include "pldm/train/checkpoint.h"
#include "tool_common.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

int main(int argc, char** argv)
{
  CLI::App app{"Evaluate a PointMaze PLDM checkpoint with latent MPPI (reference protocol: 200 steps, re-plan every 4)."};
  std::string checkpoint, config_path, output, trials_path;
  int threads = 1, max_trials = 0, batch_envs = 0, samples = 0;
  app.add_option("--checkpoint", checkpoint, "checkpoint.pt of a point_maze run")->required()->check(CLI::ExistingFile);
  app.add_option("--config", config_path, "eval config YAML (planner: and eval:), e.g. config/point_maze/eval/mpc_heldout.yaml")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--trials", trials_path, "override eval.trials (a trials JSON or a trial config YAML)")
      ->check(CLI::ExistingFile);
  app.add_option("--output", output, "report JSON path")->required();
  app.add_option("--max-trials", max_trials, "override eval.max_trials")->check(CLI::PositiveNumber);
  app.add_option("--batch-envs", batch_envs, "override eval.batch_envs")->check(CLI::PositiveNumber);
  app.add_option("--samples", samples, "override planner.num_samples (reduced runs)")->check(CLI::PositiveNumber);
  app.add_option("--threads", threads, "torch threads")->check(CLI::PositiveNumber);
  return pldm::tools::runTool("pldm_eval_maze", app, argc, argv, [&]() {
    namespace fs = std::filesystem;
    const auto info = pldm::runtime::initTorchRuntime({threads, true});
    pldm::ConfigNode root = pldm::ConfigNode::loadFile(config_path);
    auto planner_cfg = pldm::plan::MppiConfig::fromConfig(root.child("planner"));
    auto eval_cfg = pldm::eval::MazeEvalConfig::fromConfig(root.child("eval"), fs::path(config_path).parent_path().string());
    root.checkNoUnknownKeys();
    if (!trials_path.empty())
      eval_cfg.trials = trials_path;
    if (max_trials > 0)
      eval_cfg.max_trials = max_trials;
    if (batch_envs > 0)
      eval_cfg.batch_envs = batch_envs;
    if (samples > 0)
      planner_cfg.num_samples = samples;
    if (eval_cfg.trials.empty())
      root.child("eval").fail("trials", "is empty: name a trials JSON or a trial config (or pass --trials)");

    auto lm = pldm::train::loadModel(checkpoint);
    if (lm.meta.env != "point_maze")
      throw std::runtime_error(fmt::format("{}: a checkpoint for env `{}`, not point_maze (use pldm_eval for two_rooms)",
                                           checkpoint, lm.meta.env));
    if (!lm.meta.config.contains("maze"))
      throw std::runtime_error(fmt::format("{}: the checkpoint records no maze camera/physics (config.maze)", checkpoint));
    const auto& mz = lm.meta.config.at("maze");
    const auto camera = pldm::env::MazeCameraConfig::fromJson(mz.at("camera"));
    const auto physics = pldm::env::PointMazePhysics::fromJson(mz.at("physics"));
    const auto set = pldm::env::loadTrialSet(eval_cfg.trials, eval_cfg.trials_seed);
    const int n_trials = eval_cfg.max_trials > 0 ? std::min<int>(eval_cfg.max_trials, set.trials.size())
                                                 : static_cast<int>(set.trials.size());
    std::fprintf(stderr, "[pldm_eval_maze] %s: %d trials (%s, %s), %d samples, horizon <= %d, re-plan every %d, %s\n",
                 checkpoint.c_str(), n_trials, set.mode.c_str(), set.source.c_str(), planner_cfg.num_samples,
                 planner_cfg.max_horizon, eval_cfg.replan_every, pldm::runtime::describe(info).c_str());
    pldm::plan::MppiPlanner planner(lm.model, lm.meta.normalizer, planner_cfg);
    pldm::tools::ProgressLine progress("pldm_eval_maze", "trial-steps", 10.0);
    const auto r = pldm::eval::evaluateMaze(lm.model, planner, set.trials, eval_cfg, planner_cfg.max_horizon, physics,
                                            camera, std::ref(progress));
    nlohmann::json report = r.toJson();
    report["checkpoint"] = checkpoint;
    report["checkpoint_hash"] = pldm::tools::fileHash(checkpoint);
    report["training_step"] = lm.meta.step;
    report["model"] = lm.meta.config.at("model");
    report["training_layouts"] = mz.value("layouts", nlohmann::json::array());
    report["training_dataset"] = {{"name", mz.value("dataset", "")}, {"transitions", mz.value("transitions", 0)}};
    report["trials_source"] = set.source;
    report["trials_mode"] = set.mode;
    report["trials_seed"] = set.seed;
    report["trials_hash"] = pldm::tools::fileHash(set.source);
    report["planner_seed"] = planner_cfg.seed;
    report["config"] = {{"planner", planner_cfg.toJson()}, {"eval", eval_cfg.toJson()}};
    report["config_file"] = config_path;
    report["runtime"] = pldm::runtime::describe(info);
    const auto parent = fs::path(output).parent_path();
    if (!parent.empty())
      fs::create_directories(parent);
    const std::string tmp = output + ".tmp";
    std::ofstream(tmp) << report.dump(1) << "\n";
    fs::rename(tmp, output);
    nlohmann::json summary = report;
    summary.erase("episode_results");
    summary.erase("config");
    summary.erase("single_env_replan_ms");
    summary.erase("training_layouts");
    std::printf("%s\n", summary.dump().c_str());
    std::fprintf(stderr, "[pldm_eval_maze] success %.1f %% (%d/%d); re-plan per env median %.1f ms; single-env "
                 "re-plan median %.1f ms p95 %.1f ms (thread CPU median %.1f ms)\n", 100.0 * r.success_rate,
                 r.successes, r.episodes, report["replan_ms_per_env_median"].get<double>(),
                 report["single_env_replan_ms_median"].get<double>(), report["single_env_replan_ms_p95"].get<double>(),
                 report["single_env_replan_cpu_ms_median"].get<double>());
    return 0;
  });
}
