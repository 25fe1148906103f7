#include "pldm/control/mpc_controller.h"

#include "pldm/common/config.h"
#include "pldm/common/stopwatch.h"
#include "pldm/agent/agent.h"
#include "pldm/envs/registry.h"
#include "pldm/methods/pldm/pldm_agent.h"
#include "pldm/methods/registry.h"
#include "pldm/plan/planner.h"
#include "pldm/train/checkpoint.h"
#include "pldm/train/probe.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace pldm
{
namespace control
{
using namespace plan;

namespace
{
constexpr uint64_t kNever = ~0ULL;

/// Sets the weight of every `uncertainty` term of `costs` to `w`, adding one when there is none and w > 0.
void setUncertaintyWeight(std::vector<nlohmann::json>& costs, double w)
{
  bool found = false;
  for (auto& c : costs)
    if (c.value("type", "") == "uncertainty")
    {
      c["weight"] = w;
      found = true;
    }
  if (!found && w > 0.0)
  {
    UncertaintyCostSettings u;
    u.weight = w;
    costs.push_back(UncertaintyCost(u).toJson());
  }
}

/// planner_config's `planner:` section (null when there is none). Throws ConfigError on a bad file.
std::shared_ptr<const MppiConfig> readPlannerFile(const MpcSettings& s)
{
  if (s.planner_config.empty())
    return nullptr;
  const ConfigNode root = ConfigNode::loadFile(s.planner_config);
  return std::make_shared<const MppiConfig>(MppiConfig::fromConfig(root.child("planner")));
}

/// Empty if `s` is valid and resolves to valid planner settings (planner_config's section stored in `file`), else
/// why not.
std::string resolve(const MpcSettings& s, std::shared_ptr<const MppiConfig>* file)
{
  if (auto why = s.check(); !why.empty())
    return why;
  try
  {
    *file = readPlannerFile(s);
  }
  catch (const std::exception& e)
  {
    return e.what();
  }
  return mergePlannerConfig(s, file->get(), nullptr).check();
}

std::vector<std::array<float, 2>> toPath(const torch::Tensor& px)
{
  const auto p = px.contiguous();
  const auto a = p.accessor<float, 2>();
  std::vector<std::array<float, 2>> out(static_cast<size_t>(p.size(0)));
  for (int64_t i = 0; i < p.size(0); ++i)
    out[static_cast<size_t>(i)] = {a[i][0], a[i][1]};
  return out;
}
}  // namespace

const Params<MpcSettings>& MpcSettings::params()
{
  using S = MpcSettings;
  const auto& mppi = MppiConfig::params();
  const auto& weight = UncertaintyCostSettings::params().at("weight");
  static const auto table =
      Params<S>()
          .nest(&S::planner, mppi, "num_samples", ParamValue(int64_t(300)))
          .add("horizon", &S::horizon, 40, 1, 1000, "planning horizon, steps (the planner's max_horizon)")
          .live()
          .nest(&S::planner, mppi, "lambda", ParamValue(0.005))
          .nest(&S::planner, mppi, "noise_sigma", ParamValue(5.0))
          .add("replan_every", &S::replan_every, 1, 1, 1000,
               "control ticks between re-plans; the plan's next action is executed in between")
          .live()
          .add("uncertainty_weight", &S::uncertainty_weight, 0.0, weight.lo, weight.hi,
               "weight of the planner's uncertainty cost term (beta); above 0 adds the term if the planner has none")
          .live()
          .nest(&S::planner, mppi, "warm_start", ParamValue(std::string("shift")))
          .add("goal_tolerance", &S::goal_tolerance_m, 0.0, 0.0, 100.0,
               "goal reached when the probe puts the robot this close, m; 0 = the environment's success distance")
          .live()
          .add("latent_tolerance", &S::latent_tolerance, 0.05, 1e-9, 1e6,
               "without a probe: goal reached when the latent goal cost falls below this")
          .live()
          .add("visualize_samples", &S::visualize_samples, 0, 0, 1000,
               "sampled rollouts decoded through the probe per re-plan (0 = none)")
          .nest(&S::planner, mppi, "seed", ParamValue(int64_t(0)))
          .add("planner_config", &S::planner_config, "", {},
               "optional YAML whose planner: section is the base of the planner settings the knobs set override")
          .add("checkpoint_planner", &S::checkpoint_planner, true,
               "plan with the planner settings a checkpoint recommends (those its results were measured with), "
               "where it records them; the knobs set override them")
          .live();
  return table;
}

std::string MpcSettings::check() const
{
  if (auto why = params().check(*this); !why.empty())
    return why;
  if (!std::isfinite(units.metres_per_pixel) || units.metres_per_pixel <= 0.0 || !std::isfinite(units.sim_rate) ||
      units.sim_rate <= 0.0)
    return fmt::format("metres_per_pixel ({}) and sim_rate ({}) must be positive numbers", units.metres_per_pixel,
                       units.sim_rate);
  if (!planner_config.empty() && !std::filesystem::exists(planner_config))
    return fmt::format("planner_config {}: no such file", planner_config);
  return "";
}

MppiConfig mergePlannerConfig(const MpcSettings& s, const MppiConfig* file, const MppiConfig* recommended)
{
  const MppiConfig* base = file ? file : (s.checkpoint_planner ? recommended : nullptr);
  if (!base)
  {
    MppiConfig c = s.planner;  // every knob is in it already
    c.max_horizon = s.horizon;
    setUncertaintyWeight(c.costs, s.uncertainty_weight);
    return c;
  }
  MppiConfig c = *base;
  const auto set = [&](const std::string& knob) { return s.overrides.count(knob) > 0; };
  for (const auto& p : MpcSettings::params().all())
    if (const auto* q = MppiConfig::params().find(p.name); q && set(p.name))
      q->set(c, p.get(s));
  if (set("horizon"))
    c.max_horizon = s.horizon;
  if (set("uncertainty_weight"))
    setUncertaintyWeight(c.costs, s.uncertainty_weight);
  return c;
}

MppiConfig plannerConfig(const MpcSettings& s, const MppiConfig* recommended)
{
  const auto file = readPlannerFile(s);
  return mergePlannerConfig(s, file.get(), recommended);
}

std::string toString(MpcMode m)
{
  switch (m)
  {
    case MpcMode::kIdle:
      return "idle";
    case MpcMode::kGoal:
      return "goal";
    case MpcMode::kAvoid:
      return "avoid";
  }
  return "?";
}

/// A loaded checkpoint and the control state that goes with it: a world model the controller plans through itself
/// (its encoder, an MPPI planner and the probe), or the agent of any other method (a policy), run one observation
/// per tick.
struct MpcController::Session
{
  std::string path;
  train::CheckpointMeta meta;
  std::shared_ptr<const MpcEnv> env;
  std::string summary;

  // A world-model checkpoint (MethodEntry::world_model).
  model::WorldModel model{nullptr};
  std::shared_ptr<const train::LocationProbe> probe;
  std::unique_ptr<methods::WorldModelEncoder> encoder;
  // Any other method.
  std::unique_ptr<agent::Agent> policy;
  int policy_step = 0;  // agent steps since the task started

  std::optional<MppiConfig> recommended;  // the checkpoint's recommended planner, if it records one

  std::mutex mutex;  // serialises ticks on this session
  std::unique_ptr<MppiPlanner> planner;
  MppiConfig planner_cfg;  // the settings the planner was built or last configured with
  uint64_t settings_version = kNever, mode_version = kNever, target_version = kNever;
  Plan current;
  bool have_plan = false;
  int since_plan = 0;
  torch::Tensor target_latent;

  int64_t obsSize() const { return env->observationSize(); }
  std::string shape() const
  {
    if (env->stateObservation())
      return fmt::format("a {}-d state and no image", env->proprioDim());
    return fmt::format("{}x{}x{} = {}", env->channels(), env->imageSize(), env->imageSize(), obsSize());
  }
  /// One observation (obsSize() bytes) and its proprio inputs (empty: at rest, zeros) as a batch of one. The
  /// callers have checked the sizes.
  env::ObservationBatch batchOf(const uint8_t* obs, const std::vector<float>& proprio) const
  {
    env::ObservationBatch b;
    b.image = {env->channels(), env->imageSize(), env->imageSize()};
    b.proprio_dim = env->proprioDim();
    b.resize(1);
    if (b.image.size() > 0)
      std::copy(obs, obs + b.image.size(), b.pixels.begin());
    std::fill(b.proprio.begin(), b.proprio.end(), 0.0f);
    std::copy(proprio.begin(), proprio.end(), b.proprio.begin());
    return b;
  }
  /// One observation to a [1, latent...] tensor (world models only).
  torch::Tensor encode(const uint8_t* obs, const std::vector<float>& proprio = {})
  {
    return encoder->encode(batchOf(obs, proprio));
  }
};

namespace
{
/// The recommended planner of a session, or null.
const MppiConfig* recommendedOf(const MpcController::Session& s)
{
  return s.recommended ? &*s.recommended : nullptr;
}

/// Throws unless `a` is one finite action of `dim` components.
void checkAction(const env::BatchMatrix& a, int dim)
{
  if (a.rows() != 1 || a.cols() != dim)
    throw std::runtime_error(fmt::format("the agent returned {}x{} actions; the robot takes 1x{}", a.rows(), a.cols(),
                                         dim));
  if (!a.allFinite())
    throw std::runtime_error("the agent returned a non-finite action");
}

/// The checkpoint's world model, its encoder and the probe beside it. Returns what became of the probe.
std::string loadWorldModel(MpcController::Session& s)
{
  auto lm = train::loadModel(s.path);
  s.meta = lm.meta;
  s.model = lm.model;
  const auto& mc = s.model->config();
  const std::string fits = s.env->checkModel(static_cast<int>(mc.input_channels), static_cast<int>(mc.image_size),
                                             static_cast<int>(mc.action_dim), static_cast<int>(mc.proprio_dim));
  if (!fits.empty())
    throw std::runtime_error(fits);
  s.model->eval();
  std::string note;
  s.probe = methods::probeBeside(s.path, &note);
  if (const auto rec = s.meta.config.find("recommended"); rec != s.meta.config.end() && rec->contains("planner"))
    s.recommended = MppiConfig::fromConfig(
        ConfigNode::loadString(rec->at("planner").dump(), s.path + ": recommended planner"));
  s.encoder = std::make_unique<methods::WorldModelEncoder>(s.model, s.env, s.probe);
  // A dry run catches a model that loads but cannot encode this layout.
  const auto obs = s.env->sampleObservation();
  const auto z = s.encode(obs.data());
  if (!torch::isfinite(z).all().item<bool>())
    throw std::runtime_error("the model encodes a valid observation to non-finite latents");
  return note;
}

/// Any other method's agent, with a dry run that catches one that loads but cannot act here.
std::string loadPolicy(MpcController::Session& s, const methods::MethodEntry& method)
{
  methods::AgentRequest request;
  request.checkpoint = s.path;
  request.io = s.env;
  request.action_dim = s.env->actionDim();
  s.policy = method.make_agent(request);
  const auto obs = s.env->sampleObservation();
  const auto batch = s.batchOf(obs.data(), {});
  s.policy->reset({0});
  s.policy->setGoals(batch);
  checkAction(s.policy->act(batch, 0, 1), s.env->actionDim());
  return "a policy: no avoidance, latent distance or probe";
}

nlohmann::json summaryOf(const MpcController::Session& s)
{
  nlohmann::json summary = {{"checkpoint", s.path},       {"step", s.meta.step},
                            {"total_steps", s.meta.total_steps}, {"env", s.meta.env},
                            {"method", s.meta.method},    {"environment", s.env->summary()},
                            {"probe", static_cast<bool>(s.probe)}, {"losses", s.meta.losses}};
  if (s.model)
  {
    summary["model"] = s.model->config().toJson();
    summary["parameters"] = s.model->totalParameters();
  }
  else
    summary["agent"] = s.policy->describe();
  if (s.meta.config.contains("name"))
    summary["name"] = s.meta.config["name"];
  return summary;
}

/// Everything slow about a load: the checkpoint's method and environment, then its model or agent.
std::shared_ptr<MpcController::Session> openSession(const std::string& path, const MpcUnits& units, std::string* note)
{
  auto s = std::make_shared<MpcController::Session>();
  s->path = path;
  s->meta = train::readCheckpointMeta(path);
  const auto& method = methods::registry().at(s->meta.method);
  s->env = envs::registry().at(s->meta.env).io(s->meta.config, s->meta.normalizer, units);
  *note = method.world_model ? loadWorldModel(*s) : loadPolicy(*s, method);
  s->summary = summaryOf(*s).dump();
  return s;
}

/// What the load message says the checkpoint is.
std::string describeLoaded(const MpcController::Session& s)
{
  if (!s.model)
    return fmt::format("method {}", s.meta.method);
  const auto& mc = s.model->config();
  return fmt::format("{}+{}, latent {}", mc.encoder, mc.predictor, s.model->latentNumel());
}
}  // namespace

MpcController::MpcController(const MpcSettings& settings) : settings_(settings)
{
  if (const std::string why = resolve(settings, &planner_file_); !why.empty())
    throw std::invalid_argument("MpcController: " + why);
  in_force_ = std::make_shared<const MppiConfig>(mergePlannerConfig(settings, planner_file_.get(), nullptr));
}

MpcController::~MpcController() = default;

MpcResult MpcController::loadCheckpoint(const std::string& path, std::string* summary_json)
{
  std::lock_guard<std::mutex> load_lock(load_mutex_);
  MpcResult r;
  if (path.empty())
  {
    r.message = "empty checkpoint path";
    return r;
  }
  if (std::filesystem::is_directory(path))
  {
    r.message = fmt::format("{}: a directory, not a checkpoint file (its checkpoint.pt?)", path);
    return r;
  }
  if (!std::filesystem::is_regular_file(path))
  {
    r.message = fmt::format("{}: no such checkpoint file", path);
    return r;
  }
  // Everything slow happens here, before the swap, without the lock a tick takes.
  std::shared_ptr<Session> s;
  std::string note;
  try
  {
    s = openSession(path, settings().units, &note);
  }
  catch (const std::exception& e)
  {
    // The loaders name the file first; say it once.
    std::string what = e.what();
    what = what.substr(0, what.find('\n'));
    if (what.rfind(path + ": ", 0) == 0)
      what = what.substr(path.size() + 2);
    r.message = fmt::format("{}: not loaded ({}); the previous model stays", path, what);
    return r;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    // The planner settings in force change with the session (its recommended planner), under the same lock.
    auto in_force = std::make_shared<const MppiConfig>(
        mergePlannerConfig(settings_, planner_file_.get(), recommendedOf(*s)));
    if (const std::string why = in_force->check(); !why.empty())
    {
      r.message = fmt::format("{}: not loaded (its recommended planner with these settings: {}); the previous model "
                              "stays", path, why);
      return r;
    }
    if (s->recommended && settings_.checkpoint_planner && !planner_file_)  // mergePlannerConfig's base
      note += "; planning with its recommended planner";
    in_force_ = std::move(in_force);
    const auto old = session_;
    if (const std::string why = carriesOver(*s); !why.empty())
    {
      target_ = Target{MpcMode::kIdle, {}, {}, std::nullopt, target_.mode_version + 1, target_.target_version + 1, 0,
                       false};
      note += "; the previous target was cleared (" + why + ")";
    }
    session_ = s;
  }
  if (summary_json)
    *summary_json = s->summary;
  r.success = true;
  r.message = fmt::format("loaded {} (step {}, {}; {})", path, s->meta.step, describeLoaded(*s), note);
  return r;
}

/// Empty if the current target can stay the target of the new session `s` (under mutex_), else why not.
std::string MpcController::carriesOver(const Session& s) const
{
  if (target_.mode == MpcMode::kIdle)
    return "";
  if (static_cast<int64_t>(target_.observation.size()) != s.obsSize())
    return "different observation size";
  if (!target_.proprio.empty() && static_cast<int>(target_.proprio.size()) != s.env->proprioDim())
    return "different proprio size";
  if (target_.mode == MpcMode::kAvoid && s.policy)
    return "a policy cannot avoid a target";
  return "";
}

namespace
{
/// Empty if `proprio` can be the proprio inputs of a target for session `s`, else why not.
std::string checkTargetProprio(const MpcController::Session& s, const std::vector<float>& proprio)
{
  const int want = s.env->proprioDim();
  if (proprio.empty())
    return s.env->stateObservation()
               ? fmt::format("a {} target is a state of {} values, and none was given", s.env->name(), want)
               : "";
  if (static_cast<int>(proprio.size()) != want)
    return fmt::format("the target has {} proprio values; the {} model takes {}", proprio.size(), s.env->name(), want);
  for (float v : proprio)
    if (!std::isfinite(v))
      return "a target proprio value is not finite";
  return "";
}

/// Whether the objective can keep away from a target (an `avoid` term of non-zero weight).
bool hasAvoidTerm(const MppiConfig& c)
{
  return std::any_of(c.costs.begin(), c.costs.end(), [](const nlohmann::json& t) {
    return t.value("type", "") == "avoid" && t.value("weight", 1.0) > 0.0;
  });
}
}  // namespace

MpcResult MpcController::setTarget(MpcMode mode, const std::vector<uint8_t>& obs,
                                   const std::optional<std::array<double, 2>>& px, bool update_only,
                                   const std::vector<float>& proprio)
{
  MpcResult r;
  std::shared_ptr<Session> s;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    s = session_;
  }
  if (!s)
  {
    r.message = "no checkpoint loaded: call load_checkpoint first";
    return r;
  }
  if (static_cast<int64_t>(obs.size()) != s->obsSize())
  {
    r.message = fmt::format("the target observation has {} bytes; the model needs {}", obs.size(), s->shape());
    return r;
  }
  if (mode == MpcMode::kAvoid && s->policy)
  {
    r.message = fmt::format("the loaded {} checkpoint is a goal-conditioned policy: avoiding a target needs a world "
                            "model to plan with", s->meta.method);
    return r;
  }
  if (mode == MpcMode::kAvoid && !update_only)
    if (const auto pc = plannerInForce(); pc && !hasAvoidTerm(*pc))
    {
      r.message = "the planner in force has no `avoid` cost term to plan with: give the controller a planner_config "
                  "with one (config/two_rooms/eval/chase.yaml)";
      return r;
    }
  r.message = s->env->checkTarget(obs);
  if (r.message.empty())
    r.message = checkTargetProprio(*s, proprio);
  if (!r.message.empty())
    return r;
  if (px && (!std::isfinite((*px)[0]) || !std::isfinite((*px)[1])))
  {
    r.message = "the target position is not finite";
    return r;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  const bool same_task = update_only && target_.mode == mode;
  target_.mode = mode;
  target_.observation = obs;
  target_.proprio = proprio;
  target_.position_px = px;
  ++target_.target_version;
  if (!same_task)
  {
    ++target_.mode_version;
    target_.steps = 0;
    target_.reached = false;
  }
  r.success = true;
  r.message = fmt::format("{} set", toString(mode));
  return r;
}

MpcResult MpcController::setGoal(const std::vector<uint8_t>& obs, const std::optional<std::array<double, 2>>& px,
                                 const std::vector<float>& proprio)
{
  return setTarget(MpcMode::kGoal, obs, px, false, proprio);
}

MpcResult MpcController::setAvoid(const std::vector<uint8_t>& obs, const std::optional<std::array<double, 2>>& px,
                                  bool update_only, const std::vector<float>& proprio)
{
  return setTarget(MpcMode::kAvoid, obs, px, update_only, proprio);
}

void MpcController::clearGoal()
{
  std::lock_guard<std::mutex> lock(mutex_);
  target_.mode = MpcMode::kIdle;
  target_.observation.clear();
  target_.proprio.clear();
  target_.position_px.reset();
  ++target_.mode_version;
  ++target_.target_version;
  target_.steps = 0;
  target_.reached = false;
}

MpcResult MpcController::updateSettings(const MpcSettings& settings)
{
  MpcResult r;
  std::shared_ptr<const MppiConfig> file;
  r.message = resolve(settings, &file);
  if (!r.message.empty())
    return r;
  std::lock_guard<std::mutex> lock(mutex_);
  auto in_force = std::make_shared<const MppiConfig>(
      mergePlannerConfig(settings, file.get(), session_ ? recommendedOf(*session_) : nullptr));
  r.message = in_force->check();
  if (!r.message.empty())
    return r;
  settings_ = settings;
  planner_file_ = std::move(file);
  in_force_ = std::move(in_force);
  ++settings_version_;
  r.success = true;
  r.message = "settings applied";
  return r;
}

std::optional<MppiConfig> MpcController::plannerInForce() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (!session_ || !session_->model)
    return std::nullopt;
  return *in_force_;
}

MpcSettings MpcController::settings() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return settings_;
}

