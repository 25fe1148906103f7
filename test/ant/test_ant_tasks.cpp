// Ant U-Maze's evaluation tasks and controller conventions.

#include "pldm/envs/ant_umaze/entry.h"
#include "pldm/envs/ant_umaze/sim.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace pldm;
using namespace pldm::envs;

TEST(AntTasks, TrialsAlternateTheTwoOneTurnTasks)
{
  AntEvalConfig c;
  c.seed = 5;
  const auto trials = antTrials(c);
  ASSERT_EQ(trials.size(), 10u);
  for (size_t k = 0; k < trials.size(); ++k)
  {
    const auto& t = trials[k];
    EXPECT_EQ(t.task, k % 2 == 0 ? "A" : "B");
    const Eigen::Vector2d s = t.task == "A" ? env::AntMaze::cellCentre(1, 1) : env::AntMaze::cellCentre(1, 3);
    const Eigen::Vector2d g = t.task == "A" ? env::AntMaze::cellCentre(3, 3) : env::AntMaze::cellCentre(3, 1);
    EXPECT_LE((t.start - s).cwiseAbs().maxCoeff(), 1.0);
    EXPECT_LE((t.goal - g).cwiseAbs().maxCoeff(), 1.0);
    EXPECT_GT((t.start - s).norm(), 0.0);
  }
  // Seeded; another seed, other points; goal_noise off puts the goal on the cell centre.
  EXPECT_EQ(antTrials(c)[3].goal, trials[3].goal);
  c.seed = 6;
  EXPECT_NE(antTrials(c)[3].goal, trials[3].goal);
  c.goal_noise = false;
  c.tasks = "B";
  for (const auto& t : antTrials(c))
  {
    EXPECT_EQ(t.task, "B");
    EXPECT_EQ(t.goal, env::AntMaze::cellCentre(3, 1));
  }
}

TEST(AntTasks, EpisodesStartAtTheTrialAndObserveTheState)
{
  AntEvalConfig c;
  c.trials = 4;
  AntTasks tasks(c);
  EXPECT_EQ(tasks.numTasks(), 4);
  EXPECT_EQ(tasks.actionDim(), 8);
  EXPECT_DOUBLE_EQ(tasks.successDistance(), 0.5);
  EXPECT_FALSE(tasks.successAtStart());
  EXPECT_EQ(tasks.task(1).group, "B");
  auto batch = tasks.start(1, 2);
  ASSERT_EQ(batch->size(), 2);
  env::ObservationBatch obs, goals;
  batch->observe(obs);
  batch->goals(goals);
  EXPECT_EQ(obs.image.size(), 0);
  ASSERT_EQ(obs.proprio_dim, 29);
  for (int i = 0; i < 2; ++i)
  {
    const auto& t = tasks.task(1 + i);
    EXPECT_FLOAT_EQ(obs.proprioOf(i)[0], static_cast<float>(t.start[0]));
    EXPECT_FLOAT_EQ(obs.proprioOf(i)[1], static_cast<float>(t.start[1]));
    EXPECT_FLOAT_EQ(goals.proprioOf(i)[0], static_cast<float>(t.goal[0]));
    EXPECT_FLOAT_EQ(goals.proprioOf(i)[1], static_cast<float>(t.goal[1]));
    EXPECT_NEAR(batch->goalDistance(i), std::hypot(t.goal[0] - t.start[0], t.goal[1] - t.start[1]), 1e-9);
    EXPECT_GT(batch->goalDistance(i), 8.0);
  }
  // The same trials started again are the same episodes (trial k's reset comes from its own stream).
  auto again = tasks.start(1, 1);
  env::ObservationBatch g2;
  again->goals(g2);
  for (int k = 0; k < 29; ++k)
    EXPECT_EQ(g2.proprioOf(0)[k], goals.proprioOf(0)[k]) << k;
  // Commands beyond [-1, 1] are clipped; a non-finite one is refused.
  env::BatchMatrix a = env::BatchMatrix::Constant(2, 8, 3.0);
  batch->step(a);
  a(1, 2) = NAN;
  EXPECT_THROW(batch->step(a), std::runtime_error);
  EXPECT_THROW(tasks.start(3, 2), std::out_of_range);
}

