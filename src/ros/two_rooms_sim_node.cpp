// two_rooms_sim: the Two-Rooms robot as a ROS node. A thin adapter over pldm::env::TwoRoomsSim, which holds the
// frame conversion, command clamping, watchdog and rendering (see include/pldm/envs/two_rooms/sim.h).
//
// Publishes (each step, at ~rate Hz): observation (sensor_msgs/Image 8UC2, the exact 2x65x65 model input),
// image (rgb8, for people), odom (nav_msgs/Odometry), applied_cmd (geometry_msgs/TwistStamped: the velocity
// applied from the state stamped header.stamp, after clamp and watchdog; what pldm_bag_to_dataset reads),
// tf map->odom (static identity) and odom->base_link, and once, latched: walls (visualization_msgs/Marker, the
// layout for rviz). Subscribes cmd_vel (geometry_msgs/Twist, base_link =
// map axes). Services: ~reset (std_srvs/Trigger), ~teleport (pldm/Teleport), ~render_observation
// (pldm/RenderObservation).

#include "conversions.h"
#include "sim_node_util.h"

#include "pldm/envs/two_rooms/sim.h"

#include <geometry_msgs/Twist.h>
#include <geometry_msgs/TwistStamped.h>
#include <nav_msgs/Odometry.h>
#include <pldm/RenderObservation.h>
#include <pldm/Teleport.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <visualization_msgs/Marker.h>

#include <cmath>
#include <memory>

namespace pldm_ros
{
class TwoRoomsSimNode
{
public:
  explicit TwoRoomsSimNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
  {
    pldm::env::TwoRoomsSimConfig cfg;
    pnh.param("metres_per_pixel", cfg.frame.metres_per_pixel, cfg.frame.metres_per_pixel);
    pnh.param("rate", cfg.rate_hz, cfg.rate_hz);
    pnh.param("max_step_px", cfg.max_step_px, cfg.max_step_px);
    pnh.param("command_timeout", cfg.command_timeout_s, cfg.command_timeout_s);
    int seed = 0;
    pnh.param("seed", seed, seed);
    cfg.seed = static_cast<uint64_t>(std::max(0, seed));
    std::string collision = "slide";
    pnh.param("collision", collision, collision);
    cfg.collision = pldm::env::collisionModelFromString(collision);
    const Eigen::Vector2d start_default = cfg.frame.toMap(cfg.start_px);
    double sx = start_default.x(), sy = start_default.y();
    pnh.param("start_x", sx, sx);
    pnh.param("start_y", sy, sy);
    cfg.start_px = cfg.frame.toPixel({sx, sy});
    pnh.param<std::string>("map_frame", map_frame_, "map");
    pnh.param<std::string>("odom_frame", odom_frame_, "odom");
    pnh.param<std::string>("base_frame", base_frame_, "base_link");
    pnh.param("publish_rgb", publish_rgb_, true);
    sim_ = std::make_unique<pldm::env::TwoRoomsSim>(cfg);  // throws with the reason on a bad config

    obs_pub_ = nh.advertise<sensor_msgs::Image>("observation", 2);
    if (publish_rgb_)
      rgb_pub_ = nh.advertise<sensor_msgs::Image>("image", 2);
    odom_pub_ = nh.advertise<nav_msgs::Odometry>("odom", 10);
    walls_pub_ = nh.advertise<visualization_msgs::Marker>("walls", 1, true);
    applied_pub_ = nh.advertise<geometry_msgs::TwistStamped>("applied_cmd", 10);
    cmd_sub_ = nh.subscribe("cmd_vel", 10, &TwoRoomsSimNode::onCommand, this);
    reset_srv_ = pnh.advertiseService("reset", &TwoRoomsSimNode::onReset, this);
    teleport_srv_ = pnh.advertiseService("teleport", &TwoRoomsSimNode::onTeleport, this);
    render_srv_ = pnh.advertiseService("render_observation", &TwoRoomsSimNode::onRender, this);

    walls_pub_.publish(wallsMarker(sendIdentityMapToOdom(static_tf_, map_frame_, odom_frame_)));

    state_stamp_ = ros::Time::now();
    publishState(state_stamp_);
    timer_ = nh.createTimer(ros::Duration(1.0 / cfg.rate_hz), &TwoRoomsSimNode::onTimer, this);
    ROS_INFO("two_rooms_sim: %d px world, %.3f m/px, %.1f Hz, action bound %.2f px/step (%.3f m/s), watchdog %.2f s, "
             "collision %s", cfg.frame.geometry.img_size, cfg.frame.metres_per_pixel, cfg.rate_hz, cfg.max_step_px,
             cfg.maxSpeed(), cfg.command_timeout_s, collision.c_str());
  }

private:
  void onCommand(const geometry_msgs::Twist& msg)
  {
    if (msg.linear.z != 0.0 || msg.angular.z != 0.0)
      ROS_WARN_THROTTLE(5.0, "two_rooms_sim: cmd_vel linear.z and angular.* are ignored (a holonomic point robot)");
    const auto r = sim_->setCommand({msg.linear.x, msg.linear.y}, ros::Time::now().toSec());
    warnCommandResult("two_rooms_sim", r.accepted, r.clamped, r.message);
  }

