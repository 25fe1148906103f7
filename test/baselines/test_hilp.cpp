// HILP: the pure losses against hand-computed values, the method on a tiny state-only dataset, and its settings.

#include "toy_frames.h"

#include "pldm/common/config.h"
#include "pldm/methods/gcrl/goal_sampler.h"
#include "pldm/methods/hilp/hilp.h"
#include "pldm/train/data_source.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace pldm
{
namespace methods
{
namespace
{
torch::Tensor t1(std::vector<float> v)
{
  return torch::tensor(v);
}

torch::Tensor t2(std::vector<float> v, int64_t rows)
{
  return torch::tensor(v).reshape({rows, -1});
}

void expectNear(const torch::Tensor& got, const torch::Tensor& want, double tol = 1e-6)
{
  ASSERT_EQ(got.sizes(), want.sizes());
  EXPECT_TRUE(torch::allclose(got, want, 0.0, tol)) << "got\n" << got << "\nwant\n" << want;
}

HilpConfig tinyConfig(bool fixed_skills = false)
{
  HilpConfig c;
  c.gc.encoder = "none";
  c.gc.hidden = 16;
  c.gc.depth = 2;
  c.gc.tau = 0.1;
  c.skill_dim = 4;
  c.fixed_skills = fixed_skills;
  return c;
}

const GcShapes kShapes{0, 0, 2, 2};

/// A method, its data and a batch factory.
struct Fixture
{
  explicit Fixture(bool fixed_skills = false)
  {
    torch::manual_seed(3);
    method = std::make_shared<Hilp>(tinyConfig(fixed_skills), kShapes);
  }
  GcBatch batch(uint64_t seed, int size = 16)
  {
    return GcBatch(sampler, source, seed, size, torch::ones({2}), torch::kCPU, false);
  }
  test::ToyFrames source{3, 6};
  GoalSampler sampler{source.trajectoryStarts()};
  std::shared_ptr<Hilp> method;
};

std::set<const void*> idsOf(const std::vector<torch::Tensor>& ts)
{
  std::set<const void*> out;
  for (const auto& t : ts)
    out.insert(t.unsafeGetTensorImpl());
  return out;
}

std::vector<torch::Tensor> targetParams(torch::nn::Module& m)
{
  std::vector<torch::Tensor> out;
  for (const auto& p : m.named_parameters())
    if (p.key().rfind("target_", 0) == 0)
      out.push_back(p.value());
  return out;
}

std::string configErrorOf(const std::string& yaml)
{
  try
  {
    hilpSpec().read(ConfigNode::loadString(yaml, "hilp_test.yaml").child("hilp"));
  }
  catch (const ConfigError& e)
  {
    return e.what();
  }
  return "";
}
}  // namespace

// ---------------------------------------------------------------------------------------------------------------
TEST(Hilp, HilbertValueIsTheNegativeDistanceWithAFloor)
{
  // |(0,0) - (3,4)| = 5; equal points: -sqrt(1e-6) = -1e-3.
  const auto v = hilbertValue(t2({0, 0, 1, 1}, 2), t2({3, 4, 1, 1}, 2));
  expectNear(v, t1({-5.f, -1e-3f}));
}

TEST(Hilp, ValueLossWeighsEachHeadByTheTargetAdvantage)
{
  // K = 2 heads, B = 2 rows, discount 0.5, expectile 0.9.
  const auto v = t2({-1, -2, -1.5, -2.5}, 2);
  const auto target_v = t2({-1, -3, -1.8f, -1}, 2);     // mean over heads: (-1.4, -2)
  const auto target_next_v = t2({-0.5, -2, -1, -1}, 2);  // min over heads: (-1, -2)
  const auto rewards = t1({-1, 0}), masks = t1({1, 0});
  // q = r + 0.5 m min = (-1.5, 0); adv = q - mean = (-0.1, 2): weights (0.1, 0.9) (the max over heads, or the min
  // instead of the mean, would flip row 0's sign).
  // q_1 = (-1 + 0.5 * -0.5, 0) = (-1.25, 0): errors (-0.25, 2), squared (0.0625, 4).
  // q_2 = (-1 + 0.5 * -1, 0) = (-1.5, 0): errors (0, 2.5), squared (0, 6.25).
  // head 1: mean(0.00625, 3.6) = 1.803125; head 2: mean(0, 5.625) = 2.8125; sum 4.615625.
  const auto loss = hilpValueLoss(v, target_v, target_next_v, rewards, masks, 0.5, 0.9);
  EXPECT_NEAR(loss.item<double>(), 4.615625, 1e-6);
  // adv = 0 counts as non-negative (weight expectile): row 0 only, q = -1, mean target -1, v = q - 1 on each head:
  // 2 * 0.9 * 1 = 1.8.
  const auto at_zero = hilpValueLoss(t2({-2, -2}, 2), t2({-1, -1}, 2), t2({0, 0}, 2), t1({-1}), t1({1}), 0.5, 0.9);
  EXPECT_NEAR(at_zero.item<double>(), 1.8, 1e-6);
}

TEST(Hilp, ValueLossTrainsOnlyTheOnlineValues)
{
  auto v = t2({-1, -2, -1.5, -2.5}, 2).requires_grad_(true);
  auto tv = t2({-1, -3, -1.8f, -1}, 2).requires_grad_(true);
  auto tnv = t2({-0.5, -2, -1, -1}, 2).requires_grad_(true);
  const auto loss = hilpValueLoss(v, tv, tnv, t1({-1, 0}), t1({1, 0}), 0.5, 0.9);
  const auto g = torch::autograd::grad({loss}, {v, tv, tnv}, {}, false, false, true);
  // d/dv_k = -2 w (q_k - v_k) / B: head 1 (-0.1 * -0.25, -0.9 * 2) = (0.025, -1.8); head 2 (0, -2.25).
  expectNear(g[0], t2({0.025f, -1.8f, 0.f, -2.25f}, 2));
  EXPECT_FALSE(g[1].defined());
  EXPECT_FALSE(g[2].defined());
}

TEST(Hilp, SkillRewardIsTheProjectedRepresentationStep)
{
  // (phi' - phi) = (1, -2) . (0.6, 0.8) = -1; (1, 1) . (1, 0) = 1.
  const auto r = skillReward(t2({1, 2, 0, 0}, 2), t2({2, 0, 1, 1}, 2), t2({0.6f, 0.8f, 1, 0}, 2));
  expectNear(r, t1({-1.f, 1.f}));
}

TEST(Hilp, GoalSkillIsTheUnitDirectionToTheGoal)
{
  // (3, 4) / 5; a zero step stays zero; a step shorter than eps is divided by eps: (1e-7, 0) / 1e-6 = (0.1, 0).
  const auto z = goalSkill(t2({1, 1, 2, 2, 0, 0}, 3), t2({4, 5, 2, 2, 1e-7f, 0}, 3));
  expectNear(z, t2({0.6f, 0.8f, 0, 0, 0.1f, 0}, 3));
}

TEST(Hilp, RandomSkillsAreUnitNormalsDrawnRowByRow)
{
  Rng a(7);
  const auto z = randomSkills(a, 5, 3);
  ASSERT_EQ(z.sizes(), (std::vector<int64_t>{5, 3}));
  expectNear(z.norm(2, 1), torch::ones({5}), 1e-5);
  Rng b(7);
  std::vector<float> row;
  for (int k = 0; k < 3; ++k)
    row.push_back(static_cast<float>(b.normal()));
  const auto first = t1(row);
  expectNear(z[0], first / first.norm(), 1e-6);
  Rng c(8);
  EXPECT_FALSE(torch::allclose(randomSkills(c, 5, 3), z));
}

TEST(Hilp, SkillValueLossIsTheExpectileOfTheTargetCriticGap)
{
  // u = (1, -1): 0.9 * 1 and 0.1 * 1, mean 0.5.
  EXPECT_NEAR(skillValueLoss(t1({1, -1}), t1({0, 0}), 0.9).item<double>(), 0.5, 1e-6);
}

TEST(Hilp, SkillCriticLossSumsTheHeadsWithoutADoneMask)
{
  // target = r + 0.5 next_v = (1, 2); head 1 (1, 2): 0; head 2 (0, 3): mean(1, 1) = 1; sum 1.
  EXPECT_NEAR(skillCriticLoss(t2({1, 2, 0, 3}, 2), t1({0.5f, 1}), t1({1, 2}), 0.5).item<double>(), 1.0, 1e-6);
}

TEST(Hilp, SkillActorLossIsClippedAwr)
{
  // temperature 10: weights (1, min(e^10, 100) = 100); -(1 * -1 + 100 * -2) / 2 = 100.5.
  EXPECT_NEAR(awrLoss(t1({0, 1}), t1({-1, -2}), 10.0).item<double>(), 100.5, 1e-4);
  // temperature 1: weights (1, e); -(-1 - 2e) / 2 = 0.5 + e.
  EXPECT_NEAR(awrLoss(t1({0, 1}), t1({-1, -2}), 1.0).item<double>(), 0.5 + std::exp(1.0), 1e-5);
}

// ---------------------------------------------------------------------------------------------------------------
TEST(Hilp, ActsWithOneMeanActionPerGoal)
{
  Fixture f;
  Frames obs, goals;
  obs.vec = torch::randn({5, 2});
  goals.vec = torch::randn({5, 2});
  const auto a = f.method->act(obs, goals);
  ASSERT_EQ(a.sizes(), (std::vector<int64_t>{5, 2}));
  EXPECT_TRUE(torch::isfinite(a).all().item<bool>());
  // A goal at the observation gives the zero skill, still a finite action.
  EXPECT_TRUE(torch::isfinite(f.method->act(obs, obs)).all().item<bool>());
}

TEST(Hilp, AvoidsATargetWithTheInvertedSkill)
{
  // The chase: the skill is inverted, z = -unit(phi(target) - phi(s)).
  Fixture f;
  ASSERT_TRUE(f.method->canAvoid());
  Frames obs, targets;
  obs.vec = torch::randn({5, 2});
  targets.vec = torch::randn({5, 2});
  const auto away = f.method->actAway(obs, targets);
  ASSERT_EQ(away.sizes(), (std::vector<int64_t>{5, 2}));
  EXPECT_TRUE(torch::isfinite(away).all().item<bool>());
  EXPECT_FALSE(torch::allclose(away, f.method->act(obs, targets))) << "away from a target is not toward it";
}

TEST(Hilp, EachLossTrainsOnlyItsOwnNetworks)
{
  Fixture f;
  auto b = f.batch(11);
  const auto terms = f.method->losses(b);
  const std::set<std::string> trained{"repr", "skill_value", "skill_critic", "actor"};
  const std::set<std::string> logged{"v_mean", "r_z_mean"};
  const auto trainable = f.method->trainable();
  const auto trainable_ids = idsOf(trainable);
  const auto target_ids = idsOf(targetParams(*f.method));
  // 2 phi and 2 critic targets, each 3 linear layers and 2 LayerNorms of 2 tensors.
  EXPECT_EQ(target_ids.size(), 4 * (3 + 2) * 2u);
  EXPECT_EQ(trainable_ids.size() + target_ids.size(), f.method->parameters().size());
  std::set<const void*> covered;
  std::set<std::string> names;
  for (const auto& t : terms)
  {
    names.insert(t.name);
    EXPECT_EQ(t.value.dim(), 0) << t.name;
    EXPECT_TRUE(std::isfinite(t.value.item<double>())) << t.name;
    if (logged.count(t.name))
    {
      EXPECT_TRUE(t.params.empty()) << t.name;
      continue;
    }
    ASSERT_FALSE(t.params.empty()) << t.name;
    const auto own = idsOf(t.params);
    for (const auto* id : own)
    {
      EXPECT_EQ(target_ids.count(id), 0u) << t.name << " trains a target network";
      EXPECT_EQ(trainable_ids.count(id), 1u) << t.name;
      EXPECT_EQ(covered.count(id), 0u) << t.name << " shares a parameter with another term";
      covered.insert(id);
    }
    // Everything the reference computes without gradient: no other trainable parameter is reached.
    const auto grads = torch::autograd::grad({t.value}, trainable, {}, true, false, true);
    bool moved = false;
    for (size_t i = 0; i < trainable.size(); ++i)
    {
      const bool mine = own.count(trainable[i].unsafeGetTensorImpl()) > 0;
      if (!grads[i].defined())
        continue;
      if (mine)
        moved = moved || grads[i].abs().sum().item<double>() > 0.0;
      else
        EXPECT_EQ(grads[i].abs().sum().item<double>(), 0.0) << t.name << " reaches parameter " << i;
    }
    EXPECT_TRUE(moved) << t.name << " moves none of its parameters";
  }
  EXPECT_EQ(covered, trainable_ids);
  // The logged skill reward is the first online phi's step along the batch's skills.
  const auto r_z = skillReward(f.method->phi(0, b.frames(b.states())), f.method->phi(0, b.frames(b.next())),
                               f.method->lastSkills());
  for (const auto& t : terms)
  {
    if (t.name == "r_z_mean")
    {
      EXPECT_NEAR(t.value.item<double>(), r_z.mean().item<double>(), 1e-6);
    }
  }
  std::set<std::string> all = trained;
  all.insert(logged.begin(), logged.end());
  EXPECT_EQ(names, all);
}

TEST(Hilp, TargetsFollowTheOnlineNetworksByEma)
{
  Fixture f;
  auto params = f.method->named_parameters();
  const double tau = 0.1;
  for (const std::string net : {"phi.head0", "phi.head1", "skill_q.head0", "skill_q.head1"})
  {
    const auto key = net + ".fc0.weight";
    ASSERT_TRUE(params.contains(key)) << key;
    ASSERT_TRUE(params.contains("target_" + key)) << key;
    // Built as copies.
    EXPECT_TRUE(torch::equal(params[key], params["target_" + key])) << key;
    torch::NoGradGuard ng;
    params[key].add_(1.0);
  }
  const auto before = params["target_phi.head0.fc0.weight"].clone();
  const auto online = params["phi.head0.fc0.weight"].clone();
  f.method->afterStep();
  expectNear(params["target_phi.head0.fc0.weight"], before + tau * (online - before));
  for (const std::string net : {"phi.head1", "skill_q.head0", "skill_q.head1"})
  {
    const auto key = net + ".fc0.weight";
    const auto gap = (params[key] - params["target_" + key]).abs().max().item<double>();
    EXPECT_NEAR(gap, 1.0 - tau, 1e-5) << key;  // a gap of 1 shrinks to 1 - tau
  }
}

TEST(Hilp, FixedSkillsReuseOneBatchOfSkills)
{
  for (const bool fixed : {false, true})
  {
    Fixture f(fixed);
    auto b1 = f.batch(21), b2 = f.batch(22);
    f.method->losses(b1);
    const auto z1 = f.method->lastSkills().clone();
    f.method->losses(b2);
    const auto z2 = f.method->lastSkills().clone();
    ASSERT_EQ(z1.sizes(), (std::vector<int64_t>{16, 4}));
    expectNear(z1.norm(2, 1), torch::ones({16}), 1e-5);
    EXPECT_EQ(torch::equal(z1, z2), fixed) << "fixed_skills " << fixed;
    // Fresh skills are a function of the batch's seed.
    auto b3 = f.batch(21);
    f.method->losses(b3);
    EXPECT_TRUE(torch::equal(f.method->lastSkills(), z1)) << "fixed_skills " << fixed;
  }
}

// ---------------------------------------------------------------------------------------------------------------
TEST(Hilp, SettingsHaveHilpsDefaults)
{
  const auto j = hilpSpec().read(ConfigNode::empty().child("hilp"));
  EXPECT_DOUBLE_EQ(j.at("expectile").get<double>(), 0.95);
  EXPECT_DOUBLE_EQ(j.at("skill_expectile").get<double>(), 0.9);
  EXPECT_DOUBLE_EQ(j.at("skill_temperature").get<double>(), 10.0);
  EXPECT_EQ(j.at("skill_dim").get<int>(), 32);
  EXPECT_DOUBLE_EQ(j.at("skill_discount").get<double>(), 0.99);
  EXPECT_FALSE(j.at("fixed_skills").get<bool>());
  EXPECT_DOUBLE_EQ(j.at("value_p_curgoal").get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j.at("value_p_trajgoal").get<double>(), 0.625);
  EXPECT_DOUBLE_EQ(j.at("value_p_randomgoal").get<double>(), 0.375);
  EXPECT_TRUE(j.at("value_geom_sample").get<bool>());
  // The policy always learns its std, and skills replace the actor goals.
  EXPECT_FALSE(j.contains("const_std"));
  EXPECT_FALSE(j.contains("actor_p_trajgoal"));
  // The settings rebuild the method.
  auto s = j;
  s["encoder"] = "none";
  s["hidden"] = 8;
  s["skill_dim"] = 3;
  torch::manual_seed(0);
  const auto m = hilpSpec().make(s, kShapes);
  ASSERT_TRUE(m);
  Frames obs;
  obs.vec = torch::zeros({2, 2});
  EXPECT_EQ(m->act(obs, obs).sizes(), (std::vector<int64_t>{2, 2}));
  s["skill_dim"] = "wide";
  EXPECT_THROW(hilpSpec().make(s, kShapes), ConfigError);
}

TEST(Hilp, SettingsNameABadValueAndRefuseAMixThatDoesNotSumToOne)
{
  const auto bad = configErrorOf("hilp:\n  skill_expectile: 1.5\n");
  EXPECT_NE(bad.find("skill_expectile"), std::string::npos) << bad;
  const auto dim = configErrorOf("hilp:\n  skill_dim: 0\n");
  EXPECT_NE(dim.find("skill_dim"), std::string::npos) << dim;
  const auto mix = configErrorOf("hilp:\n  value_p_trajgoal: 0.5\n");
  EXPECT_NE(mix.find("value_p_randomgoal"), std::string::npos) << mix;
  EXPECT_EQ(configErrorOf("hilp:\n  value_p_trajgoal: 0.5\n  value_p_randomgoal: 0.5\n"), "");
}

}  // namespace methods
}  // namespace pldm
