#pragma once
/// @file world_model.h
/// The JEPA world model: an encoder h(s) -> z and K predictors f_k(z_t, a_t) -> z_{t+1} sharing it (K > 1 is an
/// ensemble, for the planner's uncertainty cost). Predictions are rolled out open loop from z_0
/// (docs/reference_implementation.md sections 3, 5.6 and 6).

#include "pldm/common/config.h"
#include "pldm/common/params.h"

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace pldm
{
namespace model
{
/// Maps observations (and optional proprioception) to latents.
class EncoderImpl : public torch::nn::Module
{
public:
  /// `obs` is [N, C, H, W] float (or [N, D] for state-based envs); `proprio` is [N, P] or undefined.
  virtual torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor& proprio) = 0;
  /// Shape of one latent, e.g. {512} or {18, 26, 26}.
  virtual std::vector<int64_t> latentShape() const = 0;
  /// Leading values of a flattened latent that planning costs compare; the rest is context that the predictor
  /// carries unchanged (maze_glimpse's wall map), equal in every sample, so it would only cost time. 0 = all.
  virtual int64_t costDims() const { return 0; }
  /// The module, registered in this encoder, that predictors reuse as their output normalisation (the final
  /// LayerNorm under ModelConfig::tie_ln; ant_mlp's partial LayerNorm); null if there is none.
  virtual std::shared_ptr<torch::nn::Module> sharedOutputNorm() const { return nullptr; }
};

/// One step of the latent dynamics.
class PredictorImpl : public torch::nn::Module
{
public:
  /// `z` is [N, latent...], `a` is [N, A] (normalised actions); returns the next latent, same shape as `z`.
  virtual torch::Tensor forward(const torch::Tensor& z, const torch::Tensor& a) = 0;
};

/// Architecture of a world model. Every field is a named, bounded YAML key under `model:`. The encoder and predictor
/// names are those of the registries in pldm/model/registry.h.
struct ModelConfig
{
  ModelConfig() { params().defaults(*this); }
  // Declared, with defaults, ranges, choices and docs, in params() (src/model/world_model.cpp).
  std::string encoder;    ///< an encoder of the registry (model/registry.h): impala, fast_cnn, menet6, maze_cnn, ...
  std::string predictor;  ///< a predictor of the registry the encoder pairs with: gru, mlp, conv, ...
  int input_channels;
  int image_size;
  int action_dim;
  int proprio_dim;
  int latent_dim;
  int ensemble;
  bool tie_ln;
  int hidden;
  int fast_channels;
  int spatial_channels;
  int spatial_side;
  std::string spatial_pool;
  std::string glimpse_obs;
  int action_chunk;
  int xy_embed;

  static const Params<ModelConfig>& params();
  /// Reads `node` through params(), then the checks between knobs (encoder and predictor pairing, chunks, the
  /// encoder's own).
  static ModelConfig fromConfig(const ConfigNode& node);
  /// Every knob, except the encoder-specific ones where the encoder does not read them (so that the configs, and
  /// hashes, of every other architecture stay as they were).
  nlohmann::json toJson() const;
  /// Inverse of toJson(); the keys every checkpoint has are required.
  static ModelConfig fromJson(const nlohmann::json& j);
};

/// Encoder + K predictors. Created by `makeWorldModel`.
class WorldModelImpl : public torch::nn::Module
{
public:
  explicit WorldModelImpl(const ModelConfig& config);
  /// A model from custom components (new architectures, tests). `config` still describes the action size.
  WorldModelImpl(const ModelConfig& config, std::shared_ptr<EncoderImpl> encoder,
                 std::vector<std::shared_ptr<PredictorImpl>> predictors);

  const ModelConfig& config() const { return config_; }
  std::vector<int64_t> latentShape() const { return encoder_->latentShape(); }
  int64_t latentNumel() const;
  /// Leading values of a flattened latent that planning costs compare (EncoderImpl::costDims; all when it is 0).
  int64_t costDims() const;
  int ensembleSize() const { return static_cast<int>(predictors_.size()); }
  /// Actions per predictor call (ModelConfig::action_chunk).
  int actionChunk() const { return config_.action_chunk; }

  /// Encodes [N, C, H, W] observations to [N, latent...].
  torch::Tensor encode(const torch::Tensor& obs, const torch::Tensor& proprio = {});
  /// One predictor call of member `k`: `a` is [N, A * action_chunk] (the chunk's actions, oldest first).
  torch::Tensor predict(int k, const torch::Tensor& z, const torch::Tensor& a);
  /// Open-loop rollout of member `k`: `z0` [N, latent...], `actions` [T, N, A] -> [T / c + 1, N, latent...] with
  /// c = action_chunk (row i = the latent after i * c actions; row 0 = z0). T must be a multiple of c.
  torch::Tensor rollout(int k, const torch::Tensor& z0, const torch::Tensor& actions);
  /// Every member's rollout: [K, T / c + 1, N, latent...].
  torch::Tensor rolloutAll(const torch::Tensor& z0, const torch::Tensor& actions);

  std::shared_ptr<EncoderImpl> encoder() { return encoder_; }
  std::shared_ptr<PredictorImpl> predictor(int k) { return predictors_.at(static_cast<size_t>(k)); }
  /// Parameter counts (shared parameters counted once).
  int64_t encoderParameters() const;
  int64_t totalParameters() const;

private:
  ModelConfig config_;
  std::shared_ptr<EncoderImpl> encoder_;
  std::vector<std::shared_ptr<PredictorImpl>> predictors_;
};
TORCH_MODULE(WorldModel);

/// Builds the model described by `config` (throws ConfigError on an unknown or inconsistent architecture).
WorldModel makeWorldModel(const ModelConfig& config);

/// Number of elements of a parameter list.
int64_t countParameters(const std::vector<torch::Tensor>& params);

/// One step of a rollout: the next states from states [N, ...] and one chunk of actions [N, chunk * A].
using PredictFn = std::function<torch::Tensor(const torch::Tensor& z, const torch::Tensor& a)>;

/// The open-loop rollout every dynamics model runs: `predict` once per chunk of `chunk` actions of `actions`
/// [T, N, A] (T a multiple of chunk, else std::invalid_argument with `context` appended), from `z0` [N, ...].
/// Returns [T / chunk + 1, N, ...], z0 first.
torch::Tensor rolloutInChunks(const torch::Tensor& z0, const torch::Tensor& actions, int64_t chunk,
                              const PredictFn& predict, const std::string& context);

}  // namespace model
}  // namespace pldm
