// pldm_random_teleop: drives two_rooms_sim with random-walk velocity commands for recording datasets. A thin adapter
// over pldm::env::RandomWalkTeleop (the good-quality generator's heading walk and step sizes); every
// ~reset_every commands it teleports the robot to a random free position through the simulator's teleport service,
// so a recording splits into trajectories like a generated dataset.
//
// Publishes cmd_vel (geometry_msgs/Twist) at ~rate Hz (set it to the simulator's rate). Parameters: rate,
// metres_per_pixel, kappa, step_mean, step_std, step_min, step_max (px per step), reset_every, seed,
// teleport_service.

#include "sim_node_util.h"

#include "pldm/envs/two_rooms/sim.h"

#include <geometry_msgs/Twist.h>
#include <pldm/Teleport.h>
#include <ros/ros.h>

#include <memory>

namespace pldm_ros
{
class RandomTeleopNode
{
public:
  RandomTeleopNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
  {
    double rate = 10.0;
    readParam(pnh, "rate", &rate);
    pldm::env::TwoRoomsFrame frame;
    readParam(pnh, "metres_per_pixel", &frame.metres_per_pixel);
    pldm::env::RandomWalkConfig c;
    readParam(pnh, "kappa", &c.kappa);
    readParam(pnh, "step_mean", &c.step_mean);
    readParam(pnh, "step_std", &c.step_std);
    readParam(pnh, "step_min", &c.step_min);
    readParam(pnh, "step_max", &c.step_max);
    readParam(pnh, "reset_every", &c.reset_every);
    c.seed = seedParam(pnh);
    std::string service = "/two_rooms_sim/teleport";
    readParam(pnh, "teleport_service", &service);
    teleop_ = std::make_unique<pldm::env::RandomWalkTeleop>(frame, rate, c);  // throws with the reason
    reset_every_ = c.reset_every;
    pub_ = nh.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    teleport_ = nh.serviceClient<pldm::Teleport>(service);
    timer_ = nh.createTimer(ros::Duration(1.0 / rate), &RandomTeleopNode::onTimer, this);
    ROS_INFO("pldm_random_teleop: %.1f Hz, kappa %.2f, steps %.2f +- %.2f px, restart every %d commands", rate,
             c.kappa, c.step_mean, c.step_std, c.reset_every);
  }

private:
  void onTimer(const ros::TimerEvent&)
  {
    if (reset_every_ > 0 && (first_ || teleop_->resetDue()))
    {
      const Eigen::Vector2d start = teleop_->randomStart();
      pldm::Teleport srv;
      srv.request.pose.header.frame_id = "map";
      srv.request.pose.pose.position.x = start.x();
      srv.request.pose.pose.position.y = start.y();
      srv.request.pose.pose.orientation.w = 1.0;
      if (!teleport_.call(srv))
        ROS_WARN_THROTTLE(5.0, "pldm_random_teleop: the teleport service %s is not available; the walk goes on "
                          "from where it is", teleport_.getService().c_str());
      else if (!srv.response.success)
        ROS_WARN_THROTTLE(5.0, "pldm_random_teleop: teleport refused (%s)", srv.response.message.c_str());
      first_ = false;
    }
    const Eigen::Vector2d v = teleop_->nextVelocity();
    geometry_msgs::Twist t;
    t.linear.x = v.x();
    t.linear.y = v.y();
    pub_.publish(t);
  }

  std::unique_ptr<pldm::env::RandomWalkTeleop> teleop_;
  int reset_every_ = 0;
  bool first_ = true;
  ros::Publisher pub_;
  ros::ServiceClient teleport_;
  ros::Timer timer_;
};

}  // namespace pldm_ros

int main(int argc, char** argv)
{
  return pldm_ros::spinSimNode<pldm_ros::RandomTeleopNode>(argc, argv, "pldm_random_teleop");
}
