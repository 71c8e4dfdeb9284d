// Costs of synthesising a capture, per 640x480 camera image: precomputing the procedural scene,
// compositing the actor (shadow, shaded body, optics blur, gain, noise) and a background-only
// frame. The body is the procedural body of the sample humanoid posed at a frame of the built-in
// walk, seen by a 4-camera ring.
#include <benchmark/benchmark.h>

#include <memory>

#include "markerless/body/body_builders.h"
#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/skinning.h"
#include "markerless/camera/rig.h"
#include "markerless/image/bit_mask.h"
#include "markerless/synth/actor_renderer.h"
#include "markerless/synth/backdrop.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

const Eigen::Vector3d kUp(0, 1, 0);

struct Scene {
  BodyModel body;
  Rig rig;
  std::unique_ptr<Backdrop> backdrop;
  std::vector<Eigen::Vector3f> vertices;
};

const Scene& TheScene() {
  static const Scene* scene = [] {
    auto* s = new Scene;
    const Skeleton skeleton = MakeSampleHumanoid();
    s->body = MakeProceduralBody(skeleton);
    RingRigOptions ring;
    ring.num_cameras = 4;
    s->rig = MakeRingRig(ring);
    s->backdrop = MakeProceduralScene(s->rig, ProceduralSceneOptions{});
    const Motion walk = MakeWalkMotion(skeleton, WalkMotionOptions{});
    const SkinningModel model(s->body);
    SkinningScratch scratch(model);
    PoseSkin(model, walk.Frame(walk.NumFrames() / 2), &scratch);
    s->vertices = scratch.vertices;
    return s;
  }();
  return *scene;
}

void BM_ProceduralScenePrecompute(benchmark::State& state) {
  const Rig& rig = TheScene().rig;
  for (auto _ : state) {
    ProceduralScene scene(rig, ProceduralSceneOptions{});
    benchmark::DoNotOptimize(&scene);
  }
  state.counters["cameras"] = rig.NumCameras();
}
BENCHMARK(BM_ProceduralScenePrecompute)->Unit(benchmark::kMillisecond);

void BM_ActorFrame(benchmark::State& state) {
  const Scene& scene = TheScene();
  FrameRenderOptions options;
  options.shadows.enabled = state.range(0) != 0;
  const ActorFrameRenderer renderer(scene.body, scene.rig, *scene.backdrop, kUp, options);
  RgbImage colour;
  BitMask mask;
  RandomStream random(1);
  int camera = 0;
  for (auto _ : state) {
    renderer.Render(camera, 0.0, scene.vertices, 1.0, random, &colour, &mask);
    camera = (camera + 1) % scene.rig.NumCameras();
    benchmark::DoNotOptimize(colour.data.data());
  }
  state.counters["vertices"] = scene.body.skin.NumVertices();
  state.counters["mask_pixels"] = static_cast<double>(mask.Count());
}
BENCHMARK(BM_ActorFrame)->ArgName("shadows")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_BackgroundOnlyFrame(benchmark::State& state) {
  const Scene& scene = TheScene();
  const ActorFrameRenderer renderer(scene.body, scene.rig, *scene.backdrop, kUp,
                                    FrameRenderOptions{});
  RgbImage colour;
  RandomStream random(1);
  for (auto _ : state) {
    renderer.RenderBackgroundOnly(0, 0.0, 1.0, random, &colour);
    benchmark::DoNotOptimize(colour.data.data());
  }
}
BENCHMARK(BM_BackgroundOnlyFrame)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace markerless

BENCHMARK_MAIN();
