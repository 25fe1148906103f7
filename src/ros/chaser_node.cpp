// chaser: the chase task's pursuer as a ROS node (docs/chase.md). A thin adapter over pldm::envs::Pursuit, the
// core's shortest-path pursuit through the door, moved with the Two-Rooms evaluation dynamics toward the robot.
//
// It steps once per odom message, that is once per simulator step and after it, as the core's chase orders a step
// (the agent moves, then the chaser). Each step publishes ~pose (geometry_msgs/PoseStamped, map frame, stamped with
// the odom message it answers, so a scorer can pair the two) and ~marker (visualization_msgs/Marker, a red sphere
// for rviz); with no odometry the pose is republished at ~rate Hz. Services: ~set_speed (pldm/SetSpeed, px per
// step in [0, 8]; 0 holds it still) and ~reset (pldm/Teleport: the chaser to a pose in free space). Parameters:
// ~rate (10 Hz: the simulator's), ~speed (1.0), ~metres_per_pixel (0.1: the simulator's), ~start_x, ~start_y (map
// metres), ~map_frame (map). Bad values are refused with the reason and the node stays up.

#include "sim_node_util.h"

#include "pldm/envs/two_rooms/chase.h"
#include "pldm/envs/two_rooms/sim.h"

#include <fmt/format.h>
#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <pldm/SetSpeed.h>
#include <pldm/Teleport.h>
#include <ros/ros.h>
#include <visualization_msgs/Marker.h>

#include <cmath>
#include <mutex>

namespace pldm_ros
{
namespace
{
constexpr double kMaxSpeed = 8.0;  // px per step: as the core's ChaseConfig::chaser_speed

/// Empty if `speed` (px per step) is one the chaser can run at, else why not.
std::string checkSpeed(double speed)
{
  if (!std::isfinite(speed) || speed < 0.0 || speed > kMaxSpeed)
    return fmt::format("speed {} px per step is not in [0, {}]", speed, kMaxSpeed);
  return "";
}
}  // namespace

class ChaserNode
{
public:
  ChaserNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
    : env_(frame_.geometry, 1, pldm::env::CollisionModel::kSlide, 7919), pursuit_(frame_.geometry)
  {
    readParam(pnh, "metres_per_pixel", &frame_.metres_per_pixel);
    readParam(pnh, "rate", &rate_);
    readParam(pnh, "speed", &speed_);
    readParam(pnh, "map_frame", &map_frame_);
    frame_.validate();
    if (!std::isfinite(rate_) || rate_ <= 0.0)
      throw std::invalid_argument(fmt::format("rate {} Hz must be positive", rate_));
    if (const auto why = checkSpeed(speed_); !why.empty())
      throw std::invalid_argument("~speed: " + why);
    Eigen::Vector2d start = frame_.toMap({16.0, 48.0});  // low in the left room, away from the door
    readParam(pnh, "start_x", &start.x());
    readParam(pnh, "start_y", &start.y());
    if (const auto why = moveTo(start); !why.empty())
      throw std::invalid_argument("~start_x, ~start_y: " + why);
    pose_pub_ = pnh.advertise<geometry_msgs::PoseStamped>("pose", 10);
    marker_pub_ = pnh.advertise<visualization_msgs::Marker>("marker", 2);
    odom_sub_ = nh.subscribe("odom", 10, &ChaserNode::onOdom, this);
    speed_srv_ = pnh.advertiseService("set_speed", &ChaserNode::onSetSpeed, this);
    reset_srv_ = pnh.advertiseService("reset", &ChaserNode::onReset, this);
    timer_ = nh.createTimer(ros::Duration(1.0 / rate_), &ChaserNode::onTimer, this);
    ROS_INFO("chaser: %.2f px per step at %.1f Hz from (%.2f, %.2f) m", speed_, rate_, start.x(), start.y());
  }

private:
  /// Puts the chaser at map position `xy`, or says why it cannot stand there.
  std::string moveTo(const Eigen::Vector2d& xy)
  {
    if (const auto why = frame_.checkPosition(xy); !why.empty())
      return why;
    pldm::env::BatchMatrix s(1, 2);
    s.row(0) = frame_.toPixel(xy).transpose();
    env_.reset(s);
    return "";
  }

