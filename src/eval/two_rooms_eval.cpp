#include "pldm/eval/two_rooms_eval.h"

#include <ATen/Parallel.h>
#include "pldm/common/stopwatch.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <numeric>

namespace pldm
{
namespace eval
{
namespace
{
using Clock = SteadyClock;
}  // namespace

double percentile(std::vector<double> v, double q)
{
  if (v.empty())
    return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos)), hi = static_cast<size_t>(std::ceil(pos));
  return v[lo] + (v[hi] - v[lo]) * (pos - static_cast<double>(lo));
}

EvalConfig EvalConfig::fromConfig(const ConfigNode& n)
{
  EvalConfig c;
  c.episodes = static_cast<int>(n.getInt("episodes", c.episodes, 1, 1000000));
  c.max_steps = static_cast<int>(n.getInt("max_steps", c.max_steps, 1, 100000));
  c.replan_every = static_cast<int>(n.getInt("replan_every", c.replan_every, 1, 10000));
  c.level = n.getEnum("level", c.level, {"medium", "easy"});
  c.easy_span_steps = static_cast<int>(n.getInt("easy_span_steps", c.easy_span_steps, 1, 1000));
  c.seed = static_cast<uint64_t>(n.getInt("seed", static_cast<int64_t>(c.seed), 0, std::numeric_limits<int64_t>::max()));
  c.success_distance = n.getDouble("success_distance", c.success_distance, 1e-6, 1000.0);
  c.batch_envs = static_cast<int>(n.getInt("batch_envs", c.batch_envs, 1, 100000));
  c.record_paths = static_cast<int>(n.getInt("record_paths", c.record_paths, 0, 100000));
  c.stop_on_success = n.getBool("stop_on_success", c.stop_on_success);
  return c;
}

nlohmann::json EvalConfig::toJson() const
{
  return {{"episodes", episodes},       {"max_steps", max_steps}, {"replan_every", replan_every},
          {"level", level},             {"easy_span_steps", easy_span_steps}, {"seed", seed},
          {"success_distance", success_distance}, {"batch_envs", batch_envs}, {"record_paths", record_paths},
          {"stop_on_success", stop_on_success}};
}

LocationProbe::LocationProbe(const std::string& path)
{
  if (!std::filesystem::exists(path))
    throw std::runtime_error(fmt::format("{}: no such probe file", path));
  torch::serialize::InputArchive ar;
  try
  {
    ar.load_from(path);
    torch::Tensor d, h;
    ar.read("latent_numel", d);
    ar.read("hidden", h);
    net_ = torch::nn::Sequential(torch::nn::Linear(d.item<int64_t>(), h.item<int64_t>()),
                                 torch::nn::Functional(torch::relu), torch::nn::Linear(h.item<int64_t>(), 2));
    torch::NoGradGuard ng;
    for (auto& p : net_->named_parameters())
    {
      torch::Tensor v;
      ar.read(p.key(), v);
      if (v.sizes() != p.value().sizes())
        throw std::runtime_error(fmt::format("tensor {} has the wrong shape", p.key()));
      p.value().copy_(v);
    }
    ar.read("location_mean", mean_);
    ar.read("location_std", std_);
  }
  catch (const std::exception& e)
  {
    std::string what = e.what();
    throw std::runtime_error(fmt::format("{}: not a readable probe: {}", path, what.substr(0, what.find('\n'))));
  }
}

torch::Tensor LocationProbe::predict(const torch::Tensor& latents) const
{
  torch::NoGradGuard ng;
  return net_->forward(latents.to(torch::kCPU).flatten(1)) * std_ + mean_;
}

nlohmann::json EvalReport::toJson(bool with_paths) const
{
  nlohmann::json eps = nlohmann::json::array();
  for (const auto& r : records)
  {
    nlohmann::json e = {{"start", r.start},         {"goal", r.goal},
                        {"success", r.success},     {"steps_to_success", r.steps_to_success},
                        {"min_distance", r.min_distance}, {"final_distance", r.final_distance}};
    if (with_paths && !r.path.empty())
    {
      e["path"] = r.path;
      e["planned_path"] = r.planned_path;
    }
    eps.push_back(e);
  }
  return {{"success_rate", success_rate},
          {"episodes", episodes},
          {"successes", successes},
          {"mean_steps_to_success", mean_steps_to_success},
          {"replan_ms_median", replan_ms_median},
          {"replan_ms_p95", replan_ms_p95},
          {"replan_ms_per_env_median", percentile(replan_ms_per_env, 0.5)},
          {"encode_ms_median", percentile(encode_ms, 0.5)},
          {"episode_seconds_mean", episode_seconds_mean},
          {"threads", threads},
          {"episode_results", eps}};
}

