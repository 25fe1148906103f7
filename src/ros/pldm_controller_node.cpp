// pldm_controller: latent-MPPI model-predictive control as a ROS node. A thin adapter over
// pldm::control::MpcController (model, planner, goal, thread-safe checkpoint swap; include/pldm/control/mpc_controller.h).
//
// Runs Two-Rooms and Diverse PointMaze checkpoints alike: what differs (observation encoding, units, the command)
// comes from the checkpoint's pldm::plan::MpcEnv, so this node has no environment branches.
//
// Subscribes observation (sensor_msgs/Image: 8UC2 for Two-Rooms, rgb8 for the maze) and odom (nav_msgs/Odometry:
// the velocity, for models with proprio inputs, i.e. the maze). Publishes the command while a goal or avoid target
// is active, then one zero command: cmd_vel (geometry_msgs/Twist, m/s) for Two-Rooms, cmd_accel (geometry_msgs/Accel,
// actuator controls in [-1, 1]) for the maze; ~status (pldm/ControllerStatus, every tick), ~planned_path
// (nav_msgs/Path, the nominal plan through the probe) and ~rollouts (visualization_msgs/MarkerArray, sampled
// rollouts through the probe; only with ~visualize). Services: ~set_goal, ~set_avoid_target, ~clear_goal,
// ~load_checkpoint. The controller's knobs are ROS parameters named as the rows of pldm::control::MpcSettings::params();
// its live rows are also the dynamic_reconfigure fields (cfg/Controller.cfg), mapped by name.
//
// Threads: the control timer has its own callback queue and thread, so a slow service (a checkpoint load, a
// render request) never delays a control tick; services and subscriptions run on a 2-thread spinner.

#include "conversions.h"

#include "pldm/builtins.h"
#include "pldm/control/mpc_controller.h"
#include "pldm/runtime/torch_runtime.h"

#include <dynamic_reconfigure/config_tools.h>
#include <dynamic_reconfigure/server.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <geometry_msgs/Accel.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/Twist.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Float64MultiArray.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <pldm/ControllerConfig.h>
#include <pldm/ControllerStatus.h>
#include <pldm/LoadCheckpoint.h>
#include <pldm/RenderObservation.h>
#include <pldm/SetAvoidTarget.h>
#include <pldm/SetGoal.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_srvs/Trigger.h>
#include <visualization_msgs/MarkerArray.h>

#include <fmt/format.h>

#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>
#include <type_traits>
#include <variant>