/// What a tick reads from the controller, copied under mutex_ so that the rest of the tick runs without it.
struct MpcController::TickContext
{
  std::shared_ptr<Session> session;
  MpcSettings settings;
  std::shared_ptr<const MppiConfig> planner;  // the planner settings in force
  uint64_t settings_version = 0;
  Target target;
};

namespace
{
/// An inactive output that still reports the planner's size.
MpcOutput emptyOutput(const MppiConfig& planner)
{
  MpcOutput out;
  out.samples = planner.num_samples;
  out.horizon = planner.max_horizon;
  return out;
}

/// Builds the session's planner on its first tick and applies newer settings to it afterwards, with the settings
/// in force (`pc`: the knobs merged over the planner_config section or the checkpoint's recommended planner).
void syncPlanner(MpcController::Session& s, const MppiConfig& pc, int visualize_samples, uint64_t settings_version)
{
  if (!s.planner)
  {
    // Built once per loaded model; later settings are applied by configure() below.
    s.planner_cfg = pc;
    s.planner = std::make_unique<MppiPlanner>(s.model, s.meta.normalizer, s.planner_cfg);
    s.settings_version = settings_version;
    s.mode_version = s.target_version = kNever;
  }
  else if (s.settings_version != settings_version)
  {
    s.planner_cfg = pc;
    s.planner->configure(s.planner_cfg);  // keeps the warm start, the targets and the random streams
    s.settings_version = settings_version;
  }
  s.planner->setRecordSamples(s.probe ? visualize_samples : 0);
}

torch::Tensor encodeObservation(MpcController::Session& s, const uint8_t* obs, const std::vector<float>& proprio)
{
  const auto z = s.encode(obs, proprio);
  if (!torch::isfinite(z).all().item<bool>())
    throw std::runtime_error("the observation encodes to non-finite latents");
  return z;
}

/// Plans from `z` when there is no plan yet, replan_every ticks have passed or the plan is used up.
void replanIfDue(MpcController::Session& s, const MpcSettings& st, const torch::Tensor& z, SteadyClock::time_point t0,
                 MpcOutput* out)
{
  const int plan_len = s.have_plan ? static_cast<int>(s.current.actions.size(1)) : 0;
  if (!s.have_plan || s.since_plan >= st.replan_every || s.since_plan >= plan_len)
  {
    s.current = s.planner->plan(z, s.planner_cfg.max_horizon, s.have_plan ? s.since_plan : 0);
    s.have_plan = true;
    s.since_plan = 0;
    out->replanned = true;
    out->replan_ms = msSince(t0);
  }
}

/// The plan's next action, in env units and as the robot's command; the plan advances one step.
void takeNextAction(MpcController::Session& s, MpcOutput* out)
{
  const auto a = s.current.actions[0][s.since_plan];
  const auto a_cpu = a.to(torch::kDouble).contiguous();
  out->action.assign(a_cpu.data_ptr<double>(), a_cpu.data_ptr<double>() + a_cpu.numel());
  out->command = s.env->actionToCommand(out->action);
  ++s.since_plan;
  out->active = true;
}

/// Sampled rollouts of member 0 from the current latent, decoded through the probe.
void addSamplePaths(MpcController::Session& s, const torch::Tensor& z, MpcOutput* out)
{
  const auto acts = s.current.sample_actions_normalized[0].transpose(0, 1).contiguous();  // [H, M, A]
  const int64_t m = acts.size(1);
  std::vector<int64_t> shape = {m};
  for (auto d : s.model->latentShape())
    shape.push_back(d);
  const auto z0 = z.expand(shape).contiguous();
  const auto roll = s.model->rollout(0, z0, acts);  // [H + 1, M, latent...]
  const int64_t H1 = roll.size(0);
  const auto px = s.probe->predict(roll.reshape({H1 * m, -1})).view({H1, m, 2});
  for (int64_t j = 0; j < m; ++j)
    out->sample_paths.push_back(toPath(px.select(1, j)));
}

/// What the probe reads from `z`: the position, its distance to the target and, on re-plan ticks, the paths.
void probeOutputs(MpcController::Session& s, const std::optional<std::array<double, 2>>& target_px,
                  const torch::Tensor& z, MpcOutput* out)
{
  const auto p = s.probe->predict(z.flatten(1));
  out->probe_position = {p[0][0].item<double>(), p[0][1].item<double>()};
  if (target_px)
    out->probe_distance_m = s.env->metresPerUnit() * std::hypot(out->probe_position[0] - (*target_px)[0],
                                                                out->probe_position[1] - (*target_px)[1]);
  if (out->replanned)
  {
    out->planned_path = toPath(s.probe->predict(s.current.latents[0]));
    if (s.current.sample_actions_normalized.defined())
      addSamplePaths(s, z, out);
  }
}
}  // namespace

