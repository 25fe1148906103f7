// point_maze_sim: the Diverse-PointMaze agent as a ROS node. A thin adapter over pldm::env::PointMazeSim, which holds
// the layout, frame conversion, command clipping, watchdog and rendering (include/pldm/env/point_maze_sim.h).
//
// Publishes (each agent step, at ~rate Hz): observation (sensor_msgs/Image rgb8, the 64 x 64 top-down frame the model
// sees), odom (nav_msgs/Odometry: position and velocity qvel in m/s), applied_cmd (geometry_msgs/AccelStamped: the
// control applied from the state stamped header.stamp, after clipping and watchdog), tf map->odom (static identity)
// and odom->base_link, and ~layout (std_msgs/String, latched: the current layout, compact form). Subscribes cmd_accel
// (geometry_msgs/Accel: linear.x/y are the actuator controls in [-1, 1]). Services: ~load_layout (pldm/LoadLayout),
// ~reset (std_srvs/Trigger), ~teleport (pldm/Teleport), ~render_observation (pldm/RenderObservation).

#include "conversions.h"

#include "pldm/env/point_maze_sim.h"

#include <geometry_msgs/Accel.h>
#include <geometry_msgs/AccelStamped.h>
#include <geometry_msgs/TransformStamped.h>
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

    // The simulator is exact, so odom never drifts from map: map->odom is the identity (REP-105).
    geometry_msgs::TransformStamped identity;
    identity.header.stamp = ros::Time::now();
    identity.header.frame_id = map_frame_;
    identity.child_frame_id = odom_frame_;
    identity.transform.rotation.w = 1.0;
    static_tf_.sendTransform(identity);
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
    if (!r.accepted)
      ROS_WARN_THROTTLE(1.0, "point_maze_sim: %s", r.message.c_str());
    else if (r.clipped)
      ROS_WARN_THROTTLE(5.0, "point_maze_sim: %s", r.message.c_str());
  }

  void onTimer(const ros::TimerEvent&)
  {
    const ros::Time now = ros::Time::now();
    const auto info = sim_->step(now.toSec());
    if (info.watchdog_braking && !braking_)
      ROS_WARN("point_maze_sim: no cmd_accel for %.2f s: braking", sim_->config().command_timeout_s);
    braking_ = info.watchdog_braking;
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
    const Eigen::Vector2d p = sim_->positionMap(), v = sim_->velocity();
    geometry_msgs::TransformStamped tf;
    tf.header.stamp = stamp;
    tf.header.frame_id = odom_frame_;
    tf.child_frame_id = base_frame_;
    tf.transform.translation.x = p.x();
    tf.transform.translation.y = p.y();
    tf.transform.rotation.w = 1.0;
    tf_.sendTransform(tf);

    nav_msgs::Odometry odom;
    odom.header.stamp = stamp;
    odom.header.frame_id = odom_frame_;
    odom.child_frame_id = base_frame_;
    odom.pose.pose.position.x = p.x();
    odom.pose.pose.position.y = p.y();
    odom.pose.pose.orientation.w = 1.0;
    odom.twist.twist.linear.x = v.x();
    odom.twist.twist.linear.y = v.y();
    odom_pub_.publish(odom);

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
    Eigen::Vector2d xy;
    res.message = poseToMap(req.pose, map_frame_, &xy);
    if (res.message.empty())
    {
      try
      {
        sim_->teleport(xy);
        state_stamp_ = ros::Time::now();
        publishState(state_stamp_);
        res.success = true;
        res.message = "teleported";
        return true;
      }
      catch (const std::exception& e)
      {
        res.message = e.what();
      }
    }
    res.success = false;
    ROS_WARN("point_maze_sim: teleport rejected: %s", res.message.c_str());
    return true;
  }

  bool onRender(pldm::RenderObservation::Request& req, pldm::RenderObservation::Response& res)
  {
    Eigen::Vector2d xy;
    res.message = poseToMap(req.pose, map_frame_, &xy);
    if (res.message.empty())
    {
      try
      {
        res.observation = channelsFirstToImage(sim_->renderAt(xy), 3, sim_->imageSize(), ros::Time::now(), map_frame_);
        res.success = true;
        res.message = "rendered";
        return true;
      }
      catch (const std::exception& e)
      {
        res.message = e.what();
      }
    }
    res.success = false;
    return true;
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
  ros::init(argc, argv, "point_maze_sim");
  ros::NodeHandle nh, pnh("~");
  try
  {
    pldm_ros::PointMazeSimNode node(nh, pnh);
    ros::spin();  // one thread: callbacks never race on the simulator
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("point_maze_sim: %s", e.what());
    return 1;
  }
  return 0;
}
