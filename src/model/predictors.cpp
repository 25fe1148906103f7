// Every predictor architecture, and the predictor registry (pldm/model/registry.h).

#include "blocks.h"
#include "pldm/model/registry.h"

#include <fmt/format.h>

namespace pldm
{
namespace model
{
namespace nn = torch::nn;

namespace
{
using namespace detail;  // the blocks both model files build from (blocks.h)

// ---------------------------------------------------------------------------------------------------------------
// Two-Rooms, faithful: 1-layer GRU, h_{t+1} = LN(GRUCell(a_t, h_t)), the LN shared with the encoder.
class GruPredictor : public PredictorImpl
{
public:
  GruPredictor(const ModelConfig& c, nn::LayerNorm shared_ln)
  {
    cell_ = register_module("gru", nn::GRUCell(nn::GRUCellOptions(c.action_dim, c.latent_dim)));
    if (c.tie_ln)
      ln_ = shared_ln;  // not registered here: it is the encoder's parameter
    else
      ln_ = register_module("ln", nn::LayerNorm(nn::LayerNormOptions({c.latent_dim})));
  }
  torch::Tensor forward(const torch::Tensor& z, const torch::Tensor& a) override { return ln_(cell_(a, z)); }

private:
  nn::GRUCell cell_{nullptr};
  nn::LayerNorm ln_{nullptr};
};

/// Residual MLP predictor: z' = LN(z + MLP([z, a])). With proprio dims (maze_cnn latents [obs, velocity]) the
/// LayerNorm covers only the observation part; the velocity part is a plain residual (it is a raw physical value).
class MlpPredictor : public PredictorImpl
{
public:
  MlpPredictor(const ModelConfig& c, nn::LayerNorm shared_ln) : obs_dim_(c.latent_dim), proprio_(c.proprio_dim)
  {
    const int d = c.latent_dim + static_cast<int>(proprio_);
    fc0_ = register_module("fc0", nn::Linear(d + c.action_dim * c.action_chunk, c.hidden));
    fc1_ = register_module("fc1", nn::Linear(c.hidden, c.hidden));
    fc2_ = register_module("fc2", nn::Linear(c.hidden, d));
    if (c.tie_ln)
      ln_ = shared_ln;
    else
      ln_ = register_module("ln", nn::LayerNorm(nn::LayerNormOptions({c.latent_dim})));
  }
  torch::Tensor forward(const torch::Tensor& z, const torch::Tensor& a) override
  {
    auto h = torch::relu(fc0_(torch::cat({z, a}, 1)));
    h = torch::relu(fc1_(h));
    const auto next = z + fc2_(h);
    if (proprio_ == 0)
      return ln_(next);
    return torch::cat({ln_(next.narrow(1, 0, obs_dim_)), next.narrow(1, obs_dim_, proprio_)}, 1);
  }

private:
  int64_t obs_dim_, proprio_;
  nn::Linear fc0_{nullptr}, fc1_{nullptr}, fc2_{nullptr};
  nn::LayerNorm ln_{nullptr};
};

// ---------------------------------------------------------------------------------------------------------------
// Diverse PointMaze, faithful: MeNet6's residual conv predictor on [latent, action planes].
class ConvPredictor : public PredictorImpl
{
public:
  explicit ConvPredictor(const ModelConfig& c) : channels_(16 + c.proprio_dim), action_dim_(c.action_dim)
  {
    c0_ = register_module("conv0", nn::Conv2d(nn::Conv2dOptions(channels_ + action_dim_, 32, 3).padding(1)));
    g0_ = register_module("gn0", nn::GroupNorm(nn::GroupNormOptions(4, 32)));
    c1_ = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(32, 32, 3).padding(1)));
    g1_ = register_module("gn1", nn::GroupNorm(nn::GroupNormOptions(4, 32)));
    c2_ = register_module("conv2", nn::Conv2d(nn::Conv2dOptions(32, channels_, 3).padding(1)));
  }
  torch::Tensor forward(const torch::Tensor& z, const torch::Tensor& a) override
  {
    const auto planes = a.view({a.size(0), action_dim_, 1, 1}).expand({-1, -1, z.size(2), z.size(3)});
    auto h = torch::relu(g0_(c0_(torch::cat({z, planes}, 1))));
    h = torch::relu(g1_(c1_(h)));
    return z + c2_(h);
  }

private:
  int64_t channels_, action_dim_;
  nn::Conv2d c0_{nullptr}, c1_{nullptr}, c2_{nullptr};
  nn::GroupNorm g0_{nullptr}, g1_{nullptr};
};

// ---------------------------------------------------------------------------------------------------------------
// Diverse PointMaze, ours: maze_spatial's predictors on the one-pixel-per-cell grid.

/// Residual cell-grid predictor: z' = z + conv1x1(ReLU(conv3x3([z, action planes]))). Each cell's update sees only
/// its 3x3 neighbourhood; the agent moves at most ~0.2 cells per agent step, so that is all the dynamics needs.
class CellConvPredictor : public PredictorImpl
{
public:
  explicit CellConvPredictor(const ModelConfig& c)
    : channels_(c.spatial_channels + c.proprio_dim), action_dim_(c.action_dim)
  {
    c0_ = register_module("conv0", nn::Conv2d(nn::Conv2dOptions(channels_ + action_dim_, c.hidden, 3).padding(1)));
    c1_ = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(c.hidden, channels_, 1)));
  }
  torch::Tensor forward(const torch::Tensor& z, const torch::Tensor& a) override
  {
    const auto planes = a.view({a.size(0), action_dim_, 1, 1}).expand({-1, -1, z.size(2), z.size(3)});
    return z + c1_(torch::relu(c0_(torch::cat({z, planes}, 1))));
  }

