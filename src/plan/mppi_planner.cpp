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

WorldModelDynamics::WorldModelDynamics(model::WorldModel model) : model_(std::move(model))
{
  if (!model_)
    throw std::invalid_argument("WorldModelDynamics: null world model");
  model_->eval();
}

const Params<MppiConfig>& MppiConfig::params()
{
  using C = MppiConfig;
  static const auto table =
      Params<C>()
          .add("num_samples", &C::num_samples, 500, 1, 100000, "MPPI samples per plan")
          .live()
          .add("noise_sigma", &C::noise_sigma, 5.0, 1e-8, 1e4,
               "sampling noise VARIANCE (std = sqrt), normalised action units, as in the reference")
          .live()
          .add("lambda", &C::lambda, 0.005, 1e-8, 1e4, "MPPI temperature")
          .live()
          .add("noise_correlation", &C::noise_correlation, 0.0, 0.0, 0.999,
               "AR(1) correlation of the noise over the horizon, eps_t = rho eps_t-1 + sqrt(1 - rho^2) w_t (each "
               "step keeps variance noise_sigma, samples travel further); 0 = the reference's white noise")
          .live()
          .add("iterations", &C::iterations, 1, 1, 1000, "MPPI updates per plan (reference: exactly one)")
          .live()
          .add("max_horizon", &C::max_horizon, 96, 1, 10000, "longest planning horizon, steps")
          .live()
          .add("min_step", &C::min_step, 0.0, 0.0, 1e4, "smallest action norm, normalised action units")
          .live()
          .add("max_step", &C::max_step, 2.45, 1e-6, 1e4, "largest action norm, normalised action units")
          .live()
          .add("init_random_rows", &C::init_random_rows, 15, 0, 10000,
               "reference: the first plan's nominal starts with this many rows ~ N(0, Sigma), the rest 0")
          .add("warm_start", &C::warm_start, "reference", {"reference", "shift", "none"},
               "reference: keep the nominal between calls and shift it only when the horizon shrinks (the "
               "reference's quirk); shift: drop the executed steps every call; none: start from zeros every call")
          .live()
          .add("seed", &C::seed, 0, 0, std::numeric_limits<int64_t>::max(),
               "the planner's random streams (one per environment)");
  return table;
}

MppiConfig MppiConfig::fromConfig(const ConfigNode& n)
{
  // Knobs that became cost-term settings: say where they went rather than "unknown key".
  for (const char* old : {"goal_weight", "goal_l2", "goal_reduction", "goal_saturation", "uncertainty_weight",
                          "uncertainty_gamma", "avoid_weight"})
    if (n.has(old))
      n.fail(old, "is now a setting of a cost term: planner.costs: [{type: goal, weight: 1, l2: false, reduction: "
                  "sum, saturation: 0}, {type: uncertainty, weight: 1.0e-4, gamma: 0.9}, {type: avoid}] "
                  "(docs/evaluation.md)");
  MppiConfig c;
  params().read(n, c);
  if (c.min_step > c.max_step)
    n.fail("min_step", fmt::format("= {} exceeds max_step = {}", c.min_step, c.max_step));
  if (n.has("costs"))
  {
    c.costs.clear();
    for (const auto& entry : n.children("costs"))
      c.costs.push_back(makeCost(entry)->toJson());
    if (c.costs.empty())
      n.fail("costs", "is empty: list at least a goal or an avoid term");
  }
  return c;
}

nlohmann::json MppiConfig::toJson() const
{
  auto j = params().toJson(*this);
  j["costs"] = costs;
  return j;
}

std::string MppiConfig::check() const
{
  if (auto why = params().check(*this); !why.empty())
    return why;
  if (min_step > max_step)
    return fmt::format("min_step = {} exceeds max_step = {}", min_step, max_step);
  try
  {
    makeCosts(costs);
  }
  catch (const std::exception& e)
  {
    return e.what();
  }
  return "";
}

MppiPlanner::MppiPlanner(model::WorldModel model, const data::Normalizer& normalizer, const MppiConfig& config)
  : MppiPlanner(std::make_shared<WorldModelDynamics>(std::move(model)), normalizer, config)
{
}

MppiPlanner::MppiPlanner(std::shared_ptr<Dynamics> dynamics, const data::Normalizer& normalizer,
                         const MppiConfig& config)
  : dyn_(std::move(dynamics))
{
  if (!dyn_)
    throw std::invalid_argument("MppiPlanner: null dynamics");
  const int a = dyn_->actionDim();
  action_mean_ = torch::zeros({a});
  action_std_ = torch::ones({a});
  normalizer.checkDims(-1, a, "MppiPlanner");
  for (int k = 0; k < a; ++k)
  {
    action_mean_[k] = normalizer.actionMean(k);
    action_std_[k] = normalizer.actionStd(k);
  }
  configure(config);
  reset(1);
}

