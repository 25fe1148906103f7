// NPZ round trips, the reference's key layout (written by numpy itself), and every kind of bad file.

#include "pldm/data/npz.h"
#include "pldm/envs/two_rooms/dataset.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

namespace pldm
{
namespace data
{
namespace
{
TrajectoryDataset smallDataset()
{
  TrajectoryDataset ds;
  std::vector<float> loc, act;
  for (int t = 0; t < 3; ++t)
  {
    const int len = 4 + t;
    loc.clear();
    act.clear();
    for (int i = 0; i < len; ++i)
    {
      loc.push_back(10.f + i + t), loc.push_back(20.f - i);
      act.push_back(1.f), act.push_back(-1.f + 0.25f * t);
    }
    ds.append(loc.data(), act.data(), len);
  }
  ds.metadata["note"] = "unit test";
  return ds;
}

std::string errorOf(const std::string& path)
{
  try
  {
    loadDataset(path);
  }
  catch (const DataError& e)
  {
    return e.what();
  }
  return "";
}

void writeNpzFile(const std::string& path, std::vector<std::pair<std::string, NpyArray>> arrays)
{
  writeNpz(path, arrays);
}

/// The bytes of a version 1.0 .npy file: magic, version, little-endian uint16 header length, the header dict text
/// padded with spaces to a multiple of 64 bytes and ended by '\n', then `data`.
std::string npyBytes(const std::string& dict, const std::string& data = "")
{
  std::string h = dict;
  while ((10 + h.size() + 1) % 64 != 0)
    h += ' ';
  h += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  out += static_cast<char>(h.size() & 0xff);
  out += static_cast<char>(h.size() >> 8);
  return out + h + data;
}

NpyArray decode(const std::string& bytes)
{
  return decodeNpy(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), "t.npy");
}

std::string decodeError(const std::string& bytes)
{
  return test::errorOf<DataError>([&] { decode(bytes); });
}
}  // namespace

TEST(DatasetIo, RoundTrip)
{
  test::TempDir dir;
  const auto ds = smallDataset();
  saveDataset(dir.file("d.npz"), ds);
  const auto back = loadDataset(dir.file("d.npz"));
  EXPECT_EQ(back.starts, ds.starts);
  EXPECT_EQ(back.locations, ds.locations);
  EXPECT_EQ(back.actions, ds.actions);
  EXPECT_EQ(back.metadata["note"], "unit test");
  EXPECT_EQ(back.metadata["format_version"], kDatasetFormatVersion);
  // No temporary file is left behind.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(dir.file("d.npz")).parent_path()))
    files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

TEST(DatasetIo, NumpyReadsOurFilesAndWeReadTheReferenceLayout)
{
  test::TempDir dir;
  saveDataset(dir.file("ours.npz"), smallDataset());
  // numpy alone reads our file (the documented Python snippet).
  const auto r = test::run("/usr/bin/python3 -c \"import numpy as np, json; d = np.load('" + dir.file("ours.npz") +
                           "'); print(d['locations'].shape, d['actions'].dtype, int(d['terminals'].sum()), "
                           "json.loads(str(d['metadata']))['note'])\"");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("(15, 2) float32 3 unit test"), std::string::npos) << r.output;

  // A file in the reference's layout written by numpy: float64 locations, rendered observations (N, 65, 65, 2),
  // float terminals, compressed members.
  const std::string ref = dir.file("ref.npz");
  const auto w = test::run(
      "/usr/bin/python3 -c \"import numpy as np; n = 2 * 5; loc = np.stack([np.arange(n) + 10.0, np.full(n, 30.0)], 1);"
      " act = np.ones((n, 2), np.float32) * 0.5; term = np.zeros(n); term[4] = term[9] = 1;"
      " obs = np.zeros((n, 65, 65, 2), np.uint8);"
      " np.savez_compressed('" + ref + "', observations=obs, locations=loc, actions=act, terminals=term)\"");
  ASSERT_EQ(w.exit_code, 0) << w.output;
  const auto ds = loadDataset(ref);
  EXPECT_EQ(ds.numTrajectories(), 2);
  EXPECT_EQ(ds.length(0), 5);
  EXPECT_FLOAT_EQ(ds.locations[2 * 7], 17.0f);
  EXPECT_FLOAT_EQ(ds.actions[3], 0.5f);
}

TEST(DatasetIo, NpyHeaderRoundTripsEveryDtype)
{
  NpyArray a = NpyArray::fromFloat({1.f, 2.f, 3.f, 4.f, 5.f, 6.f}, {3, 2});
  const auto blob = encodeNpy(a);
  EXPECT_EQ((blob.size() - a.bytes.size()) % 64, 0u);  // header padded to 64 bytes
  const NpyArray b = decodeNpy(blob.data(), blob.size(), "blob");
  EXPECT_EQ(b.shape, a.shape);
  EXPECT_EQ(b.toFloat(), a.toFloat());
  const NpyArray s = NpyArray::fromString("{\"k\": 1}");
  const auto sb = encodeNpy(s);
  EXPECT_EQ(decodeNpy(sb.data(), sb.size(), "s").toString(), "{\"k\": 1}");
}

// The hand-built header the tests below corrupt decodes when it is well formed.
TEST(DatasetIo, HandBuiltNpyBytesDecode)
{
  const NpyArray a = decode(npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (1,), }", std::string(4, '\0')));
  EXPECT_EQ(a.shape, std::vector<int64_t>{1});
  EXPECT_EQ(a.toFloat(), std::vector<float>{0.f});
}

// Before the fix std::stoll's std::invalid_argument escaped decodeNpy.
TEST(DatasetIo, NpyShapeWithABadIntegerIsADataError)
{
  const auto bytes = npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (x,), }");
  EXPECT_THROW(decode(bytes), DataError);
  const std::string msg = decodeError(bytes);
  EXPECT_NE(msg.find("t.npy: malformed .npy header (bad integer 'x')"), std::string::npos) << msg;
}

