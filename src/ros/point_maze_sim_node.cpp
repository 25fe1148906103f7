// point_maze_sim: the Diverse-PointMaze agent as a ROS node. A thin adapter over pldm::env::PointMazeSim, which holds
// the layout, frame conversion, command clipping, watchdog and rendering (include/pldm/envs/point_maze/sim.h);
// SimNodeBase (sim_node_base.h) is the ROS face every simulator shares.
//
// Publishes (each agent step, at ~rate Hz): observation (sensor_msgs/Image rgb8, the 64 x 64 top-down frame the model
// sees), odom (nav_msgs/Odometry: position and velocity qvel in m/s), applied_cmd (geometry_msgs/AccelStamped: the
// control applied from the state stamped header.stamp, after clipping and watchdog), tf map->odom (static identity)
// and odom->base_link, and ~layout (std_msgs/String, latched: the current layout, compact form). Subscribes cmd_accel
// (geometry_msgs/Accel: linear.x/y are the actuator controls in [-1, 1]). Services: ~load_layout (pldm/LoadLayout),
// ~reset (std_srvs/Trigger), ~teleport (pldm/Teleport), ~render_observation (pldm/RenderObservation).

#include "sim_node_base.h"
#include "sim_node_util.h"

#include "pldm/envs/point_maze/sim.h"

#include <geometry_msgs/Accel.h>
#include <pldm/LoadLayout.h>
#include <ros/ros.h>
#include <std_msgs/String.h>

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace pldm_ros
{
namespace
{
/// A layout string if given, else entry `index` of the shipped set `set` in `layouts_dir`.
pldm::env::MazeLayout resolveLayout(const std::string& layouts_dir, const std::string& layout, const std::string& set,
                                    int index)
{
  if (!layout.empty())
    return pldm::env::MazeLayout::parse(layout);
  if (layouts_dir.empty())
    throw std::invalid_argument("no layout string and no ~layouts_dir to find the layout set `" + set + "` in");
  return pldm::env::shippedLayout(layouts_dir, set, index);
}

/// The simulator's settings from the node's private parameters (defaults: PointMazeSimConfig's, and eval_40 #4).
pldm::env::PointMazeSimConfig readConfig(const ros::NodeHandle& pnh, const std::string& layouts_dir)
{
  pldm::env::PointMazeSimConfig cfg;
  readParam(pnh, "rate", &cfg.rate_hz);
  readParam(pnh, "command_timeout", &cfg.command_timeout_s);
  std::string backend = "fast";
  readParam(pnh, "render_backend", &backend);
  cfg.backend = pldm::env::renderBackendFromString(backend);
  std::string layout, set = "eval_40";
  int index = 4;
  readParam(pnh, "layout", &layout);
  readParam(pnh, "layout_set", &set);
  readParam(pnh, "layout_index", &index);
  cfg.layout = resolveLayout(layouts_dir, layout, set, index);  // throws with the reason
  Eigen::Vector2d start(std::nan(""), std::nan(""));  // NaN: the first open cell's centre
  readParam(pnh, "start_x", &start.x());
  readParam(pnh, "start_y", &start.y());
  cfg.start = start;
  return cfg;
}

}  // namespace

class PointMazeSimNode : public SimNodeBase
{
public:
  PointMazeSimNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
    : SimNodeBase(nh, pnh, {"point_maze_sim", "cmd_accel", "a point mass", "braking", nullptr}),
      layouts_dir_(pnh.param<std::string>("layouts_dir", "")),
      sim_(readConfig(pnh, layouts_dir_))  // throws with the reason on a bad config
  {
    layout_pub_ = pnh.advertise<std_msgs::String>("layout", 1, true);
    load_srv_ = pnh.advertiseService("load_layout", &PointMazeSimNode::onLoadLayout, this);
    start<geometry_msgs::Accel>(sim_);
    publishLayout();
  }

private:
  void publishLayout()
  {
    std_msgs::String s;
    s.data = sim_.layout().compact();
    layout_pub_.publish(s);
  }

  bool onLoadLayout(pldm::LoadLayout::Request& req, pldm::LoadLayout::Response& res)
  {
    try
    {
      sim_.loadLayout(resolveLayout(layouts_dir_, req.layout, req.set, req.index));
      publishLayout();
      publishFreshState();
      res.success = true;
      res.layout = sim_.layout().compact();
      const Eigen::Vector2d p = sim_.positionMap();
      res.message = fmt::format("loaded {}; agent at ({:.3f}, {:.3f})", res.layout, p.x(), p.y());
      ROS_INFO("point_maze_sim: %s", res.message.c_str());
    }
    catch (const std::exception& e)
    {
      res.success = false;
      res.layout = sim_.layout().compact();
      res.message = std::string(e.what()) + " (the layout is unchanged)";
      ROS_WARN("point_maze_sim: load_layout rejected: %s", res.message.c_str());
    }
    return true;
  }

  const std::string layouts_dir_;  // declared before sim_: readConfig reads it
  pldm::env::PointMazeSim sim_;
  ros::Publisher layout_pub_;
  ros::ServiceServer load_srv_;
};

}  // namespace pldm_ros

int main(int argc, char** argv)
{
  return pldm_ros::spinSimNode<pldm_ros::PointMazeSimNode>(argc, argv, "point_maze_sim");
}
