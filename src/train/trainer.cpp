#include "pldm/train/trainer.h"

#include "pldm/envs/registry.h"
#include "pldm/methods/registry.h"
#include "pldm/runtime/torch_runtime.h"
#include "pldm/train/learner.h"

#include <algorithm>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

namespace pldm
{
namespace train
{
namespace fs = std::filesystem;

namespace
{
using Clock = std::chrono::steady_clock;

std::string resolvePath(const std::string& p, const std::string& base_dir)
{
  if (p.empty() || fs::path(p).is_absolute())
    return p;
  const fs::path rel = fs::path(base_dir) / p;
  if (fs::exists(rel))
    return rel.lexically_normal().string();
  return p;
}

std::string formatDuration(double s)
{
  if (!std::isfinite(s) || s < 0)
    return "?";
  const int64_t t = static_cast<int64_t>(s + 0.5);
  if (t >= 3600)
    return fmt::format("{}h{:02d}m", t / 3600, (t % 3600) / 60);
  if (t >= 60)
    return fmt::format("{}m{:02d}s", t / 60, t % 60);
  return fmt::format("{}s", t);
}
}  // namespace

const Params<OptimConfig>& OptimConfig::params()
{
  using C = OptimConfig;
  static const auto table =
      Params<C>()
          .add("base_lr", &C::base_lr, 0.0007, 1e-7, 10.0, "peak LR = base_lr * batch_size / 256")
          .add("weight_decay", &C::weight_decay, 1e-6, 0.0, 1.0, "Adam's coupled L2 (not AdamW)")
          .add("warmup_fraction", &C::warmup_fraction, 0.1, 0.0, 0.9,
               "linear warm-up from 0 over this share of the schedule")
          .add("final_lr_fraction", &C::final_lr_fraction, 0.001, 0.0, 1.0, "the cosine ends at this share of the peak")
          .add("epochs", &C::epochs, 2, 1, 10000, "passes over the dataset")
          .add("extra_epoch", &C::extra_epoch, true,
               "reference: trains epochs + 1 epochs; the cosine rebounds in the last one")
          .add("max_steps", &C::max_steps, 0, 0, 100000000,
               "> 0: train exactly this many steps, schedule fitted to them (reduced-scale runs)");
  return table;
}

OptimConfig OptimConfig::fromConfig(const ConfigNode& node)
{
  return params().make(node);
}

const Params<RunConfig>& RunConfig::params()
{
  using C = RunConfig;
  static const auto table =
      Params<C>()
          .add("seed", &C::seed, 101, 0, std::numeric_limits<int64_t>::max(),
               "the run's random streams (model init, the normaliser's frame sample)")
          .add("threads", &C::threads, 1, 1, 256, "torch CPU threads")
          .add("device", &C::device, "cpu", {},
               "torch device (cpu, cuda, cuda:1); CUDA needs a CUDA build of libtorch")
          .add("log_every", &C::log_every, 100, 1, 1000000, "steps between progress lines")
          .add("checkpoint_every", &C::checkpoint_every, 1000, 1, 100000000, "steps between checkpoints")
          .add("keep_every", &C::keep_every, 0, 0, 100000000,
               "also keep snapshots/step_<N>.pt every this many steps (0: none): a learning curve's checkpoints")
          .add("collapse_std", &C::collapse_std, 0.05, 0.0, 10.0,
               "warn when the mean per-dim std of z_0 over the batch falls below this")
          .add("channels_last", &C::channels_last, true,
               "channels-last memory format for the model and its image batches")
          .add("normalizer_frames", &C::normalizer_frames, 102400, 1, 100000000,
               "frames sampled to fit the normaliser");
  return table;
}

RunConfig RunConfig::fromConfig(const ConfigNode& node)
{
  RunConfig c;
  params().read(node, c);
  // Not a range: the device must parse, and CUDA must be usable by this libtorch.
  try
  {
    const torch::Device dev(c.device);
    if (dev.is_cuda() && !torch::cuda::is_available())
      node.fail("device", fmt::format("= {}: this libtorch has no usable CUDA device (Debian's libtorch is CPU-only)",
                                      c.device));
  }
  catch (const c10::Error&)
  {
    node.fail("device", fmt::format("= `{}` is not a torch device (expected cpu, cuda or cuda:N)", c.device));
  }
  return c;
}

nlohmann::json RunConfig::toJson() const
{
  return params().toJson(*this);  // the seed stays unsigned (an unsigned member)
}

TrainConfig TrainConfig::fromFile(const std::string& path)
{
  ConfigNode root = ConfigNode::loadFile(path);
  TrainConfig c = fromConfig(root, fs::path(path).parent_path().string());
  root.checkNoUnknownKeys();
  return c;
}

namespace
{
/// `eval_config`: the eval config the model's results are measured with; its method sections are resolved (and
/// validated) now, so that the checkpoint carries them.
void readRecommended(const ConfigNode& root, const std::string& base_dir, const methods::MethodEntry& m,
                     TrainConfig& c)
{
  c.eval_config = resolvePath(root.getString("eval_config", ""), base_dir);
  if (c.eval_config.empty())
    return;
  if (!fs::is_regular_file(c.eval_config))
    root.fail("eval_config", fmt::format("= {}: no such file", c.eval_config));
  if (!m.resolve_eval)
    root.fail("eval_config", fmt::format("is set, but method {} has no eval settings to recommend", c.method));
  c.recommended = m.resolve_eval(ConfigNode::loadFile(c.eval_config));
}
}  // namespace

TrainConfig TrainConfig::fromConfig(const ConfigNode& root, const std::string& base_dir)
{
  TrainConfig c;
  c.name = root.getString("name", c.name);
  c.env = root.getString("env", c.env);
  c.method = root.getString("method", c.method);
  const ConfigNode d = root.child("data");
  c.dataset = resolvePath(d.getString("dataset", ""), base_dir);
  c.generate = resolvePath(d.getString("generate", ""), base_dir);
  c.generate_transitions = d.getInt("transitions", 0, 0, 2000000000);
  if (c.dataset.empty() && c.generate.empty())
    d.fail("dataset", "and data.generate are both empty: name a dataset file or a dataset config to generate");
  c.loader = data::LoaderConfig::fromConfig(root.child("loader"));
  c.optim = OptimConfig::fromConfig(root.child("optim"));
  c.run = RunConfig::fromConfig(root.child("run"));
  if (!envs::registry().find(c.env))
    root.fail("env", fmt::format("= {} is not a registered environment (registered: {})", c.env,
                                 envs::registry().listing()));
  const methods::MethodEntry* m = methods::registry().find(c.method);
  if (!m)
    root.fail("method", fmt::format("= {} is not a registered method (registered: {})", c.method,
                                    methods::registry().listing()));
  if (!m->make_learner)
    root.fail("method", fmt::format("= {} is not a trained method", c.method));
  // The method's own sections (PLDM: model, loss, probe), read after the generic ones they may depend on.
  if (m->read_training)
    m->read_training(root, c);
  readRecommended(root, base_dir, *m, c);
  return c;
}

nlohmann::json TrainConfig::toJson() const
{
  nlohmann::json j = {{"name", name},
          {"env", env},
          {"method", method},
          {"data", {{"dataset", dataset}, {"generate", generate}, {"transitions", generate_transitions}}},
          {"loader", loader.toJson()},
          {"model", model.toJson()},
          {"loss", loss.toJson()},
          {"optim", optim.toJson()},
          {"run", run.toJson()},
          {"probe", probe.toJson()}};
  // Only where set, so that configs without one keep their resolved form (and sweep keys).
  if (!eval_config.empty())
    j["eval_config"] = eval_config, j["recommended"] = recommended;
  if (!method_settings.is_null())
    j[method] = method_settings;
  return j;
}

double learningRate(const OptimConfig& o, int batch_size, int64_t step, int64_t schedule_steps)
{
  const double peak = o.base_lr * batch_size / 256.0;
  const double warmup = std::floor(o.warmup_fraction * static_cast<double>(schedule_steps));
  if (step < warmup)
    return peak * static_cast<double>(step) / warmup;
  const double end = o.final_lr_fraction * peak;
  const double q = (static_cast<double>(step) - warmup) / std::max(1.0, schedule_steps - warmup);
  // q > 1 in the reference's extra epoch: the cosine rises again, as it does there.
  return end + (peak - end) * 0.5 * (1.0 + std::cos(M_PI * q));
}

struct Trainer::State
{
  TrainConfig cfg;
  std::string out_dir;
  std::unique_ptr<TrainingDataSource> data;
  std::unique_ptr<Learner> learner;
  int64_t step = 0, schedule_steps = 0, run_steps = 0, steps_per_epoch = 0;
  std::vector<std::string> csv_columns;
  // Data-parallel: the process group and its gradient all-reduce (null alone); only the lead (rank 0) writes files.
  std::shared_ptr<Collective> group;
  std::unique_ptr<GradientSync> sync;
  int rank = 0, world = 1;
  bool lead() const { return rank == 0; }
};

namespace
{
/// How long the other ranks wait for rank 0 to build (perhaps generate) the dataset.
constexpr double kDataWaitS = 6 * 3600.0;

/// A data-parallel rank's share of each batch: the loader's shard.
void shardLoader(TrainConfig& cfg, int rank, int world)
{
  checkDataParallel(cfg, world);
  cfg.loader.shard_index = rank;
  cfg.loader.shard_count = world;
}
}  // namespace

void checkDataParallel(const TrainConfig& cfg, int world)
{
  if (cfg.loader.batch_size % world != 0)
    throw ConfigError(fmt::format("loader.batch_size = {} (the global batch) is not divisible by the {} data-parallel "
                                  "ranks", cfg.loader.batch_size, world));
}

Trainer::Trainer(TrainConfig config, std::string output_dir, bool resume, const DataSourceFactory& data,
                 std::shared_ptr<Collective> group)
  : s_(std::make_unique<State>())
{
  State& s = *s_;
  s.cfg = std::move(config);
  s.out_dir = std::move(output_dir);
  s.group = std::move(group);
  if (s.group && s.group->worldSize() > 1)
  {
    s.rank = s.group->rank();
    s.world = s.group->worldSize();
    shardLoader(s.cfg, s.rank, s.world);
  }
  runtime::initTorchRuntime({s.cfg.run.threads, true});
  fs::create_directories(s.out_dir);
  const std::string ckpt = checkpointPath();
  if (!resume && fs::exists(ckpt))
    throw std::runtime_error(fmt::format("{} already exists: pass --resume to continue that run, or choose another "
                                         "--output (nothing was overwritten)", ckpt));
  if (resume && !fs::exists(ckpt))
    throw std::runtime_error(fmt::format("--resume: there is no checkpoint to resume at {}", ckpt));

  CheckpointMeta prior;
  if (resume)
    prior = readCheckpointMeta(ckpt);
  if (resume && prior.env != s.cfg.env)
    throw CheckpointError(fmt::format("{}: a checkpoint for env `{}`, but the config trains env `{}`", ckpt, prior.env,
                                      s.cfg.env));
  if (resume && prior.method != s.cfg.method)
    throw CheckpointError(fmt::format("{}: a checkpoint of method `{}`, but the config trains method `{}`", ckpt,
                                      prior.method, s.cfg.method));
  // Rank 0 builds its data first (it may generate the dataset into out_dir); the others then read what it wrote.
  if (s.world > 1 && !s.lead())
    s.group->waitDone("pldm/data_ready", kDataWaitS);
  s.data = (data ? data : DataSourceFactory(envs::registry().at(s.cfg.env).data_source))(
      s.cfg, s.out_dir, resume ? &prior : nullptr);
  if (s.world > 1 && s.lead())
    s.group->markDone("pldm/data_ready");
  const auto& method = methods::registry().at(s.cfg.method);
  if (!method.make_learner)
    throw std::invalid_argument(fmt::format("method `{}` is not a trained method", s.cfg.method));
  s.learner = method.make_learner(s.cfg, *s.data);

  s.steps_per_epoch = s.data->batchesPerEpoch();
  if (s.cfg.optim.max_steps > 0)
    s.schedule_steps = s.run_steps = s.cfg.optim.max_steps;
  else
  {
    s.schedule_steps = s.cfg.optim.epochs * s.steps_per_epoch;
    s.run_steps = (s.cfg.optim.epochs + (s.cfg.optim.extra_epoch ? 1 : 0)) * s.steps_per_epoch;
  }
  if (resume)
  {
    s.step = s.learner->restore(ckpt).step;
    if (s.lead())
      spdlog::info("resuming {} at step {}/{}", ckpt, s.step, s.run_steps);
  }
  if (s.world > 1)
  {
    s.sync = std::make_unique<GradientSync>(s.group);
    s.learner->attach(*s.sync, s.rank, s.world);  // every replica starts as rank 0's
  }
  if (s.lead())
    std::ofstream(fs::path(s.out_dir) / "config.json") << s.cfg.toJson().dump(2) << "\n";
}

Trainer::~Trainer() = default;

std::string Trainer::checkpointPath() const
{
  return (fs::path(s_->out_dir) / "checkpoint.pt").string();
}

struct Trainer::Run
{
  using ProgressFn = std::function<void(const TrainProgress&)>;