namespace pldm_ros
{
namespace
{
using pldm::ParamKind;
using pldm::ParamValue;
using pldm::control::MpcSettings;
using Reconfig = pldm::ControllerConfig;

/// ROS parameter `name` of the kind of `def` (absent: `def`).
ParamValue readParam(const ros::NodeHandle& pnh, const std::string& name, ParamKind kind, const ParamValue& def)
{
  switch (kind)
  {
    case ParamKind::kInt:
    {
      int v = static_cast<int>(std::get<int64_t>(def));
      pnh.param<int>(name, v, v);
      return static_cast<int64_t>(v);
    }
    case ParamKind::kDouble:
      return pnh.param<double>(name, std::get<double>(def));
    case ParamKind::kBool:
      return pnh.param<bool>(name, std::get<bool>(def));
    case ParamKind::kString:
      return pnh.param<std::string>(name, std::get<std::string>(def));
  }
  return def;
}

/// Every knob of the table from the ROS parameter of its name; throws std::invalid_argument naming a bad one. A
/// parameter that is given is an override: it applies over a checkpoint's recommended planner.
MpcSettings readSettings(const ros::NodeHandle& pnh)
{
  MpcSettings s;
  const auto& table = MpcSettings::params();
  for (const auto& p : table.all())
  {
    table.set(s, p.name, readParam(pnh, p.name, p.kind, p.get(s)));
    if (pnh.hasParam(p.name))
      s.overrides.insert(p.name);
  }
  return s;
}

/// The live knobs of `s` as a reconfigure config (its fields are those knobs, by name).
Reconfig toReconfig(const MpcSettings& s)
{
  dynamic_reconfigure::Config msg;
  for (const auto& p : MpcSettings::params().all())
    if (p.live)
      std::visit(
          [&](const auto& v) {
            if constexpr (std::is_same_v<std::decay_t<decltype(v)>, int64_t>)
              dynamic_reconfigure::ConfigTools::appendParameter(msg, p.name, static_cast<int>(v));
            else
              dynamic_reconfigure::ConfigTools::appendParameter(msg, p.name, v);
          },
          p.get(s));
  Reconfig c = Reconfig::__getDefault__();
  c.__fromMessage__(msg);
  return c;
}

/// A reconfigure field's value as a knob value, by the field's type.
ParamValue toParamValue(const std::string& type, const boost::any& v)
{
  if (type == "int")
    return static_cast<int64_t>(boost::any_cast<int>(v));
  if (type == "double")
    return boost::any_cast<double>(v);
  if (type == "bool")
    return boost::any_cast<bool>(v);
  return boost::any_cast<std::string>(v);
}

/// Sets every field of `c` on `s` by name; throws naming a bad value (or a field the table lacks).
void fromReconfig(const Reconfig& c, MpcSettings& s)
{
  const auto& table = MpcSettings::params();
  for (const auto& d : Reconfig::__getParamDescriptions__())
  {
    boost::any v;
    d->getValue(c, v);
    table.set(s, d->name, toParamValue(d->type, v));
  }
}

/// The knobs whose values differ between `a` and `b`.
std::vector<std::string> changedKnobs(const MpcSettings& a, const MpcSettings& b)
{
  std::vector<std::string> out;
  for (const auto& p : MpcSettings::params().all())
    if (p.get(a) != p.get(b))
      out.push_back(p.name);
  return out;
}

/// The knobs that differ between `a` and `b`, for the log ("" if none).
std::string changes(const MpcSettings& a, const MpcSettings& b)
{
  const auto& table = MpcSettings::params();
  const auto ja = table.toJson(a), jb = table.toJson(b);
  std::string out;
  for (const auto& name : changedKnobs(a, b))
    out += fmt::format("{}{} {} -> {}", out.empty() ? "" : ", ", name, ja[name].dump(), jb[name].dump());
  return out;
}

/// The planner settings in force, for the log.
std::string describePlanner(const pldm::plan::MppiConfig& c)
{
  return fmt::format("{} samples, horizon {}, lambda {}, noise {}, warm start {}", c.num_samples, c.max_horizon,
                     c.lambda, c.noise_sigma, c.warm_start);
}
}  // namespace

class ControllerNode
{
public:
  ControllerNode(ros::NodeHandle& nh, ros::NodeHandle& pnh) : nh_(nh), pnh_(pnh)
  {
    MpcSettings s = readSettings(pnh);  // throws naming a bad knob
    pnh.param("metres_per_pixel", s.units.metres_per_pixel, s.units.metres_per_pixel);
    pnh.param("sim_rate", s.units.sim_rate, s.units.sim_rate);
    pnh.param("rate", rate_, 10.0);
    pnh.param("visualize", visualize_, false);
    // Rollouts are decoded only when they are published; visualize alone shows 16.
    if (!visualize_)
      s.visualize_samples = 0;
    else if (!pnh.hasParam("visualize_samples"))
      s.visualize_samples = kDefaultVisualizeSamples;
    pnh.param("stop_when_reached", stop_when_reached_, false);
    pnh.param("observation_timeout", observation_timeout_, 1.0);
    pnh.param("target_timeout", target_timeout_, 1.0);
    pnh.param<std::string>("map_frame", map_frame_, "map");
    pnh.param<std::string>("render_service", render_service_, "/two_rooms_sim/render_observation");
    for (double v : {rate_, observation_timeout_, target_timeout_})
      if (!std::isfinite(v) || v <= 0.0)
        throw std::invalid_argument("rate, observation_timeout and target_timeout must be positive");
    ctrl_ = std::make_unique<pldm::control::MpcController>(s);  // throws with the reason on bad settings

    std::string checkpoint;
    pnh.param<std::string>("checkpoint", checkpoint, "");
    if (!checkpoint.empty())
    {
      const auto r = ctrl_->loadCheckpoint(checkpoint);
      if (r.success)
        logLoaded(r.message);
      else
        ROS_ERROR("pldm_controller: %s (waiting for load_checkpoint)", r.message.c_str());
    }
    else
      ROS_WARN("pldm_controller: no ~checkpoint parameter: waiting for load_checkpoint");

    cmd_pub_ = nh.advertise<geometry_msgs::Twist>("cmd_vel", 2);
    accel_pub_ = nh.advertise<geometry_msgs::Accel>("cmd_accel", 2);
    // ros_control's JointGroupEffortController convention: one value per joint, in the robot's documented order.
    effort_pub_ = nh.advertise<std_msgs::Float64MultiArray>("effort_cmd", 2);
    status_pub_ = pnh.advertise<pldm::ControllerStatus>("status", 10);
    path_pub_ = pnh.advertise<nav_msgs::Path>("planned_path", 2, true);
    marker_pub_ = pnh.advertise<visualization_msgs::MarkerArray>("rollouts", 2);
    obs_sub_ = nh.subscribe("observation", 2, &ControllerNode::onObservation, this);
    odom_sub_ = nh.subscribe("odom", 10, &ControllerNode::onOdom, this);
    // A state environment (the Ant) observes odometry and joint states instead of an image.
    joint_sub_ = nh.subscribe("joint_states", 10, &ControllerNode::onJointState, this);
    goal_srv_ = pnh.advertiseService("set_goal", &ControllerNode::onSetGoal, this);
    avoid_srv_ = pnh.advertiseService("set_avoid_target", &ControllerNode::onSetAvoid, this);
    clear_srv_ = pnh.advertiseService("clear_goal", &ControllerNode::onClear, this);
    load_srv_ = pnh.advertiseService("load_checkpoint", &ControllerNode::onLoad, this);
    render_client_ = nh.serviceClient<pldm::RenderObservation>(render_service_);

    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<Reconfig>>(reconfigure_mutex_, pnh);
    {
      std::lock_guard<boost::recursive_mutex> lock(reconfigure_mutex_);
      reconfigure_->updateConfig(toReconfig(s));
    }
    reconfigure_->setCallback([this](Reconfig& c, uint32_t level) { onReconfigure(c, level); });

    ros::NodeHandle control_nh(nh);
    control_nh.setCallbackQueue(&control_queue_);
    timer_ = control_nh.createTimer(ros::Duration(1.0 / rate_), &ControllerNode::onTimer, this);
    control_spinner_ = std::make_unique<ros::AsyncSpinner>(1, &control_queue_);
    control_spinner_->start();
  }

