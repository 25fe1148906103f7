// The goal-conditioned methods' shared learner and agent: OGBench's training loop (one goal-conditioned batch and
// one Adam step per iteration, targets by EMA) and evaluation (the policy's mean action, clipped), over pldm's
// environments, trainer, checkpoints and evaluator.

#include "pldm/methods/gcrl/method.h"

#include "pldm/agent/agent.h"
#include "pldm/common/config.h"
#include "pldm/common/stopwatch.h"
#include "pldm/methods/registry.h"
#include "pldm/plan/model_input.h"
#include "pldm/plan/mpc_env.h"
#include "pldm/train/checkpoint.h"
#include "pldm/train/trainer.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <stdexcept>

namespace pldm
{
namespace methods
{
const Params<GcCommonConfig>& GcCommonConfig::params()
{
  using C = GcCommonConfig;
  static const auto table =
      Params<C>()
          .add("encoder", &C::encoder, "impala_small", {"impala_small", "fast_cnn", "none"},
               "image encoder of each network: impala_small (OGBench), fast_cnn (pldm's, CPU scale) or none (states)")
          .add("encoder_dim", &C::encoder_dim, 64, 1, 4096, "fast_cnn's feature width")
          .add("fast_channels", &C::fast_channels, 32, 2, 512, "fast_cnn's convolution width")
          .add("hidden", &C::hidden, 512, 1, 8192, "MLP width")
          .add("depth", &C::depth, 3, 1, 16, "MLP hidden layers")
          .add("discount", &C::discount, 0.99, 0.0, 0.9999, "discount, also the geometric goal offsets' ratio")
          .add("tau", &C::tau, 0.005, 0.0, 1.0, "target-network EMA rate")
          .add("const_std", &C::const_std, true, "actors: std 1, so BC is MSE; false: a learnt state-independent std")
          .add("value_p_curgoal", &C::value_p_curgoal, 0.2, 0.0, 1.0, "value goals: the current state")
          .add("value_p_trajgoal", &C::value_p_trajgoal, 0.5, 0.0, 1.0, "value goals: a future state of its trajectory")
          .add("value_p_randomgoal", &C::value_p_randomgoal, 0.3, 0.0, 1.0, "value goals: any state of the dataset")
          .add("value_geom_sample", &C::value_geom_sample, true,
               "value goals: future offsets geometric with the discount (else uniform)")
          .add("actor_p_curgoal", &C::actor_p_curgoal, 0.0, 0.0, 1.0, "actor goals: the current state")
          .add("actor_p_trajgoal", &C::actor_p_trajgoal, 1.0, 0.0, 1.0, "actor goals: a future state of its trajectory")
          .add("actor_p_randomgoal", &C::actor_p_randomgoal, 0.0, 0.0, 1.0,
               "actor goals: any state of the dataset (the paper's random-goal probability)")
          .add("actor_geom_sample", &C::actor_geom_sample, false,
               "actor goals: future offsets geometric with the discount (else uniform)");
  return table;
}

void checkGoalMixes(const GcCommonConfig& c, const ConfigNode& section)
{
  if (auto why = c.valueGoals().check("value goals"); !why.empty())
    section.fail("value_p_randomgoal", why);
  if (auto why = c.actorGoals().check("actor goals"); !why.empty())
    section.fail("actor_p_randomgoal", why);
}

const std::vector<std::string>& gcNetworkKnobs()
{
  static const std::vector<std::string> k = {"encoder", "encoder_dim", "fast_channels", "hidden", "depth"};
  return k;
}

const std::vector<std::string>& gcValueGoalKnobs()
{
  static const std::vector<std::string> k = {"value_p_curgoal", "value_p_trajgoal", "value_p_randomgoal",
                                             "value_geom_sample"};
  return k;
}

const std::vector<std::string>& gcActorGoalKnobs()
{
  static const std::vector<std::string> k = {"actor_p_curgoal", "actor_p_trajgoal", "actor_p_randomgoal",
                                             "actor_geom_sample"};
  return k;
}

const std::vector<std::string>& gcAllKnobs()
{
  static const std::vector<std::string> k = [] {
    std::vector<std::string> names;
    for (const auto& p : GcCommonConfig::params().all())
      names.push_back(p.name);
    return names;
  }();
  return k;
}

nlohmann::json GcShapes::toJson() const
{
  return {{"channels", channels}, {"image_size", image_size}, {"vec_dim", vec_dim}, {"action_dim", action_dim}};
}

GcShapes GcShapes::fromJson(const nlohmann::json& j)
{
  GcShapes s;
  s.channels = j.at("channels").get<int>();
  s.image_size = j.at("image_size").get<int>();
  s.vec_dim = j.at("vec_dim").get<int>();
  s.action_dim = j.at("action_dim").get<int>();
  return s;
}

EncoderOptions encoderOptions(const GcCommonConfig& c, const GcShapes& s, int n_obs)
{
  EncoderOptions o;
  o.kind = s.channels > 0 ? c.encoder : "none";
  o.channels = s.channels * n_obs;
  o.image_size = s.image_size;
  o.dim = c.encoder_dim;
  o.fast_channels = c.fast_channels;
  return o;
}

MlpOptions mlpOptions(const GcCommonConfig& c, int64_t out, bool layer_norm)
{
  MlpOptions o;
  o.hidden = c.hidden;
  o.depth = c.depth;
  o.out = out;
  o.layer_norm = layer_norm;
  return o;
}

// ---------------------------------------------------------------------------------------------------------------
GcBatch::GcBatch(const GoalSampler& sampler, train::FrameSource& frames, uint64_t seed, int batch,
                 const torch::Tensor& action_scale, const torch::Device& device, bool channels_last, int shard_index,
                 int shard_count)
  : sampler_(sampler), source_(frames), rng_(seed), rank_rng_(Rng::derive(seed, static_cast<uint64_t>(shard_index) + 1)),
    action_scale_(action_scale), device_(device), channels_last_(channels_last)
{
  if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count || batch % shard_count != 0)
    throw std::invalid_argument(fmt::format("GcBatch: shard {} of {} of a batch of {}", shard_index, shard_count, batch));
  states_.resize(static_cast<size_t>(batch));
  for (auto& s : states_)
    s = sampler_.sampleState(rng_);
  lo_ = static_cast<int64_t>(batch) * shard_index / shard_count;
  hi_ = static_cast<int64_t>(batch) * (shard_index + 1) / shard_count;
  local_states_ = shard(states_);
}

std::vector<int64_t> GcBatch::shard(std::vector<int64_t> all) const
{
  if (!sharded())
    return all;
  return std::vector<int64_t>(all.begin() + lo_, all.begin() + hi_);
}

std::vector<int64_t> GcBatch::next() const
{
  std::vector<int64_t> out(local_states_);
  for (auto& r : out)
    ++r;
  return out;
}

std::vector<int64_t> GcBatch::goals(const GoalMix& mix, double discount)
{
  std::vector<int64_t> out(states_.size());
  for (size_t i = 0; i < out.size(); ++i)
    out[i] = sampler_.sampleGoal(states_[i], mix, discount, rng_);
  return shard(std::move(out));
}

std::vector<int64_t> GcBatch::ahead(int64_t k) const
{
  std::vector<int64_t> out(local_states_.size());
  for (size_t i = 0; i < out.size(); ++i)
    out[i] = sampler_.ahead(local_states_[i], k);
  return out;
}

Frames GcBatch::frames(const std::vector<int64_t>& rows)
{
  Frames f;
  source_.frames(rows, device_, channels_last_, f.image, f.vec);
  return f;
}

torch::Tensor GcBatch::actions()
{
  return (source_.actions(local_states_) / action_scale_).to(device_);
}

torch::Tensor GcBatch::success(const std::vector<int64_t>& goals) const
{
  auto out = torch::empty({static_cast<int64_t>(local_states_.size())});
  auto a = out.accessor<float, 1>();
  for (size_t i = 0; i < local_states_.size(); ++i)
    a[static_cast<int64_t>(i)] = goals[i] == local_states_[i] ? 1.f : 0.f;
  return out.to(device_);
}

// ---------------------------------------------------------------------------------------------------------------
namespace
{
/// The data facts a checkpoint needs to rebuild the networks and act in environment units.
struct GcData
{
  GcShapes shapes;
  std::vector<float> action_scale;
  nlohmann::json toJson() const { return {{"shapes", shapes.toJson()}, {"action_scale", action_scale}}; }
};

GcShapes shapesOf(const train::FrameSource& f)
{
  GcShapes s;
  s.channels = f.channels();
  s.image_size = f.imageSize();
  s.vec_dim = f.proprioDim();
  s.action_dim = f.actionDim();
  return s;
}

/// Actions are divided by the dataset's largest |a| per component, so that they lie in [-1, 1] as OGBench's action
/// spaces do (its DDPG+BC actors and its evaluation clip to that box).
std::vector<float> actionScale(const train::FrameSource& f, int64_t rows)
{
  std::vector<float> scale(static_cast<size_t>(f.actionDim()), 0.f);
  const int64_t chunk = 65536;
  std::vector<int64_t> ids;
  for (int64_t r0 = 0; r0 < rows; r0 += chunk)
  {
    ids.clear();
    for (int64_t r = r0; r < std::min(rows, r0 + chunk); ++r)
      ids.push_back(r);
    const auto m = std::get<0>(f.actions(ids).abs().max(0));
    for (int k = 0; k < f.actionDim(); ++k)
      scale[static_cast<size_t>(k)] = std::max(scale[static_cast<size_t>(k)], m[k].item<float>());
  }
  for (auto& s : scale)
    if (!(s > 0.f))
      s = 1.f;
  return scale;
}

std::shared_ptr<GcMethod> buildMethod(const GcMethodSpec& spec, const nlohmann::json& settings, const GcShapes& shapes,
                                      uint64_t seed)
{
  torch::manual_seed(seed);
  auto m = spec.make(settings, shapes);
  if (!m)
    throw std::logic_error(fmt::format("method {} built no networks", spec.name));
  return m;
}

class GcLearner : public train::Learner
{
public:
  GcLearner(const GcMethodSpec& spec, const train::TrainConfig& cfg, train::TrainingDataSource& data)
    : spec_(spec), cfg_(cfg), device_(cfg.run.device)
  {
    frames_ = data.frames();
    if (!frames_)
      throw ConfigError(fmt::format("method {} draws single frames, and environment {} offers none (no FrameSource)",
                                    spec.name, cfg.env));
    sampler_ = std::make_unique<GoalSampler>(frames_->trajectoryStarts());
    data_.shapes = shapesOf(*frames_);
    data_.action_scale = actionScale(*frames_, sampler_->rows());
    action_scale_ = torch::tensor(data_.action_scale);
    method_ = buildMethod(spec, cfg.method_settings, data_.shapes, cfg.run.seed);
    method_->to(device_);
    method_->train();
    optimizer_ = std::make_unique<torch::optim::Adam>(
        method_->trainable(), torch::optim::AdamOptions(cfg.optim.base_lr).weight_decay(cfg.optim.weight_decay));
  }

