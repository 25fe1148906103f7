#include "pldm/model/world_model.h"

#include <fmt/format.h>

#include <set>

namespace pldm
{
namespace model
{
namespace nn = torch::nn;

namespace
{
torch::Tensor mishAct(const torch::Tensor& x)
{
  return x * torch::tanh(torch::nn::functional::softplus(x));
}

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

private:
  ImpalaStack s0_{nullptr}, s1_{nullptr}, s2_{nullptr};
  nn::Linear fc_{nullptr};
  nn::LayerNorm ln_{nullptr};
  int64_t dim_ = 0;
};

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

// ---------------------------------------------------------------------------------------------------------------
// Two-Rooms, ours: a small strided CNN to a low-dimensional latent (see docs/models.md for the measurements).
class FastCnnEncoder : public EncoderImpl
{
public:
  FastCnnEncoder(const ModelConfig& c, nn::LayerNorm ln)
  {
    // Two strided convs (65 -> 21 -> 10) then a linear map: ~0.9 MMAC per frame against IMPALA's ~61 MFLOP.
    const int w = c.fast_channels;
    conv0_ = register_module("conv0", nn::Conv2d(nn::Conv2dOptions(c.input_channels, w / 2, 5).stride(3)));
    conv1_ = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(w / 2, w, 3).stride(2)));
    const int n = convOut(convOut(c.image_size, 5, 3, 0), 3, 2, 0);
    fc_ = register_module("fc", nn::Linear(w * n * n, c.latent_dim));
    ln_ = register_module("ln", ln);
    dim_ = c.latent_dim;
  }
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor&) override
  {
    auto x = torch::relu(conv0_(obs));
    x = torch::relu(conv1_(x));
    return ln_(fc_(x.flatten(1)));
  }
  std::vector<int64_t> latentShape() const override { return {dim_}; }

private:
  nn::Conv2d conv0_{nullptr}, conv1_{nullptr};
  nn::Linear fc_{nullptr};
  nn::LayerNorm ln_{nullptr};
  int64_t dim_ = 0;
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
// Diverse PointMaze, ours: a small strided CNN on the raw RGB frame to a low-dimensional LayerNorm-ed latent, with
// the raw velocity appended (the reference gives velocity to the model separately, as planes; a flat latent takes
// it as 2 values). Planning cost is then a [500 x 100]-step MLP rollout instead of conv maps (docs/envs/point_maze.md).
class MazeCnnEncoder : public EncoderImpl
{
public:
  MazeCnnEncoder(const ModelConfig& c, nn::LayerNorm ln) : dim_(c.latent_dim), proprio_(c.proprio_dim)
  {
    // 64 -> 20 -> 9 (as fast_cnn): ~0.9 MMAC per frame against MeNet6's ~13 MMAC.
    const int w = c.fast_channels;
    conv0_ = register_module("conv0", nn::Conv2d(nn::Conv2dOptions(c.input_channels, w / 2, 5).stride(3)));
    conv1_ = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(w / 2, w, 3).stride(2)));
    const int n = convOut(convOut(c.image_size, 5, 3, 0), 3, 2, 0);
    fc_ = register_module("fc", nn::Linear(w * n * n, c.latent_dim));
    ln_ = register_module("ln", ln);
  }
  /// `obs` holds raw 0..255 pixel values (the maze's identity normaliser); scaled here so that the first layer
  /// starts in a sane range. `proprio` is the raw velocity [N, proprio_dim].
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor& proprio) override
  {
    auto x = torch::relu(conv0_(obs * (1.0 / 255.0)));
    x = torch::relu(conv1_(x));
    auto z = ln_(fc_(x.flatten(1)));
    if (proprio_ == 0)
      return z;
    return torch::cat({z, checkedProprio("maze_cnn", proprio, obs.size(0), proprio_, z)}, 1);
  }
  std::vector<int64_t> latentShape() const override { return {dim_ + proprio_}; }

private:
  int64_t dim_, proprio_;
  nn::Conv2d conv0_{nullptr}, conv1_{nullptr};
  nn::Linear fc_{nullptr};
  nn::LayerNorm ln_{nullptr};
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
// Diverse PointMaze, ours: a flat latent plus a keypoint and a wall map, for a predictor that sees the walls around
// the agent. Flat latent: [obs (latent_dim), keypoint (2), velocity (proprio_dim), map (spatial_channels x side x
// side)]. The keypoint is a spatial softmax over a feature map (its expected image position); the map is the same
// features through a 1x1 conv. The predictor reads the map at the keypoint, so what it learns about a wall next to
// the agent holds in any layout (the flat model must learn each training layout's walls as a whole).

