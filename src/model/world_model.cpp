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

ModelConfig ModelConfig::fromConfig(const ConfigNode& n)
{
  const EncoderRegistry& encoders = encoderRegistry();
  const PredictorRegistry& predictors = predictorRegistry();
  ModelConfig c;
  c.encoder = n.getEnum("encoder", c.encoder, encoders.names());
  c.predictor = n.getEnum("predictor", c.predictor, predictors.names());
  c.input_channels = static_cast<int>(n.getInt("input_channels", c.input_channels, 1, 16));
  c.image_size = static_cast<int>(n.getInt("image_size", c.image_size, 16, 512));
  c.action_dim = static_cast<int>(n.getInt("action_dim", c.action_dim, 1, 64));
  c.proprio_dim = static_cast<int>(n.getInt("proprio_dim", c.proprio_dim, 0, 256));
  c.latent_dim = static_cast<int>(n.getInt("latent_dim", c.latent_dim, 2, 4096));
  c.ensemble = static_cast<int>(n.getInt("ensemble", c.ensemble, 1, 32));
  c.tie_ln = n.getBool("tie_ln", c.tie_ln);
  c.hidden = static_cast<int>(n.getInt("hidden", c.hidden, 8, 4096));
  c.fast_channels = static_cast<int>(n.getInt("fast_channels", c.fast_channels, 4, 256));
  c.action_chunk = static_cast<int>(n.getInt("action_chunk", c.action_chunk, 1, 16));
  c.spatial_channels = static_cast<int>(n.getInt("spatial_channels", c.spatial_channels, 1, 256));
  c.spatial_side = static_cast<int>(n.getInt("spatial_side", c.spatial_side, 1, 64));
  c.spatial_pool = n.getEnum("spatial_pool", c.spatial_pool, {"avg", "s2d"});
  c.glimpse_obs = n.getEnum("glimpse_obs", c.glimpse_obs, {"shared", "maze_cnn"});
  if (c.action_chunk > 1 && !predictors.find(c.predictor)->action_chunks)
  {
    std::vector<std::string> chunked;
    for (const auto& name : predictors.names())
      if (predictors.find(name)->action_chunks)
        chunked.push_back(name);
    n.fail("action_chunk", fmt::format("= {} needs the {} predictor (predictor = {} takes one action per call)",
                                       c.action_chunk, joined(chunked, " or "), c.predictor));
  }
  const EncoderEntry& e = *encoders.find(c.encoder);
  if (!contains(e.predictors, c.predictor))
    n.fail("predictor", fmt::format("= {} cannot follow encoder {} ({})", c.predictor, c.encoder, pairings()));
  if (e.check)
    e.check(c, n);
  return c;
}

nlohmann::json ModelConfig::toJson() const
{
  nlohmann::json j = {{"encoder", encoder},       {"predictor", predictor}, {"input_channels", input_channels},
                      {"image_size", image_size}, {"action_dim", action_dim}, {"proprio_dim", proprio_dim},
                      {"latent_dim", latent_dim}, {"ensemble", ensemble},     {"tie_ln", tie_ln},
                      {"hidden", hidden},         {"fast_channels", fast_channels}, {"action_chunk", action_chunk}};
  // Written only where they are read, so that the configs (and hashes) of every other architecture stay as they were.
  if (encoder == "maze_spatial" || encoder == "maze_glimpse")
  {
    j["spatial_channels"] = spatial_channels;
    j["spatial_side"] = spatial_side;
  }
  if (encoder == "maze_spatial")
    j["spatial_pool"] = spatial_pool;
  if (encoder == "maze_glimpse" && glimpse_obs != "shared")  // the first glimpse checkpoints had only "shared"
    j["glimpse_obs"] = glimpse_obs;
  return j;
}

ModelConfig ModelConfig::fromJson(const nlohmann::json& j)
{
  ModelConfig c;
  c.encoder = j.at("encoder").get<std::string>();
  c.predictor = j.at("predictor").get<std::string>();
  c.input_channels = j.at("input_channels").get<int>();
  c.image_size = j.at("image_size").get<int>();
  c.action_dim = j.at("action_dim").get<int>();
  c.proprio_dim = j.at("proprio_dim").get<int>();
  c.latent_dim = j.at("latent_dim").get<int>();
  c.ensemble = j.at("ensemble").get<int>();
  c.tie_ln = j.at("tie_ln").get<bool>();
  c.hidden = j.at("hidden").get<int>();
  c.fast_channels = j.at("fast_channels").get<int>();
  c.action_chunk = j.value("action_chunk", 1);  // checkpoints before action chunks were one-step models
  c.spatial_channels = j.value("spatial_channels", c.spatial_channels);  // only maze_spatial reads them
  c.spatial_side = j.value("spatial_side", c.spatial_side);
  c.spatial_pool = j.value("spatial_pool", c.spatial_pool);
  c.glimpse_obs = j.value("glimpse_obs", c.glimpse_obs);
  return c;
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
