// Small model settings shared by test_learning and test_maze_learning. Header-only and torch-using:
// not for test_core, which links no torch.
#pragma once

#include "pldm/model/world_model.h"

#include <string>

namespace pldm
{
namespace test
{
/// A fast_cnn + mlp model on 2 x 65 x 65 Two-Rooms frames, small enough that untrained weights build in a blink.
inline model::ModelConfig tinyTwoRoomsModelConfig(int latent = 8, int hidden = 16, int fast_channels = 8)
{
  model::ModelConfig mc;
  mc.encoder = "fast_cnn";
  mc.predictor = "mlp";
  mc.latent_dim = latent;
  mc.hidden = hidden;
  mc.fast_channels = fast_channels;
  return mc;
}

/// A small model on 3 x 64 x 64 maze frames with the 2 velocities (the shipped spatial maze models' shapes).
inline model::ModelConfig mazeImageConfig(const std::string& encoder, const std::string& predictor)
{
  model::ModelConfig c;
  c.encoder = encoder;
  c.predictor = predictor;
  c.input_channels = 3;
  c.image_size = 64;
  c.proprio_dim = 2;
  c.fast_channels = 16;
  c.hidden = 16;
  return c;
}

/// A tiny maze_cnn + mlp architecture (untrained weights are enough for plumbing tests).
inline model::ModelConfig tinyMazeModelConfig()
{
  model::ModelConfig mc = mazeImageConfig("maze_cnn", "mlp");
  mc.latent_dim = 8;
  mc.fast_channels = 8;
  return mc;
}
}  // namespace test
}  // namespace pldm