// An empty shape value: before the fix `shape.substr(1, ...)` threw std::out_of_range.
TEST(DatasetIo, NpyShapeThatIsNotATupleIsADataError)
{
  const auto bytes = npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': , }");
  EXPECT_THROW(decode(bytes), DataError);
  const std::string msg = decodeError(bytes);
  EXPECT_NE(msg.find("shape is not a tuple"), std::string::npos) << msg;
}

// `<U0` was accepted (0-byte items), `<Ux` leaked std::invalid_argument, a huge length only failed on the data size.
TEST(DatasetIo, NpyStringDtypeWithABadLengthIsRefused)
{
  const auto zero = npyBytes("{'descr': '<U0', 'fortran_order': False, 'shape': (1,), }");
  EXPECT_THROW(decode(zero), DataError);
  std::string msg = decodeError(zero);
  EXPECT_NE(msg.find("unsupported string length in dtype '<U0'"), std::string::npos) << msg;
  const auto huge = npyBytes("{'descr': '<U99999999999', 'fortran_order': False, 'shape': (1,), }");
  EXPECT_THROW(decode(huge), DataError);
  msg = decodeError(huge);
  EXPECT_NE(msg.find("unsupported string length"), std::string::npos) << msg;
  const auto junk = npyBytes("{'descr': '<Ux', 'fortran_order': False, 'shape': (1,), }");
  EXPECT_THROW(decode(junk), DataError);
  msg = decodeError(junk);
  EXPECT_NE(msg.find("bad integer 'x'"), std::string::npos) << msg;
}

// 4 bytes x 2^62 elements = 2^64 bytes: before the fix the size_t product wrapped to 0 and matched the empty data,
// so a 2^62-element array with no bytes was returned.
TEST(DatasetIo, NpyHeaderWithAHugeShapeIsRefusedNotWrapped)
{
  const auto bytes = npyBytes("{'descr': '<f4', 'fortran_order': False, 'shape': (4611686018427387904,), }");
  EXPECT_THROW(decode(bytes), DataError);
  const std::string msg = decodeError(bytes);
  EXPECT_NE(msg.find("shape (4611686018427387904,) is too large"), std::string::npos) << msg;
}

// fromFloat of an empty vector passed memcpy the vector's null data(): undefined behaviour that only the sanitizer
// build (scripts/test.sh --sanitize, UBSan's nonnull check) fails on; a plain build passes either way. The empty
// array must still encode and decode.
TEST(DatasetIo, FromFloatOfAnEmptyVectorIsAnEmptyArray)
{
  const NpyArray a = NpyArray::fromFloat({}, {0, 3});
  EXPECT_TRUE(a.bytes.empty());
  EXPECT_EQ(a.numel(), 0);
  const auto blob = encodeNpy(a);
  const NpyArray b = decodeNpy(blob.data(), blob.size(), "empty");
  EXPECT_EQ(b.shape, (std::vector<int64_t>{0, 3}));
  EXPECT_TRUE(b.toFloat().empty());
}

