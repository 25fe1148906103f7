// SAC (the Ant expert's learner) and the expert's training run: the losses against hand-computed values, learning
// on a task with a known answer, the replay buffer, a resumed run that matches an uninterrupted one, and the shipped
// expert's acceptance checks.

#include "pldm/common/hash.h"
#include "pldm/envs/ant_umaze/env.h"
#include "pldm/envs/ant_umaze/expert.h"
#include "pldm/methods/sac/sac.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>

using namespace pldm;
using namespace pldm::methods;
namespace fs = std::filesystem;

namespace
{
SacConfig tiny()
{
  SacConfig c;
  c.hidden = 16;
  c.batch_size = 32;
  return c;
}

SacBatch randomBatch(int64_t n, int64_t obs, int64_t act, uint64_t seed)
{
  torch::manual_seed(seed);
  SacBatch b;
  b.obs = torch::randn({n, obs});
  b.action = torch::rand({n, act}) * 2 - 1;
  b.reward = torch::randn({n});
  b.mask = (torch::rand({n}) > 0.3).to(torch::kFloat);
  b.next_obs = torch::randn({n, obs});
  return b;
}
}  // namespace

TEST(Sac, TanhGaussianLogProbIsTheChangeOfVariables)
{
  torch::manual_seed(0);
  const auto mean = torch::randn({5, 3}), log_std = torch::randn({5, 3}) * 0.3;
  const auto u = mean + log_std.exp() * torch::randn({5, 3});
  // log N(u; mean, std) - sum log(1 - tanh(u)^2), written directly.
  const auto std = log_std.exp();
  const auto gauss = (-0.5 * ((u - mean) / std).pow(2) - std.log() - 0.5 * std::log(2 * M_PI)).sum(1);
  const auto expect = gauss - torch::log(1 - torch::tanh(u).pow(2)).sum(1);
  EXPECT_TRUE(torch::allclose(tanhGaussianLogProb(u, mean, log_std), expect, 1e-4, 1e-5));
  // Stable where 1 - tanh^2 underflows.
  const auto big = torch::full({1, 3}, 30.0);
  EXPECT_TRUE(torch::isfinite(tanhGaussianLogProb(big, torch::zeros({1, 3}), torch::zeros({1, 3}))).all().item<bool>());
}

TEST(Sac, LossesMatchAHandComputation)
{
  SacAgent agent(6, 2, tiny());
  const auto b = randomBatch(8, 6, 2, 1);
  const auto eps_next = torch::randn({8, 2}), eps = torch::randn({8, 2});
  // Make the critic and its target differ so that the test tells them apart.
  {
    torch::NoGradGuard ng;
    for (auto& p : agent.critic()->parameters())
      p.add_(0.1);
    agent.logAlpha().fill_(std::log(0.3));
  }
  const auto t = agent.losses(b, eps_next, eps);
  torch::NoGradGuard ng;
  const double alpha = 0.3, gamma = 0.99;
  auto actor = agent.actor();
  const auto [mn, lsn] = actor->forward(b.next_obs);
  const auto un = mn + lsn.exp() * eps_next;
  const auto an = torch::tanh(un);
  const auto logpn = tanhGaussianLogProb(un, mn, lsn);
  const auto tq = agent.targetCritic()->forward(b.next_obs, an);
  const auto target = b.reward + gamma * b.mask * (torch::min(tq[0], tq[1]) - alpha * logpn);
  const auto q = agent.critic()->forward(b.obs, b.action);
  const double critic = 0.5 * ((q[0] - target).pow(2).mean() + (q[1] - target).pow(2).mean()).item<double>();
  EXPECT_NEAR(t.critic.item<double>(), critic, 1e-5 * std::max(1.0, critic));

  const auto [m, ls] = actor->forward(b.obs);
  const auto u = m + ls.exp() * eps;
  const auto logp = tanhGaussianLogProb(u, m, ls);
  const auto qn = agent.critic()->forward(b.obs, torch::tanh(u));
  const double actor_loss = (alpha * logp - torch::min(qn[0], qn[1])).mean().item<double>();
  EXPECT_NEAR(t.actor.item<double>(), actor_loss, 1e-5);
  const double entropy = -logp.mean().item<double>();
  EXPECT_NEAR(t.entropy.item<double>(), entropy, 1e-5);
  EXPECT_NEAR(t.alpha.item<double>(), alpha * (entropy - (-0.5 * 2)), 1e-5);
}