  Run(State& state, std::string checkpoint)
    : s(state), batch_size(state.cfg.loader.batch_size), device(state.cfg.run.device)
  {
    result.checkpoint = std::move(checkpoint);
  }

  State& s;
  const int batch_size;
  const torch::Device device;
  TrainResult result;
  std::ofstream csv;
  bool header_written = false;
  int64_t epoch = 0;
  TrainBatch batch;
  double lr = 0.0;
  // The logging window: loss sums since the last progress line.
  std::map<std::string, double> window_sum;
  int window_n = 0;
  Clock::time_point t_window;
  int64_t window_first = 0;
  double window_allreduce_s = 0.0;  // GradientSync's all-reduce seconds at the window's start
  CheckpointMeta meta;

  /// Opens losses.csv. On resume it keeps only the rows up to the checkpoint, so no step appears twice. The kept rows
  /// are written to a temporary file and renamed into place: a kill at any moment leaves the old log or the new one.
  void prepareLossLog()
  {
    if (!s.lead())
      return;
    const fs::path csv_path = fs::path(s.out_dir) / "losses.csv";
    const std::vector<std::string> kept = s.step > 0 ? rowsUpTo(csv_path, s.step) : std::vector<std::string>();
    const fs::path tmp = csv_path.string() + ".tmp";
    {
      std::ofstream out(tmp, std::ios::trunc);
      for (const auto& l : kept)
        out << l << "\n";
      out.flush();
      if (!out)
        throw std::runtime_error(fmt::format("cannot write {}", tmp.string()));
    }
    fs::rename(tmp, csv_path);
    csv.open(csv_path, std::ios::app);
    header_written = !kept.empty();
  }