  std::string method() const override { return spec_.name; }
  bool drawsOwnSamples() const override { return true; }

  train::LossTerms step(const train::TrainBatch& batch, double lr) override
  {
    // A batch is a function of the run seed and the step, so a resumed run draws what the uninterrupted one would.
    GcBatch b(*sampler_, *frames_, Rng::derive(cfg_.run.seed, static_cast<uint64_t>(batch.step)).nextU64(),
              cfg_.loader.batch_size, action_scale_, device_, cfg_.run.channels_last, rank_, world_);
    const auto terms = method_->losses(b);
    optimizer_->zero_grad();
    train::LossTerms out;
    torch::Tensor total = torch::zeros({});
    for (const auto& t : terms)
    {
      if (!t.params.empty())
      {
        accumulateGradients(t);
        total = total + t.value.detach().cpu();
      }
      out.emplace_back(t.name, t.value.detach().cpu());
    }
    out.emplace_back("total", total);
    if (sync_)
      sync_->average(method_->trainable(), b.size());
    for (auto& g : optimizer_->param_groups())
      static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
    optimizer_->step();
    method_->afterStep();
    return out;
  }

  // Batch-wide terms (CRL's contrastive negatives) see this rank's share of the batch; per-sample terms average to the
  // global batch's gradient.
  // The trainer has checked that the batch divides among the ranks (train::checkDataParallel).
  void attach(train::GradientSync& sync, int rank, int world) override
  {
    std::vector<torch::Tensor> state = method_->parameters();
    for (auto& b : method_->buffers())
      state.push_back(b);
    sync.broadcast(state);
    sync_ = &sync;
    rank_ = rank;
    world_ = world;
  }