  ~ControllerNode()
  {
    control_spinner_->stop();
  }

private:
  void onObservation(const sensor_msgs::ImageConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(obs_mutex_);
    // A second publisher interleaves its stamps with the simulator's: say so instead of controlling on either.
    if (last_obs_ && msg->header.stamp < last_obs_->header.stamp)
    {
      backwards_warning_ = fmt::format("observation stamps went backwards ({:.3f} s after {:.3f} s): is a second node "
                                       "publishing on {}?", msg->header.stamp.toSec(),
                                       last_obs_->header.stamp.toSec(), obs_sub_.getTopic());
      backwards_at_ = ros::WallTime::now();
    }
    last_obs_ = msg;
  }

  /// A problem with the observation stream that does not stop control by itself (empty if none): more than one
  /// publisher, or stamps that went backwards in the last 5 s.
  std::string observationWarning()
  {
    if (obs_sub_.getNumPublishers() > 1)
      return fmt::format("{} publishers on {}: observations of two sources are interleaved", obs_sub_.getNumPublishers(),
                         obs_sub_.getTopic());
    std::lock_guard<std::mutex> lock(obs_mutex_);
    if (!backwards_warning_.empty() && (ros::WallTime::now() - backwards_at_).toSec() < 5.0)
      return backwards_warning_;
    return "";
  }

  void onOdom(const nav_msgs::Odometry& msg)
  {
    std::lock_guard<std::mutex> lock(obs_mutex_);
    // The simulator stamps odom and observation of one state alike; keep a few to pair them by stamp.
    velocities_.push_back({msg.header.stamp, {static_cast<float>(msg.twist.twist.linear.x),
                                              static_cast<float>(msg.twist.twist.linear.y)}});
    if (velocities_.size() > 16)
      velocities_.erase(velocities_.begin());
    odoms_.push_back(msg);
    if (odoms_.size() > 16)
      odoms_.erase(odoms_.begin());
  }

