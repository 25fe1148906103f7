// pldm_controller_soak: a long-running load on a live two_rooms_sim + pldm_controller (test/ros/controller_soak.launch,
// run by `scripts/soak.sh controller [seconds]`). It repeats a 30 s cycle for ~duration seconds:
//   0-15 s   a seeded goal in the room the robot is not in, through ~set_goal;
//   15-25 s  avoidance of a moving target through ~set_avoid_target with a target_topic flooded at ~flood_rate
//            (the robot's own position of a second ago);
//   25-30 s  a flood of foreign images on `observation` at ~flood_rate (a second publisher);
// and swaps the checkpoint through ~load_checkpoint every ~swap_every seconds, alternating between ~checkpoints.
// It measures the controller's tick rate (status messages per 10 s window), the longest gap between two ticks,
// the re-plan time the status reports, and the controller's resident memory (VmRSS, sampled each second), and
// writes them to ~report as JSON. The run passes when every swap and every call succeeded, no tick gap exceeded
// ~max_tick_gap seconds, and the resident memory grew by at most ~max_rss_growth_mib between the end of the first
// cycle and the end of the run.

#include "test_util.h"

#include "pldm/common/rng.h"
#include "pldm/envs/two_rooms/sim.h"
#include "pldm/eval/report.h"

#include <nlohmann/json.hpp>
#include <nav_msgs/Odometry.h>
#include <pldm/ControllerStatus.h>
#include <pldm/LoadCheckpoint.h>
#include <pldm/SetAvoidTarget.h>
#include <pldm/SetGoal.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <dirent.h>
#include <map>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

