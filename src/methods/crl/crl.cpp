// CRL: contrastive RL with bilinear critics (OGBench impls/agents/crl.py, GCBilinearValue in
// impls/utils/networks.py; docs/baselines.md).

#include "pldm/methods/crl/crl.h"

#include "pldm/common/config.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

namespace pldm
{
namespace methods
{
const Params<CrlConfig>& CrlConfig::params()
{
  using C = CrlConfig;
  // No tau: CRL has no target networks. Value goals: geometric future states of the same trajectory only, the
  // positives of the contrastive loss.
  static const auto table =
      gcParams<C>({gcNetworkKnobs(), gcValueGoalKnobs(), gcActorGoalKnobs(), {"discount", "const_std"}},
                  {{"value_p_curgoal", ParamValue(0.0)},
                   {"value_p_trajgoal", ParamValue(1.0)},
                   {"value_p_randomgoal", ParamValue(0.0)},
                   {"value_geom_sample", ParamValue(true)}})
          .add("alpha", &C::alpha, 0.1, 0.0, 1000.0, "ddpgbc: the BC coefficient; awr: the inverse temperature")
          .add("latent_dim", &C::latent_dim, 512, 1, 8192, "the width of the bilinear representations phi and psi")
          .add("actor_loss", &C::actor_loss, "ddpgbc", {"ddpgbc", "awr"},
               "how the actor is extracted: DDPG+BC through the critic, or AWR on min Q - V (adds a bilinear V)");
  return table;
}

torch::Tensor crlLogits(const torch::Tensor& phi, const torch::Tensor& psi)
{
  const double d = static_cast<double>(phi.size(-1));
  return torch::matmul(phi, psi.transpose(-2, -1)) / std::sqrt(d);
}

torch::Tensor crlBilinear(const torch::Tensor& phi, const torch::Tensor& psi)
{
  const double d = static_cast<double>(phi.size(-1));
  return (phi * psi).sum(-1) / std::sqrt(d);
}

torch::Tensor crlContrastiveLoss(const torch::Tensor& logits)
{
  if (logits.dim() < 2 || logits.size(-1) != logits.size(-2))
    throw std::invalid_argument("crlContrastiveLoss: logits must be [B, B] or [K, B, B]");
  const auto labels = torch::eye(logits.size(-1), logits.options()).expand_as(logits);
  return torch::binary_cross_entropy_with_logits(logits, labels);
}

CrlLogitStats crlLogitStats(const torch::Tensor& logits)
{
  torch::NoGradGuard ng;
  const auto m = logits.dim() == 3 ? logits.mean(0) : logits;
  const int64_t b = m.size(0);
  const auto rows = torch::arange(b, torch::TensorOptions().dtype(torch::kLong).device(m.device()));
  const auto off = 1.0 - torch::eye(b, m.options());
  CrlLogitStats s;
  s.accuracy = (m.argmax(1) == rows).to(m.scalar_type()).mean();
  s.logits_pos = m.diagonal().mean();
  // A one-row batch has no negatives: 0 rather than the reference's 0 / 0.
  s.logits_neg = (m * off).sum() / static_cast<double>(std::max<int64_t>(b * (b - 1), 1));
  return s;
}

namespace
{
/// K members phi_k(s[, a]) and psi_k(g), LayerNorm MLPs to the latent width, over one state encoder and one goal
/// encoder (the reference encodes once per role and ensembles only the MLPs).
class BilinearImpl : public torch::nn::Module
{
public:
  /// `action_dim` 0: an action-free phi(s) (the AWR value).
  BilinearImpl(const CrlConfig& c, const GcShapes& s, int members, int64_t action_dim) : action_dim_(action_dim)
  {
    state_ = register_module("state", ObsEncoder(encoderOptions(c.gc, s, 1), s.vec_dim));
    goal_ = register_module("goal", ObsEncoder(encoderOptions(c.gc, s, 1), s.vec_dim));
    auto phi = mlpOptions(c.gc, c.latent_dim, true);
    phi.in = state_->dim() + action_dim;
    auto psi = mlpOptions(c.gc, c.latent_dim, true);
    psi.in = goal_->dim();
    for (int k = 0; k < members; ++k)
      phi_.push_back(register_module(fmt::format("phi{}", k), Mlp(phi)));
    for (int k = 0; k < members; ++k)
      psi_.push_back(register_module(fmt::format("psi{}", k), Mlp(psi)));
  }

  /// phi [K, B, d] and psi [K, B, d]; `a` is ignored by an action-free network.
  std::pair<torch::Tensor, torch::Tensor> reps(const Frames& s, const torch::Tensor& a, const Frames& g)
  {
    auto x = state_->forward(s);
    if (action_dim_ > 0)
      x = torch::cat({x, a}, 1);
    const auto y = goal_->forward(g);
    std::vector<torch::Tensor> phi, psi;
    for (auto& m : phi_)
      phi.push_back(m->forward(x));
    for (auto& m : psi_)
      psi.push_back(m->forward(y));
    return {torch::stack(phi), torch::stack(psi)};
  }

