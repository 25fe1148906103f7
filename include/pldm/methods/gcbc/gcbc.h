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

/// The method's networks (torch's RNG seeded by the caller).
std::shared_ptr<GcMethod> makeGcbc(const GcbcConfig& config, const GcShapes& shapes);

void registerGcbc();

}  // namespace methods
}  // namespace pldm