namespace
{
using pldm::eval::percentile;
using pldm_ros_test::pose;

struct Options
{
  double duration_s = 600.0, swap_every_s = 10.0, flood_rate_hz = 200.0, max_tick_gap_s = 1.0;
  double max_rss_growth_mib = 32.0, metres_per_pixel = 0.1;
  int seed = 0;
  std::vector<std::string> checkpoints;
  std::string report;
};

Options readOptions()
{
  ros::NodeHandle pnh("~");
  Options o;
  pnh.param("duration", o.duration_s, o.duration_s);
  pnh.param("swap_every", o.swap_every_s, o.swap_every_s);
  pnh.param("flood_rate", o.flood_rate_hz, o.flood_rate_hz);
  pnh.param("max_tick_gap", o.max_tick_gap_s, o.max_tick_gap_s);
  pnh.param("max_rss_growth_mib", o.max_rss_growth_mib, o.max_rss_growth_mib);
  pnh.param("metres_per_pixel", o.metres_per_pixel, o.metres_per_pixel);
  pnh.param("seed", o.seed, o.seed);
  pnh.param("report", o.report, std::string("controller_soak.json"));
  std::string list;
  pnh.param("checkpoints", list, std::string());
  std::stringstream ss(list);
  for (std::string c; std::getline(ss, c, ',');)
    if (!c.empty())
      o.checkpoints.push_back(c);
  return o;
}

/// The pid of the process whose command line holds `__name:=<node>` (the node roslaunch started), or -1.
int findNodePid(const std::string& node)
{
  const std::string needle = "__name:=" + node;
  DIR* proc = opendir("/proc");
  int found = -1;
  for (dirent* e; proc && (e = readdir(proc)) != nullptr && found < 0;)
  {
    const std::string name = e->d_name;
    if (name.empty() || !std::all_of(name.begin(), name.end(), ::isdigit))
      continue;
    std::ifstream f("/proc/" + name + "/cmdline");
    std::string cmd((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    std::replace(cmd.begin(), cmd.end(), '\0', ' ');
    if (cmd.find(needle + " ") != std::string::npos)  // cmdline's arguments end in NUL, now a space
      found = std::stoi(name);
  }
  if (proc)
    closedir(proc);
  return found;
}

/// VmRSS of `pid` in MiB (NaN when the process is gone).
double rssMib(int pid)
{
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("VmRSS:", 0) == 0)
      return std::stod(line.substr(6)) / 1024.0;
  return std::nan("");
}

class Soak
{
public:
  explicit Soak(Options o) : o_(std::move(o)), rng_(static_cast<uint64_t>(o_.seed)) {}

  int run()
  {
    if (!connect())
      return finish(false, "the controller or its services did not come up");
    pid_ = findNodePid("pldm_controller");
    const ros::WallTime start = ros::WallTime::now();
    double next_swap = o_.swap_every_s, next_rss = 0.0;
    int phase = -1;
    ros::WallRate loop(o_.flood_rate_hz);
    while (ros::ok())
    {
      const double t = (ros::WallTime::now() - start).toSec();
      if (t >= o_.duration_s)
        break;
      const double in_cycle = std::fmod(t, 30.0);
      const int now_phase = in_cycle < 15.0 ? 0 : in_cycle < 25.0 ? 1 : 2;
      if (now_phase != phase)
        enterPhase(phase = now_phase, t);
      flood(phase, t);
      if (t >= next_swap)
      {
        swap();
        next_swap += o_.swap_every_s;
      }
      if (t >= next_rss)
      {
        rss_.push_back({t, rssMib(pid_)});
        next_rss += 1.0;
      }
      loop.sleep();
    }
    rss_.push_back({(ros::WallTime::now() - start).toSec(), rssMib(pid_)});
    return finish(true, "");
  }

private:
  bool connect()
  {
    status_sub_ = nh_.subscribe("/pldm_controller/status", 1000, &Soak::onStatus, this);
    odom_sub_ = nh_.subscribe("odom", 10, &Soak::onOdom, this);
    target_pub_ = nh_.advertise<geometry_msgs::PoseStamped>("/soak_avoid_target", 1);
    for (const char* s : {"/pldm_controller/set_goal", "/pldm_controller/set_avoid_target",
                          "/pldm_controller/load_checkpoint"})
      if (!ros::service::waitForService(s, ros::Duration(60)))
        return false;
    return pldm_ros_test::waitFor(
        [&] {
          std::lock_guard<std::mutex> lock(m_);
          return loaded_;
        },
        60.0);
  }

  void onStatus(const pldm::ControllerStatus& s)
  {
    const double now = ros::WallTime::now().toSec();
    std::lock_guard<std::mutex> lock(m_);
    loaded_ = s.model_loaded;
    if (last_status_ > 0)
      max_gap_ = std::max(max_gap_, now - last_status_);
    last_status_ = now;
    tick_times_.push_back(now);
    if (std::isfinite(s.replan_ms) && s.replan_ms > 0)
      replan_ms_.push_back(s.replan_ms);
    if (!s.last_error.empty())
    {
      ++ticks_with_error_;
      ++errors_[s.last_error.substr(0, 120)];
    }
    if (!s.warning.empty())
      ++ticks_with_warning_;
    if (s.mode == pldm::ControllerStatus::MODE_GOAL && s.goal_reached && !goal_counted_)
    {
      goal_counted_ = true;
      ++goals_reached_;
    }
  }
  void onOdom(const nav_msgs::Odometry& o)
  {
    std::lock_guard<std::mutex> lock(m_);
    robot_ = {o.pose.pose.position.x, o.pose.pose.position.y};
  }

  /// A seeded map-frame point inside the room the robot is not in (pixel draws sequenced one by one).
  Eigen::Vector2d goalAcrossTheWall()
  {
    pldm::env::TwoRoomsFrame frame;
    frame.metres_per_pixel = o_.metres_per_pixel;
    const auto& g = frame.geometry;
    Eigen::Vector2d robot;
    {
      std::lock_guard<std::mutex> lock(m_);
      robot = robot_;
    }
    const bool robot_left = frame.toPixel(robot).x() < g.wall_x;
    const double x_lo = robot_left ? g.wallRight() + 2 : g.borderLow() + 2;
    const double x_hi = robot_left ? g.borderHigh() - 2 : g.wallLeft() - 2;
    const double px = rng_.uniform(x_lo, x_hi);
    const double py = rng_.uniform(g.borderLow() + 2, g.borderHigh() - 2);
    return frame.toMap({px, py});
  }

  void enterPhase(int phase, double t)
  {
    // The second observation publisher exists only during its flood, so the controller's warning must come and go.
    if (phase == 2)
      image_pub_ = nh_.advertise<sensor_msgs::Image>("observation", 1);
    else
      image_pub_.shutdown();
    if (phase == 0)
    {
      const Eigen::Vector2d goal = goalAcrossTheWall();
      pldm::SetGoal srv;
      srv.request.goal = pose(goal.x(), goal.y());
      {
        std::lock_guard<std::mutex> lock(m_);
        goal_counted_ = false;
      }
      ++goals_set_;
      if (!ros::service::call("/pldm_controller/set_goal", srv) || !srv.response.success)
        fail("set_goal at t=" + std::to_string(t) + " s: " + srv.response.message);
    }
    else if (phase == 1)
    {
      pldm::SetAvoidTarget srv;
      {
        std::lock_guard<std::mutex> lock(m_);
        srv.request.target = pose(robot_.x(), robot_.y());  // where the robot is: always free space
        trail_.clear();
      }
      srv.request.target_topic = "/soak_avoid_target";
      ++avoids_set_;
      if (!ros::service::call("/pldm_controller/set_avoid_target", srv) || !srv.response.success)
        fail("set_avoid_target at t=" + std::to_string(t) + " s: " + srv.response.message);
    }
  }

  /// Phase 1 floods the avoid-target topic with a follower: the robot's own position of about a second ago (always
  /// free space); phase 2 floods `observation` with foreign images (blank but well-formed, as a second camera would).
  void flood(int phase, double)
  {
    if (phase == 1)
    {
      Eigen::Vector2d target;
      {
        std::lock_guard<std::mutex> lock(m_);
        trail_.push_back(robot_);
        if (trail_.size() > static_cast<size_t>(o_.flood_rate_hz))
          trail_.pop_front();
        target = trail_.front();
      }
      target_pub_.publish(pose(target.x(), target.y()));
      ++flooded_targets_;
    }
    else if (phase == 2)
    {
      sensor_msgs::Image img;
      img.header.stamp = ros::Time::now();
      img.header.frame_id = "map";
      img.height = img.width = 64;
      img.encoding = "8UC2";
      img.step = 2 * img.width;
      img.data.assign(img.step * img.height, 0);
      image_pub_.publish(img);
      ++flooded_images_;
    }
  }

  void swap()
  {
    if (o_.checkpoints.empty())
      return;
    pldm::LoadCheckpoint srv;
    srv.request.path = o_.checkpoints[swaps_ % o_.checkpoints.size()];
    const ros::WallTime t0 = ros::WallTime::now();
    const bool ok = ros::service::call("/pldm_controller/load_checkpoint", srv) && srv.response.success;
    swap_ms_.push_back((ros::WallTime::now() - t0).toSec() * 1e3);
    ++swaps_;
    if (!ok)
      fail("load_checkpoint " + srv.request.path + ": " + srv.response.message);
  }

  void fail(const std::string& why)
  {
    ROS_ERROR_STREAM("soak: " << why);
    failures_.push_back(why);
  }

  /// Tick rates over consecutive 10 s windows of the status stream.
  std::vector<double> windowRates() const
  {
    std::vector<double> rates;
    if (tick_times_.empty())
      return rates;
    const double t0 = tick_times_.front();
    size_t i = 0;
    for (double w = t0; w + 10.0 <= tick_times_.back(); w += 10.0)
    {
      size_t n = 0;
      for (; i < tick_times_.size() && tick_times_[i] < w + 10.0; ++i)
        ++n;
      rates.push_back(n / 10.0);
    }
    return rates;
  }

  int finish(bool ran, const std::string& why)
  {
    std::lock_guard<std::mutex> lock(m_);
    nlohmann::json r;
    if (!ran)
      failures_.push_back(why);
    const auto rates = windowRates();
    // Growth is measured from the end of the first cycle (the caching allocator and both checkpoints warm by then).
    double rss_warm = std::nan(""), rss_end = rss_.empty() ? std::nan("") : rss_.back().second, rss_max = 0;
    for (const auto& [t, mib] : rss_)
    {
      if (std::isnan(rss_warm) && t >= 30.0)
        rss_warm = mib;
      rss_max = std::max(rss_max, mib);
    }
    const double growth = rss_end - rss_warm;
    if (!(max_gap_ <= o_.max_tick_gap_s))
      failures_.push_back("a gap of " + std::to_string(max_gap_) + " s between two control ticks");
    if (std::isnan(growth) || growth > o_.max_rss_growth_mib)
      failures_.push_back("resident memory grew by " + std::to_string(growth) + " MiB");
    r["passed"] = failures_.empty();
    r["failures"] = failures_;
    r["duration_s"] = o_.duration_s;
    r["ticks"] = tick_times_.size();
    r["tick_rate_hz_mean"] = tick_times_.size() > 1 ? (tick_times_.size() - 1) / (tick_times_.back() - tick_times_.front()) : 0.0;
    r["tick_rate_hz_min_10s_window"] = rates.empty() ? 0.0 : *std::min_element(rates.begin(), rates.end());
    r["tick_gap_s_max"] = max_gap_;
    r["ticks_with_error"] = ticks_with_error_;
    r["ticks_with_warning"] = ticks_with_warning_;
    r["tick_errors"] = errors_;  // why ticks did not control, by message (the foreign images among them)
    r["replan_ms_per_call_median"] = percentile(replan_ms_, 0.5);
    r["replan_ms_per_call_p95"] = percentile(replan_ms_, 0.95);
    r["replan_ms_per_call_max"] = percentile(replan_ms_, 1.0);
    r["checkpoint_swaps"] = swaps_;
    r["checkpoint_swap_ms_median"] = percentile(swap_ms_, 0.5);
    r["checkpoint_swap_ms_max"] = percentile(swap_ms_, 1.0);
    r["goals_set"] = goals_set_;
    r["goals_reached"] = goals_reached_;
    r["avoid_targets_set"] = avoids_set_;
    r["flooded_target_poses"] = flooded_targets_;
    r["flooded_images"] = flooded_images_;
    r["rss_mib_start"] = rss_.empty() ? std::nan("") : rss_.front().second;
    r["rss_mib_after_first_cycle"] = rss_warm;
    r["rss_mib_end"] = rss_end;
    r["rss_mib_max"] = rss_max;
    r["rss_growth_mib"] = growth;
    r["rss_growth_mib_bound"] = o_.max_rss_growth_mib;
    r["controller_pid"] = pid_;
    std::ofstream(o_.report) << r.dump(2) << "\n";
    ROS_INFO_STREAM("soak report (" << o_.report << "):\n" << r.dump(2));
    return failures_.empty() ? 0 : 1;
  }

  Options o_;
  pldm::Rng rng_;
  ros::NodeHandle nh_;
  ros::Subscriber status_sub_, odom_sub_;
  ros::Publisher target_pub_, image_pub_;
  std::mutex m_;
  bool loaded_ = false, goal_counted_ = false;
  Eigen::Vector2d robot_ = Eigen::Vector2d::Zero();
  std::deque<Eigen::Vector2d> trail_;  // the robot's recent positions: the follower target
  std::map<std::string, size_t> errors_;
  double last_status_ = 0, max_gap_ = 0;
  std::vector<double> tick_times_, replan_ms_, swap_ms_;
  std::vector<std::pair<double, double>> rss_;
  std::vector<std::string> failures_;
  int pid_ = -1;
  size_t swaps_ = 0, goals_set_ = 0, goals_reached_ = 0, avoids_set_ = 0, flooded_targets_ = 0, flooded_images_ = 0;
  size_t ticks_with_error_ = 0, ticks_with_warning_ = 0;
};

}  // namespace

int main(int argc, char** argv)
{
  ros::init(argc, argv, "pldm_controller_soak");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  const int rc = Soak(readOptions()).run();
  spinner.stop();
  ros::shutdown();
  return rc;
}
