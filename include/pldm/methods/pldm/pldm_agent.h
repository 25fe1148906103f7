#pragma once
/// @file pldm_agent.h
/// PLDM as an agent: a JEPA world model and a latent planner (MPPI), as a receding-horizon MpcAgent whose states are
/// the model's latents.

#include "pldm/agent/agent.h"
#include "pldm/plan/mpc_agent.h"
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

/// Observations through the environment's conventions (io) into the world model's encoder; the probe, if any,
/// reads planned latents as positions. The PLDM agent's encoder, and the controller's.
class WorldModelEncoder : public plan::StateEncoder
{
public:
  WorldModelEncoder(model::WorldModel model, std::shared_ptr<const plan::MpcEnv> io,
                    std::shared_ptr<const train::LocationProbe> probe);
  /// [n, latent...]; throws std::invalid_argument when the observations do not fit the model.
  torch::Tensor encode(const agent::ObservationBatch& obs) override;
  std::vector<std::vector<std::array<float, 2>>> positions(const torch::Tensor& latents) const override;

private:
  torch::Tensor stateInput(const agent::ObservationBatch& obs) const;
  torch::Tensor imageInput(const agent::ObservationBatch& obs) const;
  torch::Tensor proprioInput(const agent::ObservationBatch& obs) const;

  model::WorldModel model_;
  std::shared_ptr<const plan::MpcEnv> io_;
  std::shared_ptr<const train::LocationProbe> probe_;
};

/// The world model's encoder as the agent's StateEncoder; the probe, if any, draws planned paths.
class PldmAgent : public plan::MpcAgent
{
public:
  /// `io` turns raw observations into the model's input (the environment's conventions).
  PldmAgent(model::WorldModel model, std::shared_ptr<const plan::MpcEnv> io, std::shared_ptr<plan::Planner> planner,
            const PldmAgentOptions& options);
};

/// The position probe trained beside a checkpoint (`probe.pt` in its folder), or null if there is none. A probe that
/// does not load throws, or with `note` is ignored; `note` then says which of the three happened.
std::shared_ptr<const train::LocationProbe> probeBeside(const std::string& checkpoint, std::string* note = nullptr);

/// The registry entry's factory: the checkpoint's world model, an MPPI planner from the eval config's `planner:`
/// section and the probe beside the checkpoint, if any.
std::unique_ptr<agent::Agent> makePldmAgent(const AgentRequest& request);

}  // namespace methods
}  // namespace pldm
