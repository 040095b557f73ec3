#pragma once
// Deterministic random streams. xoshiro256++ seeded through splitmix64; our own uniform and
// normal transforms so results are identical across standard libraries. Independent streams
// come from hashing (seed, ids…) — e.g. Rng(derive_seed(seed, world_id, problem_id)) — so a
// result never depends on the order or the thread that computed it.
#include <cmath>
#include <cstdint>
#include <initializer_list>

namespace mpcmpnet {

inline std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

inline std::uint64_t derive_seed(std::uint64_t seed, std::initializer_list<std::uint64_t> ids) {
  std::uint64_t h = seed;
  std::uint64_t s = splitmix64(h);
  for (std::uint64_t id : ids) {
    std::uint64_t t = s ^ (id + 0x632BE59BD9B4E019ull);
    s = splitmix64(t);
  }
  return s;
}

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) { reseed(seed); }

  void reseed(std::uint64_t seed) {
    std::uint64_t x = seed;
    for (auto& w : s_) w = splitmix64(x);
  }

  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[0] + s_[3], 23) + s_[0];
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  // Uniform in [0, 1) with 53 random bits.
  double uniform01() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform01(); }
  // Uniform integer in [lo, hi] (inclusive). Lemire's method without the rejection tail is
  // biased by < 2^-40 for our ranges, which is irrelevant here.
  std::int64_t uniform_int(std::int64_t lo, std::int64_t hi) {
    const auto span = static_cast<std::uint64_t>(hi - lo) + 1;
    const auto m = static_cast<unsigned __int128>(next()) * span;
    return lo + static_cast<std::int64_t>(m >> 64);
  }
  bool coin(double p = 0.5) { return uniform01() < p; }
  // Standard normal by Box–Muller (no cached second value: each call is self-contained).
  double normal() {
    double u1 = uniform01();
    while (u1 <= 0.0) u1 = uniform01();
    const double u2 = uniform01();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
  }
  double normal(double mean, double stddev) { return mean + stddev * normal(); }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
};

}  // namespace mpcmpnet