  void onJointState(const sensor_msgs::JointStateConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(obs_mutex_);
    last_joints_ = msg;
  }

  /// A state environment's observation: the latest joint states with the odometry of the same stamp (else the
  /// latest), as the environment builds its state from them. Empty, with `why`, when either is missing or stale.
  std::vector<float> robotState(const pldm::plan::MpcEnv& env, std::string* why)
  {
    std::lock_guard<std::mutex> lock(obs_mutex_);
    if (!last_joints_ || odoms_.empty())
    {
      *why = fmt::format("no {} received yet (a {} robot is observed through odom and joint_states)",
                         last_joints_ ? "odom" : "joint_states", env.name());
      return {};
    }
    const double age = (ros::Time::now() - last_joints_->header.stamp).toSec();
    if (age > observation_timeout_)
    {
      *why = fmt::format("the last joint_states are {:.2f} s old (observation_timeout {:.2f} s)", age,
                         observation_timeout_);
      return {};
    }
    const nav_msgs::Odometry* odom = &odoms_.back();
    for (auto it = odoms_.rbegin(); it != odoms_.rend(); ++it)
      if (it->header.stamp == last_joints_->header.stamp)
      {
        odom = &*it;
        break;
      }
    pldm::plan::RobotState r;
    const auto& p = odom->pose.pose;
    r.position = {p.position.x, p.position.y, p.position.z};
    r.orientation = {p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z};
    const auto& t = odom->twist.twist;
    r.linear_velocity_body = {t.linear.x, t.linear.y, t.linear.z};
    r.angular_velocity_body = {t.angular.x, t.angular.y, t.angular.z};
    r.joint_names = last_joints_->name;
    r.joint_positions = last_joints_->position;
    r.joint_velocities = last_joints_->velocity;
    std::vector<float> state;
    *why = env.stateFromRobot(r, &state);
    return why->empty() ? state : std::vector<float>();
  }

  /// The proprio inputs for the observation stamped `stamp`: the velocity of the odom with the same stamp, else
  /// the latest one. Empty (with `why`) if the model needs them and none has arrived.
  std::vector<float> proprioFor(const ros::Time& stamp, int dim, std::string* why)
  {
    if (dim == 0)
      return {};
    std::lock_guard<std::mutex> lock(obs_mutex_);
    if (velocities_.empty())
    {
      *why = "the model needs the velocity and no odom has arrived yet";
      return {};
    }
    for (auto it = velocities_.rbegin(); it != velocities_.rend(); ++it)
      if (it->first == stamp)
        return {it->second[0], it->second[1]};
    return {velocities_.back().second[0], velocities_.back().second[1]};
  }

  void onReconfigure(Reconfig& c, uint32_t)
  {
    const auto before = ctrl_->settings();
    auto s = before;
    pldm::control::MpcResult r;
    try
    {
      fromReconfig(c, s);
      const auto changed = changedKnobs(before, s);  // a reconfigured knob overrides the checkpoint's planner
      s.overrides.insert(changed.begin(), changed.end());
      r = ctrl_->updateSettings(s);
    }
    catch (const std::exception& e)
    {
      r.message = e.what();
    }
    if (!r.success)
    {
      ROS_WARN("pldm_controller: reconfigure rejected: %s", r.message.c_str());
      c = toReconfig(before);  // the server then shows the values in force
      return;
    }
    if (const auto changed = changes(before, s); !changed.empty())
      ROS_INFO("pldm_controller: reconfigured: %s", changed.c_str());
  }