MpcController::TickContext MpcController::snapshot() const
{
  TickContext c;
  std::lock_guard<std::mutex> lock(mutex_);
  c.session = session_;
  c.settings = settings_;
  c.planner = in_force_;
  c.settings_version = settings_version_;
  c.target = target_;
  return c;
}

/// False if the tick cannot control: no model (an error), idle (none), or a bad observation or proprio input.
bool MpcController::checkInput(const TickContext& c, const uint8_t* obs, size_t size, const std::vector<float>& proprio,
                               MpcOutput* out)
{
  const auto& s = c.session;
  if (!s)
  {
    out->error = "no checkpoint loaded";
    return false;
  }
  if (c.target.mode == MpcMode::kIdle)
    return false;
  if ((obs == nullptr && s->obsSize() > 0) || static_cast<int64_t>(size) != s->obsSize())
  {
    out->error = fmt::format("observation has {} bytes; the model needs {}", size, s->shape());
    return false;
  }
  if (static_cast<int>(proprio.size()) != s->env->proprioDim())
  {
    out->error = fmt::format("{} proprio values given; the {} model needs {}", proprio.size(), s->env->name(),
                             s->env->proprioDim());
    return false;
  }
  for (float v : proprio)
    if (!std::isfinite(v))
    {
      out->error = "a proprio input (velocity) is not finite";
      return false;
    }
  return true;
}

