#include "markerless/body/skinning.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <thread>
#include <vector>

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/util/allocation_counter.h"
#include "markerless/util/error.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

// LBS straight from the BodyModel in double precision: v = sum_i w_i W_i(q) W_i(bind)^-1 v0.
std::vector<Eigen::Vector3d> NaiveSkin(const BodyModel& body, const Eigen::VectorXd& frame) {
  JointTransforms posed, bind;
  ComputeJointTransforms(body.skeleton, frame, &posed);
  ComputeJointTransforms(body.skeleton, body.bind_frame, &bind);
  const SkinWeights& w = body.skin.weights;
  std::vector<Eigen::Vector3d> out(body.skin.NumVertices());
  for (int v = 0; v < body.skin.NumVertices(); ++v) {
    double sum = 0.0;
    for (int k = w.offsets[v]; k < w.offsets[v + 1]; ++k) sum += w.weights[k];
    Eigen::Matrix4d blended = Eigen::Matrix4d::Zero();
    for (int k = w.offsets[v]; k < w.offsets[v + 1]; ++k)
      blended += (w.weights[k] / sum) *
                 (posed[w.joints[k]].matrix() * bind[w.joints[k]].inverse().matrix());
    out[v] = (blended * body.skin.vertices[v].cast<double>().homogeneous()).hnormalized();
  }
  return out;
}

double MaxDistance(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3d>& b) {
  EXPECT_EQ(a.size(), b.size());
  double worst = 0.0;
  for (std::size_t v = 0; v < a.size(); ++v)
    worst = std::max(worst, (a[v].cast<double>() - b[v]).norm());
  return worst;
}

// A body over the cylinder mesh with up to 7 random influences per vertex (every kernel).
BodyModel RandomWeightBody(const Skeleton& skeleton, std::uint64_t seed) {
  BodyModel body = MakeCylinderBody(skeleton);
  RandomStream random(seed);
  SkinWeights weights;
  for (int v = 0; v < body.skin.NumVertices(); ++v) {
    std::vector<std::pair<int, float>> row;
    const int count = 1 + static_cast<int>(random.Index(7));
    for (int k = 0; k < count; ++k)
      row.emplace_back(static_cast<int>(random.Index(skeleton.NumJoints())),
                       static_cast<float>(random.Uniform(0.05, 1.0)));
    weights.AddVertex(row);
  }
  weights.Normalize();
  body.skin.weights = weights;
  return body;
}

TEST(Skinning, BindPoseReturnsBindMesh) {
  Skeleton skeleton = MakeSampleHumanoid();
  // A bind pose other than rest, to exercise the inverse bind matrices.
  for (const BodyModel& base : {MakeCylinderBody(skeleton), MakeProceduralBody(skeleton)}) {
    BodyModel body = base;
    const SkinningModel model(body);
    SkinningScratch scratch(model);
    PoseSkin(model, body.bind_frame, &scratch);
    double worst = 0.0;
    for (int v = 0; v < body.skin.NumVertices(); ++v)
      worst = std::max(worst, double{(scratch.vertices[v] - body.skin.vertices[v]).norm()});
    EXPECT_LT(worst, 1e-5) << body.name;
  }
  RandomStream random(11);
  BodyModel body = MakeProceduralBody(skeleton);
  body.bind_frame = RandomFrameWithinLimits(skeleton, &random);  // same mesh, declared bound elsewhere
  const SkinningModel model(body);
  SkinningScratch scratch;
  PoseSkin(model, body.bind_frame, &scratch);
  double worst = 0.0;
  for (int v = 0; v < body.skin.NumVertices(); ++v)
    worst = std::max(worst, double{(scratch.vertices[v] - body.skin.vertices[v]).norm()});
  EXPECT_LT(worst, 1e-5);
}

TEST(Skinning, RigidVertexMovesWithItsJoint) {
  const Skeleton skeleton = MakeSampleHumanoid();
  const BodyModel body = MakeCylinderBody(skeleton);
  const SkinningModel model(body);
  SkinningScratch scratch(model);
  RandomStream random(5);
  JointTransforms bind;
  ComputeJointTransforms(skeleton, body.bind_frame, &bind);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd frame = RandomFrameWithinLimits(skeleton, &random);
    PoseSkin(model, frame, &scratch);
    for (int v = 0; v < body.skin.NumVertices(); ++v) {
      ASSERT_EQ(body.skin.weights.offsets[v + 1] - body.skin.weights.offsets[v], 1);
      const int joint = body.skin.weights.joints[body.skin.weights.offsets[v]];
      const Eigen::Vector3d expected = scratch.world_from_joint[joint] *
                                       (bind[joint].inverse() * body.skin.vertices[v].cast<double>());
      ASSERT_LT((scratch.vertices[v].cast<double>() - expected).norm(), 1e-5) << v;
    }
    // The skinning matrix maps the joint's bind-pose origin to its posed origin.
    for (int j = 0; j < skeleton.NumJoints(); ++j) {
      const Eigen::Vector4f origin_bind(bind[j].translation().x(), bind[j].translation().y(),
                                        bind[j].translation().z(), 1.0f);
      const Eigen::Vector3f posed = (scratch.world_from_bind[j] * origin_bind).head<3>();
      EXPECT_LT((posed.cast<double>() - scratch.world_from_joint[j].translation()).norm(), 1e-5);
    }
  }
}