namespace
{
/// The avoid term that forecasts its target as a pursuer, or null.
const AvoidCost* pursuingAvoidTerm(const std::vector<std::unique_ptr<CostTerm>>& costs)
{
  for (const auto& c : costs)
    if (const auto* avoid = dynamic_cast<const AvoidCost*>(c.get()); avoid && avoid->pursuitStep() > 0.0)
      return avoid;
  return nullptr;
}
}  // namespace

std::vector<int64_t> MppiPlanner::batchShape(int64_t rows) const
{
  std::vector<int64_t> shape = {rows};
  for (auto s : dyn_->stateShape())
    shape.push_back(s);
  return shape;
}

void MppiPlanner::forecastAvoid(const torch::Tensor& z0_in, const Dims& d)
{
  ctx_.avoid_path = torch::Tensor();
  if (!pursuer_ || !avoid_state_.defined())
    return;
  const int m = pursuer_->pursuitDirections();
  const double step = pursuer_->pursuitStep();
  // The pursuer closes in on where the agent is now. (Pursuing the nominal plan's own path instead made every
  // sample near the nominal look caught, and the plan chased itself off: 2 % against 84 % on the tuning seed.)
  const auto agent = z0_in.reshape({d.N, d.D}).narrow(1, 0, d.Dc).unsqueeze(1);  // [N, 1, Dc]
  // Its moves: m headings of length `step` in environment units, normalised, held over a chunk.
  const auto theta = torch::arange(m, torch::kFloat) * (2.0 * M_PI / m);
  const auto raw = torch::stack({torch::cos(theta), torch::sin(theta)}, 1) * step;  // [m, 2]
  const auto moves = ((raw - action_mean_) / action_std_).repeat({1, d.C});          // [m, C * 2]
  const auto moves_all = moves.unsqueeze(0).expand({d.N, m, d.C * d.A}).reshape({d.N * m, d.C * d.A});
  const auto flat_shape = batchShape(static_cast<int64_t>(d.N) * m);
  auto pursuer = avoid_state_.reshape({d.N, d.D});
  std::vector<torch::Tensor> path;
  for (int j = 0; j < d.H / d.C; ++j)
  {
    // Each chunk it takes the move (or stays) that the model says brings it closest to the agent.
    const auto next = dyn_->predict(0, pursuer.unsqueeze(1).expand({d.N, m, d.D}).reshape(flat_shape), moves_all)
                          .reshape({d.N, m, d.D});
    const auto options = torch::cat({next, pursuer.unsqueeze(1)}, 1);  // [N, m + 1, D]
    const auto best = (options.narrow(2, 0, d.Dc) - agent).pow(2).sum(-1).argmin(1);
    pursuer = options.index({torch::arange(d.N), best});
    path.push_back(pursuer.narrow(1, 0, d.Dc));
  }
  ctx_.avoid_path = torch::stack(path, 1).contiguous();
}

