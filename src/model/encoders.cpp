// Every encoder architecture, and the encoder registry (pldm/model/registry.h).

#include "blocks.h"
#include "pldm/model/registry.h"

#include <fmt/format.h>

#include <utility>

namespace pldm
{
namespace model
{
namespace nn = torch::nn;

namespace
{
using namespace detail;  // the blocks both model files build from (blocks.h)

/// The maze encoders' velocity input, checked to be [n, dim] and cast to `like`'s dtype; `who` names the encoder.
torch::Tensor checkedProprio(const char* who, const torch::Tensor& proprio, int64_t n, int64_t dim,
                             const torch::Tensor& like)
{
  if (!proprio.defined() || proprio.dim() != 2 || proprio.size(1) != dim || proprio.size(0) != n)
    throw std::invalid_argument(fmt::format("{} encoder: expected proprio [{}, {}]", who, n, dim));
  return proprio.to(like.dtype());
}

/// A [N, D] vector broadcast to constant [N, D, side, side] planes (the reference's Expander2D).
torch::Tensor constantPlanes(const torch::Tensor& v, int64_t side)
{
  return v.view({v.size(0), v.size(1), 1, 1}).expand({-1, -1, side, side});
}

// ---------------------------------------------------------------------------------------------------------------
// Two-Rooms, faithful: IMPALA-small (reference pldm/models/encoders/impala.py), 2x65x65 -> 512.

/// Post-activation residual block: y = ReLU(x + conv(ReLU(conv(x)))).
struct ResBlockImpl : nn::Module
{
  explicit ResBlockImpl(int c)
    : conv0(register_module("conv0", nn::Conv2d(nn::Conv2dOptions(c, c, 3).padding(1))))
    , conv1(register_module("conv1", nn::Conv2d(nn::Conv2dOptions(c, c, 3).padding(1))))
  {
  }
  torch::Tensor forward(const torch::Tensor& x) { return torch::relu(x + conv1(torch::relu(conv0(x)))); }
  nn::Conv2d conv0, conv1;
};
TORCH_MODULE(ResBlock);

struct ImpalaStackImpl : nn::Module
{
  ImpalaStackImpl(int in, int out)
    : conv(register_module("conv", nn::Conv2d(nn::Conv2dOptions(in, out, 3).padding(1))))
    , pool(register_module("pool", nn::MaxPool2d(nn::MaxPool2dOptions(3).stride(2).padding(1))))
    , res0(register_module("res0", ResBlock(out)))
    , res1(register_module("res1", ResBlock(out)))
  {
  }
  torch::Tensor forward(const torch::Tensor& x) { return res1(res0(pool(conv(x)))); }
  nn::Conv2d conv;
  nn::MaxPool2d pool;
  ResBlock res0, res1;
};
TORCH_MODULE(ImpalaStack);

int convOut(int n, int k, int s, int p)
{
  return (n + 2 * p - k) / s + 1;
}

class ImpalaEncoder : public EncoderImpl
{
public:
  ImpalaEncoder(const ModelConfig& c, nn::LayerNorm ln)
  {
    s0_ = register_module("stack0", ImpalaStack(c.input_channels, 16));
    s1_ = register_module("stack1", ImpalaStack(16, 32));
    s2_ = register_module("stack2", ImpalaStack(32, 32));
    int n = c.image_size;
    for (int i = 0; i < 3; ++i)
      n = convOut(n, 3, 2, 1);
    fc_ = register_module("fc", nn::Linear(32 * n * n, c.latent_dim));
    ln_ = register_module("ln", ln);
    dim_ = c.latent_dim;
  }
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor&) override
  {
    auto x = s2_(s1_(s0_(obs)));
    x = torch::relu(x).flatten(1);  // (C, H, W) order: matches the reference's flatten
    return ln_(fc_(x));
  }
  std::vector<int64_t> latentShape() const override { return {dim_}; }
  std::shared_ptr<nn::Module> sharedOutputNorm() const override { return ln_.ptr(); }

private:
  ImpalaStack s0_{nullptr}, s1_{nullptr}, s2_{nullptr};
  nn::Linear fc_{nullptr};
  nn::LayerNorm ln_{nullptr};
  int64_t dim_ = 0;
};

// ---------------------------------------------------------------------------------------------------------------
// The trunk fast_cnn and maze_cnn share: two strided convs (5 / 3, then 3 / 2; widths fast_channels / 2 and
// fast_channels) and a linear map to the latent, which ends in the (shared) final LayerNorm.
class StridedCnnEncoder : public EncoderImpl
{
public:
  StridedCnnEncoder(const ModelConfig& c, nn::LayerNorm ln)
  {
    const int w = c.fast_channels;
    conv0_ = register_module("conv0", nn::Conv2d(nn::Conv2dOptions(c.input_channels, w / 2, 5).stride(3)));
    conv1_ = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(w / 2, w, 3).stride(2)));
    const int n = convOut(convOut(c.image_size, 5, 3, 0), 3, 2, 0);
    fc_ = register_module("fc", nn::Linear(w * n * n, c.latent_dim));
    ln_ = register_module("ln", ln);
  }
  std::shared_ptr<nn::Module> sharedOutputNorm() const override { return ln_.ptr(); }

protected:
  /// The LayerNorm-ed latent of images `x`, [N, latent_dim].
  torch::Tensor trunk(const torch::Tensor& x)
  {
    auto h = torch::relu(conv0_(x));
    h = torch::relu(conv1_(h));
    return ln_(fc_(h.flatten(1)));
  }

private:
  nn::Conv2d conv0_{nullptr}, conv1_{nullptr};
  nn::Linear fc_{nullptr};
  nn::LayerNorm ln_{nullptr};
};

