// Explicit, seeded random streams.
//
// Every random draw in Markerless comes from a RandomStream made from a user seed and a stream
// id (e.g. frame, layer, particle). Streams are independent of thread scheduling, so the same
// seed gives the same result for any thread count.
#pragma once

#include <cstdint>
#include <random>

namespace markerless {

// SplitMix64 finaliser: a good 64-bit mix used to derive independent stream seeds.
inline std::uint64_t MixSeed(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

class RandomStream {
 public:
  // The stream for (seed, stream_id); the same pair always gives the same sequence.
  explicit RandomStream(std::uint64_t seed, std::uint64_t stream_id = 0)
      : engine_(MixSeed(MixSeed(seed) ^ (stream_id * 0xD1B54A32D192ED03ull))) {}

  // Uniform in [0, 1).
  double Uniform() { return std::uniform_real_distribution<double>(0.0, 1.0)(engine_); }
  double Uniform(double low, double high) { return low + (high - low) * Uniform(); }
  // Standard normal N(0, 1), by Box-Muller on this stream (identical on every platform).
  double Normal();
  double Normal(double mean, double stddev) { return mean + stddev * Normal(); }
  // Uniform integer in [0, n).
  std::uint64_t Index(std::uint64_t n) { return n == 0 ? 0 : engine_() % n; }
  std::uint64_t Bits() { return engine_(); }

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace markerless
