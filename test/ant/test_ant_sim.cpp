// The Ant as a simulated robot (the ant_umaze_sim node's core): commands, the watchdog, placement, joint states.

#include "pldm/envs/ant_umaze/sim.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace pldm::env;

TEST(AntSim, CommandsAreCheckedAndClipped)
{
  AntSim sim(AntSimConfig{});
  auto r = sim.setCommand({0.1, 0.2}, 0.0);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.message.find("takes 8 efforts"), std::string::npos);
  std::vector<double> c(8, 0.5);
  c[3] = NAN;
  r = sim.setCommand(c, 0.0);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.message.find("non-finite"), std::string::npos);
  EXPECT_TRUE(sim.watchdogActive(0.0));  // nothing accepted yet
  c[3] = 2.0;
  r = sim.setCommand(c, 0.0);
  EXPECT_TRUE(r.accepted);
  EXPECT_TRUE(r.clamped);
  const auto info = sim.step(0.05);
  EXPECT_FALSE(info.watchdog_stopped);
  EXPECT_EQ(info.applied[3], 1.0);
  EXPECT_EQ(info.applied[0], 0.5);
  // The efforts as joint states report them: N m, joint order (actuator 0 drives hip_4, joint 6).
  const auto e = sim.jointEfforts();
  EXPECT_DOUBLE_EQ(e[6], 15.0);
  EXPECT_DOUBLE_EQ(e[1], 30.0);  // actuator 3 = ankle_1 = joint 1
  EXPECT_TRUE(sim.healthy());
}

TEST(AntSim, TheWatchdogRelaxesTheMotors)
{
  AntSimConfig cfg;
  cfg.command_timeout_s = 0.3;
  AntSim sim(cfg);
  EXPECT_TRUE(sim.step(0.0).watchdog_stopped);
  sim.setCommand(std::vector<double>(8, 0.7), 1.0);
  EXPECT_FALSE(sim.step(1.2).watchdog_stopped);
  const auto late = sim.step(1.31);
  EXPECT_TRUE(late.watchdog_stopped);
  for (double a : late.applied)
    EXPECT_EQ(a, 0.0);
  for (double e : sim.jointEfforts())
    EXPECT_EQ(e, 0.0);
}

TEST(AntSim, PlacementChecksTheMaze)
{
  AntSim sim(AntSimConfig{});
  EXPECT_EQ(sim.position().head<2>(), Eigen::Vector2d(0.0, 0.0));
  EXPECT_NEAR(sim.position().z(), 0.75, 0.1 + 1e-9);
  EXPECT_THROW(sim.teleport({4.0, 4.0}), std::invalid_argument);   // a wall cell
  EXPECT_THROW(sim.teleport({0.0, 1.8}), std::invalid_argument);   // too close to one
  EXPECT_THROW(sim.teleport({40.0, 0.0}), std::invalid_argument);  // outside
  EXPECT_THROW(sim.teleport({NAN, 0.0}), std::invalid_argument);
  sim.setCommand(std::vector<double>(8, 0.3), 0.0);
  sim.step(0.0);
  sim.teleport({8.0, 8.0});
  EXPECT_EQ(sim.position().head<2>(), Eigen::Vector2d(8.0, 8.0));
  EXPECT_EQ(sim.steps(), 0);
  EXPECT_TRUE(sim.watchdogActive(0.01));  // the old command is dropped
  AntSimConfig bad;
  bad.start = {4.0, 4.0};
  EXPECT_THROW(AntSim{bad}, std::invalid_argument);
}

TEST(AntSim, StateAccessorsMatchTheState)
{
  AntSim sim(AntSimConfig{});
  sim.setCommand({0.5, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5, -0.5}, 0.0);
  for (int t = 0; t < 5; ++t)
    sim.step(0.01 * t);
  const double* s = sim.state();
  EXPECT_EQ(sim.jointPositions()[0], s[7]);
  EXPECT_EQ(sim.jointVelocities()[7], s[28]);
  EXPECT_EQ(sim.linearVelocityWorld().x(), s[15]);
  EXPECT_EQ(sim.angularVelocityBody().z(), s[20]);
  EXPECT_NEAR(sim.orientation().norm(), 1.0, 1e-12);
  EXPECT_NE(sim.describe().find("10 Hz"), std::string::npos);
}
