// Ant U-Maze's evaluation tasks and controller conventions.

#include "pldm/envs/ant_umaze/entry.h"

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
