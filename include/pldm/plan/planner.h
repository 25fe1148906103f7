#pragma once
/// @file planner.h
/// Planning in the learned latent space. A Planner sees only the world model and encoded observations (never
/// ground truth); it batches every environment of an evaluation and every sample of a plan into one predictor call
/// per horizon step. Structure after nav2's MPPI (optimizer, noise and critics kept apart, plain data between stages)
/// and mujoco_mpc (an abstract Planner that keeps its own timing).

#include "pldm/common/config.h"
#include "pldm/data/normalizer.h"
#include "pldm/model/world_model.h"

#include <torch/torch.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace pldm
{
namespace plan
{
/// What the cost terms may look at besides the rollouts.
struct CostContext
{
  torch::Tensor goal;   ///< [N, D] flat goal latents (undefined if no goal is set)
  torch::Tensor avoid;  ///< [N, D] flat latents to stay away from (undefined if none)
};

/// How a cost term's per-step values combine over the horizon.
enum class HorizonReduction
{
  kSum,  ///< sum over the steps (every paper cost)
  kMin   ///< the horizon length times the smallest step value (ours: "reach it at some step")
};

/// One weighted term of the planning objective (nav2 "critic"). A term is evaluated step by step on the predicted
/// latents and reduced over the horizon as it goes, so no [samples x horizon x latent] tensor is kept.
class CostTerm
{
public:
  virtual ~CostTerm() = default;
  virtual std::string name() const = 0;
  virtual HorizonReduction reduction() const { return HorizonReduction::kSum; }
  /// Cost increment of predicted step `t` (1..H) for every sample: `z` is [K, N, S, D] (ensemble member,
  /// environment, sample, flat latent); returns [N, S], before the weight is applied.
  virtual torch::Tensor stepCost(int t, const torch::Tensor& z, const CostContext& ctx) const = 0;
  /// Whether the term can be evaluated with this context (e.g. the goal term needs a goal).
  virtual bool active(const CostContext& ctx) const = 0;
  double weight = 1.0;
};

/// Reference goal cost: sum over steps t = 1..H of the per-dimension mean squared error to the goal latent
/// (averaged over ensemble members); with `l2`, the paper's un-squared L2 norm instead. With HorizonReduction::kMin,
/// H times the smallest step error instead of the sum: a sample is scored by how close it ever comes to the goal,
/// which is the maze's success test (any step within 0.5), so a detour around a wall is not charged for its way.
class GoalCost : public CostTerm
{
public:
  /// `saturation` s > 0 (ours) replaces each step's cost c by s (1 - exp(-c / s)): equal to c near the goal, flat
  /// at s far from it, so a sample is charged for how long it stays away rather than for how far (a distance that
  /// grows straight through walls then no longer pins the agent behind one).
  explicit GoalCost(bool l2 = false, HorizonReduction reduction = HorizonReduction::kSum, double saturation = 0.0)
    : l2_(l2), reduction_(reduction), saturation_(saturation)
  {
  }
  std::string name() const override { return "goal"; }
  HorizonReduction reduction() const override { return reduction_; }
  torch::Tensor stepCost(int t, const torch::Tensor& z, const CostContext& ctx) const override;
  bool active(const CostContext& ctx) const override { return ctx.goal.defined(); }

  /// The saturating transform of a per-step cost (identity when s <= 0).
  static torch::Tensor saturate(const torch::Tensor& c, double s)
  {
    return s > 0.0 ? s * (1.0 - torch::exp(-c / s)) : c;
  }

private:
  bool l2_;
  HorizonReduction reduction_;
  double saturation_;
};

/// Paper's ensemble-uncertainty cost: sum_t gamma^t sum_j Var_k(z_{k,t,j}) over the K predictors.
class UncertaintyCost : public CostTerm
{
public:
  explicit UncertaintyCost(double gamma) : gamma_(gamma) {}
  std::string name() const override { return "uncertainty"; }
  torch::Tensor stepCost(int t, const torch::Tensor& z, const CostContext& ctx) const override;
  bool active(const CostContext&) const override { return true; }

private:
  double gamma_;
};

/// Chase task: maximise the latent distance to a (moving) target, i.e. minus the squared-error goal cost.
class AvoidCost : public CostTerm
{
public:
  std::string name() const override { return "avoid"; }
  torch::Tensor stepCost(int t, const torch::Tensor& z, const CostContext& ctx) const override;
  bool active(const CostContext& ctx) const override { return ctx.avoid.defined(); }
};

/// Per-call timing, kept by the planner (mujoco_mpc style).
struct PlannerTiming
{
  double encode_ms = 0.0;   ///< filled by callers that encode through the planner
  double rollout_ms = 0.0;  ///< sampling and predictor rollouts
  double cost_ms = 0.0;     ///< cost terms
  double update_ms = 0.0;   ///< weights and nominal update
  double total_ms = 0.0;
};

/// A plan for every environment.
struct Plan
{
  /// [N, H, A] in environment units (un-normalised, bounded). H is the horizon rounded up to a whole number of
  /// the model's action chunks.
  torch::Tensor actions;
  torch::Tensor actions_normalized;  ///< [N, H, A] in model units
  /// [N, H / c + 1, D] the nominal plan's predicted latents (member 0), one per action chunk of c steps (c = 1: every
  /// step)
  torch::Tensor latents;
  torch::Tensor cost;                ///< [N] cost of the nominal plan's best sample
  /// [N, M, H, A] the first M sampled (bounded, normalised) action sequences of the last update; only defined
  /// after MppiPlanner::setRecordSamples(M > 0), for visualisation
  torch::Tensor sample_actions_normalized;
};

/// The planner interface.
class Planner
{
public:
  virtual ~Planner() = default;
  /// Forgets warm starts and sets the number of environments planned together.
  virtual void reset(int num_envs) = 0;
  /// Plans `horizon` steps from the latents `z0` [N, latent...] toward the goals set with setGoal.
  /// `executed_steps` is how many actions of the previous plan were executed since (for warm starts).
  virtual Plan plan(const torch::Tensor& z0, int horizon, int executed_steps = 1) = 0;
  /// Goal latents [N, latent...]; undefined clears the goal.
  virtual void setGoal(const torch::Tensor& goal) = 0;
  /// Latents to avoid [N, latent...] (chase task); undefined clears them.
  virtual void setAvoid(const torch::Tensor& avoid) = 0;
  virtual const PlannerTiming& lastTiming() const = 0;
  /// Seeds environment i's random stream with ids[i] (episode numbers), so that an episode's plans do not depend
  /// on which episodes share its batch. A planner without randomness ignores it.
  virtual void seedStreams(const std::vector<uint64_t>& ids) {}
  /// Keeps only the environments `envs` (indices into the current ones, in that order), with their warm starts
  /// and targets.
  virtual void retain(const std::vector<int64_t>& envs)
  {
    throw std::logic_error("this planner cannot drop environments from its batch");
  }
};

/// MPPI settings (`planner:`). Defaults are the paper's Two-Rooms values; the reference YAML uses 12 / 2000.
struct MppiConfig
{
  int num_samples = 500;
  double noise_sigma = 5.0;       ///< a VARIANCE (std = sqrt), in normalised action units, as in the reference
  double lambda = 0.005;          ///< temperature
  /// AR(1) correlation of the sampling noise across horizon steps, eps_t = rho eps_{t-1} + sqrt(1 - rho^2) w_t,
  /// which keeps each step's variance at noise_sigma. 0 = the reference's white noise. Correlated samples travel
  /// further (a random walk of H steps spreads ~sqrt(H) steps, a correlated one up to H), which a cost that is
  /// flat far from the goal needs.
  double noise_correlation = 0.0;
  int iterations = 1;             ///< MPPI updates per call (reference: exactly one)
  int max_horizon = 96;
  double min_step = 0.0;          ///< action-norm bounds, in normalised action units
  double max_step = 2.45;
  int init_random_rows = 15;      ///< reference: the initial nominal's first 15 rows ~ N(0, Sigma), the rest 0
  /// reference: keep the nominal between calls and shift it only when the horizon shrinks (the no-shift quirk);
  /// shift: drop the executed step every call; none: start from zeros every call
  std::string warm_start = "reference";
  bool goal_l2 = false;           ///< paper's un-squared L2 goal cost instead of the reference's squared error
  /// sum: the goal cost summed over the horizon (reference and paper); min: the horizon times its smallest step
  /// (ours, for the maze's reach-at-any-step task)
  std::string goal_reduction = "sum";
  /// ours: > 0 saturates each step's goal cost c as s (1 - exp(-c / s)), in the cost's own units (the per-dim mean
  /// squared latent error, or the L2 norm with goal_l2); 0 = off (reference and paper)
  double goal_saturation = 0.0;
  double goal_weight = 1.0;
  double uncertainty_weight = 0.0;  ///< beta (paper: 1e-4 Two-Rooms, 1 Ant); 0 = off
  double uncertainty_gamma = 0.9;
  double avoid_weight = 1.0;
  uint64_t seed = 0;

  static MppiConfig fromConfig(const ConfigNode& node);
  nlohmann::json toJson() const;
};

/// MPPI in latent space with pluggable cost terms.
class MppiPlanner : public Planner
{
public:
  MppiPlanner(model::WorldModel model, const data::Normalizer& normalizer, const MppiConfig& config);

  void reset(int num_envs) override;
  Plan plan(const torch::Tensor& z0, int horizon, int executed_steps = 1) override;
  void setGoal(const torch::Tensor& goal) override;
  void setAvoid(const torch::Tensor& avoid) override;
  const PlannerTiming& lastTiming() const override { return timing_; }

  const MppiConfig& config() const { return cfg_; }
  /// The stored (unbounded, normalised) nominal sequences [N, H, A].
  const torch::Tensor& nominal() const { return nominal_; }
  /// Seeds environment i's random stream with (seed, ids[i]); reset() uses ids 0..N-1. An evaluation passes
  /// episode numbers, so that an episode's plans do not depend on which episodes share its batch.
  void seedStreams(const std::vector<uint64_t>& ids) override;
  /// Keeps only the environments `envs` (indices into the current ones, in that order), with their warm starts
  /// and goals; an evaluation drops episodes whose outcome is decided.
  void retain(const std::vector<int64_t>& envs) override;
  /// Sampling noise [N, s, h, A] (one slice per environment, from its stream): N(0, noise_sigma) per step,
  /// AR(1)-correlated over h with noise_correlation.
  torch::Tensor sampleNoise(int s, int h);
  /// Norm-clamps every action of [..., A] into [min_step, max_step] (direction kept).
  torch::Tensor bound(const torch::Tensor& a) const;
  /// Keeps the first `m` sampled action sequences of every plan in Plan::sample_actions_normalized (0 = none).
  void setRecordSamples(int m) { record_samples_ = m < 0 ? 0 : m; }

private:
  void resizeNominal(int horizon, int executed_steps);

  model::WorldModel model_;
  MppiConfig cfg_;
  torch::Tensor action_mean_, action_std_;
  std::vector<std::unique_ptr<CostTerm>> costs_;
  CostContext ctx_;
  torch::Tensor nominal_;
  int num_envs_ = 0;
  bool first_call_ = true;
  std::vector<torch::Generator> gens_;  // one random stream per environment, so batching never changes a result
  PlannerTiming timing_;
  int record_samples_ = 0;
};

}  // namespace plan
}  // namespace pldm
