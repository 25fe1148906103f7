#pragma once
// The ROS face every simulator node shares, over any pldm::env::RobotSim: per step (at the sim's rate)
// `observation` (sensor_msgs/Image: 8UC2 for 2 channels, rgb8 for 3), optionally `image` (rgb8 for people), `odom`
// (nav_msgs/Odometry), `applied_cmd` (the command applied from the state stamped header.stamp, as the stamped form
// of the command message), tf map->odom (static identity) and odom->base_link; the command subscription; the
// services ~reset (std_srvs/Trigger), ~teleport (pldm/Teleport), ~render_observation (pldm/RenderObservation);
// the ~map_frame, ~odom_frame, ~base_frame parameters; the watchdog and command warnings. An environment's node
// derives from SimNodeBase, reads its own parameters, builds its sim, calls start() and adds its extras.

#include "sim_node_util.h"

#include "pldm/env/robot_sim.h"

#include <geometry_msgs/Accel.h>
#include <geometry_msgs/AccelStamped.h>
#include <geometry_msgs/Twist.h>
#include <geometry_msgs/TwistStamped.h>
#include <geometry_msgs/Vector3.h>
#include <pldm/RenderObservation.h>
#include <pldm/Teleport.h>
#include <ros/node_handle.h>
#include <ros/publisher.h>
#include <ros/service_server.h>
#include <ros/subscriber.h>
#include <ros/time.h>
#include <ros/timer.h>
#include <sensor_msgs/Image.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace pldm_ros
{
/// The stamped message `applied_cmd` publishes for a command message type, and where its body is.
template <typename CommandMsg>
struct StampedCommand;

template <>
struct StampedCommand<geometry_msgs::Twist>
{
  using Type = geometry_msgs::TwistStamped;
  static geometry_msgs::Twist& body(Type& m) { return m.twist; }
};

template <>
struct StampedCommand<geometry_msgs::Accel>
{
  using Type = geometry_msgs::AccelStamped;
  static geometry_msgs::Accel& body(Type& m) { return m.accel; }
};

/// What a simulator node's shared part needs to know about it besides its sim, in this order (nodes brace-initialise it).
struct SimNodeOptions
{
  std::string name;             ///< the node's name, and the prefix of its log lines ("two_rooms_sim")
  std::string command_topic;    ///< the command subscription ("cmd_vel")
  std::string ignored_reason;   ///< why linear.z and angular.* of a command are ignored ("a point mass")
  std::string watchdog_action;  ///< what the watchdog does, for its warning ("stopping", "braking")
  /// An rgb8 picture of an observation for people (channels-first bytes, side in px, stamp, frame). Set: the node
  /// reads ~publish_rgb (default true) and publishes `image` while it has subscribers. Empty: no `image` topic.
  std::function<sensor_msgs::Image(const std::vector<uint8_t>&, int, const ros::Time&, const std::string&)> rgb_image;
};

/// The shared part of a simulator node. Single-threaded: callbacks run from ros::spin() one at a time.
class SimNodeBase
{
public:
  virtual ~SimNodeBase() = default;
  SimNodeBase(const SimNodeBase&) = delete;
  SimNodeBase& operator=(const SimNodeBase&) = delete;

protected:
  /// Reads the frame parameters (and ~publish_rgb where options.rgb_image is set). Nothing is advertised yet.
  SimNodeBase(ros::NodeHandle& nh, ros::NodeHandle& pnh, SimNodeOptions options);

  /// Starts the node over `sim`, which must outlive it: advertises the topics, subscribes to `CommandMsg`
  /// (geometry_msgs::Twist or geometry_msgs::Accel; its linear.x/y are the command) on the command topic, offers
  /// the services, sends map->odom, publishes the first state, starts the step timer and logs sim.describe().
  /// Returns the stamp of the map->odom transform. Call once, at the end of the derived constructor.
  template <typename CommandMsg>
  ros::Time start(pldm::env::RobotSim& sim);

  /// Publishes the state stamped now, as the state the next step applies its command from: after the robot was
  /// moved outside a step (reset, teleport, a new layout).
  void publishFreshState();

  const std::string& mapFrame() const { return map_frame_; }

private:
  /// What start() does once the typed command plumbing is set up.
  ros::Time startCommon(pldm::env::RobotSim& sim);
  void onCommand(const geometry_msgs::Vector3& linear, const geometry_msgs::Vector3& angular);
  void onTimer(const ros::TimerEvent&);
  void publishState(const ros::Time& stamp);
  /// An observation (channels first) as the image `observation` and ~render_observation carry.
  sensor_msgs::Image observationImage(const std::vector<uint8_t>& chw, const ros::Time& stamp,
                                      const std::string& frame_id) const;
  bool onReset(std_srvs::Trigger::Request& req, std_srvs::Trigger::Response& res);
  bool onTeleport(pldm::Teleport::Request& req, pldm::Teleport::Response& res);
  bool onRender(pldm::RenderObservation::Request& req, pldm::RenderObservation::Response& res);

  template <typename CommandMsg>
  void onCommandMsg(const CommandMsg& msg)
  {
    onCommand(msg.linear, msg.angular);
  }

  ros::NodeHandle nh_, pnh_;
  SimNodeOptions options_;
  pldm::env::RobotSim* sim_ = nullptr;
  std::string map_frame_, odom_frame_, base_frame_;
  bool publish_rgb_ = false;
  bool stopped_ = true;    ///< the watchdog's state at the last step, to warn once when it engages
  ros::Time state_stamp_;  ///< the stamp of the last published state: the one the next step's command applies from
  /// Publishes `applied_cmd` (stamp, command) as the command message's stamped form.
  std::function<void(const ros::Time&, const Eigen::Vector2d&)> publish_applied_;
  ros::Publisher obs_pub_, rgb_pub_, odom_pub_, applied_pub_;
  ros::Subscriber cmd_sub_;
  ros::ServiceServer reset_srv_, teleport_srv_, render_srv_;
  ros::Timer timer_;
  tf2_ros::TransformBroadcaster tf_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
};

template <typename CommandMsg>
ros::Time SimNodeBase::start(pldm::env::RobotSim& sim)
{
  using Stamped = typename StampedCommand<CommandMsg>::Type;
  applied_pub_ = nh_.advertise<Stamped>("applied_cmd", 10);
  publish_applied_ = [this](const ros::Time& stamp, const Eigen::Vector2d& command) {
    Stamped applied;
    applied.header.stamp = stamp;
    applied.header.frame_id = base_frame_;
    StampedCommand<CommandMsg>::body(applied).linear.x = command.x();
    StampedCommand<CommandMsg>::body(applied).linear.y = command.y();
    applied_pub_.publish(applied);
  };
  cmd_sub_ = nh_.subscribe(options_.command_topic, 10, &SimNodeBase::onCommandMsg<CommandMsg>, this);
  return startCommon(sim);
}

}  // namespace pldm_ros
