// rostest of point_maze_sim and pldm_controller with a small maze model (trained by the pldm_ros_maze_test_model
// ctest fixture): the simulator's topics, command handling and services; and, on a fixed easy held-out layout
// (eval_40 #4, which no training set holds), goals set through set_goal are reached, scored from the simulator's
// odometry (ground truth), not from the controller.

#include "test_util.h"

#include <Eigen/Core>
#include <geometry_msgs/Accel.h>
#include <geometry_msgs/AccelStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <pldm/ControllerStatus.h>
#include <pldm/LoadLayout.h>
#include <pldm/RenderObservation.h>
#include <pldm/SetGoal.h>
#include <pldm/Teleport.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/String.h>
#include <std_srvs/Trigger.h>

#include <cmath>
#include <cstdio>
#include <mutex>

using pldm_ros_test::pose;
using pldm_ros_test::waitFor;

namespace
{
const char* kEasyLayout = "OOOO/#O#O/#O#O/OOOO";  // eval_40 #4
// Map frame = MuJoCo world: cell (i, j) is centred at (i + 1, j + 1). Cells (1, 1) and (1, 3) are open.
const Eigen::Vector2d kStart(2.0, 2.0), kGoal(2.0, 4.0);
constexpr double kSuccess = 0.5;  // the maze's success distance (m)

class MazeTest : public ::testing::Test
{
protected:
  void SetUp() override
  {
    odom_sub_ = nh_.subscribe("odom", 200, &MazeTest::onOdom, this);
    obs_sub_ = nh_.subscribe("observation", 5, &MazeTest::onObs, this);
    accel_sub_ = nh_.subscribe("cmd_accel", 200, &MazeTest::onAccel, this);
    status_sub_ = nh_.subscribe("/pldm_controller/status", 100, &MazeTest::onStatus, this);
    layout_sub_ = nh_.subscribe("/point_maze_sim/layout", 5, &MazeTest::onLayout, this);
    applied_sub_ = nh_.subscribe("applied_cmd", 200, &MazeTest::onApplied, this);
    accel_pub_ = nh_.advertise<geometry_msgs::Accel>("cmd_accel", 10);
    for (const char* s : {"/pldm_controller/set_goal", "/pldm_controller/clear_goal", "/point_maze_sim/teleport",
                          "/point_maze_sim/load_layout", "/point_maze_sim/render_observation"})
      ASSERT_TRUE(ros::service::waitForService(s, ros::Duration(60))) << s;
    ASSERT_TRUE(waitFor([&] { return hasStatus() && lastStatus().model_loaded; }, 60.0))
        << "the controller did not load the maze model";
  }
  void TearDown() override
  {
    std_srvs::Trigger t;
    ros::service::call("/pldm_controller/clear_goal", t);
    for (auto* s : {&odom_sub_, &obs_sub_, &accel_sub_, &status_sub_, &layout_sub_, &applied_sub_})
      s->shutdown();
  }

  void onOdom(const nav_msgs::Odometry& o)
  {
    std::lock_guard<std::mutex> lock(m_);
    odom_.push_back(o);
  }
  void onObs(const sensor_msgs::Image& i)
  {
    std::lock_guard<std::mutex> lock(m_);
    obs_ = i;
    ++obs_count_;
  }
  void onAccel(const geometry_msgs::Accel& a)
  {
    std::lock_guard<std::mutex> lock(m_);
    ++accel_count_;
    max_abs_accel_ = std::max({max_abs_accel_, std::abs(a.linear.x), std::abs(a.linear.y)});
  }
  void onStatus(const pldm::ControllerStatus& s)
  {
    std::lock_guard<std::mutex> lock(m_);
    status_ = s;
    has_status_ = true;
  }
  void onLayout(const std_msgs::String& s)
  {
    std::lock_guard<std::mutex> lock(m_);
    layout_ = s.data;
  }
  void onApplied(const geometry_msgs::AccelStamped& a)
  {
    std::lock_guard<std::mutex> lock(m_);
    applied_y_.push_back(a.accel.linear.y);
  }
  size_t appliedCount()
  {
    std::lock_guard<std::mutex> lock(m_);
    return applied_y_.size();
  }
  double maxAppliedY(size_t from)
  {
    std::lock_guard<std::mutex> lock(m_);
    double m = -1e9;
    for (size_t i = from; i < applied_y_.size(); ++i)
      m = std::max(m, applied_y_[i]);
    return m;
  }
  bool hasStatus()
  {
    std::lock_guard<std::mutex> lock(m_);
    return has_status_;
  }
  pldm::ControllerStatus lastStatus()
  {
    std::lock_guard<std::mutex> lock(m_);
    return status_;
  }
  Eigen::Vector2d position()
  {
    std::lock_guard<std::mutex> lock(m_);
    return odom_.empty() ? Eigen::Vector2d(NAN, NAN)
                         : Eigen::Vector2d(odom_.back().pose.pose.position.x, odom_.back().pose.pose.position.y);
  }
  size_t odomCount()
  {
    std::lock_guard<std::mutex> lock(m_);
    return odom_.size();
  }

