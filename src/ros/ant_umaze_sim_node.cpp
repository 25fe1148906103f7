// ant_umaze_sim: the Ant U-Maze robot as a ROS node. A thin adapter over pldm::env::AntSim, which holds the maze,
// the command checks, the watchdog and the placement rules (include/pldm/envs/ant_umaze/sim.h).
//
// Publishes (each 10 Hz step): joint_states (sensor_msgs/JointState: the 8 joints hip_1, ankle_1, ..., hip_4,
// ankle_4 with angle, velocity and the applied torque in N m), odom (nav_msgs/Odometry: the torso's 6-DoF pose in
// the odom frame; twist in base_link, as REP-105 asks: linear rotated into the body frame, angular as MuJoCo's free
// joint reports it), applied_effort (std_msgs/Float64MultiArray: the efforts applied from the state of the previous
// step, actuator order, after clipping and the watchdog), tf map->odom (static identity) and odom->base_link, and
// ~maze (visualization_msgs/MarkerArray, latched: the wall boxes). Subscribes effort_cmd (std_msgs/Float64MultiArray:
// 8 efforts in [-1, 1] in actuator order hip_4, ankle_4, hip_1, ankle_1, hip_2, ankle_2, hip_3, ankle_3, ros_control's
// JointGroupEffortController convention). Services: ~reset (std_srvs/Trigger), ~teleport (pldm/Teleport).

#include "sim_node_util.h"

#include "pldm/envs/ant_umaze/sim.h"

#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <pldm/Teleport.h>
#include <ros/ros.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Float64MultiArray.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>
#include <visualization_msgs/MarkerArray.h>

#include <fmt/format.h>

#include <string>
#include <vector>

namespace pldm_ros
{
namespace
{
pldm::env::AntSimConfig readConfig(const ros::NodeHandle& pnh)
{
  pldm::env::AntSimConfig cfg;
  readParam(pnh, "rate", &cfg.rate_hz);
  readParam(pnh, "command_timeout", &cfg.command_timeout_s);
  readParam(pnh, "start_x", &cfg.start.x());
  readParam(pnh, "start_y", &cfg.start.y());
  cfg.seed = seedParam(pnh);
  return cfg;
}

geometry_msgs::Quaternion toMsg(const Eigen::Quaterniond& q)
{
  geometry_msgs::Quaternion m;
  m.w = q.w();
  m.x = q.x();
  m.y = q.y();
  m.z = q.z();
  return m;
}
}  // namespace

class AntUMazeSimNode
{
public:
  AntUMazeSimNode(ros::NodeHandle& nh, ros::NodeHandle& pnh) : nh_(nh), pnh_(pnh), sim_(readConfig(pnh))
  {
    readParam(pnh, "map_frame", &map_frame_);
    readParam(pnh, "odom_frame", &odom_frame_);
    readParam(pnh, "base_frame", &base_frame_);
    joint_pub_ = nh_.advertise<sensor_msgs::JointState>("joint_states", 10);
    odom_pub_ = nh_.advertise<nav_msgs::Odometry>("odom", 10);
    applied_pub_ = nh_.advertise<std_msgs::Float64MultiArray>("applied_effort", 10);
    maze_pub_ = pnh_.advertise<visualization_msgs::MarkerArray>("maze", 1, true);
    cmd_sub_ = nh_.subscribe("effort_cmd", 10, &AntUMazeSimNode::onCommand, this);
    reset_srv_ = pnh_.advertiseService("reset", &AntUMazeSimNode::onReset, this);
    teleport_srv_ = pnh_.advertiseService("teleport", &AntUMazeSimNode::onTeleport, this);
    sendIdentityMapToOdom(static_tf_, map_frame_, odom_frame_);
    publishMaze();
    publishState(ros::Time::now());
    timer_ = nh_.createTimer(ros::Duration(1.0 / sim_.rateHz()), &AntUMazeSimNode::onTimer, this);
    ROS_INFO("ant_umaze_sim: %s", sim_.describe().c_str());
  }

private:
  void onCommand(const std_msgs::Float64MultiArray& msg)
  {
    const auto r = sim_.setCommand(msg.data, ros::Time::now().toSec());
    warnCommandResult("ant_umaze_sim", r.accepted, r.clamped, r.message);
  }

  void onTimer(const ros::TimerEvent&)
  {
    const auto info = sim_.step(ros::Time::now().toSec());
    warnWatchdogEdge("ant_umaze_sim", info.watchdog_stopped, &stopped_, "effort_cmd", sim_.commandTimeout(),
                     "zero effort");
    std_msgs::Float64MultiArray applied;
    applied.data.assign(info.applied.begin(), info.applied.end());
    applied_pub_.publish(applied);
    if (!sim_.healthy())
      ROS_WARN_THROTTLE(10.0, "ant_umaze_sim: the torso is at %.2f m, outside the healthy [0.2, 1.0] m (flipped?); "
                              "~reset or ~teleport puts it back", sim_.position().z());
    publishState(ros::Time::now());
  }

