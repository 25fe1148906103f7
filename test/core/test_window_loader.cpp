// The windowed loader: shapes, the reference's normalisation, epoch determinism, and bounded memory on 3M rows.

#include "pldm/envs/two_rooms/generator.h"
#include "pldm/envs/two_rooms/loader.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <fstream>
#include <set>

namespace pldm
{
namespace data
{
namespace
{
std::shared_ptr<TrajectoryDataset> makeData(int64_t trajectories, int episode_length = 91)
{
  TwoRoomsDatasetConfig c;
  c.episode_length = episode_length;
  c.transitions = trajectories * (episode_length - 1);
  return std::make_shared<TrajectoryDataset>(generateTwoRoomsDataset(c));
}

int64_t peakRssKb()
{
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0)
      return std::stoll(line.substr(6));
  return -1;
}
}  // namespace

TEST(WindowLoader, ShapesAndWindowCounts)
{
  auto ds = makeData(10);  // 90 rows each -> 75 windows of 16
  env::TwoRoomsGeometry g;
  LoaderConfig lc;
  WindowLoader loader(ds, g, lc, Normalizer::identity());
  EXPECT_EQ(loader.numWindows(), 750);
  EXPECT_EQ(loader.batchesPerEpoch(), 750 / 64);
  WindowBatch b;
  ASSERT_TRUE(loader.next(b));
  EXPECT_EQ(b.batch, 64);
  EXPECT_EQ(b.states.size(), 64u * 16 * 2 * 65 * 65);
  EXPECT_EQ(b.actions.size(), 64u * 15 * 2);
  EXPECT_EQ(b.locations.size(), 64u * 16 * 2);
  int n = 1;
  while (loader.next(b))
    ++n;
  EXPECT_EQ(n, loader.batchesPerEpoch());
}

TEST(WindowLoader, RawBatchesMatchTheDatasetAndTheRenderer)
{
  auto ds = makeData(4);
  env::TwoRoomsGeometry g;
  LoaderConfig lc;
  lc.normalize = false;
  WindowLoader loader(ds, g, lc, Normalizer::identity());
  WindowBatch b;
  loader.fill({0, 75 + 10}, b);  // trajectory 0 offset 0; trajectory 1 offset 10
  const int64_t row = ds->starts[1] + 10;
  EXPECT_FLOAT_EQ(b.locations[16 * 2], ds->locations[2 * row]);
  EXPECT_FLOAT_EQ(b.actions[15 * 2 + 1], ds->actions[2 * row + 1]);
  std::vector<uint8_t> obs(2 * 65 * 65);
  env::renderObservation(g, Eigen::Vector2d(ds->locations[2 * (row + 3)], ds->locations[2 * (row + 3) + 1]), obs.data());
  const float* frame = b.states.data() + (16 + 3) * 2 * 65 * 65;
  for (int i = 0; i < 2 * 65 * 65; ++i)
    ASSERT_FLOAT_EQ(frame[i], static_cast<float>(obs[i]));
}

TEST(WindowLoader, NormalisationFollowsTheReference)
{
  auto ds = makeData(200);
  env::TwoRoomsGeometry g;
  const Normalizer n = fitNormalizer(*ds, g, 20000, 0);
  // After per-frame min-max the wall channel is exactly 0/1 with 9.9 % ones; the dot channel mean is ~0.0026.
  EXPECT_NEAR(n.state_mean[1], 418.0 / 4225.0, 1e-3);
  EXPECT_NEAR(n.state_std[1], 0.2986, 2e-3);
  EXPECT_NEAR(n.state_mean[0], 0.0026, 6e-4);
  EXPECT_NEAR(n.state_std[0], 0.037, 5e-3);
  EXPECT_NEAR(n.action_std[0], 0.75, 0.04);
  LoaderConfig lc;
  WindowLoader loader(ds, g, lc, n);
  WindowBatch b;
  ASSERT_TRUE(loader.next(b));
  // Per-channel statistics of a normalised batch are ~N(0, 1).
  for (int c = 0; c < 2; ++c)
  {
    double s = 0, s2 = 0;
    int64_t cnt = 0;
    const int64_t plane = 65 * 65;
    for (int64_t f = 0; f < 64 * 16; ++f)
      for (int64_t i = 0; i < plane; ++i)
      {
        const double v = b.states[(f * 2 + c) * plane + i];
        s += v, s2 += v * v, ++cnt;
      }
    EXPECT_NEAR(s / cnt, 0.0, 0.15) << "channel " << c;
    EXPECT_NEAR(s2 / cnt, 1.0, 0.3) << "channel " << c;
  }
  // Actions are normalised; locations stay in pixels.
  const int64_t id = b.window_ids[0];
  const int64_t row = ds->starts[id / 75] + id % 75;  // 75 windows per 90-row trajectory
  EXPECT_FLOAT_EQ(b.actions[1], (ds->actions[2 * row + 1] - n.action_mean[1]) / (n.action_std[1] + 1e-6f));
  EXPECT_FLOAT_EQ(b.locations[0], ds->locations[2 * row]);
  const auto j = n.toJson();
  const Normalizer back = Normalizer::fromJson(j);
  EXPECT_EQ(back.state_mean, n.state_mean);
  EXPECT_EQ(back.action_std, n.action_std);
}

TEST(WindowLoader, EpochsAreDeterministicAndCoverEveryWindow)
{
  auto ds = makeData(20);
  env::TwoRoomsGeometry g;
  LoaderConfig lc;
  lc.seed = 5;
  lc.drop_last = false;
  WindowLoader a(ds, g, lc, Normalizer::identity()), b(ds, g, lc, Normalizer::identity());
  WindowBatch x, y;
  std::set<int64_t> seen;
  while (a.next(x))
  {
    ASSERT_TRUE(b.next(y));
    ASSERT_EQ(x.window_ids, y.window_ids);
    seen.insert(x.window_ids.begin(), x.window_ids.end());
  }
  EXPECT_EQ(static_cast<int64_t>(seen.size()), a.numWindows());
  a.startEpoch(1);
  a.next(x);
  b.startEpoch(0);
  b.next(y);
  EXPECT_NE(x.window_ids, y.window_ids);  // a new permutation per epoch
}

TEST(WindowLoader, BadSettingsAreRejected)
{
  auto ds = makeData(2, 17);  // 16 rows each: exactly one window of 16
  env::TwoRoomsGeometry g;
  LoaderConfig lc;
  lc.window = 17;
  EXPECT_THROW(WindowLoader(ds, g, lc, Normalizer::identity()), std::invalid_argument);
  lc.window = 16;
  EXPECT_THROW(WindowLoader(ds, g, lc, Normalizer::identity()), std::invalid_argument);  // 2 windows < batch 64
  lc.batch_size = 2;
  EXPECT_NO_THROW(WindowLoader(ds, g, lc, Normalizer::identity()));
  EXPECT_THROW(WindowLoader(nullptr, g, lc, Normalizer::identity()), std::invalid_argument);
}

TEST(WindowLoader, ThreeMillionTransitionsInBoundedMemory)
{
  test::TempDir dir;
  {
    TwoRoomsDatasetConfig c;  // the full good-quality set: 33,333 trajectories x 90 rows
    saveDataset(dir.file("3m.npz"), generateTwoRoomsDataset(c));
  }
  auto ds = std::make_shared<TrajectoryDataset>(loadDataset(dir.file("3m.npz")));
  ASSERT_GE(ds->rows(), 2999000);
  env::TwoRoomsGeometry g;
  LoaderConfig lc;
  WindowLoader loader(ds, g, lc, fitNormalizer(*ds, g, 10000, 0));
  EXPECT_EQ(loader.numWindows(), 33333 * 75);
  WindowBatch b;
  for (int i = 0; i < 50; ++i)
    ASSERT_TRUE(loader.next(b));
  const int64_t peak_kb = peakRssKb();
  RecordProperty("peak_rss_kb", static_cast<int>(peak_kb));
  EXPECT_GT(peak_kb, 0);
  EXPECT_LT(peak_kb, 2 * 1024 * 1024) << "peak resident set " << peak_kb / 1024 << " MiB";
}

}  // namespace data
}  // namespace pldm
