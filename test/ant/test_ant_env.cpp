// Ant U-Maze's model and environment: the MJCF, the actuator order, stable physics, the maze's conventions and
// walls, the reset sequence and the per-ant random streams.

#include "pldm/envs/ant_umaze/env.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <string>

using namespace pldm;
using namespace pldm::env;

TEST(AntModel, CompilesWithTheAntsDimensions)
{
  const AntMaze maze = AntMaze::uMaze();
  for (const AntMaze* m : {&maze, static_cast<const AntMaze*>(nullptr)})
  {
    AntModel model(m);
    const mjModel* mm = model.model();
    EXPECT_EQ(mm->nq, 15);
    EXPECT_EQ(mm->nv, 14);
    EXPECT_EQ(mm->nu, 8);
    EXPECT_DOUBLE_EQ(mm->opt.timestep, 0.02);
    EXPECT_EQ(mm->opt.integrator, mjINT_RK4);
    // The torso starts at z = 0.75 with the identity orientation (Gymnasium's reset base).
    EXPECT_DOUBLE_EQ(mm->qpos0[2], 0.75);
    EXPECT_DOUBLE_EQ(mm->qpos0[3], 1.0);
  }
  // The 18 wall cells of the 5 x 5 U-maze, each a box.
  AntModel with_walls(&maze);
  int boxes = 0;
  for (int g = 0; g < with_walls.model()->ngeom; ++g)
    boxes += with_walls.model()->geom_type[g] == mjGEOM_BOX ? 1 : 0;
  EXPECT_EQ(boxes, 18);
}

TEST(AntModel, ActuatorsDriveTheDocumentedJoints)
{
  AntModel model(nullptr);
  const mjModel* m = model.model();
  for (int k = 0; k < kAntNu; ++k)
  {
    // Joint k of the 8 hinges is MuJoCo joint k + 1 (the free joint is 0), with qpos address 7 + k.
    const int j = mj_name2id(m, mjOBJ_JOINT, kAntJointNames[static_cast<size_t>(k)]);
    ASSERT_EQ(j, k + 1) << kAntJointNames[static_cast<size_t>(k)];
    EXPECT_EQ(m->jnt_qposadr[j], 7 + k);
    // Actuator k drives the joint OGBench's file lists k-th: hip_4, ankle_4, hip_1, ...
    EXPECT_EQ(m->actuator_trnid[2 * k], kAntActuatorJoint[static_cast<size_t>(k)] + 1);
    EXPECT_STREQ(mj_id2name(m, mjOBJ_JOINT, m->actuator_trnid[2 * k]), kAntActuatorNames[static_cast<size_t>(k)]);
    EXPECT_DOUBLE_EQ(m->actuator_gear[6 * k], 30.0);
    EXPECT_EQ(m->actuator_ctrllimited[k], 1);
  }
  // The ankle ranges: legs 1 and 4 bend one way, 2 and 3 the other.
  const int a1 = mj_name2id(m, mjOBJ_JOINT, "ankle_1"), a2 = mj_name2id(m, mjOBJ_JOINT, "ankle_2");
  EXPECT_NEAR(m->jnt_range[2 * a1], 30.0 * M_PI / 180.0, 1e-12);
  EXPECT_NEAR(m->jnt_range[2 * a2 + 1], -30.0 * M_PI / 180.0, 1e-12);
}

TEST(AntModel, MassMatchesOgbenchsAnt)
{
  AntModel model(nullptr);
  const mjModel* m = model.model();
  double total = 0.0;
  for (int b = 1; b < m->nbody; ++b)
    total += m->body_mass[b];
  EXPECT_NEAR(total, 0.911, 0.001);
  EXPECT_NEAR(m->body_mass[mj_name2id(m, mjOBJ_BODY, "torso")], 0.327, 0.001);
}

TEST(AntMaze, CellConventions)
{
  const AntMaze u = AntMaze::uMaze();
  EXPECT_EQ(u.freeCells().size(), 7u);
  EXPECT_TRUE(u.isFree(1, 1));
  EXPECT_TRUE(u.isFree(2, 3));
  EXPECT_FALSE(u.isFree(2, 1));
  EXPECT_FALSE(u.isFree(2, 2));
  EXPECT_EQ(AntMaze::cellCentre(1, 1), Eigen::Vector2d(0, 0));
  EXPECT_EQ(AntMaze::cellCentre(3, 3), Eigen::Vector2d(8, 8));
  EXPECT_EQ(AntMaze::cellCentre(1, 3), Eigen::Vector2d(8, 0));
  for (const auto& [i, j] : u.freeCells())
  {
    const Eigen::Vector2d c = AntMaze::cellCentre(i, j);
    EXPECT_EQ(AntMaze::cellOf(c.x(), c.y()), std::make_pair(i, j));
    EXPECT_EQ(AntMaze::cellOf(c.x() + 1.99, c.y() - 1.99), std::make_pair(i, j));
  }
  EXPECT_EQ(AntMaze::cellOf(2.01, 0.0), std::make_pair(1, 2));
  // A point near a wall is not clear at 0.5 m; the cell centre is.
  EXPECT_TRUE(u.isClearPoint(0.0, 0.0, 0.5));
  EXPECT_FALSE(u.isClearPoint(0.0, 1.8, 0.5));
  EXPECT_FALSE(u.isClearPoint(4.0, 4.0, 0.0));  // a wall cell
  EXPECT_FALSE(u.isClearPoint(NAN, 0.0, 0.0));
  EXPECT_THROW(AntMaze::fromRows({"###", "#.#", "#.."}), AntMazeError);
  EXPECT_THROW(AntMaze::fromRows({"###", "###", "###"}), AntMazeError);
  EXPECT_THROW(AntMaze::fromRows({"####", "#.#", "###"}), AntMazeError);
}

