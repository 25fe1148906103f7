// pldm_experiment: runs one of the paper's sweeps (config/experiments/*.yaml): per point, one dataset, one model per
// method and training seed, the evaluation of each; then results.json, results.md and a plot. Interrupting
// (SIGINT / SIGTERM) saves the running training's checkpoint; running again resumes the sweep. The runs may be
// spread over processes (--jobs N, --shard k/n) or a Slurm job array (--backend slurm); every form runs the same
// command, and --collect gathers what they finished (docs/scale.md).

#include "pldm/builtins.h"
#include "pldm/eval/experiment.h"
#include "pldm/runtime/torch_runtime.h"
#include "sweep_backends.h"
#include "tool_common.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;

namespace
{
/// Prints the runs a collection found unfinished, with the Slurm log of each where there is one.
void listMissing(const nlohmann::json& results, const std::string& output)
{
  const fs::path logs = fs::path(output) / "slurm" / "logs";
  for (const auto& r : results.at("runs"))
  {
    if (r.at("done").get<bool>())
      continue;
    std::string log;
    const std::string prefix = fmt::format("run_{}_", r.at("index").get<int64_t>());
    if (fs::exists(logs))
      for (const auto& f : fs::directory_iterator(logs))
        if (f.path().filename().string().rfind(prefix, 0) == 0)
          log = f.path().string();  // the last submission's log of this run
    std::fprintf(stderr, "[pldm_experiment] not done: run %lld, %s (%s)%s%s\n",
                 static_cast<long long>(r.at("index").get<int64_t>()), r.at("name").get<std::string>().c_str(),
                 r.at("dir").get<std::string>().c_str(), log.empty() ? "" : "; log ", log.c_str());
  }
}

/// The unfinished runs' numbers.
std::vector<int64_t> pendingRuns(const nlohmann::json& results)
{
  std::vector<int64_t> out;
  for (const auto& r : results.at("runs"))
    if (!r.at("done").get<bool>())
      out.push_back(r.at("index").get<int64_t>());
  return out;
}

/// Draws the sweep's plot with pldm_plot, which sits beside this executable in the devel/install space.
void plotSweep(const std::string& output, const std::string& name)
{
  const auto plot = fs::canonical("/proc/self/exe").parent_path() / "pldm_plot";
  const std::string png = (fs::path(output) / (name + ".png")).string();
  const std::string cmd = fmt::format("'{}' sweep '{}' --out '{}'", plot.string(),
                                      (fs::path(output) / "results.json").string(), png);
  if (std::system(cmd.c_str()) != 0)
    throw std::runtime_error(fmt::format("the plot failed: {}", cmd));
}

/// Every option of the tool.
struct Args
{
  std::string config_path, output, shard, backend = "local";
  int threads = 1, episodes = 0, jobs = 1;
  int64_t max_steps = 0, run_index = -1;
  bool dry_run = false, no_plot = false, collect = false, datasets_only = false;
  std::vector<uint64_t> seeds;
  std::vector<std::string> reuse;
  pldm::tools::SlurmOptions slurm;
  bool slurm_set = false;  ///< a cluster option was given
};

void addOptions(CLI::App& app, Args& a)
{
  app.add_option("config", a.config_path, "experiment YAML, e.g. config/experiments/sequence_length.yaml")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--output", a.output, "output folder (default runs/experiments/<name>)");
  app.add_option("--threads", a.threads, "torch threads")->check(CLI::PositiveNumber);
  app.add_option("--episodes", a.episodes, "override the evaluation episodes (smoke runs)")
      ->check(CLI::PositiveNumber);
  app.add_option("--max-steps", a.max_steps, "override every point's training steps (smoke runs)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--dry-run", a.dry_run, "resolve and validate every run's config, print them, run nothing");
  app.add_flag("--no-plot", a.no_plot, "skip the matplotlib plot");
  app.add_option("--seeds", a.seeds, "train only these seeds of the experiment's (runs keep their folders and keys, "
                                     "so a later invocation with all seeds reuses them)");
  app.add_option("--shard", a.shard,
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
  app.add_option("--reuse", a.reuse,
                 "another sweep's output folder: its finished runs with the same training config are not trained "
                 "again (repeatable)")
      ->check(CLI::ExistingDirectory);
  app.add_option("--run-index", a.run_index,
                 "train and evaluate only run I of the sweep, in the order --collect lists (a job array's task); "
                 "results.json is left to --collect")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--collect", a.collect,
               "train nothing: write results.json, results.md and the plot from the runs that are done, and list "
               "the others (exit 3 while any is missing)");
  app.add_flag("--datasets-only", a.datasets_only,
               "generate the dataset of every point that has a run to train, and nothing else");
  app.add_option("--backend", a.backend, "local: this machine; slurm: submit the runs not yet done as a job array")
      ->check(CLI::IsMember({"local", "slurm"}));
  app.add_option("--jobs", a.jobs, "local: run N shards side by side as child processes, then collect")
      ->check(CLI::PositiveNumber);
  app.add_option("--partition", a.slurm.partition, "slurm: the partition");
  app.add_option("--time", a.slurm.time, "slurm: each job's time limit (sbatch --time, e.g. 2:00:00)");
  app.add_option("--cpus-per-task", a.slurm.cpus_per_task, "slurm: CPUs per run, also its torch threads")
      ->check(CLI::PositiveNumber);
  app.add_option("--gpus", a.slurm.gpus, "slurm: GPUs per run")->check(CLI::NonNegativeNumber);
}

/// One invocation does one thing; cluster options need the cluster.
void checkModes(const Args& a)
{
  const int modes = (a.collect ? 1 : 0) + (a.datasets_only ? 1 : 0) + (a.run_index >= 0 ? 1 : 0) +
                    (!a.shard.empty() ? 1 : 0) + (a.jobs > 1 ? 1 : 0) + (a.backend == "slurm" ? 1 : 0);
  if (modes > 1)
    throw std::invalid_argument("--collect, --datasets-only, --run-index, --shard, --jobs and --backend slurm each "
                                "choose what this invocation does: give one of them");
  if (a.slurm_set && a.backend != "slurm")
    throw std::invalid_argument("--partition, --time, --cpus-per-task and --gpus go with --backend slurm");
}

/// The experiment with --seeds applied, every run's config validated up front (a typo in the last point fails now,
/// not after hours of training), and printed on a local --dry-run.
pldm::eval::ExperimentConfig loadExperiment(Args& a)
{
  auto cfg = pldm::eval::ExperimentConfig::fromFile(a.config_path);
  for (auto s : a.seeds)
    if (std::find(cfg.seeds.begin(), cfg.seeds.end(), s) == cfg.seeds.end())
      throw std::invalid_argument(fmt::format("--seeds {}: not one of the experiment's seeds", s));
  if (!a.seeds.empty())
    cfg.seeds = a.seeds;
  if (a.output.empty())
    a.output = (fs::path("runs") / "experiments" / cfg.name).string();
  const bool print = a.dry_run && a.backend == "local";
  for (size_t m = 0; m < cfg.methods.size(); ++m)
    for (size_t i = 0; i < cfg.points.size(); ++i)
      for (auto seed : cfg.seeds)
      {
        const auto r = pldm::eval::resolveRun(cfg, m, i, seed);
        if (print)
          std::printf("%s\n", nlohmann::json({{"method", r.method},
                                              {"point", cfg.points[i].label},
                                              {"seed", seed},
                                              {"train", r.train.toJson()},
                                              {"eval_settings", r.eval_settings}})
                                  .dump()
                                  .c_str());
      }
  std::fprintf(stderr, "[pldm_experiment] %s: %zu methods x %zu points x %zu seeds, %d episodes each, into %s\n",
               cfg.name.c_str(), cfg.methods.size(), cfg.points.size(), cfg.seeds.size(),
               a.episodes > 0 ? a.episodes : cfg.episodes, a.output.c_str());
  return cfg;
}

/// What every process of a sweep shares: this executable, the experiment, the output and the run-shaping options.
pldm::tools::SweepCommand sweepCommand(const Args& a, const std::string& name)
{
  pldm::tools::SweepCommand cmd;
  cmd.exe = fs::canonical("/proc/self/exe").string();
  cmd.output = fs::absolute(a.output).string();
  cmd.name = name;
  cmd.args = {fs::absolute(a.config_path).string(), "--output", cmd.output};
  if (a.episodes > 0)
    cmd.args.insert(cmd.args.end(), {"--episodes", std::to_string(a.episodes)});
  if (a.max_steps > 0)
    cmd.args.insert(cmd.args.end(), {"--max-steps", std::to_string(a.max_steps)});
  for (auto seed : a.seeds)
    cmd.args.insert(cmd.args.end(), {"--seeds", std::to_string(seed)});
  for (const auto& r : a.reuse)
    cmd.args.insert(cmd.args.end(), {"--reuse", fs::absolute(r).string()});
  return cmd;
}

pldm::eval::SweepOptions sweepOptions(const Args& a, const std::atomic<bool>* stop)
{
  pldm::eval::SweepOptions o;
  o.output_dir = a.output;
  o.threads = a.threads;
  o.episodes_override = a.episodes;
  o.max_steps_override = a.max_steps;
  o.stop = stop;
  o.reuse_dirs = a.reuse;
  if (!a.shard.empty())
    std::sscanf(a.shard.c_str(), "%d/%d", &o.shard_index, &o.shard_count);
  o.run_index = a.run_index;
  o.log = [](const std::string& s) { std::fprintf(stderr, "[pldm_experiment] %s\n", s.c_str()); };
  return o;
}

/// The results of this invocation's runs, as the exit code says: 0 when done (or this invocation's part is), 3 for
/// a collection with runs missing, 130 when interrupted.
int report(const Args& a, const pldm::eval::ExperimentConfig& cfg, const pldm::eval::SweepOptions& o,
           const nlohmann::json& results, bool stopped)
{
  if (a.run_index < 0)
    std::ofstream(fs::path(a.output) / "results.md") << pldm::eval::resultsMarkdown(results);
  if (!results.at("complete").get<bool>())
  {
    if (a.collect)
    {
      listMissing(results, a.output);
      return 3;
    }
    if ((o.shard_count > 1 || a.run_index >= 0) && !stopped)
    {
      std::fprintf(stderr, "[pldm_experiment] %s done; the other runs are not all finished yet\n",
                   a.run_index >= 0 ? fmt::format("run {}", a.run_index).c_str()
                                    : fmt::format("shard {}/{}", o.shard_index, o.shard_count).c_str());
      return 0;
    }
    std::fprintf(stderr, "[pldm_experiment] interrupted; run the same command again to resume\n");
    return 130;
  }
  if (a.run_index >= 0)
    return 0;  // the collecting invocation writes the results and the plot
  if (!a.no_plot)
    plotSweep(a.output, cfg.name);
  std::printf("%s\n", results.dump().c_str());
  return 0;
}

/// The sweep, wherever it runs: submitted to Slurm, split over child processes, or here (all runs, a shard, one
/// run, the datasets, or a collection).
int runExperimentTool(Args& a, const CLI::App& app)
{
  a.slurm_set = !a.slurm.partition.empty() || !a.slurm.time.empty() || a.slurm.gpus > 0 ||
                app.count("--cpus-per-task") > 0;
  checkModes(a);
  const auto cfg = loadExperiment(a);
  if (a.dry_run && a.backend == "local")
    return 0;
  const auto info = pldm::runtime::initTorchRuntime({a.threads, true});
  std::fprintf(stderr, "[pldm_experiment] %s\n", pldm::runtime::describe(info).c_str());
  const auto* stop = pldm::tools::stopOnSignals();
  auto o = sweepOptions(a, stop);
  auto cmd = sweepCommand(a, cfg.name);
  if (a.backend == "slurm")
  {
    auto listing = o;
    listing.mode = pldm::eval::SweepMode::kCollect;
    listing.log = nullptr;
    const auto pending = pendingRuns(pldm::eval::runSweep(cfg, listing));
    if (!pending.empty())
      return pldm::tools::submitSlurm(cmd, pending, a.slurm, a.dry_run);
    std::fprintf(stderr, "[pldm_experiment] every run is done; collecting here\n");
    a.collect = true;
  }
  if (a.jobs > 1)
  {
    auto data = o;
    data.mode = pldm::eval::SweepMode::kDatasets;  // once, before the shards that train on them start
    pldm::eval::runSweep(cfg, data);
    cmd.args.insert(cmd.args.end(), {"--threads", std::to_string(a.threads)});
    if (const int rc = pldm::tools::runLocalJobs(cmd, a.jobs); rc != 0 || stop->load())
      return rc != 0 ? rc : 130;
    a.collect = true;
  }
  o.mode = a.collect ? pldm::eval::SweepMode::kCollect
                     : a.datasets_only ? pldm::eval::SweepMode::kDatasets : pldm::eval::SweepMode::kRun;
  const auto results = pldm::eval::runSweep(cfg, o);
  return a.datasets_only ? 0 : report(a, cfg, o, results, stop->load());
}
}  // namespace

int main(int argc, char** argv)
{
  CLI::App app{"Run a sweep: train one model per method, point and seed, evaluate each, plot the results."};
  Args args;
  addOptions(app, args);
  return pldm::tools::runTool("pldm_experiment", app, argc, argv, [&]() {
    pldm::registerBuiltins();
    return runExperimentTool(args, app);
  });
}