  void save(const std::string& path, const train::CheckpointMeta& meta) override
  {
    train::CheckpointMeta m = meta;
    m.config["gcrl_data"] = data_.toJson();
    train::saveCheckpoint(path, parts(), m);
  }

  train::CheckpointMeta restore(const std::string& path) override
  {
    const auto m = train::loadCheckpoint(path, parts(), true);
    const auto prior = m.config.value(spec_.name, nlohmann::json::object());
    const auto diff = train::jsonDifferences(prior, cfg_.method_settings, spec_.name);
    if (!diff.empty())
      spdlog::warn("resuming with different {} settings than the checkpoint's: {}", spec_.name, fmt::join(diff, ", "));
    return m;
  }

private:
  train::CheckpointParts parts()
  {
    train::CheckpointParts p;
    p.modules.push_back({"networks", method_.get(), true, false});
    p.optimizers.emplace_back("optimizer", optimizer_.get());
    return p;
  }

  /// The term's gradient with respect to its own parameters only, added to theirs.
  static void accumulateGradients(const GcLoss& t)
  {
    const auto grads = torch::autograd::grad({t.value}, t.params, {}, /*retain_graph=*/true, /*create_graph=*/false,
                                             /*allow_unused=*/true);
    for (size_t i = 0; i < grads.size(); ++i)
    {
      if (!grads[i].defined())
        continue;
      auto& g = t.params[i].mutable_grad();
      g = g.defined() ? g + grads[i] : grads[i].clone();
    }
  }

