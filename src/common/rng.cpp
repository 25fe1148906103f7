#include "pldm/common/rng.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace pldm
{
namespace
{
uint64_t splitmix64(uint64_t x)
{
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}
}  // namespace

Rng::Rng(uint64_t seed) : gen_(splitmix64(seed))
{
}

Rng Rng::derive(uint64_t seed, uint64_t stream)
{
  return Rng(splitmix64(seed) ^ splitmix64(stream + 0x632BE59BD9B4E019ULL));
}

double Rng::uniform()
{
  return static_cast<double>(gen_() >> 11) * (1.0 / 9007199254740992.0);
}

int64_t Rng::uniformInt(int64_t lo, int64_t hi)
{
  if (hi < lo)
    throw std::invalid_argument("Rng::uniformInt: empty range");
  const uint64_t span = static_cast<uint64_t>(hi - lo) + 1;
  if (span == 0)
    return static_cast<int64_t>(gen_());
  // Rejection removes the modulo bias.
  const uint64_t limit = std::numeric_limits<uint64_t>::max() - (std::numeric_limits<uint64_t>::max() % span);
  uint64_t r;
  do
    r = gen_();
  while (r >= limit);
  return lo + static_cast<int64_t>(r % span);
}

double Rng::normal()
{
  if (has_spare_)
  {
    has_spare_ = false;
    return spare_;
  }
  double u, v, s;
  do
  {
    u = 2.0 * uniform() - 1.0;
    v = 2.0 * uniform() - 1.0;
    s = u * u + v * v;
  } while (s >= 1.0 || s == 0.0);
  const double m = std::sqrt(-2.0 * std::log(s) / s);
  spare_ = v * m;
  has_spare_ = true;
  return u * m;
}

double Rng::truncatedNormal(double mean, double std, double lo, double hi)
{
  if (!(lo < hi) || !(std > 0.0))
    throw std::invalid_argument("Rng::truncatedNormal: need lo < hi and std > 0");
  for (int i = 0; i < 1000000; ++i)
  {
    const double x = normal(mean, std);
    if (x >= lo && x <= hi)
      return x;
  }
  throw std::runtime_error("Rng::truncatedNormal: the interval holds too little probability mass");
}

double Rng::vonMises(double mu, double kappa)
{
  if (kappa < 1e-4)
    return mu + uniform(-M_PI, M_PI);
  const double tau = 1.0 + std::sqrt(1.0 + 4.0 * kappa * kappa);
  const double rho = (tau - std::sqrt(2.0 * tau)) / (2.0 * kappa);
  const double r = (1.0 + rho * rho) / (2.0 * rho);
  while (true)
  {
    const double u1 = uniform();
    const double u2 = uniform();
    const double u3 = uniform();
    const double z = std::cos(M_PI * u1);
    const double f = (1.0 + r * z) / (r + z);
    const double c = kappa * (r - f);
    if (c * (2.0 - c) - u2 > 0.0 || std::log(c / u2) + 1.0 - c >= 0.0)
    {
      const double theta = std::acos(std::max(-1.0, std::min(1.0, f)));
      return mu + (u3 > 0.5 ? theta : -theta);
    }
  }
}

std::string Rng::state() const
{
  std::ostringstream os;
  os << gen_ << ' ' << (has_spare_ ? 1 : 0) << ' ' << std::hexfloat << spare_;
  return os.str();
}

void Rng::setState(const std::string& text)
{
  std::istringstream is(text);
  std::mt19937_64 g;
  int spare_flag = -1;
  std::string spare;
  is >> g >> spare_flag >> spare;
  if (!is || (spare_flag != 0 && spare_flag != 1))
    throw std::invalid_argument("Rng::setState: not a generator state");
  gen_ = g;
  has_spare_ = spare_flag == 1;
  spare_ = std::strtod(spare.c_str(), nullptr);
}

}  // namespace pldm
