#include "markerless/body/body_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/mesh_normals.h"
#include "markerless/body/skinning.h"
#include "markerless/util/error.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

// Skeletons, layouts and skins come from files (body files, BVH, ASF, meshes): their validation
// speaks to a person, without the internal check text (found by fuzzing body files).
TEST(Skeleton, ValidationMessagesCarryNoCheckText) {
  Joint joint;
  joint.name = "root";
  joint.parent_from_joint_rest = 2.0 * Eigen::Matrix3d::Identity();
  const std::string rest = testing::InvalidInputMessage([&] { Skeleton().AddJoint(joint); });
  EXPECT_NE(rest.find("joint 'root' has a rest orientation that is not a rotation"),
            std::string::npos)
      << rest;
  joint.parent_from_joint_rest.setIdentity();
  joint.channels = {DofType::kRx, DofType::kRx};
  const std::string twice = testing::InvalidInputMessage([&] { Skeleton().AddJoint(joint); });
  EXPECT_NE(twice.find("channel Rx twice"), std::string::npos) << twice;
  BodyModel body = MakeCylinderBody(MakeSampleHumanoid());
  body.layout.dofs[0].frame_index = 1000;
  const std::string layout = testing::InvalidInputMessage([&] { body.Validate(); });
  EXPECT_NE(layout.find("is not a channel of joint"), std::string::npos) << layout;
  for (const std::string& message : {rest, twice, layout}) {
    EXPECT_EQ(message.find("check '"), std::string::npos) << message;
    EXPECT_EQ(message.find("failed at"), std::string::npos) << message;
  }
}

// Malformed compressed rows used to be read out of range by Validate (and SkinningModel).
TEST(SkinMesh, ValidateRejectsMalformedWeightRows) {
  const BodyModel body = MakeCylinderBody(MakeSampleHumanoid());
  ASSERT_NO_THROW(body.Validate());
  const int num_joints = body.skeleton.NumJoints();

  SkinMesh past_end = body.skin;
  past_end.weights.offsets.back() += 3;  // the last row runs past joints/weights
  EXPECT_THROW(past_end.Validate(num_joints), InvalidInputError);
  BodyModel past_end_body = body;
  past_end_body.skin = past_end;
  EXPECT_THROW(SkinningModel{past_end_body}, InvalidInputError);

  SkinMesh short_weights = body.skin;
  short_weights.weights.weights.pop_back();  // joints and weights of different sizes
  EXPECT_THROW(short_weights.Validate(num_joints), InvalidInputError);

  SkinMesh late_start = body.skin;
  late_start.weights.offsets.front() = 1;
  EXPECT_THROW(late_start.Validate(num_joints), InvalidInputError);
}

// A NaN bind frame used to give NaN inverse bind matrices and NaN vertices without an error.
TEST(BodyModel, RejectsANonFiniteBindFrame) {
  BodyModel body = MakeCylinderBody(MakeSampleHumanoid());
  body.bind_frame[4] = std::nan("");
  EXPECT_THROW(body.Validate(), InvalidInputError);
  EXPECT_THROW(SkinningModel{body}, InvalidInputError);
}

// Prune(0) left vertices without weights, Prune(-1) asked std::vector for SIZE_MAX entries.
TEST(SkinWeights, PruneNeedsAtLeastOneInfluence) {
  SkinWeights weights;
  weights.AddVertex({{0, 0.5f}, {1, 0.3f}, {2, 0.2f}});
  EXPECT_THROW(weights.Prune(0), InvalidInputError);
  EXPECT_THROW(weights.Prune(-1), InvalidInputError);
  weights.Prune(2);
  ASSERT_EQ(weights.offsets, (std::vector<int>{0, 2}));
  EXPECT_EQ(weights.joints, (std::vector<int>{0, 1}));
  EXPECT_FLOAT_EQ(weights.weights[0] + weights.weights[1], 0.8f);  // not renormalised
}

}  // namespace
}  // namespace markerless

namespace markerless {
namespace {

TEST(AreaWeightedVertexNormalSums, SumsTwiceTheAreaTimesTheOutwardNormal) {
  // A unit square in the z = 0 plane, two counter-clockwise triangles seen from +Z, and one
  // vertex no triangle uses.
  const std::vector<Eigen::Vector3f> vertices = {
      {0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {5, 5, 5}};
  const std::vector<Eigen::Vector3i> triangles = {{0, 1, 2}, {0, 2, 3}};
  const std::vector<Eigen::Vector3d> sums = AreaWeightedVertexNormalSums(vertices, triangles);
  ASSERT_EQ(sums.size(), 5u);
  EXPECT_TRUE(sums[0].isApprox(Eigen::Vector3d(0, 0, 2)));  // both triangles
  EXPECT_TRUE(sums[1].isApprox(Eigen::Vector3d(0, 0, 1)));
  EXPECT_TRUE(sums[3].isApprox(Eigen::Vector3d(0, 0, 1)));
  EXPECT_EQ(sums[4], Eigen::Vector3d::Zero());
  // Double vertices give the same sums.
  std::vector<Eigen::Vector3d> doubles;
  for (const Eigen::Vector3f& v : vertices) doubles.push_back(v.cast<double>());
  EXPECT_EQ(AreaWeightedVertexNormalSums(doubles, triangles), sums);
}

}  // namespace
}  // namespace markerless
