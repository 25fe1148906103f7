#pragma once
/// @file stopwatch.h
/// Wall-clock timing helpers shared by the planner, the evaluator and the tools.

#include <chrono>

namespace pldm
{
using SteadyClock = std::chrono::steady_clock;

/// Milliseconds elapsed since `t0`.
inline double msSince(SteadyClock::time_point t0)
{
  return std::chrono::duration<double, std::milli>(SteadyClock::now() - t0).count();
}
}  // namespace pldm
