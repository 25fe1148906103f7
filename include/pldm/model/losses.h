#pragma once
/// @file losses.h
/// The PLDM training objective (docs/reference_implementation.md section 3.3): prediction similarity, VICReg variance and
/// covariance, per-trajectory variance over time, time-similarity, inverse dynamics and (maze) proprioception.

#include "pldm/common/config.h"

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include <string>
#include <utility>
#include <vector>

namespace pldm
{
namespace model
{
/// Coefficients and variants. Defaults are the reference's Two-Rooms best case (seqlen90_3M).
struct LossConfig
{
  double sim = 1.0;         ///< prediction similarity
  double std = 3.9843;      ///< VICReg variance (alpha)
  double cov = 6.9238;      ///< VICReg covariance (beta)
  double std_t = 0.24535;   ///< variance over time within a trajectory
  double cov_t = 0.0;       ///< covariance over time (off in every paper config)
  double sim_t = 0.74242;   ///< time-similarity (delta)
  double idm = 1.072;       ///< inverse dynamics (omega)
  double propio = 0.0;      ///< maze: predicted vs encoded proprio planes
  /// Reference: variance/covariance on the t = 0 encodings only. Paper: at every t.
  bool var_cov_all_steps = false;
  /// Reference: the IDM head is frozen at its random init (never in the optimizer). Paper: trained.
  bool idm_trained = false;
  /// Reference: means over time and ensemble members. Paper: sums.
  std::string reduction = "mean";
  /// Leading latent channels the VICReg terms see (-1 = all; maze: 16 obs channels; Ant: 256 xy dims).
  int vicreg_channels = -1;
  /// Leading latent channels the inverse-dynamics head sees (-1 = all, the reference). Ours for the maze: the
  /// observation channels only, so that the action must be read from how the agent moved in the image and not
  /// from the change of the velocity planes alone (docs/envs/point_maze.md).
  int idm_channels = -1;
  /// Channels after the VICReg ones that the propio term compares (-1 = all of them, the reference). Ours for
  /// maze_glimpse: the velocity only, so that its wall map, which the predictor carries unchanged, is not pulled
  /// toward a constant.
  int propio_channels = -1;
  int idm_hidden = 512;

  static LossConfig fromConfig(const ConfigNode& node);
  nlohmann::json toJson() const;
};

/// Named loss values of one step (the weighted total first).
struct LossOutput
{
  torch::Tensor total;
  std::vector<std::pair<std::string, torch::Tensor>> terms;  ///< unweighted values, e.g. {"sim", ...}
};

/// VICReg variance hinge of [N, D] samples: mean_d ReLU(1 - sqrt(var_d + 1e-4)) (unbiased var).
torch::Tensor varianceLoss(const torch::Tensor& x);
/// VICReg covariance of [N, D] samples: sum of squared off-diagonal covariances / (D (D - 1)). Uses the N x N Gram
/// matrix when D > N (the maze's D = 10,816), which gives the same value at a fraction of the cost.
torch::Tensor covarianceLoss(const torch::Tensor& x);

/// The objective; holds the inverse-dynamics head.
class JepaLossImpl : public torch::nn::Module
{
public:
  /// `latent_shape` is one latent's shape ({D} or {C, H, W}); `action_dim` the action size.
  JepaLossImpl(const LossConfig& config, std::vector<int64_t> latent_shape, int action_dim);
  /// `z` [T, B, latent...] encodings, `zhat` [K, T, B, latent...] rollouts (zhat[:, 0] = z[0]),
  /// `actions` [T - 1, B, A] normalised actions.
  LossOutput forward(const torch::Tensor& z, const torch::Tensor& zhat, const torch::Tensor& actions);
  /// Parameters the optimizer must train (the IDM head when `idm_trained`), else empty.
  std::vector<torch::Tensor> trainableParameters();
  const LossConfig& config() const { return config_; }

private:
  torch::Tensor idmPredict(const torch::Tensor& z0, const torch::Tensor& z1);
  torch::Tensor vicregPart(const torch::Tensor& z) const;  // [.., C, ...] -> leading channels, flattened

  LossConfig config_;
  std::vector<int64_t> latent_shape_;
  int64_t vicreg_channels_;
  int64_t idm_channels_;
  int64_t propio_channels_;
  torch::nn::Sequential idm_{nullptr};
  bool spatial_ = false;
};
TORCH_MODULE(JepaLoss);

}  // namespace model
}  // namespace pldm
