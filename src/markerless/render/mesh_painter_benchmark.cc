// RasterizeMesh per call at 640x480 for the procedural body of the sample humanoid (~10.7k
// vertices), posed once (a random pose within the limits) and seen by 8 ring cameras, cycled
// through: the value-returning function (allocates its raster and scratch per call) and the
// overload that reuses a caller-owned raster and scratch (what the synthetic capture generator
// calls).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/skinning.h"
#include "markerless/render/mesh_painter.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

struct Scene {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<Camera> cameras;
};

const Scene& TheScene() {
  static const Scene* scene = [] {
    auto* s = new Scene;
    const SkinningModel model(MakeProceduralBody(MakeSampleHumanoid()));
    SkinningScratch scratch(model);
    RandomStream random(1);
    PoseSkin(model, RandomFrameWithinLimits(model.skeleton(), &random, 0.3), &scratch);
    s->vertices = scratch.vertices;
    s->triangles = model.triangles();
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3f& v : s->vertices) centre += v.cast<double>();
    centre /= static_cast<double>(s->vertices.size());
    // 8 cameras on a 3 m ring, 0.7 m above the body's centre, 60 degree field of view.
    for (int k = 0; k < 8; ++k) {
      const double angle = 2.0 * std::numbers::pi * k / 8;
      const Eigen::Vector3d eye =
          centre + Eigen::Vector3d(3.0 * std::sin(angle), 0.7, 3.0 * std::cos(angle));
      s->cameras.push_back(MakeLookAtCamera("cam" + std::to_string(k + 1), 640, 480,
                                            std::numbers::pi / 3, eye, centre,
                                            Eigen::Vector3d(0, 1, 0)));
    }
    return s;
  }();
  return *scene;
}

void SetCounters(benchmark::State& state, const Scene& scene) {
  std::int64_t covered = 0;
  for (const Camera& camera : scene.cameras)
    covered += RasterizeMesh(camera, scene.vertices, scene.triangles).CountCovered();
  state.counters["vertices"] = static_cast<double>(scene.vertices.size());
  state.counters["triangles"] = static_cast<double>(scene.triangles.size());
  state.counters["covered_px"] = static_cast<double>(covered) / scene.cameras.size();
}

void BM_RasterizeMeshValue(benchmark::State& state) {
  const Scene& scene = TheScene();
  std::size_t i = 0;
  for (auto _ : state) {
    const MeshRaster raster =
        RasterizeMesh(scene.cameras[i++ % scene.cameras.size()], scene.vertices, scene.triangles);
    benchmark::DoNotOptimize(raster.depth.data.data());
    benchmark::ClobberMemory();
  }
  SetCounters(state, scene);
}
BENCHMARK(BM_RasterizeMeshValue)->Unit(benchmark::kMillisecond);

void BM_RasterizeMeshReused(benchmark::State& state) {
  const Scene& scene = TheScene();
  const PaintOptions options;
  MeshRaster raster;
  MeshRasterScratch scratch;
  for (const Camera& camera : scene.cameras)  // warm-up: the buffers reach their sizes
    RasterizeMesh(camera, scene.vertices, scene.triangles, options, &raster, &scratch);
  std::size_t i = 0;
  for (auto _ : state) {
    RasterizeMesh(scene.cameras[i++ % scene.cameras.size()], scene.vertices, scene.triangles,
                  options, &raster, &scratch);
    benchmark::DoNotOptimize(raster.depth.data.data());
    benchmark::ClobberMemory();
  }
  SetCounters(state, scene);
}
BENCHMARK(BM_RasterizeMeshReused)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace markerless

BENCHMARK_MAIN();
