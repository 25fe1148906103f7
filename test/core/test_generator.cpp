// The Two-Rooms generators against the reference's measured statistics (docs/reference_implementation.md sections 1.5-1.7):
// good data (T = 91) ~33-35 % door passing and ~28-30 px spread, random data ~10-12 px.

#include "pldm/envs/two_rooms/dataset_stats.h"
#include "pldm/envs/two_rooms/generator.h"
#include "test_util.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

namespace pldm
{
namespace data
{
namespace
{
TwoRoomsDatasetConfig loadConfig(const std::string& rel)
{
  ConfigNode root = ConfigNode::loadFile(test::source(rel));
  auto c = TwoRoomsDatasetConfig::fromConfig(root);
  root.checkNoUnknownKeys();
  return c;
}

/// The statistics of a dataset generated from `c`.
DatasetStats statsOf(const TwoRoomsDatasetConfig& c)
{
  return computeStats(generateTwoRoomsDataset(c), c.geometry);
}

std::string configError(const std::string& yaml)
{
  try
  {
    ConfigNode root = ConfigNode::loadString(yaml, "bad.yaml");
    TwoRoomsDatasetConfig::fromConfig(root);
    root.checkNoUnknownKeys();
  }
  catch (const ConfigError& e)
  {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Generator, GoodQualityStatisticsMatchTheReference)
{
  auto c = loadConfig("config/two_rooms/datasets/good_quality.yaml");
  c.transitions = 4096 * 90;  // 4 reference batches
  const auto ds = generateTwoRoomsDataset(c);
  EXPECT_EQ(ds.numTrajectories(), 4096);
  EXPECT_EQ(ds.length(0), 90);
  const auto s = computeStats(ds, c.geometry);
  EXPECT_GT(s.door_passing_fraction, 0.31);
  EXPECT_LT(s.door_passing_fraction, 0.37);
  EXPECT_GT(s.mean_max_pairwise_distance_px, 27.0);
  EXPECT_LT(s.mean_max_pairwise_distance_px, 32.0);
  // Step sizes are TruncNormal(1, 0.4, [0.2, 1.8]): mean norm 1.
  EXPECT_NEAR(s.mean_action_norm, 1.0, 0.01);
  for (int64_t i = 0; i < ds.rows(); ++i)
  {
    const double n = std::hypot(ds.actions[2 * i], ds.actions[2 * i + 1]);
    ASSERT_GE(n, 0.2 - 1e-5);
    ASSERT_LE(n, 1.8 + 1e-5);
  }
}

TEST(Generator, RandomDataIsLessSpread)
{
  auto c = loadConfig("config/two_rooms/datasets/random.yaml");
  c.transitions = 2048 * 90;
  const auto spread = statsOf(c).mean_max_pairwise_distance_px;
  EXPECT_GT(spread, 9.0);
  EXPECT_LT(spread, 13.5);
}

TEST(Generator, TrajectoriesObeyTheRejectDynamics)
{
  auto c = loadConfig("config/two_rooms/datasets/good_quality.yaml");
  c.transitions = 300 * 90;
  const auto ds = generateTwoRoomsDataset(c);
  for (int64_t t = 0; t < ds.numTrajectories(); ++t)
    for (int64_t i = ds.starts[t]; i + 1 < ds.starts[t + 1]; ++i)
    {
      const Eigen::Vector2d p(ds.locations[2 * i], ds.locations[2 * i + 1]);
      const Eigen::Vector2d a(ds.actions[2 * i], ds.actions[2 * i + 1]);
      const Eigen::Vector2d q(ds.locations[2 * i + 2], ds.locations[2 * i + 3]);
      ASSERT_LT((env::stepReject(c.geometry, p, a) - q).norm(), 1e-4) << "trajectory " << t << " row " << i;
      // No move enters the wall. (A door-constructed trajectory can *start* inside the slab: the reference
      // places it at door point - sum(actions) and clamps only to the border box. We keep that faithfully.)
      auto in_wall = [&](const Eigen::Vector2d& v) {
        return env::roomOf(c.geometry, v.x()) == 0 && (v.y() < 6 || v.y() > 14);
      };
      ASSERT_FALSE(in_wall(q) && !in_wall(p)) << "trajectory " << t << " row " << i;
    }
  int wall_starts = 0;
  for (int64_t t = 0; t < ds.numTrajectories(); ++t)
  {
    const float x = ds.locations[2 * ds.starts[t]], y = ds.locations[2 * ds.starts[t] + 1];
    wall_starts += x >= 31 && x <= 33 && (y < 6 || y > 14);
  }
  EXPECT_LT(wall_starts, 0.05 * ds.numTrajectories());
}

TEST(Generator, DeterministicForASeed)
{
  auto c = loadConfig("config/two_rooms/datasets/good_quality.yaml");
  c.transitions = 50 * 90;
  const auto a = generateTwoRoomsDataset(c);
  const auto b = generateTwoRoomsDataset(c);
  EXPECT_EQ(a.locations, b.locations);
  EXPECT_EQ(a.actions, b.actions);
  c.seed = 1;
  EXPECT_NE(generateTwoRoomsDataset(c).locations, a.locations);
}

// Golden draws: the first states of a small good-quality set (random starts and door-crossing trajectories), seed
// 3. A change in the order of the generator's draws fails here on any compiler.
TEST(Generator, FirstDrawsArePinned)
{
  TwoRoomsDatasetConfig c;
  c.transitions = 90;
  c.episode_length = 10;
  c.batch_size = 10;
  c.seed = 3;
  const auto ds = generateTwoRoomsDataset(c);
  const std::vector<int64_t> rows = {0, 9, 18, 45};  // the first state of four trajectories
  const double golden[4][2] = {
      {28.6513805, 14.3327427}, {36.311512, 15.384655}, {37.5575027, 10.0067291}, {38.8446083, 14.2165756}};
  for (size_t r = 0; r < rows.size(); ++r)
    for (int k = 0; k < 2; ++k)
      EXPECT_FLOAT_EQ(ds.locations[2 * rows[r] + k], golden[r][k])
          << "row " << rows[r] << " axis " << k << ": " << fmt::format("{:.9g}", ds.locations[2 * rows[r] + k]);
}

TEST(Generator, EpisodeLengthsAndSizes)
{
  for (const auto& [file, len] : std::vector<std::pair<std::string, int>>{{"len17", 17}, {"len33", 33}, {"len65", 65}})
  {
    auto c = loadConfig("config/two_rooms/datasets/" + file + ".yaml");
    EXPECT_EQ(c.episode_length, len);
    c.transitions = 100 * (len - 1);
    const auto ds = generateTwoRoomsDataset(c);
    EXPECT_EQ(ds.numTrajectories(), 100);
    EXPECT_EQ(ds.length(99), len - 1);
  }
  // Paper sizes: 634 transitions -> 7 trajectories of 90 rows (round to nearest).
  auto c = loadConfig("config/two_rooms/datasets/size_634.yaml");
  EXPECT_EQ(c.numTrajectories(), 7);
  EXPECT_EQ(generateTwoRoomsDataset(c).rows(), 630);
  EXPECT_EQ(loadConfig("config/two_rooms/datasets/size_81250.yaml").numTrajectories(), 903);
}

TEST(Generator, DoorCrossingConstructionDrivesDoorPassing)
{
  auto c = loadConfig("config/two_rooms/datasets/good_quality.yaml");
  c.transitions = 2048 * 90;
  c.door_crossing_rate = 0.0;
  const double none = statsOf(c).door_passing_fraction;
  c.door_crossing_rate = 1.0;
  const double all = statsOf(c).door_passing_fraction;
  EXPECT_LT(none, 0.12);  // kappa-5 walks rarely pass the 9 px door by themselves
  EXPECT_GT(all, 0.45);
}

TEST(Generator, WallCrossingSelectionIsExact)
{
  auto c = loadConfig("config/two_rooms/datasets/wc0.yaml");
  c.transitions = 1000 * 90;
  const auto s0 = statsOf(c);
  EXPECT_EQ(s0.trajectories, 1000);
  EXPECT_EQ(s0.door_passing_fraction, 0.0);
  // No trajectory passes, yet both rooms' trajectories still reach into the doorway (what lets a model join them).
  EXPECT_GT(s0.doorway_entering_fraction, 0.03);
  EXPECT_GT(s0.doorway_state_fraction, 0.0);
  c.wall_crossing_rate = 0.5;
  EXPECT_DOUBLE_EQ(statsOf(c).door_passing_fraction, 0.5);
}

TEST(Generator, DoorwayStatisticsCountByHand)
{
  env::TwoRoomsGeometry g;  // wall x span (31, 33)
  TrajectoryDataset ds;
  const float act[6] = {0, 0, 0, 0, 0, 0};
  const float passes[6] = {30.f, 10.f, 32.f, 10.f, 34.f, 10.f};  // left room, doorway, right room
  const float enters[6] = {29.f, 10.f, 32.5f, 10.f, 30.f, 10.f};  // into the doorway and back
  const float stays[6] = {40.f, 40.f, 41.f, 40.f, 42.f, 40.f};
  ds.append(passes, act, 3);
  ds.append(enters, act, 3);
  ds.append(stays, act, 3);
  const auto s = computeStats(ds, g);
  EXPECT_DOUBLE_EQ(s.door_passing_fraction, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.doorway_entering_fraction, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.doorway_state_fraction, 2.0 / 9.0);
}

TEST(Generator, NonRandomFractionMixesTheGenerators)
{
  auto c = loadConfig("config/two_rooms/datasets/non_random_0d16.yaml");
  EXPECT_DOUBLE_EQ(c.non_random_fraction, 0.16);
  c.transitions = 2000 * 90;
  const auto mix = statsOf(c).mean_max_pairwise_distance_px;
  c.non_random_fraction = 0.0;
  const auto rnd = statsOf(c).mean_max_pairwise_distance_px;
  c.non_random_fraction = 1.0;
  const auto good = statsOf(c).mean_max_pairwise_distance_px;
  // The spread of a mix is the mix of the spreads.
  EXPECT_NEAR(mix, 0.16 * good + 0.84 * rnd, 0.8);
}

TEST(Generator, EveryShippedConfigParses)
{
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(test::source("config/two_rooms/datasets")))
  {
    if (e.path().extension() != ".yaml")
      continue;
    SCOPED_TRACE(e.path().string());
    const auto c = loadConfig("config/two_rooms/datasets/" + e.path().filename().string());
    EXPECT_EQ(c.name + ".yaml", e.path().filename().string());
    ++n;
  }
  EXPECT_GE(n, 19);  // the paper's 19 Two-Rooms datasets
}

TEST(Generator, BadConfigsNameTheKey)
{
  EXPECT_NE(configError("transitions: 0\n").find("transitions = 0 is out of range"), std::string::npos);
  EXPECT_NE(configError("episode_length: 1\n").find("episode_length"), std::string::npos);
  EXPECT_NE(configError("actions: {good_kappa: -5}\n").find("actions.good_kappa"), std::string::npos);
  EXPECT_NE(configError("actions: {step_min: 2.0, step_max: 1.0}\n").find("must be below step_max"), std::string::npos);
  EXPECT_NE(configError("non_random_fraction: 1.5\n").find("non_random_fraction"), std::string::npos);
  EXPECT_NE(configError("wall_crossing_rate: 2\n").find("wall_crossing_rate"), std::string::npos);
  EXPECT_NE(configError("door_crosing_rate: 0.5\n").find("unknown config key(s): door_crosing_rate"), std::string::npos);
  EXPECT_NE(configError("collision: bounce\n").find("not one of: reject, slide"), std::string::npos);
  EXPECT_NE(configError("geometry: {wall_x: 2}\n").find("invalid two_rooms geometry"), std::string::npos);
}

}  // namespace data
}  // namespace pldm