/// Keypoint coordinates are scaled from [-1, 1] by this, so that the VICReg variance hinge (std >= 1) asks for a
/// spread of 1/3 of the image, which an agent anywhere in the maze has, and a fixed point does not.
constexpr double kKeypointScale = 3.0;
/// The predictor's glimpse: kGlimpse x kGlimpse map samples spaced one map pixel apart around the keypoint (on the
/// 16 x 16 map of a 64 px frame of 6 cells: +-0.75 cells, while the agent moves <= 0.2 cells per step).
constexpr int kGlimpse = 5;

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

private:
  int64_t dim_, proprio_, map_channels_, side_;
  bool own_obs_;
  nn::Conv2d conv0_{nullptr}, conv1_{nullptr}, conv2_{nullptr}, heat_{nullptr}, map_{nullptr};
  nn::Conv2d obs0_{nullptr}, obs1_{nullptr};
  nn::Linear fc_{nullptr};
  nn::LayerNorm ln_{nullptr};
  torch::Tensor coords_;
};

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
// Ant U-Maze, faithful (paper listing): xy -> 256-d embedding, the other state dims passed through a
// non-affine LayerNorm; predictor MLP with Mish; the xy part's output LayerNorm shared.

/// LayerNorm over the first `affine_dims` with a learnt affine, and a plain LayerNorm over the rest.
struct PartialLayerNormImpl : nn::Module
{
  PartialLayerNormImpl(int64_t affine_dims, int64_t rest)
    : affine_dims(affine_dims), rest(rest), ln(register_module("ln", nn::LayerNorm(nn::LayerNormOptions({affine_dims}))))
  {
  }
  torch::Tensor forward(const torch::Tensor& x)
  {
    auto head = ln(x.narrow(1, 0, affine_dims));
    if (rest == 0)
      return head;
    auto tail = torch::layer_norm(x.narrow(1, affine_dims, rest), {rest});
    return torch::cat({head, tail}, 1);
  }
  int64_t affine_dims, rest;
  nn::LayerNorm ln;
};
TORCH_MODULE(PartialLayerNorm);

class AntEncoder : public EncoderImpl
{
public:
  AntEncoder(const ModelConfig& c, PartialLayerNorm out_ln) : rest_(c.proprio_dim)
  {
    fc0_ = register_module("fc0", nn::Linear(2, 32));
    ln0_ = register_module("ln0", nn::LayerNorm(nn::LayerNormOptions({32})));
    fc1_ = register_module("fc1", nn::Linear(32, 256));
    out_ln_ = register_module("out_ln", out_ln);
  }
  /// `obs` is the state [N, 2 + proprio_dim]: xy first.
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor&) override
  {
    auto xy = obs.narrow(1, 0, 2);
    auto e = fc1_(mishAct(ln0_(fc0_(xy))));
    return out_ln_->forward(torch::cat({e, obs.narrow(1, 2, rest_)}, 1));
  }
  std::vector<int64_t> latentShape() const override { return {256 + rest_}; }

private:
  int64_t rest_;
  nn::Linear fc0_{nullptr}, fc1_{nullptr};
  nn::LayerNorm ln0_{nullptr};
  PartialLayerNorm out_ln_{nullptr};
};

class AntPredictor : public PredictorImpl
{
public:
  AntPredictor(const ModelConfig& c, PartialLayerNorm shared)
  {
    const int64_t d = 256 + c.proprio_dim;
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
    return out_ln_(fc2_(h));
  }

private:
  nn::Linear fc0_{nullptr}, fc1_{nullptr}, fc2_{nullptr};
  nn::LayerNorm ln0_{nullptr}, ln1_{nullptr};
  PartialLayerNorm out_ln_{nullptr};
};

const std::vector<std::string> kEncoders = {"impala",       "fast_cnn",     "menet6", "maze_cnn",
                                           "maze_spatial", "maze_glimpse", "ant_mlp"};
const std::vector<std::string> kPredictors = {"gru", "mlp", "conv", "cell_conv", "cell_pool", "glimpse", "ant_mlp"};
}  // namespace

