#pragma once
/// @file gcbc.h
/// GCBC (OGBench impls/agents/gcbc.py): a goal-conditioned Gaussian actor trained by the log-likelihood of the
/// data action, goals drawn from the state's own future (docs/baselines.md).

#include "pldm/methods/gcrl/method.h"

namespace pldm
{
namespace methods
{
struct GcbcConfig
{
  GcbcConfig() { params().defaults(*this); }
  GcCommonConfig gc;
  static const Params<GcbcConfig>& params();
};

/// GCBC's registration: `read` validates its config section, `make` builds its networks (torch's RNG seeded by the
/// caller).
GcMethodSpec gcbcSpec();

}  // namespace methods
}  // namespace pldm