/// A task change drops the plan and warm start; a new target observation is encoded and handed to the planner.
void MpcController::syncTarget(const TickContext& c)
{
  Session& s = *c.session;
  const Target& tg = c.target;
  if (s.mode_version != tg.mode_version)
  {
    s.planner->reset(1);
    s.have_plan = false;
    s.mode_version = tg.mode_version;
    s.target_version = kNever;
  }
  if (s.target_version != tg.target_version)
  {
    s.target_latent = s.encode(tg.observation.data(), tg.proprio);
    if (tg.mode == MpcMode::kGoal)
      s.planner->setGoal(s.target_latent);
    else
      s.planner->setAvoid(s.target_latent);
    s.target_version = tg.target_version;
  }
}

/// Everything that runs the model, under the session's mutex (and never mutex_). Throws on any failure.
void MpcController::controlStep(const TickContext& c, const uint8_t* obs, const std::vector<float>& proprio,
                                MpcOutput* out)
{
  Session& s = *c.session;
  std::lock_guard<std::mutex> lock(s.mutex);
  torch::NoGradGuard ng;
  if (s.policy)
  {
    policyStep(c, obs, proprio, out);
    return;
  }
  syncPlanner(s, *c.planner, c.settings.visualize_samples, c.settings_version);
  syncTarget(c);
  const auto t0 = SteadyClock::now();  // replan_ms includes this encode
  const auto z = encodeObservation(s, obs, proprio);
  replanIfDue(s, c.settings, z, t0, out);
  takeNextAction(s, out);
  out->latent_distance = (z.flatten(1) - s.target_latent.flatten(1)).pow(2).mean().item<double>();
  if (s.probe)
    probeOutputs(s, c.target.position_px, z, out);
}

