#include "markerless/body/body_builders.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <utility>

#include "markerless/body/humanoid.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skinning.h"
#include "markerless/util/error.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

// Counts of each directed edge (a -> b) of the triangles.
std::map<std::pair<int, int>, int> DirectedEdges(const SkinMesh& mesh) {
  std::map<std::pair<int, int>, int> edges;
  for (const Eigen::Vector3i& t : mesh.triangles)
    for (int e = 0; e < 3; ++e) ++edges[{t[e], t[(e + 1) % 3]}];
  return edges;
}

// Closed and consistently oriented: every directed edge once, and its reverse once, so every
// undirected edge is shared by exactly two triangles that traverse it in opposite directions.
void ExpectClosedOriented(const SkinMesh& mesh) {
  const auto edges = DirectedEdges(mesh);
  int bad = 0;
  for (const auto& [edge, count] : edges) {
    const auto reverse = edges.find({edge.second, edge.first});
    if (count != 1 || reverse == edges.end() || reverse->second != 1) ++bad;
  }
  EXPECT_EQ(bad, 0) << "of " << edges.size() << " directed edges";
  for (const Eigen::Vector3i& t : mesh.triangles)
    ASSERT_TRUE(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
}

// Volume by the divergence theorem, sum over triangles of a . (b x c) / 6 (> 0 when outward).
double SignedVolume(const std::vector<Eigen::Vector3f>& vertices,
                    const std::vector<Eigen::Vector3i>& triangles) {
  double volume = 0.0;
  for (const Eigen::Vector3i& t : triangles)
    volume += vertices[t[0]].cast<double>().dot(
                  vertices[t[1]].cast<double>().cross(vertices[t[2]].cast<double>())) / 6.0;
  return volume;
}

// Generalised winding number of a closed mesh at p (1 inside, 0 outside): the sum of the solid
// angles of the triangles over 4 pi (Van Oosterom-Strackee formula).
double WindingNumber(const SkinMesh& mesh, const Eigen::Vector3d& p) {
  double total = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>() - p;
    const Eigen::Vector3d b = mesh.vertices[t[1]].cast<double>() - p;
    const Eigen::Vector3d c = mesh.vertices[t[2]].cast<double>() - p;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    const double numerator = a.dot(b.cross(c));
    const double denominator = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    total += 2.0 * std::atan2(numerator, denominator);
  }
  return total / (4.0 * std::numbers::pi);
}

void ExpectWeightsNormalised(const SkinWeights& weights, int max_influences) {
  for (int v = 0; v < weights.NumVertices(); ++v) {
    double sum = 0.0;
    for (int k = weights.offsets[v]; k < weights.offsets[v + 1]; ++k) {
      ASSERT_GT(weights.weights[k], 0.0f);
      sum += weights.weights[k];
    }
    ASSERT_NEAR(sum, 1.0, 1e-5) << "vertex " << v;
    ASSERT_LE(weights.offsets[v + 1] - weights.offsets[v], max_influences);
  }
}

double DistanceToSegment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                         const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

// A skeleton of no known naming: a branching chain with a zero-length bone and unknown names.
Skeleton MakeOddSkeleton() {
  Skeleton skeleton;
  auto add = [&](const char* name, int parent, Eigen::Vector3d offset) {
    Joint joint;
    joint.name = name;
    joint.parent = parent;
    joint.offset_in_parent = offset;
    joint.channels = {DofType::kRx, DofType::kRy, DofType::kRz};
    joint.limits.assign(3, {-1.0, 1.0});
    return skeleton.AddJoint(joint);
  };
  const int base = add("base", -1, {0, 0, 0});
  const int pivot = add("pivot", base, {0, 0, 0});  // zero-length bone base -> pivot
  const int a = add("segment_a", pivot, {0, 0.3, 0});
  const int b = add("segment_b", pivot, {0.25, 0.1, 0});
  skeleton.mutable_joint(a).end_site = Eigen::Vector3d(0, 0.25, 0);
  skeleton.mutable_joint(b).end_site = Eigen::Vector3d(0.2, 0, 0.05);
  return skeleton;
}