  void onTimer(const ros::TimerEvent&)
  {
    sensor_msgs::ImageConstPtr img;
    {
      std::lock_guard<std::mutex> lock(obs_mutex_);
      img = last_obs_;
    }
    pldm::control::MpcOutput out;
    const auto env = ctrl_->env();
    if (ctrl_->mode() == pldm::control::MpcMode::kIdle || !env)
      out = ctrl_->tick(nullptr, 0);  // idle: fills the status only
    else if (const std::string stale = staleTarget(); !stale.empty())
      out.error = stale;  // no command until the moving target is heard from again
    else if (env->stateObservation())
    {
      std::string why;
      const auto state = robotState(*env, &why);
      if (!why.empty())
        out.error = "bad observation: " + why;
      else
        out = ctrl_->tick(nullptr, 0, state);
    }
    else if (!img)
      out.error = "no observation received yet";
    else if ((ros::Time::now() - img->header.stamp).toSec() > observation_timeout_)
      out.error = fmt::format("the last observation is {:.2f} s old (observation_timeout {:.2f} s)",
                              (ros::Time::now() - img->header.stamp).toSec(), observation_timeout_);
    else
    {
      std::vector<uint8_t> obs;
      std::string why = imageToChannelsFirst(*img, env->channels(), env->imageSize(), &obs);
      const auto proprio = why.empty() ? proprioFor(img->header.stamp, env->proprioDim(), &why) : std::vector<float>();
      if (!why.empty())
        out.error = "bad observation: " + why;
      else
        out = ctrl_->tick(obs.data(), obs.size(), proprio);
    }
    if (!out.error.empty() && ctrl_->mode() != pldm::control::MpcMode::kIdle)
      ROS_WARN_THROTTLE(2.0, "pldm_controller: %s", out.error.c_str());

    if (out.active)
    {
      publishCommand(env->commandKind(), out.command);
      was_active_ = true;
      last_kind_ = env->commandKind();
      last_dim_ = static_cast<size_t>(env->actionDim());
    }
    else if (was_active_)
    {
      publishCommand(last_kind_, std::vector<double>(last_dim_, 0.0));  // one stop command when control ends
      was_active_ = false;
    }
    if (out.goal_reached && !reported_reached_)
    {
      ROS_INFO("pldm_controller: goal reached after %ld steps", static_cast<long>(out.steps));
      reported_reached_ = true;
      if (stop_when_reached_)
        ctrl_->clearGoal();
    }
    const ros::Time now = ros::Time::now();
    if (env && !out.planned_path.empty())
      publishPath(*env, out.planned_path, now);
    if (env && visualize_ && !out.sample_paths.empty())
      publishRollouts(*env, out.sample_paths, now);
    const std::string warning = observationWarning();
    if (!warning.empty())
      ROS_WARN_THROTTLE(5.0, "pldm_controller: %s", warning.c_str());
    publishStatus(out, now, warning);
  }

  /// `command` as MpcEnv::actionToCommand made it; empty = stop.
  void publishCommand(pldm::plan::CommandKind kind, const std::vector<double>& command)
  {
    if (kind == pldm::plan::CommandKind::kEffort)
    {
      std_msgs::Float64MultiArray m;
      m.data = command;
      effort_pub_.publish(m);
      return;
    }
    const double x = command.size() > 0 ? command[0] : 0.0, y = command.size() > 1 ? command[1] : 0.0;
    if (kind == pldm::plan::CommandKind::kAcceleration)
    {
      geometry_msgs::Accel a;
      a.linear.x = x;
      a.linear.y = y;
      accel_pub_.publish(a);
      return;
    }
    geometry_msgs::Twist t;
    t.linear.x = x;
    t.linear.y = y;
    cmd_pub_.publish(t);
  }

  void publishPath(const pldm::plan::MpcEnv& env, const std::vector<std::array<float, 2>>& px,
                   const ros::Time& now)
  {
    nav_msgs::Path path;
    path.header.stamp = now;
    path.header.frame_id = map_frame_;
    for (const auto& p : px)
    {
      geometry_msgs::PoseStamped ps;
      ps.header = path.header;
      const Eigen::Vector2d m = env.envToMap({p[0], p[1]});
      ps.pose.position.x = m.x();
      ps.pose.position.y = m.y();
      ps.pose.orientation.w = 1.0;
      path.poses.push_back(ps);
    }
    path_pub_.publish(path);
  }