torch::Tensor encodeObservations(model::WorldModel& model, const data::Normalizer& normalizer, const uint8_t* obs,
                                 int n, int img_size, bool channels_last)
{
  const int64_t plane = static_cast<int64_t>(img_size) * img_size;
  auto x = torch::empty({n, 2, img_size, img_size});
  float* dst = x.data_ptr<float>();
  for (int i = 0; i < n; ++i)
    normalizer.normalizeObservation(obs + static_cast<size_t>(i) * 2 * plane, plane, dst + i * 2 * plane);
  if (channels_last)
    x = x.contiguous(torch::MemoryFormat::ChannelsLast);
  torch::NoGradGuard ng;
  return model->encode(x);
}

EvalReport evaluateTwoRooms(model::WorldModel model, const data::Normalizer& normalizer,
                            const env::TwoRoomsGeometry& geometry, const plan::MppiConfig& planner_config,
                            const EvalConfig& cfg, const LocationProbe* probe, const std::function<void(int, int)>& progress)
{
  torch::NoGradGuard ng;
  model->eval();
  EvalReport report;
  report.episodes = cfg.episodes;
  report.threads = at::get_num_threads();
  // Episodes are drawn up front from the eval seed, so they do not depend on the batch size.
  Rng episode_rng(cfg.seed);
  std::vector<env::EpisodeSpec> specs;
  for (int e = 0; e < cfg.episodes; ++e)
    specs.push_back(env::sampleEpisode(geometry, cfg.level, episode_rng, cfg.easy_span_steps));
  report.records.resize(static_cast<size_t>(cfg.episodes));
  plan::MppiPlanner planner(model, normalizer, planner_config);
  const int64_t obs_size = 2LL * geometry.img_size * geometry.img_size;
  double wall_s = 0.0;

  for (int first = 0; first < cfg.episodes; first += cfg.batch_envs)
  {
    const int n = std::min(cfg.batch_envs, cfg.episodes - first);
    const auto t_batch = Clock::now();
    env::TwoRoomsEnv env(geometry, n, env::CollisionModel::kSlide, cfg.seed * 1000003ULL + static_cast<uint64_t>(first));
    env::BatchMatrix starts(n, 2), goals(n, 2);
    for (int i = 0; i < n; ++i)
    {
      starts.row(i) << specs[first + i].start.x(), specs[first + i].start.y();
      goals.row(i) << specs[first + i].goal.x(), specs[first + i].goal.y();
    }
    env.reset(starts);
    std::vector<uint8_t> obs(static_cast<size_t>(n * obs_size));
    // Goal observations: the same rendering with the dot at the goal.
    {
      env::TwoRoomsEnv goal_env(geometry, n, env::CollisionModel::kSlide, 0);
      goal_env.reset(goals);
      goal_env.render(obs.data());
    }
    planner.reset(n);
    {
      std::vector<uint64_t> ids(static_cast<size_t>(n));
      for (int i = 0; i < n; ++i)
        ids[static_cast<size_t>(i)] = static_cast<uint64_t>(first + i);  // streams follow episodes, not batches
      planner.seedStreams(ids);
    }
    planner.setGoal(encodeObservations(model, normalizer, obs.data(), n, geometry.img_size));

    std::vector<double> min_dist(static_cast<size_t>(n), 1e9);
    std::vector<int> first_success(static_cast<size_t>(n), -1);
    auto score = [&](int t) {
      for (int i = 0; i < n; ++i)
      {
        const double d = (env.states().row(i) - goals.row(i)).norm();
        min_dist[static_cast<size_t>(i)] = std::min(min_dist[static_cast<size_t>(i)], d);
        if (d < cfg.success_distance && first_success[static_cast<size_t>(i)] < 0)
          first_success[static_cast<size_t>(i)] = t;
      }
    };
    auto record = [&](int i) { return first + i < cfg.record_paths; };
    auto push_path = [&]() {
      for (int i = 0; i < n; ++i)
        if (record(i))
          report.records[static_cast<size_t>(first + i)].path.push_back(
              {static_cast<float>(env.states()(i, 0)), static_cast<float>(env.states()(i, 1))});
    };
    score(0);
    push_path();
    plan::Plan current;
    env::BatchMatrix actions(n, 2);
    std::vector<int64_t> active(static_cast<size_t>(n));  // environments still planned, in planner order
    for (int i = 0; i < n; ++i)
      active[static_cast<size_t>(i)] = i;
    std::vector<uint8_t> active_obs;
    for (int t = 0; t < cfg.max_steps; ++t)
    {
      const int k = t % cfg.replan_every;
      if (k == 0)
      {
        if (cfg.stop_on_success && t > 0)
        {
          std::vector<int64_t> keep_pos, keep_env;
          for (size_t j = 0; j < active.size(); ++j)
            if (first_success[static_cast<size_t>(active[j])] < 0)
            {
              keep_pos.push_back(static_cast<int64_t>(j));
              keep_env.push_back(active[j]);
            }
          if (keep_env.empty())
            break;  // every episode of the batch is decided
          if (keep_env.size() < active.size())
          {
            planner.retain(keep_pos);
            active = keep_env;
          }
        }
        const auto t0 = Clock::now();
        env.render(obs.data());
        const int m = static_cast<int>(active.size());
        const uint8_t* enc_obs = obs.data();
        if (m < n)
        {
          active_obs.resize(static_cast<size_t>(m * obs_size));
          for (int j = 0; j < m; ++j)
            std::copy_n(obs.data() + active[static_cast<size_t>(j)] * obs_size, obs_size,
                        active_obs.data() + static_cast<int64_t>(j) * obs_size);
          enc_obs = active_obs.data();
        }
        const auto z = encodeObservations(model, normalizer, enc_obs, m, geometry.img_size);
        const double enc = msSince(t0);
        current = planner.plan(z, cfg.max_steps - t, t == 0 ? 0 : cfg.replan_every);
        report.encode_ms.push_back(enc);
        report.replan_ms.push_back(msSince(t0));
        report.replan_ms_per_env.push_back(report.replan_ms.back() / m);
        if (t == 0 && probe)
        {
          const int64_t H = current.latents.size(1);
          const auto px = probe->predict(current.latents.reshape({n * H, -1})).view({n, H, 2});
          for (int i = 0; i < n; ++i)
            if (record(i))
              for (int64_t h = 0; h < H; ++h)
                report.records[static_cast<size_t>(first + i)].planned_path.push_back(
                    {px[i][h][0].item<float>(), px[i][h][1].item<float>()});
        }
      }
      const auto a = current.actions.select(1, std::min<int64_t>(k, current.actions.size(1) - 1)).contiguous();
      const auto acc = a.accessor<float, 2>();
      actions.setZero();  // decided episodes stand still
      for (size_t j = 0; j < active.size(); ++j)
      {
        actions(active[j], 0) = acc[static_cast<int64_t>(j)][0];
        actions(active[j], 1) = acc[static_cast<int64_t>(j)][1];
      }
      env.step(actions);
      score(t + 1);
      push_path();
      if (progress)  // decided episodes, so that one large batch still reports as it goes
        progress(first + static_cast<int>(std::count_if(first_success.begin(), first_success.end(),
                                                        [](int s) { return s >= 0; })),
                 cfg.episodes);
    }
    for (int i = 0; i < n; ++i)
    {
      EpisodeRecord& r = report.records[static_cast<size_t>(first + i)];
      r.start = {starts(i, 0), starts(i, 1)};
      r.goal = {goals(i, 0), goals(i, 1)};
      r.success = first_success[static_cast<size_t>(i)] >= 0;
      r.steps_to_success = first_success[static_cast<size_t>(i)];
      r.min_distance = min_dist[static_cast<size_t>(i)];
      r.final_distance = (env.states().row(i) - goals.row(i)).norm();
    }
    wall_s += std::chrono::duration<double>(Clock::now() - t_batch).count();
    if (progress)
      progress(first + n, cfg.episodes);
  }
  double steps = 0.0;
  for (const auto& r : report.records)
    if (r.success)
    {
      ++report.successes;
      steps += r.steps_to_success;
    }
  report.success_rate = static_cast<double>(report.successes) / report.episodes;
  report.mean_steps_to_success = report.successes ? steps / report.successes : 0.0;
  report.replan_ms_median = percentile(report.replan_ms, 0.5);
  report.replan_ms_p95 = percentile(report.replan_ms, 0.95);
  report.episode_seconds_mean = wall_s / report.episodes;
  return report;
}

}  // namespace eval
}  // namespace pldm
