/// @file make_corpus.cpp
/// Writes the binary seed corpora of the fuzz harnesses with the project's own writers, so that the seeds are
/// valid by construction and follow format changes:
///   make_corpus OUT_DIR   ->  OUT_DIR/npz/*, OUT_DIR/trials/*.json, OUT_DIR/checkpoint/*.pt
/// Every file is a few KB at most. The text seeds (config, layout, trial configs) are checked in under
/// test/fuzz/corpus/ instead. No bag seed: this program does not link rosbag (see fuzz_bag.cpp).
/// Built without libtorch (-DPLDM_FUZZ_NO_TORCH) it skips the checkpoint seeds.

#include "pldm/data/npz.h"
#include "pldm/envs/point_maze/dataset.h"
#include "pldm/envs/point_maze/layout.h"
#include "pldm/envs/point_maze/trials.h"
#include "pldm/envs/two_rooms/dataset.h"

#ifndef PLDM_FUZZ_NO_TORCH
#include "pldm/train/checkpoint.h"
#include <torch/torch.h>
#endif

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using pldm::data::DType;
using pldm::data::NpyArray;

namespace
{
void writeBytes(const fs::path& path, const std::vector<uint8_t>& bytes)
{
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out)
    throw std::runtime_error("cannot write " + path.string());
}

void writeText(const fs::path& path, const std::string& text)
{
  writeBytes(path, std::vector<uint8_t>(text.begin(), text.end()));
}

NpyArray int64Array(const std::vector<int64_t>& v, std::vector<int64_t> shape)
{
  NpyArray a;
  a.dtype = DType::kInt64;
  a.itemsize = 8;
  a.shape = std::move(shape);
  a.bytes.resize(v.size() * 8);
  std::memcpy(a.bytes.data(), v.data(), a.bytes.size());
  return a;
}

NpyArray boolArray(const std::vector<uint8_t>& v)
{
  NpyArray a = NpyArray::fromUInt8(v, {static_cast<int64_t>(v.size())});
  a.dtype = DType::kBool;
  return a;
}

/// fuzz_npz's "members" format: one name byte per member (its index in kMemberNames of fuzz_npz.cpp), then the
/// members' .npy blobs back to back.
std::vector<uint8_t> membersInput(const std::vector<std::pair<int, NpyArray>>& members)
{
  std::vector<uint8_t> out;
  for (const auto& m : members)
    out.push_back(static_cast<uint8_t>(m.first));
  for (const auto& m : members)
  {
    const auto blob = pldm::data::encodeNpy(m.second);
    out.insert(out.end(), blob.begin(), blob.end());
  }
  return out;
}

pldm::data::TrajectoryDataset tinyTwoRooms()
{
  pldm::data::TrajectoryDataset ds;
  const float loc_a[] = {16, 32, 17, 32.5f, 18, 33}, act_a[] = {1, 0.5f, 1, 0.5f, 0, 0};
  const float loc_b[] = {40, 20, 39, 21}, act_b[] = {-1, 1, 0.2f, -0.3f};
  ds.append(loc_a, act_a, 3);
  ds.append(loc_b, act_b, 2);
  ds.metadata = {{"generator", "make_corpus"}, {"seed", 0}};
  return ds;
}

pldm::data::MazeDataset tinyMaze(bool images)
{
  pldm::data::MazeDataset ds;
  const auto layout = pldm::env::MazeLayout::parse("####/#OOO/OO#O/#O#O");
  ds.layouts = {layout.key()};
  ds.episode_length = 2;
  ds.image_size = 4;
  ds.map_idx = {0};
  // Three states along row 2 (cells (2,1) -> (2,2)), qpos = cell centre - 0.2, zero velocity.
  ds.observations = {1.8f, 0.8f, 0, 0, 1.8f, 1.2f, 0.4f, 0, 1.8f, 1.8f, 0, 0};
  ds.actions = {0.3f, 0.0f, 0.2f, 0.1f};
  if (images)
    ds.images.assign(static_cast<size_t>(3 * ds.frameBytes()), 128);
  ds.metadata = {{"generator", "make_corpus"}};
  return ds;
}

