// world_model_trainer: the actionlib server of pldm/TrainWorldModel. A thin adapter over pldm::train::Trainer
// (which has the stop flag and the progress callback): bags are converted with the core's stream rules, the
// progress lines become feedback, and a preemption request stops training, which saves a checkpoint. Trains every
// environment pldm_train does (two_rooms, point_maze).
//
// Action: ~train (pldm/TrainWorldModelAction). Parameters: ~metres_per_pixel, ~sim_rate, ~odom_topic,
// ~applied_topic (how bag files are read), ~split_length (bag trajectories are cut into pieces of this many rows).

#include "bag_stream.h"

#include "pldm/builtins.h"
#include "pldm/train/trainer.h"

#include <actionlib/server/simple_action_server.h>
#include <pldm/TrainWorldModelAction.h>
#include <ros/ros.h>

#include <fmt/format.h>

#include <atomic>
#include <filesystem>
#include <memory>

namespace pldm_ros
{
class TrainerNode
{
public:
  explicit TrainerNode(ros::NodeHandle& pnh) : server_(pnh, "train", [this](const pldm::TrainWorldModelGoalConstPtr& g) { execute(g); }, false)
  {
    pnh.param("metres_per_pixel", frame_.metres_per_pixel, frame_.metres_per_pixel);
    pnh.param("sim_rate", sim_rate_, sim_rate_);
    pnh.param<std::string>("odom_topic", topics_.odom, topics_.odom);
    pnh.param<std::string>("applied_topic", topics_.applied_cmd, topics_.applied_cmd);
    int split = 90;
    pnh.param("split_length", split, split);
    options_.split_length = std::max(0, split);
    frame_.validate();
    server_.registerPreemptCallback([this]() { stop_ = true; });
    server_.start();
    ROS_INFO("world_model_trainer: ready on %s/train", pnh.getNamespace().c_str());
  }

private:
  using Result = pldm::TrainWorldModelResult;

  static void fillLosses(const std::map<std::string, double>& losses, std::vector<std::string>* names,
                         std::vector<double>* values)
  {
    for (const auto& kv : losses)
    {
      names->push_back(kv.first);
      values->push_back(kv.second);
    }
  }

  void execute(const pldm::TrainWorldModelGoalConstPtr& goal)
  {
    stop_ = false;
    Result result;
    try
    {
      if (goal->config.empty() || !std::filesystem::is_regular_file(goal->config))
        throw std::runtime_error(fmt::format("config `{}`: no such file", goal->config));
      if (goal->output_dir.empty())
        throw std::runtime_error("output_dir is empty");
      if (goal->max_steps < 0)
        throw std::runtime_error(fmt::format("max_steps must be >= 0, got {}", goal->max_steps));
      auto cfg = pldm::train::TrainConfig::fromFile(goal->config);
      if (goal->max_steps > 0)
        cfg.optim.max_steps = goal->max_steps;
      if ((!goal->dataset_files.empty() || !goal->bag_files.empty()) && cfg.env != pldm::data::TrajectoryDataset::kEnv)
        throw std::runtime_error(fmt::format("dataset_files and bag_files are Two-Rooms data; config {} is for env {} "
                                             "(its data: section names the data)", goal->config, cfg.env));
      if (!goal->dataset_files.empty() || !goal->bag_files.empty())
      {
        // Every named source is concatenated into one file in output_dir, which the Trainer then loads.
        pldm::data::TrajectoryDataset all;
        for (const auto& f : goal->dataset_files)
        {
          auto ds = pldm::data::loadDataset(f);
          if (all.numTrajectories() == 0)
            all = std::move(ds);
          else
            all.appendAll(ds);
        }
        if (!goal->bag_files.empty())
        {
          std::string report;
          auto ds = bagsToDataset(goal->bag_files, topics_, frame_, sim_rate_, options_, &report);
          ROS_INFO("world_model_trainer: %s", report.c_str());
          if (all.numTrajectories() == 0)
            all = std::move(ds);
          else
            all.appendAll(ds);
        }
        std::filesystem::create_directories(goal->output_dir);
        cfg.dataset = (std::filesystem::path(goal->output_dir) / "action_dataset.npz").string();
        pldm::data::saveDataset(cfg.dataset, all);
        ROS_INFO("world_model_trainer: training on %ld trajectories (%ld rows) from %zu datasets and %zu bags",
                 static_cast<long>(all.numTrajectories()), static_cast<long>(all.rows()), goal->dataset_files.size(),
                 goal->bag_files.size());
      }
      pldm::train::Trainer trainer(cfg, goal->output_dir, goal->resume);
      const auto r = trainer.run(&stop_, [this](const pldm::train::TrainProgress& p) {
        pldm::TrainWorldModelFeedback fb;
        fb.step = p.step;
        fb.total_steps = p.total_steps;
        fillLosses(p.losses, &fb.loss_names, &fb.loss_values);
        fb.steps_per_second = p.steps_per_s;
        fb.eta_seconds = p.eta_s;
        fb.learning_rate = p.lr;
        server_.publishFeedback(fb);
        if (!ros::ok())
          stop_ = true;
      });
      result.checkpoint = r.checkpoint;
      result.steps = r.steps;
      result.interrupted = r.interrupted;
      result.seconds = r.seconds;
      fillLosses(r.final_losses, &result.loss_names, &result.loss_values);
      if (r.interrupted)
      {
        result.message = fmt::format("preempted at step {}: checkpoint saved to {}", r.steps, r.checkpoint);
        ROS_INFO("world_model_trainer: %s", result.message.c_str());
        server_.setPreempted(result, result.message);
      }
      else
      {
        result.message = fmt::format("trained {} steps in {:.1f} s: {}", r.steps, r.seconds, r.checkpoint);
        ROS_INFO("world_model_trainer: %s", result.message.c_str());
        server_.setSucceeded(result, result.message);
      }
    }
    catch (const std::exception& e)
    {
      result.message = e.what();
      ROS_ERROR("world_model_trainer: training aborted: %s", e.what());
      server_.setAborted(result, result.message);
    }
  }

  actionlib::SimpleActionServer<pldm::TrainWorldModelAction> server_;
  std::atomic<bool> stop_{false};
  pldm::env::TwoRoomsFrame frame_;
  double sim_rate_ = 10.0;
  BagTopics topics_;
  pldm::data::StreamDatasetOptions options_;
};

}  // namespace pldm_ros

int main(int argc, char** argv)
{
  ros::init(argc, argv, "world_model_trainer");
  ros::NodeHandle pnh("~");
  try
  {
    pldm::registerBuiltins();
    pldm_ros::TrainerNode node(pnh);
    ros::spin();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("world_model_trainer: %s", e.what());
    return 1;
  }
  return 0;
}
