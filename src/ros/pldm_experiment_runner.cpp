// pldm_experiment_runner: runs a Two-Rooms goal-reaching experiment through the ROS interfaces, the way a user
// would: trains a model through the world_model_trainer action if no checkpoint exists, loads it into
// pldm_controller, then for each of N seeded episodes teleports two_rooms_sim to the start, calls set_goal, and
// scores the episode from the simulator's ground truth (odom) with the core's EpisodeTracker. Writes the same
// JSON report as pldm_eval (and its trajectory PNG through pldm_plot), then shuts down.
//
// An episode ends when the robot is within ~success_distance (px) of the goal, or after ~max_steps simulator
// steps (odom messages); unlike pldm_eval, which always runs the full budget, so min/final distances may differ.

#include "experiment_runner_util.h"

#include "pldm/eval/episode_tracker.h"
#include "pldm/envs/two_rooms/eval.h"
#include "pldm/envs/two_rooms/sim.h"

#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <pldm/ControllerStatus.h>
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
class ExperimentRunner
{
public:
  explicit ExperimentRunner(ros::NodeHandle& nh, ros::NodeHandle& pnh)
    : nh_(nh), training_(checkpointSourceFromParams(pnh))
  {
    pnh.param("episodes", cfg_.episodes, 10);
    pnh.param<std::string>("level", cfg_.level, "easy");
    pnh.param("max_steps", cfg_.max_steps, 50);
    pnh.param("easy_span_steps", cfg_.easy_span_steps, cfg_.easy_span_steps);
    int seed = 42;
    pnh.param("seed", seed, seed);
    cfg_.seed = static_cast<uint64_t>(std::max(0, seed));
    pnh.param("success_distance", cfg_.success_distance, cfg_.success_distance);
    pnh.param("record_paths", cfg_.record_paths, cfg_.record_paths);
    pnh.param<std::string>("report", report_, "experiment_report.json");
    pnh.param("plot", plot_, true);
    pnh.param("metres_per_pixel", frame_.metres_per_pixel, 0.1);
    pnh.param<std::string>("controller", controller_, "/pldm_controller");
    pnh.param<std::string>("sim", sim_, "/two_rooms_sim");
    if (cfg_.episodes < 1 || cfg_.max_steps < 1 || (cfg_.level != "easy" && cfg_.level != "medium"))
      throw std::invalid_argument("episodes and max_steps must be positive and level easy or medium");
    frame_.validate();
    odom_sub_ = nh.subscribe("odom", 50, &ExperimentRunner::onOdom, this);
    status_sub_ = nh.subscribe(controller_ + "/status", 50, &ExperimentRunner::onStatus, this);
    path_sub_ = nh.subscribe(controller_ + "/planned_path", 5, &ExperimentRunner::onPath, this);
  }

  int run()
  {
    const std::string ckpt = ensureCheckpoint(training_, kLogName, kWaitS);
    if (ckpt.empty())
      return 1;
    nlohmann::json summary;
    if (!loadIntoController(controller_, ckpt, kLogName, kWaitS, &summary))
      return 1;
    frame_.geometry = pldm::env::TwoRoomsGeometry::fromJson(summary.at("environment").at("geometry"));

    pldm::Rng rng(cfg_.seed);
    std::vector<pldm::eval::EpisodeRecord> records;
    std::vector<double> seconds;
    for (int e = 0; e < cfg_.episodes && ros::ok(); ++e)
    {
      const auto spec = pldm::env::sampleEpisode(frame_.geometry, cfg_.level, rng, cfg_.easy_span_steps);
      const auto t0 = std::chrono::steady_clock::now();
      const auto rec = runEpisode(e, spec);
      seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      ROS_INFO("runner: episode %d/%d: %s (min distance %.2f px, %d steps)", e + 1, cfg_.episodes,
               rec.success ? "success" : "failure", rec.min_distance, rec.steps_to_success);
      records.push_back(rec);
    }
    std::vector<double> latencies;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      latencies = replan_ms_;
    }
    const auto r = pldm::eval::summarizeEpisodes(records, latencies, seconds, 1);
    writeReport(r, ckpt, summary);
    ROS_INFO("runner: success %.1f %% (%d/%d); report %s", 100.0 * r.success_rate, r.successes, r.episodes,
             report_.c_str());
    return 0;
  }

