// Training-step benchmarks: ms per optimizer step and windows/s for the faithful (IMPALA + GRU) and the fast
// (CNN + MLP) Two-Rooms models, at 1 and 2 threads. Machine-readable: pldm_bench_train --benchmark_format=json

#include "pldm/envs/two_rooms/generator.h"
#include "pldm/envs/registry.h"
#include "pldm/methods/registry.h"
#include "pldm/envs/two_rooms/loader.h"
#include "pldm/model/losses.h"
#include "pldm/model/world_model.h"
#include "pldm/plan/planner.h"
#include "pldm/runtime/torch_runtime.h"
#include "pldm/train/trainer.h"

#include <benchmark/benchmark.h>

#include <chrono>

namespace
{
// Before any config is parsed: a training config names its environment and its method.
const bool kRegistered = (pldm::envs::registerTwoRooms(), pldm::methods::registerPldm(), true);
using namespace pldm;

model::ModelConfig configFor(int which)
{
  model::ModelConfig c;
  if (which == 1)
  {
    c.encoder = "fast_cnn";
    c.predictor = "mlp";
    c.latent_dim = 32;
  }
  return c;
}

void BM_TrainStep(benchmark::State& state)
{
  const int which = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  runtime::initTorchRuntime({threads, true});
  data::TwoRoomsDatasetConfig dc;
  dc.transitions = 200 * 90;
  auto ds = std::make_shared<data::TrajectoryDataset>(data::generateTwoRoomsDataset(dc));
  data::LoaderConfig lc;
  data::WindowLoader loader(ds, dc.geometry, lc, data::fitNormalizer(*ds, dc.geometry, 2000, 0));
  data::WindowBatch b;
  loader.next(b);
  torch::manual_seed(0);
  auto m = model::makeWorldModel(configFor(which));
  {
    torch::NoGradGuard ng;
    for (auto& p : m->parameters())
      if (p.dim() == 4)
        p.set_data(p.contiguous(torch::MemoryFormat::ChannelsLast));
  }
  model::JepaLoss loss(model::LossConfig{}, m->latentShape(), 2);
  torch::optim::Adam opt(m->parameters(), torch::optim::AdamOptions(1e-4).weight_decay(1e-6));
  const int B = b.batch, T = b.window;
  std::vector<int64_t> zs = {T, B};
  for (auto d : m->latentShape())
    zs.push_back(d);
  auto x = torch::from_blob(b.states.data(), {B, T, 2, 65, 65}).transpose(0, 1).reshape({T * B, 2, 65, 65})
               .contiguous(torch::MemoryFormat::ChannelsLast);
  auto acts = torch::from_blob(b.actions.data(), {B, T - 1, 2}).transpose(0, 1).contiguous();
  auto step = [&]() {
    auto z = m->encode(x).view(zs);
    auto out = loss->forward(z, m->rolloutAll(z[0], acts), acts);
    opt.zero_grad();
    out.total.backward();
    opt.step();
    return out.total.item<float>();
  };
  // Warm-up: fills the allocator cache and creates oneDNN primitives, which the first steps pay for.
  for (int i = 0; i < 2; ++i)
    step();
  for (auto _ : state)
    benchmark::DoNotOptimize(step());
  state.counters["windows_per_s"] = benchmark::Counter(static_cast<double>(B) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["threads"] = threads;
  state.SetLabel(which == 0 ? "faithful impala+gru" : "fast cnn+mlp");
}
BENCHMARK(BM_TrainStep)->ArgsProduct({{0, 1}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(3.0);

/// The planner's inner loop: `samples` action sequences rolled out `horizon` steps from one latent, no gradients.
void BM_PredictorRollout(benchmark::State& state)
{
  const int which = static_cast<int>(state.range(0));
  const int64_t samples = state.range(1), horizon = state.range(2);
  runtime::initTorchRuntime({1, true});
  torch::manual_seed(0);
  auto m = model::makeWorldModel(configFor(which));
  m->eval();
  torch::NoGradGuard ng;
  const auto z0 = m->encode(torch::randn({1, 2, 65, 65})).expand({samples, -1}).contiguous();
  const auto acts = torch::randn({horizon, samples, 2});
  m->rollout(0, z0, acts);  // warm-up
  for (auto _ : state)
    benchmark::DoNotOptimize(m->rollout(0, z0, acts).data_ptr());
  state.counters["sample_steps_per_s"] =
      benchmark::Counter(static_cast<double>(samples * horizon) * state.iterations(), benchmark::Counter::kIsRate);
  state.SetLabel(which == 0 ? "faithful gru-512" : "fast mlp-32");
}
BENCHMARK(BM_PredictorRollout)->ArgsProduct({{0, 1}, {500}, {16, 96}})->Unit(benchmark::kMillisecond)->UseRealTime();
/// One full MPC re-plan of the shipped default model (config/two_rooms/train/fast.yaml) with the shipped fast eval
/// planner (config/two_rooms/eval/fast.yaml): encode the observation, then one MPPI call over the whole horizon,
/// for `envs` robots planned together. Weights are random: the cost of a re-plan does not depend on them.
void BM_Replan(benchmark::State& state)
{
  const int envs = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  runtime::initTorchRuntime({threads, true});
  auto tc = train::TrainConfig::fromFile(PLDM_SOURCE_DIR "/config/two_rooms/train/fast.yaml");
  tc.model.action_chunk = static_cast<int>(state.range(2));  // actions per predictor call
  auto root = ConfigNode::loadFile(PLDM_SOURCE_DIR "/config/two_rooms/eval/fast.yaml");
  const auto pc = plan::MppiConfig::fromConfig(root.child("planner"));
  torch::manual_seed(0);
  auto m = model::makeWorldModel(tc.model);
  m->eval();
  {
    torch::NoGradGuard ng;
    for (auto& p : m->parameters())
      if (p.dim() == 4)
        p.set_data(p.contiguous(torch::MemoryFormat::ChannelsLast));
  }
  plan::MppiPlanner planner(m, data::Normalizer::identity(), pc);
  planner.reset(envs);
  const auto obs = torch::randn({envs, 2, 65, 65}).contiguous(torch::MemoryFormat::ChannelsLast);
  {
    torch::NoGradGuard ng;
    planner.setGoal(m->encode(torch::randn({envs, 2, 65, 65}).contiguous(torch::MemoryFormat::ChannelsLast)));
  }
  auto replan = [&]() {
    torch::NoGradGuard ng;
    return planner.plan(m->encode(obs), pc.max_horizon, 1).actions;
  };
  replan();  // warm-up: allocator cache and oneDNN primitives
  double total_ms = 0.0;
  for (auto _ : state)
  {
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(replan().data_ptr());
    total_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  state.counters["ms_per_env"] = total_ms / static_cast<double>(state.iterations()) / envs;
  state.counters["threads"] = threads;
  state.counters["samples"] = pc.num_samples;
  state.counters["horizon"] = pc.max_horizon;
  state.counters["action_chunk"] = tc.model.action_chunk;
  state.SetLabel(tc.model.encoder + "+" + tc.model.predictor);
}
// Args: robots planned together, torch threads, actions per predictor call.
BENCHMARK(BM_Replan)->ArgsProduct({{1, 20}, {1, 2}, {1, 3, 5}})->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);
}  // namespace

BENCHMARK_MAIN();
