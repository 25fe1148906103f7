// Maze datasets: the generator's distributions, determinism, replay of the stored physics, the file round trip with
// images (and their deterministic re-render), config errors, and the command-line tools.

#include "pldm/envs/point_maze/generator.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <fstream>

namespace pldm
{
namespace data
{
namespace
{
MazeDatasetConfig tinyConfig()
{
  MazeDatasetConfig c;
  c.layouts = {env::MazeLayout::parse("####/#OOO/OO#O/#O#O"), env::MazeLayout::parse("OO##/#OOO/OOOO/OO##")};
  c.episode_length = 20;
  c.transitions = 2 * 6 * 20;  // 6 episodes per layout
  c.batch_envs = 4;
  c.seed = 3;
  return c;
}

std::string configError(const std::string& yaml)
{
  try
  {
    ConfigNode root = ConfigNode::loadString(yaml, "bad.yaml");
    MazeDatasetConfig::fromConfig(root, test::source("config/point_maze/datasets"));
    root.checkNoUnknownKeys();
  }
  catch (const ConfigError& e)
  {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(MazeDataset, GeneratorFollowsTheReferenceDistributions)
{
  MazeDatasetConfig c = tinyConfig();
  c.transitions = 2 * 100 * 20;
  const auto ds = generateMazeDataset(c);
  ASSERT_EQ(ds.numEpisodes(), 200);
  double mean_speed0 = 0, mean_norm = 0;
  for (int64_t e = 0; e < ds.numEpisodes(); ++e)
  {
    EXPECT_EQ(ds.map_idx[e], e / 100);  // episodes split evenly, layout-major
    const float* s = ds.state(e, 0);
    // Start: an open cell index + U(-0.1, 0.1); speed <= 5.
    const int i = static_cast<int>(std::lround(s[0])), j = static_cast<int>(std::lround(s[1]));
    EXPECT_TRUE(c.layouts[ds.map_idx[e]].isOpen(i, j));
    EXPECT_LE(std::abs(s[0] - i), 0.1 + 1e-6);
    EXPECT_LE(std::abs(s[1] - j), 0.1 + 1e-6);
    EXPECT_LE(std::hypot(s[2], s[3]), 5.0 + 1e-5);
    mean_speed0 += std::hypot(s[2], s[3]) / ds.numEpisodes();
    for (int t = 0; t < ds.episode_length; ++t)
    {
      const float* a = ds.action(e, t);
      ASSERT_LE(std::hypot(a[0], a[1]), 1.0 + 1e-6);
      mean_norm += std::hypot(a[0], a[1]) / ds.numTransitions();
    }
    for (int t = 0; t <= ds.episode_length; ++t)
    {
      // The agent never leaves the open cells (by more than its radius into the wall cell).
      const float* st = ds.state(e, t);
      const auto cell = env::cellOf({st[0], st[1]});
      ASSERT_TRUE(c.layouts[ds.map_idx[e]].inside(cell.i, cell.j));
    }
  }
  EXPECT_NEAR(mean_speed0, 2.5, 0.4);  // U[0, 5] norm
  EXPECT_NEAR(mean_norm, 0.5, 0.02);   // U[0, 1] norm
}

TEST(MazeDataset, DeterministicAndIndependentOfBatching)
{
  MazeDatasetConfig a = tinyConfig(), b = tinyConfig();
  b.batch_envs = 5;
  const auto da = generateMazeDataset(a), db = generateMazeDataset(b);
  EXPECT_EQ(da.observations, db.observations);
  EXPECT_EQ(da.actions, db.actions);
  b.seed = 4;
  EXPECT_NE(generateMazeDataset(b).observations, da.observations);
}

TEST(MazeDataset, StoredActionsReplayTheStoredStates)
{
  const auto c = tinyConfig();
  const auto ds = generateMazeDataset(c);
  for (int64_t e : {0, 7})
  {
    env::PointMazeEnv env({c.layouts[ds.map_idx[e]]}, 1, 0);
    const float* s0 = ds.state(e, 0);
    env.reset((env::BatchMatrix(1, 4) << s0[0], s0[1], s0[2], s0[3]).finished());
    for (int t = 0; t < ds.episode_length; ++t)
    {
      env.step((env::BatchMatrix(1, 2) << ds.action(e, t)[0], ds.action(e, t)[1]).finished());
      for (int k = 0; k < 4; ++k)
        ASSERT_NEAR(env.states()(0, k), ds.state(e, t + 1)[k], 1e-4) << "episode " << e << " step " << t;
    }
  }
}

TEST(MazeDataset, RoundTripWithImagesAndDeterministicRerender)
{
  test::TempDir dir;
  MazeDatasetConfig c = tinyConfig();
  c.store_images = true;
  const auto ds = generateMazeDataset(c);
  ASSERT_EQ(ds.images.size(), static_cast<size_t>(ds.numEpisodes() * 21 * 3 * 64 * 64));
  const std::string path = dir.file("maze.npz");
  saveMazeDataset(path, ds);
  const auto back = loadMazeDataset(path);
  EXPECT_EQ(back.observations, ds.observations);
  EXPECT_EQ(back.actions, ds.actions);
  EXPECT_EQ(back.map_idx, ds.map_idx);
  EXPECT_EQ(back.layouts, ds.layouts);
  EXPECT_EQ(back.images, ds.images);
  EXPECT_EQ(back.episode_length, 20);
  EXPECT_EQ(back.metadata.at("generator").at("seed"), 3);
  EXPECT_TRUE(loadMazeDataset(path, /*load_images=*/false).images.empty());
  // A state-only loader re-renders exactly the stored frames.
  MazeFrameRenderer r(back, c.camera, c.physics);
  std::vector<uint8_t> f(r.frameBytes());
  for (int64_t e : {0, 11})
    for (int t : {0, 9, 20})
    {
      r.render(e, t, f.data());
      ASSERT_TRUE(std::equal(f.begin(), f.end(), back.images.begin() + (e * 21 + t) * r.frameBytes()));
    }
  EXPECT_THROW(r.render(12, 0, f.data()), std::out_of_range);
  // Frames differ as the agent moves.
  EXPECT_FALSE(std::equal(back.images.begin(), back.images.begin() + r.frameBytes(),
                          back.images.begin() + 20 * r.frameBytes()));
}

TEST(MazeDataset, CorruptOrForeignFilesAreDataErrors)
{
  test::TempDir dir;
  const std::string p = dir.file("x.npz");
  writeNpz(p, {{"locations", NpyArray::fromFloat({1, 2}, {1, 2})}});
  EXPECT_THROW(loadMazeDataset(p), DataError);
  std::ofstream(dir.file("junk.npz")) << "not a zip";
  EXPECT_THROW(loadMazeDataset(dir.file("junk.npz")), DataError);
  auto ds = generateMazeDataset(tinyConfig());
  ds.map_idx[0] = 9;
  EXPECT_THROW(saveMazeDataset(p, ds), DataError);
}

TEST(MazeDataset, ShippedConfigsLoadAndBadValuesNameTheKnob)
{
  for (const char* name : {"maze_5maps", "maze_10maps", "maze_20maps", "maze_40maps", "maze_5maps_cpu",
                           "maze_40maps_cpu", "maze_5maps_tiny"})
  {
    const std::string path = test::source(std::string("config/point_maze/datasets/") + name + ".yaml");
    ConfigNode root = ConfigNode::loadFile(path);
    const auto c = MazeDatasetConfig::fromConfig(root, test::source("config/point_maze/datasets"));
    root.checkNoUnknownKeys();
    EXPECT_EQ(c.episode_length, 100) << name;
    if (std::string(name).find("cpu") == std::string::npos && std::string(name).find("tiny") == std::string::npos)
    {
      EXPECT_EQ(c.transitions, 1000000) << name;
    }
  }
  const std::string base = "layouts: ../layouts/train_5.yaml\n";
  EXPECT_NE(configError(base + "transitions: 1234\n").find("transitions = 1234 must be a multiple"), std::string::npos);
  EXPECT_NE(configError(base + "max_action_norm: 2\n").find("max_action_norm"), std::string::npos);
  EXPECT_NE(configError(base + "physics: {action_repeat: 0}\n").find("physics.action_repeat"), std::string::npos);
  EXPECT_NE(configError(base + "render: {backend: gl}\n").find("render.backend"), std::string::npos);
  EXPECT_NE(configError(base + "render: {crop: 345}\n").find("must be even"), std::string::npos);
  EXPECT_NE(configError(base + "store_images: true\n").find("GiB > max_image_gib"), std::string::npos);
  EXPECT_NE(configError(base + "num_layouts: 6\n").find("num_layouts = 6 exceeds"), std::string::npos);
  EXPECT_NE(configError("layouts: ../layouts/nope.yaml\n").find("nope.yaml"), std::string::npos);
  EXPECT_NE(configError("name: x\n").find("layouts"), std::string::npos);
  EXPECT_NE(configError(base + "episode_lenght: 3\n").find("episode_lenght"), std::string::npos);
}

TEST(MazeTools, GenerateAndTrialToolsRun)
{
  test::TempDir dir;
  auto r = test::run(test::bin("pldm_generate") + " --config " +
                     test::source("config/point_maze/datasets/maze_5maps_tiny.yaml") + " --transitions 1000 --output " +
                     dir.file("d.npz"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("\"episodes\":10"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("[pldm_generate] 10/10 episodes"), std::string::npos) << r.output;
  EXPECT_EQ(loadMazeDataset(dir.file("d.npz")).numTransitions(), 1000);
  r = test::run(test::bin("pldm_generate") + " --config " +
                test::source("config/point_maze/datasets/maze_5maps_tiny.yaml") + " --transitions 999 --output " +
                dir.file("e.npz"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("must be a multiple"), std::string::npos) << r.output;
  r = test::run(test::bin("pldm_maze_trials") + " --config " + test::source("config/point_maze/eval/ood_5maps.yaml") +
                " --output " + dir.file("ood.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("\"trials\":180"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"dmin_8\":20"), std::string::npos) << r.output;
  r = test::run(test::bin("pldm_maze_trials") + " --config " + test::source("config/point_maze/eval/heldout_40.yaml") +
                " --output " + dir.file("heldout.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("\"heldout\":80"), std::string::npos) << r.output;
}

}  // namespace data
}  // namespace pldm
