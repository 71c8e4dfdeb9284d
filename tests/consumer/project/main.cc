// Tracks a few frames of a synthetic walk with the installed Markerless libraries and checks the
// result: the sample humanoid's cylinder body walking, seen by a ring of 4 cameras as exact
// silhouettes, tracked by the annealed particle filter from the true first pose. Exits 0 when the
// mean joint error over the frames is below kMaxMeanErrorM, 1 otherwise.
#include <array>
#include <cstdio>
#include <exception>
#include <vector>

#include <Eigen/Core>

#include "markerless/body/body_builders.h"
#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skinning.h"
#include "markerless/body/tracking_layout.h"
#include "markerless/camera/rig.h"
#include "markerless/image/bit_mask.h"
#include "markerless/render/silhouette.h"
#include "markerless/track/observation.h"
#include "markerless/track/tracker.h"

namespace {

using namespace markerless;

constexpr int kFrames = 5;
constexpr double kMaxMeanErrorM = 0.060;

std::array<Eigen::Vector3d, kNumEvalJoints> Joints(const BodyModel& body, const EvalJointSet& eval,
                                                   const Eigen::VectorXd& frame) {
  JointTransforms transforms;
  ComputeJointTransforms(body.skeleton, frame, &transforms);
  return EvalJointPositions(eval, transforms);
}

int Run() {
  BodyModel body = MakeCylinderBody(MakeSampleHumanoid());
  body.layout = MakeTrackingLayout(body.skeleton);
  const SkinningModel model(body);
  const EvalJointSet eval = MakeEvalJointSet(body.skeleton);
  const Rig rig = MakePresetRig("ring:4", 160, 120);

  WalkMotionOptions walk;
  walk.duration_s = 0.2;
  walk.frame_rate_hz = 60.0;
  const Motion motion = MakeWalkMotion(body.skeleton, walk);

  AnnealingOptions options;
  options.particles = 50;
  options.layers = 4;
  options.threads = 2;
  options.seed = 5;
  AnnealedParticleFilter filter(body, options);
  filter.Initialise(FitStateToFrame(body.skeleton, body.layout, eval, motion.Frame(0)));

  ObservationOptions observation;
  observation.tracking_size = 80;
  SilhouetteRenderer renderer;
  SkinningScratch skin;
  BitMask mask;
  FrameObservations obs;
  obs.views.resize(rig.NumCameras());
  double mean_error = 0.0;
  for (int f = 1; f <= kFrames; ++f) {
    PoseSkin(model, motion.Frame(f), &skin);
    for (int c = 0; c < rig.NumCameras(); ++c) {
      renderer.Render(rig.cameras[c], skin.vertices, model.triangles(), &mask);
      PrepareViewObservation(rig.cameras[c], mask, observation, &obs.views[c]);
    }
    const FrameEstimate estimate = filter.Track(obs, f);
    const double error =
        MeanEvalJointError(Joints(body, eval, body.layout.FrameFromState(estimate.state)),
                           Joints(body, eval, motion.Frame(f)));
    std::printf("frame %d: mean joint error %.1f mm, %d mask pixels in view 0\n", f, 1e3 * error,
                static_cast<int>(obs.views[0].area));
    mean_error += error / kFrames;
  }
  std::printf("mean joint error over %d frames: %.1f mm (bound %.0f mm)\n", kFrames,
              1e3 * mean_error, 1e3 * kMaxMeanErrorM);
  return mean_error < kMaxMeanErrorM ? 0 : 1;
}

}  // namespace

int main() {
  try {
    return Run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
