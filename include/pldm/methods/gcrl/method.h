#pragma once
/// @file method.h
/// The seam every goal-conditioned baseline (GCBC, GCIQL, HIQL, CRL, HILP) plugs into. A method is its networks and
/// losses (a GcMethod) and a settings table; the shared learner draws OGBench-style goal-conditioned batches from
/// the environment's frames, routes each loss to its own parameters and steps one Adam; the shared agent acts with
/// the method's mean action. One registerGcMethod call per method (src/builtins.cpp) makes it trainable by pldm_train,
/// evaluable by pldm_eval and runnable by pldm_controller.

#include "pldm/common/config.h"
#include "pldm/common/params.h"
#include "pldm/common/rng.h"
#include "pldm/methods/gcrl/goal_sampler.h"
#include "pldm/methods/gcrl/networks.h"
#include "pldm/train/learner.h"

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace pldm
{
namespace methods
{
/// The knobs every goal-conditioned method shares, with OGBench's defaults (impls/agents/*.py). Each method nests
/// the ones it reads into its own table, with its own defaults where OGBench's differ.
struct GcCommonConfig
{
  GcCommonConfig() { params().defaults(*this); }
  std::string encoder;  ///< impala_small, fast_cnn or none
  int encoder_dim;      ///< fast_cnn's feature width
  int fast_channels;    ///< fast_cnn's convolution width
  int hidden;           ///< MLP width
  int depth;            ///< MLP hidden layers
  double discount;
  double tau;           ///< target-network EMA rate
  bool const_std;       ///< actors: std 1 (BC = MSE); else a learnt log-std
  double value_p_curgoal, value_p_trajgoal, value_p_randomgoal;
  bool value_geom_sample;
  double actor_p_curgoal, actor_p_trajgoal, actor_p_randomgoal;
  bool actor_geom_sample;

  GoalMix valueGoals() const { return {value_p_curgoal, value_p_trajgoal, value_p_randomgoal, value_geom_sample}; }
  GoalMix actorGoals() const { return {actor_p_curgoal, actor_p_trajgoal, actor_p_randomgoal, actor_geom_sample}; }
  static const Params<GcCommonConfig>& params();
};

/// What the networks are built for (from the training data; stored in checkpoints so an agent rebuilds them).
struct GcShapes
{
  int channels = 0;    ///< image channels of one observation (0: state-only)
  int image_size = 0;
  int vec_dim = 0;     ///< proprioception (or the state) per observation
  int action_dim = 2;
  nlohmann::json toJson() const;
  static GcShapes fromJson(const nlohmann::json& j);
};

/// The encoder options of a network reading `n_obs` early-fused observations.
EncoderOptions encoderOptions(const GcCommonConfig& c, const GcShapes& s, int n_obs);
/// A hidden-layer MLP of the config's width and depth to `out`.
MlpOptions mlpOptions(const GcCommonConfig& c, int64_t out, bool layer_norm);

/// One goal-conditioned training batch, drawn lazily: B current states with successors, and whatever goals and
/// frames the method asks for, all from one Rng (a batch is a function of the run seed and the step).
///
/// Data-parallel shard `shard_index` of `shard_count` draws the whole batch's states and goals (index arithmetic,
/// so every rank draws the same global batch) and keeps its contiguous share of them: the ranks' shards together are
/// the one-process batch. Draws a method makes itself through rng() come from a per-rank stream instead, so ranks
/// do not repeat each other's draws; with one shard, rng() is the batch's one stream, as always.
class GcBatch
{
public:
  GcBatch(const GoalSampler& sampler, train::FrameSource& frames, uint64_t seed, int batch,
          const torch::Tensor& action_scale, const torch::Device& device, bool channels_last, int shard_index = 0,
          int shard_count = 1);
  /// This shard's sample count.
  int size() const { return static_cast<int>(hi_ - lo_); }
  /// This shard's states.
  const std::vector<int64_t>& states() const { return local_states_; }
  /// Each state's successor row.
  std::vector<int64_t> next() const;
  /// One goal row per state from `mix` (drawn for the whole batch, this shard's returned).
  std::vector<int64_t> goals(const GoalMix& mix, double discount);
  /// min(state + k, its trajectory's last row), per state.
  std::vector<int64_t> ahead(int64_t k) const;
  /// The frames of `rows`, on the device.
  Frames frames(const std::vector<int64_t>& rows);
  /// The states' actions in model units ([B, A], the environment's divided by the action scale).
  torch::Tensor actions();
  /// 1 where goals[i] == states[i], else 0 ([B] float on the device).
  torch::Tensor success(const std::vector<int64_t>& goals) const;
  Rng& rng() { return sharded() ? rank_rng_ : rng_; }
  const GoalSampler& sampler() const { return sampler_; }
  const torch::Device& device() const { return device_; }

private:
  const GoalSampler& sampler_;
  train::FrameSource& source_;
  bool sharded() const { return static_cast<size_t>(hi_ - lo_) != states_.size(); }
  std::vector<int64_t> shard(std::vector<int64_t> all) const;

  Rng rng_, rank_rng_;
  std::vector<int64_t> states_, local_states_;  // the whole batch's, this shard's
  int64_t lo_ = 0, hi_ = 0;
  torch::Tensor action_scale_;
  torch::Device device_;
  bool channels_last_;
};

/// One loss term, trained into `params` only (OGBench computes each loss with the other modules' parameters held
/// fixed); a term with no params is only logged.
struct GcLoss
{
  std::string name;
  torch::Tensor value;
  std::vector<torch::Tensor> params;
};

/// A method's networks (registered as submodules, targets included) and its losses and policy.
class GcMethod : public torch::nn::Module
{
public:
  /// This step's loss terms (the learner adds "total", their sum over trained terms).
  virtual std::vector<GcLoss> losses(GcBatch& batch) = 0;
  /// After each optimiser step (target networks' EMA).
  virtual void afterStep() {}
  /// The policy's actions for observations and goals, [n, A] model units (the agent clips them to [-1, 1]). The
  /// goal-reaching policy of the method (HIQL: through a subgoal; HILP: through a skill), re-derived every step.
  virtual torch::Tensor act(const Frames& obs, const Frames& goals) = 0;
  /// Whether actAway() works: a goal-conditioned policy only reaches goals (the default); HILP's skills can point
  /// away from a state.
  virtual bool canAvoid() const { return false; }
  /// The policy's actions for keeping away from `targets` (the chase), [n, A] model units (when canAvoid()).
  virtual torch::Tensor actAway(const Frames& obs, const Frames& targets) { return {}; }
  /// The parameters Adam trains (every network but the targets).
  virtual std::vector<torch::Tensor> trainable() = 0;
};

/// A goal-conditioned method's registration.
struct GcMethodSpec
{
  std::string name;     ///< the `method:` value, and the name of its config section
  std::string summary;
  /// Reads the method's section of a training config (its Params table: shared knobs nested, and its own), with
  /// its checks, as {knob: value}.
  std::function<nlohmann::json(const ConfigNode& section)> read;
  /// The method's networks for its resolved section and the data's shapes (torch's RNG seeded by the caller).
  std::function<std::shared_ptr<GcMethod>(const nlohmann::json& settings, const GcShapes& shapes)> make;
};

/// Adds the method to the method registry: trainable, evaluable and runnable as an agent.
void registerGcMethod(const GcMethodSpec& spec);

/// Fails, naming the section's knob, if a goal mix of `c` does not sum to 1.
void checkGoalMixes(const GcCommonConfig& c, const ConfigNode& section);

/// The groups of shared knobs a method's table takes from GcCommonConfig's: the networks' sizes (encoder,
/// encoder_dim, fast_channels, hidden, depth) and the value and actor goal mixes (<value|actor>_p_curgoal,
/// _p_trajgoal, _p_randomgoal, _geom_sample).
const std::vector<std::string>& gcNetworkKnobs();
const std::vector<std::string>& gcValueGoalKnobs();
const std::vector<std::string>& gcActorGoalKnobs();
/// Every shared knob (for a method that reads them all: GCIQL, HIQL).
const std::vector<std::string>& gcAllKnobs();

/// A method's table, opened with the shared knobs of `groups` in order (`C::gc` is its GcCommonConfig), each under
/// its name, doc and range, with the method's own default where `defaults` names one; the method adds its own knobs.
template <class C>
Params<C> gcParams(const std::vector<std::vector<std::string>>& groups,
                   const std::map<std::string, ParamValue>& defaults = {})
{
  Params<C> table;
  for (const auto& names : groups)
    for (const auto& n : names)
    {
      const auto it = defaults.find(n);
      table.nest(&C::gc, GcCommonConfig::params(), n,
                 it == defaults.end() ? std::optional<ParamValue>() : std::optional<ParamValue>(it->second));
    }
  return table;
}

/// A method's registration from its settings struct `C` (a `static const Params<C>& params()` with a GcCommonConfig
/// `gc`) and its networks `M` (a GcMethod built from a C and the shapes): `read` validates a section (its table, then
/// the goal mixes), `make` reads the resolved settings back and builds an M.
template <class C, class M>
GcMethodSpec gcMethodSpec(const std::string& name, const std::string& summary)
{
  GcMethodSpec s;
  s.name = name;
  s.summary = summary;
  s.read = [](const ConfigNode& node) {
    const C c = C::params().make(node);
    checkGoalMixes(c.gc, node);
    return C::params().toJson(c);
  };
  s.make = [name](const nlohmann::json& settings, const GcShapes& shapes) -> std::shared_ptr<GcMethod> {
    return std::make_shared<M>(C::params().makeJson(settings, name + " settings"), shapes);
  };
  return s;
}

}  // namespace methods
}  // namespace pldm
