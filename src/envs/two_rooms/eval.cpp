#include "pldm/envs/two_rooms/eval.h"

#include <ATen/Parallel.h>
#include "pldm/methods/pldm/pldm_agent.h"
#include "pldm/envs/two_rooms/entry.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <numeric>

namespace pldm
{
namespace eval
{
const Params<EvalConfig>& EvalConfig::params()
{
  using C = EvalConfig;
  static const auto table =
      Params<C>()
          .add("episodes", &C::episodes, 100, 1, 1000000, "seeded episodes of the level")
          .add("max_steps", &C::max_steps, 200, 1, 100000, "environment steps per episode at most")
          .add("replan_every", &C::replan_every, 1, 1, 10000, "environment steps between re-plans")
          .add("level", &C::level, "medium", {"medium", "easy"},
               "medium: start and goal in opposite rooms; easy: goal easy_span_steps steps away")
          .add("easy_span_steps", &C::easy_span_steps, 16, 1, 1000, "steps between start and goal of an easy episode")
          .add("seed", &C::seed, 42, 0, std::numeric_limits<int64_t>::max(), "the episodes' starts and goals")
          .add("success_distance", &C::success_distance, 1.41421356237, 1e-6, 1000.0,
               "px; success once within it (mean((p - g)^2) < 1, i.e. distance < sqrt(2))")
          .add("batch_envs", &C::batch_envs, 100, 1, 100000,
               "environments planned together (memory grows with it)")
          .add("record_paths", &C::record_paths, 8, 0, 100000, "episodes whose paths go into the report")
          .add("stop_on_success", &C::stop_on_success, false,
               "stop planning for an episode once it has succeeded (the reference runs all max_steps steps)");
  return table;
}

EvalConfig EvalConfig::fromConfig(const ConfigNode& n)
{
  return params().make(n);
}

nlohmann::json EvalConfig::toJson() const
{
  return params().toJson(*this);  // the seed stays unsigned (an unsigned member)
}

envs::TwoRoomsTaskConfig EvalConfig::tasks() const
{
  envs::TwoRoomsTaskConfig t;
  t.episodes = episodes;
  t.level = level;
  t.easy_span_steps = easy_span_steps;
  t.seed = seed;
  t.success_distance = success_distance;
  return t;
}

EvalProtocol EvalConfig::protocol() const
{
  EvalProtocol p = env::commonProtocol(*this);
  p.stop_on_success = stop_on_success;
  return p;
}

torch::Tensor encodeObservations(model::WorldModel& model, const data::Normalizer& normalizer, const uint8_t* obs,
                                 int n, int img_size, bool channels_last)
{
  const int64_t plane = static_cast<int64_t>(img_size) * img_size;
  auto x = torch::empty({n, 2, img_size, img_size});
  float* dst = x.data_ptr<float>();
  for (int i = 0; i < n; ++i)
    normalizer.normalizeObservation(obs + static_cast<size_t>(i) * 2 * plane, 2, plane, dst + i * 2 * plane);
  if (channels_last)
    x = x.contiguous(torch::MemoryFormat::ChannelsLast);
  torch::NoGradGuard ng;
  return model->encode(x);
}

EvalReport evaluateTwoRooms(model::WorldModel model, const data::Normalizer& normalizer,
                            const env::TwoRoomsGeometry& geometry, const plan::MppiConfig& planner_config,
                            const EvalConfig& cfg, const train::LocationProbe* probe,
                            const std::function<void(int, int)>& progress)
{
  torch::NoGradGuard ng;
  auto io = std::make_shared<envs::TwoRoomsMpcEnv>(geometry, normalizer, plan::MpcUnits{});
  auto planner = std::make_shared<plan::MppiPlanner>(model, normalizer, planner_config);
  methods::PldmAgentOptions opts;
  opts.replan_every = cfg.replan_every;
  opts.probe = std::shared_ptr<const train::LocationProbe>(probe, [](const train::LocationProbe*) {});  // caller's
  opts.planner_json = planner_config.toJson();
  methods::PldmAgent agent(model, io, planner, opts);
  const envs::TwoRoomsTasks tasks(geometry, cfg.tasks());
  EvalReport report = evaluate(agent, tasks, cfg.protocol(), [&](const EvalProgress& p) {
    if (progress)
      progress(p.decided, p.episodes);
  });
  report.threads = at::get_num_threads();
  return report;
}

}  // namespace eval
}  // namespace pldm