void MppiPlanner::configure(const MppiConfig& config)
{
  if (auto why = config.check(); !why.empty())
    throw std::invalid_argument("MppiPlanner: " + why);
  auto costs = makeCosts(config.costs);
  const AvoidCost* pursuer = pursuingAvoidTerm(costs);
  if (pursuer && dyn_->actionDim() != 2)
    throw std::invalid_argument(fmt::format("MppiPlanner: the avoid term's pursuit_step forecasts a planar pursuer, "
                                            "and these dynamics take {}-d actions (set it to 0)",
                                            dyn_->actionDim()));
  costs_ = std::move(costs);
  pursuer_ = pursuer;  // points into costs_, which it lives beside
  cfg_ = config;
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

torch::Tensor MppiPlanner::setTarget(const torch::Tensor& t, const char* what) const
{
  if (!t.defined())
    return torch::Tensor();
  if (t.size(0) != num_envs_)
    throw std::invalid_argument(fmt::format("{}: {} targets for {} environments", what, t.size(0), num_envs_));
  if (t[0].numel() != dyn_->stateNumel())
    throw std::invalid_argument(fmt::format("{}: a target state has {} values, the {}'s has {}", what, t[0].numel(),
                                            dyn_->name(), dyn_->stateNumel()));
  if (!torch::isfinite(t).all().item<bool>())
    throw std::invalid_argument(fmt::format("{}: the target state is not finite", what));
  // Only the leading costDims() values enter a cost (Dynamics::costDims).
  return t.reshape({num_envs_, -1}).narrow(1, 0, dyn_->costDims()).contiguous().detach();
}

void MppiPlanner::setGoal(const torch::Tensor& goal)
{
  ctx_.goal = setTarget(goal, "setGoal");
}

void MppiPlanner::setAvoid(const torch::Tensor& avoid)
{
  ctx_.avoid = setTarget(avoid, "setAvoid");
  avoid_state_ = avoid.defined() ? avoid.detach().clone() : torch::Tensor();
}

torch::Tensor MppiPlanner::bound(const torch::Tensor& a) const
{
  const auto norm = a.norm(2, -1, true);
  const auto clamped = norm.clamp(cfg_.min_step, cfg_.max_step);
  return a * clamped / (norm + 1e-8);  // a ~0 action stays ~0, direction kept
}

void MppiPlanner::resizeNominal(int horizon, int executed_steps)
{
  const int a = dyn_->actionDim();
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
  pick(avoid_state_);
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
  const int a = dyn_->actionDim();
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

void MppiPlanner::checkInputs(const torch::Tensor& z0, int horizon) const
{
  if (horizon <= 0)
    throw std::invalid_argument(fmt::format("MppiPlanner::plan: horizon must be positive, got {}", horizon));
  if (!z0.defined() || z0.size(0) != num_envs_)
    throw std::invalid_argument(fmt::format("MppiPlanner::plan: expected {} current states, got {}", num_envs_,
                                            z0.defined() ? z0.size(0) : 0));
  if (z0[0].numel() != dyn_->stateNumel())
    throw std::invalid_argument(fmt::format("MppiPlanner::plan: a state has {} values, the {}'s has {}",
                                            z0[0].numel(), dyn_->name(), dyn_->stateNumel()));
  if (!torch::isfinite(z0).all().item<bool>())
    throw std::invalid_argument("MppiPlanner::plan: the current state is not finite (NaN observation?)");
  bool any_objective = false;
  for (const auto& c : costs_)
    any_objective = any_objective || (c->weight() != 0.0 && c->active(ctx_) && c->objective());
  if (!any_objective)
    throw std::logic_error("MppiPlanner::plan: no goal or avoid target is set (or its cost term has weight 0)");
}

MppiPlanner::Dims MppiPlanner::dimsFor(int horizon) const
{
  Dims d;
  // An action-chunked predictor consumes c actions per call: plan a whole number of chunks (the steps past the
  // requested horizon are never executed before the next re-plan).
  d.C = dyn_->actionChunk();
  d.H = (std::min(horizon, cfg_.max_horizon) + d.C - 1) / d.C * d.C;
  d.N = num_envs_;
  d.S = cfg_.num_samples;
  d.A = dyn_->actionDim();
  d.K = dyn_->ensembleSize();
  d.D = dyn_->stateNumel();
  d.Dc = dyn_->costDims();
  return d;
}

torch::Tensor MppiPlanner::rolloutCost(const torch::Tensor& z0, const torch::Tensor& v, const Dims& d)
{
  const auto t0 = Clock::now();
  auto cost = torch::zeros({d.N, d.S});
  // The kMin terms' running minima and the kLast terms' latest values (one per term, in costs_ order; kSum terms
  // add to `cost` as they go).
  std::vector<HeldStepCost> held;
  for (const auto& c : costs_)
    held.emplace_back(c->reduction());
  std::vector<torch::Tensor> z(static_cast<size_t>(d.K), z0);
  std::vector<torch::Tensor> step(static_cast<size_t>(d.K));
  const auto v_flat = v.reshape({d.N * d.S, d.H, d.A});
  double cost_ms = 0.0;
  for (int t = 0; t < d.H; t += d.C)
  {
    // One predict() per chunk: [N*S, C, A] -> [N*S, C*A], oldest action first (as rollout()).
    const auto a_t = d.C == 1 ? v_flat.select(1, t) : v_flat.narrow(1, t, d.C).reshape({d.N * d.S, d.C * d.A});
    for (int k = 0; k < d.K; ++k)
    {
      z[static_cast<size_t>(k)] = dyn_->predict(k, z[static_cast<size_t>(k)], a_t);
      step[static_cast<size_t>(k)] = z[static_cast<size_t>(k)].reshape({d.N, d.S, d.D}).narrow(2, 0, d.Dc);
    }
    const auto tc = Clock::now();
    const auto zs = d.K == 1 ? step[0].unsqueeze(0) : torch::stack(step, 0);  // [K, N, S, Dc]
    // A chunk's state stands for its C steps, so per-step sums (the goal cost) keep their scale.
    for (size_t i = 0; i < costs_.size(); ++i)
    {
      const auto& c = costs_[i];
      if (c->weight() == 0.0 || !c->active(ctx_))
        continue;
      const auto sc = c->stepCost(t + d.C, zs, ctx_);
      if (c->reduction() == HorizonReduction::kSum)
        cost += (c->weight() * d.C) * sc;
      else
        held[i].add(sc);
    }
    cost_ms += msSince(tc);
  }
  for (size_t i = 0; i < costs_.size(); ++i)
    if (held[i].defined())
      cost += costs_[i]->weight() * held[i].result(d.H);
  timing_.rollout_ms += msSince(t0) - cost_ms;
  timing_.cost_ms += cost_ms;
  return cost;
}

void MppiPlanner::updateNominal(torch::Tensor cost, const torch::Tensor& eps, const Dims& d)
{
  const auto t0 = Clock::now();
  // Control cost lambda * sum_t U_t^T Sigma^-1 eps_t, then the MPPI weighted update of the nominal.
  cost += cfg_.lambda * (nominal_.unsqueeze(1) * eps).sum({2, 3}) / cfg_.noise_sigma;
  const auto beta = std::get<0>(cost.min(1, true));
  const auto w = torch::softmax(-(cost - beta) / cfg_.lambda, 1);  // [N, S]
  nominal_ = nominal_ + (w.view({d.N, d.S, 1, 1}) * eps).sum(1);
  timing_.update_ms += msSince(t0);
}

torch::Tensor MppiPlanner::rollout(int k, const torch::Tensor& z0, const torch::Tensor& actions)
{
  return model::rolloutInChunks(
      z0, actions, dyn_->actionChunk(),
      [&](const torch::Tensor& z, const torch::Tensor& a) { return dyn_->predict(k, z, a); }, " (the planner's)");
}

Plan MppiPlanner::nominalPlan(const torch::Tensor& z0, const Dims& d)
{
  const auto t0 = Clock::now();
  Plan out;
  out.actions_normalized = bound(nominal_);
  out.actions = out.actions_normalized * action_std_ + action_mean_;
  // The nominal plan's predicted path (member 0), for probes and visualisation.
  const auto r = rollout(0, z0.reshape(batchShape(d.N)), out.actions_normalized.transpose(0, 1).contiguous());
  out.latents = r.reshape({d.H / d.C + 1, d.N, d.D}).transpose(0, 1);
  for (const auto& c : costs_)
    if (const auto* goal = dynamic_cast<const GoalCost*>(c.get()); goal && ctx_.goal.defined())
    {
      out.cost = goal->pathCost(out.latents.narrow(1, 1, d.H / d.C).narrow(2, 0, d.Dc), ctx_.goal, d.C);
      break;
    }
  timing_.rollout_ms += msSince(t0);
  return out;
}

Plan MppiPlanner::plan(const torch::Tensor& z0_in, int horizon, int executed_steps)
{
  torch::NoGradGuard ng;
  const auto t_total = Clock::now();
  timing_ = PlannerTiming();
  checkInputs(z0_in, horizon);
  const Dims d = dimsFor(horizon);
  resizeNominal(d.H, executed_steps);
  ctx_.chunk = d.C;
  forecastAvoid(z0_in, d);
  const auto z0 =
      z0_in.reshape({d.N, 1, d.D}).expand({d.N, d.S, d.D}).reshape(batchShape(static_cast<int64_t>(d.N) * d.S));

  torch::Tensor recorded;
  for (int it = 0; it < cfg_.iterations; ++it)
  {
    const auto ts = Clock::now();
    auto eps = sampleNoise(d.S, d.H);
    const auto v = bound(nominal_.unsqueeze(1) + eps);  // [N, S, H, A]
    if (record_samples_ > 0 && it == cfg_.iterations - 1)
      recorded = v.narrow(1, 0, std::min(record_samples_, d.S)).clone();
    eps = v - nominal_.unsqueeze(1);  // the noise actually applied, after bounding
    timing_.rollout_ms += msSince(ts);  // sampling counts as rollout time
    updateNominal(rolloutCost(z0, v, d), eps, d);
  }
  Plan out = nominalPlan(z0_in, d);
  out.sample_actions_normalized = recorded;
  timing_.total_ms = msSince(t_total);
  return out;
}

}  // namespace plan
}  // namespace pldm
