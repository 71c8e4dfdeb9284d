#include "markerless/track/body_fit.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "markerless/body/body_builders.h"
#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skinning.h"
#include "markerless/body/tracking_layout.h"
#include "markerless/camera/rig.h"
#include "markerless/render/silhouette.h"
#include "markerless/util/error.h"

namespace markerless {
namespace {

int Index(BodySegment s) { return static_cast<int>(s); }

// An actor of other proportions than the template (taller, longer thighs, shorter upper arms,
// broader shoulders), walking in a 4-camera ring at 320x240; the fit starts from the template.
TEST(FitBody, RecoversTheActorsProportionsFromTheSilhouettes) {
  BodyModel template_body = MakeCylinderBody(MakeSampleHumanoid());
  template_body.layout = MakeTrackingLayout(template_body.skeleton);
  BodyProportions truth;
  truth.overall = 1.06;
  truth.segment[Index(BodySegment::kThigh)] = 1.08;
  truth.segment[Index(BodySegment::kUpperArm)] = 0.92;
  truth.segment[Index(BodySegment::kShoulderWidth)] = 1.10;
  const BodyModel actor = ScaleBody(template_body, truth);
  WalkMotionOptions walk;
  walk.duration_s = 0.5;
  walk.frame_rate_hz = 60.0;
  const Motion motion = MakeWalkMotion(actor.skeleton, walk);
  const Rig rig = MakePresetRig("ring:4", 320, 240);
  const SkinningModel model(actor);
  SilhouetteRenderer renderer{SilhouetteRenderOptions{}};
  const FrameObserver observe = [&](int frame, FrameObservations* obs) {
    SkinningScratch skin;
    BitMask mask;
    obs->views.resize(rig.NumCameras());
    PoseSkin(model, motion.Frame(frame), &skin);
    for (int c = 0; c < rig.NumCameras(); ++c) {
      renderer.Render(rig.cameras[c], skin.vertices, model.triangles(), &mask);
      PrepareViewObservation(rig.cameras[c], mask, ObservationOptions{}, &obs->views[c]);
    }
  };
  AnnealingOptions annealing;
  annealing.particles = 60;
  annealing.layers = 6;
  annealing.threads = 2;
  annealing.seed = 3;
  annealing.initial_stddev = DefaultInitialStddev(template_body.layout);
  BodyFitOptions options;
  options.frames = 3;
  options.span_frames = 20;
  options.steps = {0.08, 0.04, 0.02};
  options.sweeps = 2;
  options.start.headings = 4;
  options.start.limb_rounds = 1;
  options.start.anneal_passes = 1;
  const BodyFitReport report = FitBody(template_body, observe, 0, 29, Eigen::Vector3d::UnitY(),
                                       annealing, EnergyOptions{}, options);
  // The energy floor: the actor's own body at the true poses of the fit frames.
  double truth_energy = 0;
  {
    AnnealedParticleFilter actor_filter(actor, annealing);
    const EvalJointSet eval = MakeEvalJointSet(actor.skeleton);
    for (const int frame : report.frames) {
      FrameObservations obs;
      observe(frame, &obs);
      truth_energy += actor_filter.Evaluate(
                          obs, FitStateToFrame(actor.skeleton, actor.layout, eval, motion.Frame(frame))) /
                      report.frames.size();
    }
  }
  std::printf("F at the truth: %.4f\n", truth_energy);
  {
    const EvalJointSet fitted_eval = MakeEvalJointSet(report.body.skeleton);
    const EvalJointSet actor_eval = MakeEvalJointSet(actor.skeleton);
    for (size_t k = 0; k < report.frames.size(); ++k) {
      JointTransforms a, b;
      ComputeJointTransforms(report.body.skeleton, report.body.layout.FrameFromState(report.poses[k]), &a);
      ComputeJointTransforms(actor.skeleton, motion.Frame(report.frames[k]), &b);
      std::printf("frame %d: pose error %.1f mm\n", report.frames[k],
                  1e3 * MeanEvalJointError(EvalJointPositions(fitted_eval, a), EvalJointPositions(actor_eval, b)));
    }
  }
  const SkeletonMeasurements want = MeasureSkeleton(actor.skeleton);
  const SkeletonMeasurements got = MeasureSkeleton(report.body.skeleton);
  const SkeletonMeasurements before = MeasureSkeleton(template_body.skeleton);
  std::printf("stature %.3f m (actor %.3f, template %.3f); F %.4f -> %.4f, %d bodies, %d evaluations, %.1f s\n",
              got.stature_m, want.stature_m, before.stature_m, report.template_energy,
              report.energy, report.bodies_tried, report.evaluations, report.seconds);
  for (int s = 0; s < kNumBodySegments; ++s)
    std::printf("  %-14s %.3f m (actor %.3f, template %.3f)\n",
                BodySegmentName(static_cast<BodySegment>(s)), got.length_m[s], want.length_m[s],
                before.length_m[s]);
  EXPECT_NEAR(got.stature_m / want.stature_m, 1.0, 0.02);
  // The silhouettes are explained as well as by the truth (the floor of E: the contour term).
  EXPECT_LT(report.energy, report.template_energy);
  EXPECT_LT(report.energy, 1.1 * truth_energy);
  ASSERT_EQ(report.frames.size(), 3u);
  EXPECT_EQ(report.frames.front(), 0);
  EXPECT_EQ(report.frames.back(), 20);
  ASSERT_EQ(report.poses.size(), 3u);
  // The long segments within 5 %, every segment within 10 % (the template was 8-14 % off on
  // the segments the actor changed).
  for (int s = 0; s < kNumBodySegments; ++s) {
    const BodySegment segment = static_cast<BodySegment>(s);
    const bool long_segment = segment == BodySegment::kTorso || segment == BodySegment::kThigh ||
                              segment == BodySegment::kShin || segment == BodySegment::kShoulderWidth;
    EXPECT_NEAR(got.length_m[s] / want.length_m[s], 1.0, long_segment ? 0.05 : 0.10)
        << BodySegmentName(segment);
  }
  // The body is the template scaled by the factors reported.
  EXPECT_EQ(MeasureSkeleton(ScaleBody(template_body, report.proportions, report.girth).skeleton).stature_m,
            got.stature_m);
}

TEST(FitBody, RejectsBadOptions) {
  BodyFitOptions options;
  options.frames = 0;
  std::string why;
  EXPECT_FALSE(options.Check(&why));
  EXPECT_NE(why.find("fit frames"), std::string::npos) << why;
  options = BodyFitOptions{};
  options.steps = {0.7};
  EXPECT_FALSE(options.Check(&why));
  options = BodyFitOptions{};
  options.min_factor = 1.2;
  EXPECT_FALSE(options.Check(&why));
}

}  // namespace
}  // namespace markerless
