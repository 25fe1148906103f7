#pragma once
/// @file crl.h
/// CRL (OGBench impls/agents/crl.py, GCBilinearValue in impls/utils/networks.py): contrastive RL. Twin bilinear
/// critics f_k(s, a, g) = phi_k(s, a) . psi_k(g) / sqrt(d) trained by binary NCE against geometric future states of
/// the same trajectory, and an actor extracted by DDPG+BC (the default) or by AWR on min_k f_k - V with a bilinear
/// V(s, g) trained the same way (docs/baselines.md).

#include "pldm/methods/gcrl/method.h"

#include <torch/torch.h>

#include <string>

namespace pldm
{
namespace methods
{
struct CrlConfig
{
  CrlConfig() { params().defaults(*this); }
  GcCommonConfig gc;
  double alpha;            ///< DDPG+BC: the BC coefficient; AWR: the inverse temperature
  int latent_dim;          ///< the width d of phi and psi
  std::string actor_loss;  ///< ddpgbc or awr
  static const Params<CrlConfig>& params();
};

/// Pairwise logits L[k, i, j] = phi[k, i] . psi[k, j] / sqrt(d): [K, B, d] x [K, B, d] -> [K, B, B] (or [B, d] ->
/// [B, B]).
torch::Tensor crlLogits(const torch::Tensor& phi, const torch::Tensor& psi);
/// The bilinear value of each row with its own goal, f[k, i] = phi[k, i] . psi[k, i] / sqrt(d) (the diagonal of
/// crlLogits): [K, B, d] -> [K, B] (or [B, d] -> [B]).
torch::Tensor crlBilinear(const torch::Tensor& phi, const torch::Tensor& psi);
/// Binary NCE: the mean over k, i, j of softplus(L) - 1(i == j) L, i.e. sigmoid cross-entropy against the identity
/// (row i's own goal is its positive, the other rows' goals its negatives). `logits` is [K, B, B] or [B, B].
torch::Tensor crlContrastiveLoss(const torch::Tensor& logits);

/// What the reference logs of a logit matrix, on the ensemble's mean logits M = mean_k L (no gradient).
struct CrlLogitStats
{
  torch::Tensor accuracy;    ///< mean over i of 1(argmax_j M[i, j] == i)
  torch::Tensor logits_pos;  ///< the mean of M's diagonal
  torch::Tensor logits_neg;  ///< the mean of M off the diagonal
};
CrlLogitStats crlLogitStats(const torch::Tensor& logits);


/// CRL's registration (read: the settings table and its goal-mix checks; make: the networks).
GcMethodSpec crlSpec();

}  // namespace methods
}  // namespace pldm
