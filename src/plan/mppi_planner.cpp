#include "pldm/plan/planner.h"

#include "pldm/common/stopwatch.h"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <stdexcept>

namespace pldm
{
namespace plan
{
namespace
{
using Clock = SteadyClock;
}  // namespace

torch::Tensor GoalCost::stepCost(int, const torch::Tensor& z, const CostContext& ctx) const
{
  const auto diff = z - ctx.goal.unsqueeze(0).unsqueeze(2);  // [K, N, S, D]
  const auto per_member = l2_ ? diff.pow(2).sum(-1).sqrt() : diff.pow(2).mean(-1);
  return saturate(per_member, saturation_).mean(0);
}

torch::Tensor UncertaintyCost::stepCost(int t, const torch::Tensor& z, const CostContext&) const
{
  if (z.size(0) < 2)
    return torch::zeros({z.size(1), z.size(2)}, z.options());
  // Two passes by hand: torch's var over the leading (member) dim takes a slow generic reduction on CPU, which
  // more than doubled a K = 5 re-plan (209 -> 474 ms, docs/envs/point_maze.md); this costs ~K elementwise passes.
  const auto centred = z - z.mean(0, /*keepdim=*/true);
  return std::pow(gamma_, t) * centred.pow(2).mean(0).sum(-1);
}

torch::Tensor AvoidCost::stepCost(int, const torch::Tensor& z, const CostContext& ctx) const
{
  return -(z - ctx.avoid.unsqueeze(0).unsqueeze(2)).pow(2).mean(-1).mean(0);
}

MppiConfig MppiConfig::fromConfig(const ConfigNode& n)
{
  MppiConfig c;
  c.num_samples = static_cast<int>(n.getInt("num_samples", c.num_samples, 1, 100000));
  c.noise_sigma = n.getDouble("noise_sigma", c.noise_sigma, 1e-8, 1e4);
  c.lambda = n.getDouble("lambda", c.lambda, 1e-8, 1e4);
  c.noise_correlation = n.getDouble("noise_correlation", c.noise_correlation, 0.0, 0.999);
  c.iterations = static_cast<int>(n.getInt("iterations", c.iterations, 1, 1000));
  c.max_horizon = static_cast<int>(n.getInt("max_horizon", c.max_horizon, 1, 10000));
  c.min_step = n.getDouble("min_step", c.min_step, 0.0, 1e4);
  c.max_step = n.getDouble("max_step", c.max_step, 1e-6, 1e4);
  if (c.min_step > c.max_step)
    n.fail("min_step", fmt::format("= {} exceeds max_step = {}", c.min_step, c.max_step));
  c.init_random_rows = static_cast<int>(n.getInt("init_random_rows", c.init_random_rows, 0, 10000));
  c.warm_start = n.getEnum("warm_start", c.warm_start, {"reference", "shift", "none"});
  c.goal_l2 = n.getBool("goal_l2", c.goal_l2);
  c.goal_reduction = n.getEnum("goal_reduction", c.goal_reduction, {"sum", "min"});
  c.goal_saturation = n.getDouble("goal_saturation", c.goal_saturation, 0.0, 1e6);
  c.goal_weight = n.getDouble("goal_weight", c.goal_weight, 0.0, 1e6);
  c.uncertainty_weight = n.getDouble("uncertainty_weight", c.uncertainty_weight, 0.0, 1e6);
  c.uncertainty_gamma = n.getDouble("uncertainty_gamma", c.uncertainty_gamma, 0.0, 1.0);
  c.avoid_weight = n.getDouble("avoid_weight", c.avoid_weight, 0.0, 1e6);
  c.seed = static_cast<uint64_t>(n.getInt("seed", 0, 0, std::numeric_limits<int64_t>::max()));
  return c;
}

nlohmann::json MppiConfig::toJson() const
{
  return {{"num_samples", num_samples},
          {"noise_sigma", noise_sigma},
          {"lambda", lambda},
          {"noise_correlation", noise_correlation},
          {"iterations", iterations},
          {"max_horizon", max_horizon},
          {"min_step", min_step},
          {"max_step", max_step},
          {"init_random_rows", init_random_rows},
          {"warm_start", warm_start},
          {"goal_l2", goal_l2},
          {"goal_reduction", goal_reduction},
          {"goal_saturation", goal_saturation},
          {"goal_weight", goal_weight},
          {"uncertainty_weight", uncertainty_weight},
          {"uncertainty_gamma", uncertainty_gamma},
          {"avoid_weight", avoid_weight},
          {"seed", seed}};
}

MppiPlanner::MppiPlanner(model::WorldModel model, const data::Normalizer& normalizer, const MppiConfig& config)
  : model_(std::move(model)), cfg_(config)
{
  if (!model_)
    throw std::invalid_argument("MppiPlanner: null world model");
  model_->eval();
  const int a = model_->config().action_dim;
  action_mean_ = torch::zeros({a});
  action_std_ = torch::ones({a});
  normalizer.checkDims(-1, a, "MppiPlanner");
  for (int k = 0; k < a; ++k)
  {
    action_mean_[k] = normalizer.actionMean(k);
    action_std_[k] = normalizer.actionStd(k);
  }
  auto goal = std::make_unique<GoalCost>(
      cfg_.goal_l2, cfg_.goal_reduction == "min" ? HorizonReduction::kMin : HorizonReduction::kSum,
      cfg_.goal_saturation);
  goal->weight = cfg_.goal_weight;
  costs_.push_back(std::move(goal));
  if (cfg_.uncertainty_weight > 0.0)
  {
    auto u = std::make_unique<UncertaintyCost>(cfg_.uncertainty_gamma);
    u->weight = cfg_.uncertainty_weight;
    costs_.push_back(std::move(u));
  }
  auto avoid = std::make_unique<AvoidCost>();
  avoid->weight = cfg_.avoid_weight;
  costs_.push_back(std::move(avoid));
  reset(1);
}

void MppiPlanner::reset(int num_envs)
{
  if (num_envs <= 0)
    throw std::invalid_argument(fmt::format("MppiPlanner::reset: num_envs must be positive, got {}", num_envs));
  num_envs_ = num_envs;
  nominal_ = torch::Tensor();
  first_call_ = true;
  ctx_ = CostContext();
  std::vector<uint64_t> ids(static_cast<size_t>(num_envs));
  for (int i = 0; i < num_envs; ++i)
    ids[static_cast<size_t>(i)] = static_cast<uint64_t>(i);
  seedStreams(ids);
}

void MppiPlanner::setGoal(const torch::Tensor& goal)
{
  if (goal.defined() && goal.size(0) != num_envs_)
    throw std::invalid_argument(fmt::format("setGoal: {} goals for {} environments", goal.size(0), num_envs_));
  if (goal.defined() && goal[0].numel() != model_->latentNumel())
    throw std::invalid_argument(fmt::format("setGoal: a goal latent has {} values, the model's has {}",
                                            goal[0].numel(), model_->latentNumel()));
  if (goal.defined() && !torch::isfinite(goal).all().item<bool>())
    throw std::invalid_argument("setGoal: the goal latent is not finite");
  // Only the leading costDims() values enter a cost (WorldModel::costDims).
  ctx_.goal = goal.defined() ? goal.reshape({num_envs_, -1}).narrow(1, 0, model_->costDims()).contiguous().detach()
                             : torch::Tensor();
}

void MppiPlanner::setAvoid(const torch::Tensor& avoid)
{
  if (avoid.defined() && (avoid.size(0) != num_envs_ || avoid[0].numel() != model_->latentNumel()))
    throw std::invalid_argument("setAvoid: expected one latent per environment");
  ctx_.avoid = avoid.defined()
                   ? avoid.reshape({num_envs_, -1}).narrow(1, 0, model_->costDims()).contiguous().detach()
                   : torch::Tensor();
}

torch::Tensor MppiPlanner::bound(const torch::Tensor& a) const
{
  const auto norm = a.norm(2, -1, true);
  const auto clamped = norm.clamp(cfg_.min_step, cfg_.max_step);
  return a * clamped / (norm + 1e-8);  // a ~0 action stays ~0, direction kept
}

void MppiPlanner::resizeNominal(int horizon, int executed_steps)
{
  const int a = model_->config().action_dim;
  const double std = std::sqrt(cfg_.noise_sigma);
  if (!nominal_.defined() || cfg_.warm_start == "none")
  {
    nominal_ = torch::zeros({num_envs_, horizon, a});
    if (first_call_ && cfg_.init_random_rows > 0 && cfg_.warm_start != "none")
    {
      const int rows = std::min(horizon, cfg_.init_random_rows);
      for (int i = 0; i < num_envs_; ++i)
        nominal_[i].narrow(0, 0, rows).copy_(torch::randn({rows, a}, gens_[static_cast<size_t>(i)]) * std);
    }
    first_call_ = false;
    return;
  }
  int cur = static_cast<int>(nominal_.size(1));
  if (cfg_.warm_start == "shift")
  {
    // Standard receding-horizon MPPI: drop the steps executed since the last plan, pad or cut at the end.
    const int drop = std::min(cur, executed_steps);
    nominal_ = nominal_.narrow(1, drop, cur - drop);
    cur -= drop;
    if (horizon < cur)
      nominal_ = nominal_.narrow(1, 0, horizon);
  }
  else if (horizon < cur)
  {
    // Reference quirk: the nominal is shifted only when the horizon shrinks, by the amount it shrank.
    nominal_ = nominal_.narrow(1, cur - horizon, horizon);
  }
  cur = static_cast<int>(nominal_.size(1));
  if (horizon > cur)
    nominal_ = torch::cat({nominal_, torch::zeros({num_envs_, horizon - cur, a})}, 1);
  nominal_ = nominal_.contiguous();
}

void MppiPlanner::retain(const std::vector<int64_t>& envs)
{
  if (envs.empty())
    throw std::invalid_argument("MppiPlanner::retain: keep at least one environment (or reset)");
  for (auto i : envs)
    if (i < 0 || i >= num_envs_)
      throw std::invalid_argument(fmt::format("MppiPlanner::retain: environment {} of {}", i, num_envs_));
  const auto idx = torch::tensor(envs, torch::kLong);
  auto pick = [&](torch::Tensor& t) {
    if (t.defined())
      t = t.index_select(0, idx).contiguous();
  };
  pick(nominal_);
  pick(ctx_.goal);
  pick(ctx_.avoid);
  std::vector<torch::Generator> kept;
  for (auto i : envs)
    kept.push_back(gens_[static_cast<size_t>(i)]);
  gens_ = std::move(kept);
  num_envs_ = static_cast<int>(envs.size());
}

void MppiPlanner::seedStreams(const std::vector<uint64_t>& ids)
{
  if (static_cast<int>(ids.size()) != num_envs_)
    throw std::invalid_argument(fmt::format("seedStreams: {} stream ids for {} environments", ids.size(), num_envs_));
  gens_.clear();
  for (auto id : ids)
    gens_.push_back(at::detail::createCPUGenerator(cfg_.seed * 0x9E3779B97F4A7C15ULL + id * 1000003ULL + 1));
}

torch::Tensor MppiPlanner::sampleNoise(int s, int h)
{
  const int a = model_->config().action_dim;
  auto eps = torch::empty({num_envs_, s, h, a});
  for (int i = 0; i < num_envs_; ++i)
    eps[i].copy_(torch::randn({s, h, a}, gens_[static_cast<size_t>(i)]));
  eps.mul_(std::sqrt(cfg_.noise_sigma));
  if (cfg_.noise_correlation > 0.0)
  {
    const double rho = cfg_.noise_correlation, fresh = std::sqrt(1.0 - rho * rho);
    for (int t = 1; t < h; ++t)
      eps.select(2, t).mul_(fresh).add_(eps.select(2, t - 1), rho);
  }
  return eps;
}

Plan MppiPlanner::plan(const torch::Tensor& z0_in, int horizon, int executed_steps)
{
  torch::NoGradGuard ng;
  const auto t_total = Clock::now();
  timing_ = PlannerTiming();
  if (horizon <= 0)
    throw std::invalid_argument(fmt::format("MppiPlanner::plan: horizon must be positive, got {}", horizon));
  if (!z0_in.defined() || z0_in.size(0) != num_envs_)
    throw std::invalid_argument(fmt::format("MppiPlanner::plan: expected {} current latents, got {}", num_envs_,
                                            z0_in.defined() ? z0_in.size(0) : 0));
  const auto latent_shape = model_->latentShape();
  if (z0_in[0].numel() != model_->latentNumel())
    throw std::invalid_argument(fmt::format("MppiPlanner::plan: a latent has {} values, the model's has {}",
                                            z0_in[0].numel(), model_->latentNumel()));
  if (!torch::isfinite(z0_in).all().item<bool>())
    throw std::invalid_argument("MppiPlanner::plan: the current latent is not finite (NaN observation?)");
  bool any_active = false;
  for (const auto& c : costs_)
    any_active = any_active || (c->weight != 0.0 && c->active(ctx_) && c->name() != "uncertainty");
  if (!any_active)
    throw std::logic_error("MppiPlanner::plan: no goal or avoid target is set");

  // An action-chunked predictor consumes c actions per call: plan a whole number of chunks (the steps past the
  // requested horizon are never executed before the next re-plan).
  const int C = model_->actionChunk();
  const int H = (std::min(horizon, cfg_.max_horizon) + C - 1) / C * C;
  const int N = num_envs_, S = cfg_.num_samples, A = model_->config().action_dim;
  const int K = model_->ensembleSize();
  const int64_t D = model_->latentNumel();
  const int64_t Dc = model_->costDims();
  resizeNominal(H, executed_steps);

  std::vector<int64_t> flat_shape = {static_cast<int64_t>(N) * S};
  for (auto d : latent_shape)
    flat_shape.push_back(d);
  const auto z0 = z0_in.reshape({N, 1, D}).expand({N, S, D}).reshape(flat_shape);

  torch::Tensor recorded;
  for (int it = 0; it < cfg_.iterations; ++it)
  {
    auto t0 = Clock::now();
    auto eps = sampleNoise(S, H);
    const auto v = bound(nominal_.unsqueeze(1) + eps);  // [N, S, H, A]
    if (record_samples_ > 0 && it == cfg_.iterations - 1)
      recorded = v.narrow(1, 0, std::min(record_samples_, S)).clone();
    eps = v - nominal_.unsqueeze(1);                   // the noise actually applied, after bounding
    auto cost = torch::zeros({N, S});
    // Running minima of the kMin terms (one per term, in costs_ order; undefined for kSum terms).
    std::vector<torch::Tensor> minima(costs_.size());
    std::vector<torch::Tensor> z(static_cast<size_t>(K), z0);
    std::vector<torch::Tensor> step(static_cast<size_t>(K));
    const auto v_flat = v.reshape({N * S, H, A});
    double cost_ms = 0.0;
    for (int t = 0; t < H; t += C)
    {
      // One predictor call per chunk: [N*S, C, A] -> [N*S, C*A], oldest action first (as WorldModel::rollout).
      const auto a_t = C == 1 ? v_flat.select(1, t) : v_flat.narrow(1, t, C).reshape({N * S, C * A});
      for (int k = 0; k < K; ++k)
      {
        z[static_cast<size_t>(k)] = model_->predict(k, z[static_cast<size_t>(k)], a_t);
        step[static_cast<size_t>(k)] = z[static_cast<size_t>(k)].reshape({N, S, D}).narrow(2, 0, Dc);
      }
      const auto tc = Clock::now();
      const auto zs = K == 1 ? step[0].unsqueeze(0) : torch::stack(step, 0);  // [K, N, S, D]
      // A chunk's latent stands for its C steps, so per-step sums (the goal cost) keep their scale.
      for (size_t i = 0; i < costs_.size(); ++i)
      {
        const auto& c = costs_[i];
        if (c->weight == 0.0 || !c->active(ctx_))
          continue;
        const auto sc = c->stepCost(t + C, zs, ctx_);
        if (c->reduction() == HorizonReduction::kSum)
          cost += (c->weight * C) * sc;
        else
          minima[i] = minima[i].defined() ? torch::minimum(minima[i], sc) : sc;
      }
      cost_ms += msSince(tc);
    }
    for (size_t i = 0; i < costs_.size(); ++i)
      if (minima[i].defined())
        cost += (costs_[i]->weight * H) * minima[i];
    timing_.rollout_ms += msSince(t0) - cost_ms;
    timing_.cost_ms += cost_ms;

    t0 = Clock::now();
    // Control cost lambda * sum_t U_t^T Sigma^-1 eps_t, then the MPPI weighted update of the nominal.
    cost += cfg_.lambda * (nominal_.unsqueeze(1) * eps).sum({2, 3}) / cfg_.noise_sigma;
    const auto beta = std::get<0>(cost.min(1, true));
    const auto w = torch::softmax(-(cost - beta) / cfg_.lambda, 1);  // [N, S]
    nominal_ = nominal_ + (w.view({N, S, 1, 1}) * eps).sum(1);
    timing_.update_ms += msSince(t0);
  }

  Plan out;
  out.sample_actions_normalized = recorded;
  out.actions_normalized = bound(nominal_);
  out.actions = out.actions_normalized * action_std_ + action_mean_;
  {
    // The nominal plan's predicted path (member 0), for probes and visualisation.
    const auto t0 = Clock::now();
    std::vector<int64_t> env_shape = {N};
    for (auto d : latent_shape)
      env_shape.push_back(d);
    const auto r = model_->rollout(0, z0_in.reshape(env_shape), out.actions_normalized.transpose(0, 1).contiguous());
    out.latents = r.reshape({H / C + 1, N, D}).transpose(0, 1);
    if (ctx_.goal.defined())
    {
      const auto err = GoalCost::saturate(
          (out.latents.narrow(1, 1, H / C).narrow(2, 0, Dc) - ctx_.goal.unsqueeze(1)).pow(2).mean(-1),
          cfg_.goal_saturation);  // [N, H / C]
      out.cost = cfg_.goal_reduction == "min" ? H * std::get<0>(err.min(1)) : C * err.sum(1);
    }
    timing_.rollout_ms += msSince(t0);
  }
  timing_.total_ms = msSince(t_total);
  return out;
}

}  // namespace plan
}  // namespace pldm
