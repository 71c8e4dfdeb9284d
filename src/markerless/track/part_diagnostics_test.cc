#include "markerless/track/part_diagnostics.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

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

// The cylinder body on the sample humanoid seen by a 4-camera ring at 160x120; observations
// rendered from the body itself.
struct Scene {
  Scene() : body(MakeBody()), model(body) { rig = MakePresetRig("ring:4", 160, 120); }
  static BodyModel MakeBody() {
    BodyModel body = MakeCylinderBody(MakeSampleHumanoid());
    body.layout = MakeTrackingLayout(body.skeleton);
    return body;
  }
  FrameObservations Observe(const Eigen::VectorXd& frame) {
    FrameObservations obs;
    obs.views.resize(rig.NumCameras());
    PoseSkin(model, frame, &skin);
    for (int c = 0; c < rig.NumCameras(); ++c) {
      renderer.Render(rig.cameras[c], skin.vertices, model.triangles(), &mask);
      PrepareViewObservation(rig.cameras[c], mask, ObservationOptions{}, &obs.views[c]);
      obs.views[c].camera_name = rig.cameras[c].name;
    }
    return obs;
  }
  // The frame with one channel of a canonical joint changed by `delta`.
  Eigen::VectorXd Moved(const Eigen::VectorXd& frame, const char* joint, int channel,
                        double delta) const {
    Eigen::VectorXd moved = frame;
    const std::optional<int> j = FindJointByCanonicalName(body.skeleton, joint);
    EXPECT_TRUE(j.has_value()) << joint;
    moved[body.skeleton.ChannelOffset(*j) + channel] += delta;
    return moved;
  }

  BodyModel body;
  SkinningModel model;
  Rig rig;
  SilhouetteRenderer renderer;
  SkinningScratch skin;
  BitMask mask;
};

Eigen::VectorXd WalkFrame(const Scene& scene, int frame) {
  WalkMotionOptions options;
  options.duration_s = 1.0;
  options.frame_rate_hz = 60.0;
  return MakeWalkMotion(scene.body.skeleton, options).Frame(frame);
}

TEST(BodyPartitionTest, SplitsJointsDofsAndTriangles) {
  Scene scene;
  const BodyPartition partition =
      MakeBodyPartition(scene.model, scene.body.layout, scene.model.triangles());
  for (int p = 0; p < kNumTrackedParts; ++p) {
    EXPECT_TRUE(partition.found[p]) << TrackedPartName(static_cast<TrackedPart>(p));
    EXPECT_GT(partition.triangles[p].size(), 20u) << TrackedPartName(static_cast<TrackedPart>(p));
  }
  std::size_t total = 0;
  for (const auto& triangles : partition.triangles) total += triangles.size();
  EXPECT_EQ(total, scene.model.triangles().size());
  const Skeleton& skeleton = scene.body.skeleton;
  const auto part_of = [&](const char* name) {
    return partition.joint_part[*FindJointByCanonicalName(skeleton, name)];
  };
  EXPECT_EQ(part_of("l_knee"), static_cast<int>(TrackedPart::kLeftLeg));
  EXPECT_EQ(part_of("r_ankle"), static_cast<int>(TrackedPart::kRightLeg));
  EXPECT_EQ(part_of("l_elbow"), static_cast<int>(TrackedPart::kLeftArm));
  EXPECT_EQ(part_of("r_wrist"), static_cast<int>(TrackedPart::kRightArm));
  EXPECT_EQ(part_of("skullbase"), static_cast<int>(TrackedPart::kTorso));
  EXPECT_EQ(partition.joint_part[0], static_cast<int>(TrackedPart::kTorso));
  for (int d = 0; d < scene.body.layout.Size(); ++d)
    EXPECT_EQ(partition.dof_part[d], partition.joint_part[scene.body.layout.dofs[d].joint]);
}

TEST(PartDiagnoserTest, TruePoseHasNoSuspect) {
  Scene scene;
  PartDiagnoser diagnoser(scene.model,
                          MakeBodyPartition(scene.model, scene.body.layout, scene.model.triangles()),
                          scene.model.triangles());
  for (const int f : {0, 17, 40}) {
    const Eigen::VectorXd frame = WalkFrame(scene, f);
    const PartDiagnostics d = diagnoser.Diagnose(scene.Observe(frame), frame);
    EXPECT_FALSE(d.AnySuspect()) << "frame " << f << ": " << d.FlagsString();
    EXPECT_EQ(d.FlagsString(), "");
    EXPECT_LT(d.unexplained, 1e-9);
    for (int p = 0; p < kNumTrackedParts; ++p) EXPECT_LT(d.off_silhouette[p], 1e-9);
  }
}