TEST(Skinning, EqualsNaiveDoubleReferenceOnRandomPoses) {
  const Skeleton skeleton = MakeSampleHumanoid();
  ProceduralBodyOptions coarse;
  coarse.voxel_size_m = 0.03;
  for (const BodyModel& body : {MakeProceduralBody(skeleton, coarse), RandomWeightBody(skeleton, 2),
                                MakeCylinderBody(skeleton)}) {
    const SkinningModel model(body);
    SkinningScratch scratch;
    RandomStream random(7);
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::VectorXd frame = RandomFrameWithinLimits(skeleton, &random);
      PoseSkin(model, frame, &scratch);
      ASSERT_LT(MaxDistance(scratch.vertices, NaiveSkin(body, frame)), 1e-5) << body.name;
    }
  }
}

TEST(Skinning, RandomWeightBodyUsesSeveralInfluenceGroups) {
  const SkinningModel model(RandomWeightBody(MakeSampleHumanoid(), 3));
  ASSERT_EQ(model.groups().size(), 7u);
  int total = 0;
  for (std::size_t g = 0; g < model.groups().size(); ++g) {
    // Duplicate joints in a row are merged by nothing: K counts entries, 1..7 in order.
    EXPECT_EQ(model.groups()[g].num_influences, static_cast<int>(g) + 1);
    total += model.groups()[g].NumVertices();
  }
  EXPECT_EQ(total, model.NumVertices());
}

// A subset of the vertices, skinned on its own, gets the bits of the full skinning (several
// influence groups, any order, repeats allowed).
TEST(Skinning, SubsetGetsTheFullSkinningsBits) {
  const Skeleton skeleton = MakeSampleHumanoid();
  const SkinningModel model(RandomWeightBody(skeleton, 3));
  RandomStream random(17);
  std::vector<int> vertices;
  for (int v = model.NumVertices() - 1; v >= 0; v -= 3) vertices.push_back(v);
  vertices.push_back(0);
  vertices.push_back(0);
  const SkinningSubset subset(model, vertices);
  EXPECT_EQ(subset.NumVertices(), static_cast<int>(vertices.size()));
  EXPECT_GT(subset.groups().size(), 1u);
  SkinningScratch scratch(model);
  std::vector<Eigen::Vector3f> posed;
  for (int trial = 0; trial < 5; ++trial) {
    PoseSkin(model, RandomFrameWithinLimits(skeleton, &random), &scratch);
    SkinningMatrices matrices;
    ComputeSkinningMatrices(model, scratch.world_from_joint, &matrices);
    SkinSubset(subset, matrices, &posed);
    ASSERT_EQ(posed.size(), vertices.size());
    for (std::size_t k = 0; k < vertices.size(); ++k)
      for (int c = 0; c < 3; ++c)
        ASSERT_EQ(posed[k][c], scratch.vertices[vertices[k]][c]) << k;
  }
  EXPECT_THROW(SkinningSubset(model, std::vector<int>{model.NumVertices()}), InvalidInputError);
  EXPECT_THROW(SkinningSubset(model, std::vector<int>{-1}), InvalidInputError);
}

TEST(Skinning, PoseSkinAllocatesNothingAfterWarmUp) {
  const Skeleton skeleton = MakeSampleHumanoid();
  const BodyModel body = RandomWeightBody(skeleton, 4);
  const SkinningModel model(body);
  SkinningScratch scratch;  // sized by the first call
  RandomStream random(9);
  std::vector<Eigen::VectorXd> frames;
  for (int i = 0; i < 8; ++i) frames.push_back(RandomFrameWithinLimits(skeleton, &random));
  PoseSkin(model, frames[0], &scratch);
  ComputeSkinNormals(model, &scratch);
  // Sanity: the counter does see allocations.
  {
    const testing::AllocationCountScope probe_scope;
    { std::vector<int> probe(100); (void)probe; }
    if (testing::CountsMalloc()) {
      { JointTransforms probe(3); (void)probe; }  // Eigen's aligned_malloc -> std::malloc
      EXPECT_GE(probe_scope.count(), 2);
    } else {
      EXPECT_GE(probe_scope.count(), 1);
    }
  }
  const testing::AllocationCountScope scope;
  for (const Eigen::VectorXd& frame : frames) {
    PoseSkin(model, frame, &scratch);
    ComputeSkinNormals(model, &scratch);
  }
  EXPECT_EQ(scope.count(), 0);
}