  void onTimer(const ros::TimerEvent&)
  {
    const ros::Time now = ros::Time::now();
    const auto info = sim_->step(now.toSec());
    warnWatchdogEdge("two_rooms_sim", info.watchdog_stopped, &stopped_, "cmd_vel", sim_->config().command_timeout_s,
                     "stopping");
    geometry_msgs::TwistStamped applied;
    applied.header.stamp = state_stamp_;  // the state this action was applied from
    applied.header.frame_id = base_frame_;
    const Eigen::Vector2d v = sim_->lastVelocity();
    applied.twist.linear.x = v.x();
    applied.twist.linear.y = v.y();
    applied_pub_.publish(applied);
    state_stamp_ = now;
    publishState(now);
  }

  void publishState(const ros::Time& stamp)
  {
    publishPlanarOdometry(tf_, odom_pub_, stamp, odom_frame_, base_frame_, sim_->positionMap(), sim_->lastVelocity());
    const auto obs = sim_->observation();
    const int n = sim_->config().frame.geometry.img_size;
    obs_pub_.publish(observationToImage(obs, n, stamp, base_frame_));
    if (publish_rgb_ && rgb_pub_.getNumSubscribers() > 0)
      rgb_pub_.publish(observationToRgbImage(obs, n, stamp, base_frame_));
  }

  /// The walls as one CUBE_LIST marker in the map frame: a cube of metres_per_pixel per wall pixel of the
  /// observation, centred where that pixel is (col * m, (n - 1 - row) * m). A marker rather than an OccupancyGrid:
  /// rviz's Map display fails to link its shader on Mesa's software GL.
  visualization_msgs::Marker wallsMarker(const ros::Time& stamp) const
  {
    const int n = sim_->config().frame.geometry.img_size;
    const double m = sim_->config().frame.metres_per_pixel;
    const auto obs = sim_->observation();  // channels first: agent dot, then walls
    const uint8_t* walls = obs.data() + static_cast<size_t>(n) * n;
    visualization_msgs::Marker mk;
    mk.header.stamp = stamp;
    mk.header.frame_id = map_frame_;
    mk.ns = "walls";
    mk.type = visualization_msgs::Marker::CUBE_LIST;
    mk.action = visualization_msgs::Marker::ADD;
    mk.pose.orientation.w = 1.0;
    mk.scale.x = mk.scale.y = m;
    mk.scale.z = 0.01;
    mk.pose.position.z = -0.01;  // a thin slab just under z = 0, where the paths and markers are
    mk.color.r = mk.color.g = mk.color.b = 0.55f;
    mk.color.a = 1.0f;
    for (int row = 0; row < n; ++row)
      for (int col = 0; col < n; ++col)
        if (walls[static_cast<size_t>(row) * n + col] > 0)
        {
          geometry_msgs::Point p;
          p.x = col * m;
          p.y = (n - 1 - row) * m;
          mk.points.push_back(p);
        }
    return mk;
  }

  bool onReset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
  {
    sim_->reset();
    state_stamp_ = ros::Time::now();
    publishState(state_stamp_);
    const Eigen::Vector2d p = sim_->positionMap();
    res.success = true;
    res.message = "reset to (" + std::to_string(p.x()) + ", " + std::to_string(p.y()) + ")";
    return true;
  }

  bool onTeleport(pldm::Teleport::Request& req, pldm::Teleport::Response& res)
  {
    return answerPoseRequest(req.pose, map_frame_, res, "teleported", "two_rooms_sim: teleport",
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
      res.observation =
          observationToImage(sim_->renderAt(xy), sim_->config().frame.geometry.img_size, ros::Time::now(), map_frame_);
    });
  }

  std::unique_ptr<pldm::env::TwoRoomsSim> sim_;
  std::string map_frame_, odom_frame_, base_frame_;
  bool publish_rgb_ = true;
  bool stopped_ = true;
  ros::Time state_stamp_;
  ros::Publisher obs_pub_, rgb_pub_, odom_pub_, applied_pub_, walls_pub_;
  ros::Subscriber cmd_sub_;
  ros::ServiceServer reset_srv_, teleport_srv_, render_srv_;
  ros::Timer timer_;
  tf2_ros::TransformBroadcaster tf_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
};

}  // namespace pldm_ros

int main(int argc, char** argv)
{
  return pldm_ros::spinSimNode<pldm_ros::TwoRoomsSimNode>(argc, argv, "two_rooms_sim");
}
