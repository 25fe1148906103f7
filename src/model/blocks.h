#pragma once
/// @file blocks.h
/// Pieces that an encoder and its predictors both use (encoders.cpp, predictors.cpp). Private to src/model.
/// Named namespace, not an anonymous one: a predictor finds the encoder's PartialLayerNorm by dynamic_cast, which
/// needs one type across the two files.

#include <torch/torch.h>

#include <cstdint>

namespace pldm
{
namespace model
{
namespace detail
{
inline torch::Tensor mishAct(const torch::Tensor& x)
{
  return x * torch::tanh(torch::nn::functional::softplus(x));
}

// maze_glimpse: see encoders.cpp for the latent's layout.

/// Keypoint coordinates are scaled from [-1, 1] by this, so that the VICReg variance hinge (std >= 1) asks for a
/// spread of 1/3 of the image, which an agent anywhere in the maze has, and a fixed point does not.
constexpr double kKeypointScale = 3.0;
/// The predictor's glimpse: kGlimpse x kGlimpse map samples spaced one map pixel apart around the keypoint (on the
/// 16 x 16 map of a 64 px frame of 6 cells: +-0.75 cells, while the agent moves <= 0.2 cells per step).
constexpr int kGlimpse = 5;

/// LayerNorm over the first `affine_dims` with a learnt affine, and a plain LayerNorm over the rest.
/// ant_mlp's output normalisation, owned by the encoder and shared by its predictors.
struct PartialLayerNormImpl : torch::nn::Module
{
  PartialLayerNormImpl(int64_t affine_dims, int64_t rest)
    : affine_dims(affine_dims), rest(rest),
      ln(register_module("ln", torch::nn::LayerNorm(torch::nn::LayerNormOptions({affine_dims}))))
  {
  }
  torch::Tensor forward(const torch::Tensor& x)
  {
    auto head = ln(x.narrow(1, 0, affine_dims));
    if (rest == 0)
      return head;
    auto tail = torch::layer_norm(x.narrow(1, affine_dims, rest), {rest});
    return torch::cat({head, tail}, 1);
  }
  int64_t affine_dims, rest;
  torch::nn::LayerNorm ln;
};
TORCH_MODULE(PartialLayerNorm);

}  // namespace detail
}  // namespace model
}  // namespace pldm