TEST(Skinning, SharedModelFromTwoThreadsMatchesSingleThreaded) {
  const Skeleton skeleton = MakeSampleHumanoid();
  const BodyModel body = MakeProceduralBody(skeleton);
  const SkinningModel model(body);
  RandomStream random(13);
  std::vector<Eigen::VectorXd> frames;
  for (int i = 0; i < 40; ++i) frames.push_back(RandomFrameWithinLimits(skeleton, &random));
  std::vector<std::vector<Eigen::Vector3f>> expected(frames.size());
  {
    SkinningScratch scratch;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      PoseSkin(model, frames[i], &scratch);
      expected[i] = scratch.vertices;
    }
  }
  std::vector<std::vector<Eigen::Vector3f>> got(frames.size());
  auto work = [&](std::size_t first) {
    SkinningScratch scratch(model);
    for (int repeat = 0; repeat < 3; ++repeat)
      for (std::size_t i = first; i < frames.size(); i += 2) {
        PoseSkin(model, frames[i], &scratch);
        got[i] = scratch.vertices;
      }
  };
  std::thread a(work, 0), b(work, 1);
  a.join();
  b.join();
  for (std::size_t i = 0; i < frames.size(); ++i) EXPECT_EQ(got[i], expected[i]) << i;
}

TEST(Skinning, NormalsAreOutwardAndRotateWithRigidParts) {
  const Skeleton skeleton = MakeSampleHumanoid();
  CylinderBodyOptions options;
  options.caps = false;  // side vertices only: normals point away from the bone axis
  const BodyModel body = MakeCylinderBody(skeleton, options);
  const std::vector<BoneSegment> bones = MakeBoneSegments(skeleton);
  const SkinningModel model(body);
  SkinningScratch scratch(model);
  RandomStream random(17);
  JointTransforms bind;
  ComputeJointTransforms(skeleton, body.bind_frame, &bind);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd frame = trial == 0 ? body.bind_frame : RandomFrameWithinLimits(skeleton, &random);
    PoseSkin(model, frame, &scratch);
    ComputeSkinNormals(model, &scratch);
    ASSERT_EQ(scratch.normals.size(), scratch.vertices.size());
    for (int v = 0; v < body.skin.NumVertices(); ++v)
      ASSERT_NEAR(scratch.normals[v].norm(), 1.0f, 1e-4f) << v;
  }
  // At bind: every side vertex's normal points away from the axis of the nearest bone of its
  // joint (positive radial component).
  PoseSkin(model, body.bind_frame, &scratch);
  ComputeSkinNormals(model, &scratch);
  const std::vector<Eigen::Vector3f> bind_normals = scratch.normals;
  for (int v = 0; v < body.skin.NumVertices(); ++v) {
    const int joint = body.skin.weights.joints[body.skin.weights.offsets[v]];
    const Eigen::Vector3d p = body.skin.vertices[v].cast<double>();
    double best = std::numeric_limits<double>::infinity();
    Eigen::Vector3d radial = Eigen::Vector3d::Zero();
    for (const BoneSegment& bone : bones) {
      if (bone.joint != joint) continue;
      const Eigen::Vector3d axis = bone.end - bone.start;
      const double t = std::clamp((p - bone.start).dot(axis) / axis.squaredNorm(), 0.0, 1.0);
      const Eigen::Vector3d closest = bone.start + t * axis;
      if ((p - closest).norm() < best) {
        best = (p - closest).norm();
        radial = p - closest;
      }
    }
    EXPECT_GT(bind_normals[v].cast<double>().dot(radial.normalized()), 0.5) << v;
  }
  // Posed normals of a rigid part are its bind normals rotated by the joint's motion.
  const Eigen::VectorXd frame = RandomFrameWithinLimits(skeleton, &random);
  PoseSkin(model, frame, &scratch);
  ComputeSkinNormals(model, &scratch);
  for (int v = 0; v < body.skin.NumVertices(); ++v) {
    const int joint = body.skin.weights.joints[body.skin.weights.offsets[v]];
    const Eigen::Matrix3d rotation =
        scratch.world_from_joint[joint].linear() * bind[joint].linear().transpose();
    EXPECT_LT((scratch.normals[v].cast<double>() - rotation * bind_normals[v].cast<double>()).norm(),
              1e-4)
        << v;
  }
}

TEST(Skinning, RejectsBadInput) {
  const Skeleton skeleton = MakeSampleHumanoid();
  BodyModel body = MakeCylinderBody(skeleton);
  const SkinningModel model(body);
  SkinningScratch scratch;
  EXPECT_THROW(PoseSkin(model, Eigen::VectorXd::Zero(3), &scratch), InvalidInputError);
  EXPECT_THROW(ComputeSkinNormals(model, &scratch), InvalidInputError);  // nothing posed yet
  BodyModel missing_weights = body;
  missing_weights.skin.weights = SkinWeights();
  EXPECT_THROW(SkinningModel{missing_weights}, InvalidInputError);
  BodyModel bad_bind = body;
  bad_bind.bind_frame = Eigen::VectorXd::Zero(2);
  EXPECT_THROW(SkinningModel{bad_bind}, InvalidInputError);
}

}  // namespace
}  // namespace markerless
