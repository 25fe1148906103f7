// GCBC (OGBench impls/agents/gcbc.py): a goal-conditioned Gaussian actor trained by log-likelihood of the data
// action, with goals drawn from the state's own future (docs/baselines.md).

#include "pldm/methods/gcbc/gcbc.h"

#include "pldm/common/config.h"

namespace pldm
{
namespace methods
{
const Params<GcbcConfig>& GcbcConfig::params()
{
  using C = GcbcConfig;
  static const auto table = gcParams<C>({gcNetworkKnobs(), gcActorGoalKnobs(), {"discount", "const_std"}});
  return table;
}

namespace
{
class Gcbc : public GcMethod
{
public:
  Gcbc(const GcbcConfig& c, const GcShapes& s) : c_(c)
  {
    // pi(a | s, g): the observation and goal early-fused (2 observations), no LayerNorm in the actor.
    actor_ = register_module("actor", GaussianActor(encoderOptions(c.gc, s, 2), 2 * s.vec_dim, 0, s.action_dim,
                                                    mlpOptions(c.gc, s.action_dim, false), c.gc.const_std));
  }

  std::vector<GcLoss> losses(GcBatch& b) override
  {
    const auto goals = b.goals(c_.gc.actorGoals(), c_.gc.discount);
    const Frames in = fuse(b.frames(b.states()), b.frames(goals));
    const auto a = b.actions();
    const auto mu = actor_->mean(in);
    const auto actor_loss = -actor_->logProb(mu, a).mean();
    const auto mse = (mu.detach() - a).pow(2).sum(1).mean();
    return {{"actor", actor_loss, actor_->parameters()}, {"bc_mse", mse, {}}};
  }

  torch::Tensor act(const Frames& obs, const Frames& goals) override { return actor_->mean(fuse(obs, goals)); }
  std::vector<torch::Tensor> trainable() override { return parameters(); }

private:
  GcbcConfig c_;
  GaussianActor actor_{nullptr};
};
}  // namespace

GcMethodSpec gcbcSpec()
{
  return gcMethodSpec<GcbcConfig, Gcbc>("gcbc", "GCBC: goal-conditioned behaviour cloning (OGBench)");
}

}  // namespace methods
}  // namespace pldm
