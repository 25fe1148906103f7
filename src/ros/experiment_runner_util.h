#pragma once
// Steps of the experiment runner (pldm_experiment_runner): calling a node's service once it is up, waiting on what
// the callbacks report, finding or training the checkpoint to evaluate and loading it into pldm_controller, the
// eval section from the runner's parameters, and main(). Nothing here depends on the environment.

#include "pldm/common/config.h"

#include <nlohmann/json.hpp>
#include <ros/console.h>
#include <ros/duration.h>
#include <ros/init.h>
#include <ros/node_handle.h>
#include <ros/service.h>
#include <ros/spinner.h>
#include <ros/time.h>

#include <cstdint>
#include <exception>
#include <set>
#include <string>

namespace pldm_ros
{
/// Waits up to `timeout_s` for service `name`, then calls it. False if it never came up (logged as `who`) or the
/// call failed; the caller checks the response's own success flag.
template <typename Srv>
bool waitAndCall(const std::string& name, Srv& srv, const std::string& who, double timeout_s)
{
  if (!ros::service::waitForService(name, ros::Duration(timeout_s)))
  {
    ROS_ERROR("%s: service %s is not available", who.c_str(), name.c_str());
    return false;
  }
  return ros::service::call(name, srv);
}

/// Polls `done` every 5 ms for up to `timeout_s` of wall time (the runners wait on callbacks filled by other
/// threads). True once it holds; false on a timeout or shutdown.
template <typename Predicate>
bool pollUntil(Predicate&& done, double timeout_s)
{
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::ok() && ros::WallTime::now() < deadline)
  {
    if (done())
      return true;
    ros::WallDuration(0.005).sleep();
  }
  return false;
}

/// Where a runner's checkpoint comes from: an existing file, else one trained through the TrainWorldModel action.
struct CheckpointSource
{
  std::string checkpoint;      ///< ~checkpoint: used if it exists
  std::string train_config;    ///< ~train_config: what to train when it does not
  std::string train_output;    ///< ~train_output: where; a checkpoint.pt already there is reused
  std::string trainer_action;  ///< the world_model_trainer action
  int64_t train_max_steps = 0; ///< 0: the config's own step count
};

/// Reads ~checkpoint, ~train_config, ~train_output, ~train_max_steps and ~trainer_action (default
/// /world_model_trainer/train) from the runner's private handle `pnh`.
CheckpointSource checkpointSourceFromParams(const ros::NodeHandle& pnh);

/// The checkpoint to evaluate: `src.checkpoint` if it exists, else `train_output`/checkpoint.pt if a previous run
/// trained it, else the one the trainer action writes (waiting up to `timeout_s` for the action server). Empty, with
/// the reason logged as `who`, if there is none.
std::string ensureCheckpoint(const CheckpointSource& src, const std::string& who, double timeout_s);

/// Loads checkpoint `path` into pldm_controller (the service `controller`/load_checkpoint) and parses the model's
/// config summary into `*summary`. False, logged as `who`, if the call or the load failed.
bool loadIntoController(const std::string& controller, const std::string& path, const std::string& who,
                        double timeout_s, nlohmann::json* summary);

/// The private parameters checkpointSourceFromParams reads.
extern const std::set<std::string> kCheckpointParams;

/// An eval config's `eval:` section, as a runner scores with it.
struct EvalSection
{
  pldm::ConfigNode root;  ///< a document holding `eval:` alone, so that checkNoUnknownKeys() checks just it
  std::string base_dir;   ///< resolves the section's relative paths (the eval config's folder, else ".")
};

/// The `eval:` section of ~eval_config (an eval config YAML, as pldm_eval takes; empty: the environment's defaults)
/// with each private parameter of `pnh` that is not in `runner_params` (nor ~eval_config) overriding the eval key of
/// its name (~episodes -> eval.episodes). Throws ConfigError on an unreadable file.
EvalSection evalSectionFromParams(const ros::NodeHandle& pnh, const std::set<std::string>& runner_params);

/// A runner's main(): starts ROS as node `name`, builds a `Runner(nh, pnh)` and returns its run() as the exit code
/// (1 if construction or run() throws, logged as `name`).
template <typename Runner>
int runExperiment(int& argc, char** argv, const std::string& name)
{
  ros::init(argc, argv, name);
  ros::NodeHandle nh, pnh("~");
  int rc = 1;
  try
  {
    // run() blocks on the episodes while odom/status callbacks keep arriving: they need their own threads.
    ros::AsyncSpinner spinner(2);
    spinner.start();
    Runner runner(nh, pnh);
    rc = runner.run();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("%s: %s", name.c_str(), e.what());
  }
  ros::shutdown();
  return rc;
}

}  // namespace pldm_ros
