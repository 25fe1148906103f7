#pragma once
/// @file stopwatch.h
/// Wall-clock timing helpers shared by the planner, the evaluator and the tools.

#include <chrono>
#include <ctime>

namespace pldm
{
using SteadyClock = std::chrono::steady_clock;

/// Milliseconds elapsed since `t0`.
inline double msSince(SteadyClock::time_point t0)
{
  return std::chrono::duration<double, std::milli>(SteadyClock::now() - t0).count();
}
/// CPU time of the calling thread in ms: with 1 torch thread all planning work runs here, so this is the cost of a
/// call independent of other processes competing for the cores (wall time is reported beside it).
inline double threadCpuMs()
{
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

}  // namespace pldm
