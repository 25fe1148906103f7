// pldm_eval: the paper's Two-Rooms MPC evaluation of one or more checkpoints (one per training seed).
// Writes a JSON report (success rate, standard error over seeds, re-plan latency, resolved config, hashes).

#include "pldm/eval/two_rooms_eval.h"
#include "pldm/runtime/torch_runtime.h"
#include "pldm/train/checkpoint.h"
#include "tool_common.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

int main(int argc, char** argv)
{
  CLI::App app{"Evaluate PLDM checkpoints with latent MPPI on the Two-Rooms protocol."};
  std::vector<std::string> checkpoints;
  std::string config_path, output;
  int episodes = 0, threads = 1, replan_every = 0;
  app.add_option("--checkpoint", checkpoints, "checkpoint.pt (repeat for several training seeds)")->required()->check(CLI::ExistingFile);
  app.add_option("--config", config_path, "eval config YAML with planner: and eval: sections (default: paper settings)")
      ->check(CLI::ExistingFile);
  app.add_option("--output", output, "report JSON path")->required();
  app.add_option("--episodes", episodes, "override eval.episodes")->check(CLI::PositiveNumber);
  app.add_option("--replan-every", replan_every, "override eval.replan_every")->check(CLI::PositiveNumber);
  app.add_option("--threads", threads, "torch threads")->check(CLI::PositiveNumber);
  return pldm::tools::runTool("pldm_eval", app, argc, argv, [&]() {
    const auto info = pldm::runtime::initTorchRuntime({threads, true});
    pldm::ConfigNode root =
        config_path.empty() ? pldm::ConfigNode::empty("<paper defaults>") : pldm::ConfigNode::loadFile(config_path);
    auto planner_cfg = pldm::plan::MppiConfig::fromConfig(root.child("planner"));
    auto eval_cfg = pldm::eval::EvalConfig::fromConfig(root.child("eval"));
    root.checkNoUnknownKeys();
    if (episodes > 0)
      eval_cfg.episodes = episodes;
    if (replan_every > 0)
      eval_cfg.replan_every = replan_every;
    nlohmann::json runs = nlohmann::json::array();
    std::vector<double> rates, latencies;
    nlohmann::json geometry;
    for (const auto& ck : checkpoints)
    {
      auto lm = pldm::train::loadModel(ck);
      if (lm.meta.env != "two_rooms")
        throw std::runtime_error(fmt::format("{}: a checkpoint for env `{}`, not two_rooms", ck, lm.meta.env));
      const pldm::env::TwoRoomsGeometry g = pldm::env::trainedGeometry(lm.meta.config);  // the layout it was trained on
      std::unique_ptr<pldm::train::LocationProbe> probe;
      const auto probe_path = std::filesystem::path(ck).parent_path() / "probe.pt";
      if (std::filesystem::exists(probe_path))
        probe = std::make_unique<pldm::train::LocationProbe>(probe_path.string());
      std::fprintf(stderr, "[pldm_eval] %s: %d episodes (%s), %d samples, re-plan every %d, %s\n", ck.c_str(),
                   eval_cfg.episodes, eval_cfg.level.c_str(), planner_cfg.num_samples, eval_cfg.replan_every,
                   pldm::runtime::describe(info).c_str());
      pldm::tools::ProgressLine progress("pldm_eval", "episodes decided", 10.0);
      const auto r = pldm::eval::evaluateTwoRooms(lm.model, lm.meta.normalizer, g, planner_cfg, eval_cfg, probe.get(),
                                                  std::ref(progress));
      nlohmann::json j = r.toJson();
      j["checkpoint"] = ck;
      j["checkpoint_hash"] = pldm::tools::fileHash(ck);
      j["training_step"] = lm.meta.step;
      runs.push_back(j);
      rates.push_back(r.success_rate);
      latencies.insert(latencies.end(), r.replan_ms.begin(), r.replan_ms.end());
      geometry = g.toJson();
      std::fprintf(stderr, "[pldm_eval] %s: success %.1f %% (%d/%d), re-plan median %.1f ms, p95 %.1f ms\n", ck.c_str(),
                   100.0 * r.success_rate, r.successes, r.episodes, r.replanMsMedian(), r.replanMsP95());
    }
    double mean = 0.0, var = 0.0;
    for (double v : rates)
      mean += v / rates.size();
    for (double v : rates)
      var += (v - mean) * (v - mean) / std::max<size_t>(1, rates.size() - 1);
    nlohmann::json report = {
        {"success_rate", mean},
        {"success_rate_stderr", rates.size() > 1 ? std::sqrt(var / rates.size()) : 0.0},
        {"success_rates", rates},
        {"seeds", rates.size()},
        {"episodes", eval_cfg.episodes},
        {"mean_steps_to_success", runs[0]["mean_steps_to_success"]},
        {"replan_ms_median", pldm::eval::percentile(latencies, 0.5)},
        {"replan_ms_p95", pldm::eval::percentile(latencies, 0.95)},
        {"threads", info.threads},
        {"eval_seed", eval_cfg.seed},
        {"config", {{"planner", planner_cfg.toJson()}, {"eval", eval_cfg.toJson()}}},
        {"config_file", config_path},
        {"geometry", geometry},
        {"runs", runs}};
    const auto parent = std::filesystem::path(output).parent_path();
    if (!parent.empty())
      std::filesystem::create_directories(parent);
    const std::string tmp = output + ".tmp";
    std::ofstream(tmp) << report.dump(1) << "\n";
    std::filesystem::rename(tmp, output);
    nlohmann::json summary = report;
    summary.erase("runs");
    summary.erase("config");
    std::printf("%s\n", summary.dump().c_str());
    return 0;
  });
}
