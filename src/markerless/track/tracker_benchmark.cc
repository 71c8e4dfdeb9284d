// Tracking speed and accuracy of the annealed particle filter: one benchmark iteration = one
// tracked frame of a synthetic 60 Hz walk (MakeWalkMotion on MakeSampleHumanoid), 4 views
// ("ring:4") at 160x120, N = 200, M = 10, 2 threads, observations rendered from the tracker's
// own body at the true poses and prepared before timing. Target: >= 10 frames/s.
// Counters: fps (frames per second, wall), fps_2_free_cores (2 x frames per process CPU second:
// the rate on an otherwise idle 2-core machine when other jobs load this one), evals_per_s
// (likelihood evaluations per second), the share of frame time per stage (sample_share: temporal
// model + perturbation, energy_share: particle energies, weight_share: lambda solve + weights +
// resampling, estimate_share: weighted mean and its energy), the split of one energy evaluation
// (measured separately, one thread: energy_skin_share, energy_render_share, energy_compare_share)
// and mean_error_mm (15 joints). Bodies: the cylinder body always; the 741- and 1,605-vertex
// MakeHuman proxies bound to the same skeleton when the shared data folder is there
// ($MARKERLESS_DATA, else the build's default).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <ctime>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "markerless/body/body_builders.h"
#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skinning.h"
#include "markerless/body/tracking_layout.h"
#include "markerless/camera/rig.h"
#include "markerless/io/body_source.h"
#include "markerless/render/silhouette.h"
#include "markerless/track/tracker.h"
#include "markerless/util/benchmark_main.h"
#include "markerless/util/data_path.h"
#include "markerless/util/random.h"
#include "markerless/util/timer.h"

