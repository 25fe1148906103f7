// pldm_eval: evaluates checkpoints (one per training seed) of any registered method on the tasks of the
// environment they were trained on: the Two-Rooms episodes, the maze's held-out or D_min trials. Writes one JSON
// report: the success rate over seeds with its standard error, the re-plan latency, the resolved config, and one run
// per checkpoint (every episode, hashes of the checkpoint and the tasks). With --planner-model simulator it runs the
// eval config's planner through the environment's true simulator instead (no checkpoint): the planner's bound. With
// --method zero|random it runs a scripted floor, which takes no checkpoint either.

#include "pldm/builtins.h"
#include "pldm/eval/checkpoint_eval.h"
#include "pldm/runtime/torch_runtime.h"
#include "pldm/train/checkpoint.h"
#include "tool_common.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace
{
/// Mean, standard error and per-seed rates over the runs (and the median of their re-plan latency medians), beside
/// the runs themselves.
nlohmann::json aggregate(const nlohmann::json& runs, const std::string& config_path, int threads)
{
  std::vector<double> rates, medians, p95s;
  double min_distance = 0.0;
  for (const auto& r : runs)
  {
    min_distance += r.value("mean_min_distance", 0.0) / static_cast<double>(runs.size());
    rates.push_back(r.at("success_rate").get<double>());
    medians.push_back(r.at("replan_ms_median").get<double>());
    p95s.push_back(r.at("replan_ms_p95").get<double>());
  }
  double mean = 0.0, var = 0.0;
  for (double v : rates)
    mean += v / rates.size();
  for (double v : rates)
    var += (v - mean) * (v - mean) / std::max<size_t>(1, rates.size() - 1);
  const auto& first = runs.at(0);
  nlohmann::json report = {{"env", first.at("env")},
                           {"method", first.at("method")},
                           {"success_rate", mean},
                           {"success_rate_stderr", rates.size() > 1 ? std::sqrt(var / rates.size()) : 0.0},
                           {"success_rates", rates},
                           {"seeds", rates.size()},
                           {"episodes", first.at("episodes")},
                           {"objective", first.value("objective", "reach")},
                           {"mean_steps_to_success", first.at("mean_steps_to_success")},
                           {"mean_min_distance", min_distance},
                           {"replan_ms_median", pldm::eval::percentile(medians, 0.5)},
                           {"replan_ms_p95", pldm::eval::percentile(p95s, 0.5)},
                           {"threads", threads},
                           {"config", {{"planner", first.at("agent").value("planner", nlohmann::json())},
                                       {"eval", first.at("eval")}}},
                           {"config_file", config_path},
                           {"runs", runs}};
  // The tasks' provenance (eval seed and geometry, trial file and mode), shared by every run.
  for (const char* k : {"eval_seed", "geometry", "trials_source", "trials_mode", "trials_seed", "trials_hash"})
    if (first.contains(k))
      report[k] = first.at(k);
  return report;
}

/// One run of the planner through the true simulator.
nlohmann::json runSimulator(const std::string& env, const pldm::ConfigNode& root, const std::string& base_dir,
                            const pldm::eval::EvalOverrides& o, int threads)
{
  std::fprintf(stderr, "[pldm_eval] the planner through %s's true simulator, %d simulator threads\n", env.c_str(),
               threads);
  pldm::tools::ProgressLine progress("pldm_eval", "agent steps", 10.0);
  int64_t last = -1;
  auto run = pldm::eval::evaluateSimulator(env, root, base_dir, o, threads, [&](const pldm::eval::EvalProgress& p) {
    if (p.steps != last)
      progress(p.steps, p.total_steps);
    last = p.steps;
  });
  std::fprintf(stderr, "[pldm_eval] simulator planner: success %.1f %% (%d/%d) in %.0f s\n",
               100.0 * run["success_rate"].get<double>(), run["successes"].get<int>(), run["episodes"].get<int>(),
               run.value("seconds", 0.0));
  return run;
}
}  // namespace

