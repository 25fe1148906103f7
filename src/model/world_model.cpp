// ModelConfig, and WorldModel built from the architecture registries (encoders.cpp, predictors.cpp).

#include "pldm/model/world_model.h"

#include "pldm/model/registry.h"

#include <fmt/format.h>

#include <algorithm>
#include <set>

namespace pldm
{
namespace model
{
namespace
{
bool contains(const std::vector<std::string>& names, const std::string& name)
{
  return std::find(names.begin(), names.end(), name) != names.end();
}

std::string joined(const std::vector<std::string>& names, const char* sep)
{
  std::string out;
  for (const auto& n : names)
    out += (out.empty() ? "" : sep) + n;
  return out;
}

/// "impala takes gru or mlp, fast_cnn takes gru or mlp, ...": every encoder's pairings, for errors.
std::string pairings()
{
  const EncoderRegistry& encoders = encoderRegistry();
  std::string out;
  for (const auto& name : encoders.names())
    out += (out.empty() ? "" : ", ") + name + " takes " + joined(encoders.find(name)->predictors, " or ");
  return out;
}

/// The predictor WorldModel builds after encoder `e` for a config naming `requested` (EncoderEntry's fields).
const std::string& builtPredictor(const EncoderEntry& e, const std::string& requested)
{
  if (contains(e.predictors, requested) || contains(e.also_builds, requested))
    return requested;
  return e.default_predictor;
}
}  // namespace

const Params<ModelConfig>& ModelConfig::params()
{
  using C = ModelConfig;
  static const auto table =
      Params<C>()
          .add("encoder", &C::encoder, "impala", encoderRegistry().names(),
               "impala (paper, Two-Rooms), fast_cnn (ours, Two-Rooms), menet6 (paper, maze), maze_cnn (ours, maze), "
               "maze_spatial (ours, maze: one latent pixel per maze cell), maze_glimpse (ours, maze: flat latent + "
               "keypoint + wall map), ant_mlp (paper, Ant)")
          .add("predictor", &C::predictor, "gru", predictorRegistry().names(),
               "gru (paper, Two-Rooms), mlp (ours), conv (paper, maze), cell_conv and cell_pool (ours, maze_spatial), "
               "glimpse (ours, maze_glimpse), ant_mlp (paper, Ant), ant_residual (ours, Ant: z + MLP(z, a))")
          .add("input_channels", &C::input_channels, 2, 1, 16, "image channels")
          .add("image_size", &C::image_size, 65, 16, 512, "square image side, px")
          .add("action_dim", &C::action_dim, 2, 1, 64, "action components")
          .add("proprio_dim", &C::proprio_dim, 0, 0, 256,
               "proprioceptive inputs (the maze: 2 velocities; the Ant: 27 state dims)")
          .add("latent_dim", &C::latent_dim, 512, 2, 4096, "flat latents (impala: 512; fast_cnn: configurable)")
          .add("ensemble", &C::ensemble, 1, 1, 32, "K predictors sharing the encoder")
          .add("tie_ln", &C::tie_ln, true,
               "the predictor's output LayerNorm is the encoder's final one (the reference's tie_backbone_ln)")
          .add("hidden", &C::hidden, 256, 8, 4096, "hidden width of MLP predictors, fast_cnn and cell_conv channels")
          .add("fast_channels", &C::fast_channels, 32, 4, 256, "fast_cnn, maze_cnn and maze_spatial conv width")
          .add("action_chunk", &C::action_chunk, 1, 1, 16,
               "actions one predictor call consumes (ours, chunked predictors): z_t, a_t..a_{t+c-1} -> z_{t+c}; 1 is "
               "the paper's one-step predictor")
          .add("spatial_channels", &C::spatial_channels, 4, 1, 256,
               "maze_spatial: latent channels per cell (the velocity planes come on top); maze_glimpse: wall-map "
               "channels")
          .add("spatial_side", &C::spatial_side, 6, 1, 64,
               "maze_spatial: latent grid side (6 = the maze's 6 x 6 cells, border included); maze_glimpse: keypoint "
               "and map grid side (16 for a 64 px frame)")
          .add("spatial_pool", &C::spatial_pool, "avg", {"avg", "s2d"},
               "maze_spatial: avg (an average pool onto the grid, then a 1x1 conv) or s2d (a pool onto a grid twice "
               "as fine, then a 2x2 stride-2 conv: where in its cell the agent is, to half a cell)")
          .add("glimpse_obs", &C::glimpse_obs, "shared", {"shared", "maze_cnn"},
               "maze_glimpse: shared (the obs part is pooled from the keypoint trunk's features) or maze_cnn (its own "
               "maze_cnn trunk, as in fast_5maps)")
          .add("xy_embed", &C::xy_embed, 256, 2, 4096,
               "ant_mlp: width of the x, y embedding (256 is the paper's; the latent is xy_embed + proprio_dim)");
  return table;
}

ModelConfig ModelConfig::fromConfig(const ConfigNode& n)
{
  const PredictorRegistry& predictors = predictorRegistry();
  ModelConfig c = params().make(n);
  if (c.action_chunk > 1 && !predictors.find(c.predictor)->action_chunks)
  {
    std::vector<std::string> chunked;
    for (const auto& name : predictors.names())
      if (predictors.find(name)->action_chunks)
        chunked.push_back(name);
    n.fail("action_chunk", fmt::format("= {} needs the {} predictor (predictor = {} takes one action per call)",
                                       c.action_chunk, joined(chunked, " or "), c.predictor));
  }
  const EncoderEntry& e = *encoderRegistry().find(c.encoder);
  if (!contains(e.predictors, c.predictor))
    n.fail("predictor", fmt::format("= {} cannot follow encoder {} ({})", c.predictor, c.encoder, pairings()));
  if (e.check)
    e.check(c, n);
  return c;
}

nlohmann::json ModelConfig::toJson() const
{
  nlohmann::json j = params().toJson(*this);
  // Written only where they are read, so that the configs (and hashes) of every other architecture stay as they were.
  if (encoder != "maze_spatial" && encoder != "maze_glimpse")
    j.erase("spatial_channels"), j.erase("spatial_side");
  if (encoder != "maze_spatial")
    j.erase("spatial_pool");
  if (encoder != "maze_glimpse" || glimpse_obs == "shared")  // the first glimpse checkpoints had only "shared"
    j.erase("glimpse_obs");
  if (encoder != "ant_mlp" || xy_embed == 256)  // the first Ant checkpoints had the paper's width only
    j.erase("xy_embed");
  return j;
}

ModelConfig ModelConfig::fromJson(const nlohmann::json& j)
{
  // Every checkpoint has these; action_chunk came later (older ones are one-step models: the default) and the
  // encoder-specific keys only where they are read.
  for (const char* key : {"encoder", "predictor", "input_channels", "image_size", "action_dim", "proprio_dim",
                          "latent_dim", "ensemble", "tie_ln", "hidden", "fast_channels"})
    if (!j.contains(key))
      throw ConfigError(fmt::format("model config: no `{}`", key));
  return params().makeJson(j, "model config");
}

WorldModelImpl::WorldModelImpl(const ModelConfig& c) : config_(c)
{
  const EncoderEntry* e = encoderRegistry().find(c.encoder);
  if (!e)
    throw ConfigError(fmt::format("unknown encoder `{}` (registered: {})", c.encoder, encoderRegistry().listing()));
  const std::string& predictor = builtPredictor(*e, c.predictor);
  const PredictorEntry* p = predictorRegistry().find(predictor);
  if (!p)
    throw ConfigError(fmt::format("encoder {} builds predictor `{}`, which is not registered (registered: {})",
                                  c.encoder, predictor, predictorRegistry().listing()));
  // Construction order is initialisation order (torch's RNG): the encoder, then each member.
  encoder_ = e->make(c);
  if (!encoder_)
    throw std::logic_error(fmt::format("WorldModel: encoder {}'s factory returned no encoder", c.encoder));
  for (int k = 0; k < c.ensemble; ++k)
  {
    predictors_.push_back(p->make(c, *encoder_));
    if (!predictors_.back())
      throw std::logic_error(fmt::format("WorldModel: predictor {}'s factory returned no predictor", predictor));
  }
  register_module("encoder", encoder_);
  for (size_t k = 0; k < predictors_.size(); ++k)
    register_module(fmt::format("predictor{}", k), predictors_[k]);
}

WorldModelImpl::WorldModelImpl(const ModelConfig& config, std::shared_ptr<EncoderImpl> encoder,
                               std::vector<std::shared_ptr<PredictorImpl>> predictors)
  : config_(config), encoder_(std::move(encoder)), predictors_(std::move(predictors))
{
  if (!encoder_ || predictors_.empty())
    throw std::invalid_argument("WorldModel: needs an encoder and at least one predictor");
  config_.ensemble = static_cast<int>(predictors_.size());
  register_module("encoder", encoder_);
  for (size_t k = 0; k < predictors_.size(); ++k)
    register_module(fmt::format("predictor{}", k), predictors_[k]);
}

int64_t WorldModelImpl::costDims() const
{
  const int64_t d = encoder_->costDims();
  return d > 0 ? d : latentNumel();
}

int64_t WorldModelImpl::latentNumel() const
{
  int64_t n = 1;
  for (auto s : latentShape())
    n *= s;
  return n;
}

torch::Tensor WorldModelImpl::encode(const torch::Tensor& obs, const torch::Tensor& proprio)
{
  return encoder_->forward(obs, proprio);
}

torch::Tensor WorldModelImpl::predict(int k, const torch::Tensor& z, const torch::Tensor& a)
{
  return predictors_.at(static_cast<size_t>(k))->forward(z, a);
}

torch::Tensor rolloutInChunks(const torch::Tensor& z0, const torch::Tensor& actions, int64_t chunk,
                              const PredictFn& predict, const std::string& context)
{
  const int64_t T = actions.size(0);
  if (T % chunk != 0)
    throw std::invalid_argument(fmt::format("rollout: {} actions is not a multiple of the action chunk {}{}", T, chunk,
                                            context));
  std::vector<torch::Tensor> out;
  out.reserve(static_cast<size_t>(T / chunk) + 1);
  out.push_back(z0);
  for (int64_t t = 0; t < T; t += chunk)
  {
    // [c, N, A] -> [N, c * A], oldest action first (as MppiPlanner lays out a chunk).
    const auto a =
        chunk == 1 ? actions[t] : actions.narrow(0, t, chunk).transpose(0, 1).reshape({actions.size(1), -1});
    out.push_back(predict(out.back(), a));
  }
  return torch::stack(out, 0);
}

torch::Tensor WorldModelImpl::rollout(int k, const torch::Tensor& z0, const torch::Tensor& actions)
{
  return rolloutInChunks(
      z0, actions, config_.action_chunk, [&](const torch::Tensor& z, const torch::Tensor& a) { return predict(k, z, a); },
      " (model.action_chunk; with chunks, loader.window - 1 and plan horizons must be multiples of it)");
}

torch::Tensor WorldModelImpl::rolloutAll(const torch::Tensor& z0, const torch::Tensor& actions)
{
  std::vector<torch::Tensor> members;
  for (int k = 0; k < ensembleSize(); ++k)
    members.push_back(rollout(k, z0, actions));
  return torch::stack(members, 0);
}

int64_t countParameters(const std::vector<torch::Tensor>& params)
{
  std::set<const void*> seen;
  int64_t n = 0;
  for (const auto& p : params)
    if (seen.insert(p.unsafeGetTensorImpl()).second)
      n += p.numel();
  return n;
}

int64_t WorldModelImpl::encoderParameters() const
{
  return countParameters(encoder_->parameters());
}

int64_t WorldModelImpl::totalParameters() const
{
  return countParameters(parameters());
}

WorldModel makeWorldModel(const ModelConfig& config)
{
  return WorldModel(config);
}

}  // namespace model
}  // namespace pldm
