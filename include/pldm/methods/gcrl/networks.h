#pragma once
/// @file networks.h
/// The building blocks the goal-conditioned baselines share, after OGBench's impls/utils/networks.py and
/// encoders.py (docs/baselines.md): MLPs with GELU (tanh approximation) and LayerNorm, Glorot-uniform kernels and
/// zero biases; the impala_small pixel encoder; a network that encodes an (early-fused) observation and feeds it,
/// with any extra inputs, to an MLP; the Gaussian actor; target networks by EMA.

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace pldm
{
namespace methods
{
/// Observations as networks take them: an image batch and/or a vector batch (proprioception, or the state itself
/// in a state-only environment), the same rows in both.
struct Frames
{
  torch::Tensor image;  ///< [n, C, H, W] float, or undefined
  torch::Tensor vec;    ///< [n, P] float, or undefined
  int64_t size() const { return image.defined() ? image.size(0) : (vec.defined() ? vec.size(0) : 0); }
};

/// Early fusion (OGBench's GCEncoder with a concat encoder): the images stacked on the channel axis, the vectors
/// concatenated.
Frames fuse(const Frames& a, const Frames& b);

/// A multi-layer perceptron: `depth` hidden layers of `hidden` units, each Linear -> activation (-> LayerNorm), then
/// a Linear to `out` (activated too when `activate_final`). Kernels Glorot-uniform (the last scaled by
/// `final_scale`, as OGBench's actor head with 0.01), biases zero. LayerNorm eps 1e-6 as flax's.
struct MlpOptions
{
  int64_t in = 0, hidden = 256, out = 1;
  int depth = 2;
  bool layer_norm = true;
  bool activate_final = false;
  std::string activation = "gelu";  ///< gelu (tanh approximation, flax's default) or relu (HILP's policy)
  double final_scale = 1.0;
};

class MlpImpl : public torch::nn::Module
{
public:
  explicit MlpImpl(const MlpOptions& o);
  torch::Tensor forward(torch::Tensor x);

private:
  MlpOptions o_;
  std::vector<torch::nn::Linear> layers_;
  std::vector<torch::nn::LayerNorm> norms_;
};
TORCH_MODULE(Mlp);

/// How a network reads images (GcCommonConfig's encoder knobs).
struct EncoderOptions
{
  std::string kind = "fast_cnn";  ///< impala_small (OGBench), fast_cnn (pldm's, CPU scale) or none (vectors only)
  int channels = 0;               ///< input channels (after early fusion)
  int image_size = 0;
  int64_t dim = 64;               ///< fast_cnn's output width (impala_small's is 512)
  int fast_channels = 32;
};

/// OGBench's impala_small: three ResNet stacks (16, 32, 32 channels; one block each), ReLU, flatten, then a 512-unit
/// Dense with GELU. 64 x 64 inputs become 8 x 8 x 32.
class ImpalaSmallImpl : public torch::nn::Module
{
public:
  ImpalaSmallImpl(int channels, int image_size);
  torch::Tensor forward(const torch::Tensor& x);
  int64_t dim() const { return 512; }

private:
  struct Stack
  {
    torch::nn::Conv2d conv{nullptr}, res0{nullptr}, res1{nullptr};
  };
  std::vector<Stack> stacks_;
  torch::nn::Linear fc_{nullptr};
};
TORCH_MODULE(ImpalaSmall);

/// The feature width of an encoder (0 for `none`).
int64_t encoderDim(const EncoderOptions& o);

/// An observation's features: encoder(image) ++ vec (either may be absent).
class ObsEncoderImpl : public torch::nn::Module
{
public:
  ObsEncoderImpl(const EncoderOptions& enc, int64_t vec_dim);
  torch::Tensor forward(const Frames& in);
  int64_t dim() const { return dim_; }

private:
  ImpalaSmall impala_{nullptr};
  std::shared_ptr<torch::nn::Module> cnn_;  // a pldm encoder (model/registry.h), for fast_cnn
  std::function<torch::Tensor(const torch::Tensor&)> encode_;
  int64_t vec_dim_ = 0, dim_ = 0;
};
TORCH_MODULE(ObsEncoder);

/// One value, critic, representation or actor trunk: encoder(image) ++ vec ++ extra -> MLP.
class GcNetImpl : public torch::nn::Module
{
public:
  /// `vec_dim` and `extra_dim`: the widths of Frames::vec and of the extra input (an action, a skill, a goal
  /// representation); `mlp.in` is computed.
  GcNetImpl(const EncoderOptions& enc, int64_t vec_dim, int64_t extra_dim, MlpOptions mlp);
  torch::Tensor forward(const Frames& in, const torch::Tensor& extra = torch::Tensor());
  /// The encoder's features (for a network that shares them between heads).
  torch::Tensor features(const Frames& in) { return obs_->forward(in); }

private:
  ObsEncoder obs_{nullptr};
  Mlp mlp_{nullptr};
  int64_t extra_dim_ = 0;
};
TORCH_MODULE(GcNet);

/// An ensemble of K MLP heads over one observation encoder (OGBench's and HILP's ensembles share the encoder):
/// forward gives [K, B, out].
class EnsembleNetImpl : public torch::nn::Module
{
public:
  EnsembleNetImpl(const EncoderOptions& enc, int64_t vec_dim, int64_t extra_dim, MlpOptions mlp, int k);
  torch::Tensor forward(const Frames& in, const torch::Tensor& extra = torch::Tensor());

private:
  ObsEncoder obs_{nullptr};
  std::vector<Mlp> heads_;
  int64_t extra_dim_ = 0;
};
TORCH_MODULE(EnsembleNet);

/// OGBench's GCActor (or HILP's policy): a trunk and a mean head, and a diagonal Gaussian whose std is 1
/// (`const_std`) or a learnt state-independent vector with log-std clipped to [-5, 2]. No tanh.
class GaussianActorImpl : public torch::nn::Module
{
public:
  GaussianActorImpl(const EncoderOptions& enc, int64_t vec_dim, int64_t extra_dim, int64_t action_dim,
                    const MlpOptions& trunk, bool const_std);
  /// The mean, [n, A].
  torch::Tensor mean(const Frames& in, const torch::Tensor& extra = torch::Tensor());
  /// log pi(a | mean), [n] (the std's log-density of the diagonal Gaussian).
  torch::Tensor logProb(const torch::Tensor& mean, const torch::Tensor& a) const;
  torch::Tensor logStd() const;

private:
  GcNet net_{nullptr};
  torch::Tensor log_std_;  // learnt when !const_std
  bool const_std_ = true;
  int64_t action_dim_ = 0;
};
TORCH_MODULE(GaussianActor);

/// target <- tau * online + (1 - tau) * target, parameter by parameter (the modules must have the same structure).
void emaUpdate(torch::nn::Module& target, const torch::nn::Module& online, double tau);
/// Copies every parameter and buffer of `online` into `target`.
void hardCopy(torch::nn::Module& target, const torch::nn::Module& online);

/// The expectile loss |tau - 1(u < 0)| u^2, elementwise.
torch::Tensor expectileLoss(const torch::Tensor& u, double tau);
/// AWR weights min(exp(alpha * adv), 100), without gradient.
torch::Tensor awrWeights(const torch::Tensor& adv, double alpha);
/// The DDPG+BC actor loss (GCIQL, CRL): -E q / (E|q| + 1e-6) (the scale without gradient) - alpha * E log pi(a).
torch::Tensor ddpgBcLoss(const torch::Tensor& q, const torch::Tensor& log_prob, double alpha);
/// The AWR actor loss (GCIQL, CRL, HILP): -E min(exp(alpha * adv), 100) log pi(a).
torch::Tensor awrLoss(const torch::Tensor& adv, const torch::Tensor& log_prob, double alpha);

}  // namespace methods
}  // namespace pldm