TEST(BodyParts, SampleHumanoidJointsGetTheirParts) {
  const Skeleton skeleton = MakeSampleHumanoid();
  const std::map<std::string, BodyPart> expected = {
      {"root", BodyPart::kPelvis},      {"lhipjoint", BodyPart::kPelvis},
      {"lfemur", BodyPart::kThigh},     {"rtibia", BodyPart::kShank},
      {"lfoot", BodyPart::kFoot},       {"rtoes", BodyPart::kToes},
      {"lowerback", BodyPart::kTorso},  {"thorax", BodyPart::kChest},
      {"lowerneck", BodyPart::kNeck},   {"head", BodyPart::kHead},
      {"lclavicle", BodyPart::kClavicle}, {"rhumerus", BodyPart::kUpperArm},
      {"lradius", BodyPart::kForearm},  {"rwrist", BodyPart::kHand},
      {"lhand", BodyPart::kHand}};
  for (const auto& [name, part] : expected)
    EXPECT_EQ(BodyPartName(BodyPartOfJoint(skeleton, skeleton.JointIndex(name))),
              std::string(BodyPartName(part)))
        << name;
  EXPECT_NEAR(SkeletonHeight(skeleton), 1.75, 0.02);
  EXPECT_NEAR(SkeletonHeight(MakeSampleHumanoid(1.5)), 1.5, 0.02);
}

TEST(BoneSegments, SkipZeroLengthAndDuplicateTipsAndScaleWithHeight) {
  const Skeleton skeleton = MakeSampleHumanoid();
  const std::vector<BoneSegment> bones = MakeBoneSegments(skeleton);
  std::map<int, int> per_joint;
  for (const BoneSegment& bone : bones) {
    ++per_joint[bone.joint];
    EXPECT_GT((bone.end - bone.start).norm(), 1e-6);
  }
  // thorax has three children at one point (neck, both clavicles): one bone.
  EXPECT_EQ(per_joint[skeleton.JointIndex("thorax")], 1);
  // Like a CMU ASF skeleton, all of root's children start at the root: it has no bone of its own
  // (the hip joints' bones make the pelvis).
  EXPECT_EQ(per_joint.count(skeleton.JointIndex("root")), 0u);
  EXPECT_EQ(per_joint[skeleton.JointIndex("lhipjoint")], 1);
  EXPECT_EQ(per_joint.count(skeleton.JointIndex("lhand")), 1u);
  const std::vector<BoneSegment> small = MakeBoneSegments(MakeSampleHumanoid(1.4));
  ASSERT_EQ(small.size(), bones.size());
  for (std::size_t i = 0; i < bones.size(); ++i)
    EXPECT_NEAR(small[i].start_radius, bones[i].start_radius * 1.4 / 1.75, 1e-3);
}

TEST(CylinderBody, ConesSitOnTheirBonesRigidlyWeighted) {
  const Skeleton skeleton = MakeSampleHumanoid();
  const BodyModel body = MakeCylinderBody(skeleton);
  EXPECT_NO_THROW(body.Validate());
  EXPECT_EQ(body.bind_frame, skeleton.RestFrame());
  EXPECT_EQ(body.layout.Size(), skeleton.NumChannels());
  ExpectWeightsNormalised(body.skin.weights, 1);
  ExpectClosedOriented(body.skin);
  EXPECT_GT(SignedVolume(body.skin.vertices, body.skin.triangles), 0.04);
  const std::vector<BoneSegment> bones = MakeBoneSegments(skeleton);
  for (int v = 0; v < body.skin.NumVertices(); ++v) {
    const int joint = body.skin.weights.joints[body.skin.weights.offsets[v]];
    const Eigen::Vector3d p = body.skin.vertices[v].cast<double>();
    double slack = std::numeric_limits<double>::infinity();
    for (const BoneSegment& bone : bones) {
      if (bone.joint != joint) continue;
      const double reach = bone.head_half_length > 0.0
                               ? bone.head_half_length
                               : std::max(bone.start_radius, bone.end_radius);
      slack = std::min(slack, DistanceToSegment(p, bone.start, bone.end) - reach);
    }
    ASSERT_LT(slack, 1e-5) << "vertex " << v << " of joint " << skeleton.joint(joint).name;
  }
  // 12 sides: 26 vertices per cone; about 741 vertices in all.
  EXPECT_GT(body.skin.NumVertices(), 500);
  EXPECT_LT(body.skin.NumVertices(), 1200);
}

TEST(CylinderBody, WorksOnUnknownSkeletonsAndRejectsBadOptions) {
  const Skeleton skeleton = MakeOddSkeleton();
  CylinderBodyOptions options;
  options.sides = 5;
  const BodyModel body = MakeCylinderBody(skeleton, options);
  ExpectClosedOriented(body.skin);
  // Bones: pivot -> a, pivot -> b, a -> tip, b -> tip (base -> pivot has zero length).
  EXPECT_EQ(body.skin.NumVertices(), 4 * (2 * 5 + 2));
  options.sides = 2;
  EXPECT_THROW(MakeCylinderBody(skeleton, options), InvalidInputError);
  CylinderBodyOptions bad_radius;
  bad_radius.radii.thigh.start = -0.1;
  EXPECT_THROW(MakeCylinderBody(skeleton, bad_radius), InvalidInputError);
  Skeleton lonely;
  Joint root;
  root.name = "root";
  lonely.AddJoint(root);
  EXPECT_THROW(MakeCylinderBody(lonely), InvalidInputError);
  EXPECT_THROW(MakeProceduralBody(lonely), InvalidInputError);
}

class ProceduralBodyTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    skeleton_ = new Skeleton(MakeSampleHumanoid());
    body_ = new BodyModel(MakeProceduralBody(*skeleton_));
  }
  static void TearDownTestSuite() {
    delete body_;
    delete skeleton_;
  }
  static Skeleton* skeleton_;
  static BodyModel* body_;
};
Skeleton* ProceduralBodyTest::skeleton_ = nullptr;
BodyModel* ProceduralBodyTest::body_ = nullptr;

TEST_F(ProceduralBodyTest, IsAValidWatertightOutwardSurface) {
  const SkinMesh& mesh = body_->skin;
  EXPECT_NO_THROW(body_->Validate());
  ExpectClosedOriented(mesh);
  const double volume = SignedVolume(mesh.vertices, mesh.triangles);
  EXPECT_GT(volume, 0.04);
  EXPECT_LT(volume, 0.12);
  // Every vertex is used by a triangle.
  std::vector<int> uses(mesh.NumVertices(), 0);
  for (const Eigen::Vector3i& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) ++uses[t[k]];
  EXPECT_EQ(std::count(uses.begin(), uses.end(), 0), 0);
  EXPECT_GT(mesh.NumVertices(), 5000);
  EXPECT_LT(mesh.NumVertices(), 30000);
}

TEST_F(ProceduralBodyTest, ContainsEveryJoint) {
  const std::vector<Eigen::Vector3d> joints =
      ComputeJointPositions(*skeleton_, skeleton_->RestFrame());
  for (int j = 0; j < skeleton_->NumJoints(); ++j)
    EXPECT_NEAR(WindingNumber(body_->skin, joints[j]), 1.0, 1e-3) << skeleton_->joint(j).name;
  // And points well away from the body are outside.
  EXPECT_NEAR(WindingNumber(body_->skin, {0.0, 0.0, 0.5}), 0.0, 1e-3);
  EXPECT_NEAR(WindingNumber(body_->skin, {0.5, -0.5, 0.0}), 0.0, 1e-3);
}

TEST_F(ProceduralBodyTest, WeightsAreNormalisedSmoothAndLocal) {
  ExpectWeightsNormalised(body_->skin.weights, 4);
  const SkinWeights& w = body_->skin.weights;
  const std::vector<BoneSegment> bones = MakeBoneSegments(*skeleton_);
  // A vertex's largest weight belongs to a joint with a bone within 6 cm of the surface point's
  // nearest bone surface (weights follow proximity), and no vertex weights a channel-less joint.
  int far = 0;
  for (int v = 0; v < body_->skin.NumVertices(); ++v) {
    int best = w.offsets[v];
    for (int k = w.offsets[v]; k < w.offsets[v + 1]; ++k)
      if (w.weights[k] > w.weights[best]) best = k;
    const Eigen::Vector3d p = body_->skin.vertices[v].cast<double>();
    double nearest_any = 1e9, nearest_owner = 1e9;
    for (const BoneSegment& bone : bones) {
      const double d = DistanceToSegment(p, bone.start, bone.end) -
                       std::max(bone.start_radius, bone.end_radius);
      nearest_any = std::min(nearest_any, d);
      // Channel-less joints (the CMU hip joints) move with, and weight, their parent.
      int moving = bone.joint;
      while (moving > 0 && skeleton_->joint(moving).channels.empty())
        moving = skeleton_->joint(moving).parent;
      if (moving == w.joints[best]) nearest_owner = std::min(nearest_owner, d);
    }
    if (nearest_owner > nearest_any + 0.06) ++far;
    for (int k = w.offsets[v]; k < w.offsets[v + 1]; ++k)
      ASSERT_TRUE(w.joints[k] == 0 || !skeleton_->joint(w.joints[k]).channels.empty());
  }
  EXPECT_EQ(far, 0);
  // Blending across joints: some vertices have several influences.
  int blended = 0;
  for (int v = 0; v < w.NumVertices(); ++v) blended += w.offsets[v + 1] - w.offsets[v] > 1;
  EXPECT_GT(blended, w.NumVertices() / 10);
}