  /// The header and the whole rows of `csv` up to `step`; a row cut short by a kill (too few columns) is dropped.
  static std::vector<std::string> rowsUpTo(const fs::path& csv, int64_t step)
  {
    std::vector<std::string> kept;
    std::ifstream in(csv);
    std::string line;
    if (!std::getline(in, line))
      return kept;
    kept.push_back(line);
    const auto columns = std::count(line.begin(), line.end(), ',');
    while (std::getline(in, line))
    {
      const auto comma = line.find(',');
      const std::string first = line.substr(0, comma);
      const bool whole = comma != std::string::npos && !first.empty() &&
                         first.find_first_not_of("0123456789") == std::string::npos &&
                         std::count(line.begin(), line.end(), ',') == columns;
      if (whole && std::stoll(first) <= step)
        kept.push_back(line);
    }
    return kept;
  }

  /// Whether to stop before the next step. Data-parallel, a stop is voted through the next step's all-reduce, so that
  /// every rank stops after the same step (and rank 0's checkpoint is every rank's state).
  bool stopNow(const std::atomic<bool>* stop)
  {
    const bool local = stop && stop->load();
    if (!s.sync)
      return local;
    s.sync->voteStop(local);
    return s.sync->stopRequested();
  }

  /// Puts the data source where the step count says (exact resume).
  void seekToStep()
  {
    epoch = s.step / s.steps_per_epoch;
    if (s.learner->drawsOwnSamples())
      return;
    s.data->startEpoch(epoch);
    s.data->skipBatches(s.step % s.steps_per_epoch);
  }

