// The Ant U-Maze training data: an Ant .npz (OGBench layout), or one generated from an Ant dataset config into the
// run folder; T-row windows within an episode, the raw 29-d state as the model's observation (the identity
// normaliser: the ant_mlp encoder normalises with its own LayerNorms).

#include "pldm/envs/ant_umaze/entry.h"

#include "pldm/common/hash.h"
#include "pldm/data/loader_config.h"
#include "pldm/envs/ant_umaze/generator.h"
#include "pldm/train/checkpoint.h"
#include "pldm/train/trainer.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <limits>

namespace pldm
{
namespace train
{
namespace fs = std::filesystem;

namespace
{
constexpr int S = env::kAntStateDim, A = env::kAntNu;

/// The dataset a training config names: its file, else the one this run generated before, else generated now.
data::AntDataset loadOrGenerate(const TrainConfig& cfg, const std::string& out_dir)
{
  const std::string cached = (fs::path(out_dir) / "dataset.npz").string();
  if (!cfg.dataset.empty())
    return data::loadAntDataset(cfg.dataset);
  if (fs::exists(cached))
    return data::loadAntDataset(cached);
  if (cfg.generate.empty())
    throw ConfigError("an Ant training config needs data.dataset (an .npz) or data.generate (a dataset config)");
  ConfigNode root = ConfigNode::loadFile(cfg.generate);
  const std::string dir = fs::path(cfg.generate).parent_path().string();
  auto dc = data::AntDatasetConfig::fromConfig(root, dir.empty() ? "." : dir);
  root.checkNoUnknownKeys();
  if (cfg.generate_transitions > 0)
    dc.transitions = cfg.generate_transitions;
  const auto expert = env::DirectionalExpert::load(dc.expert);
  spdlog::info("generating {} ({} episodes of {} steps) into {}", dc.name, dc.episodes(), dc.trajectory_length, cached);
  auto ds = data::generateAntDataset(dc, expert);
  ds.metadata["expert_hash"] = fileHash(dc.expert);
  data::saveAntDataset(cached, ds, dc.store_physics);
  return ds;
}

/// The rows of an Ant dataset for the goal-conditioned methods: row e * (L + 1) + t is state t of episode e; the
/// state is the networks' vector input (no image).
class AntFrames : public FrameSource
{
public:
  explicit AntFrames(const data::AntDataset& ds) : ds_(ds)
  {
    for (int64_t e = 0; e <= ds.numEpisodes(); ++e)
      starts_.push_back(e * ds.rowsPerEpisode());
  }
  const std::vector<int64_t>& trajectoryStarts() const override { return starts_; }
  void frames(const std::vector<int64_t>& rows, const torch::Device& device, bool, torch::Tensor& obs,
              torch::Tensor& proprio) override
  {
    auto v = torch::empty({static_cast<int64_t>(rows.size()), S});
    float* p = v.data_ptr<float>();
    for (size_t i = 0; i < rows.size(); ++i)
      std::copy_n(&ds_.observations[static_cast<size_t>(check(rows[i]) * S)], S, p + static_cast<int64_t>(i) * S);
    obs = torch::Tensor();
    proprio = v.to(device);
  }
  torch::Tensor actions(const std::vector<int64_t>& rows) const override
  {
    auto a = torch::empty({static_cast<int64_t>(rows.size()), A});
    float* p = a.data_ptr<float>();
    for (size_t i = 0; i < rows.size(); ++i)
      std::copy_n(&ds_.actions[static_cast<size_t>(check(rows[i]) * A)], A, p + static_cast<int64_t>(i) * A);
    return a;
  }
  int channels() const override { return 0; }
  int imageSize() const override { return 0; }
  int proprioDim() const override { return S; }
  int actionDim() const override { return A; }

private:
  int64_t check(int64_t row) const
  {
    if (row < 0 || row >= starts_.back())
      throw std::out_of_range(fmt::format("ant_umaze frames: row {} outside [0, {})", row, starts_.back()));
    return row;
  }
  const data::AntDataset& ds_;
  std::vector<int64_t> starts_;
};

class AntDataSource : public TrainingDataSource
{
public:
  AntDataSource(const TrainConfig& cfg, const std::string& out_dir)
    : ds_(loadOrGenerate(cfg, out_dir)), cfg_(cfg.loader)
  {
    if (cfg_.normalize)
      throw ConfigError("loader.normalize = true: the Ant trains on the raw state (its encoder's LayerNorms "
                        "normalise); set it to false");
    // Window rows off .. off + T - 1 of an episode's L + 1 rows: every stored state, and the T - 1 actions between.
    per_episode_ = ds_.rowsPerEpisode() - cfg_.window + 1;
    if (cfg_.window < 2 || per_episode_ < 1)
      throw ConfigError(fmt::format("loader.window = {} does not fit the dataset's episodes of {} states", cfg_.window,
                                    ds_.rowsPerEpisode()));
    windows_ = per_episode_ * ds_.numEpisodes();
    frames_ = std::make_unique<AntFrames>(ds_);
    if (windows_ > std::numeric_limits<uint32_t>::max())
      throw ConfigError("the Ant dataset has more than 2^32 windows");
    if (cfg_.drop_last && windows_ < cfg_.batch_size)
      throw ConfigError(fmt::format("{} windows are fewer than one batch of {} (drop_last)", windows_, cfg_.batch_size));
    startEpoch(0);
  }

