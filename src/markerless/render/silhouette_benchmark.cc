// Silhouette rendering per view, one thread: the MakeHuman 741-vertex proxy and the 13380-vertex
// base body (when the shared data folder is there; else the procedural bodies of the same sizes,
// with a loud note) at 80x60, 160x120 and 320x240, plain and with closed-mesh culling (where
// the mesh is closed), and CountXor of two masks at those sizes.
// Target: <= 20 us per view for the proxy at 160x120. Skinning is excluded: each body is posed
// once (a random pose within the limits) and seen by 8 ring cameras, cycled through.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/skeleton.h"
#include "markerless/body/skinning.h"
#include "markerless/io/makehuman.h"
#include "markerless/render/silhouette.h"
#include "markerless/util/data_path.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

struct Scene {
  std::string name;
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
  bool closed = false;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
};

std::shared_ptr<Scene> PoseOnce(const BodyModel& body, const std::string& name) {
  const SkinningModel model(body);
  SkinningScratch scratch(model);
  RandomStream random(1);
  PoseSkin(model, RandomFrameWithinLimits(model.skeleton(), &random, 0.3), &scratch);
  auto scene = std::make_shared<Scene>();
  scene->name = name;
  scene->vertices = scratch.vertices;
  scene->triangles = model.triangles();
  scene->closed = IsClosedOrientedMesh(scene->triangles);
  for (const Eigen::Vector3f& v : scene->vertices) scene->centre += v.cast<double>();
  scene->centre /= static_cast<double>(scene->vertices.size());
  return scene;
}

// 8 cameras on a 4 m ring at 1.6 m above the body's centre height, 60 degree field of view.
std::vector<Camera> RingCameras(const Eigen::Vector3d& centre, int width, int height) {
  std::vector<Camera> cameras;
  for (int k = 0; k < 8; ++k) {
    const double angle = 2.0 * std::numbers::pi * k / 8;
    const Eigen::Vector3d eye = centre + Eigen::Vector3d(4.0 * std::sin(angle), 0.7, 4.0 * std::cos(angle));
    cameras.push_back(MakeLookAtCamera("cam" + std::to_string(k + 1), width, height,
                                       std::numbers::pi / 3, eye, centre, Eigen::Vector3d(0, 1, 0)));
  }
  return cameras;
}

void RunRender(benchmark::State& state, std::shared_ptr<const Scene> scene, int width, int height,
               bool closed_mesh) {
  const std::vector<Camera> cameras = RingCameras(scene->centre, width, height);
  SilhouetteRenderOptions options;
  options.closed_mesh = closed_mesh;
  SilhouetteRenderer renderer(options);
  BitMask mask;
  std::int64_t covered = 0;
  for (const Camera& camera : cameras) {
    renderer.Render(camera, scene->vertices, scene->triangles, &mask);
    covered += mask.Count();
  }
  std::size_t i = 0;
  for (auto _ : state) {
    renderer.Render(cameras[i++ % cameras.size()], scene->vertices, scene->triangles, &mask);
    benchmark::DoNotOptimize(mask.words().data());
    benchmark::ClobberMemory();
  }
  state.counters["vertices"] = static_cast<double>(scene->vertices.size());
  state.counters["triangles"] = static_cast<double>(scene->triangles.size());
  state.counters["covered_px"] = static_cast<double>(covered) / cameras.size();
}

void RunCountXor(benchmark::State& state, int width, int height) {
  RandomStream random(2);
  BitMask a(width, height), b(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      a.Set(x, y, random.Uniform() < 0.3);
      b.Set(x, y, random.Uniform() < 0.3);
    }
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(CountXor(a, b));
  }
}

void Register(std::shared_ptr<const Scene> scene) {
  const std::pair<int, int> sizes[] = {{80, 60}, {160, 120}, {320, 240}};
  for (const auto& [width, height] : sizes) {
    const std::string size = std::to_string(width) + "x" + std::to_string(height);
    benchmark::RegisterBenchmark(("Render/" + scene->name + "/" + size).c_str(), RunRender, scene,
                                 width, height, false)
        ->Unit(benchmark::kMicrosecond);
    if (scene->closed) {
      benchmark::RegisterBenchmark(("RenderClosedMesh/" + scene->name + "/" + size).c_str(),
                                   RunRender, scene, width, height, true)
          ->Unit(benchmark::kMicrosecond);
    }
  }
}

void RegisterAll() {
  const std::optional<std::filesystem::path> data = SharedDataDir();
  if (data) {
    for (const char* proxy : {"proxy741", ""}) {
      MakeHumanBodyOptions options;
      options.data_dir = *data / "makehuman";
      options.proxy = proxy;
      Register(PoseOnce(LoadMakeHumanBody(options),
                        std::string("MakeHuman_") + (*proxy ? proxy : "base13380")));
    }
  } else {
    std::fprintf(stderr,
                 "\n*** SHARED DATA FOLDER '%s' MISSING: benchmarking the procedural bodies "
                 "(~740 and ~13k vertices) instead of the MakeHuman proxy741 and base body ***\n\n",
                 SharedDataDirSetting().string().c_str());
    const Skeleton skeleton = MakeSampleHumanoid();
    ProceduralBodyOptions coarse;
    coarse.voxel_size_m = 0.057;
    Register(PoseOnce(MakeProceduralBody(skeleton, coarse), "ProceduralCoarse"));
    ProceduralBodyOptions fine;
    fine.voxel_size_m = 0.0135;
    Register(PoseOnce(MakeProceduralBody(skeleton, fine), "ProceduralFine"));
  }
  for (const auto& [width, height] :
       {std::pair{80, 60}, std::pair{160, 120}, std::pair{320, 240}, std::pair{640, 480}}) {
    benchmark::RegisterBenchmark(
        ("CountXor/" + std::to_string(width) + "x" + std::to_string(height)).c_str(), RunCountXor,
        width, height)
        ->Unit(benchmark::kNanosecond);
  }
}

}  // namespace
}  // namespace markerless

int main(int argc, char** argv) {
#ifdef MARKERLESS_DEFAULT_DATA_DIR
  setenv("MARKERLESS_DEFAULT_DATA_DIR", MARKERLESS_DEFAULT_DATA_DIR, /*overwrite=*/0);
#endif
  benchmark::Initialize(&argc, argv);
  markerless::RegisterAll();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
