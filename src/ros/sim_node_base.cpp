#include "sim_node_base.h"

#include "conversions.h"

#include <fmt/format.h>
#include <nav_msgs/Odometry.h>
#include <ros/console.h>

#include <utility>

namespace pldm_ros
{
SimNodeBase::SimNodeBase(ros::NodeHandle& nh, ros::NodeHandle& pnh, SimNodeOptions options)
  : nh_(nh), pnh_(pnh), options_(std::move(options))
{
  pnh_.param<std::string>("map_frame", map_frame_, "map");
  pnh_.param<std::string>("odom_frame", odom_frame_, "odom");
  pnh_.param<std::string>("base_frame", base_frame_, "base_link");
  if (options_.rgb_image)
    pnh_.param("publish_rgb", publish_rgb_, true);
}

ros::Time SimNodeBase::startCommon(pldm::env::RobotSim& sim)
{
  sim_ = &sim;
  obs_pub_ = nh_.advertise<sensor_msgs::Image>("observation", 2);
  if (publish_rgb_)
    rgb_pub_ = nh_.advertise<sensor_msgs::Image>("image", 2);
  odom_pub_ = nh_.advertise<nav_msgs::Odometry>("odom", 10);
  reset_srv_ = pnh_.advertiseService("reset", &SimNodeBase::onReset, this);
  teleport_srv_ = pnh_.advertiseService("teleport", &SimNodeBase::onTeleport, this);
  render_srv_ = pnh_.advertiseService("render_observation", &SimNodeBase::onRender, this);

  const ros::Time map_stamp = sendIdentityMapToOdom(static_tf_, map_frame_, odom_frame_);
  state_stamp_ = ros::Time::now();
  publishState(state_stamp_);
  timer_ = nh_.createTimer(ros::Duration(1.0 / sim.rateHz()), &SimNodeBase::onTimer, this);
  ROS_INFO("%s: %s", options_.name.c_str(), sim.describe().c_str());
  return map_stamp;
}

void SimNodeBase::onCommand(const geometry_msgs::Vector3& linear, const geometry_msgs::Vector3& angular)
{
  if (linear.z != 0.0 || angular.x != 0.0 || angular.y != 0.0 || angular.z != 0.0)
    ROS_WARN_THROTTLE(5.0, "%s: %s linear.z and angular.* are ignored (%s)", options_.name.c_str(),
                      options_.command_topic.c_str(), options_.ignored_reason.c_str());
  const auto r = sim_->setCommand({linear.x, linear.y}, ros::Time::now().toSec());
  warnCommandResult(options_.name, r.accepted, r.clamped, r.message);
}

void SimNodeBase::onTimer(const ros::TimerEvent&)
{
  const ros::Time now = ros::Time::now();
  const auto info = sim_->step(now.toSec());
  warnWatchdogEdge(options_.name, info.watchdog_stopped, &stopped_, options_.command_topic, sim_->commandTimeout(),
                   options_.watchdog_action);
  publish_applied_(state_stamp_, sim_->appliedCommand());  // stamped with the state it was applied from
  state_stamp_ = now;
  publishState(now);
}

void SimNodeBase::publishFreshState()
{
  state_stamp_ = ros::Time::now();
  publishState(state_stamp_);
}

void SimNodeBase::publishState(const ros::Time& stamp)
{
  publishPlanarOdometry(tf_, odom_pub_, stamp, odom_frame_, base_frame_, sim_->positionMap(), sim_->lastVelocity());
  const auto obs = sim_->observation();
  obs_pub_.publish(observationImage(obs, stamp, base_frame_));
  if (publish_rgb_ && rgb_pub_.getNumSubscribers() > 0)
    rgb_pub_.publish(options_.rgb_image(obs, sim_->observationSpec().height, stamp, base_frame_));
}

sensor_msgs::Image SimNodeBase::observationImage(const std::vector<uint8_t>& chw, const ros::Time& stamp,
                                                 const std::string& frame_id) const
{
  const pldm::env::ObservationSpec spec = sim_->observationSpec();
  return channelsFirstToImage(chw, spec.channels, spec.height, stamp, frame_id);
}

bool SimNodeBase::onReset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
{
  sim_->reset();
  publishFreshState();
  const Eigen::Vector2d p = sim_->positionMap();
  res.success = true;
  res.message = fmt::format("reset to ({:.3f}, {:.3f})", p.x(), p.y());
  return true;
}

bool SimNodeBase::onTeleport(pldm::Teleport::Request& req, pldm::Teleport::Response& res)
{
  return answerPoseRequest(req.pose, map_frame_, res, "teleported", options_.name + ": teleport",
                           [this](const Eigen::Vector2d& xy) {
                             sim_->teleport(xy);
                             publishFreshState();
                           });
}

bool SimNodeBase::onRender(pldm::RenderObservation::Request& req, pldm::RenderObservation::Response& res)
{
  // Rendering a hypothetical pose changes nothing, so a rejection is not logged.
  return answerPoseRequest(req.pose, map_frame_, res, "rendered", "", [&](const Eigen::Vector2d& xy) {
    res.observation = observationImage(sim_->renderAt(xy), ros::Time::now(), map_frame_);
  });
}

}  // namespace pldm_ros