void npzSeeds(const fs::path& dir)
{
  fs::create_directories(dir);
  pldm::data::saveDataset((dir / "two_rooms.npz").string(), tinyTwoRooms());
  pldm::data::saveMazeDataset((dir / "maze.npz").string(), tinyMaze(false));
  pldm::data::saveMazeDataset((dir / "maze_images.npz").string(), tinyMaze(true));
  // Every dtype the reader knows, and the edge shapes (0-d, empty, 3-d).
  pldm::data::writeNpz((dir / "dtypes.npz").string(),
                       {{"f4", NpyArray::fromFloat({1.5f, -2.f}, {2})},
                        {"u1", NpyArray::fromUInt8({1, 2, 3, 4, 5, 6}, {1, 2, 3})},
                        {"b1", boolArray({0, 1})},
                        {"i8", int64Array({7, -8}, {2, 1})},
                        {"empty", NpyArray::fromFloat({}, {0, 2})},
                        {"text", NpyArray::fromString("{\"a\": 1}")}});
  // Single .npy blobs for decodeNpy.
  writeBytes(dir / "f4_2x2.npy", pldm::data::encodeNpy(NpyArray::fromFloat({1, 2, 3, 4}, {2, 2})));
  writeBytes(dir / "i8_scalar.npy", pldm::data::encodeNpy(int64Array({42}, {})));
  writeBytes(dir / "unicode.npy", pldm::data::encodeNpy(NpyArray::fromString("metadata")));

  // The same datasets as fuzz_npz "members" inputs (past the CRC check). Indices into kMemberNames:
  // 0 locations, 1 actions, 2 terminals, 3 metadata, 4 observations, 5 map_idx, 6 images.
  const auto tr = tinyTwoRooms();
  const int64_t n = tr.rows();
  writeBytes(dir / "two_rooms_members.bin",
             membersInput({{0, NpyArray::fromFloat(tr.locations, {n, 2})},
                           {1, NpyArray::fromFloat(tr.actions, {n, 2})},
                           {2, boolArray({0, 0, 1, 0, 1})},
                           {3, NpyArray::fromString("{\"format_version\": 1}")}}));
  const auto mz = tinyMaze(false);
  const int64_t len = mz.episode_length;
  nlohmann::json meta = {{"env", "point_maze"}, {"layouts", mz.layouts}, {"episode_length", len}, {"image_size", 4}};
  writeBytes(dir / "maze_members.bin",
             membersInput({{4, NpyArray::fromFloat(mz.observations, {1, len + 1, 4})},
                           {1, NpyArray::fromFloat(mz.actions, {1, len, 2})},
                           {5, int64Array({0}, {1})},
                           {3, NpyArray::fromString(meta.dump())},
                           {6, NpyArray::fromUInt8(std::vector<uint8_t>(3 * 48, 7), {1, len + 1, 3, 4, 4})}}));
}

void trialSeeds(const fs::path& dir)
{
  fs::create_directories(dir);
  const auto train = pldm::env::MazeLayout::parse("####/#OOO/OO#O/#O#O");
  const auto other = pldm::env::MazeLayout::parse("OO##/#OOO/OOOO/OO##");
  writeText(dir / "trials_one_layout.json",
            pldm::env::trialSetToJson(pldm::env::trialsOnLayout(other, {train}, 3, 1)).dump(2));
  auto set = pldm::env::trialsOnLayout(train, {train}, 2, 2);
  set.mode = "file";
  writeText(dir / "trials_file.json", pldm::env::trialSetToJson(set).dump());
  // A bare trials list (what trialsFromJson reads).
  writeText(dir / "trials_list.json", pldm::env::trialsToJson(set.trials).dump());
}

#ifndef PLDM_FUZZ_NO_TORCH
/// The network fuzz_checkpoint loads into (keep the two in step): Linear(2, 2) "net" and its Adam state.
void checkpointSeeds(const fs::path& dir)
{
  fs::create_directories(dir);
  torch::manual_seed(0);
  torch::nn::Linear net(2, 2);
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-3));
  // One step, so that the optimiser state is not empty.
  adam.zero_grad();
  net->forward(torch::ones({1, 2})).sum().backward();
  adam.step();
  pldm::train::CheckpointMeta meta;
  meta.step = 1;
  meta.total_steps = 2;
  meta.config = {{"made_by", "make_corpus"}};
  meta.method = "fuzz";
  pldm::train::CheckpointParts parts;
  parts.modules.push_back({"net", net.get(), true});
  pldm::train::saveCheckpoint((dir / "weights_only.pt").string(), parts, meta);
  parts.optimizers.emplace_back("optimizer", &adam);
  pldm::train::saveCheckpoint((dir / "with_optimizer.pt").string(), parts, meta);
}
#endif
}  // namespace

int main(int argc, char** argv)
{
  if (argc != 2)
  {
    std::fprintf(stderr, "usage: %s OUT_DIR  (writes OUT_DIR/{npz,trials,checkpoint}/...)\n", argv[0]);
    return 2;
  }
  const fs::path out = argv[1];
  try
  {
    npzSeeds(out / "npz");
    trialSeeds(out / "trials");
#ifndef PLDM_FUZZ_NO_TORCH
    checkpointSeeds(out / "checkpoint");
#endif
  }
  catch (const std::exception& e)
  {
    std::fprintf(stderr, "make_corpus: %s\n", e.what());
    return 1;
  }
  return 0;
}
