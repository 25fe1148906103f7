#include "pldm/plan/costs.h"

#include <fmt/format.h>

#include <cmath>

namespace pldm
{
namespace plan
{
namespace
{
/// A term's resolved settings with its type in front.
template <class S>
nlohmann::json withType(const std::string& type, const S& s)
{
  nlohmann::json j = {{"type", type}};
  j.update(S::params().toJson(s));
  return j;
}

template <class S>
S readSettings(const ConfigNode& entry)
{
  S s;
  S::params().read(entry, s);
  return s;
}
}  // namespace

const Params<GoalCostSettings>& GoalCostSettings::params()
{
  static const auto table =
      Params<GoalCostSettings>()
          .add("weight", &GoalCostSettings::weight, 1.0, 0.0, 1e6, "weight of the term")
          .live()
          .add("l2", &GoalCostSettings::l2, false,
               "the paper's un-squared L2 norm per step instead of the reference's per-dimension mean squared error")
          .add("reduction", &GoalCostSettings::reduction, "sum", {"sum", "min"},
               "sum: the per-step costs summed over the horizon (reference and paper); min: the horizon times the "
               "smallest step (ours, for the maze's reach-at-any-step task)")
          .add("saturation", &GoalCostSettings::saturation, 0.0, 0.0, 1e6,
               "ours: > 0 saturates each step's cost c as s (1 - exp(-c / s)), in the cost's own units; 0 = off");
  return table;
}

GoalCost::GoalCost(const GoalCostSettings& s)
  : s_(s), reduction_(s.reduction == "min" ? HorizonReduction::kMin : HorizonReduction::kSum)
{
  setWeight(s.weight);
}

torch::Tensor GoalCost::error(const torch::Tensor& diff) const
{
  return saturate(s_.l2 ? diff.pow(2).sum(-1).sqrt() : diff.pow(2).mean(-1), s_.saturation);
}

torch::Tensor GoalCost::stepCost(int, const torch::Tensor& z, const CostContext& ctx) const
{
  return error(z - ctx.goal.unsqueeze(0).unsqueeze(2)).mean(0);  // [K, N, S, D] -> [N, S]
}

torch::Tensor GoalCost::pathCost(const torch::Tensor& z, const torch::Tensor& goal, int chunk) const
{
  const auto err = error(z - goal.unsqueeze(1));  // [N, T]
  return reduction_ == HorizonReduction::kMin ? (z.size(1) * chunk) * std::get<0>(err.min(1)) : chunk * err.sum(1);
}

nlohmann::json GoalCost::toJson() const
{
  auto s = s_;
  s.weight = weight();
  return withType(type(), s);
}

const Params<UncertaintyCostSettings>& UncertaintyCostSettings::params()
{
  static const auto table = Params<UncertaintyCostSettings>()
                                .add("weight", &UncertaintyCostSettings::weight, 1.0, 0.0, 1e6,
                                     "beta, the weight of the term (paper: 1e-4 Two-Rooms, 1 Ant)")
                                .live()
                                .add("gamma", &UncertaintyCostSettings::gamma, 0.9, 0.0, 1.0,
                                     "per-step discount of the ensemble variance");
  return table;
}

UncertaintyCost::UncertaintyCost(const UncertaintyCostSettings& s) : gamma_(s.gamma)
{
  setWeight(s.weight);
}

torch::Tensor UncertaintyCost::stepCost(int t, const torch::Tensor& z, const CostContext&) const
{
  if (z.size(0) < 2)
    return torch::zeros({z.size(1), z.size(2)}, z.options());
  // Two passes by hand: torch's var over the leading (member) dim takes a slow generic reduction on CPU, which
  // more than doubled a K = 5 re-plan (209 -> 474 ms, docs/envs/point_maze.md); this costs ~K elementwise passes.
  const auto centred = z - z.mean(0, /*keepdim=*/true);
  return std::pow(gamma_, t) * centred.pow(2).mean(0).sum(-1);
}

nlohmann::json UncertaintyCost::toJson() const
{
  UncertaintyCostSettings s;
  s.weight = weight();
  s.gamma = gamma_;
  return withType(type(), s);
}

const Params<AvoidCostSettings>& AvoidCostSettings::params()
{
  static const auto table =
      Params<AvoidCostSettings>()
          .add("weight", &AvoidCostSettings::weight, 1.0, 0.0, 1e6, "weight of the term")
          .live()
          .add("reduction", &AvoidCostSettings::reduction, "sum", {"sum", "last"},
               "sum: minus the per-step squared distances summed over the horizon (the paper's inverted goal "
               "cost); last: minus the horizon times the last step's (only where the plan ends counts)")
          .add("saturation", &AvoidCostSettings::saturation, 0.0, 0.0, 1e6,
               "ours: > 0 saturates each step's distance c as s (1 - exp(-c / s)): closeness is charged as before, "
               "but beyond ~s every place is as good, so the agent is not drawn into the farthest corner; 0 = off")
          .add("pursuit_step", &AvoidCostSettings::pursuit_step, 0.0, 0.0, 1e3,
               "ours: > 0 forecasts the target over the plan as a pursuer that steps this far (environment action "
               "units, px in Two-Rooms) toward the agent's current state each step, moved by the model's own "
               "dynamics; 0 = the target stands still over the plan (the paper's). Planar (2-d) actions only")
          .add("pursuit_directions", &AvoidCostSettings::pursuit_directions, 16, 3, 360,
               "headings the pursuer forecast tries each step, evenly spaced on the circle");
  return table;
}

AvoidCost::AvoidCost(const AvoidCostSettings& s)
  : reduction_(s.reduction == "last" ? HorizonReduction::kLast : HorizonReduction::kSum)
  , saturation_(s.saturation)
  , pursuit_step_(s.pursuit_step)
  , pursuit_directions_(s.pursuit_directions)
{
  setWeight(s.weight);
}

torch::Tensor AvoidCost::stepCost(int t, const torch::Tensor& z, const CostContext& ctx) const
{
  // The target where the forecast puts it at this step, else where it is now.
  const auto target = ctx.avoid_path.defined() ? ctx.avoid_path.select(1, t / ctx.chunk - 1) : ctx.avoid;
  return -GoalCost::saturate((z - target.unsqueeze(0).unsqueeze(2)).pow(2).mean(-1), saturation_).mean(0);
}

nlohmann::json AvoidCost::toJson() const
{
  AvoidCostSettings s;
  s.weight = weight();
  s.reduction = reduction_ == HorizonReduction::kLast ? "last" : "sum";
  s.saturation = saturation_;
  s.pursuit_step = pursuit_step_;
  s.pursuit_directions = pursuit_directions_;
  return withType(type(), s);
}

CostRegistry& costRegistry()
{
  static CostRegistry* registry = [] {
    auto* r = new CostRegistry("cost term");
    r->add({"goal", "distance of the predicted states to the goal state",
            [](const ConfigNode& e) { return std::make_unique<GoalCost>(readSettings<GoalCostSettings>(e)); }});
    r->add({"uncertainty", "disagreement of the ensemble's predictions",
            [](const ConfigNode& e) {
              return std::make_unique<UncertaintyCost>(readSettings<UncertaintyCostSettings>(e));
            }});
    r->add({"avoid", "closeness of the predicted states to a target to stay away from",
            [](const ConfigNode& e) { return std::make_unique<AvoidCost>(readSettings<AvoidCostSettings>(e)); }});
    return r;
  }();
  return *registry;
}

std::unique_ptr<CostTerm> makeCost(const ConfigNode& entry)
{
  if (!entry.has("type"))
    entry.fail("type", "is missing: name a cost term (" + costRegistry().listing() + ")");
  const std::string type = entry.getString("type", "");
  const CostEntry* e = costRegistry().find(type);
  if (!e)
    entry.fail("type", fmt::format("= `{}` is not a cost term (registered: {})", type, costRegistry().listing()));
  return e->make(entry);
}

std::vector<std::unique_ptr<CostTerm>> makeCosts(const std::vector<nlohmann::json>& entries)
{
  std::vector<std::unique_ptr<CostTerm>> out;
  for (size_t i = 0; i < entries.size(); ++i)
  {
    const auto node = ConfigNode::loadString(entries[i].dump(), fmt::format("planner.costs[{}]", i));
    out.push_back(makeCost(node));
    node.checkNoUnknownKeys();
  }
  return out;
}

std::vector<nlohmann::json> defaultCosts()
{
  return {GoalCost().toJson(), AvoidCost().toJson()};
}

}  // namespace plan
}  // namespace pldm
