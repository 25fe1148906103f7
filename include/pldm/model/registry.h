#pragma once
/// @file registry.h
/// The world model's architecture registries: every encoder and predictor that `model.encoder` and
/// `model.predictor` may name, and which predictors may follow which encoder. WorldModel(const ModelConfig&) and
/// ModelConfig::fromConfig read them; a new architecture is one encoderRegistry().add (and predictorRegistry().add)
/// call, made before any thread builds a model.
///
/// A model is built as: the encoder's factory, then `ensemble` calls of the predictor's factory, in that order
/// (parameter initialisation draws from torch's RNG in construction order).

#include "pldm/common/registry.h"
#include "pldm/model/world_model.h"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace pldm
{
class ConfigNode;

namespace model
{
/// A registered encoder.
struct EncoderEntry
{
  std::string name;  ///< the `model.encoder` value
  /// The encoder of `config`. Throws ConfigError for a config it cannot take. Any module it shares with its
  /// predictors (a final LayerNorm) is made here and handed out by EncoderImpl::sharedOutputNorm.
  std::function<std::shared_ptr<EncoderImpl>(const ModelConfig& config)> make;
  /// Predictors a config may pair with this encoder (ModelConfig::fromConfig rejects the others), in the order
  /// errors list them.
  std::vector<std::string> predictors;
  /// What WorldModel builds when the config names a predictor outside `predictors` and `also_builds`: a
  /// ModelConfig made in code keeps the default predictor ("gru") whatever its encoder.
  std::string default_predictor;
  /// Predictors WorldModel builds when a config made in code names them, though fromConfig rejects the pairing
  /// (maze_cnn builds gru, as it always has). Empty for new encoders.
  std::vector<std::string> also_builds;
  /// Further checks of a `model:` section with this encoder (`node` is that section, for ConfigNode::fail); run
  /// by fromConfig after the pairing check. May be empty.
  std::function<void(const ModelConfig& config, const ConfigNode& node)> check;
};

/// A registered predictor.
struct PredictorEntry
{
  std::string name;  ///< the `model.predictor` value
  /// One ensemble member for `config`, after `encoder` (built from the same config): a predictor that shares the
  /// encoder's output normalisation takes it from EncoderImpl::sharedOutputNorm. Throws ConfigError for a config
  /// it cannot take.
  std::function<std::shared_ptr<PredictorImpl>(const ModelConfig& config, const EncoderImpl& encoder)> make;
  /// Takes ModelConfig::action_chunk actions per call; the others take one (fromConfig rejects action_chunk > 1).
  bool action_chunks = false;
};

using EncoderRegistry = Registry<EncoderEntry>;
using PredictorRegistry = Registry<PredictorEntry>;

/// The process-wide encoder registry, holding impala, fast_cnn, menet6, maze_cnn, maze_spatial, maze_glimpse and
/// ant_mlp from the first call (in that order, which config errors list).
EncoderRegistry& encoderRegistry();
/// The process-wide predictor registry, holding gru, mlp, conv, cell_conv, cell_pool, glimpse, ant_mlp and
/// ant_residual from the first call.
PredictorRegistry& predictorRegistry();

}  // namespace model
}  // namespace pldm