  void startWindow()
  {
    window_sum.clear();
    window_n = 0;
    t_window = Clock::now();
    window_first = s.step;
    window_allreduce_s = s.sync ? s.sync->allreduceSeconds() : 0.0;
  }

  /// What every checkpoint of the run records besides its step and losses.
  void prepareMeta()
  {
    meta.total_steps = s.run_steps;
    meta.config = s.cfg.toJson();
    const nlohmann::json info = s.data->checkpointInfo();
    for (const auto& kv : info.items())
      meta.config[kv.key()] = kv.value();  // e.g. the layout(s) the model saw, for evaluators
    meta.normalizer = s.data->normalizer();
    meta.env = s.data->env();
    meta.method = s.learner->method();
  }

  /// The next batch, rolling over into the next epoch at the end of one.
  void nextBatch()
  {
    batch.step = s.step;
    if (s.learner->drawsOwnSamples())
      return;
    if (!s.data->next(batch, device, s.cfg.run.channels_last))
    {
      s.data->startEpoch(++epoch);
      if (!s.data->next(batch, device, s.cfg.run.channels_last))
        throw std::runtime_error("Trainer: the data source yields no batch in a fresh epoch");
    }
  }

  /// One optimisation step at the scheduled LR; its loss terms join the window.
  LossTerms trainStep()
  {
    lr = learningRate(s.cfg.optim, batch_size, s.step, s.schedule_steps);
    LossTerms terms = s.learner->step(batch, lr);
    ++s.step;
    for (const auto& kv : terms)
      window_sum[kv.first] += kv.second.item<double>();
    ++window_n;
    return terms;
  }

