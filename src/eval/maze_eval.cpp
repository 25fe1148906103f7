#include "pldm/eval/maze_eval.h"

#include "pldm/common/stopwatch.h"
#include "pldm/eval/two_rooms_eval.h"  // percentile

#include <ATen/Parallel.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <filesystem>

namespace pldm
{
namespace eval
{
namespace
{
using Clock = SteadyClock;

/// CPU time of the calling thread in ms: with 1 torch thread all planning work runs here, so this is the re-plan
/// cost independent of other processes competing for the cores (wall time is reported beside it).
double threadCpuMs()
{
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}
}  // namespace

MazeEvalConfig MazeEvalConfig::fromConfig(const ConfigNode& n, const std::string& base_dir)
{
  namespace fs = std::filesystem;
  MazeEvalConfig c;
  c.trials = n.getString("trials", c.trials);
  if (!c.trials.empty() && !fs::path(c.trials).is_absolute() && !base_dir.empty() &&
      fs::exists(fs::path(base_dir) / c.trials))
    c.trials = (fs::path(base_dir) / c.trials).lexically_normal().string();
  c.trials_seed = n.getInt("trials_seed", c.trials_seed, -1, std::numeric_limits<int64_t>::max());
  c.max_trials = static_cast<int>(n.getInt("max_trials", c.max_trials, 0, 1000000));
  c.max_steps = static_cast<int>(n.getInt("max_steps", c.max_steps, 1, 100000));
  c.replan_every = static_cast<int>(n.getInt("replan_every", c.replan_every, 1, 10000));
  c.batch_envs = static_cast<int>(n.getInt("batch_envs", c.batch_envs, 1, 100000));
  c.record_paths = static_cast<int>(n.getInt("record_paths", c.record_paths, 0, 1000000));
  c.single_env_timing = static_cast<int>(n.getInt("single_env_timing", c.single_env_timing, 0, 10000));
  return c;
}

nlohmann::json MazeEvalConfig::toJson() const
{
  return {{"trials", trials},         {"trials_seed", trials_seed},   {"max_trials", max_trials},
          {"max_steps", max_steps},   {"replan_every", replan_every}, {"batch_envs", batch_envs},
          {"record_paths", record_paths}, {"single_env_timing", single_env_timing}};
}

void MazeEvalReport::tallyRecords()
{
  trials = static_cast<int>(records.size());
  successes = 0;
  groups.clear();
  for (const auto& r : records)
  {
    auto& g = groups[r.trial.group];
    ++g.trials;
    g.mean_ood_distance += r.trial.ood_distance;
    if (r.success)
    {
      ++g.successes;
      ++successes;
    }
  }
  for (auto& kv : groups)
  {
    kv.second.success_rate = static_cast<double>(kv.second.successes) / kv.second.trials;
    kv.second.mean_ood_distance /= kv.second.trials;
  }
  success_rate = trials ? static_cast<double>(successes) / trials : 0.0;
}

nlohmann::json MazeEvalReport::toJson() const
{
  nlohmann::json recs = nlohmann::json::array();
  for (const auto& r : records)
  {
    nlohmann::json e = {{"layout", r.trial.layout},
                        {"group", r.trial.group},
                        {"ood_distance", r.trial.ood_distance},
                        {"block_distance", r.trial.block_distance},
                        {"start", {r.trial.start.x(), r.trial.start.y()}},
                        {"goal", {r.trial.goal.x(), r.trial.goal.y()}},
                        {"success", r.success},
                        {"steps_to_success", r.steps_to_success},
                        {"min_distance", r.min_distance},
                        {"final_distance", r.final_distance}};
    if (!r.path.empty())
      e["path"] = r.path;
    recs.push_back(e);
  }
  nlohmann::json g = nlohmann::json::object();
  for (const auto& kv : groups)
    g[kv.first] = {{"trials", kv.second.trials},
                   {"successes", kv.second.successes},
                   {"success_rate", kv.second.success_rate},
                   {"mean_ood_distance", kv.second.mean_ood_distance}};
  return {{"success_rate", success_rate},
          {"trials", trials},
          {"successes", successes},
          {"groups", g},
          {"replan_ms_median", percentile(replan_ms, 0.5)},
          {"replan_ms_p95", percentile(replan_ms, 0.95)},
          {"replan_ms_per_env_median", percentile(replan_ms_per_env, 0.5)},
          {"replan_ms_per_env_p95", percentile(replan_ms_per_env, 0.95)},
          {"single_env_replan_ms_median", percentile(single_env_replan_ms, 0.5)},
          {"single_env_replan_ms_p95", percentile(single_env_replan_ms, 0.95)},
          {"single_env_replan_ms", single_env_replan_ms},
          {"single_env_replan_cpu_ms_median", percentile(single_env_replan_cpu_ms, 0.5)},
          {"single_env_replan_cpu_ms_p95", percentile(single_env_replan_cpu_ms, 0.95)},
          {"encode_ms_median", percentile(encode_ms, 0.5)},
          {"replan_calls", replan_ms.size()},
          {"seconds", seconds},
          {"threads", threads},
          {"trial_results", recs}};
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

MazeEvalReport evaluateMaze(model::WorldModel model, plan::Planner& planner, const std::vector<env::MazeTrial>& trials,
                            const MazeEvalConfig& cfg, int max_horizon, const env::PointMazePhysics& physics,
                            const env::MazeCameraConfig& camera, const std::function<void(int, int)>& progress)
{
  torch::NoGradGuard ng;
  model->eval();
  if (trials.empty())
    throw std::invalid_argument("evaluateMaze: no trials");
  if (max_horizon <= 0)
    throw std::invalid_argument(fmt::format("evaluateMaze: max_horizon = {} must be positive", max_horizon));
  const auto t_start = Clock::now();
  MazeEvalReport report;
  report.threads = at::get_num_threads();
  const int total = cfg.max_trials > 0 ? std::min<int>(cfg.max_trials, static_cast<int>(trials.size()))
                                       : static_cast<int>(trials.size());
  report.trials = total;
  report.records.resize(static_cast<size_t>(total));
  const int S = camera.out;
  const size_t frame = 3ULL * S * S;

  for (int first = 0; first < total; first += cfg.batch_envs)
  {
    const int n = std::min(cfg.batch_envs, total - first);
    std::vector<env::MazeLayout> layouts;
    for (int i = 0; i < n; ++i)
      layouts.push_back(env::MazeLayout::parse(trials[static_cast<size_t>(first + i)].layout));
    env::PointMazeEnv env(layouts, n, 0, physics, camera, env::MazeRenderBackend::kFast);
    env::BatchMatrix starts(n, 4), goals(n, 2);
    for (int i = 0; i < n; ++i)
    {
      const auto& tr = trials[static_cast<size_t>(first + i)];
      starts.row(i) << tr.start.x(), tr.start.y(), 0.0, 0.0;  // the reference zeroes the start velocity
      goals.row(i) << tr.goal.x(), tr.goal.y();
    }
    env.reset(starts);
    std::vector<uint8_t> obs(frame * static_cast<size_t>(n));
    std::vector<float> vel(2 * static_cast<size_t>(n), 0.f);
    // Goal observation: the agent rendered at the goal, zero velocity (reference 5.5).
    for (int i = 0; i < n; ++i)
      env.renderAt(i, goals(i, 0), goals(i, 1), obs.data() + frame * i);
    planner.reset(n);
    planner.setGoal(encodeMazeObservations(model, obs.data(), vel.data(), n, S));

    std::vector<double> min_dist(static_cast<size_t>(n), 1e9);
    std::vector<int> first_success(static_cast<size_t>(n), -1);
    auto record = [&](int i) { return first + i < cfg.record_paths; };
    auto score = [&](int t) {
      for (int i = 0; i < n; ++i)
      {
        const double d = (env.states().row(i).head<2>() - goals.row(i)).norm();
        min_dist[static_cast<size_t>(i)] = std::min(min_dist[static_cast<size_t>(i)], d);
        if (t > 0 && d < physics.success_distance && first_success[static_cast<size_t>(i)] < 0)
          first_success[static_cast<size_t>(i)] = t;
        if (record(i))
          report.records[static_cast<size_t>(first + i)].path.push_back(
              {static_cast<float>(env.states()(i, 0)), static_cast<float>(env.states()(i, 1))});
      }
    };
    score(0);
    plan::Plan current;
    env::BatchMatrix actions(n, 2);
    for (int t = 0; t < cfg.max_steps; ++t)
    {
      const int k = t % cfg.replan_every;
      if (k == 0)
      {
        const auto t0 = Clock::now();
        env.render(obs.data());
        for (int i = 0; i < n; ++i)
        {
          vel[2 * i] = static_cast<float>(env.states()(i, 2));
          vel[2 * i + 1] = static_cast<float>(env.states()(i, 3));
        }
        const auto z = encodeMazeObservations(model, obs.data(), vel.data(), n, S);
        const double enc = msSince(t0);
        current = planner.plan(z, std::min(cfg.max_steps - t, max_horizon), t == 0 ? 0 : cfg.replan_every);
        const double ms = msSince(t0);
        report.encode_ms.push_back(enc);
        report.replan_ms.push_back(ms);
        report.replan_ms_per_env.push_back(ms / n);
      }
      const auto a = current.actions.select(1, std::min<int64_t>(k, current.actions.size(1) - 1)).contiguous();
      const auto acc = a.accessor<float, 2>();
      for (int i = 0; i < n; ++i)
        for (int c = 0; c < 2; ++c)
        {
          const double v = acc[i][c];
          if (!std::isfinite(v))
            throw std::runtime_error(fmt::format("evaluateMaze: the planner returned a non-finite action (trial {})",
                                                 first + i));
          actions(i, c) = std::clamp(v, -1.0, 1.0);  // d4rl clips each component (the plan's norm bound is <= 1)
        }
      env.step(actions);
      score(t + 1);
      if (progress)  // agent steps of all trials, so that one large batch still reports as it goes
        progress(first * cfg.max_steps + n * (t + 1), total * cfg.max_steps);
    }
    for (int i = 0; i < n; ++i)
    {
      MazeTrialRecord& r = report.records[static_cast<size_t>(first + i)];
      r.trial = trials[static_cast<size_t>(first + i)];
      r.success = first_success[static_cast<size_t>(i)] >= 0;
      r.steps_to_success = first_success[static_cast<size_t>(i)];
      r.min_distance = min_dist[static_cast<size_t>(i)];
      r.final_distance = (env.states().row(i).head<2>() - goals.row(i)).norm();
    }
  }

  // One environment planned alone at the full horizon: the latency a single robot (the ROS node) sees.
  if (cfg.single_env_timing > 0)
  {
    const auto& tr = trials.front();
    env::PointMazeEnv env({env::MazeLayout::parse(tr.layout)}, 1, 0, physics, camera, env::MazeRenderBackend::kFast);
    env::BatchMatrix start(1, 4);
    start << tr.start.x(), tr.start.y(), 0.0, 0.0;
    env.reset(start);
    std::vector<uint8_t> obs(frame);
    std::vector<float> vel(2, 0.f);
    env.renderAt(0, tr.goal.x(), tr.goal.y(), obs.data());
    planner.reset(1);
    planner.setGoal(encodeMazeObservations(model, obs.data(), vel.data(), 1, S));
    const int h = std::min(cfg.max_steps, max_horizon);
    for (int i = 0; i < cfg.single_env_timing + 1; ++i)
    {
      const auto t0 = Clock::now();
      const double c0 = threadCpuMs();
      env.render(obs.data());
      const auto z = encodeMazeObservations(model, obs.data(), vel.data(), 1, S);
      planner.plan(z, h, i == 0 ? 0 : cfg.replan_every);
      if (i > 0)  // the first call warms caches and the allocator
      {
        report.single_env_replan_ms.push_back(msSince(t0));
        report.single_env_replan_cpu_ms.push_back(threadCpuMs() - c0);
      }
    }
  }

  report.tallyRecords();
  report.seconds = std::chrono::duration<double>(Clock::now() - t_start).count();
  return report;
}

}  // namespace eval
}  // namespace pldm