  void publishRollouts(const pldm::plan::MpcEnv& env,
                       const std::vector<std::vector<std::array<float, 2>>>& paths, const ros::Time& now)
  {
    visualization_msgs::MarkerArray arr;
    visualization_msgs::Marker clear;
    clear.action = visualization_msgs::Marker::DELETEALL;
    arr.markers.push_back(clear);
    for (size_t i = 0; i < paths.size(); ++i)
    {
      visualization_msgs::Marker m;
      m.header.stamp = now;
      m.header.frame_id = map_frame_;
      m.ns = "rollouts";
      m.id = static_cast<int>(i);
      m.type = visualization_msgs::Marker::LINE_STRIP;
      m.action = visualization_msgs::Marker::ADD;
      m.pose.orientation.w = 1.0;
      m.scale.x = 0.02;
      m.color.r = 0.2f;
      m.color.g = 0.6f;
      m.color.b = 1.0f;
      m.color.a = 0.5f;
      for (const auto& p : paths[i])
      {
        const Eigen::Vector2d q = env.envToMap({p[0], p[1]});
        geometry_msgs::Point pt;
        pt.x = q.x();
        pt.y = q.y();
        m.points.push_back(pt);
      }
      arr.markers.push_back(m);
    }
    marker_pub_.publish(arr);
  }

  void publishStatus(const pldm::control::MpcOutput& out, const ros::Time& now, const std::string& warning)
  {
    pldm::ControllerStatus st;
    st.header.stamp = now;
    st.header.frame_id = map_frame_;
    const auto mode = ctrl_->mode();
    st.mode = mode == pldm::control::MpcMode::kGoal    ? pldm::ControllerStatus::MODE_GOAL
              : mode == pldm::control::MpcMode::kAvoid ? pldm::ControllerStatus::MODE_AVOID
                                                    : pldm::ControllerStatus::MODE_IDLE;
    st.mode_name = pldm::control::toString(mode);
    st.model_loaded = ctrl_->loaded();
    st.checkpoint = ctrl_->checkpointPath();
    st.method = ctrl_->method();
    st.goal_reached = out.goal_reached;
    st.latent_distance = out.latent_distance;
    st.probe_distance = out.probe_distance_m;
    if (out.replanned)
      last_replan_ms_ = out.replan_ms;
    st.replan_ms = last_replan_ms_;
    st.samples = out.samples;
    st.horizon = out.horizon;
    st.steps = out.steps;
    st.last_error = out.error;
    st.warning = warning;
    status_pub_.publish(st);
  }

  /// `pose` in the map frame: as it is when it is there already (or names no frame), else through tf2 (the sim's
  /// odom, or any frame tf can transform into the map).
  std::string toMapFrame(const geometry_msgs::PoseStamped& pose, geometry_msgs::PoseStamped* out) const
  {
    *out = pose;
    const std::string& frame = pose.header.frame_id;
    if (frame.empty() || frame == map_frame_ || frame == "/" + map_frame_)
      return "";
    try
    {
      geometry_msgs::PoseStamped latest = pose;
      latest.header.stamp = ros::Time(0);  // a target is a place, not a moment: the latest transform
      *out = tf_buffer_.transform(latest, map_frame_, ros::Duration(0.5));
      return "";
    }
    catch (const tf2::TransformException& e)
    {
      return fmt::format("the pose is in frame `{}`, which tf cannot transform into `{}`: {}", frame, map_frame_,
                         e.what());
    }
  }

  /// Validates a target pose and gets its observation (from the request's image, or rendered by the simulator).
  std::string targetObservation(const geometry_msgs::PoseStamped& given, const sensor_msgs::Image& image,
                                std::vector<uint8_t>* obs, std::array<double, 2>* px)
  {
    const auto env = ctrl_->env();
    if (!env)
      return "no checkpoint loaded: call load_checkpoint first";
    geometry_msgs::PoseStamped pose;
    std::string why = toMapFrame(given, &pose);
    if (!why.empty())
      return why;
    Eigen::Vector2d xy;
    why = poseToMap(pose, map_frame_, &xy);
    if (!why.empty())
      return why;
    why = env->checkPosition(xy);
    if (!why.empty())
      return why;
    const Eigen::Vector2d p = env->mapToEnv(xy);
    *px = {p.x(), p.y()};
    if (env->stateObservation())
      return "";  // the caller takes the robot's resting state at the position (restingState)
    if (!image.data.empty())
    {
      why = imageToChannelsFirst(image, env->channels(), env->imageSize(), obs);
      return why.empty() ? "" : "goal image: " + why;
    }
    pldm::RenderObservation srv;
    srv.request.pose = pose;
    if (!render_client_.waitForExistence(ros::Duration(2.0)))
      return fmt::format("no goal image given, and the render service {} is not available", render_service_);
    if (!render_client_.call(srv))
      return fmt::format("the render service {} failed", render_service_);
    if (!srv.response.success)
      return "the simulator could not render the goal: " + srv.response.message;
    why = imageToChannelsFirst(srv.response.observation, env->channels(), env->imageSize(), obs);
    return why.empty() ? "" : "rendered goal: " + why;
  }

