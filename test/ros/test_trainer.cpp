// rostest of world_model_trainer: a TrainWorldModel goal reports feedback, a cancel preempts it and leaves a
// checkpoint that loads, and goals naming missing files abort with a message.

#include "pldm/envs/two_rooms/generator.h"
#include "pldm/train/checkpoint.h"

#include <actionlib/client/simple_action_client.h>
#include "test_util.h"

#include <gtest/gtest.h>
#include <pldm/TrainWorldModelAction.h>
#include <ros/ros.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <mutex>

namespace fs = std::filesystem;
using Client = actionlib::SimpleActionClient<pldm::TrainWorldModelAction>;

namespace
{
class TrainerTest : public ::testing::Test
{
protected:
  void SetUp() override
  {
    dir_ = fs::temp_directory_path() / ("pldm_ros_test_trainer_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    pldm::data::TwoRoomsDatasetConfig dc;
    dc.transitions = 3000;
    dc.seed = 1;
    pldm::data::saveDataset((dir_ / "data.npz").string(), pldm::data::generateTwoRoomsDataset(dc));
    // A deliberately tiny model that logs every 5 steps and would train for very long.
    std::ofstream(dir_ / "train.yaml") << R"(name: ros_trainer_test
data:
  generate: unused.yaml
loader: {window: 8, batch_size: 8}
model: {encoder: fast_cnn, predictor: mlp, latent_dim: 16, hidden: 32, fast_channels: 8}
optim: {epochs: 1, extra_epoch: false, max_steps: 100000}
run: {threads: 1, log_every: 5, checkpoint_every: 100000, normalizer_frames: 500}
probe: {enabled: false}
)";
    client_ = std::make_unique<Client>("/world_model_trainer/train", true);
    ASSERT_TRUE(client_->waitForServer(ros::Duration(30)));
  }
  void TearDown() override
  {
    fs::remove_all(dir_);
  }

  fs::path dir_;
  std::unique_ptr<Client> client_;
};

TEST_F(TrainerTest, ReportsFeedbackAndPreemptionSavesALoadableCheckpoint)
{
  pldm::TrainWorldModelGoal goal;
  goal.dataset_files = {(dir_ / "data.npz").string()};
  goal.config = (dir_ / "train.yaml").string();
  goal.output_dir = (dir_ / "run").string();
  std::mutex m;
  std::vector<pldm::TrainWorldModelFeedback> feedback;
  client_->sendGoal(goal, {}, {}, [&](const pldm::TrainWorldModelFeedbackConstPtr& fb) {
    std::lock_guard<std::mutex> lock(m);
    feedback.push_back(*fb);
  });
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(60);
  while (ros::WallTime::now() < deadline)
  {
    {
      std::lock_guard<std::mutex> lock(m);
      if (feedback.size() >= 3)
        break;
    }
    ros::WallDuration(0.05).sleep();
  }
  {
    std::lock_guard<std::mutex> lock(m);
    ASSERT_GE(feedback.size(), 3u) << "no feedback from the trainer";
    for (size_t i = 0; i < feedback.size(); ++i)
    {
      const auto& fb = feedback[i];
      EXPECT_EQ(fb.total_steps, 100000);
      EXPECT_EQ(fb.step, static_cast<int64_t>(5 * (i + 1)));
      EXPECT_GT(fb.steps_per_second, 0.0);
      EXPECT_GT(fb.eta_seconds, 0.0);
      EXPECT_GT(fb.learning_rate, 0.0);
      ASSERT_EQ(fb.loss_names.size(), fb.loss_values.size());
      EXPECT_NE(std::find(fb.loss_names.begin(), fb.loss_names.end(), "total"), fb.loss_names.end());
    }
  }
  client_->cancelGoal();
  ASSERT_TRUE(client_->waitForResult(ros::Duration(30)));
  EXPECT_EQ(client_->getState(), actionlib::SimpleClientGoalState::PREEMPTED) << client_->getState().getText();
  const auto result = client_->getResult();
  EXPECT_TRUE(result->interrupted);
  EXPECT_GT(result->steps, 10);
  EXPECT_LT(result->steps, 100000);
  EXPECT_FALSE(result->loss_names.empty());
  ASSERT_TRUE(fs::exists(result->checkpoint)) << result->checkpoint;
  const auto lm = pldm::train::loadModel(result->checkpoint);  // throws if the file is not a valid checkpoint
  EXPECT_EQ(lm.meta.step, result->steps);
  EXPECT_EQ(lm.model->config().latent_dim, 16);
}

TEST_F(TrainerTest, GoalsWithMissingFilesAbort)
{
  pldm::TrainWorldModelGoal goal;
  goal.config = (dir_ / "missing.yaml").string();
  goal.output_dir = (dir_ / "run2").string();
  client_->sendGoal(goal);
  ASSERT_TRUE(client_->waitForResult(ros::Duration(20)));
  EXPECT_EQ(client_->getState(), actionlib::SimpleClientGoalState::ABORTED);
  EXPECT_NE(client_->getResult()->message.find("no such file"), std::string::npos) << client_->getResult()->message;

  goal.config = (dir_ / "train.yaml").string();
  goal.bag_files = {(dir_ / "missing.bag").string()};
  client_->sendGoal(goal);
  ASSERT_TRUE(client_->waitForResult(ros::Duration(20)));
  EXPECT_EQ(client_->getState(), actionlib::SimpleClientGoalState::ABORTED);
  EXPECT_NE(client_->getResult()->message.find("no such bag file"), std::string::npos)
      << client_->getResult()->message;
}

}  // namespace

int main(int argc, char** argv)
{
  return pldm_ros_test::runRosTests(argc, argv, "test_trainer", 1);
}
