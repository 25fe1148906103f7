#pragma once
/// @file losses.h
/// The PLDM training objective (docs/reference_implementation.md section 3.3): prediction similarity, VICReg variance and
/// covariance, per-trajectory variance over time, time-similarity, inverse dynamics and (maze) proprioception.

#include "pldm/common/params.h"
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
  LossConfig() { params().defaults(*this); }
  // Declared, with defaults, ranges and docs, in params() (src/model/losses.cpp).
  double sim, std, cov, std_t, cov_t, sim_t, idm, propio;
  bool var_cov_all_steps;  ///< reference: variance/covariance on the t = 0 encodings only; paper: at every t
  bool idm_trained;        ///< reference: the IDM head is frozen at its random init; paper: trained
  std::string reduction;   ///< reference: means over time and members; paper: sums
  int vicreg_channels, idm_channels, propio_channels;  ///< leading latent channels each term sees (-1 = all)
  int idm_hidden;

  static const Params<LossConfig>& params();
  /// Reads `node` through params(), then refuses 0 channels (-1 means all).
  static LossConfig fromConfig(const ConfigNode& node);
  /// Every knob; propio_channels only where set, so that every earlier config keeps its JSON and hash.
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
