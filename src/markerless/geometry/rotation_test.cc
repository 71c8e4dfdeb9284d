#include "markerless/geometry/rotation.h"

#include <numbers>

#include <gtest/gtest.h>

#include "markerless/util/random.h"

namespace markerless {
namespace {

std::vector<EulerOrder> AllOrders() {
  std::vector<EulerOrder> orders;
  for (const char* letters : {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"})
    orders.push_back(*EulerOrder::FromString(letters));
  return orders;
}

TEST(EulerOrder, ParsesAndPrints) {
  EXPECT_EQ(EulerOrder::FromString("zyx")->ToString(), "ZYX");
  EXPECT_FALSE(EulerOrder::FromString("XXY"));
  EXPECT_FALSE(EulerOrder::FromString("XY"));
  EXPECT_FALSE(EulerOrder::FromString("ABC"));
}

TEST(RotationFromEuler, IsProductLeftToRight) {
  const Eigen::Vector3d angles(0.3, -0.7, 1.1);
  const Eigen::Matrix3d expected = AxisRotation(Axis::kZ, 0.3) * AxisRotation(Axis::kY, -0.7) *
                                   AxisRotation(Axis::kX, 1.1);
  EXPECT_TRUE(RotationFromEuler(angles, EulerOrder::ZYX()).isApprox(expected, 1e-14));
  // Rz(90 deg) takes x onto y (right-handed).
  EXPECT_TRUE((AxisRotation(Axis::kZ, std::numbers::pi / 2) * Eigen::Vector3d::UnitX())
                  .isApprox(Eigen::Vector3d::UnitY(), 1e-14));
}

TEST(EulerFromRotation, RoundTripsEveryOrder) {
  RandomStream random(1);
  for (const EulerOrder& order : AllOrders()) {
    for (int trial = 0; trial < 500; ++trial) {
      const Eigen::Vector3d angles(random.Uniform(-3.1, 3.1), random.Uniform(-1.5, 1.5),
                                   random.Uniform(-3.1, 3.1));
      const Eigen::Matrix3d r = RotationFromEuler(angles, order);
      const Eigen::Vector3d recovered = EulerFromRotation(r, order);
      ASSERT_TRUE(recovered.isApprox(angles, 1e-9)) << order.ToString() << " " << angles.transpose();
    }
  }
}

TEST(EulerFromRotation, ReproducesMatrixAtGimbalLock) {
  for (const EulerOrder& order : AllOrders()) {
    for (double middle : {std::numbers::pi / 2, -std::numbers::pi / 2}) {
      const Eigen::Matrix3d r = RotationFromEuler({0.4, middle, -0.9}, order);
      const Eigen::Matrix3d back = RotationFromEuler(EulerFromRotation(r, order), order);
      EXPECT_TRUE(back.isApprox(r, 1e-9)) << order.ToString();
    }
  }
}

TEST(WrapAngle, MapsIntoHalfOpenInterval) {
  EXPECT_NEAR(WrapAngle(3 * std::numbers::pi), std::numbers::pi, 1e-12);
  EXPECT_NEAR(WrapAngle(-std::numbers::pi), std::numbers::pi, 1e-12);
  EXPECT_NEAR(WrapAngle(0.5 + 4 * std::numbers::pi), 0.5, 1e-12);
}

TEST(LogRotation, InvertsExp) {
  RandomStream random(2);
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::Vector3d v(random.Normal(), random.Normal(), random.Normal());
    v = v.normalized() * random.Uniform(0.0, 3.1);
    EXPECT_TRUE(LogRotation(ExpRotation(v)).isApprox(v, 1e-9));
  }
  EXPECT_NEAR(RotationAngleBetween(Eigen::Matrix3d::Identity(),
                                   AxisRotation(Axis::kY, 0.25)), 0.25, 1e-12);
}

TEST(RotationBetweenDirections, MapsFromOntoTo) {
  const Eigen::Vector3d from = Eigen::Vector3d(1, 2, 3).normalized();
  const Eigen::Vector3d to = Eigen::Vector3d(-1, 0.5, 0.2).normalized();
  EXPECT_TRUE((RotationBetweenDirections(from, to) * from).isApprox(to, 1e-12));
}

}  // namespace
}  // namespace markerless
