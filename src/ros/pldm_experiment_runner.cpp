// pldm_experiment_runner: runs a goal-reaching experiment through the ROS interfaces, the way a user would, on the
// environment the checkpoint was trained on (Two-Rooms, PointMaze or any registered one): trains a model through the
// world_model_trainer action if no checkpoint exists, loads it into pldm_controller, then runs the environment's
// evaluation tasks one by one: loads the task's layout into the simulator if it carries one, teleports the robot to
// the start, calls set_goal, and scores the episode from the simulator's ground truth (odom) with the core's
// EpisodeTracker. Writes pldm_eval's report (and its PNG through pldm_plot), then shuts down.
//
// Avoid tasks (the chase, `eval.task: chase`) are run with the chaser node (~chaser, default /chaser): per episode
// the chaser is held, the robot and the chaser are placed at the task's starts, the controller is given
// set_avoid_target on the chaser's pose topic, and the chaser is released at the task's target_speed. The chaser
// steps once per simulator step and stamps its pose with the odometry it answers, so each step is scored as the core
// scores it: the robot's position and the chaser's after that step. A chase runs its full max_steps. With
// ~controller empty no controller is used: the robot stands still (the Zero floor).
//
// The tasks are those pldm_eval runs (envs::registry()): the `eval:` section of ~eval_config, each private parameter
// other than the runner's own overriding the eval key of its name. An episode ends when the robot is within the
// tasks' success distance of the goal, or after the section's max_steps simulator steps (odom messages); pldm_eval
// runs the full budget unless stop_on_success, so min/final distances may differ.

#include "experiment_runner_util.h"

#include "pldm/builtins.h"
#include "pldm/env/task_suite.h"
#include "pldm/envs/registry.h"
#include "pldm/eval/episode_tracker.h"
#include "pldm/eval/report.h"
#include "pldm/plan/mpc_env.h"
#include "pldm/train/checkpoint.h"

#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <pldm/ControllerStatus.h>
#include <pldm/LoadLayout.h>
#include <pldm/SetAvoidTarget.h>
#include <pldm/SetGoal.h>
#include <pldm/SetSpeed.h>
#include <pldm/Teleport.h>
#include <ros/ros.h>
#include <std_srvs/Trigger.h>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <utility>

namespace fs = std::filesystem;

namespace pldm_ros
{
namespace
{
/// The runner's own private parameters besides the checkpoint's; every other one is an eval key.
std::set<std::string> runnerParams()
{
  std::set<std::string> names = kCheckpointParams;
  names.insert({"report", "plot", "controller", "sim", "chaser", "metres_per_pixel"});
  return names;
}

/// What the checkpoint's environment makes of the eval section.
struct Experiment
{
  pldm::train::CheckpointMeta meta;
  std::unique_ptr<pldm::env::TaskSuite> tasks;
  pldm::env::EvalProtocol protocol;
  nlohmann::json resolved = nlohmann::json::object();  ///< every eval key and the tasks' provenance
  std::shared_ptr<const pldm::plan::MpcEnv> io;        ///< env units <-> map metres
  int episodes = 0;                                    ///< all tasks, or the protocol's first max_episodes
  bool avoid = false;                                  ///< the tasks keep away from a moving target (the chase)
};

/// The layout a task is run on, if it names one (the simulator loads it before the task starts).
std::optional<std::string> layoutOf(const pldm::env::Task& task)
{
  const auto it = task.info.find("layout");
  if (it == task.info.end() || !it->is_string())
    return std::nullopt;
  return it->get<std::string>();
}

geometry_msgs::PoseStamped mapPose(const Eigen::Vector2d& m)
{
  geometry_msgs::PoseStamped p;
  p.header.frame_id = "map";
  p.header.stamp = ros::Time::now();
  p.pose.position.x = m.x();
  p.pose.position.y = m.y();
  p.pose.orientation.w = 1.0;
  return p;
}

Eigen::Vector2d vec(const std::array<double, 2>& a) { return {a[0], a[1]}; }

/// A node's name without its leading slash, for the report.
std::string bareName(const std::string& node) { return node.substr(node.find_first_not_of('/')); }
}  // namespace

class ExperimentRunner
{
public:
  ExperimentRunner(ros::NodeHandle& nh, ros::NodeHandle& pnh)
    : pnh_(pnh), training_(checkpointSourceFromParams(pnh)), eval_(evalSectionFromParams(pnh, runnerParams()))
  {
    pnh.param<std::string>("report", report_, "experiment_report.json");
    pnh.param("plot", plot_, true);
    pnh.param<std::string>("controller", controller_, "/pldm_controller");
    pnh.param<std::string>("sim", sim_, "");
    pnh.param<std::string>("chaser", chaser_, "/chaser");
    odom_sub_ = nh.subscribe("odom", 100, &ExperimentRunner::onOdom, this);
    chaser_sub_ = nh.subscribe(chaser_ + "/pose", 100, &ExperimentRunner::onChaser, this);
    if (!controller_.empty())
    {
      status_sub_ = nh.subscribe(controller_ + "/status", 50, &ExperimentRunner::onStatus, this);
      path_sub_ = nh.subscribe(controller_ + "/planned_path", 5, &ExperimentRunner::onPath, this);
    }
  }

