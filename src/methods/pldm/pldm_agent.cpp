#include "pldm/methods/pldm/pldm_agent.h"

#include "pldm/common/config.h"
#include "pldm/common/stopwatch.h"
#include "pldm/train/checkpoint.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>

namespace pldm
{
namespace methods
{
PldmAgent::PldmAgent(model::WorldModel model, std::shared_ptr<const plan::MpcEnv> io,
                     std::shared_ptr<plan::Planner> planner, const PldmAgentOptions& options)
  : model_(std::move(model)), io_(std::move(io)), planner_(std::move(planner)), opts_(options)
{
  if (!model_ || !io_ || !planner_)
    throw std::invalid_argument("PldmAgent: null model, environment or planner");
  if (opts_.replan_every < 1)
    throw std::invalid_argument(fmt::format("PldmAgent: replan_every = {} (need >= 1)", opts_.replan_every));
  if (opts_.max_horizon < 0)
    throw std::invalid_argument(fmt::format("PldmAgent: max_horizon = {} (need >= 0)", opts_.max_horizon));
  model_->eval();
}

void PldmAgent::reset(const std::vector<uint64_t>& episode_ids)
{
  planner_->reset(static_cast<int>(episode_ids.size()));
  planner_->seedStreams(episode_ids);
  have_plan_ = false;
  current_ = plan::Plan();
}

torch::Tensor PldmAgent::encode(const agent::ObservationBatch& obs)
{
  torch::NoGradGuard ng;
  const int n = obs.n;
  if (io_->stateObservation())  // the state vector is the model's observation
  {
    if (obs.proprio_dim != io_->proprioDim())
      throw std::invalid_argument(fmt::format("PldmAgent: {}-d states, {} has {}", obs.proprio_dim, io_->name(),
                                              io_->proprioDim()));
    return model_->encode(torch::from_blob(const_cast<float*>(obs.proprio.data()), {n, obs.proprio_dim}).clone());
  }
  const int c = io_->channels(), s = io_->imageSize();
  if (obs.image.size() != io_->observationSize())
    throw std::invalid_argument(fmt::format("PldmAgent: observations of {}x{}x{}, the model takes {}x{}x{}",
                                            obs.image.channels, obs.image.height, obs.image.width, c, s, s));
  auto x = torch::empty({n, c, s, s});
  float* dst = x.data_ptr<float>();
  for (int i = 0; i < n; ++i)
    io_->modelInput(obs.pixelsOf(i), dst + static_cast<int64_t>(i) * io_->observationSize());
  if (io_->channelsLast())
    x = x.contiguous(torch::MemoryFormat::ChannelsLast);
  torch::Tensor p;
  const int pd = static_cast<int>(model_->config().proprio_dim);
  if (pd > 0)
  {
    if (obs.proprio_dim != pd)
      throw std::invalid_argument(fmt::format("PldmAgent: the model takes {} proprio inputs, the observations have {}",
                                              pd, obs.proprio_dim));
    p = torch::from_blob(const_cast<float*>(obs.proprio.data()), {n, pd}).clone();
  }
  return model_->encode(x, p);
}

void PldmAgent::setGoals(const agent::ObservationBatch& goals)
{
  planner_->setGoal(encode(goals));
}

env::BatchMatrix PldmAgent::act(const agent::ObservationBatch& obs, int step, int steps_left)
{
  torch::NoGradGuard ng;
  const auto t0 = SteadyClock::now();
  timing_ = agent::ActTiming();
  if (needsObservation(step))
  {
    const auto z = encode(obs);
    timing_.encode_ms = msSince(t0);
    const int horizon = opts_.max_horizon > 0 ? std::min(steps_left, opts_.max_horizon) : steps_left;
    current_ = planner_->plan(z, horizon, have_plan_ ? step - plan_step_ : 0);
    have_plan_ = true;
    plan_step_ = step;
    timing_.planned = true;
  }
  const int64_t k = std::min<int64_t>(step - plan_step_, current_.actions.size(1) - 1);
  const auto a = current_.actions.select(1, k).to(torch::kDouble).contiguous();
  env::BatchMatrix out(a.size(0), a.size(1));
  std::copy_n(a.data_ptr<double>(), a.numel(), out.data());
  timing_.total_ms = msSince(t0);
  return out;
}

void PldmAgent::retain(const std::vector<int64_t>& rows)
{
  planner_->retain(rows);
  if (current_.actions.defined())
  {
    const auto idx = torch::tensor(rows, torch::kLong);
    current_.actions = current_.actions.index_select(0, idx);
    if (current_.latents.defined())
      current_.latents = current_.latents.index_select(0, idx);
  }
}

std::vector<std::vector<std::array<float, 2>>> PldmAgent::plannedPaths() const
{
  std::vector<std::vector<std::array<float, 2>>> out;
  if (!opts_.probe || !current_.latents.defined())
    return out;
  const int64_t n = current_.latents.size(0), H = current_.latents.size(1);
  const auto px = opts_.probe->predict(current_.latents.reshape({n * H, -1})).view({n, H, 2});
  const auto acc = px.accessor<float, 3>();
  out.resize(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i)
    for (int64_t h = 0; h < H; ++h)
      out[static_cast<size_t>(i)].push_back({acc[i][h][0], acc[i][h][1]});
  return out;
}

nlohmann::json PldmAgent::describe() const
{
  return {{"method", "pldm"}, {"replan_every", opts_.replan_every}, {"max_horizon", opts_.max_horizon},
          {"planner", opts_.planner_json},
          {"model", model_->config().toJson()}};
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
  const auto probe_path = std::filesystem::path(r.checkpoint).parent_path() / "probe.pt";
  if (std::filesystem::exists(probe_path))
    opts.probe = std::make_shared<train::LocationProbe>(probe_path.string());
  auto planner = std::make_shared<plan::MppiPlanner>(lm.model, lm.meta.normalizer, planner_cfg);
  return std::make_unique<PldmAgent>(lm.model, r.io, planner, opts);
}

void registerPldm()
{
  MethodEntry e;
  e.name = "pldm";
  e.summary = "PLDM: a JEPA world model planned through with latent MPPI (the paper's method)";
  e.make_agent = makePldmAgent;
  registry().add(e);
}

}  // namespace methods
}  // namespace pldm
