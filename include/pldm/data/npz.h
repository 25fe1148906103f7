#pragma once
/// @file npz.h
/// NumPy `.npy` arrays and `.npz` archives (a zip of `.npy` members), read and written with libzip, so that every
/// dataset file opens with `numpy.load` alone. Writes are atomic: a file appears under its final name only
/// once complete (written to a temporary sibling, fsync'ed, then renamed).

#include "pldm/common/error.h"
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace pldm
{
namespace data
{
/// Raised for unreadable, truncated, corrupt or malformed data files. The message names the file and the problem.
using DataError = Error<struct DataErrorTag>;

/// Element types pldm reads and writes.
enum class DType
{
  kUInt8,
  kBool,
  kInt32,
  kInt64,
  kFloat32,
  kFloat64,
  kUnicode,  ///< numpy '<U' strings (UTF-32LE); `itemsize` gives the bytes per element
};

/// One dense C-ordered array.
struct NpyArray
{
  DType dtype = DType::kFloat32;
  int64_t itemsize = 4;
  std::vector<int64_t> shape;
  std::vector<uint8_t> bytes;

  int64_t numel() const;
  /// Converts any numeric dtype to float (double intermediate); throws DataError for strings.
  std::vector<float> toFloat() const;
  /// Converts any numeric dtype to double.
  std::vector<double> toDouble() const;

  static NpyArray fromFloat(const std::vector<float>& v, std::vector<int64_t> shape);
  static NpyArray fromUInt8(const std::vector<uint8_t>& v, std::vector<int64_t> shape);
  /// A 0-d numpy unicode string (ASCII text only), e.g. JSON metadata.
  static NpyArray fromString(const std::string& ascii);
  std::string toString() const;
};

/// Serialises `a` as a version-1.0 `.npy` blob.
std::vector<uint8_t> encodeNpy(const NpyArray& a);
/// Parses a `.npy` blob; `what` names it in errors.
NpyArray decodeNpy(const uint8_t* data, size_t size, const std::string& what);

/// Read access to the members of an `.npz` file.
class NpzReader
{
public:
  /// Opens `path`; throws DataError if it is missing, not a zip archive, or truncated.
  explicit NpzReader(const std::string& path);
  ~NpzReader();
  NpzReader(const NpzReader&) = delete;
  NpzReader& operator=(const NpzReader&) = delete;

  /// Array names (member names without `.npy`).
  std::vector<std::string> names() const;
  bool has(const std::string& name) const;
  /// Reads and CRC-checks one array; throws DataError naming the file and member on any problem.
  NpyArray read(const std::string& name) const;
  const std::string& path() const { return path_; }

private:
  std::string path_;
  void* zip_ = nullptr;  // zip_t*, kept opaque so that libzip stays out of this header
};

/// Reads every member of the zip archive at `path` and checks its CRC-32; throws DataError naming the first bad
/// member. Used to validate checkpoints (PyTorch's own reader does not check CRCs).
void verifyZipArchive(const std::string& path);

/// Writes named arrays to `path` atomically (stored, uncompressed members, like `numpy.savez`).
void writeNpz(const std::string& path, const std::vector<std::pair<std::string, NpyArray>>& arrays);

}  // namespace data
}  // namespace pldm