TEST(AntUMazeEnv, StableUnderRandomActions)
{
  AntUMazeEnv env(AntMaze::uMaze(), 4, 7);
  for (int k = 0; k < 4; ++k)
  {
    const auto cells = env.maze().freeCells();
    const auto [i, j] = cells[static_cast<size_t>(k) % cells.size()];
    env.baseReset(k);
    const Eigen::Vector2d p = env::noisyCellPoint(env.rng(k), i, j);
    env.setXy(k, p.x(), p.y());
  }
  BatchMatrix a(4, kAntNu);
  for (int t = 0; t < 1500; ++t)
  {
    for (int k = 0; k < 4; ++k)
      for (int u = 0; u < kAntNu; ++u)
        a(k, u) = std::clamp(env.rng(k).normal(), -1.0, 1.0);
    env.step(a);
    for (int k = 0; k < 4; ++k)
      ASSERT_TRUE(env.healthy(k)) << "ant " << k << " at step " << t << ": z " << env.states()(k, 2);
  }
  EXPECT_EQ(env.warnings(), 0);
  // Every ant is still inside the maze's interior.
  for (int k = 0; k < 4; ++k)
  {
    const auto [i, j] = AntMaze::cellOf(env.states()(k, 0), env.states()(k, 1));
    EXPECT_TRUE(env.maze().isFree(i, j)) << "ant " << k << " in cell " << i << "," << j;
  }
}

TEST(AntUMazeEnv, WallsBlockTheTorso)
{
  // Thrown at 6 m/s from cell (1, 1) toward the wall cell (2, 1), whose face is at y = 2.
  AntUMazeEnv env(AntMaze::uMaze(), 1, 3);
  env.baseReset(0);
  BatchMatrix s = env.states();
  s(0, 0) = 0.0;
  s(0, 1) = 0.5;
  s(0, kAntNq + 1) = 6.0;
  env.reset(s);
  double max_y = -1e9;
  BatchMatrix zero = BatchMatrix::Zero(1, kAntNu);
  for (int t = 0; t < 30; ++t)
  {
    env.step(zero);
    max_y = std::max(max_y, env.states()(0, 1));
  }
  EXPECT_LT(max_y, 2.0 - 0.2);  // the torso sphere (0.25) and the legs stop short of the face
  EXPECT_GT(max_y, 1.0);        // it did move toward it
  // Without the maze the same throw carries the torso well past y = 2.
  AntUMazeEnv open(AntMaze::fromRows({"#######", "#.....#", "#.....#", "#.....#", "#######"}), 1, 3);
  open.reset(s);
  for (int t = 0; t < 30; ++t)
    open.step(zero);
  EXPECT_GT(open.states()(0, 1), 2.5);
}

TEST(AntUMazeEnv, ResetSequenceRecordsTheGoalPose)
{
  AntUMazeEnv env(AntMaze::uMaze(), 2, 11);
  const Eigen::Vector2d start(0.3, -0.2), goal(8.1, 7.7);
  const auto g = env.resetToTask(0, start, goal);
  EXPECT_EQ(g(0), goal.x());
  EXPECT_EQ(g(1), goal.y());
  EXPECT_EQ(env.states()(0, 0), start.x());
  EXPECT_EQ(env.states()(0, 1), start.y());
  // The goal pose comes after 5 random actions: its joints moved away from the base reset's small noise and it is
  // moving; the start is a fresh base reset (|joint| <= 0.1, |qvel| small).
  double goal_joint_motion = 0.0;
  for (int k = 7; k < kAntNq; ++k)
    goal_joint_motion = std::max(goal_joint_motion, std::abs(g(k)));
  EXPECT_GT(goal_joint_motion, 0.15);
  for (int k = 7; k < kAntNq; ++k)
    EXPECT_LE(std::abs(env.states()(0, k)), 0.1 + 1e-12);
  // Same seed, same ant index: the same episode; another index: another.
  AntUMazeEnv again(AntMaze::uMaze(), 2, 11);
  const auto g2 = again.resetToTask(0, start, goal);
  EXPECT_EQ(g, g2);
  EXPECT_EQ(env.states().row(0), again.states().row(0));
  const auto g_other = again.resetToTask(1, start, goal);
  EXPECT_NE(g, g_other);
}

