#include "pldm/plan/model_input.h"

#include <fmt/format.h>

#include <stdexcept>

namespace pldm
{
namespace plan
{
torch::Tensor imageInput(const env::ObservationBatch& obs, const MpcEnv& io, const std::string& who)
{
  const int c = io.channels(), s = io.imageSize();
  if (obs.image.size() != io.observationSize())
    throw std::invalid_argument(fmt::format("{}: observations of {}x{}x{}, the model takes {}x{}x{}", who,
                                            obs.image.channels, obs.image.height, obs.image.width, c, s, s));
  auto x = torch::empty({obs.n, c, s, s});
  float* dst = x.data_ptr<float>();
  for (int i = 0; i < obs.n; ++i)
    io.modelInput(obs.pixelsOf(i), dst + static_cast<int64_t>(i) * io.observationSize());
  return io.channelsLast() ? x.contiguous(torch::MemoryFormat::ChannelsLast) : x;
}

torch::Tensor vectorInput(const env::ObservationBatch& obs, int dim, const std::string& who)
{
  if (dim == 0)
    return torch::Tensor();
  if (obs.proprio_dim != dim)
    throw std::invalid_argument(fmt::format("{}: the model takes {} proprio inputs, the observations have {}", who,
                                            dim, obs.proprio_dim));
  return torch::from_blob(const_cast<float*>(obs.proprio.data()), {obs.n, dim}).clone();
}

}  // namespace plan
}  // namespace pldm