  pldm::LoadLayout::Response loadLayout(const std::string& layout, const std::string& set = "", int index = 0)
  {
    pldm::LoadLayout srv;
    srv.request.layout = layout;
    srv.request.set = set;
    srv.request.index = index;
    EXPECT_TRUE(ros::service::call("/point_maze_sim/load_layout", srv));
    return srv.response;
  }
  pldm::Teleport::Response teleport(double x, double y)
  {
    pldm::Teleport srv;
    srv.request.pose = pose(x, y);
    EXPECT_TRUE(ros::service::call("/point_maze_sim/teleport", srv));
    return srv.response;
  }
  pldm::SetGoal::Response setGoal(double x, double y)
  {
    pldm::SetGoal srv;
    srv.request.goal = pose(x, y);
    EXPECT_TRUE(ros::service::call("/pldm_controller/set_goal", srv));
    return srv.response;
  }

  ros::NodeHandle nh_;
  ros::Subscriber odom_sub_, obs_sub_, accel_sub_, status_sub_, layout_sub_, applied_sub_;
  ros::Publisher accel_pub_;
  std::vector<double> applied_y_;
  std::mutex m_;
  std::vector<nav_msgs::Odometry> odom_;
  sensor_msgs::Image obs_;
  int obs_count_ = 0, accel_count_ = 0;
  double max_abs_accel_ = 0.0;
  pldm::ControllerStatus status_;
  bool has_status_ = false;
  std::string layout_;
};

TEST_F(MazeTest, SimulatorTopicsAndServices)
{
  ASSERT_TRUE(waitFor([&] {
    std::lock_guard<std::mutex> lock(m_);
    return obs_count_ > 2 && !layout_.empty();
  }, 10.0));
  {
    std::lock_guard<std::mutex> lock(m_);
    EXPECT_EQ(obs_.encoding, "rgb8");
    EXPECT_EQ(obs_.width, 64u);
    EXPECT_EQ(obs_.height, 64u);
    EXPECT_EQ(layout_, kEasyLayout) << "launched with eval_40 #4";
  }
  // Bad layouts are refused with the reason, and the layout stays.
  auto r = loadLayout("OOOO/####/####/OOOO");
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("connected"), std::string::npos) << r.message;
  EXPECT_EQ(r.layout, kEasyLayout);
  r = loadLayout("", "eval_40", 40);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("out of range"), std::string::npos) << r.message;
  r = loadLayout("", "no_such_set", 0);
  EXPECT_FALSE(r.success);
  // By index and by string.
  r = loadLayout("", "eval_40", 0);
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_EQ(r.layout, "#O##/OOOO/OO#O/OO#O");
  EXPECT_TRUE(waitFor([&] {
    std::lock_guard<std::mutex> lock(m_);
    return layout_ == "#O##/OOOO/OO#O/OO#O";
  }, 5.0)) << "~layout follows";
  r = loadLayout(kEasyLayout);
  ASSERT_TRUE(r.success) << r.message;

  // Teleport: a wall cell and NaN are refused; a free cell is taken.
  EXPECT_FALSE(teleport(3.0, 2.0).success) << "cell (2, 1) is a wall";
  EXPECT_FALSE(teleport(NAN, 2.0).success);
  ASSERT_TRUE(teleport(kStart.x(), kStart.y()).success);
  EXPECT_TRUE(waitFor([&] { return (position() - kStart).norm() < 1e-6; }, 5.0));

  // Render at a pose: the goal frame differs from the current one; a pose in a wall is refused.
  pldm::RenderObservation ro;
  ro.request.pose = pose(kGoal.x(), kGoal.y());
  ASSERT_TRUE(ros::service::call("/point_maze_sim/render_observation", ro));
  ASSERT_TRUE(ro.response.success) << ro.response.message;
  EXPECT_EQ(ro.response.observation.encoding, "rgb8");
  ro.request.pose = pose(3.0, 2.0);
  ASSERT_TRUE(ros::service::call("/point_maze_sim/render_observation", ro));
  EXPECT_FALSE(ro.response.success);

  // With no commands the watchdog holds the agent at the start (the goals below are not reached by drifting).
  ros::WallDuration(1.5).sleep();
  EXPECT_LT((position() - kStart).norm(), 1e-3);

  // cmd_accel (the controller is idle): a non-finite command is ignored, an over-large one clipped to [-1, 1].
  geometry_msgs::Accel a;
  a.linear.x = NAN;
  for (int i = 0; i < 5; ++i, ros::WallDuration(0.1).sleep())
    accel_pub_.publish(a);
  EXPECT_LT((position() - kStart).norm(), 1e-3) << "a NaN command moved the agent";
  a.linear.x = 0.0;
  a.linear.y = 5.0;  // +y along the open corridor of row 1
  const size_t before = appliedCount();
  for (int i = 0; i < 5; ++i, ros::WallDuration(0.1).sleep())
    accel_pub_.publish(a);
  EXPECT_TRUE(waitFor([&] { return maxAppliedY(before) > 0.0; }, 2.0)) << "the command was not applied";
  EXPECT_DOUBLE_EQ(maxAppliedY(before), 1.0) << "clipped to the control bound";
  EXPECT_GT(position().y(), kStart.y());
}

