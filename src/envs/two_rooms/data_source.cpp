// The Two-Rooms training data: a dataset file, or one generated from a dataset config into the run folder, the
// reference normaliser, windows rendered on the fly.

#include "pldm/envs/two_rooms/entry.h"

#include "pldm/envs/two_rooms/generator.h"
#include "pldm/envs/two_rooms/loader.h"
#include "pldm/train/checkpoint.h"
#include "pldm/train/data_source.h"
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
class TwoRoomsDataSource : public TrainingDataSource, public FrameSource
{
public:
  TwoRoomsDataSource(const TrainConfig& cfg, const std::string& out_dir, const CheckpointMeta* prior)
  {
    // Data: a given file, else the one this run generated before, else generate now.
    const std::string cached = (fs::path(out_dir) / "dataset.npz").string();
    if (!cfg.dataset.empty())
      dataset_ = std::make_shared<data::TrajectoryDataset>(data::loadDataset(cfg.dataset));
    else if (fs::exists(cached))
      dataset_ = std::make_shared<data::TrajectoryDataset>(data::loadDataset(cached));
    else
    {
      ConfigNode root = ConfigNode::loadFile(cfg.generate);
      auto dc = data::TwoRoomsDatasetConfig::fromConfig(root);
      root.checkNoUnknownKeys();
      if (cfg.generate_transitions > 0)
        dc.transitions = cfg.generate_transitions;
      spdlog::info("generating {} ({} trajectories) into {}", dc.name, dc.numTrajectories(), cached);
      auto ds = data::generateTwoRoomsDataset(dc);
      data::saveDataset(cached, ds);
      dataset_ = std::make_shared<data::TrajectoryDataset>(std::move(ds));
    }
    geometry_ = data::datasetGeometry(*dataset_);
    normalizer_ = prior ? prior->normalizer
                        : data::fitNormalizer(*dataset_, geometry_, cfg.run.normalizer_frames, cfg.run.seed);
    loader_ = std::make_unique<data::WindowLoader>(dataset_, geometry_, cfg.loader, normalizer_);
    action_dim_ = cfg.model.action_dim;
  }

  std::string env() const override { return "two_rooms"; }
  int64_t batchesPerEpoch() const override { return loader_->batchesPerEpoch(); }
  void startEpoch(int64_t epoch) override { loader_->startEpoch(epoch); }
  void skipBatches(int64_t n) override { loader_->skipBatches(n); }
  const data::Normalizer& normalizer() const override { return normalizer_; }
  nlohmann::json checkpointInfo() const override { return {{"geometry", geometry_.toJson()}}; }

  void checkModel(const model::ModelConfig& m) const override
  {
    if (m.image_size != geometry_.img_size || m.input_channels != 2)
      throw ConfigError(fmt::format("model.image_size = {} / input_channels = {} do not match the dataset's {}x{} "
                                    "2-channel observations", m.image_size, m.input_channels, geometry_.img_size,
                                    geometry_.img_size));
  }

  FrameSource* frames() override { return this; }
  const std::vector<int64_t>& trajectoryStarts() const override { return dataset_->starts; }
  int channels() const override { return 2; }
  int imageSize() const override { return geometry_.img_size; }
  int proprioDim() const override { return 0; }
  int actionDim() const override { return 2; }

  void frames(const std::vector<int64_t>& rows, const torch::Device& device, bool channels_last, torch::Tensor& obs,
              torch::Tensor& proprio) override
  {
    const int64_t n = static_cast<int64_t>(rows.size()), H = geometry_.img_size;
    obs = torch::empty({n, 2, H, H});
    loader_->frames(rows, obs.data_ptr<float>());
    obs = obs.to(device);
    if (channels_last)
      obs = obs.contiguous(torch::MemoryFormat::ChannelsLast);
    proprio = torch::Tensor();
  }

  torch::Tensor actions(const std::vector<int64_t>& rows) const override
  {
    auto out = torch::empty({static_cast<int64_t>(rows.size()), 2});
    auto a = out.accessor<float, 2>();
    for (size_t i = 0; i < rows.size(); ++i)
      for (int k = 0; k < 2; ++k)
        a[static_cast<int64_t>(i)][k] = dataset_->actions[2 * rows[i] + k];
    return out;
  }

  bool next(TrainBatch& out, const torch::Device& device, bool channels_last) override
  {
    if (!loader_->next(batch_))
      return false;
    const int B = batch_.batch, T = batch_.window, A = action_dim_;
    const int64_t H = batch_.height;
    auto states = torch::from_blob(batch_.states.data(), {B, T, 2, H, H});
    out.obs = states.transpose(0, 1).reshape({T * B, 2, H, H}).to(device);
    if (channels_last)
      out.obs = out.obs.contiguous(torch::MemoryFormat::ChannelsLast);
    out.proprio = torch::Tensor();
    out.actions = torch::from_blob(batch_.actions.data(), {B, T - 1, A}).transpose(0, 1).contiguous().to(device);
    out.locations = torch::from_blob(batch_.locations.data(), {B, T, 2}).transpose(0, 1).clone();
    out.window = T;
    out.batch = B;
    return true;
  }

private:
  std::shared_ptr<data::TrajectoryDataset> dataset_;
  env::TwoRoomsGeometry geometry_;
  data::Normalizer normalizer_;
  std::unique_ptr<data::WindowLoader> loader_;
  data::WindowBatch batch_;
  int action_dim_ = 2;
};
}  // namespace
}  // namespace train

namespace envs
{
std::unique_ptr<train::TrainingDataSource> makeTwoRoomsDataSource(const train::TrainConfig& cfg,
                                                                  const std::string& out_dir,
                                                                  const train::CheckpointMeta* prior)
{
  return std::make_unique<train::TwoRoomsDataSource>(cfg, out_dir, prior);
}

}  // namespace envs
}  // namespace pldm