TEST(PartDiagnoserTest, NamesTheWrongLimb) {
  Scene scene;
  PartDiagnoser diagnoser(scene.model,
                          MakeBodyPartition(scene.model, scene.body.layout, scene.model.triangles()),
                          scene.model.triangles());
  const Eigen::VectorXd truth = WalkFrame(scene, 10);
  const FrameObservations obs = scene.Observe(truth);
  struct Case {
    const char* joint;  // the limb's root joint
    const char* end;    // its end joint
    TrackedPart part;
  };
  const Skeleton& skeleton = scene.body.skeleton;
  for (const Case& c : {Case{"l_shoulder", "l_wrist", TrackedPart::kLeftArm},
                        Case{"r_shoulder", "r_wrist", TrackedPart::kRightArm},
                        Case{"l_hip", "l_ankle", TrackedPart::kLeftLeg},
                        Case{"r_hip", "r_ankle", TrackedPart::kRightLeg}}) {
    // The limb swung 70 degrees about the root channel that moves its end the most.
    const int end = *FindJointByCanonicalName(skeleton, c.end);
    JointTransforms transforms;
    ComputeJointTransforms(skeleton, truth, &transforms);
    const Eigen::Vector3d end_true = transforms[end].translation();
    Eigen::VectorXd wrong;
    double moved = 0;
    for (int channel = 0; channel < 3; ++channel)
      for (const double delta : {-1.2, 1.2}) {
        const Eigen::VectorXd candidate = scene.Moved(truth, c.joint, channel, delta);
        ComputeJointTransforms(skeleton, candidate, &transforms);
        const double distance = (transforms[end].translation() - end_true).norm();
        if (distance > moved) {
          moved = distance;
          wrong = candidate;
        }
      }
    ASSERT_GT(moved, 0.3) << c.joint;
    const PartDiagnostics d = diagnoser.Diagnose(obs, wrong);
    EXPECT_TRUE(d.suspect[static_cast<int>(c.part)])
        << c.joint << ": off " << d.off_silhouette[static_cast<int>(c.part)];
    for (int p = 0; p < kNumTrackedParts; ++p)
      if (p != static_cast<int>(c.part)) {
        EXPECT_FALSE(d.suspect[p]) << c.joint << ": " << TrackedPartName(static_cast<TrackedPart>(p));
      }
  }
}

TEST(PartDiagnoserTest, UnexplainedForegroundWhenALegIsHidden) {
  Scene scene;
  PartDiagnoser diagnoser(scene.model,
                          MakeBodyPartition(scene.model, scene.body.layout, scene.model.triangles()),
                          scene.model.triangles());
  // The person kicks a leg forward; the model's leg stays down, inside the other leg's outline:
  // the kicked leg's foreground is left unexplained.
  const Eigen::VectorXd standing = WalkFrame(scene, 0);
  const Eigen::VectorXd kick = scene.Moved(standing, "l_hip", 0, -1.5);
  const PartDiagnostics kicked = diagnoser.Diagnose(scene.Observe(kick), standing);
  EXPECT_TRUE(kicked.missing_part) << kicked.unexplained;
  EXPECT_NE(kicked.FlagsString().find("missing"), std::string::npos);
}

TEST(PartDiagnoserTest, RejectsBadOptions) {
  Scene scene;
  const BodyPartition partition =
      MakeBodyPartition(scene.model, scene.body.layout, scene.model.triangles());
  PartDiagnosticsOptions options;
  options.off_threshold = 0;
  EXPECT_THROW(PartDiagnoser(scene.model, partition, scene.model.triangles(), options),
               InvalidInputError);
  options = {};
  options.min_part_pixels = 0;
  EXPECT_THROW(PartDiagnoser(scene.model, partition, scene.model.triangles(), options),
               InvalidInputError);
}

}  // namespace
}  // namespace markerless
