// pldm_maze_experiment_runner: runs a Diverse-PointMaze goal-reaching experiment through the ROS interfaces: trains a
// model through the world_model_trainer action if no checkpoint exists, loads it into pldm_controller, then for each
// of N trials on held-out layouts loads the layout into point_maze_sim, teleports the agent to the start, calls
// set_goal, and scores the trial from the simulator's odometry (ground truth). Writes one run of pldm_eval's report
// (eval::EvalReport's JSON, so `pldm_plot maze` draws it), and its PNG, then shuts down.
//
// Trials: the first ~episodes of ~trials (a trial config or trials JSON; default the 80 held-out trials of
// config/point_maze/eval/heldout_40.yaml), or, with ~layout set (a layout string, or SET:INDEX such as eval_40:4),
// ~episodes trials generated on that layout alone (start and goal as the held-out protocol draws them). A trial ends
// when the agent comes within the success distance (0.5 m) of the goal, or after ~max_steps agent steps (odom
// messages; the protocol's 200).

#include "experiment_runner_util.h"

#include "pldm/envs/point_maze/trials.h"
#include "pldm/envs/point_maze/sim.h"
#include "pldm/envs/point_maze/tasks.h"
#include "pldm/eval/report.h"

#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <pldm/ControllerStatus.h>
#include <pldm/LoadLayout.h>
#include <pldm/SetGoal.h>
#include <pldm/Teleport.h>
#include <ros/ros.h>
#include <std_srvs/Trigger.h>

#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>

namespace fs = std::filesystem;

namespace pldm_ros
{
class MazeExperimentRunner
{
public:
  MazeExperimentRunner(ros::NodeHandle& nh, ros::NodeHandle& pnh) : training_(checkpointSourceFromParams(pnh))
  {
    pnh.param<std::string>("trials", trials_, "");
    pnh.param<std::string>("layout", layout_, "");
    pnh.param<std::string>("layouts_dir", layouts_dir_, "");
    pnh.param<std::string>("train_layouts", train_layouts_, "train_5");
    pnh.param("episodes", episodes_, 10);
    pnh.param("max_steps", max_steps_, 200);
    pnh.param("seed", seed_, 0);
    pnh.param("success_distance", success_distance_, 0.5);
    pnh.param<std::string>("report", report_, "maze_report.json");
    pnh.param("plot", plot_, true);
    pnh.param<std::string>("controller", controller_, "/pldm_controller");
    pnh.param<std::string>("sim", sim_, "/point_maze_sim");
    if (episodes_ < 1 || max_steps_ < 1 || seed_ < 0 || !(success_distance_ > 0.0))
      throw std::invalid_argument("episodes and max_steps must be positive, seed >= 0 and success_distance > 0");
    trials_list_ = makeTrials();  // throws with the reason (bad layout, missing trial file)
    odom_sub_ = nh.subscribe("odom", 100, &MazeExperimentRunner::onOdom, this);
    status_sub_ = nh.subscribe(controller_ + "/status", 50, &MazeExperimentRunner::onStatus, this);
  }

