// rostest, small scale: record a bag of two_rooms_sim driven by pldm_random_teleop, convert it with the bag
// converter, train the 600-step fast model on it, and plan easy Two-Rooms episodes to success.

#include "../../src/ros/bag_stream.h"
#include "pldm/builtins.h"
#include "pldm/envs/two_rooms/eval.h"
#include "pldm/train/trainer.h"

#include "test_util.h"

#include <gtest/gtest.h>
#include <ros/ros.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>

namespace fs = std::filesystem;

namespace
{
const bool kRegistered = (pldm::registerBuiltins(), true);  // as the tools do first
}  // namespace

namespace
{
constexpr double kRate = 200.0, kSeconds = 55.0;

TEST(BagTrainTest, ModelTrainedOnARandomWalkBagReachesEasyGoals)
{
  ASSERT_TRUE(ros::service::waitForService("/two_rooms_sim/teleport", ros::Duration(20)));
  const fs::path dir = fs::temp_directory_path() / ("pldm_ros_test_bag_train_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string bag = (dir / "walk.bag").string();
  const std::string cmd = "rosbag record -q --duration=" + std::to_string(kSeconds) + " -O " + bag +
                          " /odom /applied_cmd __name:=test_bag_train_record";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;

  pldm::env::TwoRoomsFrame frame;
  pldm::data::StreamDatasetOptions opt;
  opt.split_length = 90;  // like the generated datasets' trajectories
  std::string report;
  const auto ds = pldm_ros::bagsToDataset({bag}, pldm_ros::BagTopics(), frame, kRate, opt, &report);
  ROS_INFO("%s", report.c_str());
  EXPECT_GT(ds.rows(), 0.6 * kRate * kSeconds) << report;
  const std::string npz = (dir / "walk.npz").string();
  pldm::data::saveDataset(npz, ds);

  auto cfg = pldm::train::TrainConfig::fromFile(std::string(PLDM_SOURCE_DIR) + "/test/data/e2e_train.yaml");
  cfg.dataset = npz;
  const auto result = pldm::train::Trainer(cfg, (dir / "model").string(), false).run();
  ASSERT_FALSE(result.interrupted);
  const auto lm = pldm::train::loadModel(result.checkpoint);

  pldm::plan::MppiConfig planner;
  planner.num_samples = 300;
  planner.max_horizon = 40;
  pldm::eval::EvalConfig ec;
  ec.episodes = 20;
  ec.max_steps = 50;
  ec.level = "easy";
  ec.batch_envs = 20;
  const auto r = pldm::eval::evaluateTwoRooms(lm.model, lm.meta.normalizer, pldm::env::trainedGeometry(lm.meta.config),
                                              planner, ec, nullptr);
  ROS_INFO("bag-trained model: %d/%d easy episodes reached", r.successes, r.episodes);
  // Untrained, this model reaches 0 of 20; trained on 10k generated transitions without the door-crossing
  // construction, 16 of 20.
  EXPECT_GE(r.success_rate, 0.5);
  fs::remove_all(dir);
}

}  // namespace

int main(int argc, char** argv)
{
  return pldm_ros_test::runRosTests(argc, argv, "test_bag_train", 1);
}
