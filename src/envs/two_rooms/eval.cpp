#include "pldm/envs/two_rooms/eval.h"

#include <ATen/Parallel.h>
#include "pldm/methods/pldm/pldm_agent.h"
#include "pldm/envs/two_rooms/entry.h"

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
  EvalProtocol p;
  p.max_steps = max_steps;
  p.replan_every = replan_every;
  p.batch_envs = batch_envs;
  p.record_paths = record_paths;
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