  /// The window's rates and average losses (these become the final losses), and the embedding health figure.
  TrainProgress windowAverages(std::optional<double>* embedding_std)
  {
    TrainProgress p;
    p.step = s.step;
    p.total_steps = s.run_steps;
    const double el = std::chrono::duration<double>(Clock::now() - t_window).count();
    p.steps_per_s = el > 0 ? (s.step - window_first) / el : 0.0;
    p.eta_s = p.steps_per_s > 0 ? (s.run_steps - s.step) / p.steps_per_s : 0.0;
    p.lr = lr;
    *embedding_std = s.learner->embeddingStd();
    p.embedding_std = embedding_std->value_or(0.0);
    for (const auto& kv : window_sum)
      p.losses[kv.first] = kv.second / window_n;
    if (s.world > 1)
      averageOverRanks(p);
    result.final_losses = p.losses;
    return p;
  }

  /// Data-parallel: the logged losses and embedding std are the ranks' means (every rank logs at the same steps, and
  /// their window sums have the same keys), and the all-reduce's share of the window's time is reported.
  void averageOverRanks(TrainProgress& p)
  {
    std::vector<float> v;
    for (const auto& kv : p.losses)
      v.push_back(static_cast<float>(kv.second));
    v.push_back(static_cast<float>(p.embedding_std));
    auto t = torch::tensor(v);
    s.group->allreduceSum(t);
    t.div_(s.world);
    size_t i = 0;
    for (auto& kv : p.losses)
      kv.second = t[static_cast<int64_t>(i++)].item<double>();
    p.embedding_std = t[static_cast<int64_t>(i)].item<double>();
    p.world_size = s.world;
    const double el = std::chrono::duration<double>(Clock::now() - t_window).count();
    p.allreduce_fraction = el > 0 ? (s.sync->allreduceSeconds() - window_allreduce_s) / el : 0.0;
  }

  // The progress line and the CSV row read p.losses with operator[], so a term missing from the window reads as 0
  // (and is then in p.losses for on_progress too).
  void printProgress(TrainProgress& p, const LossTerms& terms)
  {
    std::string line;
    for (const auto& kv : terms)
      if (kv.first != "total")
        line += fmt::format(" {} {:.4g}", kv.first, p.losses[kv.first]);
    const std::string ranks =
        p.world_size > 1 ? fmt::format(" | {} ranks, all-reduce {:.0f}%", p.world_size, 100 * p.allreduce_fraction) : "";
    std::fprintf(stderr, "[pldm_train] step %lld/%lld (%.1f%%) loss %.4g |%s | lr %.2e | %.2f steps/s | ETA %s | z-std %.3f%s\n",
                 static_cast<long long>(s.step), static_cast<long long>(s.run_steps), 100.0 * s.step / s.run_steps,
                 p.losses["total"], line.c_str(), lr, p.steps_per_s, formatDuration(p.eta_s).c_str(), p.embedding_std,
                 ranks.c_str());
  }

