// pldm_maze_oracle: the maze evaluation's planner with a perfect world model. The same MppiPlanner (samples, bound,
// temperature, warm start, cost terms, re-planning) and evaluator as pldm_eval, but every sample is rolled out in
// the true simulator and scored on the true state, by squared Euclidean or squared geodesic distance to the goal. It bounds what a learned
// model can get from this planner, and tells planner failures from model failures. Writes the same report JSON.

#include "pldm/envs/point_maze/trials.h"
#include "pldm/envs/point_maze/oracle.h"
#include "tool_common.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

int main(int argc, char** argv)
{
  CLI::App app{"Run the maze MPC protocol with oracle MPPI: true-simulator rollouts and a true-state goal cost."};
  std::string config_path, output, trials_path, cost;
  int threads = 1, max_trials = 0, min_block = 0;
  app.add_option("--config", config_path, "eval config YAML (planner: and eval:, e.g. config/point_maze/eval/"
                                          "mpc_heldout.yaml; an optional oracle: section)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--trials", trials_path, "override eval.trials")->check(CLI::ExistingFile);
  app.add_option("--output", output, "report JSON path")->required();
  app.add_option("--cost", cost, "override oracle.cost")->check(CLI::IsMember({"squared", "geodesic"}));
  app.add_option("--max-trials", max_trials, "override eval.max_trials")->check(CLI::PositiveNumber);
  app.add_option("--min-block-distance", min_block, "keep only trials at least this many cells apart")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--threads", threads, "simulator shards stepped in parallel")->check(CLI::PositiveNumber);
  return pldm::tools::runTool("pldm_maze_oracle", app, argc, argv, [&]() {
    namespace fs = std::filesystem;
    pldm::ConfigNode root = pldm::ConfigNode::loadFile(config_path);
    const auto planner_cfg = pldm::plan::MppiConfig::fromConfig(root.child("planner"));
    auto eval_cfg = pldm::eval::MazeEvalConfig::fromConfig(root.child("eval"), fs::path(config_path).parent_path().string());
    auto oracle_cfg = pldm::eval::MazeOracleConfig::fromConfig(root.child("oracle"));
    root.checkNoUnknownKeys();
    if (!trials_path.empty())
      eval_cfg.trials = trials_path;
    if (max_trials > 0)
      eval_cfg.max_trials = max_trials;
    if (!cost.empty())
      oracle_cfg.cost = cost;
    if (eval_cfg.trials.empty())
      root.child("eval").fail("trials", "is empty: name a trials JSON or a trial config (or pass --trials)");
    const auto set = pldm::env::loadTrialSet(eval_cfg.trials, eval_cfg.trials_seed);
    std::vector<pldm::env::MazeTrial> trials;
    for (const auto& t : set.trials)
      if (t.block_distance >= min_block)
        trials.push_back(t);
    const pldm::env::PointMazePhysics physics;  // d4rl's, as every shipped dataset and checkpoint
    std::fprintf(stderr, "[pldm_maze_oracle] %zu trials (%s), cost %s, %d samples, horizon <= %d, re-plan every %d, "
                 "%d threads\n", trials.size(), set.source.c_str(), oracle_cfg.cost.c_str(), planner_cfg.num_samples,
                 planner_cfg.max_horizon, eval_cfg.replan_every, threads);
    pldm::tools::ProgressLine progress("pldm_maze_oracle", "agent steps", 10.0);
    const auto r = pldm::eval::evaluateMazeOracle(trials, eval_cfg, planner_cfg, oracle_cfg, physics, threads,
                                                  std::ref(progress));
    nlohmann::json report = r.toJson();
    report["oracle"] = oracle_cfg.toJson();
    report["min_block_distance"] = min_block;
    report["trials_source"] = set.source;
    report["trials_hash"] = pldm::tools::fileHash(set.source);
    report["planner_seed"] = planner_cfg.seed;
    report["config"] = {{"planner", planner_cfg.toJson()}, {"eval", eval_cfg.toJson()}};
    report["config_file"] = config_path;
    const auto parent = fs::path(output).parent_path();
    if (!parent.empty())
      fs::create_directories(parent);
    const std::string tmp = output + ".tmp";
    std::ofstream(tmp) << report.dump() << "\n";
    fs::rename(tmp, output);
    std::fprintf(stderr, "[pldm_maze_oracle] success %.1f %% (%d/%d) in %.0f s\n", 100.0 * r.success_rate, r.successes,
                 r.episodes, r.seconds);
    std::printf("{\"success_rate\": %.6f, \"successes\": %d, \"trials\": %d, \"cost\": \"%s\", \"seconds\": %.1f}\n",
                r.success_rate, r.successes, r.episodes, oracle_cfg.cost.c_str(), r.seconds);
    return 0;
  });
}