TEST(AntMpcEnv, PositionsCommandsAndModels)
{
  AntMpcEnv io;
  EXPECT_TRUE(io.stateObservation());
  EXPECT_EQ(io.proprioDim(), 29);
  EXPECT_EQ(io.commandKind(), plan::CommandKind::kEffort);
  EXPECT_EQ(io.checkPosition({8.0, 8.0}), "");
  EXPECT_NE(io.checkPosition({4.0, 4.0}).find("in a wall"), std::string::npos);
  EXPECT_NE(io.checkPosition({30.0, 0.0}).find("outside the maze"), std::string::npos);
  EXPECT_NE(io.checkPosition({NAN, 0.0}).find("not finite"), std::string::npos);
  const auto cmd = io.actionToCommand({2.0, -3.0, 0.5, 0, 0, 0, 0, 0});
  EXPECT_EQ(cmd[0], 1.0);
  EXPECT_EQ(cmd[1], -1.0);
  EXPECT_EQ(cmd[2], 0.5);
  EXPECT_EQ(io.checkModel(3, 64, 8, 27), "");
  EXPECT_NE(io.checkModel(3, 64, 2, 2), "");  // a maze model
}

TEST(AntMpcEnv, StateFromTheRobotsReportAndTheRestingGoal)
{
  AntMpcEnv io;
  // A robot report of a known state: the 29 values come back in MuJoCo's order.
  env::AntSim sim(env::AntSimConfig{});
  sim.setCommand({0.5, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5, -0.5}, 0.0);
  for (int t = 0; t < 8; ++t)
    sim.step(0.01 * t);
  plan::RobotState r;
  const auto p = sim.position();
  const auto q = sim.orientation();
  r.position = {p.x(), p.y(), p.z()};
  r.orientation = {q.w(), q.x(), q.y(), q.z()};
  const Eigen::Vector3d vb = q.conjugate() * sim.linearVelocityWorld();
  r.linear_velocity_body = {vb.x(), vb.y(), vb.z()};
  const auto w = sim.angularVelocityBody();
  r.angular_velocity_body = {w.x(), w.y(), w.z()};
  // Joints in another order than the model's: matched by name.
  const auto jp = sim.jointPositions(), jv = sim.jointVelocities();
  for (int k = 7; k >= 0; --k)
  {
    r.joint_names.push_back(env::kAntJointNames[static_cast<size_t>(k)]);
    r.joint_positions.push_back(jp[static_cast<size_t>(k)]);
    r.joint_velocities.push_back(jv[static_cast<size_t>(k)]);
  }
  std::vector<float> s;
  ASSERT_EQ(io.stateFromRobot(r, &s), "");
  ASSERT_EQ(s.size(), 29u);
  for (int k = 0; k < 29; ++k)
    EXPECT_NEAR(s[static_cast<size_t>(k)], sim.state()[k], 1e-5 * std::max(1.0, std::abs(sim.state()[k]))) << k;
  r.joint_names[3] = "knee_9";
  EXPECT_NE(io.stateFromRobot(r, &s).find("no "), std::string::npos);
  r.joint_names[3] = env::kAntJointNames[4];
  r.position[0] = NAN;
  EXPECT_NE(io.stateFromRobot(r, &s), "");

  // The resting goal: at the position, standing, still, every joint within its range.
  const auto g = io.restingState({8.0, 8.0});
  ASSERT_EQ(g.size(), 29u);
  EXPECT_EQ(g[0], 8.0f);
  EXPECT_EQ(g[1], 8.0f);
  EXPECT_GT(g[2], 0.2f);
  EXPECT_LT(g[2], 1.0f);
  for (int k = 15; k < 29; ++k)
    EXPECT_EQ(g[static_cast<size_t>(k)], 0.0f);
  EXPECT_GT(g[8], 0.4f);   // ankle_1's range is [30, 70] degrees: the settling pushed it in from 0
  EXPECT_LT(g[10], -0.4f);  // ankle_2's is [-70, -30]
}
