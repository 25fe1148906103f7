#pragma once
/// @file dynamics.h
/// The seam under MPPI (after mujoco_mpc's task-agnostic planner): what a planner rolls out. A learned world model
/// advances latents; a simulator advances true states. MppiPlanner sees only this interface, so one MPPI serves
/// the learned model and the true-simulator oracle alike.

#include "pldm/model/world_model.h"

#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pldm
{
namespace plan
{
/// A batch of states advanced by actions in the planner's (normalised) action units.
class Dynamics
{
public:
  virtual ~Dynamics() = default;
  /// For reports ("world_model", "simulator").
  virtual std::string name() const = 0;
  virtual int actionDim() const = 0;
  /// Actions consumed per predict() call (an action-chunked predictor's c; otherwise 1).
  virtual int actionChunk() const { return 1; }
  /// Independent predictors (an ensemble's members); the cost terms see every member's prediction.
  virtual int ensembleSize() const { return 1; }
  /// One state's shape (a latent [C, H, W], or a flat vector [D]).
  virtual std::vector<int64_t> stateShape() const = 0;
  /// The leading values of a flattened state that the cost terms compare (all of them by default).
  virtual int64_t costDims() const { return stateNumel(); }
  /// Member `k`'s next states for states `z` [B, state...] and actions `a` [B, chunk * A] (oldest action first).
  /// B is a multiple of the number of environments being planned, rows environment-major.
  virtual torch::Tensor predict(int k, const torch::Tensor& z, const torch::Tensor& a) = 0;

  int64_t stateNumel() const
  {
    int64_t n = 1;
    for (auto d : stateShape())
      n *= d;
    return n;
  }
};

/// A JEPA world model as planning dynamics: states are latents, one predictor per ensemble member.
class WorldModelDynamics : public Dynamics
{
public:
  /// Puts `model` in eval mode; throws std::invalid_argument for a null model.
  explicit WorldModelDynamics(model::WorldModel model);
  std::string name() const override { return "world_model"; }
  int actionDim() const override { return model_->config().action_dim; }
  int actionChunk() const override { return model_->actionChunk(); }
  int ensembleSize() const override { return model_->ensembleSize(); }
  std::vector<int64_t> stateShape() const override { return model_->latentShape(); }
  int64_t costDims() const override { return model_->costDims(); }
  torch::Tensor predict(int k, const torch::Tensor& z, const torch::Tensor& a) override
  {
    return model_->predict(k, z, a);
  }
  const model::WorldModel& model() const { return model_; }

private:
  model::WorldModel model_;
};

}  // namespace plan
}  // namespace pldm
