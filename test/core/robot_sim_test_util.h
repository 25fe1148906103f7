// Checks of the RobotSim contract shared by the Two-Rooms (test_core) and PointMaze (test_maze) simulator tests.
// Needs only the torch-free pldm/env/robot_sim.h and gtest.
#pragma once

#include "pldm/env/robot_sim.h"

#include <gtest/gtest.h>

namespace pldm
{
namespace test
{
/// Before any command: the node's loop rate, the 0.5 s command watchdog, and a stopped first step.
inline void expectIdleBeforeAnyCommand(env::RobotSim& sim, double rate_hz)
{
  EXPECT_EQ(sim.rateHz(), rate_hz);
  EXPECT_EQ(sim.commandTimeout(), 0.5);
  EXPECT_TRUE(sim.step(0.0).watchdog_stopped) << "no command yet";
}

/// An over-the-bound command is taken, clamped; returns `r` for further checks.
inline env::CommandResult expectAcceptedClamped(const env::CommandResult& r)
{
  EXPECT_TRUE(r.accepted);
  EXPECT_TRUE(r.clamped);
  return r;
}
}  // namespace test
}  // namespace pldm
