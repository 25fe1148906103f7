// The Diverse-PointMaze training data (docs/reference_implementation.md sections 5.4, 5.7): a maze .npz, or one
// generated from a maze dataset config into the run folder, windows rendered on the fly with the fast renderer, the
// identity normaliser.

#include "pldm/envs/point_maze/entry.h"

#include "pldm/envs/point_maze/generator.h"
#include "pldm/envs/point_maze/loader.h"
#include "pldm/train/checkpoint.h"
#include "pldm/train/trainer.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>

namespace pldm
{
namespace train
{
namespace fs = std::filesystem;

namespace
{
class MazeDataSource : public TrainingDataSource
{
public:
  MazeDataSource(const TrainConfig& cfg, const std::string& out_dir)
  {
    // A given file, else the one this run generated before, else generate now (states only: frames are rendered
    // on the fly, so even a 1M-transition set is ~16 MB in memory).
    const std::string cached = (fs::path(out_dir) / "dataset.npz").string();
    data::MazeDataset ds;
    if (!cfg.dataset.empty())
      ds = data::loadMazeDataset(cfg.dataset, false);
    else if (fs::exists(cached))
      ds = data::loadMazeDataset(cached, false);
    else
    {
      ConfigNode root = ConfigNode::loadFile(cfg.generate);
      const std::string dir = fs::path(cfg.generate).parent_path().string();
      auto dc = data::MazeDatasetConfig::fromConfig(root, dir.empty() ? "." : dir);
      root.checkNoUnknownKeys();
      if (cfg.generate_transitions > 0)
      {
        dc.transitions = cfg.generate_transitions;
        dc.validate(cfg.generate + " (data.transitions override)");
      }
      dc.store_images = false;
      spdlog::info("generating {} ({} episodes) into {}", dc.name, dc.numEpisodes(), cached);
      ds = data::generateMazeDataset(dc);
      data::saveMazeDataset(cached, ds);
    }
    ds.images.clear();
    ds.images.shrink_to_fit();
    if (ds.metadata.contains("render"))
      camera_ = env::MazeCameraConfig::fromJson(ds.metadata.at("render"));
    if (ds.metadata.contains("physics"))
      physics_ = env::PointMazePhysics::fromJson(ds.metadata.at("physics"));
    dataset_ = std::make_shared<data::MazeDataset>(std::move(ds));
    loader_ = std::make_unique<data::MazeWindowLoader>(dataset_, camera_, physics_, cfg.loader);
    name_ = dataset_->metadata.value("generator", nlohmann::json::object()).value("name", std::string());
  }

  std::string env() const override { return "point_maze"; }
  int64_t batchesPerEpoch() const override { return loader_->batchesPerEpoch(); }
  void startEpoch(int64_t epoch) override { loader_->startEpoch(epoch); }
  void skipBatches(int64_t n) override { loader_->skipBatches(n); }
  const data::Normalizer& normalizer() const override { return normalizer_; }
  nlohmann::json checkpointInfo() const override
  {
    return {{"maze",
             {{"layouts", dataset_->layouts},
              {"camera", camera_.toJson()},
              {"physics", physics_.toJson()},
              {"dataset", name_},
              {"episodes", dataset_->numEpisodes()},
              {"transitions", dataset_->numTransitions()}}}};
  }

  void checkModel(const model::ModelConfig& m) const override
  {
    if (m.input_channels != 3 || m.image_size != camera_.out)
      throw ConfigError(fmt::format("model.input_channels = {} / image_size = {} do not match the maze's {}x{} RGB "
                                    "frames (set 3 / {})", m.input_channels, m.image_size, camera_.out, camera_.out,
                                    camera_.out));
    if (m.proprio_dim != 2)
      throw ConfigError(fmt::format("model.proprio_dim = {}: the maze model takes the 2-D velocity (set 2)",
                                    m.proprio_dim));
    if (m.action_dim != 2)
      throw ConfigError(fmt::format("model.action_dim = {}: maze actions are 2-D", m.action_dim));
  }

  bool next(TrainBatch& out, const torch::Device& device, bool channels_last) override
  {
    if (!loader_->next(batch_))
      return false;
    const int64_t B = batch_.batch, T = batch_.window, H = batch_.size;
    auto img = torch::from_blob(batch_.images.data(), {B, T, 3, H, H}, torch::kUInt8);
    // One copy: transpose to time-major and convert to float (raw 0..255, the identity normaliser).
    out.obs = img.transpose(0, 1).reshape({T * B, 3, H, H}).to(device, torch::kFloat);
    if (channels_last)
      out.obs = out.obs.contiguous(torch::MemoryFormat::ChannelsLast);
    out.proprio = torch::from_blob(batch_.velocities.data(), {B, T, 2}).transpose(0, 1).reshape({T * B, 2}).to(device);
    out.actions = torch::from_blob(batch_.actions.data(), {B, T - 1, 2}).transpose(0, 1).contiguous().to(device);
    out.locations = torch::from_blob(batch_.positions.data(), {B, T, 2}).transpose(0, 1).clone();
    out.window = static_cast<int>(T);
    out.batch = static_cast<int>(B);
    return true;
  }

private:
  std::shared_ptr<data::MazeDataset> dataset_;
  env::MazeCameraConfig camera_;
  env::PointMazePhysics physics_;
  data::Normalizer normalizer_ = data::Normalizer::identity();
  std::unique_ptr<data::MazeWindowLoader> loader_;
  data::MazeWindowBatch batch_;
  std::string name_;
};
}  // namespace

}  // namespace train

namespace envs
{
std::unique_ptr<train::TrainingDataSource> makePointMazeDataSource(const train::TrainConfig& cfg,
                                                                   const std::string& out_dir,
                                                                   const train::CheckpointMeta* prior)
{
  if (prior && prior->env != "point_maze")
    throw train::CheckpointError(fmt::format("resume: the checkpoint is for env `{}`, not point_maze", prior->env));
  return std::make_unique<train::MazeDataSource>(cfg, out_dir);
}

}  // namespace envs
}  // namespace pldm
