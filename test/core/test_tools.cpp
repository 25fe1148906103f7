// The command-line tools end to end: generate, stats (last line JSON), and clear errors on bad input.

#include "test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

namespace pldm
{
namespace
{
nlohmann::json lastJsonLine(const std::string& out)
{
  auto end = out.find_last_not_of("\n");
  auto begin = out.rfind('\n', end);
  return nlohmann::json::parse(out.substr(begin == std::string::npos ? 0 : begin + 1, end - begin));
}
}  // namespace

TEST(Tools, GenerateThenStats)
{
  test::TempDir dir;
  const auto gen = test::run(test::bin("pldm_generate") + " --config " +
                             test::source("config/two_rooms/datasets/good_quality.yaml") + " --output " +
                             dir.file("g.npz") + " --transitions 9000 --seed 3");
  ASSERT_EQ(gen.exit_code, 0) << gen.output;
  EXPECT_NE(gen.output.find("[pldm_generate] 100/100 trajectories"), std::string::npos) << gen.output;
  const auto stats = test::run(test::bin("pldm_dataset_stats") + " " + dir.file("g.npz"));
  ASSERT_EQ(stats.exit_code, 0) << stats.output;
  const auto j = lastJsonLine(stats.output);
  EXPECT_EQ(j["transitions"], 9000);
  EXPECT_EQ(j["trajectories"], 100);
  for (const char* k : {"door_passing_fraction", "mean_max_pairwise_distance_px"})
    EXPECT_TRUE(j.contains(k)) << k;
}

TEST(Tools, BadInputFailsWithAMessage)
{
  test::TempDir dir;
  std::ofstream(dir.file("bad.yaml")) << "env: two_rooms\ntransitions: 1000\nactions: {good_kappa: -1}\n";
  auto r = test::run(test::bin("pldm_generate") + " --config " + dir.file("bad.yaml") + " --output " + dir.file("o.npz"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("actions.good_kappa"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("o.npz")));

  std::ofstream(dir.file("typo.yaml")) << "transitons: 1000\n";  // no env: --env names it
  r = test::run(test::bin("pldm_generate") + " --config " + dir.file("typo.yaml") + " --env two_rooms --output " +
                dir.file("o.npz"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("unknown config key(s): transitons"), std::string::npos) << r.output;

  // The environment comes from the config's env: or --env, and the two must agree.
  r = test::run(test::bin("pldm_generate") + " --config " + dir.file("typo.yaml") + " --output " + dir.file("o.npz"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("env is missing: name the environment (two_rooms, point_maze, ant_umaze)"), std::string::npos)
      << r.output;
  r = test::run(test::bin("pldm_generate") + " --config " + test::source("config/two_rooms/datasets/random.yaml") +
                " --env point_maze --output " + dir.file("o.npz"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("env = two_rooms, but --env point_maze"), std::string::npos) << r.output;
  std::ofstream(dir.file("store.yaml")) << "env: two_rooms\ntransitions: 900\n";
  r = test::run(test::bin("pldm_generate") + " --config " + dir.file("store.yaml") + " --store-images --output " +
                dir.file("o.npz"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--store-images does not apply"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("o.npz")));

  r = test::run(test::bin("pldm_dataset_stats") + " " + dir.file("nothing.npz"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("nothing.npz: no such file"), std::string::npos) << r.output;

  r = test::run(test::bin("pldm_generate") + " --output x.npz");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--config is required"), std::string::npos) << r.output;
}

}  // namespace pldm