private:
  pldm::eval::EpisodeRecord runEpisode(int index, const pldm::env::EpisodeSpec& spec)
  {
    std_srvs::Trigger clear;
    waitAndCall(controller_ + "/clear_goal", clear, kLogName, kWaitS);
    pldm::Teleport tp;
    tp.request.pose = toPose(spec.start);
    if (!waitAndCall(sim_ + "/teleport", tp, kLogName, kWaitS) || !tp.response.success)
      ROS_ERROR("runner: teleport failed: %s", tp.response.message.c_str());
    waitForPosition(spec.start);
    pldm::eval::EpisodeTracker tracker({spec.start.x(), spec.start.y()}, {spec.goal.x(), spec.goal.y()},
                                       cfg_.success_distance, index < cfg_.record_paths);
    tracker.observe(0, {spec.start.x(), spec.start.y()});
    {
      std::lock_guard<std::mutex> lock(mutex_);
      planned_.clear();
    }
    pldm::SetGoal sg;
    sg.request.goal = toPose(spec.goal);
    if (!waitAndCall(controller_ + "/set_goal", sg, kLogName, kWaitS) || !sg.response.success)
      ROS_ERROR("runner: set_goal failed: %s", sg.response.message.c_str());
    {
      // Steps count from the accepted goal on, so the time the goal takes to render is not charged.
      std::lock_guard<std::mutex> lock(mutex_);
      positions_.clear();
      recording_ = true;
    }
    int step = 0;
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(10.0 + cfg_.max_steps * 2.0);
    while (ros::ok() && step < cfg_.max_steps && !tracker.success() && ros::WallTime::now() < deadline)
    {
      std::vector<Eigen::Vector2d> fresh;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        fresh.swap(positions_);
      }
      for (const auto& p : fresh)
        if (step < cfg_.max_steps && !tracker.success())
          tracker.observe(++step, {p.x(), p.y()});
      ros::WallDuration(0.005).sleep();
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      recording_ = false;
      if (!planned_.empty())
        tracker.setPlannedPath(planned_);
    }
    waitAndCall(controller_ + "/clear_goal", clear, kLogName, kWaitS);
    return tracker.record();
  }

  void waitForPosition(const Eigen::Vector2d& px)
  {
    const bool arrived = pollUntil(
        [&] {
          std::lock_guard<std::mutex> lock(mutex_);
          return (last_px_ - px).norm() < 1e-3;
        },
        5.0);
    if (!arrived)
      ROS_WARN("runner: the simulator did not report the start position within 5 s");
  }

  geometry_msgs::PoseStamped toPose(const Eigen::Vector2d& px) const
  {
    geometry_msgs::PoseStamped p;
    p.header.frame_id = "map";
    p.header.stamp = ros::Time::now();
    const Eigen::Vector2d m = frame_.toMap(px);
    p.pose.position.x = m.x();
    p.pose.position.y = m.y();
    p.pose.orientation.w = 1.0;
    return p;
  }

  void onOdom(const nav_msgs::Odometry& o)
  {
    const Eigen::Vector2d px = frame_.toPixel({o.pose.pose.position.x, o.pose.pose.position.y});
    std::lock_guard<std::mutex> lock(mutex_);
    last_px_ = px;
    if (recording_)
      positions_.push_back(px);
  }

  void onStatus(const pldm::ControllerStatus& s)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    // One latency per re-plan: the status repeats the last one until the next re-plan.
    if (recording_ && s.mode == pldm::ControllerStatus::MODE_GOAL && s.replan_ms > 0.0 && s.steps != last_status_step_)
      replan_ms_.push_back(s.replan_ms);
    last_status_step_ = s.steps;
  }

  void onPath(const nav_msgs::Path& path)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!recording_ || !planned_.empty())
      return;  // the first plan of the episode only, as pldm_eval records
    for (const auto& ps : path.poses)
    {
      const Eigen::Vector2d px = frame_.toPixel({ps.pose.position.x, ps.pose.position.y});
      planned_.push_back({static_cast<float>(px.x()), static_cast<float>(px.y())});
    }
  }

  void writeReport(const pldm::eval::EvalReport& r, const std::string& ckpt, const nlohmann::json& summary)
  {
    nlohmann::json run = r.toJson();
    run["checkpoint"] = ckpt;
    run["training_step"] = summary.value("step", 0);
    nlohmann::json report = {{"success_rate", r.success_rate},
                             {"success_rate_stderr", 0.0},
                             {"success_rates", {r.success_rate}},
                             {"seeds", 1},
                             {"episodes", r.episodes},
                             {"mean_steps_to_success", r.mean_steps_to_success},
                             {"replan_ms_median", r.replanMsMedian()},
                             {"replan_ms_p95", r.replanMsP95()},
                             {"threads", r.threads},
                             {"eval_seed", cfg_.seed},
                             {"config", {{"eval", cfg_.toJson()}, {"model", summary}}},
                             {"runner", "pldm_experiment_runner (ROS: two_rooms_sim + pldm_controller)"},
                             {"metres_per_pixel", frame_.metres_per_pixel},
                             {"geometry", frame_.geometry.toJson()},
                             {"runs", {run}}};
    const auto parent = fs::path(report_).parent_path();
    if (!parent.empty())
      fs::create_directories(parent);
    std::ofstream(report_ + ".tmp") << report.dump(1) << "\n";
    fs::rename(report_ + ".tmp", report_);
    if (plot_)
    {
      const std::string png = fs::path(report_).replace_extension(".png").string();
      const std::string cmd = fmt::format("rosrun pldm pldm_plot eval '{}' --out '{}'", report_, png);
      if (std::system(cmd.c_str()) != 0)
        ROS_WARN("runner: `%s` failed (the report is written)", cmd.c_str());
    }
  }

  ros::NodeHandle nh_;
  // The name this runner logs as, and how long it waits for a service or the trainer action.
  static constexpr const char* kLogName = "runner";
  static constexpr double kWaitS = 30.0;
  CheckpointSource training_;
  std::string report_, controller_, sim_;
  bool plot_ = true;
  pldm::eval::EvalConfig cfg_;
  pldm::env::TwoRoomsFrame frame_;
  ros::Subscriber odom_sub_, status_sub_, path_sub_;
  std::mutex mutex_;
  Eigen::Vector2d last_px_{-1.0, -1.0};
  std::vector<Eigen::Vector2d> positions_;
  std::vector<std::array<float, 2>> planned_;
  std::vector<double> replan_ms_;
  int64_t last_status_step_ = -1;
  bool recording_ = false;
};

}  // namespace pldm_ros

int main(int argc, char** argv)
{
  return pldm_ros::runExperiment<pldm_ros::ExperimentRunner>(argc, argv, "pldm_experiment_runner");
}
