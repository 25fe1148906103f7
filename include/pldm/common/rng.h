#pragma once
/// @file rng.h
/// A seeded random source with every distribution pldm samples from. The distributions are written here
/// (not taken from <random>) because libstdc++'s normal/uniform adaptors are implementation-defined: our
/// datasets and evaluation episodes must be bit-identical for a given seed on every platform.

#include <cstdint>
#include <random>
#include <string>

namespace pldm
{
/// Deterministic pseudo-random generator (mt19937_64) with hand-written, portable distributions.
class Rng
{
public:
  explicit Rng(uint64_t seed = 0);
  /// An independent stream for (seed, stream): used to give every worker / dataset part its own generator.
  static Rng derive(uint64_t seed, uint64_t stream);

  uint64_t nextU64() { return gen_(); }
  /// Uniform in [0, 1) with 53 random bits.
  double uniform();
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [lo, hi] (inclusive), unbiased.
  int64_t uniformInt(int64_t lo, int64_t hi);
  /// Standard normal (Marsaglia polar method).
  double normal();
  double normal(double mean, double std) { return mean + std * normal(); }
  /// Normal(mean, std) truncated to [lo, hi] by rejection; the caller guarantees a reasonable mass in [lo, hi].
  double truncatedNormal(double mean, double std, double lo, double hi);
  /// Von Mises(mu, kappa) on (-pi, pi] + mu (Best & Fisher 1979). For kappa < 1e-4 the density is uniform to 1e-4
  /// relative error, and a uniform angle is returned.
  double vonMises(double mu, double kappa);
  /// Fisher-Yates shuffle of [first, last).
  template <typename It>
  void shuffle(It first, It last)
  {
    const auto n = last - first;
    for (auto i = n - 1; i > 0; --i)
    {
      auto j = uniformInt(0, i);
      std::swap(first[i], first[j]);
    }
  }

  /// The whole generator state as text (the standard's portable mt19937_64 format plus the spare normal), for a
  /// resumable run's checkpoint; setState() continues the stream exactly. Throws std::invalid_argument on bad text.
  std::string state() const;
  void setState(const std::string& text);

private:
  std::mt19937_64 gen_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace pldm