// ---------------------------------------------------------------------------------------------------------------
// Two-Rooms, ours: a small strided CNN to a low-dimensional latent (see docs/models.md for the measurements).
class FastCnnEncoder : public StridedCnnEncoder
{
public:
  // Two strided convs (65 -> 21 -> 10) then a linear map: ~0.9 MMAC per frame against IMPALA's ~61 MFLOP.
  FastCnnEncoder(const ModelConfig& c, nn::LayerNorm ln) : StridedCnnEncoder(c, std::move(ln)), dim_(c.latent_dim) {}
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor&) override { return trunk(obs); }
  std::vector<int64_t> latentShape() const override { return {dim_}; }

private:
  int64_t dim_ = 0;
};

// ---------------------------------------------------------------------------------------------------------------
// Diverse PointMaze, ours: a small strided CNN on the raw RGB frame to a low-dimensional LayerNorm-ed latent, with
// the raw velocity appended (the reference gives velocity to the model separately, as planes; a flat latent takes
// it as 2 values). Planning cost is then a [500 x 100]-step MLP rollout instead of conv maps (docs/envs/point_maze.md).
class MazeCnnEncoder : public StridedCnnEncoder
{
public:
  // 64 -> 20 -> 9 (as fast_cnn): ~0.9 MMAC per frame against MeNet6's ~13 MMAC.
  MazeCnnEncoder(const ModelConfig& c, nn::LayerNorm ln)
    : StridedCnnEncoder(c, std::move(ln)), dim_(c.latent_dim), proprio_(c.proprio_dim)
  {
  }
  /// `obs` holds raw 0..255 pixel values (the maze's identity normaliser); scaled here so that the first layer
  /// starts in a sane range. `proprio` is the raw velocity [N, proprio_dim].
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor& proprio) override
  {
    auto z = trunk(obs * (1.0 / 255.0));
    if (proprio_ == 0)
      return z;
    return torch::cat({z, checkedProprio("maze_cnn", proprio, obs.size(0), proprio_, z)}, 1);
  }
  std::vector<int64_t> latentShape() const override { return {dim_ + proprio_}; }

private:
  int64_t dim_, proprio_;
};

// ---------------------------------------------------------------------------------------------------------------
// Diverse PointMaze, faithful: MeNet6 (3x64x64 -> 16x26x26) + velocity planes; residual conv predictor.
class MeNet6Encoder : public EncoderImpl
{
public:
  explicit MeNet6Encoder(const ModelConfig& c) : proprio_(c.proprio_dim)
  {
    auto conv = [&](const char* name, int in, int out, int k, int s, int p) {
      return register_module(name, nn::Conv2d(nn::Conv2dOptions(in, out, k).stride(s).padding(p)));
    };
    auto gn = [&](const char* name, int ch) {
      return register_module(name, nn::GroupNorm(nn::GroupNormOptions(ch / 4, ch)));
    };
    c0_ = conv("conv0", c.input_channels, 16, 5, 1, 0);
    g0_ = gn("gn0", 16);
    c1_ = conv("conv1", 16, 32, 5, 2, 0);
    g1_ = gn("gn1", 32);
    c2_ = conv("conv2", 32, 32, 3, 1, 0);
    g2_ = gn("gn2", 32);
    c3_ = conv("conv3", 32, 32, 3, 1, 1);
    g3_ = gn("gn3", 32);
    c4_ = conv("conv4", 32, 16, 1, 1, 0);
    side_ = convOut(convOut(convOut(c.image_size, 5, 1, 0), 5, 2, 0), 3, 1, 0);
  }
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor& proprio) override
  {
    auto x = torch::relu(g0_(c0_(obs)));
    x = torch::relu(g1_(c1_(x)));
    x = torch::relu(g2_(c2_(x)));
    x = torch::relu(g3_(c3_(x)));
    x = c4_(x);
    if (proprio_ == 0)
      return x;
    return torch::cat({x, constantPlanes(checkedProprio("menet6", proprio, obs.size(0), proprio_, x), side_)}, 1);
  }
  std::vector<int64_t> latentShape() const override { return {16 + proprio_, side_, side_}; }

