// GCIQL: implicit Q-learning with goals (OGBench impls/agents/gciql.py; docs/baselines.md).

#include "pldm/methods/gciql/gciql.h"

#include "pldm/common/config.h"

namespace pldm
{
namespace methods
{
const Params<GciqlConfig>& GciqlConfig::params()
{
  using C = GciqlConfig;
  static const auto table =
      gcParams<C>({gcAllKnobs()})
          .add("expectile", &C::expectile, 0.9, 0.5, 0.999, "the value's expectile")
          .add("alpha", &C::alpha, 0.3, 0.0, 1000.0, "ddpgbc: the BC coefficient; awr: the inverse temperature")
          .add("actor_loss", &C::actor_loss, "ddpgbc", {"ddpgbc", "awr"}, "how the actor is extracted");
  return table;
}

torch::Tensor gciqlValueLoss(const torch::Tensor& qbar_min, const torch::Tensor& v, double expectile)
{
  return expectileLoss(qbar_min - v, expectile).mean();
}

torch::Tensor gciqlCriticLoss(const torch::Tensor& q, const torch::Tensor& rewards, const torch::Tensor& masks,
                              const torch::Tensor& v_next, double discount)
{
  const auto target = (rewards + discount * masks * v_next).detach();
  return (q - target.unsqueeze(0)).pow(2).mean(1).sum();
}

namespace
{
/// Q_1, Q_2(s, g, a): two heads over one encoder of the fused observation, as OGBench's ensemble; [2, B].
EnsembleNet twinCritic(const GciqlConfig& c, const GcShapes& s)
{
  return EnsembleNet(encoderOptions(c.gc, s, 2), 2 * s.vec_dim, s.action_dim, mlpOptions(c.gc, 1, true), 2);
}

torch::Tensor criticOf(EnsembleNet& q, const Frames& in, const torch::Tensor& a)
{
  return q->forward(in, a).squeeze(2);
}


class Gciql : public GcMethod
{
public:
  Gciql(const GciqlConfig& c, const GcShapes& s) : c_(c)
  {
    value_ = register_module("value", GcNet(encoderOptions(c.gc, s, 2), 2 * s.vec_dim, 0, mlpOptions(c.gc, 1, true)));
    critic_ = register_module("critic", twinCritic(c, s));
    target_critic_ = register_module("target_critic", twinCritic(c, s));
    hardCopy(*target_critic_, *critic_);
    actor_ = register_module("actor", GaussianActor(encoderOptions(c.gc, s, 2), 2 * s.vec_dim, 0, s.action_dim,
                                                    mlpOptions(c.gc, s.action_dim, false), c.gc.const_std));
  }

  std::vector<GcLoss> losses(GcBatch& b) override
  {
    // Goals for the value and critics, then for the actor, drawn in that order.
    const auto value_goals = b.goals(c_.gc.valueGoals(), c_.gc.discount);
    const auto actor_goals = b.goals(c_.gc.actorGoals(), c_.gc.discount);
    const Frames s = b.frames(b.states()), s_next = b.frames(b.next());
    const Frames g = b.frames(value_goals), g_pi = b.frames(actor_goals);
    const auto a = b.actions();
    const auto success = b.success(value_goals);
    const auto masks = 1.0 - success, rewards = success - 1.0;
    const Frames sg = fuse(s, g), sg_next = fuse(s_next, g), sg_pi = fuse(s, g_pi);

    const auto v = value_->forward(sg).squeeze(1);
    torch::Tensor qbar_min, v_next;
    {
      torch::NoGradGuard ng;
      qbar_min = std::get<0>(criticOf(target_critic_, sg, a).min(0));
      v_next = value_->forward(sg_next).squeeze(1);  // the online value, without gradient (as the reference)
    }
    const auto value_loss = gciqlValueLoss(qbar_min, v, c_.expectile);
    const auto q = criticOf(critic_, sg, a);
    const auto critic_loss = gciqlCriticLoss(q, rewards, masks, v_next, c_.gc.discount);
    const auto actor_loss = actorLoss(sg_pi, a);
    return {{"value", value_loss, value_->parameters()},
            {"critic", critic_loss, critic_->parameters()},
            {"actor", actor_loss, actor_->parameters()},
            {"v_mean", v.mean().detach(), {}},
            {"q_mean", q.mean().detach(), {}}};
  }

  void afterStep() override { emaUpdate(*target_critic_, *critic_, c_.gc.tau); }
  torch::Tensor act(const Frames& obs, const Frames& goals) override { return actor_->mean(fuse(obs, goals)); }

  std::vector<torch::Tensor> trainable() override
  {
    std::vector<torch::Tensor> p = value_->parameters();
    for (const auto& m : {critic_->parameters(), actor_->parameters()})
      p.insert(p.end(), m.begin(), m.end());
    return p;
  }

private:
  /// DDPG+BC through the critic at the actor's clipped mean (the critic held fixed: the loss trains the actor
  /// only), or AWR on the advantage min Q - V.
  torch::Tensor actorLoss(const Frames& sg_pi, const torch::Tensor& a)
  {
    const auto mu = actor_->mean(sg_pi);
    const auto log_prob = actor_->logProb(mu, a);
    if (c_.actor_loss == "awr")
    {
      torch::Tensor adv;
      {
        torch::NoGradGuard ng;
        adv = std::get<0>(criticOf(critic_, sg_pi, a).min(0)) - value_->forward(sg_pi).squeeze(1);
      }
      return awrLoss(adv, log_prob, c_.alpha);
    }
    auto pi_a = mu;
    if (!c_.gc.const_std)  // the reference samples the action when the std is learnt
      pi_a = mu + torch::exp(actor_->logStd().to(mu.device())) * torch::randn_like(mu);
    const auto q = std::get<0>(criticOf(critic_, sg_pi, pi_a.clamp(-1.0, 1.0)).min(0));
    return ddpgBcLoss(q, log_prob, c_.alpha);
  }

  GciqlConfig c_;
  GcNet value_{nullptr};
  EnsembleNet critic_{nullptr}, target_critic_{nullptr};
  GaussianActor actor_{nullptr};
};
}  // namespace

GcMethodSpec gciqlSpec()
{
  return gcMethodSpec<GciqlConfig, Gciql>(
      "gciql", "GCIQL: goal-conditioned implicit Q-learning, DDPG+BC or AWR actor (OGBench)");
}

}  // namespace methods
}  // namespace pldm
