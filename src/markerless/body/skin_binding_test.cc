#include "markerless/body/skin_binding.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "markerless/body/dof_layout.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/kinematics.h"
#include "markerless/geometry/rotation.h"
#include "markerless/util/error.h"

namespace markerless {
namespace {

// Where each generated vertex came from: joint, fraction along the bone, radius.
struct VertexOrigin {
  int joint;
  double u;
  double radius;
};

// A body whose skin is one closed-side cylinder (radius 3 cm, 9 rings x 12 sides) around every
// bone of >= 4 cm, rigidly weighted to its joint. Triangles counter-clockwise from outside.
BodyModel CylinderBody(const Skeleton& skeleton, std::vector<VertexOrigin>* origins) {
  BodyModel body;
  body.name = "cylinders";
  body.skeleton = skeleton;
  body.bind_frame = skeleton.RestFrame();
  body.layout = AllChannelsLayout(skeleton);
  JointTransforms world_from_joint;
  ComputeJointTransforms(skeleton, body.bind_frame, &world_from_joint);
  constexpr int kRings = 9, kSides = 12;
  constexpr double kRadius = 0.03;
  for (int j = 0; j < skeleton.NumJoints(); ++j) {
    const std::vector<Eigen::Vector3d> tips = skeleton.BoneTips(j);
    if (tips.size() != 1 || tips[0].norm() < 0.04) continue;
    const Eigen::Vector3d head = world_from_joint[j].translation();
    const Eigen::Vector3d tail = world_from_joint[j] * tips[0];
    const Eigen::Vector3d d = (tail - head).normalized();
    const Eigen::Vector3d e1 = d.unitOrthogonal(), e2 = d.cross(e1);
    const int first = body.skin.NumVertices();
    for (int r = 0; r < kRings; ++r) {
      const double u = r / (kRings - 1.0);
      for (int k = 0; k < kSides; ++k) {
        const double a = 2.0 * std::numbers::pi * k / kSides;
        const Eigen::Vector3d p =
            head + u * (tail - head) + kRadius * (std::cos(a) * e1 + std::sin(a) * e2);
        body.skin.vertices.push_back(p.cast<float>());
        body.skin.weights.AddVertex({{j, 1.0f}});
        origins->push_back({j, u, kRadius});
      }
    }
    for (int r = 0; r + 1 < kRings; ++r)
      for (int k = 0; k < kSides; ++k) {
        const int a = first + r * kSides + k, b = first + r * kSides + (k + 1) % kSides;
        const int c = a + kSides, dd = b + kSides;
        // (e1, e2, d) is right-handed, so (a, b, dd) turns counter-clockwise seen from outside.
        body.skin.triangles.emplace_back(a, b, dd);
        body.skin.triangles.emplace_back(a, dd, c);
      }
  }
  body.Validate();
  return body;
}

TEST(BindSkinToSkeleton, OwnSkeletonIsTheIdentity) {
  std::vector<VertexOrigin> origins;
  const BodyModel body = CylinderBody(MakeSampleHumanoid(), &origins);
  SkinBindingSummary summary;
  const BodyModel bound = BindSkinToSkeleton(body, body.skeleton, {}, &summary);
  EXPECT_NEAR(summary.girth_scale, 1.0, 1e-12);
  ASSERT_EQ(bound.skin.NumVertices(), body.skin.NumVertices());
  EXPECT_EQ(bound.skin.triangles, body.skin.triangles);
  for (int v = 0; v < body.skin.NumVertices(); ++v)
    ASSERT_LT((bound.skin.vertices[v] - body.skin.vertices[v]).norm(), 1e-6f) << v;
  // Joints without an H-Anim row (lhipjoint, rhipjoint) follow their matched ancestor (root).
  EXPECT_NE(std::find(summary.merged_source_joints.begin(), summary.merged_source_joints.end(),
                      "lhipjoint"),
            summary.merged_source_joints.end());
  const int root = bound.skeleton.JointIndex("root");
  for (int v = 0; v < body.skin.NumVertices(); ++v) {
    const std::string& name = body.skeleton.joint(origins[v].joint).name;
    const int expected = name == "lhipjoint" || name == "rhipjoint"
                             ? root
                             : bound.skeleton.JointIndex(name);
    ASSERT_EQ(bound.skin.weights.joints[bound.skin.weights.offsets[v]], expected) << name;
  }
}

TEST(BindSkinToSkeleton, ScaledSkeletonScalesTheMesh) {
  std::vector<VertexOrigin> origins;
  const BodyModel body = CylinderBody(MakeSampleHumanoid(1.75), &origins);
  const Skeleton target = MakeSampleHumanoid(1.5);
  SkinBindingSummary summary;
  const BodyModel bound = BindSkinToSkeleton(body, target, {}, &summary);
  const double s = 1.5 / 1.75;
  EXPECT_NEAR(summary.girth_scale, s, 1e-9);
  EXPECT_LT(summary.max_branch_residual_m, 1e-9);
  for (int v = 0; v < body.skin.NumVertices(); ++v)
    ASSERT_LT((bound.skin.vertices[v] - static_cast<float>(s) * body.skin.vertices[v]).norm(), 1e-6f)
        << body.skeleton.joint(origins[v].joint).name << " u " << origins[v].u;
  EXPECT_EQ(bound.bind_frame.size(), target.NumChannels());
  bound.Validate();
}

// The humanoid with its arms lowered by 45 degrees (an A-pose) at the shoulder's rest frame.
Skeleton APoseHumanoid() {
  Skeleton skeleton = MakeSampleHumanoid();
  const double angle = std::numbers::pi / 4;
  skeleton.mutable_joint(skeleton.JointIndex("lhumerus")).parent_from_joint_rest =
      AxisRotation(Axis::kZ, -angle);
  skeleton.mutable_joint(skeleton.JointIndex("rhumerus")).parent_from_joint_rest =
      AxisRotation(Axis::kZ, angle);
  return skeleton;
}

TEST(BindSkinToSkeleton, ArmsRotateRigidlyOntoAnAPose) {
  std::vector<VertexOrigin> origins;
  const BodyModel body = CylinderBody(MakeSampleHumanoid(), &origins);
  const Skeleton target = APoseHumanoid();
  SkinBindingSummary summary;
  const BodyModel bound = BindSkinToSkeleton(body, target, {}, &summary);
  EXPECT_NEAR(summary.girth_scale, 1.0, 1e-9);
  const auto joints = ComputeJointPositions(body.skeleton, body.bind_frame);
  int checked = 0;
  for (const char* side : {"l", "r"}) {
    const Eigen::Vector3d shoulder = joints[body.skeleton.JointIndex(std::string(side) + "humerus")];
    const Eigen::Matrix3d rotation = AxisRotation(Axis::kZ, side[0] == 'l' ? -std::numbers::pi / 4
                                                                          : std::numbers::pi / 4);
    for (int v = 0; v < body.skin.NumVertices(); ++v) {
      const std::string& name = body.skeleton.joint(origins[v].joint).name;
      if (name[0] != side[0] || (name.find("humerus") == std::string::npos &&
                                 name.find("radius") == std::string::npos &&
                                 name.find("wrist") == std::string::npos &&
                                 name.find("hand") == std::string::npos))
        continue;
      const Eigen::Vector3d expected =
          shoulder + rotation * (body.skin.vertices[v].cast<double>() - shoulder);
      ASSERT_LT((bound.skin.vertices[v].cast<double>() - expected).norm(), 1e-5) << name;
      ++checked;
    }
  }
  EXPECT_GT(checked, 400);
  // Everything else stays put.
  for (int v = 0; v < body.skin.NumVertices(); ++v) {
    const std::string& name = body.skeleton.joint(origins[v].joint).name;
    if (name.find("femur") != std::string::npos || name.find("tibia") != std::string::npos ||
        name.find("back") != std::string::npos) {
      ASSERT_LT((bound.skin.vertices[v] - body.skin.vertices[v]).norm(), 1e-6f) << name;
    }
  }
}

TEST(BindSkinToSkeleton, LongerBoneStretchesAlongItAndScalesGirth) {
  std::vector<VertexOrigin> origins;
  const BodyModel body = CylinderBody(MakeSampleHumanoid(), &origins);
  Skeleton target = MakeSampleHumanoid();
  const int tibia = target.JointIndex("ltibia");
  const Eigen::Vector3d femur_bone = target.joint(tibia).offset_in_parent;  // hip -> knee
  target.mutable_joint(tibia).offset_in_parent = 1.2 * femur_bone;
  SkinBindingSummary summary;
  const BodyModel bound = BindSkinToSkeleton(body, target, {}, &summary);
  const double g = summary.girth_scale;
  EXPECT_GT(g, 1.0);
  EXPECT_LT(g, 1.03);
  const auto source_joints = ComputeJointPositions(body.skeleton, body.bind_frame);
  const auto target_joints = ComputeJointPositions(target, target.RestFrame());
  const int femur = target.JointIndex("lfemur");
  int checked = 0;
  for (int v = 0; v < body.skin.NumVertices(); ++v) {
    if (origins[v].joint != femur && origins[v].joint != tibia) continue;
    const int j = origins[v].joint;
    const int tip = j == femur ? tibia : target.JointIndex("lfoot");
    // Fraction along and distance from the bone, in source and bound meshes.
    auto measure = [&](const std::vector<Eigen::Vector3d>& joints, const Eigen::Vector3f& p) {
      const Eigen::Vector3d a = joints[j], b = joints[tip];
      const double u = (p.cast<double>() - a).dot(b - a) / (b - a).squaredNorm();
      const double r = (p.cast<double>() - (a + u * (b - a))).norm();
      return std::pair<double, double>(u, r);
    };
    const auto [u0, r0] = measure(source_joints, body.skin.vertices[v]);
    const auto [u1, r1] = measure(target_joints, bound.skin.vertices[v]);
    ASSERT_NEAR(u1, u0, 1e-5);
    ASSERT_NEAR(r1, g * r0, 1e-5);
    ++checked;
  }
  EXPECT_EQ(checked, 2 * 9 * 12);
}

TEST(BindSkinToSkeleton, RejectsUnknownNamingAndBadOptions) {
  std::vector<VertexOrigin> origins;
  const BodyModel body = CylinderBody(MakeSampleHumanoid(), &origins);
  Skeleton unnamed;
  Joint a;
  a.name = "a";
  a.channels = {DofType::kRx};
  unnamed.AddJoint(a);
  EXPECT_THROW(BindSkinToSkeleton(body, unnamed), InvalidInputError);
  SkinBindingOptions options;
  options.girth_scale = -1.0;
  EXPECT_FALSE(options.Check().empty());
  EXPECT_THROW(BindSkinToSkeleton(body, body.skeleton, options), InvalidInputError);
  options = {};
  options.min_bone_length_m = std::nan("");
  EXPECT_THROW(BindSkinToSkeleton(body, body.skeleton, options), InvalidInputError);
  // A NaN smoothing radius used to pass Check() and run std::lround(NaN) iterations.
  options = {};
  options.smoothing_radius_m = std::nan("");
  EXPECT_FALSE(options.Check().empty());
  EXPECT_THROW(BindSkinToSkeleton(body, body.skeleton, options), InvalidInputError);
  options.smoothing_radius_m = -0.01;
  EXPECT_FALSE(options.Check().empty());
}

// (radius / h)^2 beyond the range of long made std::lround overflow, and the iteration count
// came out as 0 (no smoothing) instead of the cap of 2000.
TEST(BindSkinToSkeleton, HugeSmoothingRadiusRunsTheCappedIterations) {
  std::vector<VertexOrigin> origins;
  const BodyModel body = CylinderBody(MakeSampleHumanoid(), &origins);
  SkinBindingOptions options;
  options.smoothing_radius_m = 1e12;
  SkinBindingSummary summary;
  const BodyModel bound = BindSkinToSkeleton(body, body.skeleton, options, &summary);
  EXPECT_EQ(summary.smoothing_iterations, 2000);
  // Each cylinder is rigid to one joint, so smoothing changes nothing.
  for (int v = 0; v < body.skin.NumVertices(); ++v)
    ASSERT_LT((bound.skin.vertices[v] - body.skin.vertices[v]).norm(), 1e-6f) << v;
}

// unweighted_target_joints used to be computed before max_influences pruning, so a target joint
// whose every influence was pruned away went unreported.
TEST(BindSkinToSkeleton, ReportsTargetJointsThatPruningLeftUnweighted) {
  std::vector<VertexOrigin> origins;
  BodyModel body = CylinderBody(MakeSampleHumanoid(), &origins);
  // A branch joint (three children at one point): no cylinder of its own, and no unmatched
  // descendant whose weight would merge into it.
  const int thorax = body.skeleton.JointIndex("thorax");
  SkinWeights weights;
  for (int v = 0; v < body.skin.NumVertices(); ++v) {
    const int joint = body.skin.weights.joints[body.skin.weights.offsets[v]];
    ASSERT_NE(joint, thorax);
    weights.AddVertex({{joint, 0.8f}, {thorax, 0.2f}});
  }
  body.skin.weights = weights;
  SkinBindingOptions options;
  options.max_influences = 1;
  SkinBindingSummary summary;
  const BodyModel bound = BindSkinToSkeleton(body, body.skeleton, options, &summary);
  for (int v = 0; v < bound.skin.NumVertices(); ++v)
    ASSERT_EQ(bound.skin.weights.offsets[v + 1] - bound.skin.weights.offsets[v], 1) << v;
  EXPECT_EQ(
      std::count(bound.skin.weights.joints.begin(), bound.skin.weights.joints.end(), thorax), 0);
  EXPECT_NE(std::find(summary.unweighted_target_joints.begin(),
                      summary.unweighted_target_joints.end(), "thorax"),
            summary.unweighted_target_joints.end());
}

TEST(AssignWeightsByDistance, CylindersGoToTheirBones) {
  std::vector<VertexOrigin> origins;
  BodyModel body = CylinderBody(MakeSampleHumanoid(), &origins);
  const SkinWeights original = body.skin.weights;
  body.skin.weights = {};
  AssignWeightsByDistance(body.skeleton, body.bind_frame, &body.skin);
  ASSERT_EQ(body.skin.weights.NumVertices(), body.skin.NumVertices());
  int mid = 0;
  for (int v = 0; v < body.skin.NumVertices(); ++v) {
    const int begin = body.skin.weights.offsets[v], end = body.skin.weights.offsets[v + 1];
    ASSERT_GE(end - begin, 1);
    ASSERT_LE(end - begin, 4);
    double sum = 0.0;
    int best = begin;
    for (int k = begin; k < end; ++k) {
      sum += body.skin.weights.weights[k];
      if (body.skin.weights.weights[k] > body.skin.weights.weights[best]) best = k;
    }
    ASSERT_NEAR(sum, 1.0, 1e-5);
    // Mid-bone vertices of the long bones (short ones' cylinders overlap their neighbours').
    const double length = body.skeleton.BoneTips(origins[v].joint)[0].norm();
    if (length > 0.15 && origins[v].u > 0.25 && origins[v].u < 0.75) {
      ++mid;
      ASSERT_EQ(body.skin.weights.joints[best], origins[v].joint)
          << body.skeleton.joint(origins[v].joint).name << " u " << origins[v].u;
    }
  }
  EXPECT_GT(mid, 300);
  body.Validate();
}

TEST(AssignWeightsByDistance, NormalsHideBonesInFrontOfTheSurface) {
  // Bone a runs along X from the origin to b's origin (0.2, 0, 0); bone b runs up along Y from
  // there. A surface patch at (0.12, 0.09, 0) facing +X (towards b) is nearer to b's bone but b
  // lies in front of it, so with normals it belongs to a.
  Skeleton skeleton;
  Joint a;
  a.name = "a";
  a.channels = {DofType::kRx};
  skeleton.AddJoint(a);
  Joint b;
  b.name = "b";
  b.parent = 0;
  b.offset_in_parent = {0.2, 0.0, 0.0};
  b.end_site = Eigen::Vector3d(0.0, 1.0, 0.0);
  skeleton.AddJoint(b);
  SkinMesh skin;
  const Eigen::Vector3f p(0.12f, 0.09f, 0.0f);
  skin.vertices = {p, p + Eigen::Vector3f(0, 0.01f, 0), p + Eigen::Vector3f(0, 0, 0.01f)};
  skin.triangles = {Eigen::Vector3i(0, 1, 2)};  // normal +X
  // Distances of p: to a's segment (0,0,0)-(0.2,0,0): 0.09; to b's (0.2,0,0)-(0.2,1,0): 0.08.
  DistanceWeightOptions options;
  options.max_influences = 1;
  options.use_normals = false;
  AssignWeightsByDistance(skeleton, skeleton.RestFrame(), &skin, options);
  EXPECT_EQ(skin.weights.joints[skin.weights.offsets[0]], 1);  // nearest: b
  options.use_normals = true;
  AssignWeightsByDistance(skeleton, skeleton.RestFrame(), &skin, options);
  EXPECT_EQ(skin.weights.joints[skin.weights.offsets[0]], 0);  // b is in front of the patch
  // Soft weights: both bones within the cutoff, nearer one heavier.
  options = {};
  options.use_normals = false;
  AssignWeightsByDistance(skeleton, skeleton.RestFrame(), &skin, options);
  ASSERT_EQ(skin.weights.offsets[1] - skin.weights.offsets[0], 2);
  EXPECT_GT(skin.weights.weights[1], skin.weights.weights[0]);  // b (joint 1) > a
  EXPECT_NEAR(skin.weights.weights[0] / skin.weights.weights[1], std::exp(-std::pow(0.01 / 0.03, 2)),
              1e-4);
  options.falloff_m = 0.0;
  EXPECT_THROW(AssignWeightsByDistance(skeleton, skeleton.RestFrame(), &skin, options),
               InvalidInputError);
}

}  // namespace
}  // namespace markerless