  int run()
  {
    const std::string ckpt = ensureCheckpoint(training_, kLogName, kWaitS);
    if (ckpt.empty())
      return 1;
    nlohmann::json summary = nlohmann::json::object();  // the model's, once loaded into the controller
    if (!controller_.empty() && !loadIntoController(controller_, ckpt, kLogName, kWaitS, &summary))
      return 1;
    const Experiment ex = setUp(ckpt);
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<pldm::eval::EpisodeRecord> records;
    std::vector<double> seconds;
    for (int k = 0; k < ex.episodes && ros::ok(); ++k)
    {
      const auto t_episode = std::chrono::steady_clock::now();
      records.push_back(runEpisode(ex, k));
      seconds.push_back(secondsSince(t_episode));
    }
    const auto report = summarize(ex, std::move(records), seconds, secondsSince(t0));
    writeReport(reportJson(ex, report, ckpt, summary), plotCommand(ex));
    ROS_INFO("%s: %s %.1f %% (%d/%d); report %s", kLogName, ex.avoid ? "escaped" : "success", 100.0 * report.success_rate, report.successes,
             report.episodes, report_.c_str());
    return 0;
  }

private:
  /// The checkpoint's environment's tasks, protocol and conventions, as pldm_eval builds them.
  Experiment setUp(const std::string& ckpt)
  {
    Experiment ex;
    ex.meta = pldm::train::readCheckpointMeta(ckpt);
    const auto& environment = pldm::envs::registry().at(ex.meta.env);
    if (sim_.empty())
      sim_ = "/" + ex.meta.env + "_sim";  // the simulator node's conventional name
    try
    {
      ex.tasks = environment.tasks(eval_.root.child("eval"), eval_.base_dir, ex.meta.config, ex.protocol, ex.resolved);
      eval_.root.checkNoUnknownKeys();
    }
    catch (const pldm::ConfigError& e)
    {
      throw pldm::ConfigError(fmt::format("{} is a {} checkpoint: {}", ckpt, ex.meta.env, e.what()));
    }
    ex.io = environment.io(ex.meta.config, ex.meta.normalizer, units());
    const int all = ex.tasks->numTasks();
    ex.episodes = ex.protocol.max_episodes > 0 ? std::min(all, ex.protocol.max_episodes) : all;
    ex.avoid = ex.tasks->objective() == pldm::env::Objective::kAvoid;
    const std::string agent = controller_.empty() ? "no controller" : controller_;
    ROS_INFO("%s: %d %s %s episodes of at most %d steps through %s and %s%s", kLogName, ex.episodes,
             ex.meta.env.c_str(), ex.avoid ? "chase" : "goal", ex.protocol.max_steps, sim_.c_str(), agent.c_str(),
             ex.avoid ? (" with " + chaser_).c_str() : "");
    return ex;
  }