/// A policy's control step: a new task starts its episode, a new target becomes its goal, and it acts on the
/// observation. It has no latent distance or probe, so the goal-reached test never passes on its own.
void MpcController::policyStep(const TickContext& c, const uint8_t* obs, const std::vector<float>& proprio,
                               MpcOutput* out)
{
  Session& s = *c.session;
  const Target& tg = c.target;
  if (s.mode_version != tg.mode_version)
  {
    s.policy->reset({c.settings.planner.seed});
    s.policy_step = 0;
    s.mode_version = tg.mode_version;
    s.target_version = kNever;
  }
  if (s.target_version != tg.target_version)
  {
    s.policy->setGoals(s.batchOf(tg.observation.data(), tg.proprio));
    s.target_version = tg.target_version;
  }
  const auto batch = s.policy->needsObservation(s.policy_step) ? s.batchOf(obs, proprio) : env::ObservationBatch{};
  const auto a = s.policy->act(batch, s.policy_step, c.settings.horizon);
  ++s.policy_step;
  checkAction(a, s.env->actionDim());
  out->action.assign(a.data(), a.data() + a.cols());
  out->command = s.env->actionToCommand(out->action);
  const auto& timing = s.policy->lastTiming();
  out->replanned = timing.planned;
  out->replan_ms = timing.planned ? timing.total_ms : 0.0;
  out->active = true;
}

