#pragma once
// Plumbing shared by the simulator nodes (two_rooms_sim, point_maze_sim; SimNodeBase puts it together) and the
// nodes around them: parameter reading, the agent's state messages, the pose-taking services' answers, main().

#include "conversions.h"

#include <geometry_msgs/PoseStamped.h>
#include <ros/console.h>
#include <ros/init.h>
#include <ros/node_handle.h>
#include <ros/publisher.h>
#include <ros/time.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>

#include <Eigen/Core>

#include <cstdint>
#include <exception>
#include <string>

namespace pldm_ros
{
/// Overrides `*value` with the parameter `name` of `pnh` where it is set: `*value` is its own default.
template <typename T>
void readParam(const ros::NodeHandle& pnh, const std::string& name, T* value)
{
  pnh.param(name, *value, *value);
}

/// The random seed parameter `seed` (default 0; a negative value reads as 0).
uint64_t seedParam(const ros::NodeHandle& pnh);

/// Sends the static identity map->odom transform and returns its stamp. The simulators are exact, so odom never
/// drifts from map (REP-105).
ros::Time sendIdentityMapToOdom(tf2_ros::StaticTransformBroadcaster& static_tf, const std::string& map_frame,
                                const std::string& odom_frame);

/// Publishes the odom->base_link transform and a nav_msgs/Odometry for a planar agent at map position `p` (m)
/// moving at `v` (m/s), both stamped `stamp`.
void publishPlanarOdometry(tf2_ros::TransformBroadcaster& tf, const ros::Publisher& odom_pub, const ros::Time& stamp,
                           const std::string& odom_frame, const std::string& base_frame, const Eigen::Vector2d& p,
                           const Eigen::Vector2d& v);

/// Logs a command the simulator refused (throttled to 1 s) or limited (`limited`: clipped/clamped, throttled to 5 s),
/// prefixed with the node name `node`.
void warnCommandResult(const std::string& node, bool accepted, bool limited, const std::string& message);

/// Logs once when the command watchdog engages (no `topic` for `timeout_s`; `action` says what the agent does then),
/// not on every step it stays engaged; `*was_engaged` keeps the last state between calls.
void warnWatchdogEdge(const std::string& node, bool engaged, bool* was_engaged, const std::string& topic,
                      double timeout_s, const std::string& action);

/// Answers a service that takes a pose (teleport, render_observation): reads `pose` as a map position, calls
/// `apply(xy)`, and fills `res.success` / `res.message` (`done` on success, else why: a bad pose or what `apply`
/// threw). A non-empty `log_as` (e.g. "point_maze_sim: teleport") logs a rejection; empty rejects silently.
/// Always returns true: a rejection is an answer, not a failed call.
template <typename Response, typename Apply>
bool answerPoseRequest(const geometry_msgs::PoseStamped& pose, const std::string& map_frame, Response& res,
                       const std::string& done, const std::string& log_as, Apply&& apply)
{
  Eigen::Vector2d xy;
  res.message = poseToMap(pose, map_frame, &xy);
  if (res.message.empty())
  {
    try
    {
      apply(xy);
      res.success = true;
      res.message = done;
      return true;
    }
    catch (const std::exception& e)
    {
      res.message = e.what();
    }
  }
  res.success = false;
  if (!log_as.empty())
    ROS_WARN("%s rejected: %s", log_as.c_str(), res.message.c_str());
  return true;
}

/// A single-threaded node's main() (the simulators, pldm_random_teleop): starts ROS as node `name`, builds a
/// `Node(nh, pnh)` and spins until shutdown. Returns 1 (logged as `name`) if the node throws, e.g. on a bad
/// parameter.
template <typename Node>
int spinSimNode(int& argc, char** argv, const std::string& name)
{
  ros::init(argc, argv, name);
  ros::NodeHandle nh, pnh("~");
  try
  {
    Node node(nh, pnh);
    ros::spin();  // one thread: callbacks never race on the simulator
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("%s: %s", name.c_str(), e.what());
    return 1;
  }
  return 0;
}

}  // namespace pldm_ros