  /// f_k(s_i, a_i, g_i), [K, B].
  torch::Tensor forward(const Frames& s, const torch::Tensor& a, const Frames& g)
  {
    const auto r = reps(s, a, g);
    return crlBilinear(r.first, r.second);
  }

private:
  ObsEncoder state_{nullptr}, goal_{nullptr};
  std::vector<Mlp> phi_, psi_;
  int64_t action_dim_ = 0;
};
TORCH_MODULE(Bilinear);

class Crl : public GcMethod
{
public:
  Crl(const CrlConfig& c, const GcShapes& s) : c_(c)
  {
    critic_ = register_module("critic", Bilinear(c, s, 2, s.action_dim));
    if (awr())
      value_ = register_module("value", Bilinear(c, s, 1, 0));
    // pi(a | s, g): the observation and goal early-fused, no LayerNorm in the actor.
    actor_ = register_module("actor", GaussianActor(encoderOptions(c.gc, s, 2), 2 * s.vec_dim, 0, s.action_dim,
                                                    mlpOptions(c.gc, s.action_dim, false), c.gc.const_std));
  }

  std::vector<GcLoss> losses(GcBatch& b) override
  {
    // Value goals, then actor goals (the reference's order of draws).
    const auto value_goals = b.goals(c_.gc.valueGoals(), c_.gc.discount);
    const auto actor_goals = b.goals(c_.gc.actorGoals(), c_.gc.discount);
    const Frames s = b.frames(b.states());
    const Frames g = b.frames(value_goals), g_pi = b.frames(actor_goals);
    const auto a = b.actions();
    std::vector<GcLoss> out;
    contrastiveTerms("critic", *critic_, s, a, g, out);
    if (awr())
      contrastiveTerms("value", *value_, s, torch::Tensor(), g, out);
    actorTerms(s, g_pi, a, out);
    return out;
  }

  torch::Tensor act(const Frames& obs, const Frames& goals) override { return actor_->mean(fuse(obs, goals)); }
  // No target networks: every network is trained.
  std::vector<torch::Tensor> trainable() override { return parameters(); }

private:
  bool awr() const { return c_.actor_loss == "awr"; }

  /// The contrastive loss of `net` on (s, a) against the batch's value goals, trained into `net` only, and the
  /// logged statistics of its logits.
  static void contrastiveTerms(const std::string& name, BilinearImpl& net, const Frames& s, const torch::Tensor& a,
                               const Frames& g, std::vector<GcLoss>& out)
  {
    const auto r = net.reps(s, a, g);
    const auto logits = crlLogits(r.first, r.second);
    const auto st = crlLogitStats(logits);
    out.push_back({name, crlContrastiveLoss(logits), net.parameters()});
    out.push_back({name + "_accuracy", st.accuracy, {}});
    out.push_back({name + "_logits_pos", st.logits_pos, {}});
    out.push_back({name + "_logits_neg", st.logits_neg, {}});
  }

  /// DDPG+BC through the critic (held fixed: the loss trains the actor only), or AWR on min_k Q_k - V; both on
  /// the actor goals.
  void actorTerms(const Frames& s, const Frames& g_pi, const torch::Tensor& a, std::vector<GcLoss>& out)
  {
    const auto mu = actor_->mean(fuse(s, g_pi));
    const auto log_prob = actor_->logProb(mu, a);
    if (awr())
    {
      torch::Tensor adv;
      {
        torch::NoGradGuard ng;
        adv = std::get<0>(critic_->forward(s, a, g_pi).min(0)) - value_->forward(s, torch::Tensor(), g_pi)[0];
      }
      out.push_back({"actor", awrLoss(adv, log_prob, c_.alpha), actor_->parameters()});
      out.push_back({"adv_mean", adv.mean(), {}});
    }
    else
    {
      auto pi_a = mu;
      if (!c_.gc.const_std)  // the reference evaluates a (reparameterised) sample when the std is learnt
        pi_a = mu + torch::exp(actor_->logStd().to(mu.device())) * torch::randn_like(mu);
      const auto q = std::get<0>(critic_->forward(s, pi_a.clamp(-1.0, 1.0), g_pi).min(0));
      out.push_back({"actor", ddpgBcLoss(q, log_prob, c_.alpha), actor_->parameters()});
      out.push_back({"q_mean", q.mean().detach(), {}});
    }
    out.push_back({"bc_mse", (mu.detach() - a).pow(2).sum(1).mean(), {}});
  }

  CrlConfig c_;
  Bilinear critic_{nullptr}, value_{nullptr};
  GaussianActor actor_{nullptr};
};
}  // namespace

GcMethodSpec crlSpec()
{
  return gcMethodSpec<CrlConfig, Crl>("crl",
                                      "CRL: contrastive RL, twin bilinear critics, DDPG+BC or AWR actor (OGBench)");
}

}  // namespace methods
}  // namespace pldm
