// The scripted floors `zero` and `random` (scripted.h).

#include "pldm/methods/scripted/scripted.h"

#include "pldm/agent/agent.h"
#include "pldm/common/rng.h"
#include "pldm/methods/registry.h"

#include <limits>

namespace pldm
{
namespace methods
{
const Params<RandomAgentConfig>& RandomAgentConfig::params()
{
  using C = RandomAgentConfig;
  static const auto table =
      Params<C>()
          .add("max_norm", &C::max_norm, 1.84, 0.0, 1e6,
               "env units; each action has a uniform direction and a norm uniform in [0, max_norm] (1.84 px: the "
               "Two-Rooms planner's action bound)")
          .add("seed", &C::seed, 0, 0, std::numeric_limits<int64_t>::max(),
               "with the episode index, seeds each episode's actions");
  return table;
}

namespace
{
/// Actions that ignore goals and observations; `zero` stands still, `random` draws.
class ScriptedAgent : public agent::Agent
{
public:
  ScriptedAgent(std::string name, int action_dim, double max_norm, uint64_t seed)
    : name_(std::move(name)), action_dim_(action_dim), max_norm_(max_norm), seed_(seed)
  {
    if (action_dim_ < 1)
      throw std::invalid_argument(name_ + ": the tasks' action dimension is unknown");
  }
  std::string method() const override { return name_; }
  void reset(const std::vector<uint64_t>& episode_ids) override
  {
    rngs_.clear();
    for (auto id : episode_ids)
      rngs_.push_back(Rng::derive(seed_, id));
  }
  void setGoals(const agent::ObservationBatch&) override {}
  void setAvoidTargets(const agent::ObservationBatch&) override {}
  bool needsObservation(int) const override { return false; }
  env::BatchMatrix act(const agent::ObservationBatch&, int, int) override
  {
    env::BatchMatrix a = env::BatchMatrix::Zero(static_cast<int>(rngs_.size()), action_dim_);
    if (max_norm_ > 0.0)
      for (size_t i = 0; i < rngs_.size(); ++i)
        a.row(static_cast<int>(i)) = draw(rngs_[i]);
    timing_ = agent::ActTiming();
    return a;
  }
  void retain(const std::vector<int64_t>& rows) override
  {
    std::vector<Rng> kept;
    for (auto r : rows)
      kept.push_back(rngs_.at(static_cast<size_t>(r)));
    rngs_ = std::move(kept);
  }
  const agent::ActTiming& lastTiming() const override { return timing_; }
  nlohmann::json describe() const override
  {
    return {{"method", name_}, {name_, {{"max_norm", max_norm_}, {"seed", seed_}}}};
  }

private:
  /// A uniform direction (a normalised Gaussian vector), then a uniform norm; one draw per statement.
  Eigen::RowVectorXd draw(Rng& rng) const
  {
    Eigen::RowVectorXd v(action_dim_);
    for (int j = 0; j < action_dim_; ++j)
      v(j) = rng.normal();
    const double n = v.norm();
    const double r = rng.uniform(0.0, max_norm_);
    return n > 0.0 ? Eigen::RowVectorXd(v * (r / n)) : Eigen::RowVectorXd::Zero(action_dim_);
  }

  std::string name_;
  int action_dim_;
  double max_norm_;
  uint64_t seed_;
  std::vector<Rng> rngs_;
  agent::ActTiming timing_;
};
}  // namespace

void registerScripted()
{
  MethodEntry zero;
  zero.name = "zero";
  zero.summary = "no action: the agent stands still (the paper's chase floor; no checkpoint)";
  zero.needs_checkpoint = false;
  zero.make_agent = [](const AgentRequest& r) { return std::make_unique<ScriptedAgent>("zero", r.action_dim, 0.0, 0); };
  registry().add(zero);

  MethodEntry random;
  random.name = "random";
  random.summary = "a random action each step, of uniform direction and norm (the paper's chase floor; no checkpoint)";
  random.needs_checkpoint = false;
  random.resolve_eval = [](const ConfigNode& root) {
    return nlohmann::json{{"random", RandomAgentConfig::params().toJson(
                                         RandomAgentConfig::params().make(root.child("random")))}};
  };
  random.make_agent = [](const AgentRequest& r) {
    const auto c = RandomAgentConfig::params().make(r.config->child("random"));
    return std::make_unique<ScriptedAgent>("random", r.action_dim, c.max_norm, c.seed);
  };
  registry().add(random);
}

}  // namespace methods
}  // namespace pldm