namespace markerless {
namespace {

constexpr int kFrames = 60;

// CPU time of the whole process (all threads) [s].
double ProcessCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}  // tracked frames per benchmark run (1 s of walking)

struct Sequence {
  std::shared_ptr<const BodyModel> body;
  Motion motion;
  std::vector<FrameObservations> observations;  // frames 0..kFrames
};

std::shared_ptr<Sequence> MakeSequence(std::shared_ptr<const BodyModel> body) {
  auto sequence = std::make_shared<Sequence>();
  sequence->body = body;
  WalkMotionOptions walk;
  walk.duration_s = (kFrames + 2) / 60.0;
  walk.frame_rate_hz = 60.0;
  sequence->motion = MakeWalkMotion(body->skeleton, walk);
  const Rig rig = MakePresetRig("ring:4", 160, 120);
  const SkinningModel model(*body);
  SkinningScratch skin(model);
  SilhouetteRenderer renderer;
  BitMask mask;
  for (int f = 0; f <= kFrames; ++f) {
    FrameObservations obs;
    obs.views.resize(rig.NumCameras());
    PoseSkin(model, sequence->motion.Frame(f), &skin);
    for (int c = 0; c < rig.NumCameras(); ++c) {
      renderer.Render(rig.cameras[c], skin.vertices, model.triangles(), &mask);
      PrepareViewObservation(rig.cameras[c], mask, ObservationOptions{}, &obs.views[c]);
    }
    sequence->observations.push_back(std::move(obs));
  }
  return sequence;
}

// Mean 15-joint error [m] of a state against a full frame.
double JointError(const BodyModel& body, const EvalJointSet& eval, const Eigen::VectorXd& state,
                  const Eigen::VectorXd& frame) {
  JointTransforms a, b;
  ComputeJointTransforms(body.skeleton, body.layout.FrameFromState(state), &a);
  ComputeJointTransforms(body.skeleton, frame, &b);
  return MeanEvalJointError(EvalJointPositions(eval, a), EvalJointPositions(eval, b));
}

// Split of one energy evaluation into skinning, rendering and comparison, over 200 poses near
// the truth of frame 1 (one thread).
void EnergySplit(const AnnealedParticleFilter& filter, const Sequence& sequence,
                 benchmark::State& state) {
  const SilhouetteEnergy& energy = filter.energy();
  EnergyScratch scratch(energy.model());
  const FrameObservations& obs = sequence.observations[1];
  const Eigen::VectorXd sigma = filter.options().initial_stddev;
  const Eigen::VectorXd truth = filter.layout().SelectState(sequence.motion.Frame(1));
  RandomStream random(5);
  double skin = 0.0, render = 0.0, compare = 0.0;
  for (int i = 0; i < 200; ++i) {
    Eigen::VectorXd x = truth;
    for (int d = 0; d < x.size(); ++d) x[d] += sigma[d] * random.Normal();
    for (int d = 0; d < x.size(); ++d) {
      const ChannelLimits& limits = filter.layout().dofs[d].limits;
      x[d] = std::clamp(x[d], limits.lower, limits.upper);
    }
    const Eigen::VectorXd frame = filter.layout().FrameFromState(x);
    Timer timer;
    energy.PoseBody(frame, &scratch);
    skin += timer.ElapsedSeconds();
    for (const ViewObservation& view : obs.views) {
      timer.Restart();
      energy.RenderPosed(view, &scratch);
      render += timer.ElapsedSeconds();
      timer.Restart();
      double s = 0.0, c = 0.0;
      energy.CompareView(view, &scratch, &s, &c);
      compare += timer.ElapsedSeconds();
      benchmark::DoNotOptimize(s + c);
    }
  }
  const double total = skin + render + compare;
  state.counters["energy_us_1thread"] = 1e6 * total / 200;
  state.counters["energy_skin_share"] = skin / total;
  state.counters["energy_render_share"] = render / total;
  state.counters["energy_compare_share"] = compare / total;
}

void RunTracker(benchmark::State& state, std::shared_ptr<Sequence> sequence, bool hierarchical,
                bool incremental) {
  const BodyModel& body = *sequence->body;
  AnnealingOptions options;
  options.particles = 200;
  options.layers = 10;
  options.threads = 2;
  options.seed = 1;
  options.hierarchical = hierarchical;
  options.incremental = incremental;
  AnnealedParticleFilter filter(body, options);
  const EvalJointSet eval = MakeEvalJointSet(body.skeleton);
  filter.Initialise(FitStateToFrame(body.skeleton, body.layout, eval, sequence->motion.Frame(0)));
  int frame = 0;
  double seconds = 0, sample = 0, energy = 0, weight = 0, estimate = 0, error = 0, max_error = 0;
  std::int64_t evaluations = 0;
  const double cpu_start = ProcessCpuSeconds();
  for (auto _ : state) {
    ++frame;
    const FrameEstimate e = filter.Track(sequence->observations[frame], frame);
    seconds += e.seconds;
    sample += e.sample_seconds;
    energy += e.energy_seconds;
    weight += e.weight_seconds;
    estimate += e.estimate_seconds;
    evaluations += e.evaluations;
    const double err = JointError(body, eval, e.state, sequence->motion.Frame(frame));
    error += err;
    max_error = std::max(max_error, err);
  }
  const double cpu = ProcessCpuSeconds() - cpu_start;
  state.counters["fps"] = frame / seconds;
  // On a machine shared with other jobs: the rate if the process had its 2 cores to itself
  // (frames per CPU second times 2; includes the serial error computation, so pessimistic).
  state.counters["fps_2_free_cores"] = 2.0 * frame / cpu;
  state.counters["evals_per_s"] = evaluations / seconds;
  state.counters["sample_share"] = sample / seconds;
  state.counters["energy_share"] = energy / seconds;
  state.counters["weight_share"] = weight / seconds;
  state.counters["estimate_share"] = estimate / seconds;
  state.counters["mean_error_mm"] = 1e3 * error / frame;
  state.counters["max_error_mm"] = 1e3 * max_error;
  state.counters["vertices"] = body.skin.NumVertices();
  EnergySplit(filter, *sequence, state);
}

void Register(const std::string& name, std::shared_ptr<const BodyModel> body) {
  const std::shared_ptr<Sequence> sequence = MakeSequence(body);
  // hierarchical: the default (incremental limb layers); hierarchical_full: every layer renders
  // the whole body (the same result, for comparison); flat: the paper's schedule.
  for (const auto& [schedule, hierarchical, incremental] :
       {std::tuple{"flat", false, true}, std::tuple{"hierarchical", true, true},
        std::tuple{"hierarchical_full", true, false}})
    benchmark::RegisterBenchmark(("Track/" + name + "/" + schedule).c_str(), RunTracker, sequence,
                                 hierarchical, incremental)
        ->Iterations(kFrames)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
}

void RegisterAll() {
  const Skeleton skeleton = MakeSampleHumanoid();
  auto cylinders = std::make_shared<BodyModel>(MakeCylinderBody(skeleton));
  cylinders->layout = MakeTrackingLayout(skeleton);
  Register("Cylinders", cylinders);

  const std::optional<std::filesystem::path> data = SharedDataDir();
  if (!data) {
    std::fprintf(stderr, "*** shared data folder '%s' missing: MakeHuman proxy741 case skipped ***\n",
                 SharedDataDirSetting().string().c_str());
    return;
  }
  BodySourceOptions source;
  source.makehuman_dir = *data / "makehuman";
  Register("MakeHumanProxy741",
           std::make_shared<BodyModel>(BuildBody(skeleton, "makehuman:proxy741", source)));
  Register("MakeHumanFemale1605",
           std::make_shared<BodyModel>(BuildBody(skeleton, "makehuman:female1605", source)));
}

}  // namespace
}  // namespace markerless

int main(int argc, char** argv) {
  return markerless::testing::RunBenchmarks(argc, argv, markerless::RegisterAll);
}
