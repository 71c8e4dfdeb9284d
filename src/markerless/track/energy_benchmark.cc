// One likelihood evaluation of the tracker (FK + skinning, 4 renders at 160 x 120, compare +
// contour) and its stages, for the MakeHuman proxy741 body and the cylinder body on the CMU 07
// skeleton (when the shared data folder is there) and the built-in humanoid (always).
// Target: one Evaluate well under 100 us (N=200 x M=10 per frame at >= 10 frames/s on 2 cores).
// Observations: the body rendered at a CMU 07_05 walk frame through "ring:4" at 640 x 480,
// prepared at tracking size 160 (factor 4); the evaluated poses are that frame plus Gaussian
// noise (0.05 rad, 0.02 m), like particles of a late annealing layer.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/camera/rig.h"
#include "markerless/io/asf_amc.h"
#include "markerless/io/body_source.h"
#include "markerless/track/energy.h"
#include "markerless/util/benchmark_main.h"
#include "markerless/util/data_path.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

struct Case {
  std::shared_ptr<const SkinningModel> model;
  Eigen::VectorXd truth;
  std::vector<Eigen::VectorXd> particles;
  FrameObservations observations;
};

std::shared_ptr<Case> MakeCase(const BodyModel& body, Eigen::VectorXd truth) {
  auto result = std::make_shared<Case>();
  result->model = std::make_shared<SkinningModel>(body);
  const Skeleton& skeleton = result->model->skeleton();
  // Centre the root over the origin (the ring looks at (0, 0.9, 0)).
  const int root = 0;
  if (auto tx = skeleton.FindChannel(root, DofType::kTx)) truth[*tx] = 0;
  if (auto tz = skeleton.FindChannel(root, DofType::kTz)) truth[*tz] = 0;
  result->truth = truth;
  SkinningScratch skin(*result->model);
  PoseSkin(*result->model, truth, &skin);
  SilhouetteRenderer renderer;
  const Rig rig = MakePresetRig("ring:4", 640, 480);
  result->observations.views.resize(rig.cameras.size());
  for (std::size_t v = 0; v < rig.cameras.size(); ++v) {
    BitMask full;
    renderer.Render(rig.cameras[v], skin.vertices, result->model->triangles(), &full);
    PrepareViewObservation(rig.cameras[v], full, {}, &result->observations.views[v]);
  }
  RandomStream random(1);
  for (int i = 0; i < 64; ++i) {
    Eigen::VectorXd frame = truth;
    for (int j = 0; j < skeleton.NumJoints(); ++j)
      for (std::size_t c = 0; c < skeleton.joint(j).channels.size(); ++c) {
        const int index = skeleton.ChannelOffset(j) + static_cast<int>(c);
        frame[index] += random.Normal(0, IsRotation(skeleton.joint(j).channels[c]) ? 0.05 : 0.02);
      }
    result->particles.push_back(frame);
  }
  return result;
}

enum class Stage { kEvaluate, kPoseSkin, kRender, kRenderUnculled, kCompare, kPrepareObservation };

