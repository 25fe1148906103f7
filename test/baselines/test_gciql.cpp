// GCIQL and GCBC: the losses against hand-computed values, gradient routing, the target EMA and the settings.

#include "toy_frames.h"

#include "pldm/common/config.h"
#include "pldm/methods/gcbc/gcbc.h"
#include "pldm/methods/gciql/gciql.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace pldm;
using namespace pldm::methods;

namespace
{
GciqlConfig tinyGciql()
{
  GciqlConfig c;
  c.gc.encoder = "none";
  c.gc.hidden = 8;
  c.gc.depth = 2;
  return c;
}

/// The method `spec` builds from the settings `c` (through their JSON, as a checkpoint holds them).
template <class C>
std::shared_ptr<GcMethod> build(const GcMethodSpec& spec, const C& c)
{
  return spec.make(C::params().toJson(c), test::ToyFrames::shapes());
}
}  // namespace

TEST(Gciql, ValueLossIsTheExpectileOfTheTargetAdvantage)
{
  // u = qbar - v = {1, -2}: weights tau = 0.9 for u > 0 and 0.1 for u < 0 -> (0.9 * 1 + 0.1 * 4) / 2 = 0.65.
  const auto loss = gciqlValueLoss(torch::tensor({2.f, -1.f}), torch::tensor({1.f, 1.f}), 0.9);
  EXPECT_NEAR(loss.item<float>(), 0.65f, 1e-6f);
}

TEST(Gciql, CriticLossSumsTheHeadsOfTheBellmanError)
{
  // r = {-1, 0}, mask = {1, 0}, V(s') = {2, 5}, discount 0.5: targets {-1 + 0.5 * 2, 0} = {0, 0}.
  // Q1 = {1, 2} -> (1 + 4) / 2 = 2.5; Q2 = {0, -1} -> 0.5; sum 3.
  const auto q = torch::tensor({1.f, 2.f, 0.f, -1.f}).view({2, 2});
  const auto loss = gciqlCriticLoss(q, torch::tensor({-1.f, 0.f}), torch::tensor({1.f, 0.f}), torch::tensor({2.f, 5.f}),
                                    0.5);
  EXPECT_NEAR(loss.item<float>(), 3.0f, 1e-6f);
}

TEST(Gciql, DdpgBcNormalisesTheQTermAndWeighsTheLogLikelihood)
{
  // q = {1, -3}: -mean(q) / mean|q| = 1 / 2 = 0.5; log pi = {-1, -2}, alpha 0.3: -0.3 * -1.5 = +0.45 -> 0.95.
  const auto loss = ddpgBcLoss(torch::tensor({1.f, -3.f}), torch::tensor({-1.f, -2.f}), 0.3);
  EXPECT_NEAR(loss.item<float>(), 0.95f, 1e-5f);
}

TEST(Gciql, AwrWeightsAreClippedAt100)
{
  // adv = {0, 1, 10}, alpha 1: weights {1, e, 100 (clipped from e^10)}; log pi = {-1, -1, -1} -> (1 + e + 100) / 3.
  const auto loss = awrLoss(torch::tensor({0.f, 1.f, 10.f}), torch::tensor({-1.f, -1.f, -1.f}), 1.0);
  EXPECT_NEAR(loss.item<float>(), (1.0 + std::exp(1.0) + 100.0) / 3.0, 1e-4);
}

