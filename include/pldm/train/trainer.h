#pragma once
/// @file trainer.h
/// Trains a world model on an offline dataset (docs/reference_implementation.md sections 3.4, 3.5): Adam with coupled weight
/// decay, LR scaled by batch/256 with a linear warm-up and a cosine decay, fixed seeds, progress lines, a CSV
/// loss log, atomic periodic checkpoints and exact resume after a kill.

#include "pldm/common/params.h"
#include "pldm/data/loader_config.h"
#include "pldm/data/normalizer.h"
#include "pldm/model/losses.h"
#include "pldm/model/world_model.h"
#include "pldm/train/checkpoint.h"
#include "pldm/train/data_source.h"
#include "pldm/train/distributed.h"
#include "pldm/train/probe.h"

#include <atomic>
#include <functional>
#include <map>
#include <string>

namespace pldm
{
namespace train
{
/// Optimisation schedule (`optim:`). The knobs are declared once, in params() (trainer.cpp).
struct OptimConfig
{
  OptimConfig() { params().defaults(*this); }
  double base_lr;            ///< peak LR = base_lr * batch_size / 256
  double weight_decay;       ///< Adam's coupled L2 (not AdamW)
  double warmup_fraction;    ///< linear warm-up from 0 over this share of the schedule
  double final_lr_fraction;  ///< the cosine ends at this share of the peak
  int epochs;
  bool extra_epoch;          ///< reference: trains epochs + 1 epochs; the cosine rebounds in the last one
  int64_t max_steps;         ///< > 0: train exactly this many steps, schedule fitted to them (reduced-scale runs)

  static const Params<OptimConfig>& params();
  static OptimConfig fromConfig(const ConfigNode& node);
  nlohmann::json toJson() const { return params().toJson(*this); }
};

/// Run settings (`run:`). The knobs are declared once, in params() (trainer.cpp).
struct RunConfig
{
  RunConfig() { params().defaults(*this); }
  uint64_t seed;           ///< up to int64 max
  int threads;
  std::string device;      ///< torch device ("cpu", "cuda", "cuda:1"); CUDA needs a CUDA build of libtorch
  int log_every;
  int checkpoint_every;
  int keep_every;          ///< also keep a copy of the checkpoint every this many steps (0: none), for learning curves
  double collapse_std;     ///< warn when the mean per-dim std of z_0 over the batch falls below this
  bool channels_last;
  int64_t normalizer_frames;

  static const Params<RunConfig>& params();
  /// Reads `run:`, then checks that `device` is a torch device this libtorch can use.
  static RunConfig fromConfig(const ConfigNode& node);
  /// Every knob; `seed` stays an unsigned JSON integer (checkpoints store this, sweeps hash it).
  nlohmann::json toJson() const;
};

/// A whole training config file (config/two_rooms/train/*.yaml).
struct TrainConfig
{
  std::string name = "pldm";
  std::string env = "two_rooms";  ///< a registered environment (envs/registry.h)
  std::string method = "pldm";    ///< a registered, trained method (methods/registry.h); reads its own sections
  std::string dataset;            ///< an .npz to train on; if empty, one is generated from `generate`
  std::string generate;           ///< dataset config to generate from (relative to this config's folder or cwd)
  int64_t generate_transitions = 0;  ///< > 0 overrides the dataset config's size
  /// The eval config this model's results are measured with (optional). Its method sections, resolved (PLDM: the
  /// planner), go into the checkpoint as `recommended`, which pldm_controller plans with unless a knob is set.
  std::string eval_config;
  nlohmann::json recommended;  ///< {section: settings}; null without eval_config
  data::LoaderConfig loader;
  OptimConfig optim;
  RunConfig run;
  // PLDM's sections (methods/pldm/pldm_learner.h reads them; the environments' data sources check the model).
  model::ModelConfig model;
  model::LossConfig loss;
  ProbeConfig probe;
  /// Any other method's own section, resolved by its read_training ({knob: value}), written into the checkpoint's
  /// config under the method's name. Null for PLDM.
  nlohmann::json method_settings;

  static TrainConfig fromFile(const std::string& path);
  static TrainConfig fromConfig(const ConfigNode& root, const std::string& base_dir);
  nlohmann::json toJson() const;
};

/// Peak LR, warm-up and cosine (reference Scheduler.adjust_learning_rate).
double learningRate(const OptimConfig& o, int batch_size, int64_t step, int64_t schedule_steps);

/// Throws ConfigError if `cfg` cannot train data-parallel over `world` ranks (its global batch must divide among
/// them). The trainer checks it too; a launcher calls it before the rendezvous, so a bad config fails at once.
void checkDataParallel(const TrainConfig& cfg, int world);

/// One progress report.
struct TrainProgress
{
  int64_t step = 0, total_steps = 0;
  /// Data-parallel: the ranks and the share of the window's time spent in the gradient all-reduce (0 alone).
  int world_size = 1;
  double allreduce_fraction = 0.0;
  double steps_per_s = 0.0, eta_s = 0.0, lr = 0.0, embedding_std = 0.0;
  std::map<std::string, double> losses;
};

/// Outcome of Trainer::run.
struct TrainResult
{
  std::string checkpoint;
  int64_t steps = 0;
  bool interrupted = false;
  std::map<std::string, double> final_losses;
  double seconds = 0.0;  ///< run()'s wall time (training; the data was built before)
  /// Data-parallel: the ranks, the seconds this rank spent in the gradient all-reduce and the floats it sums per step.
  int world_size = 1;
  double allreduce_seconds = 0.0;
  int64_t allreduce_floats = 0;
};

/// Trains into `output_dir` (checkpoint.pt, losses.csv, config.json, dataset.npz if generated, probe.pt).
class Trainer
{
public:
  /// With `resume`, continues from output_dir/checkpoint.pt; without it, refuses to overwrite an existing one.
  /// `data` builds the data source (default: the registered environment's, EnvEntry::data_source).
  /// `group`: this process is one rank of a data-parallel run (distributed.h; null: a single process). Every rank
  /// trains on its share of each batch of loader.batch_size (the global batch, so the schedule is the one-process
  /// run's); rank 0 alone writes the output folder, which every rank reads (a shared filesystem across nodes).
  Trainer(TrainConfig config, std::string output_dir, bool resume, const DataSourceFactory& data = nullptr,
          std::shared_ptr<Collective> group = nullptr);
  ~Trainer();

  /// Runs to the end, or until `*stop` becomes true (then saves a checkpoint). `on_progress` gets every log line.
  TrainResult run(const std::atomic<bool>* stop = nullptr,
                  const std::function<void(const TrainProgress&)>& on_progress = nullptr);

  std::string checkpointPath() const;

private:
  struct State;
  /// One call of run(): the loss log, the data position, the logging window and run()'s named steps.
  struct Run;
  std::unique_ptr<State> s_;
};

}  // namespace train
}  // namespace pldm
