// The seams of docs/architecture.md, proved end to end: a toy environment (a point on an open plane, observed as
// its position, no image) and a toy method (head straight for the goal) are registered from this file alone, and
// generate -> train -> plan -> evaluate run through the generic trainer, the PLDM agent, the one evaluator and the
// controller behind the ROS node.
// Also: unknown names are named, and no code outside an environment's folder compares environment names.

#include "pldm/agent/agent.h"
#include "pldm/common/config.h"
#include "pldm/common/rng.h"
#include "pldm/control/mpc_controller.h"
#include "pldm/envs/registry.h"
#include "pldm/eval/checkpoint_eval.h"
#include "pldm/eval/experiment.h"
#include "pldm/methods/registry.h"
#include "pldm/plan/mpc_env.h"
#include "pldm/train/checkpoint.h"
#include "pldm/train/data_source.h"
#include "pldm/train/learner.h"
#include "pldm/train/trainer.h"
#include "../core/test_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

namespace pldm
{
namespace
{
// ---------------------------------------------------------------------------------------------------------------
// The toy environment, "plane": a point in [0, 10]^2; an action is a displacement of norm <= 1 (longer ones are
// scaled down); the observation is the position itself (a state vector, no image); success within 0.5.
constexpr double kSide = 10.0, kSuccess = 0.5;

Eigen::Vector2d clampStep(double dx, double dy)
{
  Eigen::Vector2d a(dx, dy);
  if (a.norm() > 1.0)
    a /= a.norm();
  return a;
}

Eigen::Vector2d inside(const Eigen::Vector2d& p)
{
  return p.cwiseMax(0.0).cwiseMin(kSide);
}

/// Training data: random walks with persistent headings, generated in memory from the run seed.
class PlaneData : public train::TrainingDataSource
{
public:
  explicit PlaneData(const train::TrainConfig& c) : T_(c.loader.window), B_(c.loader.batch_size), rng_(c.run.seed) {}
  std::string env() const override { return "plane"; }
  int64_t batchesPerEpoch() const override { return 50; }
  void startEpoch(int64_t) override { left_ = 50; }
  void skipBatches(int64_t n) override { left_ -= n; }
  bool next(train::TrainBatch& out, const torch::Device& device, bool) override
  {
    if (left_-- <= 0)
      return false;
    auto obs = torch::empty({T_ * B_, 2}), act = torch::empty({T_ - 1, B_, 2}), loc = torch::empty({T_, B_, 2});
    for (int b = 0; b < B_; ++b)
    {
      Eigen::Vector2d p(rng_.uniform(0, kSide), rng_.uniform(0, kSide));
      double heading = rng_.uniform(0, 2 * M_PI);
      for (int t = 0; t < T_; ++t)
      {
        obs[t * B_ + b][0] = p.x(), obs[t * B_ + b][1] = p.y();
        loc[t][b][0] = p.x(), loc[t][b][1] = p.y();
        if (t + 1 == T_)
          break;
        heading += rng_.normal(0.0, 0.5);
        const double speed = rng_.uniform(0.0, 1.0);
        const Eigen::Vector2d a = clampStep(speed * std::cos(heading), speed * std::sin(heading));
        act[t][b][0] = a.x(), act[t][b][1] = a.y();
        p = inside(p + a);
      }
    }
    out.window = T_;
    out.batch = B_;
    out.obs = obs.to(device);
    out.proprio = torch::Tensor();
    out.actions = act.to(device);
    out.locations = loc;
    return true;
  }
  const data::Normalizer& normalizer() const override { return normalizer_; }
  nlohmann::json checkpointInfo() const override { return {{"plane", {{"side", kSide}}}}; }
  void checkModel(const model::ModelConfig& m) const override {}

private:
  int T_, B_;
  Rng rng_;
  int64_t left_ = 0;
  data::Normalizer normalizer_ = data::Normalizer::identity();
};

/// The controller conventions: the observation is the position (2 floats), actions are displacements.
class PlaneIo : public plan::MpcEnv
{
public:
  std::string name() const override { return "plane"; }
  int channels() const override { return 0; }
  int imageSize() const override { return 0; }
  int proprioDim() const override { return 2; }
  bool stateObservation() const override { return true; }
  std::string checkModel(int, int, int action_dim, int proprio_dim) const override
  {
    return action_dim == 2 && proprio_dim == 0 ? "" : "the plane takes a state model of 2-d actions";
  }
  plan::CommandKind commandKind() const override { return plan::CommandKind::kVelocity; }
  int actionDim() const override { return 2; }
  Eigen::Vector2d mapToEnv(const Eigen::Vector2d& m) const override { return m; }
  Eigen::Vector2d envToMap(const Eigen::Vector2d& p) const override { return p; }
  double metresPerUnit() const override { return 1.0; }
  double defaultGoalTolerance() const override { return kSuccess; }
  std::string checkPosition(const Eigen::Vector2d& m) const override
  {
    return inside(m) == m ? "" : "outside the plane";
  }
  std::vector<double> actionToCommand(const std::vector<double>& a) const override { return a; }
  std::string checkTarget(const std::vector<uint8_t>&) const override { return ""; }
  std::vector<uint8_t> sampleObservation() const override { return {}; }
  void modelInput(const uint8_t*, float*) const override {}
  nlohmann::json summary() const override { return {{"side", kSide}}; }
};

/// Episodes between seeded random points at least 4 apart.
class PlaneTasks : public env::TaskSuite
{
public:
  PlaneTasks(int episodes, uint64_t seed)
  {
    Rng rng(seed);
    while (static_cast<int>(tasks_.size()) < episodes)
    {
      env::Task t;
      t.start = {rng.uniform(1, kSide - 1), rng.uniform(1, kSide - 1)};
      t.goal = {rng.uniform(1, kSide - 1), rng.uniform(1, kSide - 1)};
      if (std::hypot(t.goal[0] - t.start[0], t.goal[1] - t.start[1]) >= 4.0)
        tasks_.push_back(t);
    }
  }
  std::string env() const override { return "plane"; }
  int numTasks() const override { return static_cast<int>(tasks_.size()); }
  const env::Task& task(int k) const override { return tasks_.at(static_cast<size_t>(k)); }
  int actionDim() const override { return 2; }
  double successDistance() const override { return kSuccess; }
  bool successAtStart() const override { return false; }
  std::unique_ptr<env::EpisodeBatch> start(int first, int n) const override
  {
    return std::make_unique<Batch>(std::vector<env::Task>(tasks_.begin() + first, tasks_.begin() + first + n));
  }

private:
  struct Batch : env::EpisodeBatch
  {
    explicit Batch(std::vector<env::Task> t) : tasks(std::move(t))
    {
      for (const auto& k : tasks)
        pos.emplace_back(k.start[0], k.start[1]);
    }
    int size() const override { return static_cast<int>(tasks.size()); }
    void fill(env::ObservationBatch& out, bool goal) const
    {
      out.image = {};
      out.proprio_dim = 2;
      out.resize(size());
      for (int i = 0; i < size(); ++i)
      {
        const auto& t = tasks[static_cast<size_t>(i)];
        out.proprioOf(i)[0] = static_cast<float>(goal ? t.goal[0] : pos[static_cast<size_t>(i)].x());
        out.proprioOf(i)[1] = static_cast<float>(goal ? t.goal[1] : pos[static_cast<size_t>(i)].y());
      }
    }
    void goals(env::ObservationBatch& out) override { fill(out, true); }
    void observe(env::ObservationBatch& out) override { fill(out, false); }
    void step(const env::BatchMatrix& a) override
    {
      for (int i = 0; i < size(); ++i)
      {
        if (!std::isfinite(a(i, 0)) || !std::isfinite(a(i, 1)))
          throw std::runtime_error("plane: a non-finite action");
        pos[static_cast<size_t>(i)] = inside(pos[static_cast<size_t>(i)] + clampStep(a(i, 0), a(i, 1)));
      }
    }
    std::array<double, 2> position(int i) const override
    {
      return {pos[static_cast<size_t>(i)].x(), pos[static_cast<size_t>(i)].y()};
    }
    double goalDistance(int i) const override
    {
      const auto& t = tasks[static_cast<size_t>(i)];
      return (pos[static_cast<size_t>(i)] - Eigen::Vector2d(t.goal[0], t.goal[1])).norm();
    }
    std::vector<env::Task> tasks;
    std::vector<Eigen::Vector2d> pos;
  };
  std::vector<env::Task> tasks_;
};

envs::EnvEntry planeEntry()
{
  envs::EnvEntry e;
  e.name = "plane";
  e.summary = "a point on an open 10 x 10 plane (test toy)";
  e.check_training = [](const train::TrainConfig& c, const ConfigNode& root) {
    if (c.model.encoder != "ant_mlp")
      root.child("model").fail("encoder", "= " + c.model.encoder + ": the plane is observed as a state (ant_mlp)");
  };
  e.data_source = [](const train::TrainConfig& c, const std::string&, const train::CheckpointMeta*) {
    return std::make_unique<PlaneData>(c);
  };
  e.io = [](const nlohmann::json&, const data::Normalizer&, const plan::MpcUnits&) {
    return std::make_shared<PlaneIo>();
  };
  e.tasks = [](const ConfigNode& n, const std::string&, const nlohmann::json&, env::EvalProtocol& p,
               nlohmann::json& resolved) {
    const int episodes = static_cast<int>(n.getInt("episodes", 20, 1, 1000));
    const uint64_t seed = static_cast<uint64_t>(n.getInt("seed", 5, 0, 1000000));
    p.max_steps = static_cast<int>(n.getInt("max_steps", 30, 1, 1000));
    p.replan_every = static_cast<int>(n.getInt("replan_every", 2, 1, 1000));
    p.batch_envs = static_cast<int>(n.getInt("batch_envs", 8, 1, 1000));
    p.record_paths = 2;
    resolved = {{"eval", {{"episodes", episodes}, {"seed", seed}, {"max_steps", p.max_steps}}}};
    return std::make_unique<PlaneTasks>(episodes, seed);
  };
  return e;
}

// ---------------------------------------------------------------------------------------------------------------
// The toy method, "straight_line": a 2 x 2 gain W, trained so that W (o_{t+1} - o_t) predicts the action a_t (a
// linear inverse model, near the identity on the open plane); its agent steps by W (goal - position), which heads
// for the goal. It reads positions, which the plane's observations are.
struct GainNet : torch::nn::Module
{
  GainNet() { w = register_parameter("w", torch::zeros({2, 2})); }
  torch::Tensor w;
};

class StraightLineLearner : public train::Learner
{
public:
  StraightLineLearner() : optimizer_(net_.parameters(), torch::optim::AdamOptions(0.01)) {}
  std::string method() const override { return "straight_line"; }
  train::LossTerms step(const train::TrainBatch& b, double lr) override
  {
    const int64_t T = b.actions.size(0) + 1, B = b.actions.size(1);
    const auto o = b.obs.view({T, B, 2});
    const auto moved = o.slice(0, 1) - o.slice(0, 0, T - 1);
    auto loss = (torch::matmul(moved, net_.w.t()) - b.actions).pow(2).mean();
    for (auto& g : optimizer_.param_groups())
      static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
    optimizer_.zero_grad();
    loss.backward();
    optimizer_.step();
    return {{"total", loss.detach()}};
  }
  void save(const std::string& path, const train::CheckpointMeta& meta) override
  {
    train::saveCheckpoint(path, parts(), meta);
  }
  train::CheckpointMeta restore(const std::string& path) override { return train::loadCheckpoint(path, parts(), true); }

private:
  train::CheckpointParts parts() { return {{{"policy", &net_, true}}, {{"optimizer", &optimizer_}}}; }
  GainNet net_;
  torch::optim::Adam optimizer_;
};

class StraightLine : public agent::Agent
{
public:
  explicit StraightLine(const std::string& checkpoint)
  {
    GainNet net;
    train::loadCheckpoint(checkpoint, {{{"policy", &net, true}}, {}}, false);
    const auto w = net.w.detach();
    w_ << w[0][0].item<double>(), w[0][1].item<double>(), w[1][0].item<double>(), w[1][1].item<double>();
  }
  std::string method() const override { return "straight_line"; }
  void reset(const std::vector<uint64_t>&) override {}
  void setGoals(const agent::ObservationBatch& g) override { goals_ = g.proprio; }
  env::BatchMatrix act(const agent::ObservationBatch& obs, int, int) override
  {
    env::BatchMatrix a(obs.n, 2);
    for (int i = 0; i < obs.n; ++i)
    {
      const Eigen::Vector2d to_goal(goals_[2 * i] - obs.proprio[2 * i], goals_[2 * i + 1] - obs.proprio[2 * i + 1]);
      const Eigen::Vector2d d = w_ * to_goal;
      const Eigen::Vector2d step = clampStep(d.x(), d.y());
      a(i, 0) = step.x(), a(i, 1) = step.y();
    }
    return a;
  }
  void retain(const std::vector<int64_t>& rows) override
  {
    std::vector<float> kept;
    for (auto r : rows)
      kept.insert(kept.end(), goals_.begin() + 2 * r, goals_.begin() + 2 * r + 2);
    goals_ = kept;
  }
  const agent::ActTiming& lastTiming() const override { return timing_; }
  nlohmann::json describe() const override
  {
    return {{"method", "straight_line"}, {"gain", {w_(0, 0), w_(0, 1), w_(1, 0), w_(1, 1)}}};
  }

private:
  Eigen::Matrix2d w_;
  std::vector<float> goals_;
  agent::ActTiming timing_;
};

const bool kToysRegistered = [] {
  envs::registry().add(planeEntry());
  methods::MethodEntry line;
  line.name = "straight_line";
  line.summary = "head for the goal through a learnt gain (test toy)";
  line.make_agent = [](const methods::AgentRequest& r) { return std::make_unique<StraightLine>(r.checkpoint); };
  line.make_learner = [](const train::TrainConfig&, train::TrainingDataSource&) {
    return std::make_unique<StraightLineLearner>();
  };
  methods::registry().add(line);
  return true;
}();

train::TrainConfig planeConfig()
{
  auto root = ConfigNode::loadString(R"(
name: plane
env: plane
data: {generate: in-memory}
loader: {window: 6, batch_size: 32}
model: {encoder: ant_mlp, predictor: ant_mlp, proprio_dim: 0, action_dim: 2, hidden: 64}
optim: {base_lr: 0.003, epochs: 1, extra_epoch: false, max_steps: 1500}
run: {seed: 3, threads: 1, log_every: 500, checkpoint_every: 1500, channels_last: false}
probe: {enabled: false}
)", "plane.yaml");
  auto c = train::TrainConfig::fromConfig(root, ".");
  root.checkNoUnknownKeys();
  return c;
}

const char* kPlaneEval = "planner: {num_samples: 200, max_horizon: 12, max_step: 1.0, lambda: 0.005, noise_sigma: 1.0}\n"
                         "eval: {episodes: 16, max_steps: 30, replan_every: 2}\n";

/// Drives the plane's point from `pos` toward `goal` through the controller, one tick per step as the controller
/// node does (the observation is the position; a state environment's goal is its state). Returns the distance left
/// when it got there or after `ticks` ticks.
double driveWithController(control::MpcController& ctrl, Eigen::Vector2d pos, const Eigen::Vector2d& goal, int ticks)
{
  const auto set = ctrl.setGoal({}, std::array<double, 2>{goal.x(), goal.y()},
                                {static_cast<float>(goal.x()), static_cast<float>(goal.y())});
  EXPECT_TRUE(set.success) << set.message;
  for (int t = 0; t < ticks && (pos - goal).norm() >= kSuccess; ++t)
  {
    const auto out = ctrl.tick(nullptr, 0, {static_cast<float>(pos.x()), static_cast<float>(pos.y())});
    EXPECT_TRUE(out.active) << out.error;
    if (!out.active)
      break;
    EXPECT_EQ(out.command, out.action);  // the plane commands its displacements as they are
    pos = inside(pos + clampStep(out.action[0], out.action[1]));
  }
  return (pos - goal).norm();
}

TEST(Architecture, AToyEnvironmentTrainsPlansAndEvaluatesThroughTheGenericStages)
{
  test::TempDir dir;
  train::Trainer trainer(planeConfig(), dir.file("run"), false);  // the data source comes from the registry
  EXPECT_EQ(trainer.run().steps, 1500);
  const auto meta = train::readCheckpointMeta(dir.file("run/checkpoint.pt"));
  EXPECT_EQ(meta.env, "plane");
  EXPECT_EQ(meta.method, "pldm");
  EXPECT_EQ(meta.config.at("plane").at("side").get<double>(), kSide);

  const auto root = ConfigNode::loadString(kPlaneEval, "plane_eval.yaml");
  const auto report = eval::evaluateCheckpoint(dir.file("run/checkpoint.pt"), root, ".", {});
  EXPECT_EQ(report.at("env"), "plane");
  EXPECT_EQ(report.at("method"), "pldm");
  EXPECT_EQ(report.at("episodes").get<int>(), 16);
  EXPECT_EQ(report.at("agent").at("planner").at("num_samples").get<int>(), 200);
  // 15 re-plans of 2 batches; the planner steers the point with a model it learnt from random walks alone (100 %
  // with training seeds 3, 4 and 5).
  EXPECT_EQ(report.at("replan_calls").get<int>(), 30);
  EXPECT_GE(report.at("success_rate").get<double>(), 0.75) << report.at("success_rate");
  EXPECT_EQ(report.at("episode_results")[0].at("path").size(), 31u);

  // The controller behind the ROS node plans through the same checkpoint, from state observations alone.
  control::MpcSettings s;
  s.planner = plan::MppiConfig::fromConfig(root.child("planner"));
  s.horizon = 12;
  s.replan_every = 2;
  control::MpcController ctrl(s);
  const auto loaded = ctrl.loadCheckpoint(dir.file("run/checkpoint.pt"));
  ASSERT_TRUE(loaded.success) << loaded.message;
  const auto no_state = ctrl.setGoal({}, std::nullopt);
  EXPECT_NE(no_state.message.find("a plane target is a state of 2 values, and none was given"), std::string::npos)
      << no_state.message;
  EXPECT_LT(driveWithController(ctrl, {2.0, 2.0}, {7.0, 6.0}, 30), kSuccess);
  EXPECT_TRUE(std::isfinite(ctrl.tick(nullptr, 0, {7.0f, 6.0f}).latent_distance));
}

train::TrainConfig lineConfig()
{
  auto root = ConfigNode::loadString(R"(
name: line
env: plane
method: straight_line
data: {generate: in-memory}
loader: {window: 4, batch_size: 16}
optim: {base_lr: 0.8, epochs: 1, extra_epoch: false, max_steps: 200}   # a peak LR of 0.05 at batch 16
run: {seed: 1, threads: 1, log_every: 100, checkpoint_every: 100}
)", "line.yaml");
  auto c = train::TrainConfig::fromConfig(root, ".");
  root.checkNoUnknownKeys();
  return c;
}

TEST(Architecture, AMethodOfItsOwnTrainsAndRunsThroughTheSameTrainerAndEvaluator)
{
  test::TempDir dir;
  // The generic trainer runs the method's learner: its schedule, logs and checkpoints, with the method recorded.
  train::Trainer trainer(lineConfig(), dir.file("line"), false);
  const auto result = trainer.run();
  EXPECT_EQ(result.steps, 200);
  EXPECT_LT(result.final_losses.at("total"), 0.01);
  const std::string ck = dir.file("line/checkpoint.pt");
  EXPECT_EQ(train::readCheckpointMeta(ck).method, "straight_line");
  const auto loaded = test::errorOf([&] { train::loadModel(ck); });
  EXPECT_NE(loaded.find("method `straight_line`"), std::string::npos) << loaded;
  // Resuming it as another method is refused by name.
  const auto other = test::errorOf([&] { train::Trainer(planeConfig(), dir.file("line"), true); });
  EXPECT_NE(other.find("a checkpoint of method `straight_line`, but the config trains method `pldm`"),
            std::string::npos) << other;

  // The evaluator builds the method's agent from its checkpoint; the learnt gain is near the identity.
  const auto root = ConfigNode::loadString("eval: {episodes: 16, max_steps: 30}\n", "line_eval.yaml");
  const auto report = eval::evaluateCheckpoint(ck, root, ".", {});
  EXPECT_EQ(report.at("method"), "straight_line");
  const auto gain = report.at("agent").at("gain");
  EXPECT_NEAR(gain[0].get<double>(), 1.0, 0.1);
  EXPECT_NEAR(gain[1].get<double>(), 0.0, 0.1);
  EXPECT_DOUBLE_EQ(report.at("success_rate").get<double>(), 1.0);  // the plane has no walls
  EXPECT_EQ(report.at("replan_calls").get<int>(), 0);                // a policy plans nothing
  // One eval config serves every method: PLDM's planner section is validated by PLDM and ignored by this one, and
  // a typo in it is rejected before anything runs, whichever method is evaluated.
  EXPECT_NO_THROW(eval::evaluateCheckpoint(ck, ConfigNode::loadString(kPlaneEval, "e.yaml"), ".", {}));
  const auto stray = test::errorOf([&] {
    eval::evaluateCheckpoint(ck, ConfigNode::loadString("planner: {num_sampels: 5}\neval: {episodes: 2}\n", "e.yaml"),
                             ".", {});
  });
  EXPECT_NE(stray.find("num_sampels"), std::string::npos) << stray;
  EXPECT_NE(stray.find("is a plane checkpoint of straight_line"), std::string::npos) << stray;

  // The controller behind the ROS node runs the method's agent: to goals, one observation per tick; avoidance,
  // which needs a world model to plan with, is refused by name.
  control::MpcController ctrl{control::MpcSettings()};
  const auto swapped = ctrl.loadCheckpoint(ck);
  ASSERT_TRUE(swapped.success) << swapped.message;
  EXPECT_NE(swapped.message.find("method straight_line"), std::string::npos) << swapped.message;
  const auto summary = nlohmann::json::parse(ctrl.summaryJson());
  EXPECT_EQ(summary.at("method"), "straight_line");
  EXPECT_EQ(summary.at("agent").at("method"), "straight_line");
  const auto avoid = ctrl.setAvoid({}, std::nullopt, false, {5.0f, 5.0f});
  EXPECT_FALSE(avoid.success);
  EXPECT_NE(avoid.message.find("goal-conditioned policy"), std::string::npos) << avoid.message;
  EXPECT_LT(driveWithController(ctrl, {1.0, 8.0}, {8.0, 2.0}, 12), kSuccess);  // 9.2 apart: 10 steps of at most 1
  const auto out = ctrl.tick(nullptr, 0, {8.0f, 2.0f});
  EXPECT_FALSE(out.replanned);
  EXPECT_TRUE(std::isnan(out.latent_distance));  // a policy has no latent distance to report
  const auto wrong = ctrl.tick(nullptr, 0, {8.0f});
  EXPECT_FALSE(wrong.active);
  EXPECT_NE(wrong.error.find("1 proprio values given; the plane model needs 2"), std::string::npos) << wrong.error;
}

TEST(Architecture, ASweepComparesMethodsOnAnyEnvironment)
{
  test::TempDir dir;
  std::ofstream(dir.file("pldm.yaml")) << "env: plane\ndata: {generate: in-memory}\nloader: {window: 6, batch_size: 32}\n"
                                          "model: {encoder: ant_mlp, predictor: ant_mlp, proprio_dim: 0, action_dim: 2, "
                                          "hidden: 64}\noptim: {base_lr: 0.003, epochs: 1, extra_epoch: false}\n"
                                          "run: {channels_last: false}\nprobe: {enabled: false}\n";
  std::ofstream(dir.file("line.yaml")) << "env: plane\nmethod: straight_line\ndata: {generate: in-memory}\n"
                                          "loader: {window: 4, batch_size: 16}\noptim: {base_lr: 0.8, epochs: 1, "
                                          "extra_epoch: false}\n";
  std::ofstream(dir.file("pldm_eval.yaml")) << kPlaneEval;
  std::ofstream(dir.file("line_eval.yaml")) << "eval: {episodes: 16, max_steps: 30}\n";
  std::ofstream(dir.file("compare.yaml"))
      << "name: compare\nknob: training steps\nseeds: [3]\nepisodes: 8\n"
         "methods:\n  - {name: pldm, train: pldm.yaml, eval: pldm_eval.yaml}\n"
         "  - {name: straight_line, train: line.yaml, eval: line_eval.yaml}\n"
         "points:\n  - {label: \"200\", train: {optim: {max_steps: 200}}}\n";
  eval::SweepOptions o;
  o.output_dir = dir.file("out");
  const auto r = eval::runSweep(eval::ExperimentConfig::fromFile(dir.file("compare.yaml")), o);
  ASSERT_TRUE(r.at("complete").get<bool>());
  ASSERT_EQ(r.at("methods").size(), 2u);
  EXPECT_EQ(r.at("methods")[1].at("name"), "straight_line");
  EXPECT_DOUBLE_EQ(r.at("methods")[1].at("points")[0].at("success_mean").get<double>(), 1.0);
  EXPECT_EQ(r.at("points"), r.at("methods")[0].at("points"));
  for (const char* m : {"pldm", "straight_line"})
  {
    const auto ej = nlohmann::json::parse(std::ifstream(dir.file(std::string("out/") + m + "/200/seed3/eval.json")));
    EXPECT_EQ(ej.at("method"), m);
    EXPECT_EQ(ej.at("episodes"), 8);
  }
  EXPECT_NE(eval::resultsMarkdown(r).find("| 200 | straight_line | 100.0"), std::string::npos)
      << eval::resultsMarkdown(r);
  // A method whose training config trains another one is named.
  std::ofstream(dir.file("bad.yaml")) << "name: bad\nknob: k\nmethods:\n  - {name: pldm, train: line.yaml, eval: "
                                         "line_eval.yaml}\npoints:\n  - {label: a}\n";
  const auto bad = test::errorOf([&] { eval::ExperimentConfig::fromFile(dir.file("bad.yaml")); });
  EXPECT_NE(bad.find("trains method straight_line"), std::string::npos) << bad;
}

TEST(Architecture, ATrainingConfigNamesARegisteredTrainedMethod)
{
  const auto error = [](const std::string& method) {
    return test::errorOf([&] {
      train::TrainConfig::fromConfig(ConfigNode::loadString("env: plane\nmethod: " + method +
                                                            "\ndata: {generate: x}\n", "m.yaml"), ".");
    });
  };
  EXPECT_NE(error("gcbc").find("method = gcbc is not a registered method (registered: pldm"), std::string::npos)
      << error("gcbc");
}

TEST(Architecture, ATrainingConfigsEvalConfigGoesIntoTheCheckpointAsTheRecommendedSettings)
{
  test::TempDir dir;
  std::ofstream(dir.file("eval.yaml")) << "planner: {num_samples: 77, max_horizon: 9}\neval: {episodes: 3}\n";
  const auto read = [&](const std::string& extra) {
    return train::TrainConfig::fromConfig(
        ConfigNode::loadString("env: plane\ndata: {generate: in-memory}\nmodel: {encoder: ant_mlp, predictor: "
                               "ant_mlp, proprio_dim: 0, action_dim: 2}\n" + extra, dir.file("t.yaml")),
        dir.file("."));
  };
  const auto c = read("eval_config: eval.yaml\n");  // relative to the training config's folder
  EXPECT_EQ(c.recommended.at("planner").at("num_samples"), 77);
  EXPECT_EQ(c.toJson().at("recommended").at("planner").at("max_horizon"), 9);
  EXPECT_FALSE(read("").toJson().contains("recommended")) << "a config without one keeps its resolved form";
  const auto missing = test::errorOf([&] { read("eval_config: nowhere.yaml\n"); });
  EXPECT_NE(missing.find("eval_config"), std::string::npos) << missing;
  EXPECT_NE(missing.find("no such file"), std::string::npos) << missing;
  const auto bad = test::errorOf([&] {
    std::ofstream(dir.file("bad.yaml")) << "planner: {num_samples: 0}\n";
    read("eval_config: bad.yaml\n");
  });
  EXPECT_NE(bad.find("num_samples"), std::string::npos) << bad;
  const auto policy = test::errorOf([&] { read("method: straight_line\neval_config: eval.yaml\n"); });
  EXPECT_NE(policy.find("method straight_line has no eval settings to recommend"), std::string::npos) << policy;
}

TEST(Architecture, UnregisteredNamesAreNamedWithTheRegisteredOnes)
{
  const auto env = test::errorOf([] { envs::registry().at("moon_base"); });
  EXPECT_NE(env.find("environment `moon_base` is not registered"), std::string::npos) << env;
  EXPECT_NE(env.find("two_rooms"), std::string::npos) << env;
  EXPECT_NE(env.find("plane"), std::string::npos) << env;
  const auto method = test::errorOf([] { methods::registry().at("gcbc_v9"); });
  EXPECT_NE(method.find("method `gcbc_v9` is not registered (registered: pldm"), std::string::npos) << method;
}

/// Every source file outside the environments' own folders and files.
std::vector<std::filesystem::path> genericSources()
{
  std::vector<std::filesystem::path> out;
  for (const char* root : {"src", "include/pldm"})
    for (const auto& f : std::filesystem::recursive_directory_iterator(test::source(root)))
    {
      const std::string p = f.path().string();
      const std::string name = f.path().filename().string();
      const bool own = p.find("/envs/") != std::string::npos || name.rfind("two_rooms", 0) == 0 ||
                       name.rfind("point_maze", 0) == 0 || name.rfind("maze", 0) == 0 ||
                       name.find("_maze_") != std::string::npos;
      if (f.is_regular_file() && !own && (f.path().extension() == ".cpp" || f.path().extension() == ".h"))
        out.push_back(f.path());
    }
  return out;
}

TEST(Architecture, NoCodeOutsideAnEnvironmentsOwnFilesComparesEnvironmentNames)
{
  // `x == "two_rooms"`, `"point_maze" != y`, `getEnum("env", ...)`: the branches the registry replaces.
  const std::regex cmp(R"re((==|!=)\s*"(two_rooms|point_maze)"|"(two_rooms|point_maze)"\s*(==|!=)|getEnum\("env")re");
  std::vector<std::string> hits;
  const auto files = genericSources();
  ASSERT_GT(files.size(), 50u);
  for (const auto& f : files)
  {
    std::ifstream in(f);
    std::string line;
    for (int n = 1; std::getline(in, line); ++n)
      if (std::regex_search(line, cmp))
        hits.push_back(f.string() + ":" + std::to_string(n) + ": " + line);
  }
  for (const auto& h : hits)
    ADD_FAILURE() << h;
  // The scan does find a comparison where there is one.
  EXPECT_TRUE(std::regex_search(std::string(R"re(if (cfg.env == "point_maze"))re"), cmp));
}

}  // namespace
}  // namespace pldm