TEST_F(MazeTest, ReachesEasyGoalsOnAHeldOutLayout)
{
  ASSERT_TRUE(loadLayout(kEasyLayout).success);
  std_srvs::Trigger clear;
  ASSERT_TRUE(ros::service::call("/pldm_controller/clear_goal", clear));
  ASSERT_TRUE(teleport(kStart.x(), kStart.y()).success);
  ASSERT_TRUE(waitFor([&] { return (position() - kStart).norm() < 1e-6; }, 5.0));

  // Bad goals are refused with the reason; the controller stays idle.
  auto g = setGoal(NAN, 4.0);
  EXPECT_FALSE(g.success);
  g = setGoal(0.7, 4.0);
  EXPECT_FALSE(g.success);
  EXPECT_NE(g.message.find("outside"), std::string::npos) << g.message;
  g = setGoal(3.0, 2.0);
  EXPECT_FALSE(g.success) << "a goal in a wall cannot be rendered";
  EXPECT_NE(g.message.find("wall"), std::string::npos) << g.message;
  EXPECT_EQ(lastStatus().mode_name, "idle");

  // Three goals 2-3 cells away along straight corridors of the layout (map = cell (i, j) at (i + 1, j + 1)). Within
  // the maze protocol's 200-step budget a model of the fixture's recipe reached each of them in 17-27 steps in
  // pldm_eval, and here 3/3 and 2/3 in two runs (12-71 steps); the same recipe stopped after 1 training step
  // reached none, here or in pldm_eval (closest approaches 1.8-3.0 m), so this test fails without planning.
  struct Trial
  {
    Eigen::Vector2d start, goal;
  };
  const std::vector<Trial> trials = {{{5.0, 4.0}, {5.0, 2.0}}, {{3.0, 3.0}, {5.0, 3.0}}, {{2.0, 3.0}, {5.0, 3.0}}};
  int reached = 0;
  for (const auto& t : trials)
  {
    ASSERT_TRUE(ros::service::call("/pldm_controller/clear_goal", clear));
    ASSERT_TRUE(teleport(t.start.x(), t.start.y()).success);
    ASSERT_TRUE(waitFor([&] { return (position() - t.start).norm() < 1e-6; }, 5.0));
    const size_t first = odomCount();
    g = setGoal(t.goal.x(), t.goal.y());
    ASSERT_TRUE(g.success) << g.message;
    double best = 1e9;
    int steps = 0;
    bool ok = false;
    waitFor([&] {
      std::lock_guard<std::mutex> lock(m_);
      for (size_t i = first; i < odom_.size() && i - first <= 200; ++i)
      {
        const Eigen::Vector2d p(odom_[i].pose.pose.position.x, odom_[i].pose.pose.position.y);
        best = std::min(best, (p - t.goal).norm());
        steps = static_cast<int>(i - first);
        if ((p - t.goal).norm() < kSuccess)
          return ok = true;
      }
      return odom_.size() - first > 200;  // the protocol's 200 agent steps
    }, 60.0);
    reached += ok;
    const auto st = lastStatus();
    EXPECT_EQ(st.mode_name, "goal");
    EXPECT_TRUE(st.last_error.empty()) << st.last_error;
    EXPECT_GT(st.replan_ms, 0.0);
    ROS_INFO("maze goal (%.1f, %.1f) -> (%.1f, %.1f): %s after %d agent steps, closest %.2f m, re-plan %.1f ms",
             t.start.x(), t.start.y(), t.goal.x(), t.goal.y(), ok ? "reached" : "NOT reached", steps, best,
             st.replan_ms);
    std::printf("maze goal (%.1f, %.1f) -> (%.1f, %.1f): %s after %d agent steps, closest %.2f m\n", t.start.x(),
                t.start.y(), t.goal.x(), t.goal.y(), ok ? "reached" : "NOT reached", steps, best);
  }
  // At least 2 of 3: the ROS loop is asynchronous (re-plan latency under load shifts which commands apply), so one
  // miss is tolerated; a model that does not plan reaches none.
  EXPECT_GE(reached, 2) << reached << " of 3 goals reached";
  std::lock_guard<std::mutex> lock(m_);
  EXPECT_GT(accel_count_, 10);
  EXPECT_LE(max_abs_accel_, 1.0) << "commands are actuator controls in [-1, 1]";
}

}  // namespace

int main(int argc, char** argv)
{
  return pldm_ros_test::runRosTests(argc, argv, "test_maze_controller", 2);
}
