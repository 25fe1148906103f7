// HIQL: hierarchical implicit Q-learning (OGBench impls/agents/hiql.py and impls/utils/datasets.py: HGCDataset;
// docs/baselines.md).

#include "pldm/methods/hiql/hiql.h"

#include "pldm/common/config.h"

#include <algorithm>
#include <cmath>
#include <tuple>

namespace pldm
{
namespace methods
{
const Params<HiqlConfig>& HiqlConfig::params()
{
  using C = HiqlConfig;
  static const auto table =
      gcParams<C>({gcAllKnobs()})
          .add("expectile", &C::expectile, 0.7, 0.5, 0.999, "the value's expectile")
          .add("low_alpha", &C::low_alpha, 3.0, 0.0, 1000.0, "the low actor's AWR inverse temperature")
          .add("high_alpha", &C::high_alpha, 3.0, 0.0, 1000.0, "the high actor's AWR inverse temperature")
          .add("subgoal_steps", &C::subgoal_steps, 25, 1, 1000000, "how many rows ahead the subgoal lies")
          .add("rep_dim", &C::rep_dim, 10, 1, 4096, "width of the goal representation phi([s; g])")
          .add("low_actor_rep_grad", &C::low_actor_rep_grad, false,
               "the low actor's loss trains the goal representation too (OGBench sets it for pixels)");
  return table;
}

// ---------------------------------------------------------------------------------------------------------------
torch::Tensor hiqlIvlAdvantage(const torch::Tensor& vbar_next1, const torch::Tensor& vbar_next2,
                               const torch::Tensor& vbar1, const torch::Tensor& vbar2, const torch::Tensor& rewards,
                               const torch::Tensor& masks, double discount)
{
  const auto q = rewards + discount * masks * torch::minimum(vbar_next1, vbar_next2);
  return (q - 0.5 * (vbar1 + vbar2)).detach();
}

torch::Tensor hiqlValueLoss(const torch::Tensor& v1, const torch::Tensor& v2, const torch::Tensor& vbar_next1,
                            const torch::Tensor& vbar_next2, const torch::Tensor& vbar1, const torch::Tensor& vbar2,
                            const torch::Tensor& rewards, const torch::Tensor& masks, double discount,
                            double expectile)
{
  // The weight comes from the target's advantage, the error from each online head (hiql.py's value_loss).
  const auto adv = hiqlIvlAdvantage(vbar_next1, vbar_next2, vbar1, vbar2, rewards, masks, discount);
  const auto weight = torch::where(adv < 0, torch::full_like(adv, 1.0 - expectile), torch::full_like(adv, expectile));
  const auto q1 = (rewards + discount * masks * vbar_next1).detach();
  const auto q2 = (rewards + discount * masks * vbar_next2).detach();
  return (weight * (q1 - v1).pow(2)).mean() + (weight * (q2 - v2).pow(2)).mean();
}

torch::Tensor hiqlLengthNormalize(const torch::Tensor& x)
{
  // The floor only keeps an all-zero row finite; OGBench divides by the bare norm.
  const auto norm = x.norm(2, {-1}, /*keepdim=*/true).clamp_min(1e-12);
  return x / norm * std::sqrt(static_cast<double>(x.size(-1)));
}

torch::Tensor hiqlActorLoss(const torch::Tensor& weights, const torch::Tensor& log_probs)
{
  return -(weights.detach() * log_probs).mean();
}

HiqlHighGoals hiqlHighGoals(const GoalSampler& sampler, const std::vector<int64_t>& states, const GoalMix& mix,
                            int64_t subgoal_steps, double discount, Rng& rng)
{
  HiqlHighGoals out;
  out.goals.reserve(states.size());
  out.targets.reserve(states.size());
  const bool always_current = mix.p_curgoal >= 1.0;
  const double p_random = always_current ? 0.0 : mix.p_randomgoal / (1.0 - mix.p_curgoal);
  for (const int64_t s : states)
  {
    int64_t goal = s, target = s;
    if (!always_current)
    {
      // One draw per statement, so that a seed gives the same goals on every compiler.
      const double u = rng.uniform();
      if (u < p_random)
      {
        goal = sampler.sampleAny(rng);
        target = sampler.ahead(s, subgoal_steps);
      }
      else
      {
        goal = sampler.sampleFuture(s, mix.geom_sample, discount, rng);
        target = std::min(sampler.ahead(s, subgoal_steps), goal);
      }
      // A current-state goal (absent from HGCDataset, whose default is 0): its subgoal is s itself.
      if (mix.p_curgoal > 0.0)
      {
        const double u_cur = rng.uniform();
        if (u_cur < mix.p_curgoal)
          goal = target = s;
      }
    }
    out.goals.push_back(goal);
    out.targets.push_back(target);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------------------------
HiqlValueImpl::HiqlValueImpl(const EncoderOptions& enc, int64_t vec_dim, int64_t rep_dim, const MlpOptions& mlp)
{
  encoder_ = register_module("encoder", ObsEncoder(enc, vec_dim));
  MlpOptions m = mlp;
  m.in = encoder_->dim() + rep_dim;
  head1_ = register_module("head1", Mlp(m));
  head2_ = register_module("head2", Mlp(m));
}

std::pair<torch::Tensor, torch::Tensor> HiqlValueImpl::forward(const Frames& s, const torch::Tensor& rep)
{
  const auto x = torch::cat({encoder_->forward(s), rep}, 1);
  return {head1_->forward(x).squeeze(1), head2_->forward(x).squeeze(1)};
}

// ---------------------------------------------------------------------------------------------------------------
namespace
{
std::vector<torch::Tensor> joined(std::vector<torch::Tensor> a, const std::vector<torch::Tensor>& b)
{
  a.insert(a.end(), b.begin(), b.end());
  return a;
}
}  // namespace

Hiql::Hiql(const HiqlConfig& c, const GcShapes& s) : c_(c)
{
  const auto one = encoderOptions(c.gc, s, 1), two = encoderOptions(c.gc, s, 2);
  // phi([s; g]): the observation and goal early-fused, a LayerNorm MLP to rep_dim (length-normalised in goalRep).
  goal_rep_ = register_module("goal_rep", GcNet(two, 2 * s.vec_dim, 0, mlpOptions(c.gc, c.rep_dim, true)));
  value_ = register_module("value", HiqlValue(one, s.vec_dim, c.rep_dim, mlpOptions(c.gc, 1, true)));
  target_value_ = register_module("target_value", HiqlValue(one, s.vec_dim, c.rep_dim, mlpOptions(c.gc, 1, true)));
  hardCopy(*target_value_, *value_);
  // pi_lo(a | s, z): one observation and a representation; pi_hi(z | [s; g]): early-fused, to rep_dim.
  low_actor_ = register_module("low_actor", GaussianActor(one, s.vec_dim, c.rep_dim, s.action_dim,
                                                          mlpOptions(c.gc, s.action_dim, false), c.gc.const_std));
  high_actor_ = register_module("high_actor", GaussianActor(two, 2 * s.vec_dim, 0, c.rep_dim,
                                                            mlpOptions(c.gc, c.rep_dim, false), c.gc.const_std));
}

torch::Tensor Hiql::goalRep(const Frames& s, const Frames& g)
{
  return hiqlLengthNormalize(goal_rep_->forward(fuse(s, g)));
}

torch::Tensor Hiql::meanValue(const Frames& s, const torch::Tensor& rep)
{
  torch::NoGradGuard ng;
  const auto [v1, v2] = value_->forward(s, rep);
  return 0.5 * (v1 + v2);
}

std::vector<GcLoss> Hiql::losses(GcBatch& b)
{
  // Draws in a fixed order: the batch's states, the value goals, then the high actor's goals.
  const auto& states = b.states();
  const auto next_rows = b.next();
  const auto value_goals = b.goals(c_.gc.valueGoals(), c_.gc.discount);
  const auto low_goals = b.ahead(c_.subgoal_steps);
  const auto high = hiqlHighGoals(b.sampler(), states, c_.gc.actorGoals(), c_.subgoal_steps, c_.gc.discount, b.rng());

  const Frames s = b.frames(states), next = b.frames(next_rows), g = b.frames(value_goals);
  const Frames w = b.frames(low_goals), g_high = b.frames(high.goals), t_high = b.frames(high.targets);
  torch::Tensor v_mean, adv_mean;
  auto value = valueLoss(s, next, g, b.success(value_goals), v_mean, adv_mean);
  auto low = lowActorLoss(s, next, w, b.actions());
  auto high_actor = highActorLoss(s, g_high, t_high);
  return {std::move(value), std::move(low), std::move(high_actor), {"v_mean", v_mean, {}}, {"adv_mean", adv_mean, {}}};
}

GcLoss Hiql::valueLoss(const Frames& s, const Frames& next, const Frames& g, const torch::Tensor& success,
                       torch::Tensor& v_mean, torch::Tensor& adv_mean)
{
  // OGBench's gc_negative rewards: 0 at the goal, else -1; the goal ends the episode.
  const auto masks = 1.0 - success;
  const auto rewards = success - 1.0;
  const auto rep = goalRep(s, g);
  const auto [v1, v2] = value_->forward(s, rep);
  torch::Tensor vbar_next1, vbar_next2, vbar1, vbar2;
  {
    // The target heads read the online phi without gradient: OGBench's target value shares the goal_rep module,
    // and its EMA covers the value heads only.
    torch::NoGradGuard ng;
    std::tie(vbar_next1, vbar_next2) = target_value_->forward(next, goalRep(next, g));
    std::tie(vbar1, vbar2) = target_value_->forward(s, rep.detach());
  }
  const auto loss =
      hiqlValueLoss(v1, v2, vbar_next1, vbar_next2, vbar1, vbar2, rewards, masks, c_.gc.discount, c_.expectile);
  v_mean = (0.5 * (v1 + v2)).detach().mean();
  adv_mean = hiqlIvlAdvantage(vbar_next1, vbar_next2, vbar1, vbar2, rewards, masks, c_.gc.discount).mean();
  return {"value", loss, joined(value_->parameters(), goal_rep_->parameters())};
}

GcLoss Hiql::lowActorLoss(const Frames& s, const Frames& next, const Frames& w, const torch::Tensor& actions)
{
  auto z = goalRep(s, w);
  if (!c_.low_actor_rep_grad)
    z = z.detach();
  torch::Tensor adv;
  {
    // A_lo = V(s', w) - V(s, w), both heads averaged, with the online value.
    torch::NoGradGuard ng;
    adv = meanValue(next, goalRep(next, w)) - meanValue(s, z.detach());
  }
  const auto log_prob = low_actor_->logProb(low_actor_->mean(s, z), actions);
  const auto loss = hiqlActorLoss(awrWeights(adv, c_.low_alpha), log_prob);
  auto params = low_actor_->parameters();
  if (c_.low_actor_rep_grad)
    params = joined(params, goal_rep_->parameters());
  return {"low_actor", loss, params};
}

GcLoss Hiql::highActorLoss(const Frames& s, const Frames& g, const Frames& t)
{
  torch::Tensor target, adv;
  {
    // The regression target phi([s; t_h]) and A_hi = V(t_h, g) - V(s, g), without gradient.
    torch::NoGradGuard ng;
    target = goalRep(s, t);
    adv = meanValue(t, goalRep(t, g)) - meanValue(s, goalRep(s, g));
  }
  const auto log_prob = high_actor_->logProb(high_actor_->mean(fuse(s, g)), target);
  const auto loss = hiqlActorLoss(awrWeights(adv, c_.high_alpha), log_prob);
  return {"high_actor", loss, high_actor_->parameters()};
}

void Hiql::afterStep()
{
  // OGBench's EMA reads the parameters from before the optimiser step; ours runs after it (a negligible lag).
  emaUpdate(*target_value_, *value_, c_.gc.tau);
}

torch::Tensor Hiql::act(const Frames& obs, const Frames& goals)
{
  // The mean subgoal representation, back on phi's sphere, then the low actor's mean action towards it.
  const auto z = hiqlLengthNormalize(high_actor_->mean(fuse(obs, goals)));
  return low_actor_->mean(obs, z);
}

std::vector<torch::Tensor> Hiql::trainable()
{
  auto out = goal_rep_->parameters();
  out = joined(out, value_->parameters());
  out = joined(out, low_actor_->parameters());
  return joined(out, high_actor_->parameters());
}

// ---------------------------------------------------------------------------------------------------------------
GcMethodSpec hiqlSpec()
{
  return gcMethodSpec<HiqlConfig, Hiql>(
      "hiql", "HIQL: hierarchical implicit Q-learning with a learnt subgoal representation (OGBench)");
}

}  // namespace methods
}  // namespace pldm