TEST(Gciql, EachLossTrainsOnlyItsOwnNetworkAndTheTargetFollowsByEma)
{
  torch::manual_seed(0);
  auto m = build(gciqlSpec(), tinyGciql());
  test::ToyFrames frames;
  GoalSampler sampler(frames.trajectoryStarts());
  GcBatch b(sampler, frames, 7, 16, torch::ones({2}), torch::kCPU, false);
  const auto terms = m->losses(b);
  ASSERT_EQ(terms.size(), 5u);
  std::vector<const torch::Tensor*> trained;
  for (const auto& t : terms)
  {
    EXPECT_TRUE(std::isfinite(t.value.item<float>())) << t.name;
    for (const auto& p : t.params)
      trained.push_back(&p);
  }
  // The three trained terms cover exactly the trainable parameters, each once.
  EXPECT_EQ(trained.size(), m->trainable().size());
  // The actor's DDPG term goes through the critic, but lists only the actor's parameters, so the learner never
  // applies its gradient to the critic.
  const auto& actor = terms[2];
  EXPECT_EQ(actor.name, "actor");
  for (const auto& p : actor.params)
    for (const auto& q : terms[1].params)
      EXPECT_FALSE(p.is_same(q));

  // EMA: target <- tau * online + (1 - tau) * target, after a change of the online critic.
  auto named = m->named_parameters();
  torch::Tensor online, target;
  for (const auto& kv : named)
  {
    if (kv.key() == "critic.head0.fc0.weight")
      online = kv.value();
    if (kv.key() == "target_critic.head0.fc0.weight")
      target = kv.value();
  }
  ASSERT_TRUE(online.defined() && target.defined());
  ASSERT_TRUE(torch::equal(online, target));  // a hard copy at construction
  {
    torch::NoGradGuard ng;
    online.add_(1.0);
  }
  const auto before = target.clone();
  m->afterStep();
  EXPECT_TRUE(torch::allclose(target, before + 0.005, 1e-5, 1e-6));
}

TEST(Gciql, ActsWithOneMeanActionPerGoal)
{
  torch::manual_seed(0);
  auto m = build(gciqlSpec(), tinyGciql());
  Frames obs, goals;
  obs.vec = torch::zeros({3, 2});
  goals.vec = torch::ones({3, 2});
  const auto a = m->act(obs, goals);
  EXPECT_EQ(a.sizes(), (std::vector<int64_t>{3, 2}));
  Frames wrong;
  wrong.vec = torch::zeros({3, 5});
  EXPECT_THROW(m->act(wrong, goals), std::invalid_argument);
}

TEST(Gciql, SettingsNameABadValueAndRefuseAMixThatDoesNotSumToOne)
{
  const auto bad = ConfigNode::loadString("expectile: 1.5\n", "t.yaml");
  try
  {
    GciqlConfig::params().make(bad);
    FAIL() << "no error";
  }
  catch (const std::exception& e)
  {
    EXPECT_NE(std::string(e.what()).find("expectile"), std::string::npos) << e.what();
  }
  const auto mix = ConfigNode::loadString("value_p_curgoal: 0.5\n", "t.yaml");
  const auto c = GciqlConfig::params().make(mix);
  try
  {
    checkGoalMixes(c.gc, mix);
    FAIL() << "no error";
  }
  catch (const std::exception& e)
  {
    EXPECT_NE(std::string(e.what()).find("value goals"), std::string::npos) << e.what();
  }
  const auto choice = ConfigNode::loadString("actor_loss: sac\n", "t.yaml");
  EXPECT_ANY_THROW(GciqlConfig::params().make(choice));
}

TEST(Gcbc, TheLossIsTheGaussianNegativeLogLikelihood)
{
  torch::manual_seed(0);
  GcbcConfig c;
  c.gc.encoder = "none";
  c.gc.hidden = 8;
  auto m = build(gcbcSpec(), c);
  test::ToyFrames frames;
  GoalSampler sampler(frames.trajectoryStarts());
  GcBatch b(sampler, frames, 3, 8, torch::ones({2}), torch::kCPU, false);
  const auto terms = m->losses(b);
  ASSERT_EQ(terms.size(), 2u);
  // With std 1: -log pi = 0.5 |a - mu|^2 + log(2 pi) for 2-d actions, so actor = 0.5 mse + log(2 pi).
  EXPECT_NEAR(terms[0].value.item<float>(), 0.5 * terms[1].value.item<float>() + std::log(2 * M_PI), 1e-4);
}
