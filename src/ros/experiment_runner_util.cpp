#include "experiment_runner_util.h"

#include <actionlib/client/simple_action_client.h>
#include <pldm/LoadCheckpoint.h>
#include <pldm/TrainWorldModelAction.h>
#include <ros/ros.h>
#include <yaml-cpp/yaml.h>

#include <fmt/format.h>

#include <filesystem>

namespace fs = std::filesystem;

namespace pldm_ros
{
namespace
{
/// A parameter's value as YAML (the parameter server's types); `name` for the error.
YAML::Node toYaml(XmlRpc::XmlRpcValue& v, const std::string& name)
{
  switch (v.getType())
  {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return YAML::Node(static_cast<bool>(v));
    case XmlRpc::XmlRpcValue::TypeInt:
      return YAML::Node(static_cast<int>(v));
    case XmlRpc::XmlRpcValue::TypeDouble:
      return YAML::Node(static_cast<double>(v));
    case XmlRpc::XmlRpcValue::TypeString:
      return YAML::Node(static_cast<std::string>(v));
    case XmlRpc::XmlRpcValue::TypeArray:
    {
      YAML::Node seq(YAML::NodeType::Sequence);
      for (int i = 0; i < v.size(); ++i)
        seq.push_back(toYaml(v[i], name));
      return seq;
    }
    case XmlRpc::XmlRpcValue::TypeStruct:
    {
      YAML::Node map(YAML::NodeType::Map);
      for (auto& kv : v)
        map[kv.first] = toYaml(kv.second, name + "/" + kv.first);
      return map;
    }
    default:
      throw pldm::ConfigError(fmt::format("~{}: the parameter's type (date or binary) cannot be an eval key", name));
  }
}

/// The `eval:` section of the eval config `path`, or an empty one without a file.
YAML::Node fileSection(const std::string& path)
{
  if (path.empty())
    return YAML::Node(YAML::NodeType::Map);
  pldm::ConfigNode::loadFile(path);  // names the file on I/O and syntax errors
  const YAML::Node doc = YAML::LoadFile(path);
  const YAML::Node eval = doc["eval"];
  if (!eval)
    return YAML::Node(YAML::NodeType::Map);
  if (!eval.IsMap())
    throw pldm::ConfigError(fmt::format("{}: eval is not a mapping", path));
  return YAML::Clone(eval);
}
}  // namespace

const std::set<std::string> kCheckpointParams = {"checkpoint", "train_config", "train_output", "train_max_steps",
                                                 "trainer_action"};

CheckpointSource checkpointSourceFromParams(const ros::NodeHandle& pnh)
{
  CheckpointSource src;
  pnh.param<std::string>("checkpoint", src.checkpoint, "");
  pnh.param<std::string>("train_config", src.train_config, "");
  pnh.param<std::string>("train_output", src.train_output, "");
  int max_steps = 0;  // the parameter server has no 64-bit integers
  pnh.param("train_max_steps", max_steps, 0);
  src.train_max_steps = max_steps;
  pnh.param<std::string>("trainer_action", src.trainer_action, "/world_model_trainer/train");
  return src;
}

std::string ensureCheckpoint(const CheckpointSource& src, const std::string& who, double timeout_s)
{
  if (!src.checkpoint.empty() && fs::exists(src.checkpoint))
    return src.checkpoint;
  if (src.train_config.empty() || src.train_output.empty())
  {
    ROS_ERROR("%s: checkpoint `%s` does not exist and no train_config/train_output is given", who.c_str(),
              src.checkpoint.c_str());
    return "";
  }
  // A rerun into the same output folder reuses what the last run trained rather than training again.
  const std::string trained = (fs::path(src.train_output) / "checkpoint.pt").string();
  if (fs::exists(trained))
  {
    ROS_INFO("%s: using the previously trained %s", who.c_str(), trained.c_str());
    return trained;
  }
  ROS_INFO("%s: no checkpoint: training %s into %s through %s", who.c_str(), src.train_config.c_str(),
           src.train_output.c_str(), src.trainer_action.c_str());
  actionlib::SimpleActionClient<pldm::TrainWorldModelAction> client(src.trainer_action, true);
  if (!client.waitForServer(ros::Duration(timeout_s)))
  {
    ROS_ERROR("%s: the trainer action %s is not available", who.c_str(), src.trainer_action.c_str());
    return "";
  }
  pldm::TrainWorldModelGoal goal;
  goal.config = src.train_config;
  goal.output_dir = src.train_output;
  goal.max_steps = src.train_max_steps;
  client.sendGoal(goal, {}, {}, [who](const pldm::TrainWorldModelFeedbackConstPtr& fb) {
    ROS_INFO_THROTTLE(5.0, "%s: training step %ld/%ld, %.1f steps/s, ETA %.0f s", who.c_str(),
                      static_cast<long>(fb->step), static_cast<long>(fb->total_steps), fb->steps_per_second,
                      fb->eta_seconds);
  });
  // Wait in short slices so a shutdown (Ctrl-C) is not held up by a long training run.
  while (ros::ok() && !client.waitForResult(ros::Duration(1.0)))
  {
  }
  if (client.getState() != actionlib::SimpleClientGoalState::SUCCEEDED)
  {
    ROS_ERROR("%s: training did not succeed: %s", who.c_str(), client.getState().getText().c_str());
    return "";
  }
  return client.getResult()->checkpoint;
}

bool loadIntoController(const std::string& controller, const std::string& path, const std::string& who,
                        double timeout_s, nlohmann::json* summary)
{
  pldm::LoadCheckpoint load;
  load.request.path = path;
  if (!waitAndCall(controller + "/load_checkpoint", load, who, timeout_s) || !load.response.success)
  {
    ROS_ERROR("%s: load_checkpoint failed: %s", who.c_str(), load.response.message.c_str());
    return false;
  }
  *summary = nlohmann::json::parse(load.response.config_summary);  // throws on a malformed summary, as before
  return true;
}

EvalSection evalSectionFromParams(const ros::NodeHandle& pnh, const std::set<std::string>& runner_params)
{
  std::string path;
  pnh.param<std::string>("eval_config", path, "");
  YAML::Node section = fileSection(path);
  XmlRpc::XmlRpcValue params;
  if (ros::param::get(pnh.getNamespace(), params) && params.getType() == XmlRpc::XmlRpcValue::TypeStruct)
    for (auto& kv : params)
      if (kv.first != "eval_config" && runner_params.count(kv.first) == 0)
        section[kv.first] = toYaml(kv.second, kv.first);
  // Only `eval:` goes into the document: the rest of an eval config (planner:) is the controller's business.
  YAML::Node doc(YAML::NodeType::Map);
  doc["eval"] = section;
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  out << doc;
  const std::string source =
      fmt::format("{} with the parameters of {}", path.empty() ? "<defaults>" : path, pnh.getNamespace());
  const std::string dir = fs::path(path).parent_path().string();
  return {pldm::ConfigNode::loadString(out.c_str(), source), dir.empty() ? "." : dir};
}

}  // namespace pldm_ros