private:
  int64_t channels_, action_dim_;
  nn::Conv2d c0_{nullptr}, c1_{nullptr};
};

/// Cell-grid predictor with a global velocity: the grid is updated as in cell_conv, and the velocity, one vector
/// (held as constant planes in the latent), is updated from itself, the action and the grid's features averaged
/// over all cells. The agent fills one or two cells, so that average carries its local wall context to the
/// velocity, which no 3x3 update of velocity planes can do (each cell would see only its own neighbourhood).
class CellPoolPredictor : public PredictorImpl
{
public:
  explicit CellPoolPredictor(const ModelConfig& c)
    : obs_(c.spatial_channels), proprio_(c.proprio_dim), action_dim_(c.action_dim)
  {
    if (proprio_ == 0)
      throw ConfigError("model.predictor = cell_pool needs model.proprio_dim > 0 (it updates the velocity)");
    c0_ = register_module("conv0", nn::Conv2d(nn::Conv2dOptions(obs_ + proprio_ + action_dim_, c.hidden, 3).padding(1)));
    c1_ = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(c.hidden, obs_, 1)));
    v0_ = register_module("vel0", nn::Linear(c.hidden + proprio_ + action_dim_, 2 * c.hidden));
    v1_ = register_module("vel1", nn::Linear(2 * c.hidden, proprio_));
  }
  torch::Tensor forward(const torch::Tensor& z, const torch::Tensor& a) override
  {
    const int64_t n = z.size(0), hh = z.size(2), ww = z.size(3);
    const auto planes = a.view({n, action_dim_, 1, 1}).expand({-1, -1, hh, ww});
    const auto h = torch::relu(c0_(torch::cat({z, planes}, 1)));
    const auto obs = z.narrow(1, 0, obs_) + c1_(h);
    const auto v = z.narrow(1, obs_, proprio_).mean({2, 3});  // the planes are constant: their mean is the vector
    const auto dv = v1_(torch::relu(v0_(torch::cat({h.mean({2, 3}), v, a}, 1))));
    return torch::cat({obs, (v + dv).view({n, proprio_, 1, 1}).expand({-1, -1, hh, ww})}, 1);
  }

private:
  int64_t obs_, proprio_, action_dim_;
  nn::Conv2d c0_{nullptr}, c1_{nullptr};
  nn::Linear v0_{nullptr}, v1_{nullptr};
};

// ---------------------------------------------------------------------------------------------------------------
// Diverse PointMaze, ours: maze_glimpse's predictor (see encoders.cpp for the latent's layout).