private:
  nn::Conv2d c0_{nullptr}, c1_{nullptr}, c2_{nullptr}, c3_{nullptr}, c4_{nullptr};
  nn::GroupNorm g0_{nullptr}, g1_{nullptr}, g2_{nullptr}, g3_{nullptr};
  int64_t proprio_ = 0, side_ = 0;
};

// ---------------------------------------------------------------------------------------------------------------
// Diverse PointMaze, ours: a small spatial latent with one pixel per maze cell (the crop shows the 6 x 6 grid
// exactly), so that a 3x3 conv predictor sees each cell's walls locally, as MeNet6 + conv do, at a planning cost
// close to the flat MLP's instead of ~400x it (docs/envs/point_maze.md).
class MazeSpatialEncoder : public EncoderImpl
{
public:
  explicit MazeSpatialEncoder(const ModelConfig& c)
    : channels_(c.spatial_channels), proprio_(c.proprio_dim), side_(c.spatial_side), s2d_(c.spatial_pool == "s2d")
  {
    const int w = c.fast_channels;
    // 64 -> 32 -> 16 -> 16, then an average pool onto the cell grid and a 1x1 conv to the latent channels (avg), or
    // onto a grid twice as fine and a 2x2 stride-2 conv (s2d): an average over a whole cell forgets where in the cell
    // the agent is, and the predictor needs that to tell when it meets a wall.
    conv0_ = register_module("conv0", nn::Conv2d(nn::Conv2dOptions(c.input_channels, w / 2, 4).stride(2).padding(1)));
    conv1_ = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(w / 2, w, 4).stride(2).padding(1)));
    conv2_ = register_module("conv2", nn::Conv2d(nn::Conv2dOptions(w, w, 3).padding(1)));
    conv3_ = register_module("conv3", s2d_ ? nn::Conv2d(nn::Conv2dOptions(w, c.spatial_channels, 2).stride(2))
                                           : nn::Conv2d(nn::Conv2dOptions(w, c.spatial_channels, 1)));
  }
  /// `obs` holds raw 0..255 pixels (scaled here); `proprio` the raw velocity [N, proprio_dim], broadcast to planes.
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor& proprio) override
  {
    auto x = torch::relu(conv0_(obs * (1.0 / 255.0)));
    x = torch::relu(conv1_(x));
    x = torch::relu(conv2_(x));
    const int64_t grid = s2d_ ? 2 * side_ : side_;
    auto z = conv3_(torch::adaptive_avg_pool2d(x, {grid, grid}));
    if (proprio_ == 0)
      return z;
    return torch::cat({z, constantPlanes(checkedProprio("maze_spatial", proprio, obs.size(0), proprio_, z), side_)}, 1);
  }
  std::vector<int64_t> latentShape() const override { return {channels_ + proprio_, side_, side_}; }

private:
  int64_t channels_, proprio_, side_;
  bool s2d_;
  nn::Conv2d conv0_{nullptr}, conv1_{nullptr}, conv2_{nullptr}, conv3_{nullptr};
};

// ---------------------------------------------------------------------------------------------------------------
// Diverse PointMaze, ours: a flat latent plus a keypoint and a wall map, for a predictor that sees the walls around
// the agent. Flat latent: [obs (latent_dim), keypoint (2), velocity (proprio_dim), map (spatial_channels x side x
// side)]. The keypoint is a spatial softmax over a feature map (its expected image position); the map is the same
// features through a 1x1 conv. The predictor reads the map at the keypoint, so what it learns about a wall next to
// the agent holds in any layout (the flat model must learn each training layout's walls as a whole).
// kKeypointScale and kGlimpse are in blocks.h (the predictor reads them too).

