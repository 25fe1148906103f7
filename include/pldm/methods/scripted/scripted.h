#pragma once
/// @file scripted.h
/// The paper's floors, as methods that take no checkpoint and need no training: `zero` (no action: the agent stands
/// still) and `random` (a fresh random action every step). They run through the one evaluator like any method
/// (`pldm_eval --method zero --env two_rooms`), reach goals or avoid targets alike (they ignore both), and give the
/// chase its lower bounds.

#include "pldm/common/config.h"
#include "pldm/common/params.h"

namespace pldm
{
namespace methods
{
/// `random:` of an eval config.
struct RandomAgentConfig
{
  RandomAgentConfig() { params().defaults(*this); }
  double max_norm;
  uint64_t seed;
  static const Params<RandomAgentConfig>& params();
};

/// Registers `zero` and `random` (library pldm_learning).
void registerScripted();

}  // namespace methods
}  // namespace pldm
