#include "markerless/body/body_model.h"

#include <gtest/gtest.h>

#include <cmath>

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/skinning.h"
#include "markerless/util/error.h"

namespace markerless {
namespace {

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
