// Model architectures (parameter counts equal the paper's), the loss terms against hand computations, and
// gradient flow into the encoder and the predictor.

#include "pldm/model/losses.h"
#include "pldm/model/registry.h"
#include "pldm/model/world_model.h"
#include "../core/test_util.h"
#include "model_test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

namespace pldm
{
namespace model
{
TEST(Models, TwoRoomsFaithfulParameterCountsMatchThePaper)
{
  ModelConfig c;  // impala + gru, 512, tied LN
  auto m = makeWorldModel(c);
  EXPECT_EQ(m->encoderParameters(), 1426096);
  EXPECT_EQ(m->totalParameters(), 2218672);
  auto z = m->encode(torch::randn({3, 2, 65, 65}));
  EXPECT_EQ(z.sizes(), (std::vector<int64_t>{3, 512}));
  auto r = m->rollout(0, z, torch::randn({5, 3, 2}));
  EXPECT_EQ(r.sizes(), (std::vector<int64_t>{6, 3, 512}));
  EXPECT_TRUE(torch::allclose(r[0], z));
}

TEST(Models, MazeFaithfulParameterCountsMatchThePaper)
{
  ModelConfig c;
  c.encoder = "menet6";
  c.predictor = "conv";
  c.input_channels = 3;
  c.image_size = 64;
  c.proprio_dim = 2;
  auto m = makeWorldModel(c);
  EXPECT_EQ(m->encoderParameters(), 33296);
  EXPECT_EQ(m->totalParameters() - m->encoderParameters(), 20370);
  auto z = m->encode(torch::randn({2, 3, 64, 64}), torch::randn({2, 2}));
  EXPECT_EQ(z.sizes(), (std::vector<int64_t>{2, 18, 26, 26}));
  EXPECT_EQ(m->predict(0, z, torch::randn({2, 2})).sizes(), z.sizes());
}

namespace
{
using test::mazeImageConfig;

/// The shipped spatial maze models' architecture (spatial_5maps.yaml, spatial_pool_5maps.yaml).
ModelConfig mazeSpatialConfig(const std::string& predictor, const std::string& pool)
{
  ModelConfig c = mazeImageConfig("maze_spatial", predictor);
  c.spatial_pool = pool;
  return c;
}
}  // namespace

TEST(Models, MazeSpatialLatentHasOnePixelPerCellAndALocalPredictor)
{
  ModelConfig c = mazeSpatialConfig("cell_conv", "avg");
  auto m = makeWorldModel(c);
  // conv0 3->8 4x4, conv1 8->16 4x4, conv2 16->16 3x3, conv3 16->4 1x1; predictor conv 8->16 3x3, conv 16->6 1x1.
  EXPECT_EQ(m->encoderParameters(), (3 * 16 * 8 + 8) + (8 * 16 * 16 + 16) + (16 * 9 * 16 + 16) + (16 * 4 + 4));
  EXPECT_EQ(m->totalParameters() - m->encoderParameters(), (8 * 9 * 16 + 16) + (16 * 6 + 6));
  const auto vel = torch::tensor({{0.5f, -2.0f}, {3.0f, 1.0f}});
  const auto z = m->encode(torch::rand({2, 3, 64, 64}) * 255, vel);
  ASSERT_EQ(z.sizes(), (std::vector<int64_t>{2, 6, 6, 6}));
  // The velocity rides along as two constant planes.
  for (int i = 0; i < 2; ++i)
    for (int p = 0; p < 2; ++p)
      EXPECT_TRUE(torch::allclose(z[i][4 + p], torch::full({6, 6}, vel[i][p].item<float>())));
  // Locality: a change in one cell moves the next latent only in that cell's 3x3 neighbourhood.
  torch::NoGradGuard ng;
  const auto a = torch::randn({2, 2});
  auto z2 = z.clone();
  z2.index_put_({0, 0, 0, 0}, z2.index({0, 0, 0, 0}) + 5.0);
  const auto diff = (m->predict(0, z2, a) - m->predict(0, z, a)).abs().sum(1)[0];  // [6, 6]
  EXPECT_GT(diff.index({0, 0}).item<float>(), 0.0f);
  EXPECT_GT(diff.narrow(0, 0, 2).narrow(1, 0, 2).sum().item<float>(), 0.0f);
  EXPECT_EQ(diff.narrow(0, 2, 4).sum().item<float>(), 0.0f);
  EXPECT_EQ(diff.narrow(1, 2, 4).sum().item<float>(), 0.0f);
  // Spatial knobs round-trip through a checkpoint's JSON, and other architectures do not carry them.
  const auto back = ModelConfig::fromJson(c.toJson());
  EXPECT_EQ(back.spatial_channels, 4);
  EXPECT_EQ(back.spatial_side, 6);
  EXPECT_FALSE(ModelConfig().toJson().contains("spatial_side"));
}

TEST(Models, MazeSpatialPoolVariantKeepsSubCellPositionAndAGlobalVelocity)
{
  ModelConfig c = mazeSpatialConfig("cell_pool", "s2d");
  auto m = makeWorldModel(c);
  // s2d: conv3 is 16->4 2x2 stride 2. cell_pool: conv 8->16 3x3, conv 16->4 1x1, Linear 20->32, Linear 32->2.
  EXPECT_EQ(m->encoderParameters(), (3 * 16 * 8 + 8) + (8 * 16 * 16 + 16) + (16 * 9 * 16 + 16) + (16 * 4 * 4 + 4));
  EXPECT_EQ(m->totalParameters() - m->encoderParameters(),
            (8 * 9 * 16 + 16) + (16 * 4 + 4) + (20 * 32 + 32) + (32 * 2 + 2));
  torch::NoGradGuard ng;
  const auto vel = torch::tensor({{0.5f, -2.0f}, {3.0f, 1.0f}});
  const auto z = m->encode(torch::rand({2, 3, 64, 64}) * 255, vel);
  ASSERT_EQ(z.sizes(), (std::vector<int64_t>{2, 6, 6, 6}));
  // The predicted velocity stays one vector (constant planes), and it depends on a far cell's content, which the
  // velocity planes of cell_conv cannot (their update sees a 3x3 neighbourhood only).
  const auto a = torch::randn({2, 2});
  const auto next = m->predict(0, z, a);
  for (int i = 0; i < 2; ++i)
    for (int p = 0; p < 2; ++p)
      EXPECT_TRUE(torch::allclose(next[i][4 + p], torch::full({6, 6}, next[i][4 + p][0][0].item<float>())));
  auto z2 = z.clone();
  z2.index_put_({0, 0, 5, 5}, z2.index({0, 0, 5, 5}) + 5.0);
  const auto moved = m->predict(0, z2, a);
  EXPECT_GT((moved[0][4] - next[0][4]).abs().max().item<float>(), 0.0f);
  // The grid update stays local: cell (5, 5) moves only its 3x3 neighbourhood's observation channels.
  const auto diff = (moved - next).narrow(1, 0, 4).abs().sum(1)[0];
  EXPECT_EQ(diff.narrow(0, 0, 4).sum().item<float>(), 0.0f);
  EXPECT_EQ(diff.narrow(1, 0, 4).sum().item<float>(), 0.0f);
  const auto back = ModelConfig::fromJson(c.toJson());
  EXPECT_EQ(back.spatial_pool, "s2d");
  EXPECT_EQ(back.predictor, "cell_pool");
  // Bad input names the knob.
  auto bad = ConfigNode::loadString("model: {encoder: maze_spatial, predictor: cell_conv, spatial_pool: max}\n", "m.yaml");
  EXPECT_NE(test::errorOf<ConfigError>([&] { ModelConfig::fromConfig(bad.child("model")); }).find("spatial_pool"),
            std::string::npos);
  c.proprio_dim = 0;
  EXPECT_THROW(makeWorldModel(c), ConfigError);
}

TEST(Models, MazeGlimpsePredictorReadsTheWallMapOnlyAroundTheKeypointAndCarriesIt)
{
  ModelConfig c = mazeImageConfig("maze_glimpse", "glimpse");
  c.latent_dim = 8;
  c.spatial_channels = 2;
  c.spatial_side = 16;
  auto m = makeWorldModel(c);
  // conv0 3->8 4x4, conv1 8->16 4x4, conv2 16->16 3x3, heat 16->1, map 16->2, fc 16*64->8, LayerNorm 8;
  // predictor: Linear(12 + 2 + 2*25 -> 16), Linear(16 -> 16), Linear(16 -> 12) (the LayerNorm is the encoder's).
  EXPECT_EQ(m->encoderParameters(), (3 * 16 * 8 + 8) + (8 * 16 * 16 + 16) + (16 * 9 * 16 + 16) + (16 + 1) +
                                        (16 * 2 + 2) + (16 * 64 * 8 + 8) + 2 * 8);
  EXPECT_EQ(m->totalParameters() - m->encoderParameters(), (64 * 16 + 16) + (16 * 16 + 16) + (16 * 12 + 12));
  torch::NoGradGuard ng;
  const auto vel = torch::tensor({{0.5f, -2.0f}, {3.0f, 1.0f}});
  const auto z = m->encode(torch::rand({2, 3, 64, 64}) * 255, vel);
  ASSERT_EQ(z.sizes(), (std::vector<int64_t>{2, 8 + 2 + 2 + 2 * 16 * 16}));
  // [obs 8 | keypoint 2 (image position x 3) | velocity 2 | map]: the velocity is passed through.
  EXPECT_TRUE(torch::allclose(z.narrow(1, 10, 2), vel));
  EXPECT_LE(z.narrow(1, 8, 2).abs().max().item<float>(), 3.0f);
  // Put both keypoints at map pixel (row 4, col 12): x = -1 + 12 * 2/15, y = -1 + 4 * 2/15 (scaled by 3).
  auto zk = z.clone();
  zk.narrow(1, 8, 1).fill_(3.0 * (-1.0 + 12.0 * 2.0 / 15.0));
  zk.narrow(1, 9, 1).fill_(3.0 * (-1.0 + 4.0 * 2.0 / 15.0));
  const auto a = torch::randn({2, 2});
  const auto next = m->predict(0, zk, a);
  // The map is carried unchanged (walls do not move).
  EXPECT_TRUE(torch::equal(next.narrow(1, 12, 512), zk.narrow(1, 12, 512)));
  auto mapAt = [](torch::Tensor t, int ch, int row, int col) { return t.narrow(1, 12 + ch * 256 + row * 16 + col, 1); };
  // Map pixels well outside the 5 x 5 glimpse (rows 2..6, columns 10..14) change nothing; one inside it does.
  auto far = zk.clone();
  mapAt(far, 0, 4, 2).add_(10.0);
  mapAt(far, 1, 12, 12).add_(10.0);
  EXPECT_TRUE(torch::equal(m->predict(0, far, a).narrow(1, 0, 12), next.narrow(1, 0, 12)));
  auto near = zk.clone();
  mapAt(near, 1, 6, 13).add_(10.0);
  EXPECT_GT((m->predict(0, near, a) - next).narrow(1, 0, 12).abs().max().item<float>(), 0.0f);
  const auto back = ModelConfig::fromJson(c.toJson());
  EXPECT_EQ(back.spatial_side, 16);
  EXPECT_EQ(back.spatial_channels, 2);
  EXPECT_EQ(m->costDims(), 12);  // the map is context: equal in every sample of a plan
  // glimpse_obs: maze_cnn gives the obs part maze_cnn's trunk (obs0 3->8 5x5, obs1 8->16 3x3, fc 16*81->8) and the
  // keypoint and map a trunk of width 4 (conv0 3->4 4x4, conv1 4->4 4x4, heat 4->1, map 4->2).
  c.glimpse_obs = "maze_cnn";
  auto m2 = makeWorldModel(c);
  EXPECT_EQ(m2->encoderParameters(), (3 * 25 * 8 + 8) + (8 * 9 * 16 + 16) + (16 * 81 * 8 + 8) + 2 * 8 +
                                         (3 * 16 * 4 + 4) + (4 * 16 * 4 + 4) + (4 + 1) + (4 * 2 + 2));
  EXPECT_EQ(m2->encode(torch::rand({2, 3, 64, 64}) * 255, vel).sizes(), z.sizes());
  EXPECT_EQ(ModelConfig::fromJson(c.toJson()).glimpse_obs, "maze_cnn");
  // Bad input names the knob.
  auto bad = ConfigNode::loadString("model: {encoder: maze_glimpse, predictor: glimpse, spatial_side: 4}\n", "m.yaml");
  EXPECT_NE(test::errorOf<ConfigError>([&] { ModelConfig::fromConfig(bad.child("model")); }).find("spatial_side"),
            std::string::npos);
  auto mismatch = ConfigNode::loadString("model: {encoder: maze_glimpse, predictor: mlp}\n", "m.yaml");
  EXPECT_NE(test::errorOf<ConfigError>([&] { ModelConfig::fromConfig(mismatch.child("model")); })
                .find("maze_glimpse takes glimpse"),
            std::string::npos);
}

namespace
{
/// An Ant model config: the 29-d state (27 dims passed through), 8 efforts.
ModelConfig antConfig(const std::string& predictor, int hidden, int xy_embed, int ensemble)
{
  ModelConfig c;
  c.encoder = "ant_mlp";
  c.predictor = predictor;
  c.proprio_dim = 27;
  c.action_dim = 8;
  c.hidden = hidden;
  c.xy_embed = xy_embed;
  c.ensemble = ensemble;
  return c;
}
}  // namespace

TEST(Models, AntFaithfulEnsembleParameterCountMatchesThePaper)
{
  const ModelConfig c = antConfig("ant_mlp", 256, 256, 5);
  auto m = makeWorldModel(c);
  // Paper: 1,072,007 = 5 predictors x 214,299 + 512 for the shared output LayerNorm.
  const int64_t shared_ln = 512;
  EXPECT_EQ(m->totalParameters() - (m->encoderParameters() - shared_ln), 1072007);
  auto z = m->encode(torch::randn({4, 29}));
  EXPECT_EQ(z.sizes(), (std::vector<int64_t>{4, 283}));
  EXPECT_EQ(m->rolloutAll(z, torch::randn({3, 4, 8})).sizes(), (std::vector<int64_t>{5, 4, 4, 283}));
}

TEST(Models, AntXyEmbedSetsTheLatentWidthAndIsWrittenOnlyWhenNotThePapers)
{
  ModelConfig c = antConfig("ant_mlp", 128, 64, 2);
  auto m = makeWorldModel(c);
  auto z = m->encode(torch::randn({4, 29}));
  EXPECT_EQ(z.sizes(), (std::vector<int64_t>{4, 91}));
  // One member: (99 -> 128) + LN + (128 -> 128) + LN + (128 -> 91); the shared output LayerNorm is the encoder's.
  const int64_t member = (99 * 128 + 128) + 256 + (128 * 128 + 128) + 256 + (128 * 91 + 91);
  const int64_t encoder = (2 * 32 + 32) + 64 + (32 * 64 + 64) + 2 * 64;
  EXPECT_EQ(m->encoderParameters(), encoder);
  EXPECT_EQ(m->totalParameters(), encoder + 2 * member);
  EXPECT_EQ(m->rolloutAll(z, torch::randn({3, 4, 8})).sizes(), (std::vector<int64_t>{2, 4, 4, 91}));
  // A checkpoint records the width only where it is not the paper's, so the faithful checkpoints read as before.
  EXPECT_EQ(c.toJson().value("xy_embed", 0), 64);
  EXPECT_EQ(ModelConfig::fromJson(c.toJson()).xy_embed, 64);
  c.xy_embed = 256;
  EXPECT_FALSE(c.toJson().contains("xy_embed"));
  EXPECT_EQ(ModelConfig::fromJson(c.toJson()).xy_embed, 256);
}

TEST(Models, AntResidualPredictorAddsItsMlpToTheLatentUnderTheSharedNorm)
{
  ModelConfig c = antConfig("ant_residual", 32, 16, 1);
  auto m = makeWorldModel(c);
  const auto z = m->encode(torch::randn({3, 29}));
  const auto a = torch::randn({3, 8});
  // With the last layer zeroed the MLP adds nothing, so a step returns the (already normalised) latent itself;
  // the direct form would return the LayerNorm of the bias, the same row for every input.
  {
    torch::NoGradGuard no_grad;
    for (auto& p : m->named_parameters())
      if (p.key().find("predictor0.fc2") != std::string::npos)
        p.value().zero_();
  }
  EXPECT_TRUE(torch::allclose(m->predict(0, z, a), z, 1e-4, 1e-4));
  c.predictor = "ant_mlp";
  EXPECT_EQ(makeWorldModel(c)->totalParameters(), m->totalParameters());
}

TEST(Models, EnsembleMembersShareTheEncoderButNotTheirWeights)
{
  ModelConfig single;
  single.encoder = "fast_cnn";
  single.predictor = "mlp";
  single.latent_dim = 16;
  ModelConfig c = single;
  c.ensemble = 3;
  auto m = makeWorldModel(c);
  const auto z = m->encode(torch::randn({2, 2, 65, 65}));
  const auto a = torch::randn({2, 2});
  EXPECT_FALSE(torch::allclose(m->predict(0, z, a), m->predict(1, z, a)));
  const int64_t one = makeWorldModel(single)->totalParameters();
  const int64_t pred = one - m->encoderParameters();
  EXPECT_EQ(m->totalParameters(), m->encoderParameters() + 3 * pred);
}

TEST(Models, FastModelIsSmall)
{
  ModelConfig c;  // the fast.yaml architecture
  c.encoder = "fast_cnn";
  c.predictor = "mlp";
  c.latent_dim = 32;
  c.hidden = 256;
  c.fast_channels = 32;
  auto m = makeWorldModel(c);
  EXPECT_EQ(m->encoderParameters(), 107952);
  EXPECT_EQ(m->totalParameters(), 190928);
  EXPECT_EQ(m->encode(torch::randn({2, 2, 65, 65})).sizes(), (std::vector<int64_t>{2, 32}));
}

TEST(Models, BadArchitectureIsRejected)
{
  auto cfg = ConfigNode::loadString("model: {encoder: impala, predictor: conv}\n", "m.yaml");
  EXPECT_THROW(ModelConfig::fromConfig(cfg.child("model")), ConfigError);
  auto cfg2 = ConfigNode::loadString("model: {encoder: resnet}\n", "m.yaml");
  EXPECT_THROW(ModelConfig::fromConfig(cfg2.child("model")), ConfigError);
}

TEST(Models, EveryRegisteredEncoderBuildsWithItsPredictors)
{
  // Parameter counts (encoder, whole model) of every pairing a config may choose, on small shapes, as the
  // architectures had them before the registries; a change here changes checkpoints.
  const std::map<std::string, std::pair<int64_t, int64_t>> expected = {
      {"impala/gru", {263536, 276592}},          {"impala/mlp", {263536, 362928}},
      {"fast_cnn/gru", {210448, 223504}},        {"fast_cnn/mlp", {210448, 309840}},
      {"menet6/conv", {33296, 53666}},           {"maze_cnn/mlp", {22560, 23474}},
      {"maze_spatial/cell_conv", {4810, 5758}},  {"maze_spatial/cell_pool", {4810, 6462}},
      {"maze_glimpse/glimpse", {21259, 23039}},  {"ant_mlp/ant_mlp", {9120, 48854}},
      {"ant_mlp/ant_residual", {9120, 48854}},   // the same weights as ant_mlp, used residually
  };
  ModelConfig flat;  // 2 x 65 x 65 Two-Rooms frames
  flat.latent_dim = 64;
  ModelConfig maze = mazeImageConfig("", "");
  maze.latent_dim = 16;
  maze.spatial_channels = 2;
  ModelConfig ant;
  ant.proprio_dim = 27;
  ant.action_dim = 8;
  ant.hidden = 32;
  ant.ensemble = 2;
  std::set<std::string> built;
  for (const auto& encoder : encoderRegistry().names())
    for (const auto& predictor : encoderRegistry().at(encoder).predictors)
    {
      const std::string pair = encoder + "/" + predictor;
      SCOPED_TRACE(pair);
      ASSERT_NE(predictorRegistry().find(predictor), nullptr);
      const auto it = expected.find(pair);
      ASSERT_NE(it, expected.end()) << "no expected parameter counts for " << pair;
      ModelConfig c = encoder == "ant_mlp" ? ant : (encoder == "impala" || encoder == "fast_cnn") ? flat : maze;
      c.encoder = encoder;
      c.predictor = predictor;
      const auto m = makeWorldModel(c);
      EXPECT_EQ(m->encoderParameters(), it->second.first);
      EXPECT_EQ(m->totalParameters(), it->second.second);
      built.insert(pair);
    }
  EXPECT_EQ(built.size(), expected.size());
  // Unregistered names and pairings are errors that list what is registered.
  ModelConfig unknown;
  unknown.encoder = "resnet";
  const std::string err = test::errorOf<ConfigError>([&] { makeWorldModel(unknown); });
  EXPECT_NE(err.find("unknown encoder `resnet`"), std::string::npos) << err;
  EXPECT_NE(err.find(encoderRegistry().listing()), std::string::npos) << err;
  auto bad_predictor = ConfigNode::loadString("model: {predictor: resnet}\n", "m.yaml");
  EXPECT_NE(test::errorOf<ConfigError>([&] { ModelConfig::fromConfig(bad_predictor.child("model")); })
                .find(predictorRegistry().listing()),
            std::string::npos);
  auto bad_pair = ConfigNode::loadString("model: {encoder: maze_cnn, predictor: gru}\n", "m.yaml");
  EXPECT_NE(test::errorOf<ConfigError>([&] { ModelConfig::fromConfig(bad_pair.child("model")); })
                .find("maze_cnn takes mlp"),
            std::string::npos);
}

TEST(Models, ActionChunkedPredictorPredictsEveryCthStep)
{
  ModelConfig c = test::tinyTwoRoomsModelConfig();
  c.action_chunk = 3;
  torch::manual_seed(0);
  auto m = makeWorldModel(c);
  torch::NoGradGuard ng;
  const auto z0 = m->encode(torch::randn({4, 2, 65, 65}));
  const auto acts = torch::randn({6, 4, 2});  // [T, N, A]
  const auto r = m->rollout(0, z0, acts);
  ASSERT_EQ(r.sizes(), (std::vector<int64_t>{3, 4, 8}));  // z0, z3, z6
  // By hand: one call per chunk on the chunk's actions laid out [a_t, a_t+1, a_t+2] per row.
  const auto chunk0 = torch::cat({acts[0], acts[1], acts[2]}, 1);
  const auto z3 = m->predict(0, z0, chunk0);
  EXPECT_TRUE(torch::allclose(r[1], z3, 1e-5, 1e-6));
  EXPECT_TRUE(torch::allclose(r[2], m->predict(0, z3, torch::cat({acts[3], acts[4], acts[5]}, 1)), 1e-5, 1e-6));
  EXPECT_THROW(m->rollout(0, z0, torch::randn({5, 4, 2})), std::invalid_argument);  // not whole chunks
  // Config: only the mlp predictor takes chunks; old checkpoints' configs (no key) are one-step models.
  auto bad = ConfigNode::loadString("model: {encoder: fast_cnn, predictor: gru, action_chunk: 2}\n", "m.yaml");
  EXPECT_THROW(ModelConfig::fromConfig(bad.child("model")), ConfigError);
  auto j = c.toJson();
  EXPECT_EQ(ModelConfig::fromJson(j).action_chunk, 3);
  j.erase("action_chunk");
  EXPECT_EQ(ModelConfig::fromJson(j).action_chunk, 1);
}

TEST(Losses, ChunkedPredictionsAreComparedWithEveryCthEncoding)
{
  // T = 5 frames, predictions at frames 0, 2, 4 (chunk 2): sim uses frames 2 and 4 only.
  auto z = torch::zeros({5, 2, 2});
  z[1].fill_(100.0);  // frames 1 and 3 have no prediction: they must not enter the sim term
  z[3].fill_(100.0);
  z[2].fill_(1.0);
  auto zhat = torch::zeros({1, 3, 2, 2});
  zhat[0][2].fill_(3.0);  // frame 4's prediction, target 0: squared error 9
  LossConfig cfg;
  cfg.idm = 0.0;
  JepaLoss loss(cfg, std::vector<int64_t>{2}, 2);
  const auto out = loss->forward(z, zhat, torch::zeros({4, 2, 2}));
  for (const auto& kv : out.terms)
  {
    if (kv.first == "sim")
    {
      EXPECT_NEAR(kv.second.item<double>(), (1.0 + 9.0) / 2.0, 1e-6);  // mean of errors 1 (frame 2) and 9 (frame 4)
    }
  }
  EXPECT_THROW(loss->forward(z, torch::zeros({1, 4, 2, 2}), torch::zeros({4, 2, 2})), std::invalid_argument);
}

TEST(Losses, VarianceAndCovarianceByHand)
{
  // x = [0, 0.5]: unbiased var 0.125, std sqrt(0.1251) = 0.353695, hinge 1 - std.
  EXPECT_NEAR(varianceLoss(torch::tensor({0.0f, 0.5f}).view({2, 1})).item<double>(), 1.0 - std::sqrt(0.1251), 1e-6);
  EXPECT_NEAR(varianceLoss(torch::tensor({0.0f, 2.0f}).view({2, 1})).item<double>(), 0.0, 1e-7);
  // x = [[1,2],[3,4],[5,0]]: C = [[4,-2],[-2,4]] -> off-diagonal squares 8, / (D (D-1)) = 4.
  const auto x = torch::tensor({1.f, 2.f, 3.f, 4.f, 5.f, 0.f}).view({3, 2});
  EXPECT_NEAR(covarianceLoss(x).item<double>(), 4.0, 1e-5);
  // The Gram-matrix path (D > N) gives the explicit covariance's value.
  torch::manual_seed(0);
  const auto y = torch::randn({4, 9});
  const auto yc = y - y.mean(0, true);
  const auto c = torch::mm(yc.t(), yc) / 3.0;
  const double expect = ((c.pow(2).sum() - c.diag().pow(2).sum()) / (9.0 * 8.0)).item<double>();
  EXPECT_NEAR(covarianceLoss(y).item<double>(), expect, 1e-5);
}

TEST(Losses, EveryTermByHand)
{
  // T = 3, B = 2, D = 2, K = 1, written out so every mean can be checked by hand.
  const float zv[3][2][2] = {{{0, 1}, {2, 3}}, {{1, 1}, {2, 5}}, {{2, 0}, {4, 3}}};
  const float pv[3][2][2] = {{{0, 1}, {2, 3}}, {{1, 2}, {2, 4}}, {{3, 0}, {4, 3}}};
  auto z = torch::from_blob(const_cast<float*>(&zv[0][0][0]), {3, 2, 2}).clone();
  auto zhat = torch::from_blob(const_cast<float*>(&pv[0][0][0]), {1, 3, 2, 2}).clone();
  auto acts = torch::zeros({2, 2, 2});
  LossConfig cfg;
  cfg.idm = 0.0;
  JepaLoss loss(cfg, std::vector<int64_t>{2}, 2);
  const auto out = loss->forward(z, zhat, acts);
  auto term = [&](const std::string& n) {
    for (const auto& kv : out.terms)
      if (kv.first == n)
        return kv.second.item<double>();
    ADD_FAILURE() << "no term " << n;
    return 0.0;
  };
  // sim: squared errors at t = 1, 2: (0 + 1 + 0 + 1) + (1 + 0 + 0 + 0) = 3 over 8 entries.
  EXPECT_NEAR(term("sim"), 3.0 / 8.0, 1e-6);
  // time-sim: diffs t0->t1: (1,0,0,2) sq 1+0+0+4 = 5; t1->t2: (1,-1,2,-2) sq 1+1+4+4 = 10; 15 / 8.
  EXPECT_NEAR(term("sim_t"), 15.0 / 8.0, 1e-6);
  // std at t = 0 over the batch: dims (0, 2) and (1, 3): var 2 each -> std ~1.414 -> hinge 0.
  EXPECT_NEAR(term("std"), 0.0, 1e-6);
  // cov at t = 0: xc = [[-1,-1],[1,1]] -> C = [[2,2],[2,2]] -> off-diagonal squares 8 / 2 = 4.
  EXPECT_NEAR(term("cov"), 4.0, 1e-5);
  // std_t over t = 1, 2 per trajectory: b0 dims (1,2),(1,0): var 0.5, 0.5; b1 (2,4),(5,3): var 2, 2.
  const double s05 = std::sqrt(0.5 + 1e-4), s2 = std::sqrt(2.0 + 1e-4);
  EXPECT_NEAR(term("std_t"), (2 * std::max(0.0, 1 - s05) + 2 * std::max(0.0, 1 - s2)) / 4.0, 1e-6);
  const double total = 1.0 * 3.0 / 8.0 + cfg.std * 0.0 + cfg.cov * 4.0 + cfg.std_t * term("std_t") + cfg.sim_t * 15.0 / 8.0;
  EXPECT_NEAR(out.total.item<double>(), total, 1e-4);

  // The paper's variant: variance/covariance at every t, averaged.
  cfg.var_cov_all_steps = true;
  JepaLoss all(cfg, std::vector<int64_t>{2}, 2);
  const auto out_all = all->forward(z, zhat, acts);
  double cov_all = 0;
  for (int t = 0; t < 3; ++t)
    cov_all += covarianceLoss(z[t]).item<double>();
  for (const auto& kv : out_all.terms)
  {
    if (kv.first == "cov")
    {
      EXPECT_NEAR(kv.second.item<double>(), cov_all / 3.0, 1e-5);
    }
  }
}

TEST(Losses, IdmHeadIsFrozenByDefaultAndTrainedOnRequest)
{
  LossConfig cfg;
  JepaLoss frozen(cfg, std::vector<int64_t>{8}, 2);
  EXPECT_TRUE(frozen->trainableParameters().empty());
  for (const auto& p : frozen->parameters())
    EXPECT_FALSE(p.requires_grad());
  cfg.idm_trained = true;
  JepaLoss trained(cfg, std::vector<int64_t>{8}, 2);
  EXPECT_EQ(trained->trainableParameters().size(), 4u);  // two Linear layers
}

TEST(Losses, GradientsReachTheEncoderAndThePredictor)
{
  for (const char* enc : {"impala", "fast_cnn"})
  {
    SCOPED_TRACE(enc);
    ModelConfig c;
    c.encoder = enc;
    c.predictor = std::string(enc) == "impala" ? "gru" : "mlp";
    c.latent_dim = std::string(enc) == "impala" ? 512 : 16;
    auto m = makeWorldModel(c);
    JepaLoss loss(LossConfig{}, m->latentShape(), 2);
    const int T = 4, B = 4;
    auto z = m->encode(torch::randn({T * B, 2, 65, 65})).view({T, B, -1});
    auto acts = torch::randn({T - 1, B, 2});
    auto out = loss->forward(z, m->rolloutAll(z[0], acts), acts);
    out.total.backward();
    double enc_grad = 0, pred_grad = 0;
    for (const auto& p : m->encoder()->parameters())
      if (p.grad().defined())
        enc_grad += p.grad().abs().sum().item<double>();
    for (const auto& p : m->predictor(0)->parameters())
      if (p.grad().defined())
        pred_grad += p.grad().abs().sum().item<double>();
    EXPECT_GT(enc_grad, 0.0);
    EXPECT_GT(pred_grad, 0.0);
  }
}

/// The encoder gradient's norm of one loss term alone (coefficient 1, every other 0) on the shipped flat maze
/// architecture (fast_5maps.yaml: maze_cnn, 32-d latent + velocity, 32 channels, predictor width 128).
double mazeEncoderGradNorm(const std::string& term, bool idm_trained)
{
  torch::manual_seed(0);
  ModelConfig c = mazeImageConfig("maze_cnn", "mlp");
  c.latent_dim = 32;
  c.fast_channels = 32;
  c.hidden = 128;
  auto m = makeWorldModel(c);
  LossConfig cfg;
  cfg.sim = cfg.std = cfg.cov = cfg.std_t = cfg.sim_t = cfg.idm = cfg.propio = 0.0;
  cfg.vicreg_channels = 32;
  cfg.idm_trained = idm_trained;
  (term == "idm" ? cfg.idm : cfg.sim) = 1.0;
  JepaLoss loss(cfg, m->latentShape(), 2);
  const int T = 4, B = 16;
  const auto frames = torch::rand({T * B, 3, 64, 64}) * 255.0;
  const auto z = m->encode(frames, torch::randn({T * B, 2})).view({T, B, -1});
  const auto acts = torch::rand({T - 1, B, 2}) * 2.0 - 1.0;
  loss->forward(z, m->rolloutAll(z[0], acts), acts).total.backward();
  double sq = 0.0;
  for (const auto& p : m->encoder()->parameters())
    if (p.grad().defined())
      sq += p.grad().pow(2).sum().item<double>();
  return std::sqrt(sq);
}

TEST(Losses, TheIdmTermReachesTheMazeEncoder)
{
  // The frozen head (the reference's) is not detached from the encoder: its term's gradient reaches every encoder
  // with a norm of the same order as the prediction term's (0.2 of it at coefficient 1; the maze's omega is 5.4), so
  // an inert IDM term is not a broken graph (docs/envs/point_maze.md, "The IDM term").
  const double idm = mazeEncoderGradNorm("idm", false), sim = mazeEncoderGradNorm("sim", false);
  EXPECT_GT(idm, 0.1 * sim);
  EXPECT_GT(mazeEncoderGradNorm("idm", true), 0.1 * sim);
}

TEST(Losses, MazePropioAndSpatialIdm)
{
  LossConfig cfg;
  cfg.vicreg_channels = 16;
  cfg.propio = 1.4108;
  JepaLoss loss(cfg, std::vector<int64_t>{18, 26, 26}, 2);
  auto z = torch::randn({3, 4, 18, 26, 26});
  auto zhat = z.unsqueeze(0).clone();
  zhat.narrow(3, 16, 2).add_(1.0);  // proprio planes off by exactly 1 everywhere (t = 0 included, but it is skipped)
  const auto out = loss->forward(z, zhat, torch::zeros({2, 4, 2}));
  for (const auto& kv : out.terms)
  {
    if (kv.first == "propio")
    {
      EXPECT_NEAR(kv.second.item<double>(), 1.0, 1e-5);
    }
    if (kv.first == "sim")
    {
      EXPECT_NEAR(kv.second.item<double>(), 0.0, 1e-6);  // obs channels identical
    }
  }
}

TEST(Losses, PropioChannelsLimitThePropioTermToTheLeadingChannelsAfterTheVicregOnes)
{
  // Flat [obs 4 | velocity 2 | carried context 3]: predictions off by 1 in the velocity and by 10 in the context.
  LossConfig cfg;
  cfg.vicreg_channels = 4;
  cfg.propio = 1.0;
  cfg.idm = 0.0;
  auto z = torch::randn({3, 5, 9});
  auto zhat = z.unsqueeze(0).clone();
  zhat.narrow(3, 4, 2).add_(1.0);
  zhat.narrow(3, 6, 3).add_(10.0);
  auto propioOf = [&](int channels) {
    cfg.propio_channels = channels;
    JepaLoss loss(cfg, std::vector<int64_t>{9}, 2);
    for (const auto& kv : loss->forward(z, zhat, torch::zeros({2, 5, 2})).terms)
      if (kv.first == "propio")
        return kv.second.item<double>();
    return -1.0;
  };
  EXPECT_NEAR(propioOf(2), 1.0, 1e-5);                     // the velocity only
  EXPECT_NEAR(propioOf(-1), (2 * 1.0 + 3 * 100.0) / 5.0, 1e-3);  // the reference: everything after the VICReg part
  cfg.propio_channels = 6;
  EXPECT_NE(test::errorOf<ConfigError>([&] { JepaLoss bad(cfg, std::vector<int64_t>{9}, 2); }).find("propio_channels"),
            std::string::npos);
  auto zero = ConfigNode::loadString("loss: {propio_channels: 0}\n", "l.yaml");
  EXPECT_NE(test::errorOf<ConfigError>([&] { LossConfig::fromConfig(zero.child("loss")); }).find("propio_channels"),
            std::string::npos);
  // Left at -1 it is not written, so earlier configs keep their JSON.
  EXPECT_FALSE(LossConfig().toJson().contains("propio_channels"));
}

TEST(Losses, IdmChannelsRestrictTheInverseDynamicsHeadToTheLeadingChannels)
{
  // With idm_channels = 4 the head reads the 4 observation channels only, so changing the velocity planes leaves the
  // IDM term unchanged; with all channels (the reference) it changes it.
  auto idmOf = [](int channels, const torch::Tensor& z) {
    LossConfig cfg;
    cfg.vicreg_channels = 4;
    cfg.idm_channels = channels;
    torch::manual_seed(3);  // the same frozen random head for both latents
    JepaLoss loss(cfg, std::vector<int64_t>{6, 6, 6}, 2);
    const auto out = loss->forward(z, z.unsqueeze(0), torch::ones({2, 3, 2}));
    for (const auto& kv : out.terms)
      if (kv.first == "idm")
        return kv.second.item<double>();
    return -1.0;
  };
  torch::manual_seed(0);
  const auto z = torch::randn({3, 3, 6, 6, 6});
  auto z2 = z.clone();
  z2.narrow(2, 4, 2).add_(torch::randn({3, 3, 2, 6, 6}) * 3.0);
  EXPECT_DOUBLE_EQ(idmOf(4, z), idmOf(4, z2));
  EXPECT_NE(idmOf(-1, z), idmOf(-1, z2));
  // Flat latents too, and more channels than the latent has is an error naming the knob.
  LossConfig flat;
  flat.idm_channels = 32;
  JepaLoss ok(flat, std::vector<int64_t>{34}, 2);
  flat.idm_channels = 35;
  EXPECT_NE(test::errorOf<ConfigError>([&] { JepaLoss bad(flat, std::vector<int64_t>{34}, 2); }).find("idm_channels"),
            std::string::npos);
  auto zero = ConfigNode::loadString("loss: {idm_channels: 0}\n", "l.yaml");
  EXPECT_THROW(LossConfig::fromConfig(zero.child("loss")), ConfigError);
}

}  // namespace model
}  // namespace pldm
