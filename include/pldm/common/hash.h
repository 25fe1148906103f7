#pragma once
/// @file hash.h
/// FNV-1a 64-bit hashing, used for checkpoint weight checksums and report file hashes.

#include <fmt/format.h>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <stdexcept>
#include <string>

namespace pldm
{
constexpr uint64_t kFnv1aOffset = 1469598103934665603ULL;

/// Folds `n` bytes into the running FNV-1a hash `h` (start from kFnv1aOffset).
inline uint64_t fnv1a(uint64_t h, const void* data, size_t n)
{
  const auto* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < n; ++i)
    h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}

/// "fnv1a64:<hex>" of a file's bytes, recorded in reports so that a number can be traced to its input.
inline std::string fileHash(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw std::runtime_error(fmt::format("cannot read {} to hash it", path));
  uint64_t h = kFnv1aOffset;
  char buf[1 << 16];
  while (in)
  {
    in.read(buf, sizeof buf);
    h = fnv1a(h, buf, static_cast<size_t>(in.gcount()));
  }
  return fmt::format("fnv1a64:{:016x}", h);
}
}  // namespace pldm