  int run()
  {
    const std::string ckpt = ensureCheckpoint(training_, kLogName, kWaitS);
    if (ckpt.empty())
      return 1;
    nlohmann::json summary;
    if (!loadIntoController(controller_, ckpt, kLogName, kWaitS, &summary))
      return 1;
    if (summary.value("env", "") != "point_maze")
    {
      ROS_ERROR("maze runner: %s is a %s checkpoint, not point_maze", ckpt.c_str(), summary.value("env", "?").c_str());
      return 1;
    }
    const auto t_start = std::chrono::steady_clock::now();
    pldm::eval::EvalReport report;
    report.env = "point_maze";
    report.method = "pldm";
    report.threads = 1;
    for (size_t k = 0; k < trials_list_.size() && ros::ok(); ++k)
    {
      report.records.push_back(runTrial(trials_list_[k]));
      const auto& r = report.records.back();
      ROS_INFO("maze runner: trial %zu/%zu on %s: %s (min distance %.2f m, %d steps)", k + 1, trials_list_.size(),
               pldm::env::MazeLayout::parse(r.info.at("layout").get<std::string>()).compact().c_str(), r.success ? "success" : "failure",
               r.min_distance, r.success ? r.steps_to_success : static_cast<int>(r.path.size()) - 1);
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      report.replan_ms = replan_ms_;
    }
    report.single_env_replan_ms = report.replan_ms;  // one robot: every re-plan is a single-environment one
    report.replan_ms_per_env = report.replan_ms;
    report.tally();
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    writeReport(report, ckpt, summary);
    ROS_INFO("maze runner: success %.1f %% (%d/%d); report %s", 100.0 * report.success_rate, report.successes,
             report.episodes, report_.c_str());
    return 0;
  }

private:
  std::vector<pldm::env::MazeTrial> makeTrials()
  {
    if (layout_.empty())
    {
      if (trials_.empty())
        throw std::invalid_argument("neither ~trials nor ~layout is set");
      auto set = pldm::env::loadTrialSet(trials_, seed_);
      trial_source_ = set.source;
      if (static_cast<int>(set.trials.size()) > episodes_)
        set.trials.resize(static_cast<size_t>(episodes_));
      return set.trials;
    }
    // SET:INDEX names a shipped layout; anything else is a layout string.
    pldm::env::MazeLayout layout = [&] {
      const auto colon = layout_.find(':');
      if (colon != std::string::npos)
        return pldm::env::shippedLayout(layouts_dir_, layout_.substr(0, colon), std::stoi(layout_.substr(colon + 1)));
      return pldm::env::MazeLayout::parse(layout_);
    }();
    const auto train = pldm::env::loadLayoutFile((fs::path(layouts_dir_) / (train_layouts_ + ".yaml")).string());
    pldm::env::TrialGeneratorConfig tc;
    tc.trials_per_layout = episodes_;
    pldm::Rng rng(static_cast<uint64_t>(seed_));
    trial_source_ = "layout " + layout.compact();
    return pldm::env::generateTrials({layout}, train, tc, "layout", rng);
  }

  pldm::eval::EpisodeRecord runTrial(const pldm::env::MazeTrial& trial)
  {
    pldm::eval::EpisodeRecord rec = pldm::eval::recordOf(pldm::envs::mazeTask(trial));
    std_srvs::Trigger clear;
    waitAndCall(controller_ + "/clear_goal", clear, kLogName, kWaitS);
    pldm::LoadLayout ll;
    ll.request.layout = trial.layout;
    if (!waitAndCall(sim_ + "/load_layout", ll, kLogName, kWaitS) || !ll.response.success)
      ROS_ERROR("maze runner: load_layout failed: %s", ll.response.message.c_str());
    const Eigen::Vector2d start = pldm::env::mazeQposToMap(trial.start), goal = pldm::env::mazeQposToMap(trial.goal);
    pldm::Teleport tp;
    tp.request.pose = toPose(start);
    if (!waitAndCall(sim_ + "/teleport", tp, kLogName, kWaitS) || !tp.response.success)
      ROS_ERROR("maze runner: teleport failed: %s", tp.response.message.c_str());
    waitForPosition(start);
    pldm::SetGoal sg;
    sg.request.goal = toPose(goal);
    if (!waitAndCall(controller_ + "/set_goal", sg, kLogName, kWaitS) || !sg.response.success)
      ROS_ERROR("maze runner: set_goal failed: %s", sg.response.message.c_str());
    {
      // Steps count from the accepted goal on, so the time the goal takes to render is not charged.
      std::lock_guard<std::mutex> lock(mutex_);
      positions_.clear();
      recording_ = true;
    }
    auto observe = [&](const Eigen::Vector2d& p, int step) {
      const double d = (p - goal).norm();
      rec.min_distance = rec.path.empty() ? d : std::min(rec.min_distance, d);
      rec.final_distance = d;
      rec.path.push_back({static_cast<float>(p.x() - pldm::env::kBodyOffset),
                          static_cast<float>(p.y() - pldm::env::kBodyOffset)});  // qpos, as pldm_eval
      if (step > 0 && d < success_distance_ && !rec.success)
      {
        rec.success = true;
        rec.steps_to_success = step;
      }
    };
    observe(start, 0);
    int step = 0;
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(20.0 + max_steps_ * 1.0);
    while (ros::ok() && step < max_steps_ && !rec.success && ros::WallTime::now() < deadline)
    {
      std::vector<Eigen::Vector2d> fresh;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        fresh.swap(positions_);
      }
      for (const auto& p : fresh)
        if (step < max_steps_ && !rec.success)
          observe(p, ++step);
      ros::WallDuration(0.005).sleep();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      recording_ = false;
    }
    waitAndCall(controller_ + "/clear_goal", clear, kLogName, kWaitS);
    return rec;
  }