  /// One step toward the robot's new position, then the pose (stamped as the odometry) and the marker.
  void onOdom(const nav_msgs::Odometry& o)
  {
    Eigen::Vector2d px;
    {
      std::lock_guard<std::mutex> lock(m_);
      const Eigen::Vector2d robot = frame_.toPixel({o.pose.pose.position.x, o.pose.pose.position.y});
      pldm::env::BatchMatrix a(1, 2);
      a.row(0) = pursuit_.move(env_.states().row(0).transpose(), robot, speed_).transpose();
      env_.step(a);
      px = env_.states().row(0).transpose();
      last_step_ = ros::WallTime::now();
    }
    publish(frame_.toMap(px), o.header.stamp);
  }

  bool onSetSpeed(pldm::SetSpeed::Request& req, pldm::SetSpeed::Response& res)
  {
    res.message = checkSpeed(req.speed);
    res.success = res.message.empty();
    if (res.success)
    {
      std::lock_guard<std::mutex> lock(m_);
      speed_ = req.speed;
      res.message = fmt::format("speed {} px per step", speed_);
    }
    else
      ROS_WARN("chaser: set_speed refused: %s", res.message.c_str());
    return true;
  }

  bool onReset(pldm::Teleport::Request& req, pldm::Teleport::Response& res)
  {
    const Eigen::Vector2d xy(req.pose.pose.position.x, req.pose.pose.position.y);
    if (!req.pose.header.frame_id.empty() && req.pose.header.frame_id != map_frame_)
      res.message = fmt::format("the pose is in frame `{}`; give it in `{}`", req.pose.header.frame_id, map_frame_);
    else
    {
      std::lock_guard<std::mutex> lock(m_);
      res.message = moveTo(xy);
    }
    res.success = res.message.empty();
    if (res.success)
    {
      publish(xy, ros::Time::now());
      res.message = fmt::format("chaser at ({:.3f}, {:.3f}) m", xy.x(), xy.y());
    }
    else
      ROS_WARN("chaser: reset refused: %s", res.message.c_str());
    return true;
  }

  /// Without odometry (no simulator yet, or it stopped) the chaser stands; its pose is still published.
  void onTimer(const ros::TimerEvent&)
  {
    Eigen::Vector2d px;
    {
      std::lock_guard<std::mutex> lock(m_);
      if ((ros::WallTime::now() - last_step_).toSec() < 1.0 / rate_)
        return;
      px = env_.states().row(0).transpose();
    }
    publish(frame_.toMap(px), ros::Time::now());
  }

  void publish(const Eigen::Vector2d& xy, const ros::Time& stamp)
  {
    geometry_msgs::PoseStamped p;
    p.header.stamp = stamp;
    p.header.frame_id = map_frame_;
    p.pose.position.x = xy.x();
    p.pose.position.y = xy.y();
    p.pose.orientation.w = 1.0;
    pose_pub_.publish(p);
    visualization_msgs::Marker m;
    m.header = p.header;
    m.ns = "chaser";
    m.type = visualization_msgs::Marker::SPHERE;
    m.pose = p.pose;
    m.scale.x = m.scale.y = m.scale.z = 2.0 * frame_.metres_per_pixel;
    m.color.r = 0.85f;
    m.color.g = 0.15f;
    m.color.b = 0.1f;
    m.color.a = 1.0f;
    marker_pub_.publish(m);
  }

  pldm::env::TwoRoomsFrame frame_;
  pldm::env::TwoRoomsEnv env_;
  pldm::envs::Pursuit pursuit_;
  double rate_ = 10.0, speed_ = 1.0;
  std::string map_frame_ = "map";
  std::mutex m_;
  ros::WallTime last_step_;
  ros::Publisher pose_pub_, marker_pub_;
  ros::Subscriber odom_sub_;
  ros::ServiceServer speed_srv_, reset_srv_;
  ros::Timer timer_;
};

}  // namespace pldm_ros

int main(int argc, char** argv)
{
  ros::init(argc, argv, "chaser");
  ros::NodeHandle nh, pnh("~");
  try
  {
    pldm_ros::ChaserNode node(nh, pnh);
    ros::AsyncSpinner spinner(2);
    spinner.start();
    ros::waitForShutdown();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("chaser: %s", e.what());
    return 1;
  }
  return 0;
}