  /// A state environment's target state at env position `px` (the robot at rest there); empty otherwise.
  std::vector<float> targetState(const std::array<double, 2>& px)
  {
    const auto env = ctrl_->env();
    return env && env->stateObservation() ? env->restingState(Eigen::Vector2d(px[0], px[1])) : std::vector<float>();
  }

  bool onSetGoal(pldm::SetGoal::Request& req, pldm::SetGoal::Response& res)
  {
    std::vector<uint8_t> obs;
    std::array<double, 2> px{};
    res.message = targetObservation(req.goal, req.goal_image, &obs, &px);
    if (res.message.empty())
    {
      avoid_sub_.shutdown();
      followTarget("");
      const auto r = ctrl_->setGoal(obs, px, targetState(px));
      res.success = r.success;
      res.message = r.success ? fmt::format("{} goal set at ({:.3f}, {:.3f}) m", ctrl_->env()->name(),
                                            req.goal.pose.position.x, req.goal.pose.position.y)
                              : r.message;
      if (r.success)
        reported_reached_ = false;
    }
    if (res.success)
      ROS_DEBUG("pldm_controller: set_goal: %s", res.message.c_str());  // a client may send many
    else
      ROS_WARN_THROTTLE(1.0, "pldm_controller: set_goal rejected: %s", res.message.c_str());
    return true;
  }

  bool onSetAvoid(pldm::SetAvoidTarget::Request& req, pldm::SetAvoidTarget::Response& res)
  {
    std::vector<uint8_t> obs;
    std::array<double, 2> px{};
    res.message = targetObservation(req.target, req.target_image, &obs, &px);
    if (res.message.empty())
    {
      const auto r = ctrl_->setAvoid(obs, px, false, targetState(px));
      res.success = r.success;
      res.message = r.message;
      avoid_sub_.shutdown();
      followTarget("");
      if (r.success && !req.target_topic.empty())
      {
        avoid_sub_ = nh_.subscribe(req.target_topic, 1, &ControllerNode::onMovingTarget, this);
        followTarget(avoid_sub_.getTopic());
        res.message += "; following " + avoid_sub_.getTopic();
      }
    }
    if (res.success)
      ROS_DEBUG("pldm_controller: set_avoid_target: %s", res.message.c_str());
    else
      ROS_WARN_THROTTLE(1.0, "pldm_controller: set_avoid_target rejected: %s", res.message.c_str());
    return true;
  }

  /// Starts (a topic) or stops (empty) watching a moving target's topic for silence.
  void followTarget(const std::string& topic)
  {
    std::lock_guard<std::mutex> lock(target_mutex_);
    target_topic_ = topic;
    target_heard_ = false;
  }

  /// Why control waits for the moving target (its topic, once heard, silent for target_timeout), or empty. Until
  /// the topic's first message the service's target stands.
  std::string staleTarget()
  {
    std::lock_guard<std::mutex> lock(target_mutex_);
    const double age = (ros::WallTime::now() - last_target_).toSec();
    if (target_topic_.empty() || !target_heard_ || age <= target_timeout_)
      return "";
    return fmt::format("the target topic {} has been silent for {:.2f} s (target_timeout {:.2f} s): waiting for it",
                       target_topic_, age, target_timeout_);
  }

