#include "pldm/methods/pldm/pldm_agent.h"
#include "pldm/methods/pldm/pldm_learner.h"

#include "pldm/common/config.h"
#include "pldm/common/stopwatch.h"
#include "pldm/plan/model_input.h"
#include "pldm/train/checkpoint.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>

namespace pldm
{
namespace methods
{
namespace
{
plan::MpcAgentOptions mpcOptions(const model::WorldModel& model, const PldmAgentOptions& o)
{
  plan::MpcAgentOptions m;
  m.replan_every = o.replan_every;
  m.max_horizon = o.max_horizon;
  m.describe = {{"method", "pldm"}, {"replan_every", o.replan_every}, {"max_horizon", o.max_horizon},
                {"planner", o.planner_json}};
  if (model)
    m.describe["model"] = model->config().toJson();
  return m;
}
}  // namespace

WorldModelEncoder::WorldModelEncoder(model::WorldModel model, std::shared_ptr<const plan::MpcEnv> io,
                                     std::shared_ptr<const train::LocationProbe> probe)
  : model_(std::move(model)), io_(std::move(io)), probe_(std::move(probe))
{
  if (!model_ || !io_)
    throw std::invalid_argument("PldmAgent: null model or environment");
  model_->eval();
}

torch::Tensor WorldModelEncoder::encode(const agent::ObservationBatch& obs)
{
  torch::NoGradGuard ng;
  if (io_->stateObservation())  // the state vector is the model's observation
    return model_->encode(stateInput(obs));
  return model_->encode(imageInput(obs), proprioInput(obs));
}

std::vector<std::vector<std::array<float, 2>>> WorldModelEncoder::positions(const torch::Tensor& latents) const
{
  std::vector<std::vector<std::array<float, 2>>> out;
  if (!probe_)
    return out;
  const int64_t n = latents.size(0), H = latents.size(1);
  const auto px = probe_->predict(latents.reshape({n * H, -1})).view({n, H, 2});
  const auto acc = px.accessor<float, 3>();
  out.resize(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i)
    for (int64_t h = 0; h < H; ++h)
      out[static_cast<size_t>(i)].push_back({acc[i][h][0], acc[i][h][1]});
  return out;
}

torch::Tensor WorldModelEncoder::stateInput(const agent::ObservationBatch& obs) const
{
  if (obs.proprio_dim != io_->proprioDim())
    throw std::invalid_argument(fmt::format("PldmAgent: {}-d states, {} has {}", obs.proprio_dim, io_->name(),
                                            io_->proprioDim()));
  return torch::from_blob(const_cast<float*>(obs.proprio.data()), {obs.n, obs.proprio_dim}).clone();
}

torch::Tensor WorldModelEncoder::imageInput(const agent::ObservationBatch& obs) const
{
  return plan::imageInput(obs, *io_, "PldmAgent");
}

torch::Tensor WorldModelEncoder::proprioInput(const agent::ObservationBatch& obs) const
{
  return plan::vectorInput(obs, static_cast<int>(model_->config().proprio_dim), "PldmAgent");
}

PldmAgent::PldmAgent(model::WorldModel model, std::shared_ptr<const plan::MpcEnv> io,
                     std::shared_ptr<plan::Planner> planner, const PldmAgentOptions& options)
  : plan::MpcAgent("pldm", std::make_shared<WorldModelEncoder>(model, std::move(io), options.probe),
                   std::move(planner), mpcOptions(model, options))
{
}

std::shared_ptr<const train::LocationProbe> probeBeside(const std::string& checkpoint, std::string* note)
{
  const auto path = std::filesystem::path(checkpoint).parent_path() / "probe.pt";
  if (note)
    *note = "no probe.pt beside it";
  if (!std::filesystem::exists(path))
    return nullptr;
  try
  {
    auto probe = std::make_shared<const train::LocationProbe>(path.string());
    if (note)
      *note = "probe " + path.string();
    return probe;
  }
  catch (const std::exception& e)
  {
    if (!note)
      throw;
    *note = fmt::format("probe ignored: {}", e.what());
    return nullptr;
  }
}

std::unique_ptr<agent::Agent> makePldmAgent(const AgentRequest& r)
{
  auto lm = train::loadModel(r.checkpoint);
  const auto planner_cfg =
      plan::MppiConfig::fromConfig(r.config ? r.config->child("planner") : ConfigNode::empty("<defaults>"));
  const auto& mc = lm.model->config();
  const std::string fits = r.io->checkModel(static_cast<int>(mc.input_channels), static_cast<int>(mc.image_size),
                                          static_cast<int>(mc.action_dim), static_cast<int>(mc.proprio_dim));
  if (!fits.empty())
    throw std::invalid_argument(fmt::format("{}: {}", r.checkpoint, fits));
  PldmAgentOptions opts;
  opts.replan_every = r.replan_every;
  opts.planner_json = planner_cfg.toJson();
  opts.probe = probeBeside(r.checkpoint);
  auto planner = std::make_shared<plan::MppiPlanner>(lm.model, lm.meta.normalizer, planner_cfg);
  return std::make_unique<PldmAgent>(lm.model, r.io, planner, opts);
}

void registerPldm()
{
  MethodEntry e;
  e.name = "pldm";
  e.summary = "PLDM: a JEPA world model planned through with latent MPPI (the paper's method)";
  e.make_agent = makePldmAgent;
  e.world_model = true;
  e.resolve_eval = [](const ConfigNode& root) {
    return nlohmann::json{{"planner", plan::MppiConfig::fromConfig(root.child("planner")).toJson()}};
  };
  e.read_training = readPldmTraining;
  e.make_learner = makePldmLearner;
  registry().add(e);
}

}  // namespace methods
}  // namespace pldm
