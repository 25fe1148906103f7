// point_maze_sim: the Diverse-PointMaze agent as a ROS node. A thin adapter over pldm::env::PointMazeSim, which holds
// the layout, frame conversion, command clipping, watchdog and rendering (include/pldm/envs/point_maze/sim.h).
//
// Publishes (each agent step, at ~rate Hz): observation (sensor_msgs/Image rgb8, the 64 x 64 top-down frame the model
// sees), odom (nav_msgs/Odometry: position and velocity qvel in m/s), applied_cmd (geometry_msgs/AccelStamped: the
// control applied from the state stamped header.stamp, after clipping and watchdog), tf map->odom (static identity)
// and odom->base_link, and ~layout (std_msgs/String, latched: the current layout, compact form). Subscribes cmd_accel
// (geometry_msgs/Accel: linear.x/y are the actuator controls in [-1, 1]). Services: ~load_layout (pldm/LoadLayout),
// ~reset (std_srvs/Trigger), ~teleport (pldm/Teleport), ~render_observation (pldm/RenderObservation).

#include "conversions.h"
#include "sim_node_util.h"

#include "pldm/envs/point_maze/sim.h"

#include <geometry_msgs/Accel.h>
#include <geometry_msgs/AccelStamped.h>
#include <nav_msgs/Odometry.h>
#include <pldm/LoadLayout.h>
#include <pldm/RenderObservation.h>
#include <pldm/Teleport.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/String.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>

#include <fmt/format.h>

#include <cmath>
#include <memory>

namespace pldm_ros
{
class PointMazeSimNode
{
public:
  PointMazeSimNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
  {
    pldm::env::PointMazeSimConfig cfg;
    pnh.param("rate", cfg.rate_hz, cfg.rate_hz);
    pnh.param("command_timeout", cfg.command_timeout_s, cfg.command_timeout_s);
    std::string backend = "fast";
    pnh.param("render_backend", backend, backend);
    cfg.backend = pldm::env::renderBackendFromString(backend);
    pnh.param<std::string>("layouts_dir", layouts_dir_, "");
    std::string layout, set;
    int index = 0;
    pnh.param<std::string>("layout", layout, "");
    pnh.param<std::string>("layout_set", set, "eval_40");
    pnh.param("layout_index", index, 4);
    cfg.layout = resolveLayout(layout, set, index);  // throws with the reason
    double sx = std::nan(""), sy = std::nan("");
    pnh.param("start_x", sx, sx);
    pnh.param("start_y", sy, sy);
    cfg.start = {sx, sy};
    pnh.param<std::string>("map_frame", map_frame_, "map");
    pnh.param<std::string>("odom_frame", odom_frame_, "odom");
    pnh.param<std::string>("base_frame", base_frame_, "base_link");
    sim_ = std::make_unique<pldm::env::PointMazeSim>(cfg);  // throws with the reason on a bad config

    obs_pub_ = nh.advertise<sensor_msgs::Image>("observation", 2);
    odom_pub_ = nh.advertise<nav_msgs::Odometry>("odom", 10);
    applied_pub_ = nh.advertise<geometry_msgs::AccelStamped>("applied_cmd", 10);
    layout_pub_ = pnh.advertise<std_msgs::String>("layout", 1, true);
    cmd_sub_ = nh.subscribe("cmd_accel", 10, &PointMazeSimNode::onCommand, this);
    load_srv_ = pnh.advertiseService("load_layout", &PointMazeSimNode::onLoadLayout, this);
    reset_srv_ = pnh.advertiseService("reset", &PointMazeSimNode::onReset, this);
    teleport_srv_ = pnh.advertiseService("teleport", &PointMazeSimNode::onTeleport, this);
    render_srv_ = pnh.advertiseService("render_observation", &PointMazeSimNode::onRender, this);

    sendIdentityMapToOdom(static_tf_, map_frame_, odom_frame_);
    publishLayout();

    state_stamp_ = ros::Time::now();
    publishState(state_stamp_);
    timer_ = nh.createTimer(ros::Duration(1.0 / cfg.rate_hz), &PointMazeSimNode::onTimer, this);
    ROS_INFO("point_maze_sim: layout %s, %.1f agent steps/s (%.1fx real time), watchdog %.2f s, %s renderer",
             sim_->layout().compact().c_str(), cfg.rate_hz,
             cfg.rate_hz * cfg.physics.timestep * cfg.physics.action_repeat, cfg.command_timeout_s, backend.c_str());
  }

private:
  /// A layout string if given, else entry `index` of the shipped set `set`.
  pldm::env::MazeLayout resolveLayout(const std::string& layout, const std::string& set, int index) const
  {
    if (!layout.empty())
      return pldm::env::MazeLayout::parse(layout);
    if (layouts_dir_.empty())
      throw std::invalid_argument("no layout string and no ~layouts_dir to find the layout set `" + set + "` in");
    return pldm::env::shippedLayout(layouts_dir_, set, index);
  }