/// Residual MLP on [obs, keypoint, velocity, action, glimpse of the map at the keypoint]; it updates the obs part
/// (through the encoder's LayerNorm), the keypoint and the velocity, and carries the map unchanged (walls do not move).
class GlimpsePredictor : public PredictorImpl
{
public:
  GlimpsePredictor(const ModelConfig& c, nn::LayerNorm shared_ln)
    : obs_(c.latent_dim), proprio_(c.proprio_dim), map_channels_(c.spatial_channels), side_(c.spatial_side)
  {
    if (side_ < kGlimpse)
      throw ConfigError(fmt::format("model.spatial_side = {}: the glimpse predictor needs a map >= {} wide", side_,
                                    kGlimpse));
    const int64_t moving = obs_ + 2 + proprio_;
    fc0_ = register_module("fc0", nn::Linear(moving + c.action_dim + map_channels_ * kGlimpse * kGlimpse, c.hidden));
    fc1_ = register_module("fc1", nn::Linear(c.hidden, c.hidden));
    fc2_ = register_module("fc2", nn::Linear(c.hidden, moving));
    ln_ = c.tie_ln ? shared_ln : register_module("ln", nn::LayerNorm(nn::LayerNormOptions({c.latent_dim})));
    const double step = 2.0 / static_cast<double>(side_ - 1);
    const auto off = (torch::arange(kGlimpse, torch::kFloat) - (kGlimpse - 1) / 2.0) * step;
    // [1, G, G, 2] offsets (x, y), added to the keypoint.
    offsets_ = register_buffer("offsets", torch::stack(torch::meshgrid({off, off}, "xy"), -1).unsqueeze(0));
  }
  torch::Tensor forward(const torch::Tensor& z, const torch::Tensor& a) override
  {
    const int64_t n = z.size(0), moving = obs_ + 2 + proprio_;
    const auto kp = z.narrow(1, obs_, 2) * (1.0 / kKeypointScale);
    const auto map_flat = z.narrow(1, moving, map_channels_ * side_ * side_);
    const auto map = map_flat.reshape({n, map_channels_, side_, side_});
    const auto where = kp.view({n, 1, 1, 2}) + offsets_;
    namespace F = torch::nn::functional;
    const auto glimpse = F::grid_sample(map, where, F::GridSampleFuncOptions().align_corners(true).padding_mode(
                                                         torch::kBorder)).flatten(1);
    const auto head = z.narrow(1, 0, moving);
    auto h = torch::relu(fc0_(torch::cat({head, a, glimpse}, 1)));
    h = torch::relu(fc1_(h));
    const auto next = head + fc2_(h);
    return torch::cat({ln_(next.narrow(1, 0, obs_)), next.narrow(1, obs_, 2 + proprio_), map_flat}, 1);
  }

private:
  int64_t obs_, proprio_, map_channels_, side_;
  nn::Linear fc0_{nullptr}, fc1_{nullptr}, fc2_{nullptr};
  nn::LayerNorm ln_{nullptr};
  torch::Tensor offsets_;
};

// ---------------------------------------------------------------------------------------------------------------
// Ant U-Maze, faithful (paper listing): an MLP with Mish on [z, a]; the output normalisation is the encoder's.
class AntPredictor : public PredictorImpl
{
public:
  /// `residual`: ant_residual (ours) predicts z + MLP(z, a) under the shared LayerNorm instead of the paper's direct
  /// MLP(z, a): a 0.1 s step moves the ant a few cm, which a direct output resolves only to about half a metre.
  AntPredictor(const ModelConfig& c, PartialLayerNorm shared, bool residual) : residual_(residual)
  {
    const int64_t d = c.xy_embed + c.proprio_dim;
    fc0_ = register_module("fc0", nn::Linear(d + c.action_dim, c.hidden));
    ln0_ = register_module("ln0", nn::LayerNorm(nn::LayerNormOptions({c.hidden})));
    fc1_ = register_module("fc1", nn::Linear(c.hidden, c.hidden));
    ln1_ = register_module("ln1", nn::LayerNorm(nn::LayerNormOptions({c.hidden})));
    fc2_ = register_module("fc2", nn::Linear(c.hidden, d));
    out_ln_ = shared;  // owned by the encoder
  }
  torch::Tensor forward(const torch::Tensor& z, const torch::Tensor& a) override
  {
    auto h = mishAct(ln0_(fc0_(torch::cat({z, a}, 1))));
    h = mishAct(ln1_(fc1_(h)));
    return out_ln_(residual_ ? z + fc2_(h) : fc2_(h));
  }

private:
  bool residual_;
  nn::Linear fc0_{nullptr}, fc1_{nullptr}, fc2_{nullptr};
  nn::LayerNorm ln0_{nullptr}, ln1_{nullptr};
  PartialLayerNorm out_ln_{nullptr};
};