  /// One losses.csv row; the columns are the first logged step's terms, the header is written once per file.
  void writeCsvRow(TrainProgress& p, const LossTerms& terms)
  {
    if (s.csv_columns.empty())
      for (const auto& kv : terms)
        s.csv_columns.push_back(kv.first);
    if (!header_written)
    {
      csv << "step,lr,steps_per_s,embedding_std";
      for (const auto& c : s.csv_columns)
        csv << "," << c;
      csv << "\n";
      header_written = true;
    }
    csv << s.step << "," << lr << "," << p.steps_per_s << "," << p.embedding_std;
    for (const auto& c : s.csv_columns)
      csv << "," << p.losses[c];
    csv << "\n" << std::flush;
  }

  /// Closes the logging window: the progress line, the collapse warning, the CSV row and on_progress.
  void logProgress(const LossTerms& terms, const ProgressFn& on_progress)
  {
    std::optional<double> embedding_std;
    TrainProgress p = windowAverages(&embedding_std);
    if (!s.lead())
    {
      startWindow();
      return;
    }
    printProgress(p, terms);
    if (embedding_std && p.embedding_std < s.cfg.run.collapse_std)
      spdlog::warn("embedding collapse: the mean per-dimension std of z_0 over the batch is {:.4f} < {} "
                   "(run.collapse_std); check the variance/covariance coefficients", p.embedding_std,
                   s.cfg.run.collapse_std);
    writeCsvRow(p, terms);
    if (on_progress)
      on_progress(p);
    startWindow();
  }

  void save()
  {
    if (!s.lead())
      return;
    csv.flush();  // every row up to this checkpoint is on disk before it: a resume never lacks one
    meta.step = s.step;
    meta.losses = result.final_losses;
    s.learner->save(result.checkpoint, meta);
    keepSnapshot();
  }

  /// Whether this step keeps a snapshot (run.keep_every; 0: never).
  bool snapshotStep() const { return s.cfg.run.keep_every > 0 && s.step % s.cfg.run.keep_every == 0; }

  /// A copy of the checkpoint just written, at every keep_every-th step (evaluated later for a learning curve).
  void keepSnapshot()
  {
    if (!snapshotStep())
      return;
    const fs::path dir = fs::path(s.out_dir) / "snapshots";
    fs::create_directories(dir);
    const fs::path dst = dir / fmt::format("step_{:08d}.pt", s.step);
    const fs::path tmp = dst.string() + ".tmp";
    fs::copy_file(result.checkpoint, tmp, fs::copy_options::overwrite_existing);
    fs::rename(tmp, dst);  // atomic: a snapshot is whole or absent
  }

  /// After the loop: an interrupted run saves where it stopped; a finished one lets the learner finish (the probe).
  TrainResult wrapUp(Clock::time_point t_start)
  {
    if (result.interrupted)
    {
      save();
      spdlog::info("interrupted: checkpoint saved at step {} ({}); continue with --resume", s.step, result.checkpoint);
    }
    result.steps = s.step;
    result.seconds = std::chrono::duration<double>(Clock::now() - t_start).count();
    if (s.sync)
    {
      result.world_size = s.world;
      result.allreduce_seconds = s.sync->allreduceSeconds();
      result.allreduce_floats = s.sync->bufferSize();
    }
    if (!result.interrupted && s.lead())
      s.learner->finish(*s.data, s.out_dir);
    return std::move(result);
  }
};

TrainResult Trainer::run(const std::atomic<bool>* stop, const std::function<void(const TrainProgress&)>& on_progress)
{
  State& s = *s_;
  const auto t_start = Clock::now();
  Run r(s, checkpointPath());
  r.prepareLossLog();
  r.seekToStep();
  r.startWindow();
  r.prepareMeta();
  while (s.step < s.run_steps)
  {
    if (r.stopNow(stop))
    {
      r.result.interrupted = true;
      break;
    }
    r.nextBatch();
    const LossTerms terms = r.trainStep();
    const bool last = s.step == s.run_steps;
    if (s.step % s.cfg.run.log_every == 0 || last)
      r.logProgress(terms, on_progress);
    if (s.step % s.cfg.run.checkpoint_every == 0 || r.snapshotStep() || last)
      r.save();
  }
  return r.wrapUp(t_start);
}

}  // namespace train
}  // namespace pldm