  void onCommand(const geometry_msgs::Accel& msg)
  {
    if (msg.linear.z != 0.0 || msg.angular.x != 0.0 || msg.angular.y != 0.0 || msg.angular.z != 0.0)
      ROS_WARN_THROTTLE(5.0, "point_maze_sim: cmd_accel linear.z and angular.* are ignored (a point mass)");
    const auto r = sim_->setCommand({msg.linear.x, msg.linear.y}, ros::Time::now().toSec());
    warnCommandResult("point_maze_sim", r.accepted, r.clipped, r.message);
  }

  void onTimer(const ros::TimerEvent&)
  {
    const ros::Time now = ros::Time::now();
    const auto info = sim_->step(now.toSec());
    warnWatchdogEdge("point_maze_sim", info.watchdog_braking, &braking_, "cmd_accel", sim_->config().command_timeout_s,
                     "braking");
    geometry_msgs::AccelStamped applied;
    applied.header.stamp = state_stamp_;  // the state this control was applied from
    applied.header.frame_id = base_frame_;
    applied.accel.linear.x = info.action.x();
    applied.accel.linear.y = info.action.y();
    applied_pub_.publish(applied);
    state_stamp_ = now;
    publishState(now);
  }

  void publishState(const ros::Time& stamp)
  {
    publishPlanarOdometry(tf_, odom_pub_, stamp, odom_frame_, base_frame_, sim_->positionMap(), sim_->velocity());
    obs_pub_.publish(channelsFirstToImage(sim_->observation(), 3, sim_->imageSize(), stamp, base_frame_));
  }

  void publishLayout()
  {
    std_msgs::String s;
    s.data = sim_->layout().compact();
    layout_pub_.publish(s);
  }

  bool onLoadLayout(pldm::LoadLayout::Request& req, pldm::LoadLayout::Response& res)
  {
    try
    {
      sim_->loadLayout(resolveLayout(req.layout, req.set, req.index));
      publishLayout();
      state_stamp_ = ros::Time::now();
      publishState(state_stamp_);
      res.success = true;
      res.layout = sim_->layout().compact();
      const Eigen::Vector2d p = sim_->positionMap();
      res.message = fmt::format("loaded {}; agent at ({:.3f}, {:.3f})", res.layout, p.x(), p.y());
      ROS_INFO("point_maze_sim: %s", res.message.c_str());
    }
    catch (const std::exception& e)
    {
      res.success = false;
      res.layout = sim_->layout().compact();
      res.message = std::string(e.what()) + " (the layout is unchanged)";
      ROS_WARN("point_maze_sim: load_layout rejected: %s", res.message.c_str());
    }
    return true;
  }

  bool onReset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
  {
    sim_->reset();
    state_stamp_ = ros::Time::now();
    publishState(state_stamp_);
    const Eigen::Vector2d p = sim_->positionMap();
    res.success = true;
    res.message = fmt::format("reset to ({:.3f}, {:.3f})", p.x(), p.y());
    return true;
  }

  bool onTeleport(pldm::Teleport::Request& req, pldm::Teleport::Response& res)
  {
    return answerPoseRequest(req.pose, map_frame_, res, "teleported", "point_maze_sim: teleport",
                             [this](const Eigen::Vector2d& xy) {
                               sim_->teleport(xy);
                               state_stamp_ = ros::Time::now();
                               publishState(state_stamp_);
                             });
  }

  bool onRender(pldm::RenderObservation::Request& req, pldm::RenderObservation::Response& res)
  {
    // Rendering a hypothetical pose changes nothing, so a rejection is not logged.
    return answerPoseRequest(req.pose, map_frame_, res, "rendered", "", [&](const Eigen::Vector2d& xy) {
      res.observation = channelsFirstToImage(sim_->renderAt(xy), 3, sim_->imageSize(), ros::Time::now(), map_frame_);
    });
  }

  std::unique_ptr<pldm::env::PointMazeSim> sim_;
  std::string layouts_dir_, map_frame_, odom_frame_, base_frame_;
  bool braking_ = true;
  ros::Time state_stamp_;
  ros::Publisher obs_pub_, odom_pub_, applied_pub_, layout_pub_;
  ros::Subscriber cmd_sub_;
  ros::ServiceServer load_srv_, reset_srv_, teleport_srv_, render_srv_;
  ros::Timer timer_;
  tf2_ros::TransformBroadcaster tf_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
};

}  // namespace pldm_ros

int main(int argc, char** argv)
{
  return pldm_ros::spinSimNode<pldm_ros::PointMazeSimNode>(argc, argv, "point_maze_sim");
}
