#include "pldm/methods/sac/sac.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace pldm
{
namespace methods
{
namespace nn = torch::nn;

const Params<SacConfig>& SacConfig::params()
{
  using C = SacConfig;
  static const auto table =
      Params<C>()
          .add("lr", &C::lr, 1e-4, 1e-7, 1.0, "Adam learning rate of every network and of the temperature")
          .add("batch_size", &C::batch_size, 256, 1, 1 << 16, "transitions per update")
          .add("hidden", &C::hidden, 256, 1, 4096, "units per hidden layer (actor and critics)")
          .add("depth", &C::depth, 2, 1, 8, "hidden layers (GELU, no LayerNorm)")
          .add("discount", &C::discount, 0.99, 0.0, 1.0, "gamma")
          .add("tau", &C::tau, 0.005, 0.0, 1.0, "EMA rate of the target critic per update")
          .add("target_entropy_multiplier", &C::target_entropy_multiplier, 0.5, 0.0, 10.0,
               "the temperature aims the policy's entropy at -multiplier * |A|")
          .add("log_std_min", &C::log_std_min, -5.0, -20.0, 0.0, "lower clip of the actor's log-std")
          .add("log_std_max", &C::log_std_max, 2.0, -5.0, 5.0, "upper clip of the actor's log-std")
          .add("actor_fc_scale", &C::actor_fc_scale, 0.01, 1e-6, 10.0,
               "Glorot scale of the actor's mean and log-std heads")
          .add("seed_steps", &C::seed_steps, 10000, 0, 100000000,
               "environment steps of uniform random actions before the first update")
          .add("train_steps", &C::train_steps, 400000, 1, 1000000000, "environment steps in all")
          .add("train_interval", &C::train_interval, 1, 1, 1000, "environment steps per update")
          .add("buffer_size", &C::buffer_size, 1000000, 1, 100000000, "replay capacity (transitions)");
  return table;
}

// ------------------------------------------------------------------------------------------------------------
TanhGaussianActorImpl::TanhGaussianActorImpl(int64_t obs_dim, int64_t action_dim, const SacConfig& cfg)
  : log_std_min_(cfg.log_std_min), log_std_max_(cfg.log_std_max)
{
  MlpOptions trunk;
  trunk.in = obs_dim;
  trunk.hidden = cfg.hidden;
  trunk.out = cfg.hidden;
  trunk.depth = cfg.depth - 1;
  trunk.layer_norm = false;
  trunk.activate_final = true;
  trunk_ = register_module("trunk", Mlp(trunk));
  MlpOptions head;
  head.in = cfg.hidden;
  head.out = action_dim;
  head.depth = 0;
  head.layer_norm = false;
  head.final_scale = cfg.actor_fc_scale;
  mean_ = register_module("mean", Mlp(head));
  log_std_ = register_module("log_std", Mlp(head));
}

std::pair<torch::Tensor, torch::Tensor> TanhGaussianActorImpl::forward(const torch::Tensor& obs)
{
  const auto h = trunk_(obs);
  return {mean_(h), log_std_(h).clamp(log_std_min_, log_std_max_)};
}

torch::Tensor TanhGaussianActorImpl::mode(const torch::Tensor& obs)
{
  return torch::tanh(forward(obs).first);
}

std::pair<torch::Tensor, torch::Tensor> TanhGaussianActorImpl::sample(const torch::Tensor& obs, const torch::Tensor& eps)
{
  const auto [mean, log_std] = forward(obs);
  const auto u = mean + log_std.exp() * eps;
  return {torch::tanh(u), tanhGaussianLogProb(u, mean, log_std)};
}

torch::Tensor tanhGaussianLogProb(const torch::Tensor& u, const torch::Tensor& mean, const torch::Tensor& log_std)
{
  const auto z = (u - mean) * torch::exp(-log_std);
  const auto gauss = (-0.5 * z.pow(2) - log_std - 0.5 * std::log(2.0 * M_PI)).sum(1);
  const auto log_det = (2.0 * (std::log(2.0) - u - torch::softplus(-2.0 * u))).sum(1);
  return gauss - log_det;
}

// ------------------------------------------------------------------------------------------------------------
TwinCriticImpl::TwinCriticImpl(int64_t obs_dim, int64_t action_dim, const SacConfig& cfg)
{
  MlpOptions o;
  o.in = obs_dim + action_dim;
  o.hidden = cfg.hidden;
  o.out = 1;
  o.depth = cfg.depth;
  o.layer_norm = false;
  q0_ = register_module("q0", Mlp(o));
  q1_ = register_module("q1", Mlp(o));
}

torch::Tensor TwinCriticImpl::forward(const torch::Tensor& obs, const torch::Tensor& action)
{
  const auto x = torch::cat({obs, action}, 1);
  return torch::stack({q0_(x).squeeze(1), q1_(x).squeeze(1)});
}

// ------------------------------------------------------------------------------------------------------------
ReplayBuffer::ReplayBuffer(int64_t capacity, int64_t obs_dim, int64_t action_dim)
  : capacity_(capacity), obs_dim_(obs_dim), action_dim_(action_dim)
{
  if (capacity < 1 || obs_dim < 1 || action_dim < 1)
    throw std::invalid_argument("ReplayBuffer: capacity and dimensions must be positive");
}

void ReplayBuffer::add(const float* obs, const float* action, float reward, float mask, const float* next_obs)
{
  if (next_ == size_)  // still growing
  {
    obs_.insert(obs_.end(), obs, obs + obs_dim_);
    action_.insert(action_.end(), action, action + action_dim_);
    reward_.push_back(reward);
    mask_.push_back(mask);
    next_obs_.insert(next_obs_.end(), next_obs, next_obs + obs_dim_);
  }
  else
  {
    std::copy(obs, obs + obs_dim_, obs_.begin() + next_ * obs_dim_);
    std::copy(action, action + action_dim_, action_.begin() + next_ * action_dim_);
    reward_[static_cast<size_t>(next_)] = reward;
    mask_[static_cast<size_t>(next_)] = mask;
    std::copy(next_obs, next_obs + obs_dim_, next_obs_.begin() + next_ * obs_dim_);
  }
  size_ = std::min(size_ + 1, capacity_);
  next_ = (next_ + 1) % capacity_;
}

SacBatch ReplayBuffer::sample(int64_t n, Rng& rng) const
{
  if (size_ == 0)
    throw std::logic_error("ReplayBuffer::sample: the buffer is empty");
  SacBatch b;
  b.obs = torch::empty({n, obs_dim_});
  b.action = torch::empty({n, action_dim_});
  b.reward = torch::empty({n});
  b.mask = torch::empty({n});
  b.next_obs = torch::empty({n, obs_dim_});
  float *o = b.obs.data_ptr<float>(), *a = b.action.data_ptr<float>(), *r = b.reward.data_ptr<float>();
  float *m = b.mask.data_ptr<float>(), *no = b.next_obs.data_ptr<float>();
  for (int64_t k = 0; k < n; ++k)
  {
    const int64_t i = rng.uniformInt(0, size_ - 1);
    std::copy_n(obs_.begin() + i * obs_dim_, obs_dim_, o + k * obs_dim_);
    std::copy_n(action_.begin() + i * action_dim_, action_dim_, a + k * action_dim_);
    r[k] = reward_[static_cast<size_t>(i)];
    m[k] = mask_[static_cast<size_t>(i)];
    std::copy_n(next_obs_.begin() + i * obs_dim_, obs_dim_, no + k * obs_dim_);
  }
  return b;
}

namespace
{
torch::Tensor view(const std::vector<float>& v, int64_t rows)
{
  return torch::from_blob(const_cast<float*>(v.data()), {rows, static_cast<int64_t>(v.size()) / std::max<int64_t>(rows, 1)})
      .clone();
}

void assign(std::vector<float>& v, const torch::Tensor& t)
{
  const auto c = t.contiguous();
  v.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}
}  // namespace

void ReplayBuffer::save(torch::serialize::OutputArchive& ar) const
{
  ar.write("replay_obs", view(obs_, size_));
  ar.write("replay_action", view(action_, size_));
  ar.write("replay_reward", view(reward_, size_));
  ar.write("replay_mask", view(mask_, size_));
  ar.write("replay_next_obs", view(next_obs_, size_));
  ar.write("replay_next", torch::tensor({next_}, torch::kInt64));
}

void ReplayBuffer::load(torch::serialize::InputArchive& ar)
{
  torch::Tensor o, a, r, m, no, nx;
  ar.read("replay_obs", o);
  ar.read("replay_action", a);
  ar.read("replay_reward", r);
  ar.read("replay_mask", m);
  ar.read("replay_next_obs", no);
  ar.read("replay_next", nx);
  const int64_t n = r.numel();
  if (o.numel() != n * obs_dim_ || a.numel() != n * action_dim_ || no.numel() != n * obs_dim_ || m.numel() != n ||
      n > capacity_)
    throw std::runtime_error("ReplayBuffer::load: the saved buffer's shapes do not match this run's");
  assign(obs_, o);
  assign(action_, a);
  assign(reward_, r);
  assign(mask_, m);
  assign(next_obs_, no);
  size_ = n;
  next_ = nx.item<int64_t>() % capacity_;
}

// ------------------------------------------------------------------------------------------------------------
SacAgent::SacAgent(int64_t obs_dim, int64_t action_dim, const SacConfig& cfg, uint64_t init_seed)
  : cfg_(cfg), obs_dim_(obs_dim), action_dim_(action_dim),
    target_entropy_(-cfg.target_entropy_multiplier * static_cast<double>(action_dim))
{
  if (const auto why = SacConfig::params().check(cfg); !why.empty())
    throw std::invalid_argument("SacConfig: " + why);
  torch::manual_seed(init_seed);
  actor_ = TanhGaussianActor(obs_dim, action_dim, cfg);
  critic_ = TwinCritic(obs_dim, action_dim, cfg);
  target_critic_ = TwinCritic(obs_dim, action_dim, cfg);
  hardCopy(*target_critic_, *critic_);
  for (auto& p : target_critic_->parameters())
    p.set_requires_grad(false);
  log_alpha_ = torch::zeros({}, torch::requires_grad());  // OGBench's LogParam: alpha starts at 1
  std::vector<torch::Tensor> params = actor_->parameters();
  for (auto& p : critic_->parameters())
    params.push_back(p);
  params.push_back(log_alpha_);
  opt_ = std::make_unique<torch::optim::Adam>(params, torch::optim::AdamOptions(cfg.lr));
}

torch::Tensor SacAgent::noise(int64_t n, Rng& rng) const
{
  auto t = torch::empty({n, action_dim_});
  float* p = t.data_ptr<float>();
  for (int64_t k = 0; k < t.numel(); ++k)
    p[k] = static_cast<float>(rng.normal());
  return t;
}

SacLossTerms SacAgent::losses(const SacBatch& b, const torch::Tensor& eps_next, const torch::Tensor& eps)
{
  const auto alpha = log_alpha_.exp().detach();
  SacLossTerms t;
  // Critic: r + gamma m (min target Q(s', a') - alpha log pi(a' | s')), a' from the current actor.
  torch::Tensor target;
  {
    torch::NoGradGuard ng;
    const auto [a_next, logp_next] = actor_->sample(b.next_obs, eps_next);
    const auto q_next = std::get<0>(target_critic_->forward(b.next_obs, a_next).min(0));
    target = b.reward + cfg_.discount * b.mask * (q_next - alpha * logp_next);
  }
  const auto q = critic_->forward(b.obs, b.action);
  t.critic = (q - target.unsqueeze(0)).pow(2).mean();
  t.q_mean = q.mean().detach();
  // Actor: E[alpha log pi - min Q] (the critics' weights are not its to change); temperature: alpha (H - H_target).
  const auto [a_new, logp] = actor_->sample(b.obs, eps);
  const auto q_new = std::get<0>(critic_->forward(b.obs, a_new).min(0));
  t.actor = (alpha * logp - q_new).mean();
  t.entropy = -logp.detach().mean();
  t.alpha = log_alpha_.exp() * (t.entropy - target_entropy_);
  return t;
}

SacLosses SacAgent::update(const SacBatch& b, Rng& rng)
{
  const auto eps_next = noise(b.obs.size(0), rng);
  const auto eps = noise(b.obs.size(0), rng);
  const double alpha_before = alpha();
  const auto t = losses(b, eps_next, eps);

  // One Adam step: each loss differentiates only its own parameters, all from the same weights. The gradients are
  // assigned, not accumulated, so there is nothing to zero.
  const auto critic_params = critic_->parameters();
  const auto actor_params = actor_->parameters();
  const auto gc = torch::autograd::grad({t.critic}, critic_params);
  const auto ga = torch::autograd::grad({t.actor}, actor_params);
  const auto gl = torch::autograd::grad({t.alpha}, {log_alpha_});
  for (size_t i = 0; i < critic_params.size(); ++i)
    critic_params[i].mutable_grad() = gc[i];
  for (size_t i = 0; i < actor_params.size(); ++i)
    actor_params[i].mutable_grad() = ga[i];
  log_alpha_.mutable_grad() = gl[0];
  opt_->step();
  emaUpdate(*target_critic_, *critic_, cfg_.tau);
  ++updates_;

  SacLosses out;
  out.critic = t.critic.item<double>();
  out.actor = t.actor.item<double>();
  out.alpha_loss = t.alpha.item<double>();
  out.alpha = alpha_before;
  out.entropy = t.entropy.item<double>();
  out.q_mean = t.q_mean.item<double>();
  return out;
}

std::vector<float> SacAgent::act(const float* obs, bool deterministic, Rng& rng)
{
  torch::NoGradGuard ng;
  const auto o = torch::from_blob(const_cast<float*>(obs), {1, obs_dim_});
  const auto a = deterministic ? actor_->mode(o) : actor_->sample(o, noise(1, rng)).first;
  const auto c = a.clamp(-1.0, 1.0).contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + action_dim_);
}

torch::Tensor SacAgent::actMode(const torch::Tensor& obs)
{
  torch::NoGradGuard ng;
  return actor_->mode(obs);
}

void SacAgent::save(torch::serialize::OutputArchive& ar) const
{
  torch::serialize::OutputArchive a, c, t, o;
  actor_->save(a);
  critic_->save(c);
  target_critic_->save(t);
  opt_->save(o);
  ar.write("actor", a);
  ar.write("critic", c);
  ar.write("target_critic", t);
  ar.write("optimizer", o);
  ar.write("log_alpha", log_alpha_.detach());
  ar.write("updates", torch::tensor({updates_}, torch::kInt64));
}

void SacAgent::load(torch::serialize::InputArchive& ar)
{
  torch::serialize::InputArchive a, c, t, o;
  ar.read("actor", a);
  ar.read("critic", c);
  ar.read("target_critic", t);
  ar.read("optimizer", o);
  actor_->load(a);
  critic_->load(c);
  target_critic_->load(t);
  opt_->load(o);
  torch::Tensor la, up;
  ar.read("log_alpha", la);
  ar.read("updates", up);
  {
    torch::NoGradGuard ng;
    log_alpha_.copy_(la);
  }
  updates_ = up.item<int64_t>();
}

}  // namespace methods
}  // namespace pldm