  void waitForPosition(const Eigen::Vector2d& p)
  {
    const bool arrived = pollUntil(
        [&] {
          std::lock_guard<std::mutex> lock(mutex_);
          return (last_position_ - p).norm() < 1e-6;
        },
        5.0);
    if (!arrived)
      ROS_WARN("maze runner: the simulator did not report the start position within 5 s");
  }

  static geometry_msgs::PoseStamped toPose(const Eigen::Vector2d& m)
  {
    geometry_msgs::PoseStamped p;
    p.header.frame_id = "map";
    p.header.stamp = ros::Time::now();
    p.pose.position.x = m.x();
    p.pose.position.y = m.y();
    p.pose.orientation.w = 1.0;
    return p;
  }

  void onOdom(const nav_msgs::Odometry& o)
  {
    const Eigen::Vector2d p(o.pose.pose.position.x, o.pose.pose.position.y);
    std::lock_guard<std::mutex> lock(mutex_);
    last_position_ = p;
    if (recording_)
      positions_.push_back(p);
  }

  void onStatus(const pldm::ControllerStatus& s)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    // One latency per re-plan: the status repeats the last one between re-plans, so count changes of step.
    if (recording_ && s.mode == pldm::ControllerStatus::MODE_GOAL && s.replan_ms > 0.0 && s.replan_ms != last_replan_)
      replan_ms_.push_back(s.replan_ms);
    last_replan_ = s.replan_ms;
  }

  void writeReport(const pldm::eval::EvalReport& r, const std::string& ckpt, const nlohmann::json& summary)
  {
    nlohmann::json report = r.toJson();
    report["checkpoint"] = ckpt;
    report["training_step"] = summary.value("step", 0);
    report["model"] = summary.value("model", nlohmann::json::object());
    report["trials_source"] = trial_source_;
    report["trials_mode"] = layout_.empty() ? "file" : "layout";
    report["trials_seed"] = seed_;
    report["config"] = {{"eval", {{"episodes", episodes_}, {"max_steps", max_steps_}, {"layout", layout_},
                                  {"success_distance", success_distance_}}},
                        {"model", summary}};
    report["runner"] = "pldm_maze_experiment_runner (ROS: point_maze_sim + pldm_controller)";
    const auto parent = fs::path(report_).parent_path();
    if (!parent.empty())
      fs::create_directories(parent);
    std::ofstream(report_ + ".tmp") << report.dump(1) << "\n";
    fs::rename(report_ + ".tmp", report_);
    if (plot_)
    {
      const std::string png = fs::path(report_).replace_extension(".png").string();
      const std::string cmd = fmt::format("rosrun pldm pldm_plot maze '{}' --out '{}'", report_, png);
      if (std::system(cmd.c_str()) != 0)
        ROS_WARN("maze runner: `%s` failed (the report is written)", cmd.c_str());
    }
  }

  // The name this runner logs as, and how long it waits for a service or the trainer action.
  static constexpr const char* kLogName = "maze runner";
  static constexpr double kWaitS = 60.0;
  CheckpointSource training_;
  std::string trials_, layout_, layouts_dir_, train_layouts_, report_, controller_, sim_, trial_source_;
  int episodes_ = 10, max_steps_ = 200, seed_ = 0;
  double success_distance_ = 0.5;
  bool plot_ = true;
  std::vector<pldm::env::MazeTrial> trials_list_;
  ros::Subscriber odom_sub_, status_sub_;
  std::mutex mutex_;
  Eigen::Vector2d last_position_{-100.0, -100.0};
  std::vector<Eigen::Vector2d> positions_;
  std::vector<double> replan_ms_;
  double last_replan_ = -1.0;
  bool recording_ = false;
};

}  // namespace pldm_ros

int main(int argc, char** argv)
{
  return pldm_ros::runExperiment<pldm_ros::MazeExperimentRunner>(argc, argv, "pldm_maze_experiment_runner");
}