class MazeGlimpseEncoder : public EncoderImpl
{
public:
  MazeGlimpseEncoder(const ModelConfig& c, nn::LayerNorm ln)
    : dim_(c.latent_dim), proprio_(c.proprio_dim), map_channels_(c.spatial_channels), side_(c.spatial_side),
      own_obs_(c.glimpse_obs == "maze_cnn")
  {
    const int w = c.fast_channels;
    if (own_obs_)
    {
      // The obs part is maze_cnn's (64 -> 20 -> 9, fc); the keypoint trunk is a quarter as wide: 64 -> 32 -> 16.
      obs0_ = register_module("obs0", nn::Conv2d(nn::Conv2dOptions(c.input_channels, w / 2, 5).stride(3)));
      obs1_ = register_module("obs1", nn::Conv2d(nn::Conv2dOptions(w / 2, w, 3).stride(2)));
      const int n = convOut(convOut(c.image_size, 5, 3, 0), 3, 2, 0);
      fc_ = register_module("fc", nn::Linear(w * n * n, c.latent_dim));
      const int k = w / 4;
      conv0_ = register_module("conv0", nn::Conv2d(nn::Conv2dOptions(c.input_channels, k, 4).stride(2).padding(1)));
      conv1_ = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(k, k, 4).stride(2).padding(1)));
      heat_ = register_module("heat", nn::Conv2d(nn::Conv2dOptions(k, 1, 1)));
      map_ = register_module("map", nn::Conv2d(nn::Conv2dOptions(k, c.spatial_channels, 1)));
    }
    else
    {
      // 64 -> 32 -> 16 -> 16 (as maze_spatial), pooled to `side` for the keypoint and the map, to 8 x 8 for the obs.
      conv0_ = register_module("conv0", nn::Conv2d(nn::Conv2dOptions(c.input_channels, w / 2, 4).stride(2).padding(1)));
      conv1_ = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(w / 2, w, 4).stride(2).padding(1)));
      conv2_ = register_module("conv2", nn::Conv2d(nn::Conv2dOptions(w, w, 3).padding(1)));
      heat_ = register_module("heat", nn::Conv2d(nn::Conv2dOptions(w, 1, 1)));
      map_ = register_module("map", nn::Conv2d(nn::Conv2dOptions(w, c.spatial_channels, 1)));
      fc_ = register_module("fc", nn::Linear(w * 8 * 8, c.latent_dim));
    }
    ln_ = register_module("ln", ln);
    coords_ = register_buffer("coords", torch::linspace(-1.0, 1.0, side_));
  }
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor& proprio) override
  {
    const int64_t n = obs.size(0);
    const auto scaled = obs * (1.0 / 255.0);
    auto x = torch::relu(conv0_(scaled));
    x = torch::relu(conv1_(x));
    torch::Tensor o;
    if (own_obs_)
    {
      o = ln_(fc_(torch::relu(obs1_(torch::relu(obs0_(scaled)))).flatten(1)));
    }
    else
    {
      x = torch::relu(conv2_(x));
      o = ln_(fc_(torch::adaptive_avg_pool2d(x, {8, 8}).flatten(1)));
    }
    const auto grid = torch::adaptive_avg_pool2d(x, {side_, side_});
    // Spatial softmax: p [n, side (rows = y), side (cols = x)]; keypoint (x, y) in grid_sample's convention.
    const auto p = torch::softmax(heat_(grid).view({n, side_ * side_}), 1).view({n, side_, side_});
    const auto kx = (p.sum(1) * coords_).sum(1, true), ky = (p.sum(2) * coords_).sum(1, true);
    std::vector<torch::Tensor> parts = {o, torch::cat({kx, ky}, 1) * kKeypointScale};
    if (proprio_ > 0)
      parts.push_back(checkedProprio("maze_glimpse", proprio, n, proprio_, o));
    parts.push_back(map_(grid).flatten(1));
    return torch::cat(parts, 1);
  }
  std::vector<int64_t> latentShape() const override { return {dim_ + 2 + proprio_ + map_channels_ * side_ * side_}; }
  int64_t costDims() const override { return dim_ + 2 + proprio_; }
  std::shared_ptr<nn::Module> sharedOutputNorm() const override { return ln_.ptr(); }

private:
  int64_t dim_, proprio_, map_channels_, side_;
  bool own_obs_;
  nn::Conv2d conv0_{nullptr}, conv1_{nullptr}, conv2_{nullptr}, heat_{nullptr}, map_{nullptr};
  nn::Conv2d obs0_{nullptr}, obs1_{nullptr};
  nn::Linear fc_{nullptr};
  nn::LayerNorm ln_{nullptr};
  torch::Tensor coords_;
};

// ---------------------------------------------------------------------------------------------------------------
// Ant U-Maze, faithful (paper listing): xy -> 256-d embedding (ModelConfig::xy_embed), the other state dims
// passed through a non-affine LayerNorm; predictor MLP with Mish; the xy part's output LayerNorm shared.
// PartialLayerNorm is in blocks.h.

