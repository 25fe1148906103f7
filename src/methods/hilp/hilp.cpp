// HILP (HILP hilp_gcrl/src/agents/hilp.py, src/special_networks.py): Hilbert representation phi_1, phi_2 trained by
// an implicit value loss on V_k(s, g) = -|phi_k(s) - phi_k(g)|, then a skill policy trained offline by IQL + AWR on
// the reward (phi_1(s') - phi_1(s)) . z for random unit skills z, and goal reaching through z = unit(phi_1(g) -
// phi_1(s)).

#include "pldm/methods/hilp/hilp.h"

#include "pldm/common/config.h"

#include <fmt/format.h>

#include <limits>

namespace pldm
{
namespace methods
{
const Params<HilpConfig>& HilpConfig::params()
{
  using C = HilpConfig;
  // HILP's goal mix (src/dataset_utils.py): no current-state goals, 0.625 geometric future, 0.375 random.
  static const auto table =
      gcParams<C>({gcNetworkKnobs(), gcValueGoalKnobs(), {"discount", "tau"}},
                  {{"value_p_curgoal", ParamValue(0.0)},
                   {"value_p_trajgoal", ParamValue(0.625)},
                   {"value_p_randomgoal", ParamValue(0.375)},
                   {"value_geom_sample", ParamValue(true)}})
          .add("expectile", &C::expectile, 0.95, 0.0, 1.0, "the Hilbert representation value's expectile")
          .add("skill_expectile", &C::skill_expectile, 0.9, 0.0, 1.0, "the skill value's expectile")
          .add("skill_temperature", &C::skill_temperature, 10.0, 0.0, 1e4,
               "the skill policy's AWR inverse temperature (beta)")
          .add("skill_dim", &C::skill_dim, 32, 1, 4096, "width of the Hilbert representation and of the skills")
          .add("skill_discount", &C::skill_discount, 0.99, 0.0, 0.9999, "the skill critic's discount")
          .add("fixed_skills", &C::fixed_skills, false,
               "reuse one batch of random skills at every step, as the original code did by accident; false: "
               "fresh skills each step");
  return table;
}

// ---------------------------------------------------------------------------------------------------------------
torch::Tensor hilbertValue(const torch::Tensor& phi_s, const torch::Tensor& phi_g)
{
  // The floor keeps the square root's gradient finite where phi_s == phi_g.
  return -(phi_s - phi_g).pow(2).sum(-1).clamp_min(1e-6).sqrt();
}

torch::Tensor hilpValueLoss(const torch::Tensor& v, const torch::Tensor& target_v, const torch::Tensor& target_next_v,
                            const torch::Tensor& rewards, const torch::Tensor& masks, double discount,
                            double expectile)
{
  const auto tv = target_v.detach(), tnv = target_next_v.detach();
  const auto keep = discount * masks.detach();
  // The expectile weight comes from the pessimistic target advantage; each head regresses its own target.
  const auto q = rewards + keep * std::get<0>(tnv.min(0));
  const auto adv = q - tv.mean(0);
  const auto weight = torch::where(adv < 0, torch::full_like(adv, 1.0 - expectile), torch::full_like(adv, expectile));
  const auto q_k = rewards.unsqueeze(0) + keep.unsqueeze(0) * tnv;
  return (weight.unsqueeze(0) * (q_k - v).pow(2)).mean(1).sum();
}

torch::Tensor skillReward(const torch::Tensor& phi_s, const torch::Tensor& phi_next, const torch::Tensor& z)
{
  return ((phi_next - phi_s) * z).sum(-1);
}

torch::Tensor goalSkill(const torch::Tensor& phi_s, const torch::Tensor& phi_g, double eps)
{
  const auto d = phi_g - phi_s;
  return d / d.norm(2, -1, true).clamp_min(eps);
}

torch::Tensor randomSkills(Rng& rng, int64_t n, int64_t dim)
{
  std::vector<float> normals(static_cast<size_t>(n * dim));
  for (auto& x : normals)
    x = static_cast<float>(rng.normal());
  const auto z = torch::from_blob(normals.data(), {n, dim}, torch::kFloat).clone();
  return z / z.norm(2, 1, true);
}

torch::Tensor skillValueLoss(const torch::Tensor& target_q_min, const torch::Tensor& v, double expectile)
{
  return expectileLoss(target_q_min.detach() - v, expectile).mean();
}

torch::Tensor skillCriticLoss(const torch::Tensor& q, const torch::Tensor& r_z, const torch::Tensor& next_v,
                              double discount)
{
  // No done mask: the skill MDP never terminates.
  const auto target = (r_z + discount * next_v).detach();
  return (q - target.unsqueeze(0)).pow(2).mean(1).sum();
}

// ---------------------------------------------------------------------------------------------------------------
namespace
{
constexpr int kEnsemble = 2;

}  // namespace

Hilp::Hilp(const HilpConfig& c, const GcShapes& s) : c_(c)
{
  const auto enc = encoderOptions(c.gc, s, 1);  // every network reads one observation; z and a come as extras
  const int64_t z_dim = c.skill_dim;
  // Each ensemble shares its encoder between its two heads, as HILP's ensemblized MLPs after one encoder.
  phi_ = register_module("phi", EnsembleNet(enc, s.vec_dim, 0, mlpOptions(c.gc, z_dim, true), kEnsemble));
  target_phi_ = register_module("target_phi", EnsembleNet(enc, s.vec_dim, 0, mlpOptions(c.gc, z_dim, true), kEnsemble));
  hardCopy(*target_phi_, *phi_);
  const int64_t extra = z_dim + s.action_dim;
  q_ = register_module("skill_q", EnsembleNet(enc, s.vec_dim, extra, mlpOptions(c.gc, 1, true), kEnsemble));
  target_q_ = register_module("target_skill_q", EnsembleNet(enc, s.vec_dim, extra, mlpOptions(c.gc, 1, true), kEnsemble));
  hardCopy(*target_q_, *q_);
  v_ = register_module("skill_value", GcNet(enc, s.vec_dim, z_dim, mlpOptions(c.gc, 1, true)));
  // jaxrl_m's Policy: a ReLU MLP without LayerNorm and a learnt state-independent log-std, whatever const_std says.
  auto trunk = mlpOptions(c.gc, s.action_dim, false);
  trunk.activation = "relu";
  actor_ = register_module("actor", GaussianActor(enc, s.vec_dim, z_dim, s.action_dim, trunk, false));
  // The seed of the fixed skills comes from torch's generator, which the caller seeds with the run seed (the
  // original's np.random was seeded with it); drawn last so that the networks' initialisation does not depend on it.
  if (c.fixed_skills)
    fixed_seed_ = static_cast<uint64_t>(
        torch::randint(0, std::numeric_limits<int64_t>::max(), {1}, torch::kLong).item<int64_t>());
}

torch::Tensor Hilp::phi(int k, const Frames& obs)
{
  return phi_->forward(obs)[k];
}

torch::Tensor Hilp::skills(GcBatch& b)
{
  if (!c_.fixed_skills)
    return randomSkills(b.rng(), b.size(), c_.skill_dim).to(b.device());
  // One batch of skills for the whole run, drawn when the batch size is first known (a function of the seed and
  // the batch size, so a resumed run draws the same).
  if (!fixed_skills_.defined() || fixed_skills_.size(0) != b.size() || fixed_skills_.device() != b.device())
  {
    Rng rng(fixed_seed_);
    fixed_skills_ = randomSkills(rng, b.size(), c_.skill_dim).to(b.device());
  }
  return fixed_skills_;
}

GcLoss Hilp::representationLoss(const Frames& s, const Frames& next, const Frames& g, const torch::Tensor& success,
                                torch::Tensor& phi1_s, torch::Tensor& v_mean)
{
  const auto phi_s = phi_->forward(s);  // [K, B, d]
  phi1_s = phi_s[0];
  const auto vs = hilbertValue(phi_s, phi_->forward(g));  // [K, B]
  torch::Tensor target_v, target_next_v;
  {
    torch::NoGradGuard ng;
    const auto target_g = target_phi_->forward(g);
    target_v = hilbertValue(target_phi_->forward(s), target_g);
    target_next_v = hilbertValue(target_phi_->forward(next), target_g);
  }
  // OGBench's gc_negative rewards: 0 at the goal, -1 elsewhere; the goal ends the episode.
  const auto rewards = success - 1.0, masks = 1.0 - success;
  v_mean = vs.mean().detach();
  const auto loss = hilpValueLoss(vs, target_v, target_next_v, rewards, masks, c_.gc.discount, c_.expectile);
  return {"repr", loss, phi_->parameters()};
}

torch::Tensor Hilp::targetQMin(const Frames& s, const torch::Tensor& za)
{
  torch::NoGradGuard ng;
  return std::get<0>(target_q_->forward(s, za).squeeze(2).min(0));
}

std::vector<GcLoss> Hilp::losses(GcBatch& b)
{
  // Draws: the value goals, then the skills (both from the batch's rng).
  const auto value_goals = b.goals(c_.gc.valueGoals(), c_.gc.discount);
  const auto z = skills(b);
  last_skills_ = z;
  const Frames s = b.frames(b.states()), next = b.frames(b.next()), g = b.frames(value_goals);
  const auto a = b.actions();

  torch::Tensor phi1_s, v_mean;
  auto repr = representationLoss(s, next, g, b.success(value_goals), phi1_s, v_mean);

  // The skill reward reads the first online phi, without gradient.
  torch::Tensor r_z, next_v;
  {
    torch::NoGradGuard ng;
    r_z = skillReward(phi1_s.detach(), phi_->forward(next)[0], z);
    next_v = v_->forward(next, z).squeeze(1);
  }
  const auto za = torch::cat({z, a}, 1);
  const auto target_q_min = targetQMin(s, za);

  const auto v = v_->forward(s, z).squeeze(1);
  const auto skill_value = skillValueLoss(target_q_min, v, c_.skill_expectile);

  const auto q = q_->forward(s, za).squeeze(2);
  const auto skill_critic = skillCriticLoss(q, r_z, next_v, c_.skill_discount);

  const auto log_prob = actor_->logProb(actor_->mean(s, z), a);
  const auto actor = awrLoss(target_q_min - v.detach(), log_prob, c_.skill_temperature);

  return {repr,
          {"skill_value", skill_value, v_->parameters()},
          {"skill_critic", skill_critic, q_->parameters()},
          {"actor", actor, actor_->parameters()},
          {"v_mean", v_mean, {}},
          {"r_z_mean", r_z.mean(), {}}};
}

void Hilp::afterStep()
{
  // HILP's EMA reads the parameters from before the optimiser step; ours runs after it (a lag of one step).
  emaUpdate(*target_phi_, *phi_, c_.gc.tau);
  emaUpdate(*target_q_, *q_, c_.gc.tau);
}

torch::Tensor Hilp::act(const Frames& obs, const Frames& goals)
{
  torch::NoGradGuard ng;
  const auto z = goalSkill(phi(0, obs), phi(0, goals));
  return actor_->mean(obs, z);
}

torch::Tensor Hilp::actAway(const Frames& obs, const Frames& targets)
{
  // The skill inverted (the paper's chase): z = -unit(phi(target) - phi(s)), straight away from the target.
  torch::NoGradGuard ng;
  const auto z = -goalSkill(phi(0, obs), phi(0, targets));
  return actor_->mean(obs, z);
}

std::vector<torch::Tensor> Hilp::trainable()
{
  auto out = phi_->parameters();
  for (const auto& p : q_->parameters())
    out.push_back(p);
  for (const auto& p : v_->parameters())
    out.push_back(p);
  for (const auto& p : actor_->parameters())
    out.push_back(p);
  return out;
}

// ---------------------------------------------------------------------------------------------------------------
GcMethodSpec hilpSpec()
{
  return gcMethodSpec<HilpConfig, Hilp>(
      "hilp", "HILP: Hilbert representation, offline skill policy, goal reaching by the skill toward the goal");
}

}  // namespace methods
}  // namespace pldm
