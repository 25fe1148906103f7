#include "sim_node_util.h"

#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>

#include <algorithm>

namespace pldm_ros
{
uint64_t seedParam(const ros::NodeHandle& pnh)
{
  int seed = 0;
  pnh.param("seed", seed, seed);
  return static_cast<uint64_t>(std::max(0, seed));
}

ros::Time sendIdentityMapToOdom(tf2_ros::StaticTransformBroadcaster& static_tf, const std::string& map_frame,
                                const std::string& odom_frame)
{
  geometry_msgs::TransformStamped identity;
  identity.header.stamp = ros::Time::now();
  identity.header.frame_id = map_frame;
  identity.child_frame_id = odom_frame;
  identity.transform.rotation.w = 1.0;
  static_tf.sendTransform(identity);
  return identity.header.stamp;
}

void publishPlanarOdometry(tf2_ros::TransformBroadcaster& tf, const ros::Publisher& odom_pub, const ros::Time& stamp,
                           const std::string& odom_frame, const std::string& base_frame, const Eigen::Vector2d& p,
                           const Eigen::Vector2d& v)
{
  geometry_msgs::TransformStamped t;
  t.header.stamp = stamp;
  t.header.frame_id = odom_frame;
  t.child_frame_id = base_frame;
  t.transform.translation.x = p.x();
  t.transform.translation.y = p.y();
  t.transform.rotation.w = 1.0;
  tf.sendTransform(t);

  nav_msgs::Odometry odom;
  odom.header.stamp = stamp;
  odom.header.frame_id = odom_frame;
  odom.child_frame_id = base_frame;
  odom.pose.pose.position.x = p.x();
  odom.pose.pose.position.y = p.y();
  odom.pose.pose.orientation.w = 1.0;
  odom.twist.twist.linear.x = v.x();
  odom.twist.twist.linear.y = v.y();
  odom_pub.publish(odom);
}

void warnCommandResult(const std::string& node, bool accepted, bool limited, const std::string& message)
{
  // A refused command is worth hearing about sooner than a merely limited one.
  if (!accepted)
    ROS_WARN_THROTTLE(1.0, "%s: %s", node.c_str(), message.c_str());
  else if (limited)
    ROS_WARN_THROTTLE(5.0, "%s: %s", node.c_str(), message.c_str());
}

void warnWatchdogEdge(const std::string& node, bool engaged, bool* was_engaged, const std::string& topic,
                      double timeout_s, const std::string& action)
{
  // Throttled: a controller that goes idle between goals stops its commands on purpose, every time.
  if (engaged && !*was_engaged)
    ROS_WARN_THROTTLE(30.0, "%s: no %s for %.2f s: %s", node.c_str(), topic.c_str(), timeout_s, action.c_str());
  *was_engaged = engaged;
}

}  // namespace pldm_ros