/// Counts the tick and latches goal-reached, unless the task changed while the tick ran.
void MpcController::checkGoalReached(const TickContext& c, MpcOutput* out)
{
  const MpcSettings& st = c.settings;
  const double tolerance = st.goal_tolerance_m > 0.0 ? st.goal_tolerance_m : c.session->env->defaultGoalTolerance();
  std::lock_guard<std::mutex> lock(mutex_);
  if (target_.mode_version == c.target.mode_version)
  {
    ++target_.steps;
    if (target_.mode == MpcMode::kGoal && !target_.reached)
    {
      const bool close = std::isfinite(out->probe_distance_m) ? out->probe_distance_m < tolerance
                                                              : out->latent_distance < st.latent_tolerance;
      target_.reached = close;
    }
    out->goal_reached = target_.reached;
    out->steps = target_.steps;
  }
}

MpcOutput MpcController::tick(const uint8_t* obs, size_t size, const std::vector<float>& proprio)
{
  const TickContext c = snapshot();
  MpcOutput out = emptyOutput(*c.planner);
  if (!checkInput(c, obs, size, proprio, &out))
    return out;
  try
  {
    controlStep(c, obs, proprio, &out);
  }
  catch (const std::exception& e)
  {
    // A failed tick reports only why, never a partial command.
    std::string what = e.what();
    out = emptyOutput(*c.planner);
    out.error = fmt::format("control tick failed: {}", what.substr(0, what.find('\n')));
    return out;
  }
  checkGoalReached(c, &out);
  return out;
}

bool MpcController::loaded() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<bool>(session_);
}

bool MpcController::hasProbe() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return session_ && session_->probe;
}

std::string MpcController::checkpointPath() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return session_ ? session_->path : "";
}

std::string MpcController::method() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return session_ ? session_->meta.method : "";
}

std::string MpcController::summaryJson() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return session_ ? session_->summary : "";
}

MpcMode MpcController::mode() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return target_.mode;
}

std::shared_ptr<const MpcEnv> MpcController::env() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return session_ ? session_->env : nullptr;
}

int64_t MpcController::observationSize() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return session_ ? session_->obsSize() : 0;
}

}  // namespace control
}  // namespace pldm
