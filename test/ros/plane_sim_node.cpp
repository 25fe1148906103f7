// plane_sim: the toy plane of docs/architecture.md (a point on an open 10 x 10 m square) as a simulator node, built
// only for test_plane_sim. It exists to show that an environment outside the shipped ones gets the whole ROS face
// (topics, tf, watchdog, services) from the generic pldm::env::RobotSimBase and pldm_ros::SimNodeBase alone.
//
// Map frame = environment frame, metres. 10 Hz; cmd_vel (geometry_msgs/Twist) is a velocity in m/s, limited to a
// norm of 10 m/s (1 m per step); the watchdog (0.5 s) stops the point. Observation: 3 x 10 x 10 (rgb8), one px per
// metre, the cell under the point lit.

#include "../../src/ros/sim_node_base.h"
#include "../../src/ros/sim_node_util.h"

#include "pldm/env/robot_sim.h"

#include <geometry_msgs/Twist.h>
#include <ros/ros.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

namespace pldm_ros
{
namespace
{
constexpr double kSide = 10.0;  // m
constexpr double kRateHz = 10.0;
constexpr double kMaxSpeed = 10.0;  // m/s: 1 m per step
constexpr double kTimeoutS = 0.5;
constexpr int kChannels = 3;  // rgb8: one of the encodings SimNodeBase publishes (2 -> 8UC2, 3 -> rgb8)
constexpr int kPx = 10;       // one px per metre

class PlaneRobotSim final : public pldm::env::RobotSimBase
{
public:
  PlaneRobotSim() { reset(); }

  double rateHz() const override { return kRateHz; }
  double commandTimeout() const override { return kTimeoutS; }
  void reset() override { teleport({kSide / 2.0, kSide / 2.0}); }
  Eigen::Vector2d positionMap() const override { return p_; }
  Eigen::Vector2d lastVelocity() const override { return v_; }
  // Actions are metres per step, commands metres per second.
  Eigen::Vector2d appliedCommand() const override { return lastAction() * kRateHz; }
  pldm::env::ObservationSpec observationSpec() const override { return {kChannels, kPx, kPx}; }
  std::vector<uint8_t> observation() const override
  {
    std::vector<uint8_t> out(static_cast<size_t>(observationSize()));
    renderPose(p_, out.data());
    return out;
  }
  std::string describe() const override
  {
    return fmt::format("{} x {} m plane, {:.1f} Hz, speed bound {:.1f} m/s, watchdog {:.2f} s", kSide, kSide, kRateHz,
                       kMaxSpeed, kTimeoutS);
  }

protected:
  Eigen::Vector2d limitCommand(const Eigen::Vector2d& v, pldm::env::CommandResult* r) const override
  {
    Eigen::Vector2d a = v / kRateHz;
    const double n = v.norm();
    if (n > kMaxSpeed)
    {
      a *= kMaxSpeed / n;
      r->clamped = true;
      r->message = fmt::format("clamped a {:.3f} m/s command to the bound {:.1f} m/s", n, kMaxSpeed);
    }
    return a;
  }

  Eigen::Vector2d advance(const Eigen::Vector2d& action, bool watchdog_stopped) override
  {
    if (watchdog_stopped)  // stops dead: a zero action
    {
      v_.setZero();
      return Eigen::Vector2d::Zero();
    }
    const Eigen::Vector2d before = p_;
    p_ = (p_ + action).cwiseMax(0.0).cwiseMin(kSide);
    v_ = (p_ - before) * kRateHz;  // what the point did, the edge included
    return action;
  }

  std::string checkPosition(const Eigen::Vector2d& xy) const override
  {
    if (xy.x() < 0.0 || xy.x() > kSide || xy.y() < 0.0 || xy.y() > kSide)
      return fmt::format("({:.3f}, {:.3f}) is outside the {} x {} m plane", xy.x(), xy.y(), kSide, kSide);
    return "";
  }

  void placeAt(const Eigen::Vector2d& xy) override
  {
    p_ = xy;
    v_.setZero();
  }

  void renderPose(const Eigen::Vector2d& xy, uint8_t* out) const override
  {
    std::fill(out, out + observationSize(), uint8_t{0});
    // Row 0 is the top (y = 10 m), as in an image; the far edges belong to the last cell.
    const int col = std::min(kPx - 1, static_cast<int>(std::floor(xy.x())));
    const int row = kPx - 1 - std::min(kPx - 1, static_cast<int>(std::floor(xy.y())));
    for (int c = 0; c < kChannels; ++c)
      out[(c * kPx + row) * kPx + col] = 255;
  }

private:
  Eigen::Vector2d p_{0.0, 0.0}, v_{0.0, 0.0};
};

}  // namespace

class PlaneSimNode : public SimNodeBase
{
public:
  PlaneSimNode(ros::NodeHandle& nh, ros::NodeHandle& pnh) : SimNodeBase(nh, pnh, {"plane_sim", "cmd_vel", "a point on a plane", "stopping", nullptr})
  {
    start<geometry_msgs::Twist>(sim_);
  }

private:
  PlaneRobotSim sim_;
};

}  // namespace pldm_ros

int main(int argc, char** argv)
{
  return pldm_ros::spinSimNode<pldm_ros::PlaneSimNode>(argc, argv, "plane_sim");
}
