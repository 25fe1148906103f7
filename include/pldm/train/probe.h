#pragma once
/// @file probe.h
/// Position probes: a small MLP from a frozen model's latent to the agent's true position, trained after the world
/// model (the reference's Prober) and used to draw planned paths and to score the controller's goal check. The probe
/// is a diagnostic: no planner cost reads it.

#include "pldm/common/params.h"
#include "pldm/model/world_model.h"

#include <torch/torch.h>

#include <string>
#include <vector>

namespace pldm
{
namespace train
{
class TrainingDataSource;

/// Probe settings (`probe:`): an MLP from latent to (x, y) on the frozen model (reference Prober). The knobs are
/// declared once, in params() (probe.cpp).
struct ProbeConfig
{
  ProbeConfig() { params().defaults(*this); }
  bool enabled;
  int epochs;
  int batches_per_epoch;
  int eval_batches;
  double lr;
  int hidden;

  static const Params<ProbeConfig>& params();
  /// Reads `probe:`; a bad value throws ConfigError naming it.
  static ProbeConfig fromConfig(const ConfigNode& node);
  nlohmann::json toJson() const { return params().toJson(*this); }
};

/// Per-step probe RMSE in the env's position units (Two-Rooms: pixels; maze: qpos) (index 0 = the encoded z_0,
/// then predictions; with model.action_chunk = c, index i is the prediction after i * c actions).
struct ProbeReport
{
  std::vector<double> rmse_px;
};

/// Trains a probe (latent -> x, y) on the frozen `model` with batches of `data` and saves it to `path`.
ProbeReport trainProbe(model::WorldModel& model, TrainingDataSource& data, const ProbeConfig& cfg, bool channels_last,
                       const std::string& path);

/// A trained position probe (latent -> x, y in the env's position units), as saved by trainProbe.
class LocationProbe
{
public:
  /// Loads probe.pt; throws std::runtime_error naming the file on any problem.
  explicit LocationProbe(const std::string& path);
  /// [N, D] latents -> [N, 2] positions.
  torch::Tensor predict(const torch::Tensor& latents) const;

private:
  mutable torch::nn::Sequential net_{nullptr};  // forward() is non-const in libtorch
  torch::Tensor mean_, std_;
};

}  // namespace train
}  // namespace pldm