  void publishState(const ros::Time& stamp)
  {
    sensor_msgs::JointState js;
    js.header.stamp = stamp;
    js.header.frame_id = base_frame_;
    const auto q = sim_.jointPositions(), v = sim_.jointVelocities(), e = sim_.jointEfforts();
    for (size_t k = 0; k < q.size(); ++k)
    {
      js.name.push_back(pldm::env::kAntJointNames[k]);
      js.position.push_back(q[k]);
      js.velocity.push_back(v[k]);
      js.effort.push_back(e[k]);
    }
    joint_pub_.publish(js);

    const Eigen::Vector3d p = sim_.position();
    const Eigen::Quaterniond r = sim_.orientation();
    geometry_msgs::TransformStamped t;
    t.header.stamp = stamp;
    t.header.frame_id = odom_frame_;
    t.child_frame_id = base_frame_;
    t.transform.translation.x = p.x();
    t.transform.translation.y = p.y();
    t.transform.translation.z = p.z();
    t.transform.rotation = toMsg(r);
    tf_.sendTransform(t);

    nav_msgs::Odometry odom;
    odom.header = t.header;
    odom.child_frame_id = base_frame_;
    odom.pose.pose.position.x = p.x();
    odom.pose.pose.position.y = p.y();
    odom.pose.pose.position.z = p.z();
    odom.pose.pose.orientation = t.transform.rotation;
    const Eigen::Vector3d lin = r.conjugate() * sim_.linearVelocityWorld();  // REP-105: twist in the child frame
    const Eigen::Vector3d ang = sim_.angularVelocityBody();
    odom.twist.twist.linear.x = lin.x();
    odom.twist.twist.linear.y = lin.y();
    odom.twist.twist.linear.z = lin.z();
    odom.twist.twist.angular.x = ang.x();
    odom.twist.twist.angular.y = ang.y();
    odom.twist.twist.angular.z = ang.z();
    odom_pub_.publish(odom);
  }

  void publishMaze()
  {
    visualization_msgs::MarkerArray arr;
    const auto& maze = sim_.maze();
    int id = 0;
    for (int i = 0; i < maze.rows(); ++i)
      for (int j = 0; j < maze.cols(); ++j)
        if (maze.isWall(i, j))
        {
          visualization_msgs::Marker m;
          m.header.frame_id = map_frame_;
          m.header.stamp = ros::Time::now();
          m.ns = "walls";
          m.id = id++;
          m.type = visualization_msgs::Marker::CUBE;
          const Eigen::Vector2d c = pldm::env::AntMaze::cellCentre(i, j);
          m.pose.position.x = c.x();
          m.pose.position.y = c.y();
          m.pose.position.z = 1.0;
          m.pose.orientation.w = 1.0;
          m.scale.x = m.scale.y = pldm::env::kAntMazeUnit;
          m.scale.z = 2.0;
          m.color.r = m.color.g = m.color.b = 0.8f;
          m.color.a = 1.0f;
          arr.markers.push_back(m);
        }
    maze_pub_.publish(arr);
  }

  bool onReset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
  {
    sim_.reset();
    publishState(ros::Time::now());
    res.success = true;
    const Eigen::Vector3d p = sim_.position();
    res.message = fmt::format("reset to ({:.2f}, {:.2f}) m", p.x(), p.y());
    return true;
  }

  bool onTeleport(pldm::Teleport::Request& req, pldm::Teleport::Response& res)
  {
    answerPoseRequest(req.pose, map_frame_, res, "teleported", "ant_umaze_sim: teleport",
                      [this](const Eigen::Vector2d& xy) { sim_.teleport(xy); });
    if (res.success)
      publishState(ros::Time::now());
    return true;
  }

  ros::NodeHandle nh_, pnh_;
  pldm::env::AntSim sim_;
  std::string map_frame_ = "map", odom_frame_ = "odom", base_frame_ = "base_link";
  bool stopped_ = true;
  ros::Publisher joint_pub_, odom_pub_, applied_pub_, maze_pub_;
  ros::Subscriber cmd_sub_;
  ros::ServiceServer reset_srv_, teleport_srv_;
  ros::Timer timer_;
  tf2_ros::TransformBroadcaster tf_;
  tf2_ros::StaticTransformBroadcaster static_tf_;
};

}  // namespace pldm_ros

int main(int argc, char** argv)
{
  return pldm_ros::spinSimNode<pldm_ros::AntUMazeSimNode>(argc, argv, "ant_umaze_sim");
}