  GcMethodSpec spec_;
  train::TrainConfig cfg_;
  torch::Device device_;
  train::FrameSource* frames_ = nullptr;
  std::unique_ptr<GoalSampler> sampler_;
  GcData data_;
  torch::Tensor action_scale_;
  std::shared_ptr<GcMethod> method_;
  std::unique_ptr<torch::optim::Adam> optimizer_;
  train::GradientSync* sync_ = nullptr;  // data-parallel: the gradient all-reduce, and this rank's shard
  int rank_ = 0, world_ = 1;
};

// ---------------------------------------------------------------------------------------------------------------
/// A goal-conditioned policy as an agent: one forward pass for the whole batch of episodes per step.
class GcAgent : public agent::Agent
{
public:
  GcAgent(std::string name, std::shared_ptr<GcMethod> method, GcData data, std::shared_ptr<const plan::MpcEnv> io,
          nlohmann::json settings)
    : name_(std::move(name)), method_(std::move(method)), data_(std::move(data)), io_(std::move(io)),
      settings_(std::move(settings)), scale_(torch::tensor(data_.action_scale))
  {
    method_->eval();
  }

  std::string method() const override { return name_; }
  void reset(const std::vector<uint64_t>&) override {}

  void setGoals(const agent::ObservationBatch& goals) override
  {
    goals_ = frames(goals);
    away_ = false;
  }

  void setAvoidTargets(const agent::ObservationBatch& targets) override
  {
    if (!method_->canAvoid())
      agent::Agent::setAvoidTargets(targets);  // refuses, naming the method
    goals_ = frames(targets);
    away_ = true;
  }

  env::BatchMatrix act(const agent::ObservationBatch& obs, int, int) override
  {
    const auto t0 = SteadyClock::now();
    torch::NoGradGuard ng;
    const Frames f = frames(obs);
    if (f.size() != goals_.size())
      throw std::invalid_argument(fmt::format("{}: {} observations for {} goals", name_, f.size(), goals_.size()));
    const auto raw = away_ ? method_->actAway(f, goals_) : method_->act(f, goals_);
    const auto a = (raw.clamp(-1.0, 1.0) * scale_).to(torch::kDouble).contiguous();
    env::BatchMatrix out(a.size(0), a.size(1));
    std::memcpy(out.data(), a.data_ptr<double>(), sizeof(double) * static_cast<size_t>(a.numel()));
    timing_.planned = true;  // a decision from this observation: its latency is the report's replan_ms
    timing_.encode_ms = 0.0;
    timing_.total_ms = msSince(t0);
    return out;
  }

