#include "markerless/image/image.h"

#include <gtest/gtest.h>

namespace markerless {
namespace {

TEST(Image, LayoutIsRowMajorWithInterleavedChannels) {
  RgbImage image(4, 3);
  ASSERT_EQ(image.data.size(), 4u * 3u * 3u);
  EXPECT_TRUE(image.IsConsistent());
  image.at(2, 1, 0) = 10;
  image.at(2, 1, 1) = 20;
  image.at(2, 1, 2) = 30;
  const std::size_t base = (1 * 4 + 2) * 3;
  EXPECT_EQ(image.data[base + 0], 10);
  EXPECT_EQ(image.data[base + 1], 20);
  EXPECT_EQ(image.data[base + 2], 30);
  EXPECT_EQ(image.pixel(2, 1), image.data.data() + base);
  FloatImage depth(5, 2, 1.5f);
  EXPECT_EQ(depth.at(4, 1), 1.5f);
  depth.at(4, 1) = 2.0f;
  EXPECT_EQ(depth.data.back(), 2.0f);
}

TEST(Image, ContainsFillAndEquality) {
  GrayImage a(3, 2, 7);
  EXPECT_TRUE(a.Contains(0, 0));
  EXPECT_TRUE(a.Contains(2, 1));
  EXPECT_FALSE(a.Contains(3, 0));
  EXPECT_FALSE(a.Contains(0, 2));
  EXPECT_FALSE(a.Contains(-1, 0));
  EXPECT_EQ(a.NumPixels(), 6u);
  GrayImage b(3, 2);
  EXPECT_NE(a, b);
  b.Fill(7);
  EXPECT_EQ(a, b);
  EXPECT_TRUE(GrayImage().empty());
  EXPECT_FALSE(a.empty());
  a.data.pop_back();
  EXPECT_FALSE(a.IsConsistent());
}

}  // namespace
}  // namespace markerless