int main(int argc, char** argv)
{
  CLI::App app{"Evaluate checkpoints on the tasks of the environment they were trained on (the env and the method "
               "come from the checkpoint)."};
  std::vector<std::string> checkpoints;
  std::string config_path, output, planner_model = "learned", env_name, scripted;
  int threads = 1;
  pldm::eval::EvalOverrides o;
  app.add_option("--checkpoint", checkpoints, "checkpoint.pt (repeat for several training seeds)")->check(CLI::ExistingFile);
  app.add_option("--config", config_path, "eval config YAML with planner: and eval: sections (default: the environment's "
                 "defaults), e.g. config/two_rooms/eval/fast.yaml, config/point_maze/eval/mpc_heldout.yaml")
      ->check(CLI::ExistingFile);
  app.add_option("--output", output, "report JSON path")->required();
  app.add_option("--planner-model", planner_model, "learned: the checkpoints' models; simulator: the planner through "
                 "the environment's true simulator (no checkpoint; needs --env)")
      ->check(CLI::IsMember({"learned", "simulator"}));
  app.add_option("--env", env_name, "the environment of a --planner-model simulator or --method run");
  app.add_option("--method", scripted, "a method that takes no checkpoint (zero, random: the scripted floors); "
                 "needs --env");
  app.add_option("--episodes,--max-trials", o.max_episodes, "only the first N tasks")->check(CLI::PositiveNumber);
  app.add_option("--replan-every", o.replan_every, "override eval.replan_every")->check(CLI::PositiveNumber);
  app.add_option("--batch-envs", o.batch_envs, "override eval.batch_envs")->check(CLI::PositiveNumber);
  app.add_option("--samples", o.samples, "override planner.num_samples (reduced runs)")->check(CLI::PositiveNumber);
  app.add_option("--trials", o.trials, "override eval.trials (a trials JSON or a trial config YAML; the maze)")
      ->check(CLI::ExistingFile);
  app.add_option("--threads", threads, "torch threads; with --planner-model simulator, simulator shards stepped in "
                 "parallel (the planner keeps 1 torch thread)")->check(CLI::PositiveNumber);
  return pldm::tools::runTool("pldm_eval", app, argc, argv, [&]() {
    namespace fs = std::filesystem;
    const bool simulator = planner_model == "simulator";
    if (simulator && (env_name.empty() || !checkpoints.empty() || !scripted.empty()))
      throw CLI::ValidationError("--planner-model simulator", "needs --env and no --checkpoint or --method");
    if (!scripted.empty() && (env_name.empty() || !checkpoints.empty()))
      throw CLI::ValidationError("--method", "needs --env and no --checkpoint");
    if (!simulator && scripted.empty() && (checkpoints.empty() || !env_name.empty()))
      throw CLI::ValidationError("--checkpoint", "is required (the env comes from the checkpoint; --env is for "
                                 "--planner-model simulator and --method)");
    pldm::registerBuiltins();
    const auto info = pldm::runtime::initTorchRuntime({simulator ? 1 : threads, true});
    const auto root = pldm::eval::loadEvalConfig(config_path, o);
    const std::string base_dir = config_path.empty() ? "." : fs::path(config_path).parent_path().string();
    nlohmann::json runs = nlohmann::json::array();
    if (simulator)
      runs.push_back(runSimulator(env_name, root, base_dir, o, threads));
    if (!scripted.empty())
    {
      auto run = pldm::eval::evaluateScripted(scripted, env_name, root, base_dir, o);
      std::fprintf(stderr, "[pldm_eval] %s on %s: success %.1f %% (%d/%d)\n", scripted.c_str(), env_name.c_str(),
                   100.0 * run["success_rate"].get<double>(), run["successes"].get<int>(), run["episodes"].get<int>());
      runs.push_back(std::move(run));
    }
    std::string env;
    for (const auto& ck : checkpoints)
    {
      const auto meta = pldm::train::readCheckpointMeta(ck);
      if (!env.empty() && meta.env != env)
        throw std::runtime_error(fmt::format("{}: a checkpoint for env `{}`; the first was for `{}`", ck, meta.env, env));
      env = meta.env;
      std::fprintf(stderr, "[pldm_eval] %s: %s on %s, %s\n", ck.c_str(), meta.method.c_str(), meta.env.c_str(),
                   pldm::runtime::describe(info).c_str());
      pldm::tools::ProgressLine progress("pldm_eval", "episode-steps", 10.0);
      auto run = pldm::eval::evaluateCheckpoint(ck, root, base_dir, o, [&](const pldm::eval::EvalProgress& p) {
        progress(static_cast<int>(p.steps), static_cast<int>(p.total_steps));
      });
      run["runtime"] = pldm::runtime::describe(info);
      std::fprintf(stderr, "[pldm_eval] %s: success %.1f %% (%d/%d), re-plan median %.1f ms (per env %.2f ms), "
                   "single-env median %.1f ms\n", ck.c_str(), 100.0 * run["success_rate"].get<double>(),
                   run["successes"].get<int>(), run["episodes"].get<int>(), run["replan_ms_median"].get<double>(),
                   run["replan_ms_per_env_median"].get<double>(), run["single_env_replan_ms_median"].get<double>());
      runs.push_back(std::move(run));
    }
    const auto report = aggregate(runs, config_path, simulator ? threads : info.threads);
    const auto parent = fs::path(output).parent_path();
    if (!parent.empty())
      fs::create_directories(parent);
    const std::string tmp = output + ".tmp";
    std::ofstream(tmp) << report.dump(1) << "\n";
    fs::rename(tmp, output);
    nlohmann::json summary = report;
    summary.erase("runs");
    summary.erase("config");
    summary.erase("geometry");
    std::printf("%s\n", summary.dump().c_str());
    return 0;
  });
}
