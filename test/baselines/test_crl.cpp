#include "pldm/methods/crl/crl.h"

#include "pldm/common/config.h"
#include "pldm/methods/gcrl/goal_sampler.h"
#include "pldm/train/data_source.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace pldm
{
namespace methods
{
namespace
{
// Three trajectories of 6 rows of 2-d states; actions in environment units up to |2|.
class TinyFrames : public train::FrameSource
{
public:
  const std::vector<int64_t>& trajectoryStarts() const override { return starts_; }
  void frames(const std::vector<int64_t>& rows, const torch::Device& device, bool, torch::Tensor& obs,
              torch::Tensor& proprio) override
  {
    obs = torch::Tensor();
    proprio = torch::empty({static_cast<int64_t>(rows.size()), 2});
    for (size_t i = 0; i < rows.size(); ++i)
    {
      const auto r = static_cast<double>(rows[i]);
      proprio[static_cast<int64_t>(i)][0] = 0.1 * r;
      proprio[static_cast<int64_t>(i)][1] = std::cos(r);
    }
    proprio = proprio.to(device);
  }
  torch::Tensor actions(const std::vector<int64_t>& rows) const override
  {
    auto out = torch::empty({static_cast<int64_t>(rows.size()), 2});
    for (size_t i = 0; i < rows.size(); ++i)
    {
      const auto r = static_cast<double>(rows[i]);
      out[static_cast<int64_t>(i)][0] = 2.0 * std::sin(r);
      out[static_cast<int64_t>(i)][1] = -2.0 * std::cos(r);
    }
    return out;
  }
  int channels() const override { return 0; }
  int imageSize() const override { return 0; }
  int proprioDim() const override { return 2; }
  int actionDim() const override { return 2; }

private:
  std::vector<int64_t> starts_{0, 6, 12, 18};
};

const GcShapes kShapes{0, 0, 2, 2};

ConfigNode yaml(const std::string& text)
{
  return ConfigNode::loadString(text, "test.yaml");
}

/// A small CRL (widths 16, depth 2, latent 8) from extra YAML settings.
std::shared_ptr<GcMethod> smallCrl(const std::string& extra = "")
{
  torch::manual_seed(0);
  const auto spec = crlSpec();
  return spec.make(spec.read(yaml("encoder: none\nhidden: 16\ndepth: 2\nlatent_dim: 8\n" + extra)), kShapes);
}

std::map<std::string, GcLoss> byName(const std::vector<GcLoss>& terms)
{
  std::map<std::string, GcLoss> m;
  for (const auto& t : terms)
    m[t.name] = t;
  return m;
}

std::set<const void*> ids(const std::vector<torch::Tensor>& ts)
{
  std::set<const void*> s;
  for (const auto& t : ts)
    s.insert(t.unsafeGetTensorImpl());
  return s;
}

std::vector<torch::Tensor> paramsUnder(torch::nn::Module& m, const std::string& prefix)
{
  std::vector<torch::Tensor> out;
  for (const auto& p : m.named_parameters())
    if (p.key().rfind(prefix, 0) == 0)
      out.push_back(p.value());
  return out;
}

/// The gradient of `loss` with respect to `params` ([undefined] where unused), summed in absolute value.
double gradMass(const torch::Tensor& loss, const std::vector<torch::Tensor>& params)
{
  const auto g = torch::autograd::grad({loss}, params, {}, true, false, true);
  double s = 0.0;
  for (const auto& x : g)
    if (x.defined())
      s += x.abs().sum().item<double>();
  return s;
}

std::string configErrorOf(const std::string& text)
{
  try
  {
    crlSpec().read(yaml(text));
  }
  catch (const ConfigError& e)
  {
    return e.what();
  }
  return "";
}

struct Fixture
{
  TinyFrames frames;
  GoalSampler sampler{frames.trajectoryStarts()};
  GcBatch batch(uint64_t seed, int n = 8)
  {
    return GcBatch(sampler, frames, seed, n, torch::tensor({2.f, 2.f}), torch::kCPU, false);
  }
};
}  // namespace

// ------------------------------------------------------------------------------------------------ pure losses
TEST(CrlLosses, LogitsAndBilinearScaleByRootD)
{
  // phi = [[1, 0], [0, 2]], psi = [[2, 0], [1, 1]], d = 2:
  // L[0,0] = (1*2 + 0*0) / sqrt2 = sqrt2, L[0,1] = (1*1 + 0*1) / sqrt2 = 1/sqrt2,
  // L[1,0] = (0*2 + 2*0) / sqrt2 = 0,     L[1,1] = (0*1 + 2*1) / sqrt2 = sqrt2.
  const auto phi = torch::tensor({1.f, 0.f, 0.f, 2.f}).reshape({2, 2});
  const auto psi = torch::tensor({2.f, 0.f, 1.f, 1.f}).reshape({2, 2});
  const double r2 = std::sqrt(2.0);
  const auto expected = torch::tensor({float(r2), float(1 / r2), 0.f, float(r2)}).reshape({2, 2});
  EXPECT_TRUE(torch::allclose(crlLogits(phi, psi), expected));
  // The ensemble form: member 0 as above, member 1 = 2 * phi against psi doubles every logit.
  const auto l3 = crlLogits(torch::stack({phi, 2 * phi}), torch::stack({psi, psi}));
  ASSERT_EQ(l3.sizes(), (std::vector<int64_t>{2, 2, 2}));
  EXPECT_TRUE(torch::allclose(l3[0], expected));
  EXPECT_TRUE(torch::allclose(l3[1], 2 * expected));
  // The row-by-row value is the diagonal: [sqrt2, sqrt2].
  EXPECT_TRUE(torch::allclose(crlBilinear(phi, psi), torch::tensor({float(r2), float(r2)})));
  EXPECT_TRUE(torch::allclose(crlBilinear(torch::stack({phi, 2 * phi}), torch::stack({psi, psi})),
                              torch::tensor({float(r2), float(r2), float(2 * r2), float(2 * r2)}).reshape({2, 2})));
}

TEST(CrlLosses, ContrastiveLossIsSigmoidCrossEntropyAgainstTheIdentity)
{
  // L = [[2, 0], [-1, 1]], labels I. Per entry softplus(x) - y x:
  //   (0,0) y=1: log(1 + e^2) - 2 = log(1 + e^-2) = 0.126928
  //   (0,1) y=0: log(1 + e^0)     = log 2         = 0.693147
  //   (1,0) y=0: log(1 + e^-1)                    = 0.313262
  //   (1,1) y=1: log(1 + e^1) - 1 = log(1 + e^-1) = 0.313262
  // mean = 1.446599 / 4 = 0.361650
  const double sum0 = std::log1p(std::exp(-2.0)) + std::log(2.0) + 2 * std::log1p(std::exp(-1.0));
  const auto l = torch::tensor({2.f, 0.f, -1.f, 1.f}).reshape({2, 2});
  EXPECT_NEAR(crlContrastiveLoss(l).item<double>(), sum0 / 4, 1e-6);
  EXPECT_NEAR(sum0 / 4, 0.361650, 1e-6);
  // With a second member of zero logits (log 2 each) the mean is over k, i, j: (sum0 + 4 log 2) / 8.
  const auto l3 = torch::stack({l, torch::zeros({2, 2})});
  EXPECT_NEAR(crlContrastiveLoss(l3).item<double>(), (sum0 + 4 * std::log(2.0)) / 8, 1e-6);
  // Its gradient is (sigmoid(x) - y) / n: at (0,1), x = 0, y = 0: 0.5 / 4.
  auto x = l.clone().requires_grad_(true);
  const auto g = torch::autograd::grad({crlContrastiveLoss(x)}, {x})[0];
  EXPECT_NEAR(g[0][1].item<double>(), 0.125, 1e-6);
  EXPECT_NEAR(g[0][0].item<double>(), (1.0 / (1.0 + std::exp(-2.0)) - 1.0) / 4, 1e-6);
  EXPECT_THROW(crlContrastiveLoss(torch::zeros({2, 3})), std::invalid_argument);
}

TEST(CrlLosses, LogitStatsUseTheEnsembleMean)
{
  // Members [[2, 0], [-1, 1]] and [[0, 4], [-3, 1]]: mean M = [[1, 2], [-2, 1]].
  // Row 0's argmax is 1 (wrong), row 1's is 1 (right): accuracy 0.5 (per member it would be 1 and 0.5).
  // Diagonal mean (1 + 1) / 2 = 1; off-diagonal mean (2 - 2) / 2 = 0.
  const auto l = torch::stack({torch::tensor({2.f, 0.f, -1.f, 1.f}).reshape({2, 2}),
                               torch::tensor({0.f, 4.f, -3.f, 1.f}).reshape({2, 2})});
  const auto s = crlLogitStats(l.requires_grad_(true));
  EXPECT_NEAR(s.accuracy.item<double>(), 0.5, 1e-7);
  EXPECT_NEAR(s.logits_pos.item<double>(), 1.0, 1e-7);
  EXPECT_NEAR(s.logits_neg.item<double>(), 0.0, 1e-7);
  EXPECT_FALSE(s.logits_pos.requires_grad());
  // A [B, B] matrix: [[3, 1, 0], [0, 0, 5], [1, 1, 2]]: argmaxes 0, 2, 2 -> 2 of 3 right;
  // diagonal (3 + 0 + 2) / 3 = 5/3; off-diagonal (1 + 0 + 0 + 5 + 1 + 1) / 6 = 8/6.
  const auto m = torch::tensor({3.f, 1.f, 0.f, 0.f, 0.f, 5.f, 1.f, 1.f, 2.f}).reshape({3, 3});
  const auto t = crlLogitStats(m);
  EXPECT_NEAR(t.accuracy.item<double>(), 2.0 / 3.0, 1e-6);
  EXPECT_NEAR(t.logits_pos.item<double>(), 5.0 / 3.0, 1e-6);
  EXPECT_NEAR(t.logits_neg.item<double>(), 8.0 / 6.0, 1e-6);
}

TEST(CrlLosses, DdpgBcNormalisesQWithoutGradientThroughTheScale)
{
  // q = [1, -3], log pi = [-1, -2], alpha 0.1: E q = -1, E|q| = 2.
  // L = -(-1) / (2 + 1e-6) - 0.1 * (-1.5) = 0.49999975 + 0.15 = 0.64999975.
  auto q = torch::tensor({1.0, -3.0}, torch::kDouble).requires_grad_(true);
  auto lp = torch::tensor({-1.0, -2.0}, torch::kDouble).requires_grad_(true);
  const auto loss = ddpgBcLoss(q, lp, 0.1);
  EXPECT_NEAR(loss.item<double>(), 1.0 / (2.0 + 1e-6) + 0.15, 1e-12);
  // dL/dq_i = -1 / (B * scale) = -1 / (2 * (2 + 1e-6)) for both (a scale with gradient would add
  // E q / (E|q|)^2 * sign(q_i) / B = -1/8 * sign(q_i)); dL/dlogpi_i = -alpha / B = -0.05.
  const auto g = torch::autograd::grad({loss}, {q, lp});
  EXPECT_NEAR(g[0][0].item<double>(), -1.0 / (2.0 * (2.0 + 1e-6)), 1e-12);
  EXPECT_NEAR(g[0][1].item<double>(), -1.0 / (2.0 * (2.0 + 1e-6)), 1e-12);
  EXPECT_NEAR(g[1][0].item<double>(), -0.05, 1e-12);
  EXPECT_NEAR(g[1][1].item<double>(), -0.05, 1e-12);
}

TEST(CrlLosses, AwrWeightsAreClippedAndDetached)
{
  // alpha 1, adv = [0, ln 2, 10]: weights [1, 2, min(e^10, 100) = 100]; log pi = [-1, -0.5, -0.01]:
  // L = -(1 * -1 + 2 * -0.5 + 100 * -0.01) / 3 = -(-3) / 3 = 1.
  auto adv = torch::tensor({0.0, std::log(2.0), 10.0}, torch::kDouble).requires_grad_(true);
  auto lp = torch::tensor({-1.0, -0.5, -0.01}, torch::kDouble).requires_grad_(true);
  const auto loss = awrLoss(adv, lp, 1.0);
  EXPECT_NEAR(loss.item<double>(), 1.0, 1e-12);
  const auto g = torch::autograd::grad({loss}, {adv, lp}, {}, false, false, true);
  EXPECT_FALSE(g[0].defined() && g[0].abs().sum().item<double>() != 0.0);
  // dL/dlogpi = -w / B: [-1/3, -2/3, -100/3].
  EXPECT_NEAR(g[1][2].item<double>(), -100.0 / 3.0, 1e-9);
}

// ------------------------------------------------------------------------------------------------ the method
TEST(Crl, NetworksHaveTheReferenceShapes)
{
  auto m = smallCrl();
  const auto p = m->named_parameters();
  // phi_k reads s (2) ++ a (2); psi_k reads g (2); both LayerNorm MLPs 16, 16 -> latent 8.
  for (const std::string k : {"0", "1"})
  {
    ASSERT_TRUE(p.contains("critic.phi" + k + ".fc0.weight")) << k;
    EXPECT_EQ(p["critic.phi" + k + ".fc0.weight"].sizes(), (std::vector<int64_t>{16, 4}));
    EXPECT_EQ(p["critic.phi" + k + ".fc2.weight"].sizes(), (std::vector<int64_t>{8, 16}));
    EXPECT_EQ(p["critic.psi" + k + ".fc0.weight"].sizes(), (std::vector<int64_t>{16, 2}));
    EXPECT_EQ(p["critic.psi" + k + ".fc2.weight"].sizes(), (std::vector<int64_t>{8, 16}));
    EXPECT_TRUE(p.contains("critic.phi" + k + ".ln1.weight"));
  }
  EXPECT_FALSE(p.contains("critic.phi2.fc0.weight"));
  EXPECT_FALSE(p.contains("value.phi0.fc0.weight"));  // ddpgbc needs no V
  // The actor reads [s; g] (4), no LayerNorm.
  EXPECT_EQ(p["actor.net.mlp.fc0.weight"].sizes(), (std::vector<int64_t>{16, 4}));
  EXPECT_FALSE(p.contains("actor.net.mlp.ln0.weight"));
  EXPECT_EQ(m->trainable().size(), p.size());
}

TEST(Crl, ActReturnsTheMeanAction)
{
  auto m = smallCrl();
  Frames obs, goals;
  obs.vec = torch::randn({5, 2});
  goals.vec = torch::randn({5, 2});
  const auto a = m->act(obs, goals);
  EXPECT_EQ(a.sizes(), (std::vector<int64_t>{5, 2}));
  EXPECT_TRUE(torch::equal(a, m->act(obs, goals)));  // deterministic: the mean
}

TEST(Crl, DdpgBcLossesAreFiniteAndRoutedToTheirNetworks)
{
  Fixture f;
  auto m = smallCrl();
  auto b = f.batch(1);
  const auto t = byName(m->losses(b));
  for (const std::string n : {"critic", "critic_accuracy", "critic_logits_pos", "critic_logits_neg", "actor", "q_mean",
                              "bc_mse"})
  {
    ASSERT_EQ(t.count(n), 1u) << n;
    EXPECT_EQ(t.at(n).value.numel(), 1) << n;
    EXPECT_TRUE(std::isfinite(t.at(n).value.item<double>())) << n;
  }
  EXPECT_EQ(t.count("value"), 0u);
  const auto& critic = t.at("critic");
  const auto& actor = t.at("actor");
  // Binary NCE at initialisation, near log 2 per entry.
  EXPECT_GT(critic.value.item<double>(), 0.0);
  const double acc = t.at("critic_accuracy").value.item<double>();
  EXPECT_GE(acc, 0.0);
  EXPECT_LE(acc, 1.0);
  // Trained terms reach their own networks only, and together every trainable parameter; logged terms none.
  EXPECT_EQ(ids(critic.params), ids(paramsUnder(*m, "critic.")));
  EXPECT_EQ(ids(actor.params), ids(paramsUnder(*m, "actor.")));
  EXPECT_EQ(ids(critic.params).size() + ids(actor.params).size(), ids(m->trainable()).size());
  for (const std::string n : {"critic_accuracy", "critic_logits_pos", "critic_logits_neg", "q_mean", "bc_mse"})
    EXPECT_TRUE(t.at(n).params.empty()) << n;
  // The contrastive loss trains both phi and psi.
  EXPECT_GT(gradMass(critic.value, paramsUnder(*m, "critic.phi")), 0.0);
  EXPECT_GT(gradMass(critic.value, paramsUnder(*m, "critic.psi")), 0.0);
  EXPECT_GT(gradMass(actor.value, actor.params), 0.0);
}

TEST(Crl, TheQTermReachesTheActorThroughItsAction)
{
  // alpha 0: the actor loss is -E q / (E|q| + 1e-6) alone, q = min_k f_k(s, clip(mu), g), so it lies in [-1, 1]
  // and its gradient reaches the actor only through mu (the mean head starts near 0, inside the clip).
  Fixture f;
  auto m = smallCrl("alpha: 0.0\n");
  auto b = f.batch(2);
  const auto t = byName(m->losses(b));
  const auto& actor = t.at("actor");
  EXPECT_LE(std::abs(actor.value.item<double>()), 1.0 + 1e-6);
  EXPECT_GT(gradMass(actor.value, actor.params), 0.0);
}

TEST(Crl, SameSeedSameLosses)
{
  Fixture f;
  auto m = smallCrl();
  auto b1 = f.batch(7), b2 = f.batch(7);
  const auto t1 = byName(m->losses(b1)), t2 = byName(m->losses(b2));
  for (const auto& kv : t1)
    EXPECT_EQ(kv.second.value.item<double>(), t2.at(kv.first).value.item<double>()) << kv.first;
}

TEST(Crl, AfterStepChangesNothingWithoutTargets)
{
  // CRL has no target networks: afterStep() is a no-op and every parameter is trainable.
  auto m = smallCrl();
  std::vector<torch::Tensor> before;
  for (const auto& p : m->parameters())
    before.push_back(p.detach().clone());
  m->afterStep();
  const auto after = m->parameters();
  ASSERT_EQ(after.size(), before.size());
  for (size_t i = 0; i < after.size(); ++i)
    EXPECT_TRUE(torch::equal(after[i], before[i])) << i;
  EXPECT_EQ(ids(m->trainable()), ids(m->parameters()));
}

TEST(Crl, AwrAddsABilinearValueWithItsOwnContrastiveLoss)
{
  Fixture f;
  auto m = smallCrl("actor_loss: awr\nalpha: 3.0\n");
  const auto p = m->named_parameters();
  // V(s, g): one member, phi(s) without the action.
  ASSERT_TRUE(p.contains("value.phi0.fc0.weight"));
  EXPECT_EQ(p["value.phi0.fc0.weight"].sizes(), (std::vector<int64_t>{16, 2}));
  EXPECT_FALSE(p.contains("value.phi1.fc0.weight"));
  auto b = f.batch(3);
  const auto t = byName(m->losses(b));
  for (const std::string n : {"critic", "value", "value_accuracy", "value_logits_pos", "value_logits_neg", "actor",
                              "adv_mean", "bc_mse"})
  {
    ASSERT_EQ(t.count(n), 1u) << n;
    EXPECT_TRUE(std::isfinite(t.at(n).value.item<double>())) << n;
  }
  EXPECT_EQ(t.count("q_mean"), 0u);
  EXPECT_EQ(ids(t.at("value").params), ids(paramsUnder(*m, "value.")));
  EXPECT_EQ(ids(t.at("critic").params), ids(paramsUnder(*m, "critic.")));
  EXPECT_EQ(ids(t.at("actor").params), ids(paramsUnder(*m, "actor.")));
  EXPECT_EQ(t.at("value").params.size() + t.at("critic").params.size() + t.at("actor").params.size(),
            m->trainable().size());
  EXPECT_GT(gradMass(t.at("value").value, t.at("value").params), 0.0);
  // The advantage is computed without gradient: the actor loss does not reach the critic or the value.
  EXPECT_EQ(gradMass(t.at("actor").value, paramsUnder(*m, "critic.")), 0.0);
  EXPECT_EQ(gradMass(t.at("actor").value, paramsUnder(*m, "value.")), 0.0);
}

TEST(Crl, LearntStdSamplesTheCriticsActionAndTrainsTheStd)
{
  Fixture f;
  auto m = smallCrl("const_std: false\n");
  const auto p = m->named_parameters();
  ASSERT_TRUE(p.contains("actor.log_std"));
  auto b = f.batch(4);
  const auto t = byName(m->losses(b));
  const auto& actor = t.at("actor");
  EXPECT_TRUE(std::isfinite(actor.value.item<double>()));
  EXPECT_EQ(ids(actor.params).count(p["actor.log_std"].unsafeGetTensorImpl()), 1u);
  EXPECT_GT(gradMass(actor.value, {p["actor.log_std"]}), 0.0);
}

// ------------------------------------------------------------------------------------------------ settings
TEST(CrlSettings, DefaultsAreTheReferences)
{
  const auto j = crlSpec().read(ConfigNode::empty());
  EXPECT_DOUBLE_EQ(j.at("alpha").get<double>(), 0.1);
  EXPECT_EQ(j.at("latent_dim").get<int>(), 512);
  EXPECT_EQ(j.at("actor_loss").get<std::string>(), "ddpgbc");
  EXPECT_DOUBLE_EQ(j.at("value_p_curgoal").get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j.at("value_p_trajgoal").get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j.at("value_p_randomgoal").get<double>(), 0.0);
  EXPECT_TRUE(j.at("value_geom_sample").get<bool>());
  EXPECT_DOUBLE_EQ(j.at("actor_p_trajgoal").get<double>(), 1.0);
  EXPECT_FALSE(j.at("actor_geom_sample").get<bool>());
  EXPECT_DOUBLE_EQ(j.at("discount").get<double>(), 0.99);
  EXPECT_TRUE(j.at("const_std").get<bool>());
  EXPECT_EQ(j.at("hidden").get<int>(), 512);
  EXPECT_EQ(j.at("depth").get<int>(), 3);
  EXPECT_FALSE(j.contains("tau"));  // no target networks
  EXPECT_EQ(crlSpec().name, "crl");
}

TEST(CrlSettings, BadValuesNameTheKnob)
{
  EXPECT_NE(configErrorOf("alpha: -1.0\n").find("alpha"), std::string::npos);
  EXPECT_NE(configErrorOf("latent_dim: 0\n").find("latent_dim"), std::string::npos);
  EXPECT_NE(configErrorOf("actor_loss: sac\n").find("actor_loss"), std::string::npos);
  EXPECT_NE(configErrorOf("value_geom_sample: maybe\n").find("value_geom_sample"), std::string::npos);
  EXPECT_EQ(configErrorOf("alpha: 0.03\nactor_loss: awr\n"), "");
}

TEST(CrlSettings, GoalMixesMustSumToOne)
{
  EXPECT_NE(configErrorOf("value_p_trajgoal: 0.5\n").find("value_p_randomgoal"), std::string::npos);
  EXPECT_NE(configErrorOf("actor_p_randomgoal: 0.5\n").find("actor_p_randomgoal"), std::string::npos);
  // The paper's random-goal probability as the actor's mix: fine.
  EXPECT_EQ(configErrorOf("actor_p_randomgoal: 0.3\nactor_p_trajgoal: 0.7\n"), "");
}

TEST(CrlSettings, MakeRefusesBadJson)
{
  const auto spec = crlSpec();
  auto j = spec.read(yaml("encoder: none\nhidden: 8\ndepth: 1\nlatent_dim: 4\n"));
  j["actor_loss"] = "sac";
  EXPECT_THROW(spec.make(j, kShapes), ConfigError);
}

}  // namespace methods
}  // namespace pldm