  std::string env() const override { return "ant_umaze"; }
  int64_t batchesPerEpoch() const override { return data::batchesPerEpoch(cfg_, windows_); }
  void startEpoch(int64_t epoch) override
  {
    data::epochOrder(cfg_, windows_, epoch, order_);
    cursor_ = 0;
  }
  void skipBatches(int64_t n) override { cursor_ = std::min<int64_t>(windows_, cursor_ + n * cfg_.batch_size); }
  const data::Normalizer& normalizer() const override { return normalizer_; }
  nlohmann::json checkpointInfo() const override
  {
    const auto& m = ds_.metadata;
    return {{"ant_umaze",
             {{"dataset", m.value("config", nlohmann::json::object()).value("name", std::string())},
              {"trajectory_length", ds_.trajectory_length},
              {"episodes", ds_.numEpisodes()},
              {"transitions", ds_.numTransitions()},
              {"expert_hash", m.value("expert_hash", std::string())},
              {"maze", m.value("maze", env::AntMaze::uMaze().text())}}}};
  }

  FrameSource* frames() override { return frames_.get(); }

  void checkModel(const model::ModelConfig& m) const override
  {
    if (m.encoder != "ant_mlp")
      throw ConfigError(fmt::format("model.encoder = {}: the Ant's observation is its 29-d state (use ant_mlp)",
                                    m.encoder));
    if (m.proprio_dim != S - 2)
      throw ConfigError(fmt::format("model.proprio_dim = {}: ant_mlp embeds x, y and passes the other 27 state "
                                    "dims through (set 27)", m.proprio_dim));
    if (m.action_dim != A)
      throw ConfigError(fmt::format("model.action_dim = {}: the Ant has 8 motors (set 8)", m.action_dim));
  }

  bool next(TrainBatch& out, const torch::Device& device, bool) override
  {
    if (!data::nextBatchIds(cfg_, order_, windows_, cursor_, ids_))
      return false;
    const int64_t B = static_cast<int64_t>(ids_.size()), T = cfg_.window;
    // Time-major: row t * B + b is row t of window b.
    auto obs = torch::empty({T * B, S});
    auto act = torch::empty({T - 1, B, A});
    auto loc = torch::empty({T, B, 2});
    float* o = obs.data_ptr<float>();
    float* a = act.data_ptr<float>();
    float* l = loc.data_ptr<float>();
    for (int64_t b = 0; b < B; ++b)
    {
      const int64_t e = ids_[static_cast<size_t>(b)] / per_episode_;
      const int off = static_cast<int>(ids_[static_cast<size_t>(b)] % per_episode_);
      for (int64_t t = 0; t < T; ++t)
      {
        const float* s = ds_.state(e, off + static_cast<int>(t));
        std::copy_n(s, S, o + (t * B + b) * S);
        l[(t * B + b) * 2] = s[0];
        l[(t * B + b) * 2 + 1] = s[1];
        if (t + 1 < T)
          std::copy_n(ds_.action(e, off + static_cast<int>(t)), A, a + (t * B + b) * A);
      }
    }
    out.obs = obs.to(device);
    out.proprio = torch::Tensor();
    out.actions = act.to(device);
    out.locations = loc;
    out.window = static_cast<int>(T);
    out.batch = static_cast<int>(B);
    return true;
  }

private:
  data::AntDataset ds_;
  data::LoaderConfig cfg_;
  data::Normalizer normalizer_ = data::Normalizer::identity();
  int64_t per_episode_ = 0, windows_ = 0, cursor_ = 0;
  std::vector<uint32_t> order_;
  std::vector<int64_t> ids_;
  std::unique_ptr<AntFrames> frames_;
};
}  // namespace
}  // namespace train

namespace envs
{
std::unique_ptr<train::TrainingDataSource> makeAntDataSource(const train::TrainConfig& cfg, const std::string& out_dir,
                                                             const train::CheckpointMeta* prior)
{
  if (prior && prior->env != "ant_umaze")
    throw train::CheckpointError(fmt::format("resume: the checkpoint is for env `{}`, not ant_umaze", prior->env));
  return std::make_unique<train::AntDataSource>(cfg, out_dir);
}

}  // namespace envs
}  // namespace pldm
