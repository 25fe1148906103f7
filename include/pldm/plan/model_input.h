#pragma once
/// @file model_input.h
/// Raw observations as a model's input tensors, through an environment's conventions (plan::MpcEnv): the world
/// model's encoder and the goal-conditioned policies read observations the same way.

#include "pldm/env/observation.h"
#include "pldm/plan/mpc_env.h"

#include <torch/torch.h>

#include <string>

namespace pldm
{
namespace plan
{
/// [n, C, H, W] floats as the environment's modelInput makes them (channels-last where io.channelsLast()). Throws
/// std::invalid_argument, prefixed by `who`, when the images are not the environment's.
torch::Tensor imageInput(const env::ObservationBatch& obs, const MpcEnv& io, const std::string& who);
/// The proprio (or state) vectors as [n, dim]; undefined when dim is 0. Throws std::invalid_argument, prefixed by
/// `who`, when the observations have another size.
torch::Tensor vectorInput(const env::ObservationBatch& obs, int dim, const std::string& who);

}  // namespace plan
}  // namespace pldm