TEST_F(ProceduralBodyTest, RandomInLimitPosesStretchEdgesLittle) {
  // Edge length ratios posed / rest over random in-limit frames (the sample's limits are wide:
  // free humerus rotations, 170 degree knees, three +-80 degree neck joints). Bound: 99.9% of
  // edges within 3x, all within 4x (the worst, ~3.3x, is where the chest, both clavicles and the
  // neck meet and 4 influences cannot follow all their joints).
  const SkinningModel model(*body_);
  SkinningScratch scratch(model);
  RandomStream random(21);
  const SkinMesh& mesh = body_->skin;
  std::vector<double> ratios;
  for (int trial = 0; trial < 30; ++trial) {
    PoseSkin(model, RandomFrameWithinLimits(*skeleton_, &random), &scratch);
    for (const Eigen::Vector3i& t : mesh.triangles)
      for (int e = 0; e < 3; ++e) {
        const int a = t[e], b = t[(e + 1) % 3];
        const double rest = (mesh.vertices[a] - mesh.vertices[b]).norm();
        ratios.push_back((scratch.vertices[a] - scratch.vertices[b]).norm() / rest);
      }
  }
  std::sort(ratios.begin(), ratios.end());
  EXPECT_LT(ratios[ratios.size() * 999 / 1000], 3.0);
  EXPECT_LT(ratios.back(), 4.0);
  // No tearing: no posed edge is long in absolute terms either (adjacent rest edges <= 2 voxels).
  EXPECT_LT(ratios[ratios.size() / 2], 1.1);
}

// Skinning matters: a plain rigid assignment (1 influence) of the same surface tears far more.
TEST(ProceduralBody, SingleInfluenceTearsMoreThanBlendedWeights) {
  const Skeleton skeleton = MakeSampleHumanoid();
  ProceduralBodyOptions rigid;
  rigid.voxel_size_m = 0.03;
  rigid.max_influences = 1;
  rigid.weight_blur_radius_m = 0.0;
  ProceduralBodyOptions blended = rigid;
  blended.max_influences = 4;
  blended.weight_blur_radius_m = 0.04;
  auto worst_stretch = [&](const BodyModel& body) {
    const SkinningModel model(body);
    SkinningScratch scratch;
    RandomStream random(8);
    double worst = 0.0;
    for (int trial = 0; trial < 10; ++trial) {
      PoseSkin(model, RandomFrameWithinLimits(skeleton, &random), &scratch);
      for (const Eigen::Vector3i& t : body.skin.triangles)
        for (int e = 0; e < 3; ++e) {
          const int a = t[e], b = t[(e + 1) % 3];
          worst = std::max(worst, double{(scratch.vertices[a] - scratch.vertices[b]).norm() /
                                         (body.skin.vertices[a] - body.skin.vertices[b]).norm()});
        }
    }
    return worst;
  };
  const BodyModel rigid_body = MakeProceduralBody(skeleton, rigid);
  ExpectWeightsNormalised(rigid_body.skin.weights, 1);
  EXPECT_GT(worst_stretch(rigid_body), 2.0 * worst_stretch(MakeProceduralBody(skeleton, blended)));
}

TEST(ProceduralBody, WorksOnUnknownSkeletonsAtSeveralResolutions) {
  const Skeleton skeleton = MakeOddSkeleton();
  for (double voxel : {0.01, 0.02, 0.04}) {
    ProceduralBodyOptions options;
    options.voxel_size_m = voxel;
    const BodyModel body = MakeProceduralBody(skeleton, options);
    ExpectClosedOriented(body.skin);
    ExpectWeightsNormalised(body.skin.weights, 4);
    EXPECT_GT(SignedVolume(body.skin.vertices, body.skin.triangles), 0.0) << voxel;
  }
  ProceduralBodyOptions bad;
  bad.voxel_size_m = 0.0;
  EXPECT_THROW(MakeProceduralBody(skeleton, bad), InvalidInputError);
  bad = {};
  bad.max_influences = 0;
  EXPECT_THROW(MakeProceduralBody(skeleton, bad), InvalidInputError);
}

TEST(ProceduralBody, CoarseHumanoidStaysWatertight) {
  // Coarse grids polygonise thin limbs with few cells: still closed and oriented.
  for (double voxel : {0.03, 0.05}) {
    ProceduralBodyOptions options;
    options.voxel_size_m = voxel;
    const BodyModel body = MakeProceduralBody(MakeSampleHumanoid(), options);
    ExpectClosedOriented(body.skin);
    EXPECT_GT(SignedVolume(body.skin.vertices, body.skin.triangles), 0.03) << voxel;
  }
}

}  // namespace
}  // namespace markerless
