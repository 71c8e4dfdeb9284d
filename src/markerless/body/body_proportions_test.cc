#include "markerless/body/body_proportions.h"

#include <gtest/gtest.h>

#include "markerless/body/humanoid.h"
#include "markerless/body/joint_map.h"
#include "markerless/util/error.h"

namespace markerless {
namespace {

double Length(const SkeletonMeasurements& m, BodySegment s) { return m.length_m[static_cast<int>(s)]; }

TEST(BodyProportions, MeasuresTheSampleHumanoid) {
  const SkeletonMeasurements m = MeasureSkeleton(MakeSampleHumanoid(1.75));
  // A 1.75 m humanoid: head centre to ankles well above a metre and below its height; arms and
  // legs of plausible adult lengths; left and right equal.
  EXPECT_GT(m.stature_m, 1.2);
  EXPECT_LT(m.stature_m, 1.75);
  EXPECT_GT(Length(m, BodySegment::kThigh), 0.3);
  EXPECT_LT(Length(m, BodySegment::kThigh), 0.55);
  EXPECT_GT(Length(m, BodySegment::kShin), 0.3);
  EXPECT_GT(Length(m, BodySegment::kShoulderWidth), Length(m, BodySegment::kHipWidth));
  // Twice the height, twice every length.
  const SkeletonMeasurements big = MeasureSkeleton(MakeSampleHumanoid(3.5));
  EXPECT_NEAR(big.stature_m, 2 * m.stature_m, 1e-9);
  for (int s = 0; s < kNumBodySegments; ++s) EXPECT_NEAR(big.length_m[s], 2 * m.length_m[s], 1e-9);
}

TEST(BodyProportions, UnitFactorsKeepTheSkeleton) {
  const Skeleton humanoid = MakeSampleHumanoid();
  const Skeleton same = ScaleSkeleton(humanoid, BodyProportions{});
  ASSERT_EQ(same.NumJoints(), humanoid.NumJoints());
  for (int j = 0; j < humanoid.NumJoints(); ++j) {
    EXPECT_EQ(same.joint(j).offset_in_parent, humanoid.joint(j).offset_in_parent) << j;
    EXPECT_EQ(same.joint(j).channels, humanoid.joint(j).channels);
  }
}

TEST(BodyProportions, EachFactorChangesItsSegmentAlone) {
  const Skeleton humanoid = MakeSampleHumanoid();
  const SkeletonMeasurements before = MeasureSkeleton(humanoid);
  for (int s = 0; s < kNumBodySegments; ++s) {
    BodyProportions proportions;
    proportions.segment[s] = 1.2;
    const SkeletonMeasurements after = MeasureSkeleton(ScaleSkeleton(humanoid, proportions));
    const char* name = BodySegmentName(static_cast<BodySegment>(s));
    EXPECT_NEAR(after.length_m[s], 1.2 * before.length_m[s], 1e-9) << name;
    for (int other = 0; other < kNumBodySegments; ++other) {
      if (other == s) continue;
      EXPECT_NEAR(after.length_m[other], before.length_m[other], 1e-9)
          << name << " changed " << BodySegmentName(static_cast<BodySegment>(other));
    }
  }
  // The overall factor scales everything; longer legs make the person taller.
  BodyProportions overall;
  overall.overall = 0.9;
  const SkeletonMeasurements small = MeasureSkeleton(ScaleSkeleton(humanoid, overall));
  EXPECT_NEAR(small.stature_m, 0.9 * before.stature_m, 1e-9);
  for (int s = 0; s < kNumBodySegments; ++s) EXPECT_NEAR(small.length_m[s], 0.9 * before.length_m[s], 1e-9);
  BodyProportions legs;
  legs.segment[static_cast<int>(BodySegment::kShin)] = 1.1;
  const double shin = Length(before, BodySegment::kShin);
  EXPECT_NEAR(MeasureSkeleton(ScaleSkeleton(humanoid, legs)).stature_m, before.stature_m + 0.1 * shin,
              1e-3);
}

TEST(BodyProportions, RejectsBadFactorsAndSkeletonsWithoutTheJoints) {
  BodyProportions bad;
  bad.segment[static_cast<int>(BodySegment::kForearm)] = 0.0;
  EXPECT_NE(bad.Check().find("forearm"), std::string::npos) << bad.Check();
  EXPECT_THROW(ScaleSkeleton(MakeSampleHumanoid(), bad), InvalidInputError);
  Skeleton stick;
  Joint root;
  root.name = "root";
  stick.AddJoint(root);
  EXPECT_THROW(MeasureSkeleton(stick), InvalidInputError);
  EXPECT_THROW(ScaleSkeleton(stick, BodyProportions{}), InvalidInputError);
}

}  // namespace
}  // namespace markerless
