#pragma once
/// @file hash.h
/// FNV-1a 64-bit hashing, used for checkpoint weight checksums and report file hashes.

#include <cstddef>
#include <cstdint>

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
}  // namespace pldm