  /// The map scale: ~metres_per_pixel, else the simulator's (positions must convert as the simulator's do).
  pldm::plan::MpcUnits units() const
  {
    pldm::plan::MpcUnits u;
    if (!pnh_.getParam("metres_per_pixel", u.metres_per_pixel))
      ros::param::get(sim_ + "/metres_per_pixel", u.metres_per_pixel);
    return u;
  }

  pldm::eval::EpisodeRecord runEpisode(const Experiment& ex, int k)
  {
    const pldm::env::Task& task = ex.tasks->task(k);
    placeRobot(ex, task);
    pldm::eval::EpisodeTracker tracker(task.start, task.goal, ex.tasks->successDistance(),
                                       k < ex.protocol.record_paths, ex.tasks->objective());
    observeStart(*ex.tasks, task, tracker);
    if (ex.avoid)
      startChase(ex, task);
    else
      startGoal(ex, task);
    const int steps = followEpisode(ex, tracker);
    pldm::eval::EpisodeRecord rec = finishEpisode(ex, task, tracker);
    const std::string group = task.group.empty() ? "" : " (" + task.group + ")";
    const std::string outcome = !ex.avoid            ? (rec.success ? "success" : "failure")
                                : rec.success        ? "escaped"
                                                     : fmt::format("caught at step {}", rec.steps_to_failure);
    ROS_INFO("%s: episode %d/%d%s: %s (min distance %.2f, %d steps)", kLogName, k + 1, ex.episodes, group.c_str(),
             outcome.c_str(), rec.min_distance, steps);
    return rec;
  }

  /// Idle controller (and a held chaser), the task's layout in the simulator, the robot at the start (and the
  /// chaser at the target's).
  void placeRobot(const Experiment& ex, const pldm::env::Task& task)
  {
    clearController();
    if (ex.avoid)
      setChaserSpeed(0.0);
    if (const auto layout = layoutOf(task))
    {
      pldm::LoadLayout ll;
      ll.request.layout = *layout;
      if (!waitAndCall(sim_ + "/load_layout", ll, kLogName, kWaitS) || !ll.response.success)
        ROS_ERROR("%s: load_layout failed: %s", kLogName, ll.response.message.c_str());
    }
    const Eigen::Vector2d start = ex.io->envToMap(vec(task.start));
    pldm::Teleport tp;
    tp.request.pose = mapPose(start);
    if (!waitAndCall(sim_ + "/teleport", tp, kLogName, kWaitS) || !tp.response.success)
      ROS_ERROR("%s: teleport failed: %s", kLogName, tp.response.message.c_str());
    waitForPosition(start);
    if (ex.avoid)
      placeChaser(ex.io->envToMap(vec(task.goal)));
  }

  void clearController()
  {
    std_srvs::Trigger clear;
    if (!controller_.empty())
      waitAndCall(controller_ + "/clear_goal", clear, kLogName, kWaitS);
  }

  void setChaserSpeed(double speed)
  {
    pldm::SetSpeed ss;
    ss.request.speed = speed;
    if (!waitAndCall(chaser_ + "/set_speed", ss, kLogName, kWaitS) || !ss.response.success)
      throw std::runtime_error(fmt::format("{}/set_speed {} failed: {}", chaser_, speed, ss.response.message));
  }

  /// The chaser, held still, at map position `xy`.
  void placeChaser(const Eigen::Vector2d& xy)
  {
    pldm::Teleport tp;
    tp.request.pose = mapPose(xy);
    if (!waitAndCall(chaser_ + "/reset", tp, kLogName, kWaitS) || !tp.response.success)
      throw std::runtime_error(fmt::format("{}/reset failed: {}", chaser_, tp.response.message));
    waitUntilAt(last_chaser_, xy, chaser_);
  }

