// Cost of the seeded random streams (random.h). One iteration of
//   Stream/Construct        = constructing RandomStream(seed, id) and taking one Bits() (so the
//                             construction is not optimised away);
//   Stream/Construct25Normals = what the tracker does per particle and layer: a fresh stream for
//                             (seed, id) and 25 Normal() draws;
//   Draw/Bits, Draw/Uniform, Draw/Normal, Draw/Index7 = one draw from a long-lived stream.
#include <benchmark/benchmark.h>

#include <cstdint>

#include "markerless/util/benchmark_main.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

void BM_Construct(benchmark::State& state) {
  std::uint64_t id = 0;
  for (auto _ : state) {
    RandomStream random(1, ++id);
    benchmark::DoNotOptimize(random.Bits());
  }
}

void BM_Construct25Normals(benchmark::State& state) {
  std::uint64_t id = 0;
  for (auto _ : state) {
    RandomStream random(1, ++id);
    double sum = 0.0;
    for (int d = 0; d < 25; ++d) sum += random.Normal();
    benchmark::DoNotOptimize(sum);
  }
}

void BM_Bits(benchmark::State& state) {
  RandomStream random(1, 2);
  for (auto _ : state) benchmark::DoNotOptimize(random.Bits());
}

void BM_Uniform(benchmark::State& state) {
  RandomStream random(1, 2);
  for (auto _ : state) benchmark::DoNotOptimize(random.Uniform());
}

void BM_Normal(benchmark::State& state) {
  RandomStream random(1, 2);
  for (auto _ : state) benchmark::DoNotOptimize(random.Normal());
}

void BM_Index7(benchmark::State& state) {
  RandomStream random(1, 2);
  for (auto _ : state) benchmark::DoNotOptimize(random.Index(7));
}

void RegisterAll() {
  benchmark::RegisterBenchmark("Stream/Construct", BM_Construct);
  benchmark::RegisterBenchmark("Stream/Construct25Normals", BM_Construct25Normals);
  benchmark::RegisterBenchmark("Draw/Bits", BM_Bits);
  benchmark::RegisterBenchmark("Draw/Uniform", BM_Uniform);
  benchmark::RegisterBenchmark("Draw/Normal", BM_Normal);
  benchmark::RegisterBenchmark("Draw/Index7", BM_Index7);
}

}  // namespace
}  // namespace markerless

int main(int argc, char** argv) {
  return markerless::testing::RunBenchmarks(argc, argv, markerless::RegisterAll);
}
