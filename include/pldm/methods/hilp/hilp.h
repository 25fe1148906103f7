#pragma once
/// @file hilp.h
/// HILP (HILP hilp_gcrl/src/agents/hilp.py and src/special_networks.py): a Hilbert representation phi whose
/// distances are goal-conditioned values, trained by an implicit (expectile) value loss; a skill policy pi(a | s, z)
/// trained offline by IQL + AWR on the intrinsic reward (phi(s') - phi(s)) . z for random unit skills z; and
/// goal reaching by the skill z = (phi(g) - phi(s)) / |phi(g) - phi(s)|.

#include "pldm/common/params.h"
#include "pldm/common/rng.h"
#include "pldm/methods/gcrl/method.h"

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <vector>

namespace pldm
{
class ConfigNode;
namespace methods
{
/// HILP's knobs (defaults: hilp.py's create_learner and the HILP goal mix of src/dataset_utils.py).
struct HilpConfig
{
  HilpConfig() { params().defaults(*this); }
  GcCommonConfig gc;
  double expectile;          ///< the representation value's expectile
  double skill_expectile;    ///< the skill value's expectile
  double skill_temperature;  ///< the skill policy's AWR inverse temperature
  int skill_dim;             ///< width of phi and of the skills
  double skill_discount;     ///< the skill critic's discount
  bool fixed_skills;         ///< reuse one batch of skills at every step (the original code's behaviour)

  static const Params<HilpConfig>& params();
};

// ----- pure functions (rows are the batch; K is the ensemble axis) -----

/// The Hilbert value V(s, g) = -sqrt(max(|phi_s - phi_g|^2, 1e-6)) over the last axis.
torch::Tensor hilbertValue(const torch::Tensor& phi_s, const torch::Tensor& phi_g);

/// The representation (IVL) loss, v, target_v, target_next_v [K, B], rewards and masks [B]:
/// q = r + discount m min_k target_next_v_k, adv = q - mean_k target_v_k, q_k = r + discount m target_next_v_k,
/// L = sum_k mean_b |expectile - 1(adv < 0)| (q_k - v_k)^2.
torch::Tensor hilpValueLoss(const torch::Tensor& v, const torch::Tensor& target_v, const torch::Tensor& target_next_v,
                            const torch::Tensor& rewards, const torch::Tensor& masks, double discount,
                            double expectile);

/// The intrinsic reward r_z = (phi_next - phi_s) . z, per row.
torch::Tensor skillReward(const torch::Tensor& phi_s, const torch::Tensor& phi_next, const torch::Tensor& z);

/// The goal-reaching skill (phi_g - phi_s) / max(|phi_g - phi_s|, eps), per row (0 where phi_g == phi_s).
torch::Tensor goalSkill(const torch::Tensor& phi_s, const torch::Tensor& phi_g, double eps = 1e-6);

/// `n` skills N(0, I_dim) normalised to the unit sphere, [n, dim] float on the CPU; the normals are drawn from
/// `rng` row by row.
torch::Tensor randomSkills(Rng& rng, int64_t n, int64_t dim);

/// The skill value loss mean_b |tau - 1(u < 0)| u^2 with u = target_q_min - v, [B] each.
torch::Tensor skillValueLoss(const torch::Tensor& target_q_min, const torch::Tensor& v, double expectile);

/// The skill critic loss sum_k mean_b (q_k - (r_z + discount next_v))^2, q [K, B], r_z and next_v [B] (no done mask).
torch::Tensor skillCriticLoss(const torch::Tensor& q, const torch::Tensor& r_z, const torch::Tensor& next_v,
                              double discount);


// ----- the method -----

/// HILP's networks: phi_1, phi_2 and their EMA targets, skill critics Q_1, Q_2 (s, z, a) and their EMA targets, the
/// skill value V(s, z) and the skill policy pi(a | s, z).
class Hilp : public GcMethod
{
public:
  Hilp(const HilpConfig& c, const GcShapes& s);

  std::vector<GcLoss> losses(GcBatch& batch) override;
  void afterStep() override;
  torch::Tensor act(const Frames& obs, const Frames& goals) override;
  bool canAvoid() const override { return true; }
  torch::Tensor actAway(const Frames& obs, const Frames& targets) override;
  std::vector<torch::Tensor> trainable() override;

  /// phi_k(obs), k = 0 or 1 (the online networks).
  torch::Tensor phi(int k, const Frames& obs);
  /// The skills of the last losses() call, [B, skill_dim].
  const torch::Tensor& lastSkills() const { return last_skills_; }

private:
  torch::Tensor skills(GcBatch& b);
  GcLoss representationLoss(const Frames& s, const Frames& next, const Frames& g, const torch::Tensor& success,
                            torch::Tensor& phi1_s, torch::Tensor& v_mean);
  torch::Tensor targetQMin(const Frames& s, const torch::Tensor& za);

  HilpConfig c_;
  EnsembleNet phi_{nullptr}, target_phi_{nullptr};  // the Hilbert representation, K = 2 heads on one encoder
  EnsembleNet q_{nullptr}, target_q_{nullptr};      // skill critics Q_k(s, [z, a]), K = 2 heads on one encoder
  GcNet v_{nullptr};                       // skill value V(s, z)
  GaussianActor actor_{nullptr};           // pi(a | s, z)
  uint64_t fixed_seed_ = 0;                // fixed_skills: the seed of the one batch of skills
  torch::Tensor fixed_skills_;             // drawn at the first step (the batch size is known then)
  torch::Tensor last_skills_;
};

/// HILP's registration: `read` validates its config section, `make` builds its networks.
GcMethodSpec hilpSpec();

}  // namespace methods
}  // namespace pldm