  /// The start is the episode's first position; the tracker would also score it, which a suite that counts
  /// success only after a step (the maze) does not allow, so a start already within the goal is left out there.
  static void observeStart(const pldm::env::TaskSuite& suite, const pldm::env::Task& task,
                           pldm::eval::EpisodeTracker& tracker)
  {
    const double d = (vec(task.start) - vec(task.goal)).norm();
    if (suite.objective() == pldm::env::Objective::kAvoid)
      tracker.observe(0, task.start, task.goal);  // the target starts at `goal`
    else if (suite.successAtStart() || d >= suite.successDistance())
      tracker.observe(0, task.start);
  }

  void startGoal(const Experiment& ex, const pldm::env::Task& task)
  {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      planned_.clear();
    }
    pldm::SetGoal sg;
    sg.request.goal = mapPose(ex.io->envToMap(vec(task.goal)));
    if (!waitAndCall(controller_ + "/set_goal", sg, kLogName, kWaitS) || !sg.response.success)
      ROS_ERROR("%s: set_goal failed: %s", kLogName, sg.response.message.c_str());
    // Steps count from the accepted goal on, so the time the goal takes to render is not charged.
    std::lock_guard<std::mutex> lock(mutex_);
    positions_.clear();
    recording_ = true;
  }

  /// The controller keeps away from the chaser's pose topic; steps count from the chaser's release on.
  void startChase(const Experiment& ex, const pldm::env::Task& task)
  {
    const auto speed = task.info.find("target_speed");
    if (speed == task.info.end() || !speed->is_number())
      throw std::runtime_error("the avoid task gives no target_speed for the chaser");
    {
      std::lock_guard<std::mutex> lock(mutex_);
      planned_.clear();
      chaser_at_.clear();
    }
    if (!controller_.empty())
    {
      pldm::SetAvoidTarget sa;
      sa.request.target = mapPose(ex.io->envToMap(vec(task.goal)));
      sa.request.target_topic = chaser_ + "/pose";
      if (!waitAndCall(controller_ + "/set_avoid_target", sa, kLogName, kWaitS) || !sa.response.success)
        ROS_ERROR("%s: set_avoid_target failed: %s", kLogName, sa.response.message.c_str());
    }
    {
      // Recording first: a step taken before the release is scored with the chaser where it stands.
      std::lock_guard<std::mutex> lock(mutex_);
      positions_.clear();
      recording_ = true;
    }
    setChaserSpeed(speed->get<double>());
  }

  /// The chaser's position after the simulator step stamped `stamp` (it answers every step; the latest if its
  /// answer does not come within a second).
  Eigen::Vector2d chaserAfter(const ros::Time& stamp)
  {
    Eigen::Vector2d at;
    const bool paired = pollUntil(
        [&] {
          std::lock_guard<std::mutex> lock(mutex_);
          const auto it = chaser_at_.find(stamp);
          at = it != chaser_at_.end() ? it->second : last_chaser_;
          return it != chaser_at_.end();
        },
        1.0);
    if (!paired)
      ROS_WARN_THROTTLE(5.0, "%s: %s did not answer a simulator step; scored with its last pose", kLogName,
                        chaser_.c_str());
    return at;
  }

