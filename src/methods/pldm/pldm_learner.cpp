// PLDM's learner: one JEPA step is encode every frame, roll the predictor out from the first latent through the
// window's actions, and back-propagate the loss through both.

#include "pldm/methods/pldm/pldm_learner.h"

#include "pldm/envs/registry.h"
#include "pldm/model/losses.h"
#include "pldm/model/world_model.h"
#include "pldm/train/probe.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>

namespace pldm
{
namespace methods
{
namespace
{
namespace fs = std::filesystem;

void toChannelsLast(torch::nn::Module& m)
{
  torch::NoGradGuard ng;
  for (auto& p : m.parameters())
    if (p.dim() == 4)
      p.set_data(p.contiguous(torch::MemoryFormat::ChannelsLast));
}

class PldmLearner : public train::Learner
{
public:
  explicit PldmLearner(const train::TrainConfig& cfg) : cfg_(cfg)
  {
    torch::manual_seed(cfg.run.seed);
    model_ = model::makeWorldModel(cfg.model);
    loss_ = model::JepaLoss(cfg.loss, model_->latentShape(), cfg.model.action_dim);
    model_->to(torch::Device(cfg.run.device));
    loss_->to(torch::Device(cfg.run.device));
    if (cfg.run.channels_last)
      toChannelsLast(*model_);
    params_ = model_->parameters();
    for (auto& p : loss_->trainableParameters())
      params_.push_back(p);
    optimizer_ = std::make_unique<torch::optim::Adam>(
        params_, torch::optim::AdamOptions(cfg.optim.base_lr).weight_decay(cfg.optim.weight_decay));
    model_->train();
  }

  std::string method() const override { return "pldm"; }

  train::LossTerms step(const train::TrainBatch& batch, double lr) override
  {
    // [T, B, latent...] from the window's actions [T - 1, B, A], whatever the data source fills in besides.
    std::vector<int64_t> zshape = {batch.actions.size(0) + 1, batch.actions.size(1)};
    for (auto d : model_->latentShape())
      zshape.push_back(d);
    auto z = model_->encode(batch.obs, batch.proprio).view(zshape);
    auto zhat = model_->rolloutAll(z[0], batch.actions);
    auto out = loss_->forward(z, zhat, batch.actions);
    for (auto& g : optimizer_->param_groups())
      static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
    optimizer_->zero_grad();
    out.total.backward();
    if (sync_)
      sync_->average(params_, batch.batch);
    optimizer_->step();
    z0_ = z[0].detach();
    return out.terms;
  }

  // The batch's VICReg statistics (variance, covariance) are this rank's share's, as in data-parallel training
  // without synchronised statistics; the other terms are per-sample means, so their gradient is the global batch's.
  void attach(train::GradientSync& sync, int, int world) override
  {
    // A variance over one sample is undefined: refuse rather than train on NaN.
    if (cfg_.loader.batch_size / world < 2 && (cfg_.loss.std > 0 || cfg_.loss.cov > 0))
      throw ConfigError(fmt::format("loader.batch_size = {} over {} ranks leaves {} window per rank, too few for the "
                                    "VICReg variance and covariance (loss.std, loss.cov), which each rank computes "
                                    "over its share", cfg_.loader.batch_size, world, cfg_.loader.batch_size / world));
    std::vector<torch::Tensor> state = params_;
    for (auto& b : model_->buffers())
      state.push_back(b);
    for (auto& b : loss_->buffers())
      state.push_back(b);
    sync.broadcast(state);
    sync_ = &sync;
  }

  std::optional<double> embeddingStd() override
  {
    if (!z0_.defined())
      return std::nullopt;
    torch::NoGradGuard ng;
    return z0_.flatten(1).std(0).mean().item<double>();
  }

  void save(const std::string& path, const train::CheckpointMeta& meta) override
  {
    train::saveCheckpoint(path, model_, &loss_, optimizer_.get(), meta);
  }

  train::CheckpointMeta restore(const std::string& path) override
  {
    const auto m = train::restoreTraining(path, cfg_.model, model_, loss_, *optimizer_);
    const auto diff = train::jsonDifferences(m.config.at("loss"), cfg_.loss.toJson(), "loss");
    if (!diff.empty())
      spdlog::warn("resuming with a different loss config than the checkpoint's: {}", fmt::join(diff, ", "));
    return m;
  }

  void finish(train::TrainingDataSource& data, const std::string& out_dir) override
  {
    if (!cfg_.probe.enabled)
      return;
    const auto report = train::trainProbe(model_, data, cfg_.probe, cfg_.run.channels_last,
                                          (fs::path(out_dir) / "probe.pt").string());
    nlohmann::json j = {{"rmse_px_per_step", report.rmse_px}};
    std::ofstream(fs::path(out_dir) / "probe.json") << j.dump(2) << "\n";
    spdlog::info("probe RMSE (env units) at prediction step 0 / last: {:.3f} / {:.3f}", report.rmse_px.front(),
                 report.rmse_px.back());
  }

private:
  train::TrainConfig cfg_;
  model::WorldModel model_{nullptr};
  model::JepaLoss loss_{nullptr};
  std::unique_ptr<torch::optim::Adam> optimizer_;
  std::vector<torch::Tensor> params_;      // what the optimiser trains: the model's and the loss's (the IDM head)
  train::GradientSync* sync_ = nullptr;    // data-parallel: the gradient all-reduce
  torch::Tensor z0_;  // the last batch's first-frame latents, for embeddingStd()
};
}  // namespace

void readPldmTraining(const ConfigNode& root, train::TrainConfig& c)
{
  c.model = model::ModelConfig::fromConfig(root.child("model"));
  c.loss = model::LossConfig::fromConfig(root.child("loss"));
  c.probe = train::ProbeConfig::fromConfig(root.child("probe"));
  if ((c.loader.window - 1) % c.model.action_chunk != 0)
    root.child("model").fail("action_chunk", fmt::format("= {} does not divide the {} actions of a training window "
                                                         "(loader.window - 1 = {})", c.model.action_chunk,
                                                         c.loader.window - 1, c.loader.window - 1));
  // The environment's own checks (which encoders can read its observations, which loader settings fit its data).
  const auto& e = envs::registry().at(c.env);
  if (e.check_training)
    e.check_training(c, root);
}

std::unique_ptr<train::Learner> makePldmLearner(const train::TrainConfig& cfg, train::TrainingDataSource& data)
{
  data.checkModel(cfg.model);
  return std::make_unique<PldmLearner>(cfg);
}

}  // namespace methods
}  // namespace pldm
