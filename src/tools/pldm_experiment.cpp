// pldm_experiment: runs one of the paper's Two-Rooms sweeps (config/experiments/*.yaml): per point, one dataset,
// one model per training seed, the MPC evaluation of each; then results.json, results.md and a plot.
// Interrupting (SIGINT / SIGTERM) saves the running training's checkpoint; running again resumes the sweep.

#include "pldm/builtins.h"
#include "pldm/eval/experiment.h"
#include "pldm/runtime/torch_runtime.h"
#include "tool_common.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

int main(int argc, char** argv)
{
  CLI::App app{"Run a sweep: train one model per method, point and seed, evaluate each, plot the results."};
  std::string config_path, output;
  int threads = 1, episodes = 0;
  int64_t max_steps = 0;
  bool dry_run = false, no_plot = false;
  app.add_option("config", config_path, "experiment YAML, e.g. config/experiments/sequence_length.yaml")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--output", output, "output folder (default runs/experiments/<name>)");
  app.add_option("--threads", threads, "torch threads")->check(CLI::PositiveNumber);
  app.add_option("--episodes", episodes, "override the evaluation episodes (smoke runs)")->check(CLI::PositiveNumber);
  app.add_option("--max-steps", max_steps, "override every point's training steps (smoke runs)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--dry-run", dry_run, "resolve and validate every run's config, print them, run nothing");
  app.add_flag("--no-plot", no_plot, "skip the matplotlib plot");
  std::vector<uint64_t> seeds;
  app.add_option("--seeds", seeds, "train only these seeds of the experiment's (runs keep their folders and keys, so "
                                   "a later invocation with all seeds reuses them)");
  std::string shard;
  app.add_option("--shard", shard,
                 "k/n: train and evaluate only runs k, k + n, ... of the sweep (0 <= k < n), into the same --output "
                 "as the other shards; a later invocation without --shard collects the results")
      ->check([](const std::string& s) {
        int k = -1, n = 0;
        char slash = 0;
        std::istringstream in(s);
        in >> k >> slash >> n;
        return (in && slash == '/' && n >= 1 && k >= 0 && k < n && in.peek() == EOF) ? std::string()
                                                                                       : "expected k/n with 0 <= k < n";
      });
  std::vector<std::string> reuse;
  app.add_option("--reuse", reuse,
                 "another sweep's output folder: its finished runs with the same training config are not trained "
                 "again (repeatable)")
      ->check(CLI::ExistingDirectory);
  return pldm::tools::runTool("pldm_experiment", app, argc, argv, [&]() {
    pldm::registerBuiltins();
    namespace fs = std::filesystem;
    auto cfg = pldm::eval::ExperimentConfig::fromFile(config_path);
    for (auto s : seeds)
      if (std::find(cfg.seeds.begin(), cfg.seeds.end(), s) == cfg.seeds.end())
        throw std::invalid_argument(fmt::format("--seeds {}: not one of the experiment's seeds", s));
    if (!seeds.empty())
      cfg.seeds = seeds;
    if (output.empty())
      output = (fs::path("runs") / "experiments" / cfg.name).string();
    // Validate every run up front, so that a typo in the last point fails now and not after hours of training.
    for (size_t m = 0; m < cfg.methods.size(); ++m)
      for (size_t i = 0; i < cfg.points.size(); ++i)
        for (auto seed : cfg.seeds)
        {
          const auto r = pldm::eval::resolveRun(cfg, m, i, seed);
          if (dry_run)
            std::printf("%s\n", nlohmann::json({{"method", r.method},
                                                {"point", cfg.points[i].label},
                                                {"seed", seed},
                                                {"train", r.train.toJson()},
                                                {"eval_settings", r.eval_settings}})
                                    .dump()
                                    .c_str());
        }
    std::fprintf(stderr, "[pldm_experiment] %s: %zu methods x %zu points x %zu seeds, %d episodes each, into %s\n",
                 cfg.name.c_str(), cfg.methods.size(), cfg.points.size(), cfg.seeds.size(), episodes > 0 ? episodes : cfg.episodes, output.c_str());
    if (dry_run)
      return 0;
    const auto info = pldm::runtime::initTorchRuntime({threads, true});
    std::fprintf(stderr, "[pldm_experiment] %s\n", pldm::runtime::describe(info).c_str());
    const auto* stop = pldm::tools::stopOnSignals();
    pldm::eval::SweepOptions o;
    o.output_dir = output;
    o.threads = threads;
    o.episodes_override = episodes;
    o.max_steps_override = max_steps;
    o.stop = stop;
    o.reuse_dirs = reuse;
    if (!shard.empty())
      std::sscanf(shard.c_str(), "%d/%d", &o.shard_index, &o.shard_count);
    o.log = [](const std::string& s) { std::fprintf(stderr, "[pldm_experiment] %s\n", s.c_str()); };
    const auto results = pldm::eval::runSweep(cfg, o);
    std::ofstream(fs::path(output) / "results.md") << pldm::eval::resultsMarkdown(results);
    if (!results.at("complete").get<bool>())
    {
      if (o.shard_count > 1 && !stop->load())
      {
        std::fprintf(stderr, "[pldm_experiment] shard %d/%d done; the others' runs are not all finished yet\n",
                     o.shard_index, o.shard_count);
        return 0;
      }
      std::fprintf(stderr, "[pldm_experiment] interrupted; run the same command again to resume\n");
      return 130;
    }
    if (!no_plot)
    {
      // pldm_plot sits beside this executable in the devel/install space.
      const auto plot = fs::canonical("/proc/self/exe").parent_path() / "pldm_plot";
      const std::string png = (fs::path(output) / (cfg.name + ".png")).string();
      const std::string cmd = fmt::format("'{}' sweep '{}' --out '{}'", plot.string(),
                                          (fs::path(output) / "results.json").string(), png);
      if (std::system(cmd.c_str()) != 0)
        throw std::runtime_error(fmt::format("the plot failed: {}", cmd));
    }
    std::printf("%s\n", results.dump().c_str());
    return 0;
  });
}
