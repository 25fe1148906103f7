#pragma once
/// @file sac.h
/// Soft actor-critic (online), after OGBench's impls/agents/sac.py: a tanh-squashed Gaussian actor with a
/// state-dependent std, two critics with a min-of-two target, an EMA target critic, and a learnt entropy temperature
/// aimed at -0.5 |A|. pldm uses it for one thing, the Ant's directional expert (envs/ant_umaze/expert.h); it is not
/// an offline goal-conditioned method, so it has no registry entry. docs/envs/ant_umaze.md states the settings.
///
/// Every random number (exploration and the reparameterised samples of an update) comes from a pldm Rng, so a run
/// is reproducible and its checkpoint carries the whole random state.

#include "pldm/common/params.h"
#include "pldm/common/rng.h"
#include "pldm/methods/gcrl/networks.h"

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include <cstdint>
#include <string>
#include <vector>

namespace pldm
{
namespace methods
{
/// SAC's knobs (defaults: OGBench's sac.py and main_sac.py for online-ant-xy).
struct SacConfig
{
  SacConfig() { params().defaults(*this); }
  // Declared, with defaults, ranges and docs, in params().
  double lr;
  int64_t batch_size;
  int64_t hidden;
  int depth;
  double discount;
  double tau;
  double target_entropy_multiplier;
  double log_std_min;
  double log_std_max;
  double actor_fc_scale;
  int64_t seed_steps;
  int64_t train_steps;
  int64_t train_interval;
  int64_t buffer_size;

  static const Params<SacConfig>& params();
  static SacConfig fromConfig(const ConfigNode& node) { return params().make(node); }
  nlohmann::json toJson() const { return params().toJson(*this); }
  static SacConfig fromJson(const nlohmann::json& j, const std::string& source)
  {
    return params().makeJson(j, source);
  }
};

/// OGBench's GCActor with tanh_squash and state_dependent_std: an MLP trunk (GELU, final activation), then a mean
/// head and a log-std head (both Glorot-uniform scaled by `actor_fc_scale`), log-std clipped to
/// [log_std_min, log_std_max].
class TanhGaussianActorImpl : public torch::nn::Module
{
public:
  TanhGaussianActorImpl(int64_t obs_dim, int64_t action_dim, const SacConfig& cfg);
  /// (mean, log_std), each [n, A], before the squash.
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& obs);
  /// The deterministic action tanh(mean) (the distribution's mode), [n, A].
  torch::Tensor mode(const torch::Tensor& obs);
  /// A reparameterised sample tanh(mean + std * eps) and its log-density under the squashed Gaussian, [n, A] and [n].
  std::pair<torch::Tensor, torch::Tensor> sample(const torch::Tensor& obs, const torch::Tensor& eps);

private:
  Mlp trunk_{nullptr}, mean_{nullptr}, log_std_{nullptr};
  double log_std_min_, log_std_max_;
};
TORCH_MODULE(TanhGaussianActor);

/// log-density of tanh(u) where u ~ N(mean, exp(log_std)), summed over the action axis: the Gaussian's minus the
/// tanh Jacobian 2 (log 2 - u - softplus(-2 u)) (the numerically stable form).
torch::Tensor tanhGaussianLogProb(const torch::Tensor& u, const torch::Tensor& mean, const torch::Tensor& log_std);

/// Two critics Q(s, a) over the concatenation [s, a]: forward gives [2, n].
class TwinCriticImpl : public torch::nn::Module
{
public:
  TwinCriticImpl(int64_t obs_dim, int64_t action_dim, const SacConfig& cfg);
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor& action);

private:
  Mlp q0_{nullptr}, q1_{nullptr};
};
TORCH_MODULE(TwinCritic);

/// A minibatch of transitions: [n, obs], [n, A], [n], [n] (1 - terminated), [n, obs].
struct SacBatch
{
  torch::Tensor obs, action, reward, mask, next_obs;
};

/// What one update reports.
struct SacLosses
{
  double critic = 0.0, actor = 0.0, alpha_loss = 0.0, alpha = 0.0, entropy = 0.0, q_mean = 0.0;
};

/// The three losses of one update, as differentiable scalars (the entropy estimate without gradient).
struct SacLossTerms
{
  torch::Tensor critic, actor, alpha, entropy, q_mean;
};

/// A uniform replay buffer of float transitions, grown on demand up to `capacity` (then a ring).
class ReplayBuffer
{
public:
  ReplayBuffer(int64_t capacity, int64_t obs_dim, int64_t action_dim);
  void add(const float* obs, const float* action, float reward, float mask, const float* next_obs);
  int64_t size() const { return size_; }
  /// `n` transitions drawn uniformly with replacement from `rng`.
  SacBatch sample(int64_t n, Rng& rng) const;
  /// The filled part as named tensors, and back (a resumable run's checkpoint).
  void save(torch::serialize::OutputArchive& ar) const;
  void load(torch::serialize::InputArchive& ar);

private:
  int64_t capacity_, obs_dim_, action_dim_, size_ = 0, next_ = 0;
  std::vector<float> obs_, action_, reward_, mask_, next_obs_;
};

/// The learner: actor, twin critic, target critic, log-alpha and one Adam over all of them (as OGBench's single
/// optax.adam over the parameter tree).
class SacAgent
{
public:
  /// The weights are initialised from torch's generator seeded with `init_seed`, so a run's start is reproducible.
  SacAgent(int64_t obs_dim, int64_t action_dim, const SacConfig& cfg, uint64_t init_seed = 0);

  /// One gradient step on `batch`: critic, actor and temperature losses from the same parameters, then the EMA of
  /// the target critic. `rng` gives the reparameterisation noise.
  SacLosses update(const SacBatch& batch, Rng& rng);
  /// The losses update() descends, for reparameterisation noise `eps_next` (at s') and `eps` (at s), [n, A] each.
  SacLossTerms losses(const SacBatch& batch, const torch::Tensor& eps_next, const torch::Tensor& eps);
  /// An exploration action (a tanh-Gaussian sample) or, with `deterministic`, the mode; [A], in [-1, 1].
  std::vector<float> act(const float* obs, bool deterministic, Rng& rng);
  /// Batched mode actions: [n, obs] -> [n, A].
  torch::Tensor actMode(const torch::Tensor& obs);

  TanhGaussianActor actor() const { return actor_; }
  TwinCritic critic() const { return critic_; }
  TwinCritic targetCritic() const { return target_critic_; }
  torch::Tensor logAlpha() const { return log_alpha_; }
  double alpha() const { return log_alpha_.exp().item<double>(); }
  double targetEntropy() const { return target_entropy_; }
  int64_t updates() const { return updates_; }
  const SacConfig& config() const { return cfg_; }

  void save(torch::serialize::OutputArchive& ar) const;
  void load(torch::serialize::InputArchive& ar);

private:
  torch::Tensor noise(int64_t n, Rng& rng) const;

  SacConfig cfg_;
  int64_t obs_dim_, action_dim_;
  double target_entropy_;
  TanhGaussianActor actor_{nullptr};
  TwinCritic critic_{nullptr}, target_critic_{nullptr};
  torch::Tensor log_alpha_;
  std::unique_ptr<torch::optim::Adam> opt_;
  int64_t updates_ = 0;
};

}  // namespace methods
}  // namespace pldm