  void retain(const std::vector<int64_t>& rows) override
  {
    const auto idx = torch::tensor(rows, torch::kLong);
    if (goals_.image.defined())
      goals_.image = goals_.image.index_select(0, idx);
    if (goals_.vec.defined())
      goals_.vec = goals_.vec.index_select(0, idx);
  }

  const agent::ActTiming& lastTiming() const override { return timing_; }
  nlohmann::json describe() const override { return {{"method", name_}, {name_, settings_}}; }

private:
  Frames frames(const agent::ObservationBatch& obs) const
  {
    Frames f;
    if (io_->stateObservation())
    {
      f.vec = plan::vectorInput(obs, io_->proprioDim(), name_);
      return f;
    }
    f.image = plan::imageInput(obs, *io_, name_);
    f.vec = plan::vectorInput(obs, data_.shapes.vec_dim, name_);
    return f;
  }

  std::string name_;
  std::shared_ptr<GcMethod> method_;
  GcData data_;
  std::shared_ptr<const plan::MpcEnv> io_;
  nlohmann::json settings_;
  torch::Tensor scale_;
  Frames goals_;  // the goals, or with away_ the targets to keep away from
  bool away_ = false;
  agent::ActTiming timing_;
};

std::unique_ptr<agent::Agent> makeGcAgent(const GcMethodSpec& spec, const AgentRequest& r)
{
  const auto meta = train::readCheckpointMeta(r.checkpoint);
  if (meta.method != spec.name)
    throw train::CheckpointError(fmt::format("{}: a checkpoint of method `{}`, not `{}`", r.checkpoint, meta.method,
                                             spec.name));
  if (!meta.config.contains("gcrl_data") || !meta.config.contains(spec.name))
    throw train::CheckpointError(fmt::format("{}: no {} settings or data shapes in the checkpoint", r.checkpoint,
                                             spec.name));
  GcData data;
  data.shapes = GcShapes::fromJson(meta.config.at("gcrl_data").at("shapes"));
  data.action_scale = meta.config.at("gcrl_data").at("action_scale").get<std::vector<float>>();
  // A state-only environment's observation is its state, which the networks read as their vector input.
  if (!r.io->stateObservation())
    if (const std::string fits = r.io->checkModel(data.shapes.channels, data.shapes.image_size, data.shapes.action_dim,
                                                  data.shapes.vec_dim);
        !fits.empty())
      throw std::invalid_argument(fmt::format("{}: {}", r.checkpoint, fits));
  const auto settings = meta.config.at(spec.name);
  auto method = buildMethod(spec, settings, data.shapes, 0);
  train::CheckpointParts parts;
  parts.modules.push_back({"networks", method.get(), true, false});
  train::loadCheckpoint(r.checkpoint, parts, false);
  return std::make_unique<GcAgent>(spec.name, std::move(method), std::move(data), r.io, settings);
}
}  // namespace

void registerGcMethod(const GcMethodSpec& spec)
{
  MethodEntry e;
  e.name = spec.name;
  e.summary = spec.summary;
  e.make_agent = [spec](const AgentRequest& r) { return makeGcAgent(spec, r); };
  e.read_training = [spec](const ConfigNode& root, train::TrainConfig& c) {
    c.method_settings = spec.read(root.child(spec.name));
    if (c.optim.max_steps <= 0)
      root.child("optim").fail("max_steps", fmt::format("must be > 0 for {}: it draws its own goal-conditioned "
                                                        "batches, so the schedule is a step count, not epochs",
                                                        spec.name));
  };
  e.make_learner = [spec](const train::TrainConfig& c, train::TrainingDataSource& data) {
    return std::make_unique<GcLearner>(spec, c, data);
  };
  registry().add(e);
}

}  // namespace methods
}  // namespace pldm
