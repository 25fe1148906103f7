#pragma once
/// @file mpc_agent.h
/// Receding-horizon control as an agent: every `replan_every` agent steps the observations become planner states
/// (a StateEncoder: a world model's encoder, or a simulator's true state) and the planner plans toward the goals;
/// in between the plan is executed blind. PLDM (methods/pldm/pldm_agent.h) and the true-simulator oracle are both
/// MpcAgents; they differ only in their encoder and the planner's dynamics.

#include "pldm/agent/agent.h"
#include "pldm/plan/planner.h"

#include <torch/torch.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace pldm
{
namespace plan
{
/// Observations to the planner's states, and the hooks of an encoder that keeps per-episode state.
class StateEncoder
{
public:
  virtual ~StateEncoder() = default;
  /// [n, state...] for a batch of observations (goal observations included).
  virtual torch::Tensor encode(const env::ObservationBatch& obs) = 0;
  /// Goal states [n, state...] from goal observations (by default their encodings).
  virtual torch::Tensor encodeGoals(const env::ObservationBatch& goals) { return encode(goals); }
  virtual void reset(const std::vector<uint64_t>& episode_ids) {}
  virtual void retain(const std::vector<int64_t>& rows) {}
  /// Environment positions of planned states `states` [n, T, D] (empty: the encoder cannot tell).
  virtual std::vector<std::vector<std::array<float, 2>>> positions(const torch::Tensor& states) const { return {}; }
};

struct MpcAgentOptions
{
  int replan_every = 1;  ///< agent steps between re-plans
  int max_horizon = 0;   ///< > 0 caps the planning horizon (the planner caps it at its own max_horizon anyway)
  nlohmann::json describe = nlohmann::json::object();  ///< the method's settings, for reports
};

class MpcAgent : public agent::Agent
{
public:
  MpcAgent(std::string method, std::shared_ptr<StateEncoder> encoder, std::shared_ptr<Planner> planner,
           const MpcAgentOptions& options);

  std::string method() const override { return method_; }
  void reset(const std::vector<uint64_t>& episode_ids) override;
  void setGoals(const agent::ObservationBatch& goals) override;
  /// Plans away from the targets' states (the planner's avoid cost) with no goal.
  void setAvoidTargets(const agent::ObservationBatch& targets) override;
  bool needsObservation(int step) const override
  {
    return !have_plan_ || step - plan_step_ >= opts_.replan_every;
  }
  env::BatchMatrix act(const agent::ObservationBatch& obs, int step, int steps_left) override;
  void retain(const std::vector<int64_t>& rows) override;
  const agent::ActTiming& lastTiming() const override { return timing_; }
  std::vector<std::vector<std::array<float, 2>>> plannedPaths() const override;
  nlohmann::json describe() const override { return opts_.describe; }

  /// Raw observations -> states [N, state...], as the planner sees them.
  torch::Tensor encode(const agent::ObservationBatch& obs) { return encoder_->encode(obs); }

private:
  std::string method_;
  std::shared_ptr<StateEncoder> encoder_;
  std::shared_ptr<Planner> planner_;
  MpcAgentOptions opts_;
  Plan current_;
  bool have_plan_ = false;
  int plan_step_ = 0;  // agent step of the current plan
  agent::ActTiming timing_;
};

}  // namespace plan
}  // namespace pldm
