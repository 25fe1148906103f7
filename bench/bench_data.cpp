// Data-pipeline benchmarks: generation throughput (transitions/s) and loader throughput (windows/s).
// Machine-readable: pldm_bench_data --benchmark_format=json

#include "pldm/envs/two_rooms/generator.h"
#include "pldm/envs/two_rooms/loader.h"

#include <benchmark/benchmark.h>

namespace
{
using namespace pldm;

void BM_GenerateGoodQuality(benchmark::State& state)
{
  data::TwoRoomsDatasetConfig cfg;
  cfg.transitions = state.range(0);
  int64_t rows = 0;
  for (auto _ : state)
  {
    const auto ds = data::generateTwoRoomsDataset(cfg);
    rows += ds.rows();
    benchmark::DoNotOptimize(ds.locations.data());
  }
  state.counters["transitions_per_s"] = benchmark::Counter(static_cast<double>(rows), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_GenerateGoodQuality)->Arg(92160)->Unit(benchmark::kMillisecond);

void BM_LoaderBatch(benchmark::State& state)
{
  data::TwoRoomsDatasetConfig cfg;
  cfg.transitions = 92160;
  auto ds = std::make_shared<data::TrajectoryDataset>(data::generateTwoRoomsDataset(cfg));
  const auto norm = data::fitNormalizer(*ds, cfg.geometry, 4096, 0);
  data::LoaderConfig lc;
  lc.batch_size = static_cast<int>(state.range(0));
  data::WindowLoader loader(ds, cfg.geometry, lc, norm);
  data::WindowBatch batch;
  int64_t windows = 0, epoch = 0;
  for (auto _ : state)
  {
    if (!loader.next(batch))
    {
      loader.startEpoch(++epoch);
      loader.next(batch);
    }
    windows += batch.batch;
    benchmark::DoNotOptimize(batch.states.data());
  }
  state.counters["windows_per_s"] = benchmark::Counter(static_cast<double>(windows), benchmark::Counter::kIsRate);
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(windows * lc.window), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LoaderBatch)->Arg(64)->Unit(benchmark::kMillisecond);
}  // namespace

BENCHMARK_MAIN();
