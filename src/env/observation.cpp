#include "pldm/env/observation.h"

#include <algorithm>

namespace pldm
{
namespace env
{
void ObservationBatch::resize(int rows)
{
  n = rows;
  pixels.resize(static_cast<size_t>(rows) * static_cast<size_t>(image.size()));
  proprio.resize(static_cast<size_t>(rows) * static_cast<size_t>(proprio_dim));
  state.resize(static_cast<size_t>(rows) * static_cast<size_t>(state_dim));
}

void ObservationBatch::select(const std::vector<int64_t>& rows, ObservationBatch& out) const
{
  out.image = image;
  out.proprio_dim = proprio_dim;
  out.state_dim = state_dim;
  out.resize(static_cast<int>(rows.size()));
  const size_t px = static_cast<size_t>(image.size()), pp = static_cast<size_t>(proprio_dim);
  const size_t ps = static_cast<size_t>(state_dim);
  for (size_t j = 0; j < rows.size(); ++j)
  {
    const size_t i = static_cast<size_t>(rows[j]);
    std::copy_n(pixels.data() + i * px, px, out.pixels.data() + j * px);
    std::copy_n(proprio.data() + i * pp, pp, out.proprio.data() + j * pp);
    std::copy_n(state.data() + i * ps, ps, out.state.data() + j * ps);
  }
}

}  // namespace env
}  // namespace pldm
