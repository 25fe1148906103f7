#pragma once
/// @file gciql.h
/// GCIQL (OGBench impls/agents/gciql.py): an expectile value V(s, g), twin critics Q(s, g, a) regressed to
/// r + discount * mask * V(s', g), and an actor extracted by DDPG+BC or AWR (docs/baselines.md).

#include "pldm/methods/gcrl/method.h"

#include <torch/torch.h>

namespace pldm
{
namespace methods
{
struct GciqlConfig
{
  GciqlConfig() { params().defaults(*this); }
  GcCommonConfig gc;
  double expectile;        ///< the value's expectile
  double alpha;            ///< DDPG+BC: the BC coefficient; AWR: the inverse temperature
  std::string actor_loss;  ///< ddpgbc or awr
  static const Params<GciqlConfig>& params();
};

/// The value loss: E expectile(min_k Qbar_k - V, tau).
torch::Tensor gciqlValueLoss(const torch::Tensor& qbar_min, const torch::Tensor& v, double expectile);
/// The critic loss: sum_k E (Q_k - (r + discount * mask * V(s')))^2; `q` is [K, B].
torch::Tensor gciqlCriticLoss(const torch::Tensor& q, const torch::Tensor& rewards, const torch::Tensor& masks,
                              const torch::Tensor& v_next, double discount);

/// GCIQL's registration: `read` validates its config section, `make` builds its networks (torch's RNG seeded by the
/// caller).
GcMethodSpec gciqlSpec();

}  // namespace methods
}  // namespace pldm