  void onMovingTarget(const geometry_msgs::PoseStamped& pose)
  {
    {
      std::lock_guard<std::mutex> lock(target_mutex_);
      last_target_ = ros::WallTime::now();
      target_heard_ = true;
    }
    std::vector<uint8_t> obs;
    std::array<double, 2> px{};
    const std::string why = targetObservation(pose, sensor_msgs::Image(), &obs, &px);
    if (!why.empty())
    {
      ROS_WARN_THROTTLE(2.0, "pldm_controller: moving target ignored: %s", why.c_str());
      return;
    }
    const auto r = ctrl_->setAvoid(obs, px, /*update_only=*/true, targetState(px));
    if (!r.success)
      ROS_WARN_THROTTLE(2.0, "pldm_controller: moving target ignored: %s", r.message.c_str());
  }

  bool onClear(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
  {
    avoid_sub_.shutdown();
    followTarget("");
    ctrl_->clearGoal();
    res.success = true;
    res.message = "goal cleared";
    return true;
  }

  /// A successful load, with the planner settings it plans with (they may come from the checkpoint).
  void logLoaded(const std::string& message) const
  {
    ROS_INFO("pldm_controller: %s", message.c_str());
    if (const auto pc = ctrl_->plannerInForce())
      ROS_INFO("pldm_controller: planning with %s", describePlanner(*pc).c_str());
  }

  bool onLoad(pldm::LoadCheckpoint::Request& req, pldm::LoadCheckpoint::Response& res)
  {
    const auto r = ctrl_->loadCheckpoint(req.path, &res.config_summary);
    res.success = r.success;
    res.message = r.message;
    if (r.success)
      logLoaded(r.message);
    else
      ROS_WARN("pldm_controller: load_checkpoint failed: %s", r.message.c_str());
    return true;
  }

  ros::NodeHandle nh_, pnh_;
  tf2_ros::Buffer tf_buffer_;
  tf2_ros::TransformListener tf_listener_{tf_buffer_};
  std::unique_ptr<pldm::control::MpcController> ctrl_;
  double rate_ = 10.0, observation_timeout_ = 1.0, target_timeout_ = 1.0;
  std::mutex target_mutex_;  // the moving target's topic and when it last published
  std::string target_topic_;
  bool target_heard_ = false;
  ros::WallTime last_target_;
  static constexpr int kDefaultVisualizeSamples = 16;
  bool visualize_ = false, stop_when_reached_ = false;
  std::string map_frame_, render_service_;
  std::mutex obs_mutex_;
  sensor_msgs::ImageConstPtr last_obs_;
  sensor_msgs::JointStateConstPtr last_joints_;  // a state environment's observation, with odoms_
  std::vector<nav_msgs::Odometry> odoms_;         // recent odometry, oldest first
  std::string backwards_warning_;  // guarded by obs_mutex_
  ros::WallTime backwards_at_;
  std::vector<std::pair<ros::Time, std::array<float, 2>>> velocities_;  // recent odom twists, oldest first
  bool was_active_ = false;         // control thread only
  pldm::plan::CommandKind last_kind_ = pldm::plan::CommandKind::kVelocity;  // control thread only
  size_t last_dim_ = 2;                                                     // control thread only
  std::atomic<bool> reported_reached_{false};  // set by the control thread, reset by set_goal
  double last_replan_ms_ = 0.0;     // control thread only
  ros::Publisher cmd_pub_, accel_pub_, effort_pub_, status_pub_, path_pub_, marker_pub_;
  ros::Subscriber obs_sub_, odom_sub_, joint_sub_, avoid_sub_;
  ros::ServiceServer goal_srv_, avoid_srv_, clear_srv_, load_srv_;
  ros::ServiceClient render_client_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<Reconfig>> reconfigure_;
  ros::CallbackQueue control_queue_;
  std::unique_ptr<ros::AsyncSpinner> control_spinner_;
  ros::Timer timer_;
};

}  // namespace pldm_ros

int main(int argc, char** argv)
{
  ros::init(argc, argv, "pldm_controller");
  ros::NodeHandle nh, pnh("~");
  int threads = 1;
  pnh.param("threads", threads, threads);
  try
  {
    pldm::runtime::initTorchRuntime({std::max(1, threads), true});
    pldm::registerBuiltins();
    pldm_ros::ControllerNode node(nh, pnh);
    ros::AsyncSpinner spinner(2);  // services and subscriptions; the control timer has its own thread
    spinner.start();
    ros::waitForShutdown();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("pldm_controller: %s", e.what());
    return 1;
  }
  return 0;
}