  /// Scores odometry until success (goal tasks), max_steps or a stalled simulator; returns the steps observed.
  int followEpisode(const Experiment& ex, pldm::eval::EpisodeTracker& tracker)
  {
    const int max_steps = ex.protocol.max_steps;
    int step = 0;
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(20.0 + max_steps * 2.0);
    while (ros::ok() && step < max_steps && !tracker.decided() && ros::WallTime::now() < deadline)
    {
      std::vector<std::pair<ros::Time, Eigen::Vector2d>> fresh;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        fresh.swap(positions_);
      }
      for (const auto& [stamp, m] : fresh)
        if (step < max_steps && !tracker.decided())
        {
          const Eigen::Vector2d p = ex.io->mapToEnv(m);
          if (ex.avoid)
          {
            const Eigen::Vector2d c = ex.io->mapToEnv(chaserAfter(stamp));
            tracker.observe(++step, {p.x(), p.y()}, {c.x(), c.y()});
          }
          else
            tracker.observe(++step, {p.x(), p.y()});
        }
      ros::WallDuration(0.005).sleep();
    }
    return step;
  }

  /// Stops recording, keeps the first plan of the episode (if the controller published one) and idles the controller.
  pldm::eval::EpisodeRecord finishEpisode(const Experiment& ex, const pldm::env::Task& task,
                                          pldm::eval::EpisodeTracker& tracker)
  {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      recording_ = false;
      if (!planned_.empty())
      {
        std::vector<std::array<float, 2>> path;
        for (const auto& m : planned_)
        {
          const Eigen::Vector2d p = ex.io->mapToEnv(m);
          path.push_back({static_cast<float>(p.x()), static_cast<float>(p.y())});
        }
        tracker.setPlannedPath(path);
      }
    }
    clearController();
    if (ex.avoid)
      setChaserSpeed(0.0);
    curves_.push_back(tracker.distances());
    pldm::eval::EpisodeRecord rec = tracker.record();
    rec.group = task.group;
    rec.info = task.info;
    return rec;
  }

  void waitForPosition(const Eigen::Vector2d& map_xy) { waitUntilAt(last_map_, map_xy, sim_); }

  /// Waits up to 5 s for `last` (a position the callbacks keep, read under the lock) to be map position `xy`;
  /// warns, naming `node`, if it does not get there.
  void waitUntilAt(const Eigen::Vector2d& last, const Eigen::Vector2d& xy, const std::string& node)
  {
    const bool there = pollUntil(
        [&] {
          std::lock_guard<std::mutex> lock(mutex_);
          return (last - xy).norm() < 1e-4;
        },
        5.0);
    if (!there)
      ROS_WARN("%s: %s did not report the start position within 5 s", kLogName, node.c_str());
  }

  pldm::eval::EvalReport summarize(const Experiment& ex, std::vector<pldm::eval::EpisodeRecord> records,
                                   const std::vector<double>& episode_seconds, double seconds)
  {
    std::vector<double> latencies;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      latencies = replan_ms_;
    }
    auto r = pldm::eval::summarizeEpisodes(std::move(records), latencies, episode_seconds, 1);
    r.env = ex.tasks->env();
    r.method = controller_.empty() ? "zero" : ex.meta.method;  // no controller: the robot stands still
    r.objective = ex.tasks->objective();
    r.mean_distance_by_step = pldm::eval::meanDistanceByStep(curves_);
    r.seconds = seconds;
    // One robot: every re-plan is a single-environment one.
    r.replan_ms_per_env = r.replan_ms;
    r.single_env_replan_ms = r.replan_ms;
    return r;
  }

  /// The run at the top level (as the single-run tools write it) and as pldm_eval's one-seed aggregate (`runs`),
  /// with the tasks' provenance, the environment's conventions (e.g. metres_per_pixel) and the model.
  nlohmann::json reportJson(const Experiment& ex, const pldm::eval::EvalReport& r, const std::string& ckpt,
                            const nlohmann::json& summary) const
  {
    nlohmann::json run = r.toJson();
    run["checkpoint"] = ckpt;
    run["training_step"] = summary.value("step", 0);
    nlohmann::json report = run;
    for (auto it = ex.resolved.begin(); it != ex.resolved.end(); ++it)
      if (it.key() != "eval")
        report[it.key()] = it.value();
    const nlohmann::json conventions = ex.io->summary();
    for (auto it = conventions.begin(); it != conventions.end(); ++it)
      if (!report.contains(it.key()))
        report[it.key()] = it.value();
    report["model"] = summary.value("model", nlohmann::json::object());
    report["config"] = {{"eval", ex.resolved.value("eval", nlohmann::json::object())}, {"model", summary}};
    const std::string agent = controller_.empty() ? "no controller" : bareName(controller_);
    report["runner"] = fmt::format("pldm_experiment_runner (ROS: {} + {}{})", bareName(sim_), agent,
                                   ex.avoid ? " + " + bareName(chaser_) : "");
    report["success_rate_stderr"] = 0.0;
    report["success_rates"] = nlohmann::json::array({r.success_rate});
    report["seeds"] = 1;
    report["runs"] = nlohmann::json::array({run});
    return report;
  }

  /// Tasks on layouts of their own are drawn over them (`pldm_plot maze`); the others over the fixed map.
  static std::string plotCommand(const Experiment& ex)
  {
    for (int k = 0; k < ex.episodes; ++k)
      if (layoutOf(ex.tasks->task(k)))
        return "maze";
    return "eval";
  }

  void writeReport(const nlohmann::json& report, const std::string& plot_command) const
  {
    const auto parent = fs::path(report_).parent_path();
    if (!parent.empty())
      fs::create_directories(parent);
    std::ofstream(report_ + ".tmp") << report.dump(1) << "\n";
    fs::rename(report_ + ".tmp", report_);
    if (!plot_)
      return;
    const std::string png = fs::path(report_).replace_extension(".png").string();
    const std::string cmd = fmt::format("rosrun pldm pldm_plot {} '{}' --out '{}'", plot_command, report_, png);
    if (std::system(cmd.c_str()) != 0)
      ROS_WARN("%s: `%s` failed (the report is written)", kLogName, cmd.c_str());
  }

  static double secondsSince(std::chrono::steady_clock::time_point t0)
  {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  void onOdom(const nav_msgs::Odometry& o)
  {
    const Eigen::Vector2d m(o.pose.pose.position.x, o.pose.pose.position.y);
    std::lock_guard<std::mutex> lock(mutex_);
    last_map_ = m;
    if (recording_)
      positions_.emplace_back(o.header.stamp, m);
  }

  void onChaser(const geometry_msgs::PoseStamped& p)
  {
    const Eigen::Vector2d m(p.pose.position.x, p.pose.position.y);
    std::lock_guard<std::mutex> lock(mutex_);
    last_chaser_ = m;
    chaser_at_[p.header.stamp] = m;
    if (chaser_at_.size() > 1000)  // an episode reads each within a second of its step
      chaser_at_.erase(chaser_at_.begin());
  }

  void onStatus(const pldm::ControllerStatus& s)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    // One latency per re-plan: the status repeats the last one until the next re-plan (every tick or every
    // replan_every ticks), so count changes.
    const bool planning = s.mode == pldm::ControllerStatus::MODE_GOAL || s.mode == pldm::ControllerStatus::MODE_AVOID;
    if (recording_ && planning && s.replan_ms > 0.0 && s.replan_ms != last_replan_)
      replan_ms_.push_back(s.replan_ms);
    last_replan_ = s.replan_ms;
  }

  void onPath(const nav_msgs::Path& path)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!recording_ || !planned_.empty())
      return;  // the first plan of the episode only, as pldm_eval records
    for (const auto& ps : path.poses)
      planned_.emplace_back(ps.pose.position.x, ps.pose.position.y);
  }

  // The name this runner logs as, and how long it waits for a service or the trainer action.
  static constexpr const char* kLogName = "runner";
  static constexpr double kWaitS = 60.0;
  ros::NodeHandle pnh_;
  CheckpointSource training_;
  EvalSection eval_;
  std::string report_, controller_, sim_, chaser_;
  bool plot_ = true;
  ros::Subscriber odom_sub_, chaser_sub_, status_sub_, path_sub_;
  std::vector<std::vector<double>> curves_;  // each episode's distance after each step
  // Filled by the callbacks (map frame), read by run().
  std::mutex mutex_;
  Eigen::Vector2d last_map_{-1e9, -1e9}, last_chaser_{-1e9, -1e9};
  std::vector<std::pair<ros::Time, Eigen::Vector2d>> positions_;  // odometry: the step's stamp, the position
  std::map<ros::Time, Eigen::Vector2d> chaser_at_;               // the chaser's answer to each step
  std::vector<Eigen::Vector2d> planned_;
  std::vector<double> replan_ms_;
  double last_replan_ = -1.0;
  bool recording_ = false;
};

}  // namespace pldm_ros

int main(int argc, char** argv)
{
  pldm::registerBuiltins();
  return pldm_ros::runExperiment<pldm_ros::ExperimentRunner>(argc, argv, "pldm_experiment_runner");
}
