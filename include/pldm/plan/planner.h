#pragma once
/// @file planner.h
/// Planning over a Dynamics (dynamics.h): a learned world model's latents, or a simulator's true states. The planner
/// batches every environment of an evaluation and every sample of a plan into one predict() call per horizon step.
/// Structure after nav2's MPPI (named stages, cost terms from a list, one parameter table) and mujoco_mpc (an
/// abstract Planner over a task-agnostic model that keeps its own timing).

#include "pldm/common/config.h"
#include "pldm/common/params.h"
#include "pldm/data/normalizer.h"
#include "pldm/plan/costs.h"
#include "pldm/plan/dynamics.h"
#include "pldm/plan/mppi_config.h"

#include <torch/torch.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace pldm
{
namespace plan
{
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

/// MPPI (the reference's math, docs/reference_implementation.md section 4.2) with cost terms from a list.
class MppiPlanner : public Planner
{
public:
  /// Plans through `dynamics`; `normalizer` maps its (normalised) actions to environment units.
  MppiPlanner(std::shared_ptr<Dynamics> dynamics, const data::Normalizer& normalizer, const MppiConfig& config);
  /// A world model's planner (WorldModelDynamics).
  MppiPlanner(model::WorldModel model, const data::Normalizer& normalizer, const MppiConfig& config);

  void reset(int num_envs) override;
  Plan plan(const torch::Tensor& z0, int horizon, int executed_steps = 1) override;
  void setGoal(const torch::Tensor& goal) override;
  void setAvoid(const torch::Tensor& avoid) override;
  const PlannerTiming& lastTiming() const override { return timing_; }

  /// Applies new settings from the next plan() on, keeping the warm starts, targets and random streams: nothing
  /// is rebuilt (a running controller's live knobs). A new seed takes effect at the next reset(). Throws
  /// std::invalid_argument naming a bad knob (the old settings stay).
  void configure(const MppiConfig& config);
  const MppiConfig& config() const { return cfg_; }
  const Dynamics& dynamics() const { return *dyn_; }
  /// The cost terms, in list order.
  const std::vector<std::unique_ptr<CostTerm>>& costs() const { return costs_; }
  /// The stored (unbounded, normalised) nominal sequences [N, H, A].
  const torch::Tensor& nominal() const { return nominal_; }
  /// The last plan()'s forecast of the avoid target at each chunk end [N, H / C, compared dims]; undefined where
  /// no avoid term has a pursuit_step (the target then stands still over the plan).
  const torch::Tensor& avoidForecast() const { return ctx_.avoid_path; }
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
  /// Open-loop rollout of member `k`: `z0` [N, state...], `actions` [T, N, A] (normalised, T a multiple of the
  /// action chunk) -> [T / c + 1, N, state...].
  torch::Tensor rollout(int k, const torch::Tensor& z0, const torch::Tensor& actions);

private:
  /// The sizes of one plan() call.
  struct Dims
  {
    int H = 0, N = 0, S = 0, A = 0, K = 0, C = 1;
    int64_t D = 0, Dc = 0;
  };
  void checkInputs(const torch::Tensor& z0, int horizon) const;
  Dims dimsFor(int horizon) const;
  torch::Tensor setTarget(const torch::Tensor& t, const char* what) const;
  void resizeNominal(int horizon, int executed_steps);
  /// Every sample's objective over the horizon for the (bounded, normalised) actions v [N, S, H, A]: [N, S].
  torch::Tensor rolloutCost(const torch::Tensor& z0, const torch::Tensor& v, const Dims& d);
  /// The MPPI weighted update of the nominal from the samples' costs [N, S] and applied noise [N, S, H, A].
  void updateNominal(torch::Tensor cost, const torch::Tensor& eps, const Dims& d);
  /// The nominal plan in both units, its predicted path and its goal cost.
  Plan nominalPlan(const torch::Tensor& z0, const Dims& d);
  /// [rows, state...]: a batch of `rows` states.
  std::vector<int64_t> batchShape(int64_t rows) const;
  /// Fills ctx_.avoid_path: the avoid target advanced as a pursuer toward the agent's current state (AvoidCost).
  void forecastAvoid(const torch::Tensor& z0, const Dims& d);

  std::shared_ptr<Dynamics> dyn_;
  MppiConfig cfg_;
  torch::Tensor action_mean_, action_std_;
  std::vector<std::unique_ptr<CostTerm>> costs_;
  const AvoidCost* pursuer_ = nullptr;  // the avoid term in costs_ that forecasts its target, if any
  CostContext ctx_;
  torch::Tensor avoid_state_;  // the whole avoid states [N, state...] (ctx_.avoid keeps the compared dims)
  torch::Tensor nominal_;
  int num_envs_ = 0;
  bool first_call_ = true;
  std::vector<torch::Generator> gens_;  // one random stream per environment, so batching never changes a result
  PlannerTiming timing_;
  int record_samples_ = 0;
};

}  // namespace plan
}  // namespace pldm
