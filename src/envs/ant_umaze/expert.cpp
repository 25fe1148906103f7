#include "pldm/envs/ant_umaze/expert.h"

#include "pldm/common/stopwatch.h"
#include "pldm/envs/ant_umaze/env.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>

namespace pldm
{
namespace env
{
namespace fs = std::filesystem;
using methods::SacAgent;

namespace
{
constexpr int kObs = DirectionalAnt::kObsDim;
constexpr const char* kFormat = "pldm.ant_expert.v1";

/// What a resumed run must share with its checkpoint.
nlohmann::json runIdentity(const ExpertTrainOptions& o)
{
  return {{"sac", o.sac.toJson()}, {"seed", o.seed}};
}

void writeAtomically(const std::string& path, const std::function<void(const std::string&)>& write)
{
  const std::string tmp = path + ".tmp";
  write(tmp);
  fs::rename(tmp, path);
}

/// The state of a run between two environment steps, as its checkpoint holds it.
struct Run
{
  explicit Run(const ExpertTrainOptions& o)
    : agent(kObs, kAntNu, o.sac, o.seed), buffer(std::min(o.sac.buffer_size, o.sac.train_steps), kObs, kAntNu), env(o.seed),
      rng(Rng::derive(o.seed, 0x7A1))
  {
  }
  SacAgent agent;
  methods::ReplayBuffer buffer;
  DirectionalAnt env;
  Rng rng;  // exploration, seed actions, minibatches and update noise
  int64_t step = 0, episodes = 0;
  std::deque<double> returns;
  double episode_return = 0.0;
};

void saveRun(const Run& r, const ExpertTrainOptions& o, const std::string& path)
{
  writeAtomically(path, [&](const std::string& tmp) {
    torch::serialize::OutputArchive ar;
    r.agent.save(ar);
    r.buffer.save(ar);
    ar.write("format", c10::IValue(std::string(kFormat)));
    ar.write("identity", c10::IValue(runIdentity(o).dump()));
    ar.write("rng", c10::IValue(r.rng.state()));
    ar.write("env_rng", c10::IValue(r.env.rng().state()));
    ar.write("counters", torch::tensor({r.step, r.episodes}, torch::kInt64));
    std::vector<double> ret(r.returns.begin(), r.returns.end());
    ar.write("returns", torch::tensor(ret, torch::kFloat64));
    ar.write("episode_return", torch::tensor({r.episode_return}, torch::kFloat64));
    ar.write("env_snapshot", torch::tensor(r.env.snapshot(), torch::kFloat64));
    ar.save_to(tmp);
  });
}

std::string readString(torch::serialize::InputArchive& ar, const std::string& key, const std::string& file)
{
  c10::IValue v;
  if (!ar.try_read(key, v) || !v.isString())
    throw std::runtime_error(fmt::format("{}: not an Ant expert checkpoint (no `{}`)", file, key));
  return v.toStringRef();
}

/// Restores a run exactly where it was saved: weights, optimiser, replay, random streams and the episode.
void loadRun(Run& r, const ExpertTrainOptions& o, const std::string& path)
{
  torch::serialize::InputArchive ar;
  ar.load_from(path);
  if (readString(ar, "format", path) != kFormat)
    throw std::runtime_error(path + ": not an Ant expert checkpoint");
  const auto saved = nlohmann::json::parse(readString(ar, "identity", path));
  if (saved != runIdentity(o))
    throw std::runtime_error(fmt::format("{}: the checkpoint was trained with {}, this run asks for {}; use a new "
                                         "--output or the same config",
                                         path, saved.dump(), runIdentity(o).dump()));
  r.agent.load(ar);
  r.buffer.load(ar);
  r.rng.setState(readString(ar, "rng", path));
  r.env.rng().setState(readString(ar, "env_rng", path));
  torch::Tensor c, ret;
  ar.read("counters", c);
  ar.read("returns", ret);
  r.step = c[0].item<int64_t>();
  r.episodes = c[1].item<int64_t>();
  r.returns.clear();
  for (int64_t k = 0; k < ret.numel(); ++k)
    r.returns.push_back(ret[k].item<double>());
  torch::Tensor er, snap;
  ar.read("episode_return", er);
  ar.read("env_snapshot", snap);
  r.episode_return = er.item<double>();
  const auto sc = snap.contiguous();
  r.env.restore(std::vector<double>(sc.data_ptr<double>(), sc.data_ptr<double>() + sc.numel()));
}

/// One environment step of the run: a seed-phase uniform action or an actor sample, stored with its mask.
void collect(Run& r, const ExpertTrainOptions& o)
{
  float obs[kObs], next[kObs];
  r.env.observation(obs);
  std::vector<float> a(kAntNu);
  if (r.step < o.sac.seed_steps)
    for (auto& v : a)
      v = static_cast<float>(r.rng.uniform(-1.0, 1.0));
  else
    a = r.agent.act(obs, false, r.rng);
  double ad[kAntNu];
  std::copy(a.begin(), a.end(), ad);
  const auto s = r.env.step(ad);
  r.env.observation(next);
  r.buffer.add(obs, a.data(), static_cast<float>(s.reward), s.terminated ? 0.0f : 1.0f, next);
  r.episode_return += s.reward;
  ++r.step;
  if (s.terminated || s.truncated)
  {
    r.returns.push_back(r.episode_return);
    if (r.returns.size() > 20)
      r.returns.pop_front();
    ++r.episodes;
    r.episode_return = 0.0;
    r.env.reset();
  }
}

double quickSpeed(const SacAgent& agent, uint64_t seed)
{
  return checkExpert(DirectionalExpert(agent.config(), agent.actor()), 4, 100, 0.0, seed).clean_speed;
}
}  // namespace

// ------------------------------------------------------------------------------------------------------------
ExpertTrainResult trainDirectionalExpert(const ExpertTrainOptions& o, const std::atomic<bool>* stop,
                                         const std::function<void(const ExpertProgress&)>& progress)
{
  if (o.output.empty())
    throw std::invalid_argument("trainDirectionalExpert: no output folder");
  fs::create_directories(o.output);
  const std::string ckpt = (fs::path(o.output) / "checkpoint.pt").string();
  const std::string csv = (fs::path(o.output) / "train.csv").string();
  Run r(o);
  if (o.resume && fs::exists(ckpt))
    loadRun(r, o, ckpt);
  else if (!o.resume && fs::exists(ckpt))
    throw std::runtime_error(ckpt + " exists: pass --resume to continue it, or choose a new --output");
  {
    std::ofstream meta(fs::path(o.output) / "config.json");
    meta << runIdentity(o).dump(2) << "\n";
  }
  const bool fresh_csv = !fs::exists(csv);
  std::ofstream log(csv, std::ios::app);
  if (fresh_csv)
    log << "step,episodes,recent_return,critic,actor,alpha,entropy,q_mean,steps_per_second,eval_speed\n";

  const auto t_start = SteadyClock::now();
  auto t_window = t_start;
  int64_t window_start = r.step;
  double eval_speed = std::numeric_limits<double>::quiet_NaN();
  methods::SacLosses last;
  ExpertTrainResult out;
  while (r.step < o.sac.train_steps)
  {
    collect(r, o);
    if (r.buffer.size() >= o.sac.seed_steps && r.step % o.sac.train_interval == 0)
      last = r.agent.update(r.buffer.sample(o.sac.batch_size, r.rng), r.rng);
    if (o.eval_every > 0 && r.step % o.eval_every == 0)
      eval_speed = quickSpeed(r.agent, o.seed + static_cast<uint64_t>(r.step));
    if (r.step % o.log_every == 0 || r.step == o.sac.train_steps)
    {
      ExpertProgress p;
      p.step = r.step;
      p.total = o.sac.train_steps;
      p.episodes = r.episodes;
      for (double v : r.returns)
        p.recent_return += v / static_cast<double>(r.returns.size());
      p.steps_per_second = static_cast<double>(r.step - window_start) / std::max(1e-9, msSince(t_window) / 1e3);
      p.eval_speed = eval_speed;
      p.losses = last;
      log << fmt::format("{},{},{:.4f},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.2f},{:.4f}\n", p.step, p.episodes,
                         p.recent_return, last.critic, last.actor, last.alpha, last.entropy, last.q_mean,
                         p.steps_per_second, p.eval_speed)
          << std::flush;
      if (progress)
        progress(p);
      t_window = SteadyClock::now();
      window_start = r.step;
    }
    const bool stopping = stop && stop->load();
    if (r.step % o.checkpoint_every == 0 || r.step == o.sac.train_steps || stopping)
      saveRun(r, o, ckpt);
    if (stopping && r.step < o.sac.train_steps)
    {
      out.interrupted = true;
      break;
    }
  }
  out.steps = r.step;
  out.seconds = msSince(t_start) / 1e3;
  if (r.step >= o.sac.train_steps)
  {
    out.expert = (fs::path(o.output) / "expert.pt").string();
    DirectionalExpert::save(out.expert, r.agent);
  }
  return out;
}

void exportExpert(const std::string& checkpoint, const std::string& expert)
{
  torch::serialize::InputArchive ar;
  try
  {
    ar.load_from(checkpoint);
  }
  catch (const c10::Error& e)
  {
    throw std::runtime_error(fmt::format("{}: not a readable checkpoint ({})", checkpoint, e.what_without_backtrace()));
  }
  if (readString(ar, "format", checkpoint) != kFormat)
    throw std::runtime_error(checkpoint + ": not an Ant expert checkpoint");
  const auto identity = nlohmann::json::parse(readString(ar, "identity", checkpoint));
  const auto cfg = methods::SacConfig::fromJson(identity.at("sac"), checkpoint);
  SacAgent agent(kObs, kAntNu, cfg);
  agent.load(ar);
  DirectionalExpert::save(expert, agent);
}

// ------------------------------------------------------------------------------------------------------------
void DirectionalExpert::save(const std::string& path, const SacAgent& agent)
{
  writeAtomically(path, [&](const std::string& tmp) {
    torch::serialize::OutputArchive ar, a;
    agent.actor()->save(a);
    ar.write("actor", a);
    ar.write("format", c10::IValue(std::string("pldm.ant_expert_actor.v1")));
    ar.write("sac", c10::IValue(agent.config().toJson().dump()));
    ar.save_to(tmp);
  });
}

DirectionalExpert::DirectionalExpert(const methods::SacConfig& cfg, methods::TanhGaussianActor actor)
  : cfg_(cfg), actor_(std::move(actor))
{
}

DirectionalExpert DirectionalExpert::load(const std::string& path)
{
  if (!fs::exists(path))
    throw std::runtime_error(fmt::format("{}: no such Ant expert file", path));
  try
  {
    torch::serialize::InputArchive ar;
    ar.load_from(path);
    if (readString(ar, "format", path) != "pldm.ant_expert_actor.v1")
      throw std::runtime_error(path + ": not an Ant expert actor");
    const auto cfg = methods::SacConfig::fromJson(nlohmann::json::parse(readString(ar, "sac", path)), path);
    methods::TanhGaussianActor actor(kObs, kAntNu, cfg);
    torch::serialize::InputArchive a;
    ar.read("actor", a);
    actor->load(a);
    return DirectionalExpert(cfg, actor);
  }
  catch (const c10::Error& err)
  {
    throw std::runtime_error(fmt::format("{}: not a readable Ant expert ({})", path, err.what_without_backtrace()));
  }
}

torch::Tensor DirectionalExpert::act(const torch::Tensor& inputs) const
{
  if (inputs.dim() != 2 || inputs.size(1) != kObs)
    throw std::invalid_argument(fmt::format("DirectionalExpert: inputs must be [n, {}]", kObs));
  torch::NoGradGuard ng;
  return actor_->mode(inputs);
}

// ------------------------------------------------------------------------------------------------------------
nlohmann::json ExpertCheck::toJson() const
{
  return {{"episodes", episodes},          {"steps", steps},           {"noise", noise},
          {"clean_speed", clean_speed},    {"clean_speed_min", clean_speed_min},
          {"clean_healthy", clean_healthy}, {"noisy_speed", noisy_speed}, {"noisy_healthy", noisy_healthy}};
}

namespace
{
/// Mean speed along a held random direction of `n` ants over `steps` steps; the worst ant's; healthy fraction.
struct SpeedStats
{
  double mean = 0.0, min = 1e9, healthy = 0.0;
};

SpeedStats runHeld(const DirectionalExpert& expert, int n, int steps, double noise, uint64_t seed)
{
  std::vector<std::unique_ptr<DirectionalAnt>> ants;
  for (int k = 0; k < n; ++k)
    ants.push_back(std::make_unique<DirectionalAnt>(seed * 1000003ULL + static_cast<uint64_t>(k)));
  std::vector<Eigen::Vector2d> start(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k)
  {
    ants[static_cast<size_t>(k)]->setDirection(ants[static_cast<size_t>(k)]->direction(), true);
    start[static_cast<size_t>(k)] = {ants[static_cast<size_t>(k)]->state()[0], ants[static_cast<size_t>(k)]->state()[1]};
  }
  Rng noise_rng = Rng::derive(seed, 0xA0);
  auto in = torch::empty({n, kObs});
  int64_t healthy = 0;
  for (int t = 0; t < steps; ++t)
  {
    for (int k = 0; k < n; ++k)
      ants[static_cast<size_t>(k)]->observation(in.data_ptr<float>() + k * kObs);
    const auto a = expert.act(in).contiguous();
    const auto acc = a.accessor<float, 2>();
    for (int k = 0; k < n; ++k)
    {
      double ad[kAntNu];
      for (int j = 0; j < kAntNu; ++j)
      {
        const double e = noise > 0.0 ? noise * noise_rng.normal() : 0.0;
        ad[j] = std::clamp(static_cast<double>(acc[k][j]) + e, -1.0, 1.0);
      }
      ants[static_cast<size_t>(k)]->step(ad);
      healthy += antHealthy(ants[static_cast<size_t>(k)]->state()) ? 1 : 0;
    }
  }
  SpeedStats s;
  const double seconds = steps * kAntTimestep * kAntFrameSkip;
  for (int k = 0; k < n; ++k)
  {
    const auto& ant = *ants[static_cast<size_t>(k)];
    const Eigen::Vector2d d = Eigen::Vector2d(ant.state()[0], ant.state()[1]) - start[static_cast<size_t>(k)];
    const double v = d.dot(ant.direction()) / seconds;
    s.mean += v / n;
    s.min = std::min(s.min, v);
  }
  s.healthy = static_cast<double>(healthy) / (static_cast<double>(n) * steps);
  return s;
}
}  // namespace

ExpertCheck checkExpert(const DirectionalExpert& expert, int episodes, int steps, double noise, uint64_t seed)
{
  if (episodes < 1 || steps < 1 || !(noise >= 0.0))
    throw std::invalid_argument("checkExpert: episodes and steps must be positive, noise >= 0");
  ExpertCheck c;
  c.episodes = episodes;
  c.steps = steps;
  c.noise = noise;
  const auto clean = runHeld(expert, episodes, steps, 0.0, seed);
  const auto noisy = runHeld(expert, episodes, steps, noise, seed + 1);
  c.clean_speed = clean.mean;
  c.clean_speed_min = clean.min;
  c.clean_healthy = clean.healthy;
  c.noisy_speed = noisy.mean;
  c.noisy_healthy = noisy.healthy;
  return c;
}

}  // namespace env
}  // namespace pldm
