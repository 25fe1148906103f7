#include "pldm/train/trainer.h"

#include "pldm/envs/registry.h"
#include "pldm/runtime/torch_runtime.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace pldm
{
namespace train
{
namespace fs = std::filesystem;

namespace
{
std::string resolvePath(const std::string& p, const std::string& base_dir)
{
  if (p.empty() || fs::path(p).is_absolute())
    return p;
  const fs::path rel = fs::path(base_dir) / p;
  if (fs::exists(rel))
    return rel.lexically_normal().string();
  return p;
}

void toChannelsLast(torch::nn::Module& m)
{
  torch::NoGradGuard ng;
  for (auto& p : m.parameters())
    if (p.dim() == 4)
      p.set_data(p.contiguous(torch::MemoryFormat::ChannelsLast));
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

TrainConfig TrainConfig::fromFile(const std::string& path)
{
  ConfigNode root = ConfigNode::loadFile(path);
  TrainConfig c = fromConfig(root, fs::path(path).parent_path().string());
  root.checkNoUnknownKeys();
  return c;
}

TrainConfig TrainConfig::fromConfig(const ConfigNode& root, const std::string& base_dir)
{
  TrainConfig c;
  c.name = root.getString("name", c.name);
  c.env = root.getString("env", c.env);
  const ConfigNode d = root.child("data");
  c.dataset = resolvePath(d.getString("dataset", ""), base_dir);
  c.generate = resolvePath(d.getString("generate", ""), base_dir);
  c.generate_transitions = d.getInt("transitions", 0, 0, 2000000000);
  if (c.dataset.empty() && c.generate.empty())
    d.fail("dataset", "and data.generate are both empty: name a dataset file or a dataset config to generate");
  c.loader = data::LoaderConfig::fromConfig(root.child("loader"));
  c.model = model::ModelConfig::fromConfig(root.child("model"));
  c.loss = model::LossConfig::fromConfig(root.child("loss"));
  const ConfigNode o = root.child("optim");
  c.optim.base_lr = o.getDouble("base_lr", c.optim.base_lr, 1e-7, 10.0);
  c.optim.weight_decay = o.getDouble("weight_decay", c.optim.weight_decay, 0.0, 1.0);
  c.optim.warmup_fraction = o.getDouble("warmup_fraction", c.optim.warmup_fraction, 0.0, 0.9);
  c.optim.final_lr_fraction = o.getDouble("final_lr_fraction", c.optim.final_lr_fraction, 0.0, 1.0);
  c.optim.epochs = static_cast<int>(o.getInt("epochs", c.optim.epochs, 1, 10000));
  c.optim.extra_epoch = o.getBool("extra_epoch", c.optim.extra_epoch);
  c.optim.max_steps = o.getInt("max_steps", c.optim.max_steps, 0, 100000000);
  const ConfigNode r = root.child("run");
  c.run.seed = static_cast<uint64_t>(r.getInt("seed", static_cast<int64_t>(c.run.seed), 0, std::numeric_limits<int64_t>::max()));
  c.run.threads = static_cast<int>(r.getInt("threads", c.run.threads, 1, 256));
  c.run.device = r.getString("device", c.run.device);
  try
  {
    const torch::Device dev(c.run.device);
    if (dev.is_cuda() && !torch::cuda::is_available())
      r.fail("device", fmt::format("= {}: this libtorch has no usable CUDA device (Debian's libtorch is CPU-only)",
                                   c.run.device));
  }
  catch (const c10::Error&)
  {
    r.fail("device", fmt::format("= `{}` is not a torch device (expected cpu, cuda or cuda:N)", c.run.device));
  }
  c.run.log_every = static_cast<int>(r.getInt("log_every", c.run.log_every, 1, 1000000));
  c.run.checkpoint_every = static_cast<int>(r.getInt("checkpoint_every", c.run.checkpoint_every, 1, 100000000));
  c.run.collapse_std = r.getDouble("collapse_std", c.run.collapse_std, 0.0, 10.0);
  c.run.channels_last = r.getBool("channels_last", c.run.channels_last);
  c.run.normalizer_frames = r.getInt("normalizer_frames", c.run.normalizer_frames, 1, 100000000);
  const ConfigNode p = root.child("probe");
  c.probe.enabled = p.getBool("enabled", c.probe.enabled);
  c.probe.epochs = static_cast<int>(p.getInt("epochs", c.probe.epochs, 1, 1000));
  c.probe.batches_per_epoch = static_cast<int>(p.getInt("batches_per_epoch", c.probe.batches_per_epoch, 1, 1000000));
  c.probe.eval_batches = static_cast<int>(p.getInt("eval_batches", c.probe.eval_batches, 1, 100000));
  c.probe.lr = p.getDouble("lr", c.probe.lr, 1e-7, 1.0);
  c.probe.hidden = static_cast<int>(p.getInt("hidden", c.probe.hidden, 8, 8192));
  if ((c.loader.window - 1) % c.model.action_chunk != 0)
    root.child("model").fail("action_chunk", fmt::format("= {} does not divide the {} actions of a training window "
                                                         "(loader.window - 1 = {})", c.model.action_chunk,
                                                         c.loader.window - 1, c.loader.window - 1));
  // The environment's own checks (which encoders can read its observations, which loader settings fit its data).
  const envs::EnvEntry* e = envs::registry().find(c.env);
  if (!e)
    root.fail("env", fmt::format("= {} is not a registered environment (registered: {})", c.env,
                                 envs::registry().listing()));
  if (e->check_training)
    e->check_training(c, root);
  return c;
}

nlohmann::json TrainConfig::toJson() const
{
  return {{"name", name},
          {"env", env},
          {"data", {{"dataset", dataset}, {"generate", generate}, {"transitions", generate_transitions}}},
          {"loader",
           {{"window", loader.window}, {"batch_size", loader.batch_size}, {"shuffle", loader.shuffle},
            {"drop_last", loader.drop_last}, {"seed", loader.seed}, {"normalize", loader.normalize}}},
          {"model", model.toJson()},
          {"loss", loss.toJson()},
          {"optim",
           {{"base_lr", optim.base_lr}, {"weight_decay", optim.weight_decay}, {"warmup_fraction", optim.warmup_fraction},
            {"final_lr_fraction", optim.final_lr_fraction}, {"epochs", optim.epochs}, {"extra_epoch", optim.extra_epoch},
            {"max_steps", optim.max_steps}}},
          {"run",
           {{"seed", run.seed}, {"threads", run.threads}, {"device", run.device}, {"log_every", run.log_every},
            {"checkpoint_every", run.checkpoint_every}, {"collapse_std", run.collapse_std},
            {"channels_last", run.channels_last}, {"normalizer_frames", run.normalizer_frames}}},
          {"probe",
           {{"enabled", probe.enabled}, {"epochs", probe.epochs}, {"batches_per_epoch", probe.batches_per_epoch},
            {"eval_batches", probe.eval_batches}, {"lr", probe.lr}, {"hidden", probe.hidden}}}};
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
  model::WorldModel model{nullptr};
  model::JepaLoss loss{nullptr};
  std::unique_ptr<torch::optim::Adam> optimizer;
  int64_t step = 0, schedule_steps = 0, run_steps = 0, steps_per_epoch = 0;
  std::vector<std::string> csv_columns;
};

Trainer::Trainer(TrainConfig config, std::string output_dir, bool resume, const DataSourceFactory& data)
  : s_(std::make_unique<State>())
{
  State& s = *s_;
  s.cfg = std::move(config);
  s.out_dir = std::move(output_dir);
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
  s.data = (data ? data : DataSourceFactory(envs::registry().at(s.cfg.env).data_source))(
      s.cfg, s.out_dir, resume ? &prior : nullptr);
  s.data->checkModel(s.cfg.model);

  torch::manual_seed(s.cfg.run.seed);
  s.model = model::makeWorldModel(s.cfg.model);
  s.loss = model::JepaLoss(s.cfg.loss, s.model->latentShape(), s.cfg.model.action_dim);
  s.model->to(torch::Device(s.cfg.run.device));
  s.loss->to(torch::Device(s.cfg.run.device));
  if (s.cfg.run.channels_last)
    toChannelsLast(*s.model);
  std::vector<torch::Tensor> params = s.model->parameters();
  for (auto& p : s.loss->trainableParameters())
    params.push_back(p);
  s.optimizer = std::make_unique<torch::optim::Adam>(
      params, torch::optim::AdamOptions(s.cfg.optim.base_lr).weight_decay(s.cfg.optim.weight_decay));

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
    const CheckpointMeta m = restoreTraining(ckpt, s.cfg.model, s.model, s.loss, *s.optimizer);
    const auto diff = jsonDifferences(m.config.at("loss"), s.cfg.loss.toJson(), "loss");
    if (!diff.empty())
      spdlog::warn("resuming with a different loss config than the checkpoint's: {}", fmt::join(diff, ", "));
    s.step = m.step;
    spdlog::info("resuming {} at step {}/{}", ckpt, s.step, s.run_steps);
  }
  std::ofstream(fs::path(s.out_dir) / "config.json") << s.cfg.toJson().dump(2) << "\n";
}

Trainer::~Trainer() = default;

std::string Trainer::checkpointPath() const
{
  return (fs::path(s_->out_dir) / "checkpoint.pt").string();
}

TrainResult Trainer::run(const std::atomic<bool>* stop, const std::function<void(const TrainProgress&)>& on_progress)
{
  State& s = *s_;
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  TrainResult result;
  result.checkpoint = checkpointPath();
  const int B = s.cfg.loader.batch_size, T = s.cfg.loader.window;
  const torch::Device device(s.cfg.run.device);
  std::vector<int64_t> zshape = {T, B};
  for (auto d : s.model->latentShape())
    zshape.push_back(d);

  // Losses CSV: on resume keep only the rows up to the checkpoint, so no step appears twice.
  const fs::path csv_path = fs::path(s.out_dir) / "losses.csv";
  std::vector<std::string> kept;
  if (s.step > 0 && fs::exists(csv_path))
  {
    std::ifstream in(csv_path);
    std::string line;
    while (std::getline(in, line))
    {
      if (kept.empty())
      {
        kept.push_back(line);
        continue;
      }
      if (std::stoll(line.substr(0, line.find(','))) <= s.step)
        kept.push_back(line);
    }
  }
  std::ofstream csv(csv_path, std::ios::trunc);
  for (const auto& l : kept)
    csv << l << "\n";
  bool header_written = !kept.empty();

  int64_t epoch = s.step / s.steps_per_epoch;
  s.data->startEpoch(epoch);
  s.data->skipBatches(s.step % s.steps_per_epoch);
  s.model->train();
  TrainBatch batch;
  std::map<std::string, double> window_sum;
  int window_n = 0;
  auto t_window = Clock::now();
  int64_t window_first = s.step;
  double last_std = 0.0, lr = 0.0;
  CheckpointMeta meta;
  meta.total_steps = s.run_steps;
  meta.config = s.cfg.toJson();
  const nlohmann::json info = s.data->checkpointInfo();
  for (const auto& kv : info.items())
    meta.config[kv.key()] = kv.value();  // e.g. the layout(s) the model saw, for evaluators
  meta.normalizer = s.data->normalizer();
  meta.env = s.data->env();

  auto save = [&]() {
    meta.step = s.step;
    meta.losses = result.final_losses;
    saveCheckpoint(checkpointPath(), s.model, &s.loss, s.optimizer.get(), meta);
  };

  while (s.step < s.run_steps)
  {
    if (stop && stop->load())
    {
      result.interrupted = true;
      break;
    }
    if (!s.data->next(batch, device, s.cfg.run.channels_last))
    {
      s.data->startEpoch(++epoch);
      if (!s.data->next(batch, device, s.cfg.run.channels_last))
        throw std::runtime_error("Trainer: the data source yields no batch in a fresh epoch");
    }
    const auto& acts = batch.actions;
    auto z = s.model->encode(batch.obs, batch.proprio).view(zshape);
    auto zhat = s.model->rolloutAll(z[0], acts);
    auto out = s.loss->forward(z, zhat, acts);

    lr = learningRate(s.cfg.optim, B, s.step, s.schedule_steps);
    for (auto& g : s.optimizer->param_groups())
      static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
    s.optimizer->zero_grad();
    out.total.backward();
    s.optimizer->step();
    ++s.step;

    for (const auto& kv : out.terms)
      window_sum[kv.first] += kv.second.item<double>();
    ++window_n;

    const bool last = s.step == s.run_steps;
    if (s.step % s.cfg.run.log_every == 0 || last)
    {
      TrainProgress p;
      p.step = s.step;
      p.total_steps = s.run_steps;
      const double el = std::chrono::duration<double>(Clock::now() - t_window).count();
      p.steps_per_s = el > 0 ? (s.step - window_first) / el : 0.0;
      p.eta_s = p.steps_per_s > 0 ? (s.run_steps - s.step) / p.steps_per_s : 0.0;
      p.lr = lr;
      {
        torch::NoGradGuard ng;
        last_std = z[0].flatten(1).std(0).mean().item<double>();
      }
      p.embedding_std = last_std;
      for (const auto& kv : window_sum)
        p.losses[kv.first] = kv.second / window_n;
      result.final_losses = p.losses;
      std::string terms;
      for (const auto& kv : out.terms)
        if (kv.first != "total")
          terms += fmt::format(" {} {:.4g}", kv.first, p.losses[kv.first]);
      std::fprintf(stderr, "[pldm_train] step %lld/%lld (%.1f%%) loss %.4g |%s | lr %.2e | %.2f steps/s | ETA %s | z-std %.3f\n",
                   static_cast<long long>(s.step), static_cast<long long>(s.run_steps), 100.0 * s.step / s.run_steps,
                   p.losses["total"], terms.c_str(), lr, p.steps_per_s, formatDuration(p.eta_s).c_str(), last_std);
      if (last_std < s.cfg.run.collapse_std)
        spdlog::warn("embedding collapse: the mean per-dimension std of z_0 over the batch is {:.4f} < {} "
                     "(run.collapse_std); check the variance/covariance coefficients", last_std, s.cfg.run.collapse_std);
      if (s.csv_columns.empty())
        for (const auto& kv : out.terms)
          s.csv_columns.push_back(kv.first);
      if (!header_written)
      {
        csv << "step,lr,steps_per_s,embedding_std";
        for (const auto& c : s.csv_columns)
          csv << "," << c;
        csv << "\n";
        header_written = true;
      }
      csv << s.step << "," << lr << "," << p.steps_per_s << "," << last_std;
      for (const auto& c : s.csv_columns)
        csv << "," << p.losses[c];
      csv << "\n" << std::flush;
      if (on_progress)
        on_progress(p);
      window_sum.clear();
      window_n = 0;
      t_window = Clock::now();
      window_first = s.step;
    }
    if (s.step % s.cfg.run.checkpoint_every == 0 || last)
      save();
  }
  if (result.interrupted)
  {
    save();
    spdlog::info("interrupted: checkpoint saved at step {} ({}); continue with --resume", s.step, checkpointPath());
  }
  result.steps = s.step;
  result.seconds = std::chrono::duration<double>(Clock::now() - t_start).count();
  if (!result.interrupted && s.cfg.probe.enabled)
  {
    const auto report = trainProbe(s.model, *s.data, s.cfg.probe, s.cfg.run.channels_last,
                                   (fs::path(s.out_dir) / "probe.pt").string());
    nlohmann::json j = {{"rmse_px_per_step", report.rmse_px}};
    std::ofstream(fs::path(s.out_dir) / "probe.json") << j.dump(2) << "\n";
    spdlog::info("probe RMSE (env units) at prediction step 0 / last: {:.3f} / {:.3f}", report.rmse_px.front(),
                 report.rmse_px.back());
  }
  return result;
}

}  // namespace train
}  // namespace pldm