class AntEncoder : public EncoderImpl
{
public:
  AntEncoder(const ModelConfig& c, PartialLayerNorm out_ln) : embed_(c.xy_embed), rest_(c.proprio_dim)
  {
    fc0_ = register_module("fc0", nn::Linear(2, 32));
    ln0_ = register_module("ln0", nn::LayerNorm(nn::LayerNormOptions({32})));
    fc1_ = register_module("fc1", nn::Linear(32, embed_));
    out_ln_ = register_module("out_ln", out_ln);
  }
  /// `obs` is the state [N, 2 + proprio_dim]: xy first.
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor&) override
  {
    auto xy = obs.narrow(1, 0, 2);
    auto e = fc1_(mishAct(ln0_(fc0_(xy))));
    return out_ln_->forward(torch::cat({e, obs.narrow(1, 2, rest_)}, 1));
  }
  std::vector<int64_t> latentShape() const override { return {embed_ + rest_}; }
  std::shared_ptr<nn::Module> sharedOutputNorm() const override { return out_ln_.ptr(); }

private:
  int64_t embed_, rest_;
  nn::Linear fc0_{nullptr}, fc1_{nullptr};
  nn::LayerNorm ln0_{nullptr};
  PartialLayerNorm out_ln_{nullptr};
};

/// impala and fast_cnn read images only (maze_cnn appends the velocity).
void requireNoProprio(const ModelConfig& c)
{
  if (c.proprio_dim != 0)
    throw ConfigError(fmt::format("model.proprio_dim = {}: encoder {} takes no proprioception (maze_cnn does)",
                                  c.proprio_dim, c.encoder));
}

/// The final LayerNorm of a flat latent, made before the encoder and shared with its predictors (tie_ln).
nn::LayerNorm finalLayerNorm(const ModelConfig& c)
{
  return nn::LayerNorm(nn::LayerNormOptions({c.latent_dim}));
}

/// An encoder made from the config alone.
template <typename Encoder>
std::shared_ptr<EncoderImpl> makeEncoder(const ModelConfig& c)
{
  return std::make_shared<Encoder>(c);
}

/// An encoder whose flat latent ends in finalLayerNorm.
template <typename Encoder>
std::shared_ptr<EncoderImpl> makeNormedEncoder(const ModelConfig& c)
{
  return std::make_shared<Encoder>(c, finalLayerNorm(c));
}

/// A Two-Rooms image encoder (no proprioception) with a flat latent, which either flat predictor takes.
template <typename Encoder>
EncoderEntry flatEncoder(const std::string& name)
{
  return {name,
          [](const ModelConfig& c) {
            requireNoProprio(c);
            return makeNormedEncoder<Encoder>(c);
          },
          {"gru", "mlp"},
          "mlp",
          {},
          {}};
}

}  // namespace

EncoderRegistry& encoderRegistry()
{
  // Filled on first use, so that no static initialiser order matters; never destroyed, so that a model released at
  // exit may still look its entries up.
  static EncoderRegistry* registry = [] {
    auto* r = new EncoderRegistry("encoder");
    // {name, make, predictors, default_predictor, also_builds, check}; the order is the one config errors list.
    r->add(flatEncoder<ImpalaEncoder>("impala"));
    r->add(flatEncoder<FastCnnEncoder>("fast_cnn"));
    r->add({"menet6", makeEncoder<MeNet6Encoder>, {"conv"}, "conv", {}, {}});
    r->add({"maze_cnn", makeNormedEncoder<MazeCnnEncoder>, {"mlp"}, "mlp", {"gru"}, {}});
    r->add({"maze_spatial", makeEncoder<MazeSpatialEncoder>, {"cell_conv", "cell_pool"}, "cell_conv", {}, {}});
    r->add({"maze_glimpse",
            makeNormedEncoder<MazeGlimpseEncoder>,
            {"glimpse"},
            "glimpse",
            {},
            [](const ModelConfig& c, const ConfigNode& n) {
              if (c.spatial_side < kGlimpse)
                n.fail("spatial_side", fmt::format("= {}: maze_glimpse's map must be at least {} wide (its glimpse)",
                                                   c.spatial_side, kGlimpse));
            }});
    r->add({"ant_mlp",
            [](const ModelConfig& c) -> std::shared_ptr<EncoderImpl> {
              return std::make_shared<AntEncoder>(c, PartialLayerNorm(c.xy_embed, c.proprio_dim));
            },
            {"ant_mlp", "ant_residual"},
            "ant_mlp",
            {},
            {}});
    return r;
  }();
  return *registry;
}

}  // namespace model
}  // namespace pldm
