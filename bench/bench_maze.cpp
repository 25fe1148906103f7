// Diverse-PointMaze benchmarks: MuJoCo + OSMesa render throughput (the reference pipeline, crop 346 px -> 64 px),
// the fast renderer, physics stepping and dataset generation.
// Machine-readable: pldm_bench_maze --benchmark_format=json

#include "pldm/envs/point_maze/generator.h"
#include "pldm/envs/point_maze/env.h"

#include <benchmark/benchmark.h>

#include <vector>

namespace
{
using namespace pldm;

env::MazeLayout layout()
{
  return env::MazeLayout::parse("####/#OOO/OO#O/#O#O");  // training map 0
}

/// MuJoCo's renderer per frame; range(0) = MSAA samples (4 = the reference's default, 0 = none).
void BM_RenderMujoco(benchmark::State& state)
{
  env::MazeCameraConfig cam;
  cam.offsamples = static_cast<int>(state.range(0));
  auto model = std::make_shared<env::PointMazeModel>(layout(), env::PointMazePhysics{}, cam);
  env::MujocoMazeRenderer r(model);
  std::vector<uint8_t> out(3 * 64 * 64);
  int64_t k = 0;
  for (auto _ : state)
  {
    r.render(2.0 + 0.001 * (k % 100), 3.0, out.data());
    ++k;
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(k), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderMujoco)->Arg(4)->Arg(0)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_RenderFast(benchmark::State& state)
{
  env::MazeCameraConfig cam;
  env::PointMazeModel model(layout(), env::PointMazePhysics{}, cam);
  const auto bg = env::buildMazeBackground(model);
  env::FastMazeRenderer r(cam, env::buildMazeSprite(cam));
  std::vector<uint8_t> out(3 * 64 * 64);
  int64_t k = 0;
  for (auto _ : state)
  {
    r.render(*bg, 1.0 + 0.00037 * (k % 8000), 3.0, out.data());
    ++k;
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(k), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderFast)->Unit(benchmark::kMicrosecond);

/// Agent steps (4 physics steps each) of a batch of range(0) environments.
void BM_StepBatch(benchmark::State& state)
{
  const int n = static_cast<int>(state.range(0));
  env::PointMazeEnv e({layout()}, n, 0);
  e.reset(e.sampleStarts());
  env::BatchMatrix a = env::BatchMatrix::Constant(n, 2, 0.3);
  int64_t steps = 0;
  for (auto _ : state)
  {
    a.col(0) = -a.col(0);
    e.step(a);
    steps += n;
  }
  state.counters["agent_steps_per_s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_StepBatch)->Arg(256)->Unit(benchmark::kMillisecond);

/// Dataset generation (states only), transitions per second; range(0) = transitions over the 5 training layouts.
void BM_GenerateDataset(benchmark::State& state)
{
  data::MazeDatasetConfig cfg;
  cfg.layouts = env::loadLayoutFile(std::string(PLDM_SOURCE_DIR) + "/config/point_maze/layouts/train_5.yaml");
  cfg.transitions = state.range(0);
  int64_t rows = 0;
  for (auto _ : state)
  {
    const auto ds = data::generateMazeDataset(cfg);
    rows += ds.numTransitions();
    benchmark::DoNotOptimize(ds.observations.data());
  }
  state.counters["transitions_per_s"] = benchmark::Counter(static_cast<double>(rows), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_GenerateDataset)->Arg(50000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
