#pragma once
/// @file pldm_agent.h
/// PLDM as an agent: a JEPA world model and a latent planner (MPPI). Every `replan_every` agent steps it encodes the
/// current observations and plans toward the encoded goals; in between it executes the plan blind.

#include "pldm/agent/agent.h"
#include "pldm/methods/registry.h"
#include "pldm/model/world_model.h"
#include "pldm/plan/mpc_env.h"
#include "pldm/plan/planner.h"
#include "pldm/train/probe.h"

#include <torch/torch.h>

#include <memory>

namespace pldm
{
namespace methods
{
/// How the agent uses its planner.
struct PldmAgentOptions
{
  int replan_every = 1;   ///< agent steps between re-plans
  int max_horizon = 0;    ///< > 0 caps the planning horizon (the planner caps it at its own max_horizon anyway)
  std::shared_ptr<const train::LocationProbe> probe;  ///< draws the first plan of each episode (may be null)
  nlohmann::json planner_json;                  ///< the planner's settings, for describe()
};

class PldmAgent : public agent::Agent
{
public:
  /// `io` turns raw observations into the model's input (the environment's conventions). reset() resets the
  /// planner.
  PldmAgent(model::WorldModel model, std::shared_ptr<const plan::MpcEnv> io, std::shared_ptr<plan::Planner> planner,
            const PldmAgentOptions& options);

  std::string method() const override { return "pldm"; }
  void reset(const std::vector<uint64_t>& episode_ids) override;
  void setGoals(const agent::ObservationBatch& goals) override;
  bool needsObservation(int step) const override
  {
    return !have_plan_ || step - plan_step_ >= opts_.replan_every;
  }
  env::BatchMatrix act(const agent::ObservationBatch& obs, int step, int steps_left) override;
  void retain(const std::vector<int64_t>& rows) override;
  const agent::ActTiming& lastTiming() const override { return timing_; }
  std::vector<std::vector<std::array<float, 2>>> plannedPaths() const override;
  nlohmann::json describe() const override;

  /// Raw observations -> latents [N, latent...], as the planner sees them.
  torch::Tensor encode(const agent::ObservationBatch& obs);

private:
  model::WorldModel model_;
  std::shared_ptr<const plan::MpcEnv> io_;
  std::shared_ptr<plan::Planner> planner_;
  PldmAgentOptions opts_;
  plan::Plan current_;
  bool have_plan_ = false;
  int plan_step_ = 0;  // agent step of the current plan
  agent::ActTiming timing_;
};

/// The registry entry's factory: the checkpoint's world model, an MPPI planner from the eval config's `planner:`
/// section and the probe beside the checkpoint, if any.
std::unique_ptr<agent::Agent> makePldmAgent(const AgentRequest& request);

}  // namespace methods
}  // namespace pldm