TEST(DatasetIo, BadFilesGetClearErrors)
{
  test::TempDir dir;
  EXPECT_NE(errorOf(dir.file("missing.npz")).find("no such file"), std::string::npos);

  std::ofstream(dir.file("text.npz")) << "this is not a zip archive";
  EXPECT_NE(errorOf(dir.file("text.npz")).find("not a readable .npz"), std::string::npos) << errorOf(dir.file("text.npz"));

  saveDataset(dir.file("good.npz"), smallDataset());
  const auto size = std::filesystem::file_size(dir.file("good.npz"));
  std::filesystem::copy_file(dir.file("good.npz"), dir.file("trunc.npz"));
  std::filesystem::resize_file(dir.file("trunc.npz"), size / 2);
  const std::string trunc = errorOf(dir.file("trunc.npz"));
  EXPECT_NE(trunc.find("trunc.npz"), std::string::npos) << trunc;
  EXPECT_FALSE(trunc.empty());

  // Flip bytes inside the first member's data: the CRC check must catch it.
  std::filesystem::copy_file(dir.file("good.npz"), dir.file("corrupt.npz"));
  {
    std::fstream f(dir.file("corrupt.npz"), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    const char junk[8] = {'x', 'x', 'x', 'x', 'x', 'x', 'x', 'x'};
    f.write(junk, 8);
  }
  const std::string corrupt = errorOf(dir.file("corrupt.npz"));
  EXPECT_FALSE(corrupt.empty());
  EXPECT_NE(corrupt.find("corrupt.npz"), std::string::npos) << corrupt;

  const auto loc = NpyArray::fromFloat(std::vector<float>(8, 1.f), {4, 2});
  NpyArray term = NpyArray::fromFloat({0, 0, 0, 1}, {4});
  writeNpzFile(dir.file("nokey.npz"), {{"locations", loc}, {"terminals", term}});
  EXPECT_NE(errorOf(dir.file("nokey.npz")).find("missing required array 'actions'"), std::string::npos);

  writeNpzFile(dir.file("shape.npz"), {{"locations", loc}, {"actions", NpyArray::fromFloat(std::vector<float>(12, 1.f), {4, 3})},
                                       {"terminals", term}});
  EXPECT_NE(errorOf(dir.file("shape.npz")).find("'actions' must have shape (N, 2)"), std::string::npos);

  std::vector<float> nan_act(8, 1.f);
  nan_act[5] = std::nanf("");
  writeNpzFile(dir.file("nan.npz"), {{"locations", loc}, {"actions", NpyArray::fromFloat(nan_act, {4, 2})}, {"terminals", term}});
  EXPECT_NE(errorOf(dir.file("nan.npz")).find("actions row 2 is not finite"), std::string::npos) << errorOf(dir.file("nan.npz"));

  const auto empty = NpyArray::fromFloat({}, {0, 2});
  writeNpzFile(dir.file("empty.npz"), {{"locations", empty}, {"actions", empty}, {"terminals", NpyArray::fromFloat({}, {0})}});
  EXPECT_NE(errorOf(dir.file("empty.npz")).find("empty"), std::string::npos);

  writeNpzFile(dir.file("open.npz"), {{"locations", loc}, {"actions", loc}, {"terminals", NpyArray::fromFloat({0, 1, 0, 0}, {4})}});
  EXPECT_NE(errorOf(dir.file("open.npz")).find("not marked terminal"), std::string::npos);

  writeNpzFile(dir.file("rows.npz"), {{"locations", loc}, {"actions", NpyArray::fromFloat(std::vector<float>(6, 1.f), {3, 2})},
                                      {"terminals", term}});
  EXPECT_NE(errorOf(dir.file("rows.npz")).find("has 3 rows"), std::string::npos);

  // A file claiming a newer format version is refused rather than misread.
  writeNpzFile(dir.file("future.npz"), {{"locations", loc}, {"actions", loc}, {"terminals", term},
                                        {"metadata", NpyArray::fromString("{\"format_version\": 99}")}});
  EXPECT_NE(errorOf(dir.file("future.npz")).find("format version 99"), std::string::npos);
}

TEST(DatasetIo, SelectAndAppend)
{
  const auto ds = smallDataset();
  const auto sub = ds.select({2, 0});
  EXPECT_EQ(sub.numTrajectories(), 2);
  EXPECT_EQ(sub.length(0), 6);
  EXPECT_EQ(sub.length(1), 4);
  EXPECT_FLOAT_EQ(sub.locations[0], ds.locations[2 * ds.starts[2]]);
  TrajectoryDataset all;
  all.appendAll(ds);
  all.appendAll(ds);
  EXPECT_EQ(all.rows(), 2 * ds.rows());
}

}  // namespace data
}  // namespace pldm