TEST(Sac, UpdateMovesOnlyEachLossesParametersAndTracksTheTarget)
{
  SacAgent agent(6, 2, tiny());
  const auto target_before = agent.targetCritic()->parameters()[0].clone();
  const auto critic_before = agent.critic()->parameters()[0].clone();
  Rng rng(3);
  const auto losses = agent.update(randomBatch(32, 6, 2, 2), rng);
  EXPECT_TRUE(std::isfinite(losses.critic));
  EXPECT_EQ(losses.alpha, 1.0);  // log-alpha starts at 0
  EXPECT_NE(agent.alpha(), 1.0);
  const auto critic_after = agent.critic()->parameters()[0];
  const auto target_after = agent.targetCritic()->parameters()[0];
  EXPECT_FALSE(torch::equal(critic_before, critic_after));
  // target <- 0.005 critic_new + 0.995 target_old
  EXPECT_TRUE(torch::allclose(target_after, 0.005 * critic_after + 0.995 * target_before, 1e-6, 1e-7));
  EXPECT_EQ(agent.updates(), 1);
}

TEST(Sac, LearnsTheBestActionOfAOneStepTask)
{
  // One-step episodes (mask 0) with reward -(a - 0.6)^2 summed over the two action dims: the policy's mode should
  // approach 0.6, and the temperature should fall as the entropy target (-1) is met.
  SacConfig c = tiny();
  c.lr = 3e-3;
  c.batch_size = 64;
  SacAgent agent(1, 2, c);
  ReplayBuffer buffer(5000, 1, 2);
  Rng rng(5);
  const float obs[1] = {0.0f};
  for (int step = 0; step < 1500; ++step)
  {
    const auto a = agent.act(obs, false, rng);
    const float r = -static_cast<float>(std::pow(a[0] - 0.6, 2) + std::pow(a[1] - 0.6, 2));
    buffer.add(obs, a.data(), r, 0.0f, obs);
    if (buffer.size() >= 64)
      agent.update(buffer.sample(64, rng), rng);
  }
  const auto mode = agent.act(obs, true, rng);
  EXPECT_NEAR(mode[0], 0.6, 0.12);
  EXPECT_NEAR(mode[1], 0.6, 0.12);
  EXPECT_LT(agent.alpha(), 0.5);
}

TEST(Sac, ReplayBufferRingAndRoundTrip)
{
  ReplayBuffer b(3, 2, 1);
  for (int k = 0; k < 5; ++k)
  {
    const float o[2] = {float(k), float(-k)}, a[1] = {float(10 * k)}, n[2] = {float(k + 1), 0.0f};
    b.add(o, a, float(k), 1.0f, n);
  }
  EXPECT_EQ(b.size(), 3);
  Rng rng(1);
  const auto s = b.sample(200, rng);
  // Only transitions 2, 3, 4 survive the ring.
  EXPECT_GE(s.reward.min().item<float>(), 2.0f);
  EXPECT_EQ(s.reward.max().item<float>(), 4.0f);
  EXPECT_TRUE(torch::equal(s.action.squeeze(1), s.reward * 10));
  torch::serialize::OutputArchive out;
  b.save(out);
  std::stringstream ss;
  out.save_to(ss);
  torch::serialize::InputArchive in;
  in.load_from(ss);
  ReplayBuffer c(3, 2, 1);
  c.load(in);
  Rng r1(9), r2(9);
  EXPECT_TRUE(torch::equal(b.sample(50, r1).obs, c.sample(50, r2).obs));
  ReplayBuffer wrong(3, 4, 1);
  torch::serialize::InputArchive in2;
  ss.seekg(0);
  in2.load_from(ss);
  EXPECT_THROW(wrong.load(in2), std::runtime_error);
}

namespace
{
env::ExpertTrainOptions tinyRun(const std::string& out)
{
  env::ExpertTrainOptions o;
  o.sac = tiny();
  o.sac.train_steps = 240;
  o.sac.seed_steps = 60;
  o.seed = 4;
  o.checkpoint_every = 50;
  o.log_every = 20;
  o.eval_every = 0;
  o.output = out;
  return o;
}

std::vector<torch::Tensor> weights(const std::string& expert)
{
  return env::DirectionalExpert::load(expert).actorParameters();
}
}  // namespace

