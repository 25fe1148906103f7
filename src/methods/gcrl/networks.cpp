// The baselines' shared networks, initialised as OGBench's flax modules are (docs/baselines.md).

#include "pldm/methods/gcrl/networks.h"

#include "pldm/model/registry.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace pldm
{
namespace methods
{
namespace nn = torch::nn;
namespace F = torch::nn::functional;

namespace
{
/// flax's variance_scaling(scale, fan_avg, uniform) is Glorot-uniform with gain sqrt(scale); biases start at 0.
void glorot(const torch::Tensor& weight, const torch::Tensor& bias, double scale)
{
  torch::NoGradGuard ng;
  nn::init::xavier_uniform_(weight, std::sqrt(scale));
  if (bias.defined())
    bias.zero_();
}

torch::Tensor activate(const torch::Tensor& x, const std::string& kind)
{
  return kind == "relu" ? torch::relu(x) : torch::gelu(x, "tanh");
}

/// TensorFlow's SAME max-pooling (flax's): the padding is -inf and its odd extra pixel goes right and bottom.
torch::Tensor maxPoolSame(const torch::Tensor& x, int k, int s)
{
  auto pads = [&](int64_t n) {
    const int64_t out = (n + s - 1) / s, total = std::max<int64_t>((out - 1) * s + k - n, 0);
    return std::make_pair(total / 2, total - total / 2);
  };
  const auto h = pads(x.size(2)), w = pads(x.size(3));
  auto p = F::pad(x, F::PadFuncOptions({w.first, w.second, h.first, h.second}).value(-INFINITY));
  return F::max_pool2d(p, F::MaxPool2dFuncOptions(k).stride(s));
}

nn::Conv2d conv3x3(int in, int out)
{
  nn::Conv2d c(nn::Conv2dOptions(in, out, 3).padding(1));
  glorot(c->weight, c->bias, 1.0);
  return c;
}
}  // namespace

Frames fuse(const Frames& a, const Frames& b)
{
  Frames f;
  if (a.image.defined() != b.image.defined() || a.vec.defined() != b.vec.defined())
    throw std::invalid_argument("fuse: observations of different kinds");
  if (a.image.defined())
    f.image = torch::cat({a.image, b.image}, 1);
  if (a.vec.defined())
    f.vec = torch::cat({a.vec, b.vec}, 1);
  return f;
}

MlpImpl::MlpImpl(const MlpOptions& o) : o_(o)
{
  int64_t in = o.in;
  for (int i = 0; i <= o.depth; ++i)
  {
    const bool last = i == o.depth;
    const int64_t out = last ? o.out : o.hidden;
    layers_.push_back(register_module(fmt::format("fc{}", i), nn::Linear(in, out)));
    glorot(layers_.back()->weight, layers_.back()->bias, last ? o.final_scale : 1.0);
    if (o.layer_norm && (!last || o.activate_final))
      norms_.push_back(register_module(fmt::format("ln{}", i), nn::LayerNorm(nn::LayerNormOptions({out}).eps(1e-6))));
    in = out;
  }
}

torch::Tensor MlpImpl::forward(torch::Tensor x)
{
  for (int i = 0; i <= o_.depth; ++i)
  {
    x = layers_[static_cast<size_t>(i)](x);
    if (i == o_.depth && !o_.activate_final)
      break;
    x = activate(x, o_.activation);
    if (o_.layer_norm)
      x = norms_[static_cast<size_t>(i)](x);
  }
  return x;
}

ImpalaSmallImpl::ImpalaSmallImpl(int channels, int image_size)
{
  int in = channels, side = image_size;
  const int widths[3] = {16, 32, 32};
  for (int i = 0; i < 3; ++i)
  {
    Stack s;
    s.conv = register_module(fmt::format("stack{}_conv", i), conv3x3(in, widths[i]));
    s.res0 = register_module(fmt::format("stack{}_res0", i), conv3x3(widths[i], widths[i]));
    s.res1 = register_module(fmt::format("stack{}_res1", i), conv3x3(widths[i], widths[i]));
    stacks_.push_back(s);
    in = widths[i];
    side = (side + 1) / 2;
  }
  fc_ = register_module("fc", nn::Linear(in * side * side, 512));
  glorot(fc_->weight, fc_->bias, 1.0);
}

torch::Tensor ImpalaSmallImpl::forward(const torch::Tensor& input)
{
  auto x = input;
  for (auto& s : stacks_)
  {
    x = maxPoolSame(s.conv(x), 3, 2);
    x = x + s.res1(torch::relu(s.res0(torch::relu(x))));
  }
  return torch::gelu(fc_(torch::relu(x).flatten(1)), "tanh");
}

int64_t encoderDim(const EncoderOptions& o)
{
  if (o.kind == "none")
    return 0;
  if (o.kind == "impala_small")
    return 512;
  if (o.kind == "fast_cnn")
    return o.dim;
  throw std::invalid_argument(fmt::format("unknown encoder `{}` (impala_small, fast_cnn or none)", o.kind));
}

ObsEncoderImpl::ObsEncoderImpl(const EncoderOptions& enc, int64_t vec_dim) : vec_dim_(vec_dim)
{
  if (enc.kind == "impala_small")
  {
    impala_ = register_module("encoder", ImpalaSmall(enc.channels, enc.image_size));
    encode_ = [this](const torch::Tensor& x) { return impala_->forward(x); };
  }
  else if (enc.kind == "fast_cnn")
  {
    model::ModelConfig c;
    c.encoder = "fast_cnn";
    c.input_channels = enc.channels;
    c.image_size = enc.image_size;
    c.latent_dim = static_cast<int>(enc.dim);
    c.fast_channels = enc.fast_channels;
    c.proprio_dim = 0;
    auto e = model::encoderRegistry().at("fast_cnn").make(c);
    cnn_ = register_module("encoder", e);
    encode_ = [e](const torch::Tensor& x) { return e->forward(x, torch::Tensor()); };
  }
  else if (enc.kind != "none")
    throw std::invalid_argument(fmt::format("unknown encoder `{}` (impala_small, fast_cnn or none)", enc.kind));
  dim_ = encoderDim(enc) + vec_dim;
}

torch::Tensor ObsEncoderImpl::forward(const Frames& in)
{
  std::vector<torch::Tensor> parts;
  if (encode_)
  {
    if (!in.image.defined())
      throw std::invalid_argument("the network reads images, the observations have none");
    parts.push_back(encode_(in.image));
  }
  if (vec_dim_ > 0)
  {
    if (!in.vec.defined() || in.vec.size(1) != vec_dim_)
      throw std::invalid_argument(fmt::format("the network reads {} vector inputs, the observations have {}", vec_dim_,
                                              in.vec.defined() ? in.vec.size(1) : 0));
    parts.push_back(in.vec);
  }
  return parts.size() == 1 ? parts[0] : torch::cat(parts, 1);
}

GcNetImpl::GcNetImpl(const EncoderOptions& enc, int64_t vec_dim, int64_t extra_dim, MlpOptions mlp)
  : extra_dim_(extra_dim)
{
  obs_ = register_module("obs", ObsEncoder(enc, vec_dim));
  mlp.in = obs_->dim() + extra_dim;
  mlp_ = register_module("mlp", Mlp(mlp));
}

torch::Tensor GcNetImpl::forward(const Frames& in, const torch::Tensor& extra)
{
  auto x = features(in);
  if (extra_dim_ > 0)
  {
    if (!extra.defined() || extra.size(1) != extra_dim_)
      throw std::invalid_argument(fmt::format("GcNet: {} extra inputs expected", extra_dim_));
    x = torch::cat({x, extra}, 1);
  }
  return mlp_(x);
}

EnsembleNetImpl::EnsembleNetImpl(const EncoderOptions& enc, int64_t vec_dim, int64_t extra_dim, MlpOptions mlp,
                                 int k)
  : extra_dim_(extra_dim)
{
  obs_ = register_module("obs", ObsEncoder(enc, vec_dim));
  mlp.in = obs_->dim() + extra_dim;
  for (int i = 0; i < k; ++i)
    heads_.push_back(register_module(fmt::format("head{}", i), Mlp(mlp)));
}

torch::Tensor EnsembleNetImpl::forward(const Frames& in, const torch::Tensor& extra)
{
  auto x = obs_->forward(in);
  if (extra_dim_ > 0)
  {
    if (!extra.defined() || extra.size(1) != extra_dim_)
      throw std::invalid_argument(fmt::format("EnsembleNet: {} extra inputs expected", extra_dim_));
    x = torch::cat({x, extra}, 1);
  }
  std::vector<torch::Tensor> out;
  for (auto& h : heads_)
    out.push_back(h->forward(x));
  return torch::stack(out, 0);
}

GaussianActorImpl::GaussianActorImpl(const EncoderOptions& enc, int64_t vec_dim, int64_t extra_dim, int64_t action_dim,
                                     const MlpOptions& trunk, bool const_std)
  : const_std_(const_std), action_dim_(action_dim)
{
  MlpOptions m = trunk;
  m.out = action_dim;
  m.activate_final = false;
  m.final_scale = 0.01;  // OGBench's and HILP's mean head
  net_ = register_module("net", GcNet(enc, vec_dim, extra_dim, m));
  if (!const_std)
    log_std_ = register_parameter("log_std", torch::zeros({action_dim}));
}

torch::Tensor GaussianActorImpl::mean(const Frames& in, const torch::Tensor& extra)
{
  return net_->forward(in, extra);
}

torch::Tensor GaussianActorImpl::logStd() const
{
  return const_std_ ? torch::zeros({action_dim_}) : log_std_.clamp(-5.0, 2.0);
}

torch::Tensor GaussianActorImpl::logProb(const torch::Tensor& mean, const torch::Tensor& a) const
{
  const auto ls = logStd().to(mean.device());
  const auto z = (a - mean) * torch::exp(-ls);
  return (-0.5 * z.pow(2) - ls - 0.5 * std::log(2.0 * M_PI)).sum(1);
}

void emaUpdate(nn::Module& target, const nn::Module& online, double tau)
{
  torch::NoGradGuard ng;
  const auto t = target.parameters(), o = online.parameters();
  if (t.size() != o.size())
    throw std::logic_error("emaUpdate: networks of different structure");
  for (size_t i = 0; i < t.size(); ++i)
    t[i].mul_(1.0 - tau).add_(o[i], tau);
}

void hardCopy(nn::Module& target, const nn::Module& online)
{
  torch::NoGradGuard ng;
  const auto t = target.parameters(), o = online.parameters();
  if (t.size() != o.size())
    throw std::logic_error("hardCopy: networks of different structure");
  for (size_t i = 0; i < t.size(); ++i)
    t[i].copy_(o[i]);
}

torch::Tensor expectileLoss(const torch::Tensor& u, double tau)
{
  const auto w = torch::where(u < 0, torch::full_like(u, 1.0 - tau), torch::full_like(u, tau));
  return w * u.pow(2);
}

torch::Tensor awrWeights(const torch::Tensor& adv, double alpha)
{
  return torch::exp(adv.detach() * alpha).clamp_max(100.0);
}

torch::Tensor ddpgBcLoss(const torch::Tensor& q, const torch::Tensor& log_prob, double alpha)
{
  const auto scale = q.abs().mean().detach() + 1e-6;
  return -q.mean() / scale - alpha * log_prob.mean();
}

torch::Tensor awrLoss(const torch::Tensor& adv, const torch::Tensor& log_prob, double alpha)
{
  return -(awrWeights(adv, alpha) * log_prob).mean();
}

}  // namespace methods
}  // namespace pldm
