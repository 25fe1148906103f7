#pragma once
/// @file costs.h
/// The planning objective as a list of cost terms (nav2's critics): `planner.costs` is a YAML list such as
/// `[{type: goal, weight: 1}, {type: uncertainty, weight: 1.0e-4, gamma: 0.9}, {type: avoid}]`, and the cost
/// registry makes each entry's term from its own validated parameters. Adding a term: a CostTerm subclass, a
/// Params table for its settings and one costRegistry().add line (docs/architecture.md).

#include "pldm/common/config.h"
#include "pldm/common/params.h"
#include "pldm/common/registry.h"

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace pldm
{
namespace plan
{
/// What the cost terms may look at besides the rollouts.
struct CostContext
{
  torch::Tensor goal;   ///< [N, D] flat goal states (undefined if no goal is set)
  torch::Tensor avoid;  ///< [N, D] flat states to stay away from (undefined if none)
  /// [N, H / C, D] the avoid target's forecast at each chunk end of the plan (undefined: it stands still at
  /// `avoid`); the planner fills it for an avoid term with a pursuit_step (AvoidCost::pursuitStep).
  torch::Tensor avoid_path;
  int chunk = 1;  ///< the actions per predicted state (a step t's state is chunk end t / chunk)
};

/// How a cost term's per-step values combine over the horizon.
enum class HorizonReduction
{
  kSum,  ///< sum over the steps (every paper cost)
  kMin,  ///< the horizon length times the smallest step value (ours: "reach it at some step")
  kLast  ///< the horizon length times the last step value (ours: "be away from it where the plan ends")
};

/// The running value of a kMin or kLast term over the horizon: its smallest, or its latest, step value.
class HeldStepCost
{
public:
  explicit HeldStepCost(HorizonReduction r) : reduction_(r) {}
  void add(const torch::Tensor& step_value)
  {
    held_ = reduction_ == HorizonReduction::kMin && held_.defined() ? torch::minimum(held_, step_value) : step_value;
  }
  bool defined() const { return held_.defined(); }
  /// The term's cost over a horizon of `horizon` steps: the held value counted for each of them.
  torch::Tensor result(int horizon) const { return horizon * held_; }

private:
  HorizonReduction reduction_;
  torch::Tensor held_;
};

/// One weighted term of the planning objective (a nav2 "critic"). A term is evaluated step by step on the
/// predicted states and reduced over the horizon as it goes, so no [samples x horizon x state] tensor is kept.
class CostTerm
{
public:
  virtual ~CostTerm() = default;
  /// The registry type ("goal", ...).
  virtual std::string type() const = 0;
  virtual HorizonReduction reduction() const { return HorizonReduction::kSum; }
  /// Cost increment of predicted step `t` (1..H) for every sample: `z` is [K, N, S, D] (ensemble member,
  /// environment, sample, flat state); returns [N, S], before the weight is applied.
  virtual torch::Tensor stepCost(int t, const torch::Tensor& z, const CostContext& ctx) const = 0;
  /// Whether the term can be evaluated with this context (the goal term needs a goal).
  virtual bool active(const CostContext& ctx) const = 0;
  /// Whether the term is a task objective (a goal or a target to avoid) rather than a regulariser: planning
  /// needs at least one active objective.
  virtual bool objective() const { return true; }
  /// The term's resolved settings, `type` and `weight` included (a valid `costs` entry).
  virtual nlohmann::json toJson() const = 0;

  double weight() const { return weight_; }
  void setWeight(double w) { weight_ = w; }

private:
  double weight_ = 1.0;
};

/// Settings of the goal term.
struct GoalCostSettings
{
  GoalCostSettings() { params().defaults(*this); }
  double weight;
  bool l2;
  std::string reduction;
  double saturation;
  static const Params<GoalCostSettings>& params();
};

/// Reference goal cost: sum over steps t = 1..H of the per-dimension mean squared error to the goal state
/// (averaged over ensemble members); with `l2`, the paper's un-squared L2 norm instead. With reduction `min`,
/// H times the smallest step error instead of the sum: a sample is scored by how close it ever comes to the goal,
/// which is the maze's success test (any step within 0.5), so a detour around a wall is not charged for its way.
/// `saturation` s > 0 (ours) replaces each step's cost c by s (1 - exp(-c / s)): equal to c near the goal, flat at
/// s far from it, so a sample is charged for how long it stays away rather than for how far (a distance that grows
/// straight through walls then no longer pins the agent behind one).
class GoalCost : public CostTerm
{
public:
  explicit GoalCost(const GoalCostSettings& s = {});
  std::string type() const override { return "goal"; }
  HorizonReduction reduction() const override { return reduction_; }
  torch::Tensor stepCost(int t, const torch::Tensor& z, const CostContext& ctx) const override;
  bool active(const CostContext& ctx) const override { return ctx.goal.defined(); }
  nlohmann::json toJson() const override;

  /// The unweighted goal cost of whole paths `z` [N, T, D] (T predicted steps, each standing for `chunk` steps),
  /// reduced as planning reduces it: [N].
  torch::Tensor pathCost(const torch::Tensor& z, const torch::Tensor& goal, int chunk) const;
  /// The saturating transform of a per-step cost (identity when s <= 0).
  static torch::Tensor saturate(const torch::Tensor& c, double s)
  {
    return s > 0.0 ? s * (1.0 - torch::exp(-c / s)) : c;
  }

private:
  torch::Tensor error(const torch::Tensor& diff) const;
  GoalCostSettings s_;
  HorizonReduction reduction_;
};

struct UncertaintyCostSettings
{
  UncertaintyCostSettings() { params().defaults(*this); }
  double weight;
  double gamma;
  static const Params<UncertaintyCostSettings>& params();
};

/// The paper's ensemble-uncertainty cost: sum_t gamma^t sum_j Var_k(z_{k,t,j}) over the K predictors (zero for
/// one predictor).
class UncertaintyCost : public CostTerm
{
public:
  explicit UncertaintyCost(const UncertaintyCostSettings& s = {});
  std::string type() const override { return "uncertainty"; }
  torch::Tensor stepCost(int t, const torch::Tensor& z, const CostContext& ctx) const override;
  bool active(const CostContext&) const override { return true; }
  bool objective() const override { return false; }
  nlohmann::json toJson() const override;

private:
  double gamma_;
};

struct AvoidCostSettings
{
  AvoidCostSettings() { params().defaults(*this); }
  double weight;
  std::string reduction;
  double saturation;
  double pursuit_step;
  int pursuit_directions;
  static const Params<AvoidCostSettings>& params();
};

/// Chase task: maximise the state distance to a (moving) target, i.e. minus the squared-error goal cost, optionally
/// saturated as the goal cost's `saturation` (ours).
class AvoidCost : public CostTerm
{
public:
  explicit AvoidCost(const AvoidCostSettings& s = {});
  std::string type() const override { return "avoid"; }
  HorizonReduction reduction() const override { return reduction_; }
  torch::Tensor stepCost(int t, const torch::Tensor& z, const CostContext& ctx) const override;
  bool active(const CostContext& ctx) const override { return ctx.avoid.defined(); }
  nlohmann::json toJson() const override;
  /// The pursuer's assumed step in the environment's action units (0: the target stands still, the paper's).
  double pursuitStep() const { return pursuit_step_; }
  /// The headings the forecast tries at each step (evenly spaced on the circle).
  int pursuitDirections() const { return pursuit_directions_; }

private:
  HorizonReduction reduction_;
  double saturation_;
  double pursuit_step_;
  int pursuit_directions_;
};

/// A registered cost term type.
struct CostEntry
{
  std::string name;     ///< the `type` of a `costs` entry
  std::string summary;  ///< one line for listings
  /// The term from its entry (`type` already read); unknown keys are left to the caller's check.
  std::function<std::unique_ptr<CostTerm>(const ConfigNode& entry)> make;
};

using CostRegistry = Registry<CostEntry>;
/// The process-wide cost registry, holding goal, uncertainty and avoid from the start.
CostRegistry& costRegistry();

/// The term of one `costs` entry (a mapping with `type` and that type's settings).
std::unique_ptr<CostTerm> makeCost(const ConfigNode& entry);
/// The terms of resolved `costs` entries (CostTerm::toJson form).
std::vector<std::unique_ptr<CostTerm>> makeCosts(const std::vector<nlohmann::json>& entries);
/// defaultCosts() is declared in mppi_config.h.

}  // namespace plan
}  // namespace pldm