/// The encoder's final LayerNorm, for a predictor whose output LayerNorm is tied to it (ModelConfig::tie_ln);
/// a null holder when it is not tied (the predictor then registers its own).
nn::LayerNorm tiedLayerNorm(const ModelConfig& c, const EncoderImpl& encoder)
{
  if (!c.tie_ln)
    return nn::LayerNorm(nullptr);
  auto ln = std::dynamic_pointer_cast<nn::LayerNormImpl>(encoder.sharedOutputNorm());
  if (!ln)
    throw ConfigError(fmt::format("model.predictor = {} with model.tie_ln shares the encoder's final LayerNorm, and "
                                  "encoder {} has none (set tie_ln: false)",
                                  c.predictor, c.encoder));
  return nn::LayerNorm(ln);
}

/// ant_mlp's output normalisation, which the encoder owns.
PartialLayerNorm antOutputNorm(const ModelConfig& c, const EncoderImpl& encoder)
{
  auto norm = std::dynamic_pointer_cast<PartialLayerNormImpl>(encoder.sharedOutputNorm());
  if (!norm)
    throw ConfigError(fmt::format("model.predictor = {} shares ant_mlp's output normalisation, and encoder {} "
                                  "has none",
                                  c.predictor, c.encoder));
  return PartialLayerNorm(norm);
}
}  // namespace

PredictorRegistry& predictorRegistry()
{
  // Filled on first use, so that no static initialiser order matters; never destroyed, so that a model released at
  // exit may still look its entries up.
  static PredictorRegistry* registry = [] {
    auto* r = new PredictorRegistry("predictor");
    // {name, make, action_chunks}; the order is the one config errors list.
    r->add({"gru",
            [](const ModelConfig& c, const EncoderImpl& e) -> std::shared_ptr<PredictorImpl> {
              return std::make_shared<GruPredictor>(c, tiedLayerNorm(c, e));
            },
            false});
    r->add({"mlp",
            [](const ModelConfig& c, const EncoderImpl& e) -> std::shared_ptr<PredictorImpl> {
              return std::make_shared<MlpPredictor>(c, tiedLayerNorm(c, e));
            },
            true});
    r->add({"conv",
            [](const ModelConfig& c, const EncoderImpl&) -> std::shared_ptr<PredictorImpl> {
              return std::make_shared<ConvPredictor>(c);
            },
            false});
    r->add({"cell_conv",
            [](const ModelConfig& c, const EncoderImpl&) -> std::shared_ptr<PredictorImpl> {
              return std::make_shared<CellConvPredictor>(c);
            },
            false});
    r->add({"cell_pool",
            [](const ModelConfig& c, const EncoderImpl&) -> std::shared_ptr<PredictorImpl> {
              return std::make_shared<CellPoolPredictor>(c);
            },
            false});
    r->add({"glimpse",
            [](const ModelConfig& c, const EncoderImpl& e) -> std::shared_ptr<PredictorImpl> {
              return std::make_shared<GlimpsePredictor>(c, tiedLayerNorm(c, e));
            },
            false});
    r->add({"ant_mlp",
            [](const ModelConfig& c, const EncoderImpl& e) -> std::shared_ptr<PredictorImpl> {
              return std::make_shared<AntPredictor>(c, antOutputNorm(c, e), false);
            },
            false});
    r->add({"ant_residual",
            [](const ModelConfig& c, const EncoderImpl& e) -> std::shared_ptr<PredictorImpl> {
              return std::make_shared<AntPredictor>(c, antOutputNorm(c, e), true);
            },
            false});
    return r;
  }();
  return *registry;
}

}  // namespace model
}  // namespace pldm
