#pragma once
/// @file observation.h
/// A batch of raw observations as environments produce them and agents consume them: channels-first uint8 images
/// (none for a state-only environment) and proprioceptive vectors. Torch-free.

#include "pldm/env/env.h"

#include <cstdint>
#include <vector>

namespace pldm
{
namespace env
{
struct ObservationBatch
{
  int n = 0;
  ObservationSpec image;  ///< one image's shape; image.size() == 0: no image
  int proprio_dim = 0;
  std::vector<uint8_t> pixels;  ///< n * image.size()
  std::vector<float> proprio;   ///< n * proprio_dim
  /// The simulator's true state (n * state_dim), for oracle agents that plan with the simulator itself; a learned
  /// agent never reads it. state_dim = 0 where the environment does not expose it.
  int state_dim = 0;
  std::vector<double> state;

  /// Sizes the buffers for `rows` observations (contents unspecified).
  void resize(int rows);
  uint8_t* pixelsOf(int i) { return pixels.data() + static_cast<size_t>(i) * static_cast<size_t>(image.size()); }
  const uint8_t* pixelsOf(int i) const
  {
    return pixels.data() + static_cast<size_t>(i) * static_cast<size_t>(image.size());
  }
  float* proprioOf(int i) { return proprio.data() + static_cast<size_t>(i) * static_cast<size_t>(proprio_dim); }
  /// The observations `rows` (indices into this batch), in that order, into `out`.
  void select(const std::vector<int64_t>& rows, ObservationBatch& out) const;
};

}  // namespace env
}  // namespace pldm