void Run(benchmark::State& state, std::shared_ptr<Case> c, Stage stage) {
  const SilhouetteEnergy energy(*c->model, {});
  EnergyOptions unculled_options;
  unculled_options.closed_mesh = false;
  const SilhouetteEnergy unculled(*c->model, unculled_options);
  EnergyScratch scratch(*c->model), unculled_scratch(*c->model);
  EnergyTerms terms;
  energy.Evaluate(c->observations, c->truth, &scratch, &terms);
  const double at_truth = terms.total;
  const int views = static_cast<int>(c->observations.views.size());
  // Per particle: posed vertices and the rendered mask of each view, so that the stages run
  // on the same poses as Evaluate.
  const std::size_t n = c->particles.size();
  std::vector<std::vector<Eigen::Vector3f>> posed(n);
  std::vector<BitMask> rendered(n * views);
  for (std::size_t p = 0; p < n; ++p) {
    energy.PoseBody(c->particles[p], &scratch);
    posed[p] = scratch.skin.vertices;
    for (int v = 0; v < views; ++v) {
      energy.RenderPosed(c->observations.views[v], &scratch);
      rendered[p * views + v] = scratch.rendered;
    }
  }
  const Rig rig = MakePresetRig("ring:4", 640, 480);
  BitMask full;
  SilhouetteRenderer full_renderer;
  full_renderer.Render(rig.cameras[0], scratch.skin.vertices, c->model->triangles(), &full);
  ViewObservation prepared;
  PrepareViewObservation(rig.cameras[0], full, {}, &prepared);

  std::size_t i = 0;
  double sum = 0;
  for (auto _ : state) {
    // Each pose is seen through every view: particle i / views, view i % views.
    const std::size_t p = (i / views) % n;
    const int v = static_cast<int>(i % views);
    const Eigen::VectorXd& frame = c->particles[i % n];
    const ViewObservation& view = c->observations.views[v];
    switch (stage) {
      case Stage::kEvaluate: sum += energy.Evaluate(c->observations, frame, &scratch); break;
      case Stage::kPoseSkin: energy.PoseBody(frame, &scratch); break;
      case Stage::kRender:
        std::swap(scratch.skin.vertices, posed[p]);
        energy.RenderPosed(view, &scratch);
        std::swap(scratch.skin.vertices, posed[p]);
        break;
      case Stage::kRenderUnculled:
        std::swap(unculled_scratch.skin.vertices, posed[p]);
        unculled.RenderPosed(view, &unculled_scratch);
        std::swap(unculled_scratch.skin.vertices, posed[p]);
        break;
      case Stage::kCompare: {
        std::swap(scratch.rendered, rendered[p * views + v]);
        double silhouette = 0, contour = 0;
        energy.CompareView(view, &scratch, &silhouette, &contour);
        std::swap(scratch.rendered, rendered[p * views + v]);
        sum += silhouette + contour;
        break;
      }
      case Stage::kPrepareObservation:
        PrepareViewObservation(rig.cameras[0], full, {}, &prepared);
        break;
    }
    ++i;
    benchmark::DoNotOptimize(sum);
    benchmark::DoNotOptimize(scratch.rendered.words().data());
    benchmark::ClobberMemory();
  }
  state.counters["vertices"] = c->model->NumVertices();
  state.counters["triangles"] = static_cast<double>(c->model->triangles().size());
  state.counters["culled"] = energy.render_options().closed_mesh ? 1 : 0;
  state.counters["fill_triangles"] = energy.NumFillTriangles();
  state.counters["E_truth"] = at_truth;
  state.counters["area_view0"] = static_cast<double>(c->observations.views[0].area);
  if (stage == Stage::kEvaluate)
    state.counters["evals_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                                       benchmark::Counter::kIsRate);
}

void Register(const std::string& name, std::shared_ptr<Case> c) {
  const std::pair<const char*, Stage> stages[] = {{"Evaluate4Views", Stage::kEvaluate},
                                                  {"PoseSkin", Stage::kPoseSkin},
                                                  {"RenderOneView", Stage::kRender},
                                                  {"RenderOneViewNoCulling", Stage::kRenderUnculled},
                                                  {"CompareOneView", Stage::kCompare},
                                                  {"PrepareObservation640x480", Stage::kPrepareObservation}};
  for (const auto& [stage_name, stage] : stages)
    benchmark::RegisterBenchmark((std::string(stage_name) + "/" + name).c_str(), Run, c, stage)
        ->Unit(benchmark::kMicrosecond);
}

void RegisterAll() {
  const Skeleton humanoid = MakeSampleHumanoid();
  Eigen::VectorXd standing = humanoid.RestFrame();
  standing[1] = 0.95;
  Register("Humanoid_Cylinders", MakeCase(MakeCylinderBody(humanoid), standing));

  const std::optional<std::filesystem::path> data = SharedDataDir();
  if (!data) {
    std::fprintf(stderr, "*** shared data folder '%s' missing: CMU / MakeHuman cases skipped ***\n",
                 SharedDataDirSetting().string().c_str());
    return;
  }
  const AsfData asf = ReadAsf(*data / "cmu_asf_amc/07-walk.asf");
  const Motion motion = ReadAmc(*data / "cmu_asf_amc/07_05-walk.amc", asf);
  const Eigen::VectorXd frame = motion.Frame(motion.NumFrames() / 2);
  BodySourceOptions options;
  options.makehuman_dir = *data / "makehuman";
  Register("Cmu07_MakeHumanProxy741",
           MakeCase(BuildBody(asf.skeleton, "makehuman:proxy741", options), frame));
  Register("Cmu07_Cylinders", MakeCase(BuildBody(asf.skeleton, "cylinders", options), frame));
}

}  // namespace
}  // namespace markerless

int main(int argc, char** argv) {
  return markerless::testing::RunBenchmarks(argc, argv, markerless::RegisterAll);
}