TEST(AntUMazeEnv, RejectsBadInput)
{
  AntUMazeEnv env(AntMaze::uMaze(), 2, 1);
  EXPECT_THROW(env.step(BatchMatrix::Zero(2, 7)), std::invalid_argument);
  BatchMatrix a = BatchMatrix::Zero(2, 8);
  a(1, 3) = NAN;
  EXPECT_THROW(env.step(a), std::invalid_argument);
  a(1, 3) = 1.5;
  EXPECT_THROW(env.step(a), std::invalid_argument);
  BatchMatrix s = env.states();
  s(0, 4) = INFINITY;
  EXPECT_THROW(env.reset(s), std::invalid_argument);
  EXPECT_THROW(env.render(nullptr), std::logic_error);
}

TEST(AntUMazeEnv, GoalReachedIsAHalfMetreRadius)
{
  AntUMazeEnv env(AntMaze::uMaze(), 1, 1);
  env.baseReset(0);
  env.setXy(0, 1.0, 1.0);
  BatchMatrix g(1, 2);
  g << 1.3, 1.4;
  EXPECT_TRUE(env.goalReached(g)[0]);  // 0.5 exactly
  g << 1.31, 1.4;
  EXPECT_FALSE(env.goalReached(g)[0]);
}

TEST(DirectionalAnt, RewardIsDisplacementAlongTheDirection)
{
  DirectionalAnt ant(5);
  ant.setDirection({0.0, 2.0}, true);  // normalised to (0, 1)
  double y0 = ant.state()[1], sum = 0.0;
  double a[kAntNu] = {0.5, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5, -0.5};
  for (int t = 0; t < 20; ++t)
  {
    const auto s = ant.step(a);
    sum += s.reward;
    EXPECT_FALSE(s.truncated);
  }
  EXPECT_NEAR(sum, ant.state()[1] - y0, 1e-12);
  float obs[DirectionalAnt::kObsDim];
  ant.observation(obs);
  EXPECT_FLOAT_EQ(obs[0], static_cast<float>(ant.state()[2]));  // z of the torso first: x, y are left out
  EXPECT_FLOAT_EQ(obs[27], 0.0f);
  EXPECT_FLOAT_EQ(obs[28], 1.0f);
}

TEST(DirectionalAnt, RedrawsTheDirectionEvery100StepsAndTruncatesAt1000)
{
  DirectionalAnt ant(9);
  const double zero[kAntNu] = {};
  Eigen::Vector2d z = ant.direction();
  for (int t = 1; t <= 1000; ++t)
  {
    const auto s = ant.step(zero);
    ASSERT_FALSE(s.terminated) << t;
    if (t % 100 == 0 && t < 1000)
    {
      EXPECT_NE(ant.direction(), z) << t;
      EXPECT_NEAR(ant.direction().norm(), 1.0, 1e-12);
      z = ant.direction();
    }
    else if (t < 1000)
    {
      EXPECT_EQ(ant.direction(), z) << t;
    }
    EXPECT_EQ(s.truncated, t == 1000);
  }
}

TEST(DirectionalAnt, AFlippedAntTerminates)
{
  DirectionalAnt ant(2);
  // Lift the torso above the healthy range (1.0 m); one 0.1 s step does not bring it back.
  auto snap = ant.snapshot();
  snap[2] = 2.0;
  ant.restore(snap);
  const double zero[kAntNu] = {};
  EXPECT_TRUE(ant.step(zero).terminated);
}

TEST(DirectionalAnt, SnapshotContinuesBitForBit)
{
  DirectionalAnt a(4), b(99);
  Rng actions(3);
  double act[kAntNu];
  for (int t = 0; t < 37; ++t)
  {
    for (double& v : act)
      v = actions.uniform(-1.0, 1.0);
    a.step(act);
  }
  b.restore(a.snapshot());
  b.rng().setState(a.rng().state());
  for (int t = 0; t < 150; ++t)  // across a direction redraw
  {
    for (double& v : act)
      v = actions.uniform(-1.0, 1.0);
    const auto ra = a.step(act);
    const auto rb = b.step(act);
    ASSERT_EQ(ra.reward, rb.reward) << t;
  }
  for (int k = 0; k < kAntStateDim; ++k)
    EXPECT_EQ(a.state()[k], b.state()[k]) << k;
  EXPECT_EQ(a.direction(), b.direction());
  EXPECT_THROW(b.restore({1.0, 2.0}), std::invalid_argument);
}
