#include "pldm/methods/hiql/hiql.h"

#include "pldm/common/config.h"
#include "pldm/train/data_source.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <set>
#include <string>
#include <vector>

namespace pldm
{
namespace methods
{
namespace
{
torch::Tensor vec(std::vector<float> v)
{
  return torch::tensor(v);
}

/// Trajectories of 2-d states (t / 10, trajectory / 2) with actions (sin t, cos t), stored back to back.
class TinyFrames : public train::FrameSource
{
public:
  explicit TinyFrames(const std::vector<int64_t>& lengths)
  {
    std::vector<float> s, a;
    starts_.push_back(0);
    for (size_t k = 0; k < lengths.size(); ++k)
    {
      for (int64_t t = 0; t < lengths[k]; ++t)
      {
        s.insert(s.end(), {0.1f * static_cast<float>(t), 0.5f * static_cast<float>(k)});
        a.insert(a.end(), {std::sin(static_cast<float>(t)), std::cos(static_cast<float>(t))});
      }
      starts_.push_back(starts_.back() + lengths[k]);
    }
    states_ = torch::tensor(s).view({-1, 2});
    actions_ = torch::tensor(a).view({-1, 2});
  }

  const std::vector<int64_t>& trajectoryStarts() const override { return starts_; }
  void frames(const std::vector<int64_t>& rows, const torch::Device& device, bool, torch::Tensor& obs,
              torch::Tensor& proprio) override
  {
    obs = torch::Tensor();
    proprio = states_.index_select(0, torch::tensor(rows, torch::kLong)).to(device);
  }
  torch::Tensor actions(const std::vector<int64_t>& rows) const override
  {
    return actions_.index_select(0, torch::tensor(rows, torch::kLong));
  }
  int channels() const override { return 0; }
  int imageSize() const override { return 0; }
  int proprioDim() const override { return 2; }
  int actionDim() const override { return 2; }

private:
  std::vector<int64_t> starts_;
  torch::Tensor states_, actions_;
};

const GcShapes kShapes{0, 0, 2, 2};

std::shared_ptr<GcMethod> tinyHiql(const std::string& extra = "")
{
  torch::manual_seed(0);
  const auto node = ConfigNode::loadString("encoder: none\nhidden: 16\ndepth: 2\nsubgoal_steps: 3\ntau: 0.25\n" + extra,
                                           "hiql.yaml");
  return hiqlSpec().make(hiqlSpec().read(node), kShapes);
}

torch::Tensor namedParam(torch::nn::Module& m, const std::string& name)
{
  const auto named = m.named_parameters();
  const auto* p = named.find(name);
  if (!p)
    throw std::logic_error("no parameter " + name);
  return *p;
}

std::set<const void*> ids(const std::vector<torch::Tensor>& ts)
{
  std::set<const void*> out;
  for (const auto& t : ts)
    out.insert(t.unsafeGetTensorImpl());
  return out;
}

std::string readError(const std::string& yaml)
{
  try
  {
    hiqlSpec().read(ConfigNode::loadString(yaml, "hiql.yaml"));
  }
  catch (const ConfigError& e)
  {
    return e.what();
  }
  return "";
}

GoalMix futureOnly()
{
  return GoalMix{};  // p_trajgoal 1, uniform
}
}  // namespace

// ----- pure functions ------------------------------------------------------------------------------------------------

TEST(HiqlLoss, IvlAdvantageAndValueLossByHand)
{
  // Row 0: r = -1, m = 1; row 1 (at the goal): r = 0, m = 0. discount 0.5, expectile 0.7.
  const auto v1 = vec({0.f, -1.f}), v2 = vec({0.5f, -2.f});
  const auto vn1 = vec({-1.f, -2.f}), vn2 = vec({-3.f, -1.f});
  const auto vb1 = vec({-2.f, 1.f}), vb2 = vec({-4.f, 3.f});
  const auto r = vec({-1.f, 0.f}), m = vec({1.f, 0.f});
  // Row 0: q = -1 + 0.5 min(-1, -3) = -2.5, adv = -2.5 - (-2 - 4) / 2 = 0.5 (weight 0.7).
  // Row 1: q = 0, adv = 0 - (1 + 3) / 2 = -2 (weight 0.3).
  const auto adv = hiqlIvlAdvantage(vn1, vn2, vb1, vb2, r, m, 0.5);
  EXPECT_TRUE(torch::allclose(adv, vec({0.5f, -2.f})));
  // Head 1: q1 = (-1 + 0.5 * -1, 0) = (-1.5, 0): (0.7 (-1.5 - 0)^2 + 0.3 (0 + 1)^2) / 2 = (1.575 + 0.3) / 2 = 0.9375.
  // Head 2: q2 = (-1 + 0.5 * -3, 0) = (-2.5, 0): (0.7 (-2.5 - 0.5)^2 + 0.3 (0 + 2)^2) / 2 = (6.3 + 1.2) / 2 = 3.75.
  const auto loss = hiqlValueLoss(v1, v2, vn1, vn2, vb1, vb2, r, m, 0.5, 0.7);
  EXPECT_NEAR(loss.item<double>(), 0.9375 + 3.75, 1e-5);
}

TEST(HiqlLoss, ValueLossWeightsAZeroAdvantageByTheExpectile)
{
  // adv = -1 + 1 * 1 * min(0, 0) - (-1 + -1) / 2 = 0: the weight is the expectile (as |tau - 1(adv < 0)|).
  // q_k = -1, v_k = 1: each head gives 0.9 * (-1 - 1)^2 = 3.6.
  const auto one = vec({1.f}), zero = vec({0.f}), minus = vec({-1.f});
  const auto loss = hiqlValueLoss(one, one, zero, zero, minus, minus, minus, one, 1.0, 0.9);
  EXPECT_NEAR(loss.item<double>(), 7.2, 1e-5);
}

TEST(HiqlLoss, ValueLossGradientReachesOnlyTheOnlineHeads)
{
  // The same numbers as above; dL/dv1_b = -2 w_b (q1_b - v1_b) / B: row 0 -2 * 0.7 * -1.5 / 2 = 1.05,
  // row 1 -2 * 0.3 * (0 + 1) / 2 = -0.3. dL/dv2: row 0 -2 * 0.7 * -3 / 2 = 2.1, row 1 -2 * 0.3 * 2 / 2 = -0.6.
  auto v1 = vec({0.f, -1.f}).requires_grad_(), v2 = vec({0.5f, -2.f}).requires_grad_();
  auto vn1 = vec({-1.f, -2.f}).requires_grad_(), vn2 = vec({-3.f, -1.f}).requires_grad_();
  auto vb1 = vec({-2.f, 1.f}).requires_grad_(), vb2 = vec({-4.f, 3.f}).requires_grad_();
  const auto r = vec({-1.f, 0.f}), m = vec({1.f, 0.f});
  hiqlValueLoss(v1, v2, vn1, vn2, vb1, vb2, r, m, 0.5, 0.7).backward();
  EXPECT_TRUE(torch::allclose(v1.grad(), vec({1.05f, -0.3f})));
  EXPECT_TRUE(torch::allclose(v2.grad(), vec({2.1f, -0.6f})));
  for (const auto& t : {vn1, vn2, vb1, vb2})
    EXPECT_FALSE(t.grad().defined());
}

TEST(HiqlLoss, LengthNormalizeGivesRowsOfLengthSqrtWidth)
{
  // (3, 4) has length 5: (3, 4) / 5 * sqrt(2); (0, -2) becomes (0, -sqrt(2)).
  const auto x = torch::tensor({3.f, 4.f, 0.f, -2.f}).view({2, 2});
  const auto y = hiqlLengthNormalize(x);
  const float r2 = std::sqrt(2.f);
  EXPECT_TRUE(torch::allclose(y, torch::tensor({0.6f * r2, 0.8f * r2, 0.f, -r2}).view({2, 2})));
  // Width 10: every row has length sqrt(10) whatever its scale.
  const auto z = hiqlLengthNormalize(torch::randn({5, 10}) * 7.0);
  EXPECT_TRUE(torch::allclose(z.norm(2, {1}), torch::full({5}, std::sqrt(10.f)), 1e-5, 1e-5));
}

TEST(HiqlLoss, ActorLossIsTheWeightedNegativeLogLikelihood)
{
  // -(1 * -0.5 + 2 * -1.5) / 2 = 1.75; d/dlog_prob = -w / B = (-0.5, -1); the weights get no gradient.
  auto w = vec({1.f, 2.f}).requires_grad_(), lp = vec({-0.5f, -1.5f}).requires_grad_();
  const auto loss = hiqlActorLoss(w, lp);
  EXPECT_NEAR(loss.item<double>(), 1.75, 1e-6);
  loss.backward();
  EXPECT_TRUE(torch::allclose(lp.grad(), vec({-0.5f, -1.f})));
  EXPECT_FALSE(w.grad().defined());
  // With awrWeights: adv (0, 1), alpha 2 gives (1, e^2); and a huge advantage is capped at 100.
  const auto aw = awrWeights(vec({0.f, 1.f, 10.f}), 2.0);
  EXPECT_TRUE(torch::allclose(aw, vec({1.f, std::exp(2.f), 100.f})));
}

// ----- the high actor's goals ----------------------------------------------------------------------------------------

TEST(HiqlHighGoals, RandomGoalsTargetTheTrajectoryAhead)
{
  // Trajectories 0-4, 5-11, 12-19; subgoal 3 rows ahead, capped at the trajectory's last row.
  const GoalSampler sampler({0, 5, 12, 20});
  const GoalMix mix{0.0, 0.0, 1.0};  // random goals only
  Rng rng(1);
  const std::vector<int64_t> states = {0, 3, 5, 10, 12, 18};
  const std::vector<int64_t> ahead = {3, 4, 8, 11, 15, 19};
  for (int rep = 0; rep < 50; ++rep)
  {
    const auto h = hiqlHighGoals(sampler, states, mix, 3, 0.99, rng);
    ASSERT_EQ(h.goals.size(), states.size());
    EXPECT_EQ(h.targets, ahead);
    for (const int64_t g : h.goals)
    {
      EXPECT_GE(g, 0);
      EXPECT_LT(g, 20);
    }
  }
}

TEST(HiqlHighGoals, FutureGoalsCapTheTargetAtTheGoal)
{
  const GoalSampler sampler({0, 5, 12, 20});
  Rng rng(2);
  const std::vector<int64_t> states = {0, 3, 5, 10, 12, 18};
  std::set<int64_t> seen_from_0;
  for (int rep = 0; rep < 400; ++rep)
  {
    const auto h = hiqlHighGoals(sampler, states, futureOnly(), 3, 0.99, rng);
    for (size_t i = 0; i < states.size(); ++i)
    {
      const int64_t s = states[i], g = h.goals[i];
      ASSERT_GT(g, s);
      ASSERT_LE(g, sampler.finalRow(s));
      EXPECT_EQ(h.targets[i], std::min(s + 3, g)) << "state " << s << " goal " << g;
    }
    seen_from_0.insert(h.goals[0]);
  }
  // From row 0 the goals 1-4 all occur: targets 1 and 2 (the goal itself) and 3 (capped by the subgoal steps).
  EXPECT_EQ(seen_from_0, (std::set<int64_t>{1, 2, 3, 4}));
  // Explicitly: row 10's only future row is 11, so goal and target are 11.
  const auto h = hiqlHighGoals(sampler, {10}, futureOnly(), 3, 0.99, rng);
  EXPECT_EQ(h.goals[0], 11);
  EXPECT_EQ(h.targets[0], 11);
}

TEST(HiqlHighGoals, DrawsInTheReferenceOrder)
{
  // Per state: u, then the random row or the future row; the same draws by hand must give the same rows.
  const GoalSampler sampler({0, 30, 70, 100});
  const GoalMix mix{0.0, 0.4, 0.6, true};
  std::vector<int64_t> states;
  for (int64_t r = 0; r < 99; r += 7)
    states.push_back(r);
  Rng a(42), b(42);
  const auto h = hiqlHighGoals(sampler, states, mix, 5, 0.9, a);
  int random = 0;
  for (size_t i = 0; i < states.size(); ++i)
  {
    const int64_t s = states[i];
    const double u = b.uniform();
    int64_t g, t;
    if (u < 0.6)
    {
      g = sampler.sampleAny(b);
      t = std::min(s + 5, sampler.finalRow(s));
      ++random;
    }
    else
    {
      g = sampler.sampleFuture(s, true, 0.9, b);
      t = std::min(s + 5, g);
    }
    EXPECT_EQ(h.goals[i], g) << i;
    EXPECT_EQ(h.targets[i], t) << i;
  }
  EXPECT_GT(random, 0);
  EXPECT_LT(random, static_cast<int>(states.size()));
  // Nothing else was drawn: both streams are at the same place.
  EXPECT_EQ(a.nextU64(), b.nextU64());
}

TEST(HiqlHighGoals, CurrentGoalsAreTheirOwnSubgoal)
{
  const GoalSampler sampler({0, 5, 12, 20});
  GoalMix mix{1.0, 0.0, 0.0};  // current-state goals only
  Rng rng(3);
  const auto h = hiqlHighGoals(sampler, {0, 6, 13}, mix, 3, 0.99, rng);
  EXPECT_EQ(h.goals, (std::vector<int64_t>{0, 6, 13}));
  EXPECT_EQ(h.targets, (std::vector<int64_t>{0, 6, 13}));
  // A mixture: every goal is the state (target itself), or a future row with the capped target.
  mix.p_curgoal = 0.5;
  mix.p_trajgoal = 0.5;
  int current = 0;
  for (int rep = 0; rep < 200; ++rep)
  {
    const auto m = hiqlHighGoals(sampler, {5}, mix, 3, 0.99, rng);
    if (m.goals[0] == 5)
    {
      EXPECT_EQ(m.targets[0], 5);
      ++current;
    }
    else
      EXPECT_EQ(m.targets[0], std::min<int64_t>(8, m.goals[0]));
  }
  EXPECT_NEAR(current, 100, 30);  // binomial(200, 0.5): sd ~7
}

// ----- the method ----------------------------------------------------------------------------------------------------

TEST(Hiql, ActReturnsOneActionPerObservation)
{
  auto m = tinyHiql();
  Frames obs, goals;
  obs.vec = torch::randn({5, 2});
  goals.vec = torch::randn({5, 2});
  torch::NoGradGuard ng;
  const auto a = m->act(obs, goals);
  EXPECT_EQ(a.sizes().vec(), (std::vector<int64_t>{5, 2}));
  EXPECT_TRUE(torch::isfinite(a).all().item<bool>());
}

TEST(Hiql, LossesAreFiniteAndEachReachesOnlyItsOwnParameters)
{
  auto m = tinyHiql();
  TinyFrames frames({6, 9, 12});
  const GoalSampler sampler(frames.trajectoryStarts());
  GcBatch b(sampler, frames, 7, 16, torch::ones({2}), torch::kCPU, false);
  const auto terms = m->losses(b);

  std::vector<std::string> names;
  for (const auto& t : terms)
    names.push_back(t.name);
  EXPECT_EQ(names, (std::vector<std::string>{"value", "low_actor", "high_actor", "v_mean", "adv_mean"}));

  std::vector<torch::Tensor> targets, all;
  for (const auto& p : m->named_parameters())
  {
    all.push_back(p.value());
    if (p.key().rfind("target_value.", 0) == 0)
      targets.push_back(p.value());
  }
  ASSERT_FALSE(targets.empty());
  const auto target_ids = ids(targets);
  for (const auto& p : m->trainable())
    EXPECT_EQ(target_ids.count(p.unsafeGetTensorImpl()), 0u) << "a target parameter is trainable";
  EXPECT_EQ(m->trainable().size() + targets.size(), all.size());

  const auto phi = ids(m->named_children()["goal_rep"]->parameters());
  for (const auto& t : terms)
  {
    ASSERT_EQ(t.value.dim(), 0) << t.name;
    EXPECT_TRUE(std::isfinite(t.value.item<double>())) << t.name;
    const bool trained = t.name == "value" || t.name == "low_actor" || t.name == "high_actor";
    EXPECT_EQ(t.params.empty(), !trained) << t.name;
    if (!trained)
      continue;
    const auto own = ids(t.params);
    for (const auto& p : t.params)
      EXPECT_EQ(target_ids.count(p.unsafeGetTensorImpl()), 0u) << t.name << " trains a target parameter";
    // Only phi's trunk is shared: the value trains it, the actors (low_actor_rep_grad false) do not.
    size_t with_phi = 0;
    for (const auto& p : t.params)
      with_phi += phi.count(p.unsafeGetTensorImpl());
    EXPECT_EQ(with_phi, t.name == "value" ? phi.size() : 0u) << t.name;
    // The term's gradient reaches no parameter outside its own (stop-gradients as the reference's).
    const auto grads = torch::autograd::grad({t.value}, all, {}, true, false, true);
    int reached = 0;
    for (size_t i = 0; i < all.size(); ++i)
    {
      if (!grads[i].defined() || grads[i].abs().sum().item<double>() == 0.0)
        continue;
      ++reached;
      EXPECT_EQ(own.count(all[i].unsafeGetTensorImpl()), 1u) << t.name << " reaches a parameter it does not train";
    }
    EXPECT_GT(reached, 0) << t.name;
  }
}

TEST(Hiql, OnlyTheValueLossReadsTheTargetHeads)
{
  auto m = tinyHiql();
  TinyFrames frames({6, 9, 12});
  const GoalSampler sampler(frames.trajectoryStarts());
  auto values = [&]()
  {
    GcBatch b(sampler, frames, 11, 16, torch::ones({2}), torch::kCPU, false);  // the same draws every time
    std::vector<double> out;
    for (const auto& t : m->losses(b))
      out.push_back(t.value.item<double>());
    return out;  // value, low_actor, high_actor, v_mean, adv_mean
  };
  const auto before = values();
  {
    torch::NoGradGuard ng;
    namedParam(*m, "target_value.head1.fc2.bias").add_(0.5);
  }
  const auto after = values();
  // The value loss and its advantage read the target; the actors' advantages and v_mean read the online value.
  EXPECT_NE(after[0], before[0]);
  EXPECT_NE(after[4], before[4]);
  EXPECT_EQ(after[1], before[1]);
  EXPECT_EQ(after[2], before[2]);
  EXPECT_EQ(after[3], before[3]);

  // With discount 0, adv = r - (vbar1 + vbar2) / 2: a target V_1 bias 0.5 higher lowers adv_mean by exactly 0.25.
  m = tinyHiql("discount: 0.0\n");
  const auto base = values();
  {
    torch::NoGradGuard ng;
    namedParam(*m, "target_value.head1.fc2.bias").add_(0.5);
  }
  EXPECT_NEAR(values()[4], base[4] - 0.25, 1e-5);
}

TEST(Hiql, LowActorRepGradTrainsPhiThroughTheLowActor)
{
  auto m = tinyHiql("low_actor_rep_grad: true\n");
  TinyFrames frames({6, 9, 12});
  const GoalSampler sampler(frames.trajectoryStarts());
  GcBatch b(sampler, frames, 9, 16, torch::ones({2}), torch::kCPU, false);
  const auto terms = m->losses(b);
  const auto phi = m->named_children()["goal_rep"]->parameters();
  const auto& low = terms.at(1);
  ASSERT_EQ(low.name, "low_actor");
  const auto own = ids(low.params);
  for (const auto& p : phi)
    EXPECT_EQ(own.count(p.unsafeGetTensorImpl()), 1u);
  const auto grads = torch::autograd::grad({low.value}, phi, {}, true, false, true);
  double total = 0.0;
  for (const auto& g : grads)
    total += g.defined() ? g.abs().sum().item<double>() : 0.0;
  EXPECT_GT(total, 0.0);
}

TEST(Hiql, AfterStepMovesTheTargetByTau)
{
  auto m = tinyHiql();  // tau 0.25
  auto online = namedParam(*m, "value.head2.fc0.weight");
  auto target = namedParam(*m, "target_value.head2.fc0.weight");
  auto phi = namedParam(*m, "goal_rep.mlp.fc0.weight");
  EXPECT_TRUE(torch::equal(online, target));  // the target starts as a copy
  {
    torch::NoGradGuard ng;
    online.add_(1.0);
  }
  const auto o0 = online.clone(), t0 = target.clone(), phi0 = phi.clone();
  m->afterStep();
  EXPECT_TRUE(torch::allclose(target, 0.75 * t0 + 0.25 * o0, 1e-6, 1e-6));
  EXPECT_TRUE(torch::equal(online, o0));
  EXPECT_TRUE(torch::equal(phi, phi0));  // phi has no target copy
  // Equal pairs stay equal.
  const auto o1 = namedParam(*m, "value.head1.fc0.weight");
  const auto t1 = namedParam(*m, "target_value.head1.fc0.weight");
  EXPECT_TRUE(torch::allclose(o1, t1));
}

// ----- the settings table --------------------------------------------------------------------------------------------

TEST(HiqlSettings, DefaultsAreOgbenchs)
{
  const auto j = hiqlSpec().read(ConfigNode::loadString("{}", "hiql.yaml"));
  EXPECT_EQ(j.at("expectile").get<double>(), 0.7);
  EXPECT_EQ(j.at("low_alpha").get<double>(), 3.0);
  EXPECT_EQ(j.at("high_alpha").get<double>(), 3.0);
  EXPECT_EQ(j.at("subgoal_steps").get<int>(), 25);
  EXPECT_EQ(j.at("rep_dim").get<int>(), 10);
  EXPECT_FALSE(j.at("low_actor_rep_grad").get<bool>());
  EXPECT_EQ(j.at("value_p_curgoal").get<double>(), 0.2);
  EXPECT_EQ(j.at("value_p_trajgoal").get<double>(), 0.5);
  EXPECT_EQ(j.at("value_p_randomgoal").get<double>(), 0.3);
  EXPECT_TRUE(j.at("value_geom_sample").get<bool>());
  EXPECT_EQ(j.at("actor_p_trajgoal").get<double>(), 1.0);
  EXPECT_FALSE(j.at("actor_geom_sample").get<bool>());
  EXPECT_EQ(j.at("tau").get<double>(), 0.005);
  // The settings rebuild the networks.
  const auto small = hiqlSpec().read(ConfigNode::loadString("{encoder: none, hidden: 8, depth: 1}", "h.yaml"));
  auto m = hiqlSpec().make(small, kShapes);
  EXPECT_FALSE(m->trainable().empty());
}

TEST(HiqlSettings, ABadValueNamesTheKnob)
{
  EXPECT_NE(readError("expectile: 1.5\n").find("expectile"), std::string::npos);
  EXPECT_NE(readError("rep_dim: 0\n").find("rep_dim"), std::string::npos);
  EXPECT_NE(readError("subgoal_steps: ten\n").find("subgoal_steps"), std::string::npos);
  EXPECT_NE(readError("encoder: resnet\n").find("encoder"), std::string::npos);
  EXPECT_EQ(readError("expectile: 0.6\nhigh_alpha: 10\nlow_actor_rep_grad: true\n"), "");
}

TEST(HiqlSettings, AGoalMixThatDoesNotSumToOneIsRefused)
{
  // The paper's random-goal probability moves mass from the trajectory goals: both must be set.
  const auto actor = readError("actor_p_randomgoal: 0.6\n");
  EXPECT_NE(actor.find("actor_p_randomgoal"), std::string::npos) << actor;
  EXPECT_EQ(readError("actor_p_randomgoal: 0.6\nactor_p_trajgoal: 0.4\n"), "");
  const auto value = readError("value_p_curgoal: 0.0\n");
  EXPECT_NE(value.find("value_p_randomgoal"), std::string::npos) << value;
}

}  // namespace methods
}  // namespace pldm
