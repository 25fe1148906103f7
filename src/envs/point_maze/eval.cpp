#include "pldm/envs/point_maze/eval.h"

#include "pldm/envs/point_maze/sim.h"
#include "pldm/envs/point_maze/tasks.h"
#include "pldm/methods/pldm/pldm_agent.h"
#include "pldm/envs/point_maze/entry.h"

#include <ATen/Parallel.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

namespace pldm
{
namespace eval
{
namespace
{
/// `p` against `base_dir` when it names a file or folder there; otherwise as given.
std::string resolveAgainst(const std::string& base_dir, const std::string& p)
{
  namespace fs = std::filesystem;
  if (p.empty() || fs::path(p).is_absolute() || base_dir.empty() || !fs::exists(fs::path(base_dir) / p))
    return p;
  return (fs::path(base_dir) / p).lexically_normal().string();
}

/// A layout string, or SET:INDEX naming layout INDEX of the shipped set `dir`/SET.yaml.
env::MazeLayout layoutOfSpec(const std::string& spec, const std::string& dir)
{
  const auto colon = spec.find(':');
  if (colon == std::string::npos)
    return env::MazeLayout::parse(spec);
  const std::string index = spec.substr(colon + 1);
  if (index.empty() || index.find_first_not_of("0123456789") != std::string::npos)
    throw ConfigError(fmt::format("eval.layout = {}: SET:INDEX needs a non-negative index", spec));
  return env::shippedLayout(dir, spec.substr(0, colon), std::stoi(index));
}
}  // namespace

const Params<MazeEvalConfig>& MazeEvalConfig::params()
{
  using C = MazeEvalConfig;
  static const auto table =
      Params<C>()
          .add("trials", &C::trials, "", {},
               "trials JSON (pldm_maze_trials) or trial config YAML; relative to the config file")
          .add("trials_seed", &C::trials_seed, -1, -1, std::numeric_limits<int64_t>::max(),
               ">= 0 overrides a trial config's seed (and seeds the trials generated on `layout`)")
          .add("max_trials", &C::max_trials, 0, 0, 1000000, "> 0: only the first N trials (reduced runs)")
          .add("max_steps", &C::max_steps, 200, 1, 100000, "agent steps per trial (reference 200 = 800 physics steps)")
          .add("replan_every", &C::replan_every, 4, 1, 10000, "agent steps between re-plans (reference 4)")
          .add("batch_envs", &C::batch_envs, 200, 1, 100000,
               "trials planned together (memory ~ batch_envs x samples x horizon)")
          .add("record_paths", &C::record_paths, 1000, 0, 1000000, "trials whose true paths go into the report")
          .add("single_env_timing", &C::single_env_timing, 10, 0, 10000,
               "extra single-environment re-plans timed at the full horizon (control-rate figure)")
          .add("layout", &C::layout, "", {},
               "a layout string or SET:INDEX of a set in layouts_dir: max_trials trials generated on it instead of "
               "`trials`")
          .add("layouts_dir", &C::layouts_dir, "", {},
               "the shipped sets `layout` and `train_layouts` name; relative to the config file")
          .add("train_layouts", &C::train_layouts, "train_5", {},
               "with `layout`: the set in layouts_dir that D_min is measured against")
          .add("success_distance", &C::success_distance, 0.0, 0.0, 10.0,
               "> 0: scores with this distance instead of the physics' (0.5)");
  return table;
}

MazeEvalConfig MazeEvalConfig::fromConfig(const ConfigNode& n, const std::string& base_dir)
{
  MazeEvalConfig c;
  params().read(n, c);
  // Paths are rows as written; only the reader knows the config's folder, so they are resolved here.
  c.trials = resolveAgainst(base_dir, c.trials);
  c.layouts_dir = resolveAgainst(base_dir, c.layouts_dir);
  // Not a range: a relation between two knobs.
  if (!c.layout.empty() && c.max_trials == 0)
    n.fail("max_trials", "must be > 0 with `layout`: it is the number of trials generated on the layout");
  return c;
}

nlohmann::json MazeEvalConfig::toJson() const { return params().toJson(*this); }

EvalProtocol MazeEvalConfig::protocol() const
{
  EvalProtocol p = env::commonProtocol(*this);
  p.max_episodes = max_trials;
  p.single_env_timing = single_env_timing;
  return p;
}

env::MazeTrialSet MazeEvalConfig::trialSet() const
{
  if (layout.empty())
    return env::loadTrialSet(trials, trials_seed);
  namespace fs = std::filesystem;
  const auto on = layoutOfSpec(layout, layouts_dir);
  const auto train = env::loadLayoutFile((fs::path(layouts_dir) / (train_layouts + ".yaml")).string());
  return env::trialsOnLayout(on, train, max_trials, static_cast<uint64_t>(std::max<int64_t>(0, trials_seed)));
}

env::PointMazePhysics MazeEvalConfig::physics(const env::PointMazePhysics& trained) const
{
  env::PointMazePhysics p = trained;
  if (success_distance > 0.0)
    p.success_distance = success_distance;
  return p;
}

torch::Tensor encodeMazeObservations(model::WorldModel& model, const uint8_t* frames, const float* velocities, int n,
                                     int size)
{
  const auto& mc = model->config();
  if (mc.input_channels != 3 || mc.image_size != size)
    throw std::invalid_argument(fmt::format("encodeMazeObservations: the model takes {}x{}x{} observations, the maze "
                                            "renders 3x{}x{}", mc.input_channels, mc.image_size, mc.image_size, size,
                                            size));
  torch::NoGradGuard ng;
  const auto x = torch::from_blob(const_cast<uint8_t*>(frames), {n, 3, size, size}, torch::kUInt8).to(torch::kFloat);
  const auto v = torch::from_blob(const_cast<float*>(velocities), {n, 2}).clone();
  return model->encode(x, mc.proprio_dim > 0 ? v : torch::Tensor());
}

EvalReport evaluateMaze(model::WorldModel model, plan::Planner& planner, const std::vector<env::MazeTrial>& trials,
                        const MazeEvalConfig& cfg, int max_horizon, const env::PointMazePhysics& physics,
                        const env::MazeCameraConfig& camera, const std::function<void(int, int)>& progress)
{
  torch::NoGradGuard ng;
  if (trials.empty())
    throw std::invalid_argument("evaluateMaze: no trials");
  if (max_horizon <= 0)
    throw std::invalid_argument(fmt::format("evaluateMaze: max_horizon = {} must be positive", max_horizon));
  const auto& mc = model->config();
  const int S = camera.out;
  if (mc.input_channels != 3 || mc.image_size != S)
    throw std::invalid_argument(fmt::format("evaluateMaze: the model takes {}x{}x{} observations, the maze renders "
                                            "3x{}x{}", mc.input_channels, mc.image_size, mc.image_size, S, S));
  auto io = std::make_shared<envs::PointMazeMpcEnv>(S, physics.success_distance);
  // The caller owns the planner: a non-owning handle.
  std::shared_ptr<plan::Planner> handle(&planner, [](plan::Planner*) {});
  methods::PldmAgentOptions opts;
  opts.replan_every = cfg.replan_every;
  opts.max_horizon = max_horizon;
  methods::PldmAgent agent(model, io, handle, opts);
  const envs::PointMazeTasks tasks(trials, physics, camera);
  int64_t last = -1;
  EvalReport report = evaluate(agent, tasks, cfg.protocol(), [&](const EvalProgress& p) {
    if (progress && p.steps != last)  // agent steps of all trials, so that one large batch still reports as it goes
      progress(static_cast<int>(p.steps), static_cast<int>(p.total_steps));
    last = p.steps;
  });
  report.threads = at::get_num_threads();
  return report;
}

}  // namespace eval
}  // namespace pldm
