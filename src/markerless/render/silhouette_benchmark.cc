// Silhouette rendering per view, one thread: the MakeHuman 741-vertex proxy and the 13380-vertex
// base body (when the shared data folder is there; else the procedural bodies of the same sizes,
// with a loud note) at 80x60, 160x120 and 320x240, plain and with closed-mesh culling (where
// the mesh is closed), and CountXor of two masks at those sizes.
// Target: <= 20 us per view for the proxy at 160x120 (issue 5: <= 12-14 us with varying poses).
// Skinning is excluded. Render / RenderClosedMesh: each body is posed once (a random pose within
// the limits) and seen by 8 ring cameras, cycled through (optimistic: the same triangles every
// 8 calls, so branches are learnt). RenderVaryingPoses: the tracker's workload, kNumPoses
// pre-skinned random poses cycled through (a different pose every call), the mesh closed by
// triangle fans over its boundary loops (as track/energy.h does for proxy741) and back faces
// culled.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <map>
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
#include "markerless/util/benchmark_main.h"
#include "markerless/util/data_path.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

struct Scene {
  std::string name;
  std::vector<std::vector<Eigen::Vector3f>> poses;  // posed vertices, one set per pose
  std::vector<Eigen::Vector3i> triangles;           // the model's
  std::vector<Eigen::Vector3i> closed_triangles;    // closed by fans (empty: could not close)
  bool closed = false;                              // the model's triangles are closed
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // of the first pose
};

// The model's triangles plus a fan (v0, v(i+1), v(i)) over each boundary loop v0 -> v1 -> ...
// of directed edges without a reverse; empty when that does not give a closed oriented mesh.
std::vector<Eigen::Vector3i> CloseByFans(const std::vector<Eigen::Vector3i>& triangles) {
  if (IsClosedOrientedMesh(triangles)) return triangles;
  std::map<std::pair<int, int>, int> directed;
  for (const Eigen::Vector3i& t : triangles)
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  std::map<int, int> next;  // boundary edge a -> b
  for (const auto& [edge, count] : directed)
    if (!directed.count({edge.second, edge.first})) next[edge.first] = edge.second;
  std::vector<Eigen::Vector3i> closed = triangles;
  std::map<int, bool> visited;
  for (const auto& [start, unused] : next) {
    if (visited[start]) continue;
    std::vector<int> loop;
    for (int v = start; !visited[v] && next.count(v); v = next[v]) {
      visited[v] = true;
      loop.push_back(v);
    }
    for (std::size_t i = 1; i + 1 < loop.size(); ++i)
      closed.emplace_back(loop[0], loop[i + 1], loop[i]);
  }
  return IsClosedOrientedMesh(closed) ? closed : std::vector<Eigen::Vector3i>{};
}

std::shared_ptr<Scene> Pose(const BodyModel& body, const std::string& name, int num_poses) {
  const SkinningModel model(body);
  SkinningScratch scratch(model);
  RandomStream random(1);
  auto scene = std::make_shared<Scene>();
  scene->name = name;
  for (int i = 0; i < num_poses; ++i) {
    PoseSkin(model, RandomFrameWithinLimits(model.skeleton(), &random, 0.3), &scratch);
    scene->poses.push_back(scratch.vertices);
  }
  scene->triangles = model.triangles();
  scene->closed = IsClosedOrientedMesh(scene->triangles);
  scene->closed_triangles = CloseByFans(scene->triangles);
  for (const Eigen::Vector3f& v : scene->poses[0]) scene->centre += v.cast<double>();
  scene->centre /= static_cast<double>(scene->poses[0].size());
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

// varying: cycle through all poses (pose i with camera i % 8); else pose 0 only.
void RunRender(benchmark::State& state, std::shared_ptr<const Scene> scene, int width, int height,
               bool closed_mesh, bool varying) {
  const std::vector<Camera> cameras = RingCameras(scene->centre, width, height);
  const std::vector<Eigen::Vector3i>& triangles =
      closed_mesh ? scene->closed_triangles : scene->triangles;
  const std::size_t num_poses = varying ? scene->poses.size() : 1;
  SilhouetteRenderOptions options;
  options.closed_mesh = closed_mesh;
  SilhouetteRenderer renderer(options);
  BitMask mask;
  std::int64_t covered = 0;
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    renderer.Render(cameras[i], scene->poses[i % num_poses], triangles, &mask);
    covered += mask.Count();
  }
  std::size_t i = 0;
  for (auto _ : state) {
    renderer.Render(cameras[i % cameras.size()], scene->poses[i % num_poses], triangles, &mask);
    ++i;
    benchmark::DoNotOptimize(mask.words().data());
    benchmark::ClobberMemory();
  }
  state.counters["vertices"] = static_cast<double>(scene->poses[0].size());
  state.counters["triangles"] = static_cast<double>(triangles.size());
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
    const std::string suffix = "/" + scene->name + "/" + std::to_string(width) + "x" +
                               std::to_string(height);
    benchmark::RegisterBenchmark(("Render" + suffix).c_str(), RunRender, scene, width, height,
                                 false, false)
        ->Unit(benchmark::kMicrosecond);
    if (!scene->closed_triangles.empty()) {
      benchmark::RegisterBenchmark(("RenderClosedMesh" + suffix).c_str(), RunRender, scene, width,
                                   height, true, false)
          ->Unit(benchmark::kMicrosecond);
      benchmark::RegisterBenchmark(("RenderVaryingPoses" + suffix).c_str(), RunRender, scene,
                                   width, height, true, true)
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
      // 64 proxy poses (570 kB of vertices) or 8 base-body poses (1.3 MB): within L2.
      Register(Pose(LoadMakeHumanBody(options),
                    std::string("MakeHuman_") + (*proxy ? proxy : "base13380"), *proxy ? 64 : 8));
    }
  } else {
    std::fprintf(stderr,
                 "\n*** SHARED DATA FOLDER '%s' MISSING: benchmarking the procedural bodies "
                 "(~740 and ~13k vertices) instead of the MakeHuman proxy741 and base body ***\n\n",
                 SharedDataDirSetting().string().c_str());
    const Skeleton skeleton = MakeSampleHumanoid();
    ProceduralBodyOptions coarse;
    coarse.voxel_size_m = 0.057;
    Register(Pose(MakeProceduralBody(skeleton, coarse), "ProceduralCoarse", 64));
    ProceduralBodyOptions fine;
    fine.voxel_size_m = 0.0135;
    Register(Pose(MakeProceduralBody(skeleton, fine), "ProceduralFine", 8));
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
  return markerless::testing::RunBenchmarks(argc, argv, markerless::RegisterAll);
}