TEST(AntExpert, AResumedRunEqualsAnUninterruptedOne)
{
  const auto dir = fs::temp_directory_path() / ("pldm_test_expert_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const auto whole = tinyRun((dir / "whole").string());
  const auto r1 = env::trainDirectionalExpert(whole, nullptr, nullptr);
  ASSERT_FALSE(r1.interrupted);
  ASSERT_EQ(r1.steps, 240);

  // Stopped at step 140 (a checkpoint off the 50-step grid), then resumed.
  auto part = tinyRun((dir / "part").string());
  std::atomic<bool> stop{false};
  const auto r2 = env::trainDirectionalExpert(part, &stop, [&](const env::ExpertProgress& p) {
    if (p.step == 140)
      stop = true;
  });
  ASSERT_TRUE(r2.interrupted);
  ASSERT_EQ(r2.steps, 140);
  EXPECT_TRUE(r2.expert.empty());
  EXPECT_THROW(env::trainDirectionalExpert(part, nullptr, nullptr), std::runtime_error);  // exists, no --resume
  part.resume = true;
  auto changed = part;
  changed.sac.lr = 1e-3;
  EXPECT_THROW(env::trainDirectionalExpert(changed, nullptr, nullptr), std::runtime_error);
  const auto r3 = env::trainDirectionalExpert(part, nullptr, nullptr);
  ASSERT_EQ(r3.steps, 240);
  const auto a = weights(r1.expert), b = weights(r3.expert);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i)
    EXPECT_TRUE(torch::equal(a[i], b[i])) << "parameter " << i;
  fs::remove_all(dir);
}

TEST(AntExpert, CheckMeasuresSpeedAlongTheDirection)
{
  const auto dir = fs::temp_directory_path() / ("pldm_test_expert_check_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const auto r = env::trainDirectionalExpert(tinyRun(dir.string()), nullptr, nullptr);
  const auto e = env::DirectionalExpert::load(r.expert);
  const auto c = env::checkExpert(e, 3, 30, 1.0, 2);
  EXPECT_EQ(c.episodes, 3);
  EXPECT_GE(c.clean_speed, c.clean_speed_min);
  EXPECT_GT(c.clean_healthy, 0.5);
  EXPECT_TRUE(std::isfinite(c.noisy_speed));
  EXPECT_THROW(env::DirectionalExpert::load((dir / "train.csv").string()), std::runtime_error);
  EXPECT_THROW(env::DirectionalExpert::load((dir / "missing.pt").string()), std::runtime_error);
  fs::remove_all(dir);
}

TEST(Sac, ASavedAgentContinuesIdentically)
{
  SacAgent a(6, 2, tiny());
  Rng ra(1);
  for (int k = 0; k < 3; ++k)
    a.update(randomBatch(32, 6, 2, 10 + k), ra);
  torch::serialize::OutputArchive out;
  a.save(out);
  std::stringstream ss;
  out.save_to(ss);
  torch::serialize::InputArchive in;
  in.load_from(ss);
  SacAgent b(6, 2, tiny());
  b.load(in);
  Rng rb = ra;
  for (int k = 0; k < 3; ++k)
  {
    const auto batch = randomBatch(32, 6, 2, 20 + k);
    const auto la = a.update(batch, ra), lb = b.update(batch, rb);
    EXPECT_EQ(la.critic, lb.critic) << k;
  }
  const auto pa = a.actor()->parameters(), pb = b.actor()->parameters();
  for (size_t i = 0; i < pa.size(); ++i)
    EXPECT_TRUE(torch::equal(pa[i], pb[i])) << i;
  EXPECT_EQ(a.alpha(), b.alpha());
  EXPECT_EQ(b.updates(), 6);
}

TEST(AntExpert, TheShippedExpertWalksAlongACommandedDirection)
{
  // config/ant_umaze/expert/: the file the datasets are generated with, its record, and its acceptance checks.
  const auto path = pldm::test::source("config/ant_umaze/expert/expert.pt");
  std::ifstream in(pldm::test::source("config/ant_umaze/expert/expert.json"));
  ASSERT_TRUE(in) << "config/ant_umaze/expert/expert.json is missing";
  const auto record = nlohmann::json::parse(in);
  EXPECT_EQ(pldm::fileHash(path), record.at("hash").get<std::string>());
  const auto e = env::DirectionalExpert::load(path);
  const auto c = env::checkExpert(e, 4, 100, 1.0, 11);
  EXPECT_GE(c.clean_speed, 0.7) << c.toJson().dump();
  EXPECT_GT(c.noisy_speed, 0.0) << c.toJson().dump();
  EXPECT_GT(c.clean_healthy, 0.95) << c.toJson().dump();
}
