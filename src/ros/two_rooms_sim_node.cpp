// two_rooms_sim: the Two-Rooms robot as a ROS node. A thin adapter over pldm::env::TwoRoomsSim, which holds the
// frame conversion, command clamping, watchdog and rendering (see include/pldm/envs/two_rooms/sim.h); SimNodeBase
// (sim_node_base.h) is the ROS face every simulator shares.
//
// Publishes (each step, at ~rate Hz): observation (sensor_msgs/Image 8UC2, the exact 2x65x65 model input),
// image (rgb8, for people), odom (nav_msgs/Odometry), applied_cmd (geometry_msgs/TwistStamped: the velocity
// applied from the state stamped header.stamp, after clamp and watchdog; what pldm_bag_to_dataset reads),
// tf map->odom (static identity) and odom->base_link, and once, latched: walls (visualization_msgs/Marker, the
// layout for rviz). Subscribes cmd_vel (geometry_msgs/Twist, base_link =
// map axes). Services: ~reset (std_srvs/Trigger), ~teleport (pldm/Teleport), ~render_observation
// (pldm/RenderObservation).

#include "conversions.h"
#include "sim_node_base.h"
#include "sim_node_util.h"

#include "pldm/envs/two_rooms/sim.h"

#include <geometry_msgs/Point.h>
#include <geometry_msgs/Twist.h>
#include <ros/ros.h>
#include <visualization_msgs/Marker.h>

#include <string>

namespace pldm_ros
{
namespace
{
/// The simulator's settings from the node's private parameters (defaults: TwoRoomsSimConfig's).
pldm::env::TwoRoomsSimConfig readConfig(const ros::NodeHandle& pnh)
{
  pldm::env::TwoRoomsSimConfig cfg;
  readParam(pnh, "metres_per_pixel", &cfg.frame.metres_per_pixel);
  readParam(pnh, "rate", &cfg.rate_hz);
  readParam(pnh, "max_step_px", &cfg.max_step_px);
  readParam(pnh, "command_timeout", &cfg.command_timeout_s);
  cfg.seed = seedParam(pnh);
  std::string collision = "slide";
  readParam(pnh, "collision", &collision);
  cfg.collision = pldm::env::collisionModelFromString(collision);
  // The start is given in metres, so its default follows metres_per_pixel.
  Eigen::Vector2d start = cfg.frame.toMap(cfg.start_px);
  readParam(pnh, "start_x", &start.x());
  readParam(pnh, "start_y", &start.y());
  cfg.start_px = cfg.frame.toPixel(start);
  return cfg;
}
}  // namespace

class TwoRoomsSimNode : public SimNodeBase
{
public:
  TwoRoomsSimNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
    : SimNodeBase(nh, pnh, {"two_rooms_sim", "cmd_vel", "a holonomic point robot", "stopping", observationToRgbImage}),
      sim_(readConfig(pnh))  // throws with the reason on a bad config
  {
    walls_pub_ = nh.advertise<visualization_msgs::Marker>("walls", 1, true);
    walls_pub_.publish(wallsMarker(start<geometry_msgs::Twist>(sim_)));
  }

private:
  /// The walls as one CUBE_LIST marker in the map frame: a cube of metres_per_pixel per wall pixel of the
  /// observation, centred where that pixel is (col * m, (n - 1 - row) * m). A marker rather than an OccupancyGrid:
  /// rviz's Map display fails to link its shader on Mesa's software GL.
  visualization_msgs::Marker wallsMarker(const ros::Time& stamp) const
  {
    const int n = sim_.config().frame.geometry.img_size;
    const double m = sim_.config().frame.metres_per_pixel;
    const auto obs = sim_.observation();  // channels first: agent dot, then walls
    const uint8_t* walls = obs.data() + static_cast<size_t>(n) * n;
    visualization_msgs::Marker mk;
    mk.header.stamp = stamp;
    mk.header.frame_id = mapFrame();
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

  pldm::env::TwoRoomsSim sim_;
  ros::Publisher walls_pub_;
};

}  // namespace pldm_ros

int main(int argc, char** argv)
{
  return pldm_ros::spinSimNode<pldm_ros::TwoRoomsSimNode>(argc, argv, "two_rooms_sim");
}
