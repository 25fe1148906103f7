#pragma once
/// @file experiment.h
/// Sweeps behind the paper's figures (`pldm_experiment`): one knob varied over a list of points, for one method or
/// several side by side (`methods:`), on any registered environment. At each point the dataset is generated once,
/// one model is trained per seed, and each model is evaluated on its environment's tasks through the one evaluator.
/// Results are written after every run, so an interrupted sweep resumes where it stopped.

#include "pldm/common/config.h"
#include "pldm/train/trainer.h"

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include <atomic>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace pldm
{
namespace eval
{
/// One point of a sweep: a label on the x-axis and the overrides it applies to the base configs.
struct SweepPoint
{
  std::string label;   ///< the knob's value as shown in plots and tables ("17", "3M", "K=5, beta=1e-4")
  double x = 0.0;      ///< numeric position on the x-axis (the index if the label is not a number)
  YAML::Node train;    ///< merged into the base training config (paths relative to the experiment file)
  YAML::Node eval;     ///< merged into the base evaluation config
  /// Per method (`methods: {gciql: {train: ..., eval: ...}}`): merged after `train` and `eval` for that method only
  /// (a baseline's paper settings that differ by dataset).
  std::map<std::string, std::pair<YAML::Node, YAML::Node>> per_method;
};

/// One method of a sweep and its base configs.
struct SweepMethod
{
  std::string name;                   ///< its registry name (the training config's `method:`)
  std::string train_file, eval_file;  ///< base configs (absolute); no train file for a method without training
  std::string env;                    ///< the environment of a method without training (`env:`; else the train file's)
  bool trained() const { return !train_file.empty(); }
};

/// An experiment file (config/experiments/*.yaml).
struct ExperimentConfig
{
  std::string name;
  std::string knob;                 ///< x-axis label
  bool log_x = false;               ///< plot the x-axis on a log scale (dataset sizes)
  /// The methods compared: `methods: [{name, train, eval}, ...]`, or the one of the top-level `train:` and `eval:`.
  std::vector<SweepMethod> methods;
  std::vector<uint64_t> seeds = {101, 102, 103};  ///< training seeds (run.seed)
  int episodes = 100;               ///< evaluation episodes per trained model (the environment's first N tasks)
  int64_t max_steps = 0;            ///< > 0 overrides optim.max_steps of every point (CPU scale)
  int64_t transitions = 0;          ///< > 0 overrides the generated dataset size of every point
  std::vector<SweepPoint> points;
  /// The paper's numbers for this sweep, by label (success %, for the results table); may be empty.
  std::vector<std::pair<std::string, std::string>> paper;
  std::string source_file;

  static ExperimentConfig fromFile(const std::string& path);
};

/// The fully resolved configs of one (method, point, seed) run.
struct ResolvedRun
{
  std::string method;
  bool trained = true;  ///< false: a method that takes no checkpoint (the scripted floors); `train` holds only env
  train::TrainConfig train;
  /// Every evaluation setting, resolved and validated: the method's sections (PLDM: `planner`) and the
  /// environment's `eval`.
  nlohmann::json eval_settings = nlohmann::json::object();
  std::string eval_yaml;      ///< the merged eval config, for the evaluator
  std::string eval_base_dir;  ///< where its relative paths resolve
  std::string eval_source;    ///< names the experiment, point and base file in errors
};

/// Resolves one run: base configs + the point's overrides + the experiment-wide overrides + the seed. Every key
/// is validated as in the single-run tools, and an unknown key names the experiment file and the point.
ResolvedRun resolveRun(const ExperimentConfig& cfg, size_t method, size_t point, uint64_t seed);
/// The first method's run.
ResolvedRun resolveRun(const ExperimentConfig& cfg, size_t point, uint64_t seed);

/// The dataset the sweep runner generates for a run, resolved by its environment: the run's generator file
/// (`data.generate`) with its `data.transitions` override applied (0 keeps the file's own size). Throws if the run
/// names no generator.
nlohmann::json generatedDatasetConfig(const train::TrainConfig& train);

/// What one sweep invocation does.
enum class SweepMode
{
  kRun,       ///< train and evaluate the runs it owns (all, a shard, or one run), report the others that are done
  kCollect,   ///< train nothing: report the runs that are done and list the ones that are not (results `runs`)
  kDatasets   ///< generate the dataset of every point that has a run still to train, and nothing else
};

/// Options of a sweep run.
struct SweepOptions
{
  SweepMode mode = SweepMode::kRun;
  std::string output_dir;   ///< <output_dir>/<point>/seed<k>/ holds each run; results.json sits at the top
  int threads = 1;
  int episodes_override = 0;   ///< > 0: fewer episodes (smoke runs)
  int64_t max_steps_override = 0;
  const std::atomic<bool>* stop = nullptr;
  std::function<void(const std::string&)> log;  ///< progress lines
  /// Folders of other sweeps whose finished runs may stand in for this sweep's: a run with the same training config
  /// (its generated dataset compared by generator file content and size, not by path) is not trained again, and its
  /// evaluation is reused when the planner and eval configs match too.
  std::vector<std::string> reuse_dirs;
  /// Runs numbered in sweep order (method, point, seed); this invocation trains and evaluates only those with
  /// number % shard_count == shard_index, and reports the others where an earlier invocation finished them. Several
  /// invocations with the same output folder and different indices split a sweep over processes, cores or a job
  /// array; one without a shard then collects the results.
  int shard_index = 0, shard_count = 1;
  /// >= 0: own only the run of this number in sweep order (a job array's task); the shard is then ignored.
  int64_t run_index = -1;
};

/// Runs (or resumes) the sweep and returns results.json's content: per method (`methods`) and point the per-seed
/// success rates, their mean and standard error, the re-plan latency, training time, and the configs' hashes; the
/// first method's points are also `points`. `runs` lists every run in sweep order (`index`, `name`, `dir`, `done`),
/// the numbering that shards, run_index and a job array's task ids use.
nlohmann::json runSweep(const ExperimentConfig& cfg, const SweepOptions& options);

/// A Markdown table of a results.json (ours beside the paper's numbers).
std::string resultsMarkdown(const nlohmann::json& results);

}  // namespace eval
}  // namespace pldm
