/// @file fuzz_npz.cpp
/// Fuzzes the .npy / .npz readers and the two dataset loaders built on them. Accepted inputs must hold their
/// invariants; every refusal must be a pldm::data::DataError.
///
/// Each input is used three ways:
///  1. as one .npy blob: decodeNpy();
///  2. as an .npz file: NpzReader (names(), read() of every member), loadDataset(), loadMazeDataset();
///  3. split into .npy members of a fresh, valid archive, then loadDataset() / loadMazeDataset(). Mutated zip
///     bytes almost never pass the CRC check, so without this the loaders' own checks (shapes, terminals,
///     metadata JSON, map indices) would stay out of reach. Format: the input is cut before every ".npy" magic
///     ("\x93NUMPY"); each piece from a magic on is one member; byte k of the prefix (the bytes before the first
///     magic) names member k, as kMemberNames[byte % 7] (member k defaults to kMemberNames[k]). make_corpus writes
///     seeds in this format (two_rooms_members.bin, maze_members.bin).

#include "fuzz_util.h"

#include "pldm/data/npz.h"
#include "pldm/envs/point_maze/dataset.h"
#include "pldm/envs/two_rooms/dataset.h"

#include <cstring>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace
{
using pldm::data::DataError;
using pldm::data::DType;
using pldm::data::NpyArray;

const char* const kMemberNames[] = {"locations", "actions", "terminals", "metadata", "observations", "map_idx", "images"};
constexpr size_t kNumMemberNames = sizeof(kMemberNames) / sizeof(kMemberNames[0]);
const char kNpyMagic[] = "\x93NUMPY";

/// What every decoded array must satisfy, whatever the bytes were.
void checkArray(const NpyArray& a)
{
  PLDM_FUZZ_EXPECT(a.itemsize > 0);
  for (int64_t s : a.shape)
    PLDM_FUZZ_EXPECT(s >= 0);
  PLDM_FUZZ_EXPECT(a.numel() >= 0);
  PLDM_FUZZ_EXPECT(static_cast<size_t>(a.numel()) * static_cast<size_t>(a.itemsize) == a.bytes.size());
  if (a.dtype == DType::kUnicode)
  {
    (void)a.toString();
  }
  else
  {
    PLDM_FUZZ_EXPECT(a.toFloat().size() == static_cast<size_t>(a.numel()));
    PLDM_FUZZ_EXPECT(a.toDouble().size() == static_cast<size_t>(a.numel()));
  }
  // The writer's output of an accepted array reads back as the same array.
  const std::vector<uint8_t> blob = pldm::data::encodeNpy(a);
  const NpyArray b = pldm::data::decodeNpy(blob.data(), blob.size(), "fuzz re-encoded");
  PLDM_FUZZ_EXPECT(b.dtype == a.dtype && b.itemsize == a.itemsize && b.shape == a.shape && b.bytes == a.bytes);
}

/// Runs a loader; the result if it accepted the input, nullopt if it refused it with a DataError. Kept apart from
/// the checks on the result, so that a DataError thrown while checking is not mistaken for a refusal.
template <class F>
auto tryLoad(F&& f) -> std::optional<decltype(f())>
{
  std::optional<decltype(f())> out;
  pldm_fuzz::accepts<DataError>([&] { out.emplace(f()); });
  return out;
}

void checkTwoRooms(const std::string& path)
{
  const auto ds = tryLoad([&] { return pldm::data::loadDataset(path); });
  if (!ds)
    return;
  PLDM_FUZZ_EXPECT(ds->rows() > 0 && ds->numTrajectories() > 0);
  PLDM_FUZZ_EXPECT(ds->locations.size() == static_cast<size_t>(ds->rows()) * 2);
  PLDM_FUZZ_EXPECT(ds->actions.size() == static_cast<size_t>(ds->rows()) * 2);
  // What was accepted can be written and reads back unchanged.
  const std::string copy = (pldm_fuzz::tempDir() / "two_rooms_copy.npz").string();
  pldm::data::saveDataset(copy, *ds);
  const auto back = pldm::data::loadDataset(copy);
  PLDM_FUZZ_EXPECT(back.starts == ds->starts);
  PLDM_FUZZ_EXPECT(back.locations.size() == ds->locations.size() &&
                   std::memcmp(back.locations.data(), ds->locations.data(), ds->locations.size() * sizeof(float)) == 0);
  PLDM_FUZZ_EXPECT(back.actions.size() == ds->actions.size() &&
                   std::memcmp(back.actions.data(), ds->actions.data(), ds->actions.size() * sizeof(float)) == 0);
}

void checkMaze(const std::string& path)
{
  for (bool images : {false, true})
  {
    const auto ds = tryLoad([&] { return pldm::data::loadMazeDataset(path, images); });
    if (!ds)
      continue;
    const size_t e = static_cast<size_t>(ds->numEpisodes()), len = static_cast<size_t>(ds->episode_length);
    PLDM_FUZZ_EXPECT(ds->observations.size() == e * (len + 1) * 4);
    PLDM_FUZZ_EXPECT(ds->actions.size() == e * len * 2);
    for (int64_t m : ds->map_idx)
      PLDM_FUZZ_EXPECT(m >= 0 && m < static_cast<int64_t>(ds->layouts.size()));
    PLDM_FUZZ_EXPECT(!images || ds->images.empty() ||
                     ds->images.size() == e * (len + 1) * static_cast<size_t>(ds->frameBytes()));
  }
}

/// Mode 3: the input's .npy pieces as the members of a valid archive (see the file comment).
void fuzzMembers(const uint8_t* data, size_t size)
{
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  std::vector<size_t> starts;
  for (size_t p = bytes.find(kNpyMagic); p != std::string::npos; p = bytes.find(kNpyMagic, p + 1))
    starts.push_back(p);
  if (starts.empty())
    return;
  std::vector<std::pair<std::string, NpyArray>> members;
  std::set<std::string> used;
  for (size_t k = 0; k < starts.size(); ++k)
  {
    const size_t end = k + 1 < starts.size() ? starts[k + 1] : size;
    const size_t pick = k < starts.front() ? static_cast<uint8_t>(bytes[k]) : k;
    const std::string name = kMemberNames[pick % kNumMemberNames];
    if (!used.insert(name).second)
      continue;  // a zip holds each name once
    if (auto a = tryLoad([&] { return pldm::data::decodeNpy(data + starts[k], end - starts[k], name); }))
      members.emplace_back(name, std::move(*a));
  }
  if (members.empty())
    return;
  const std::string path = (pldm_fuzz::tempDir() / "members.npz").string();
  pldm::data::writeNpz(path, members);  // valid arrays always write: a DataError here is a finding
  checkTwoRooms(path);
  checkMaze(path);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
  // 1. The .npy parser alone.
  if (const auto a = tryLoad([&] { return pldm::data::decodeNpy(data, size, "fuzz"); }))
    checkArray(*a);

  // 2. The bytes as an .npz archive.
  const std::string path = pldm_fuzz::writeTemp("input.npz", data, size);
  std::optional<pldm::data::NpzReader> z;
  pldm_fuzz::accepts<DataError>([&] { z.emplace(path); });
  if (z)
    for (const std::string& name : z->names())
    {
      PLDM_FUZZ_EXPECT(z->has(name));
      if (const auto a = tryLoad([&] { return z->read(name); }))
        checkArray(*a);
    }
  z.reset();
  pldm_fuzz::accepts<DataError>([&] { pldm::data::verifyZipArchive(path); });
  checkTwoRooms(path);
  checkMaze(path);

  // 3. Past the CRC check.
  fuzzMembers(data, size);
  return 0;
}
