#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "pldm/train/probe.h"
#include "pldm/train/data_source.h"

#include <filesystem>

namespace pldm
{
namespace train
{
namespace nn = torch::nn;

namespace
{
/// Encodes a batch's first frames and rolls them out with the true actions: [T, B, latent...] (member 0), no
/// gradients.
torch::Tensor predictedLatents(model::WorldModel& m, const TrainBatch& b)
{
  const int64_t B = b.batch;
  auto x = b.obs.narrow(0, 0, B);
  auto p = b.proprio.defined() ? b.proprio.narrow(0, 0, B) : torch::Tensor();
  return m->rollout(0, m->encode(x, p), b.actions).to(torch::kCPU);
}

/// The true positions of the predicted frames: every one, or every c-th for an action-chunked predictor.
torch::Tensor locations(model::WorldModel& m, const TrainBatch& b)
{
  const int64_t c = m->actionChunk();
  return c == 1 ? b.locations : b.locations.slice(0, 0, b.locations.size(0), c);
}
}  // namespace

const Params<ProbeConfig>& ProbeConfig::params()
{
  using C = ProbeConfig;
  static const auto table =
      Params<C>()
          .add("enabled", &C::enabled, true, "train a position probe on the frozen model after training")
          .add("epochs", &C::epochs, 4, 1, 1000, "probe training epochs")
          .add("batches_per_epoch", &C::batches_per_epoch, 156, 1, 1000000, "batches per probe epoch")
          .add("eval_batches", &C::eval_batches, 16, 1, 100000, "batches the probe's per-step RMSE is measured on")
          .add("lr", &C::lr, 2e-4, 1e-7, 1.0, "the probe's Adam learning rate")
          .add("hidden", &C::hidden, 512, 8, 8192, "width of the probe MLP's hidden layer");
  return table;
}

ProbeConfig ProbeConfig::fromConfig(const ConfigNode& node)
{
  return params().make(node);
}

ProbeReport trainProbe(model::WorldModel& m, TrainingDataSource& loader, const ProbeConfig& cfg, bool channels_last,
                       const std::string& path)
{
  const data::Normalizer& norm = loader.normalizer();
  const auto dev = m->parameters().front().device();
  torch::NoGradGuard outer;
  m->eval();
  const int64_t D = m->latentNumel();
  nn::Sequential probe(nn::Linear(D, cfg.hidden), nn::Functional(torch::relu), nn::Linear(cfg.hidden, 2));
  torch::optim::Adam opt(probe->parameters(), torch::optim::AdamOptions(cfg.lr));
  const auto loc_mean = torch::tensor({norm.locationMean(0), norm.locationMean(1)});
  const auto loc_std = torch::tensor({norm.locationStd(0), norm.locationStd(1)}) + 1e-6f;
  TrainBatch b;
  int64_t epoch = 1000003;  // windows drawn in an order unrelated to training's
  loader.startEpoch(epoch);
  auto next = [&]() {
    if (!loader.next(b, dev, channels_last))
    {
      loader.startEpoch(++epoch);
      loader.next(b, dev, channels_last);
    }
  };
  for (int e = 0; e < cfg.epochs; ++e)
  {
    double sum = 0;
    for (int i = 0; i < cfg.batches_per_epoch; ++i)
    {
      next();
      const auto z = predictedLatents(m, b).flatten(2);  // [T, B, D]
      const auto target = (locations(m, b) - loc_mean) / loc_std;
      torch::AutoGradMode grad(true);
      const auto loss = (probe->forward(z) - target).pow(2).mean();
      opt.zero_grad();
      loss.backward();
      opt.step();
      sum += loss.item<double>();
    }
    spdlog::info("probe epoch {}/{}: normalised MSE {:.4f}", e + 1, cfg.epochs, sum / cfg.batches_per_epoch);
  }
  // RMSE in pixels per prediction step, on batches the probe did not train on.
  std::vector<double> se;
  int64_t n = 0;
  for (int i = 0; i < cfg.eval_batches; ++i)
  {
    next();
    const auto z = predictedLatents(m, b).flatten(2);
    const auto pred = probe->forward(z) * loc_std + loc_mean;
    const auto err = (pred - locations(m, b)).pow(2).sum(2).sum(1);  // [T]
    if (se.empty())
      se.assign(static_cast<size_t>(err.size(0)), 0.0);
    for (int64_t t = 0; t < err.size(0); ++t)
      se[static_cast<size_t>(t)] += err[t].item<double>();
    n += b.batch;
  }
  ProbeReport r;
  for (double v : se)
    r.rmse_px.push_back(std::sqrt(v / static_cast<double>(n)));
  torch::serialize::OutputArchive ar;
  for (const auto& p : probe->named_parameters())
    ar.write(p.key(), p.value());
  ar.write("latent_numel", torch::tensor(D));
  ar.write("hidden", torch::tensor(static_cast<int64_t>(cfg.hidden)));
  ar.write("location_mean", loc_mean);
  ar.write("location_std", loc_std);
  ar.save_to(path);
  m->train();
  return r;
}

LocationProbe::LocationProbe(const std::string& path)
{
  if (!std::filesystem::exists(path))
    throw std::runtime_error(fmt::format("{}: no such probe file", path));
  torch::serialize::InputArchive ar;
  try
  {
    ar.load_from(path);
    torch::Tensor d, h;
    ar.read("latent_numel", d);
    ar.read("hidden", h);
    net_ = torch::nn::Sequential(torch::nn::Linear(d.item<int64_t>(), h.item<int64_t>()),
                                 torch::nn::Functional(torch::relu), torch::nn::Linear(h.item<int64_t>(), 2));
    torch::NoGradGuard ng;
    for (auto& p : net_->named_parameters())
    {
      torch::Tensor v;
      ar.read(p.key(), v);
      if (v.sizes() != p.value().sizes())
        throw std::runtime_error(fmt::format("tensor {} has the wrong shape", p.key()));
      p.value().copy_(v);
    }
    ar.read("location_mean", mean_);
    ar.read("location_std", std_);
  }
  catch (const std::exception& e)
  {
    std::string what = e.what();
    throw std::runtime_error(fmt::format("{}: not a readable probe: {}", path, what.substr(0, what.find('\n'))));
  }
}

torch::Tensor LocationProbe::predict(const torch::Tensor& latents) const
{
  torch::NoGradGuard ng;
  return net_->forward(latents.to(torch::kCPU).flatten(1)) * std_ + mean_;
}

}  // namespace train
}  // namespace pldm
