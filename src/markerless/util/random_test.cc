#include "markerless/util/random.h"

#include <cmath>

#include <gtest/gtest.h>

namespace markerless {
namespace {

TEST(RandomStream, SameSeedAndStreamGiveSameSequence) {
  RandomStream a(7, 3), b(7, 3);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.Normal(), b.Normal());
}

TEST(RandomStream, DifferentStreamsDiffer) {
  RandomStream a(7, 3), b(7, 4);
  int equal = 0;
  for (int i = 0; i < 100; ++i) equal += a.Uniform() == b.Uniform();
  EXPECT_LT(equal, 2);
}

TEST(RandomStream, NormalHasUnitMoments) {
  RandomStream stream(11);
  double sum = 0, sum_sq = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = stream.Normal();
    sum += x;
    sum_sq += x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum_sq / n, 1.0, 0.01);
}

TEST(RandomStream, UniformInRange) {
  RandomStream stream(5);
  for (int i = 0; i < 10000; ++i) {
    const double u = stream.Uniform(-2.0, 3.0);
    ASSERT_GE(u, -2.0);
    ASSERT_LT(u, 3.0);
    ASSERT_LT(stream.Index(7), 7u);
  }
}

}  // namespace
}  // namespace markerless
