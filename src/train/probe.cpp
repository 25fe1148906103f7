#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "pldm/train/trainer.h"

namespace pldm
{
namespace train
{
namespace nn = torch::nn;

namespace
{
/// Encodes a loader batch and rolls it out with the true actions: [T, B, latent...] (member 0), no gradients.
torch::Tensor predictedLatents(model::WorldModel& m, data::WindowBatch& b, bool channels_last)
{
  const int64_t B = b.batch, T = b.window, H = b.height;
  const auto dev = m->parameters().front().device();
  auto x = torch::from_blob(b.states.data(), {B, T, 2, H, H}).select(1, 0).to(dev);
  if (channels_last)
    x = x.contiguous(torch::MemoryFormat::ChannelsLast);
  auto acts = torch::from_blob(b.actions.data(), {B, T - 1, 2}).transpose(0, 1).contiguous().to(dev);
  return m->rollout(0, m->encode(x), acts).to(torch::kCPU);
}

torch::Tensor locations(const data::WindowBatch& b)
{
  return torch::from_blob(const_cast<float*>(b.locations.data()), {b.batch, b.window, 2}).transpose(0, 1).clone();
}
}  // namespace

ProbeReport trainProbe(model::WorldModel& m, data::WindowLoader& loader, const data::Normalizer& norm,
                       const ProbeConfig& cfg, bool channels_last, const std::string& path)
{
  torch::NoGradGuard outer;
  m->eval();
  const int64_t D = m->latentNumel();
  nn::Sequential probe(nn::Linear(D, cfg.hidden), nn::Functional(torch::relu), nn::Linear(cfg.hidden, 2));
  torch::optim::Adam opt(probe->parameters(), torch::optim::AdamOptions(cfg.lr));
  const auto loc_mean = torch::tensor({norm.location_mean[0], norm.location_mean[1]});
  const auto loc_std = torch::tensor({norm.location_std[0], norm.location_std[1]}) + 1e-6f;
  data::WindowBatch b;
  int64_t epoch = 1000003;  // windows drawn in an order unrelated to training's
  loader.startEpoch(epoch);
  auto next = [&]() {
    if (!loader.next(b))
    {
      loader.startEpoch(++epoch);
      loader.next(b);
    }
  };
  for (int e = 0; e < cfg.epochs; ++e)
  {
    double sum = 0;
    for (int i = 0; i < cfg.batches_per_epoch; ++i)
    {
      next();
      const auto z = predictedLatents(m, b, channels_last).flatten(2);  // [T, B, D]
      const auto target = (locations(b) - loc_mean) / loc_std;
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
    const auto z = predictedLatents(m, b, channels_last).flatten(2);
    const auto pred = probe->forward(z) * loc_std + loc_mean;
    const auto err = (pred - locations(b)).pow(2).sum(2).sum(1);  // [T]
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

}  // namespace train
}  // namespace pldm