ModelConfig ModelConfig::fromConfig(const ConfigNode& n)
{
  ModelConfig c;
  c.encoder = n.getEnum("encoder", c.encoder, kEncoders);
  c.predictor = n.getEnum("predictor", c.predictor, kPredictors);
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
  if (c.action_chunk > 1 && c.predictor != "mlp")
    n.fail("action_chunk", fmt::format("= {} needs the mlp predictor (predictor = {} takes one action per call)",
                                       c.action_chunk, c.predictor));
  const bool ok = (c.encoder == "impala" && (c.predictor == "gru" || c.predictor == "mlp")) ||
                  (c.encoder == "fast_cnn" && (c.predictor == "gru" || c.predictor == "mlp")) ||
                  (c.encoder == "menet6" && c.predictor == "conv") ||
                  (c.encoder == "maze_cnn" && c.predictor == "mlp") ||
                  (c.encoder == "maze_spatial" && (c.predictor == "cell_conv" || c.predictor == "cell_pool")) ||
                  (c.encoder == "maze_glimpse" && c.predictor == "glimpse") ||
                  (c.encoder == "ant_mlp" && c.predictor == "ant_mlp");
  if (!ok)
    n.fail("predictor", fmt::format("= {} cannot follow encoder {} (flat encoders take gru or mlp, menet6 takes conv, "
                                    "maze_cnn takes mlp, maze_spatial takes cell_conv or cell_pool, maze_glimpse takes glimpse, ant_mlp takes "
                                    "ant_mlp)", c.predictor, c.encoder));
  if (c.encoder == "maze_glimpse" && c.spatial_side < kGlimpse)
    n.fail("spatial_side", fmt::format("= {}: maze_glimpse's map must be at least {} wide (its glimpse)",
                                       c.spatial_side, kGlimpse));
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
  if (c.encoder == "impala" || c.encoder == "fast_cnn" || c.encoder == "maze_cnn")
  {
    if (c.encoder != "maze_cnn" && c.proprio_dim != 0)
      throw ConfigError(fmt::format("model.proprio_dim = {}: encoder {} takes no proprioception (maze_cnn does)",
                                    c.proprio_dim, c.encoder));
    nn::LayerNorm ln(nn::LayerNormOptions({c.latent_dim}));
    if (c.encoder == "impala")
      encoder_ = std::make_shared<ImpalaEncoder>(c, ln);
    else if (c.encoder == "fast_cnn")
      encoder_ = std::make_shared<FastCnnEncoder>(c, ln);
    else
      encoder_ = std::make_shared<MazeCnnEncoder>(c, ln);
    for (int k = 0; k < c.ensemble; ++k)
    {
      if (c.predictor == "gru")
        predictors_.push_back(std::make_shared<GruPredictor>(c, ln));
      else
        predictors_.push_back(std::make_shared<MlpPredictor>(c, ln));
    }
  }
  else if (c.encoder == "maze_spatial")
  {
    encoder_ = std::make_shared<MazeSpatialEncoder>(c);
    for (int k = 0; k < c.ensemble; ++k)
    {
      if (c.predictor == "cell_pool")
        predictors_.push_back(std::make_shared<CellPoolPredictor>(c));
      else
        predictors_.push_back(std::make_shared<CellConvPredictor>(c));
    }
  }
  else if (c.encoder == "maze_glimpse")
  {
    nn::LayerNorm ln(nn::LayerNormOptions({c.latent_dim}));
    encoder_ = std::make_shared<MazeGlimpseEncoder>(c, ln);
    for (int k = 0; k < c.ensemble; ++k)
      predictors_.push_back(std::make_shared<GlimpsePredictor>(c, ln));
  }
  else if (c.encoder == "menet6")
  {
    encoder_ = std::make_shared<MeNet6Encoder>(c);
    for (int k = 0; k < c.ensemble; ++k)
      predictors_.push_back(std::make_shared<ConvPredictor>(c));
  }
  else if (c.encoder == "ant_mlp")
  {
    PartialLayerNorm out_ln(256, c.proprio_dim);
    encoder_ = std::make_shared<AntEncoder>(c, out_ln);
    for (int k = 0; k < c.ensemble; ++k)
      predictors_.push_back(std::make_shared<AntPredictor>(c, out_ln));
  }
  else
  {
    throw ConfigError(fmt::format("unknown encoder `{}`", c.encoder));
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

torch::Tensor WorldModelImpl::rollout(int k, const torch::Tensor& z0, const torch::Tensor& actions)
{
  const int64_t c = config_.action_chunk, T = actions.size(0);
  if (T % c != 0)
    throw std::invalid_argument(fmt::format("WorldModel::rollout: {} actions is not a multiple of model.action_chunk = "
                                            "{} (with chunks, loader.window - 1 and plan horizons must be)", T, c));
  std::vector<torch::Tensor> out;
  out.reserve(static_cast<size_t>(T / c) + 1);
  out.push_back(z0);
  for (int64_t t = 0; t < T; t += c)
  {
    // [c, N, A] -> [N, c * A], oldest action first (as MppiPlanner lays out a chunk).
    const auto a = c == 1 ? actions[t] : actions.narrow(0, t, c).transpose(0, 1).reshape({actions.size(1), -1});
    out.push_back(predict(k, out.back(), a));
  }
  return torch::stack(out, 0);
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
