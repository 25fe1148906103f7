#pragma once
/// @file hiql.h
/// HIQL (OGBench impls/agents/hiql.py): a goal representation phi([s; g]) trained through a double value
/// V_k(s, phi([s; g])) by the action-free IVL loss; a low-level actor pi_lo(a | s, phi([s; w])) towards the subgoal
/// w = s_{t + subgoal_steps}, and a high-level actor pi_hi(z | s, g) that predicts the subgoal's representation, both
/// extracted by AWR with the value's advantages (docs/baselines.md).

#include "pldm/common/params.h"
#include "pldm/common/rng.h"
#include "pldm/methods/gcrl/goal_sampler.h"
#include "pldm/methods/gcrl/method.h"
#include "pldm/methods/gcrl/networks.h"

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

namespace pldm
{
class ConfigNode;
namespace methods
{
/// HIQL's knobs (defaults: hiql.py's get_config and OGBench's hyperparameters.sh for locomotion).
struct HiqlConfig
{
  HiqlConfig() { params().defaults(*this); }
  GcCommonConfig gc;
  double expectile;         ///< the value's expectile
  double low_alpha;         ///< the low actor's AWR inverse temperature
  double high_alpha;        ///< the high actor's AWR inverse temperature
  int subgoal_steps;        ///< how far ahead the subgoal lies, in rows
  int rep_dim;              ///< width of the goal representation phi
  bool low_actor_rep_grad;  ///< the low actor's loss trains phi too (OGBench: true for pixels)

  static const Params<HiqlConfig>& params();
};

// ----- pure functions (rows are the batch) -----

/// The IVL advantage (no gradient), all [B]: adv = r + discount m min(vbar_next1, vbar_next2) - (vbar1 + vbar2) / 2.
torch::Tensor hiqlIvlAdvantage(const torch::Tensor& vbar_next1, const torch::Tensor& vbar_next2,
                               const torch::Tensor& vbar1, const torch::Tensor& vbar2, const torch::Tensor& rewards,
                               const torch::Tensor& masks, double discount);

/// The IVL value loss, all [B]: with adv as hiqlIvlAdvantage and q_k = r + discount m vbar_next_k,
/// L = sum_k mean_b |expectile - 1(adv < 0)| (q_k - v_k)^2. Only v1 and v2 carry gradient.
torch::Tensor hiqlValueLoss(const torch::Tensor& v1, const torch::Tensor& v2, const torch::Tensor& vbar_next1,
                            const torch::Tensor& vbar_next2, const torch::Tensor& vbar1, const torch::Tensor& vbar2,
                            const torch::Tensor& rewards, const torch::Tensor& masks, double discount,
                            double expectile);

/// OGBench's LengthNormalize: each row rescaled to length sqrt(width), x / |x| * sqrt(D).
torch::Tensor hiqlLengthNormalize(const torch::Tensor& x);

/// The AWR actor loss -mean_b weights * log_probs, [B] each (no gradient through the weights).
torch::Tensor hiqlActorLoss(const torch::Tensor& weights, const torch::Tensor& log_probs);

/// The high actor's goal rows and subgoal target rows, one per state.
struct HiqlHighGoals
{
  std::vector<int64_t> goals;
  std::vector<int64_t> targets;
};

/// OGBench's HGCDataset high-level goals, per state s in order: u = rng.uniform(); if u < p_randomgoal /
/// (1 - p_curgoal) a random row (target min(s + k, trajectory end)), else a future row of s's trajectory from
/// `mix` (target min(s + k, goal)); then, only when p_curgoal > 0, the goal is s itself (target s) with probability
/// p_curgoal, as sampleGoal does (OGBench's HGCDataset ignores p_curgoal; its default is 0).
HiqlHighGoals hiqlHighGoals(const GoalSampler& sampler, const std::vector<int64_t>& states, const GoalMix& mix,
                            int64_t subgoal_steps, double discount, Rng& rng);

// ----- the method -----

/// V_1, V_2 (OGBench's GCValue ensemble): two LayerNorm MLP heads on features(s) ++ rep, the features (an encoder
/// of s where s is an image, else s itself) shared by both heads as OGBench's ensemble shares its encoder.
class HiqlValueImpl : public torch::nn::Module
{
public:
  HiqlValueImpl(const EncoderOptions& enc, int64_t vec_dim, int64_t rep_dim, const MlpOptions& mlp);
  /// (V_1, V_2), [B] each, for observations `s` and goal representations `rep` [B, rep_dim].
  std::pair<torch::Tensor, torch::Tensor> forward(const Frames& s, const torch::Tensor& rep);

private:
  ObsEncoder encoder_{nullptr};
  Mlp head1_{nullptr}, head2_{nullptr};
};
TORCH_MODULE(HiqlValue);

/// HIQL's networks: the goal representation phi (one parameter set, read by the value, the target value and the
/// low actor), the value V_1, V_2 and its EMA target (the heads only: the target reads the online phi), and the two
/// actors.
class Hiql : public GcMethod
{
public:
  Hiql(const HiqlConfig& c, const GcShapes& s);

  std::vector<GcLoss> losses(GcBatch& batch) override;
  void afterStep() override;
  torch::Tensor act(const Frames& obs, const Frames& goals) override;
  std::vector<torch::Tensor> trainable() override;

  /// phi([s; g]), [B, rep_dim], rows of length sqrt(rep_dim).
  torch::Tensor goalRep(const Frames& s, const Frames& g);

private:
  /// (V_1 + V_2) / 2 of the online value for goal representations `rep`, without gradient.
  torch::Tensor meanValue(const Frames& s, const torch::Tensor& rep);
  GcLoss valueLoss(const Frames& s, const Frames& next, const Frames& g, const torch::Tensor& success,
                   torch::Tensor& v_mean, torch::Tensor& adv_mean);
  GcLoss lowActorLoss(const Frames& s, const Frames& next, const Frames& w, const torch::Tensor& actions);
  GcLoss highActorLoss(const Frames& s, const Frames& g, const Frames& t);

  HiqlConfig c_;
  GcNet goal_rep_{nullptr};             // phi's trunk; hiqlLengthNormalize follows it
  HiqlValue value_{nullptr}, target_value_{nullptr};
  GaussianActor low_actor_{nullptr};    // pi_lo(a | s, z)
  GaussianActor high_actor_{nullptr};   // pi_hi(z | [s; g])
};

/// HIQL's registration: `read` validates its config section, `make` builds its networks.
GcMethodSpec hiqlSpec();

}  // namespace methods
}  // namespace pldm
