#include "markerless/track/observation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/skinning.h"
#include "markerless/camera/rig.h"
#include "markerless/render/silhouette.h"
#include "markerless/util/allocation_counter.h"
#include "markerless/util/error.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

using ::testing::HasSubstr;

Camera TestCamera(int width, int height) {
  Camera camera = MakePresetRig("ring:4", width, height).cameras[1];
  return camera;
}

// A filled ellipse plus a hole and a speck, at full resolution.
BitMask EllipseMask(int width, int height) {
  BitMask mask(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double u = (x - 0.45 * width) / (0.2 * width), v = (y - 0.5 * height) / (0.35 * height);
      if (u * u + v * v <= 1.0) mask.Set(x, y);
    }
  return mask;
}

TEST(ObservationTest, DownsampleFactor) {
  EXPECT_EQ(TrackingDownsampleFactor(TestCamera(640, 480), 160), 4);
  EXPECT_EQ(TrackingDownsampleFactor(TestCamera(160, 120), 160), 1);
  EXPECT_EQ(TrackingDownsampleFactor(TestCamera(100, 50), 160), 1);
  EXPECT_EQ(TrackingDownsampleFactor(TestCamera(1920, 1080), 160), 12);
  EXPECT_EQ(TrackingDownsampleFactor(TestCamera(1000, 1000), 160), 6);  // round(6.25)
  EXPECT_EQ(TrackingDownsampleFactor(TestCamera(480, 640), 160), 4);    // longer side
  EXPECT_THROW(TrackingDownsampleFactor(TestCamera(640, 480), 0), InvalidInputError);
}

TEST(ObservationTest, TrackingCameraMatchesTheDownsampledGrid) {
  const Camera full = TestCamera(643, 481);
  const Camera coarse = TrackingCamera(full, 4);
  EXPECT_EQ(coarse.width, 161);  // ceil
  EXPECT_EQ(coarse.height, 121);
  EXPECT_EQ(coarse.name, full.name);
  // A point at fine pixel u lands at coarse (u + 0.5) / f - 0.5: the centre of fine pixels
  // 0..3 (u = 1.5) is the centre of coarse pixel 0.
  RandomStream random(5);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d point(random.Uniform(-0.5, 0.5), random.Uniform(0, 1.8),
                                random.Uniform(-0.5, 0.5));
    const Eigen::Vector2d u_full = *full.Project(point);
    const Eigen::Vector2d u_coarse = *coarse.Project(point);
    EXPECT_NEAR(u_coarse.x(), (u_full.x() + 0.5) / 4 - 0.5, 1e-9);
    EXPECT_NEAR(u_coarse.y(), (u_full.y() + 0.5) / 4 - 0.5, 1e-9);
  }
  EXPECT_THROW(TrackingCamera(full, 0), InvalidInputError);
}

// Rendering at full resolution and downsampling agrees with rendering through TrackingCamera
// except for pixels along the edge.
TEST(ObservationTest, RenderThenDownsampleMatchesTrackingCameraRender) {
  const Skeleton skeleton = MakeSampleHumanoid();
  ProceduralBodyOptions body_options;
  body_options.voxel_size_m = 0.04;
  const BodyModel body = MakeProceduralBody(skeleton, body_options);
  const SkinningModel model(body);
  SkinningScratch skin(model);
  Eigen::VectorXd frame = skeleton.RestFrame();
  PoseSkin(model, frame, &skin);
  SilhouetteRenderer renderer;
  for (const Camera& full : MakePresetRig("ring:4", 640, 480).cameras) {
    BitMask full_mask, coarse_render, boundary;
    renderer.Render(full, skin.vertices, model.triangles(), &full_mask);
    ViewObservation view;
    PrepareViewObservation(full, full_mask, {}, &view);
    ASSERT_EQ(view.factor, 4);
    renderer.Render(view.camera, skin.vertices, model.triangles(), &coarse_render);
    ASSERT_EQ(coarse_render.width(), view.mask.width());
    ASSERT_EQ(coarse_render.height(), view.mask.height());
    const std::int64_t mismatch = CountXor(coarse_render, view.mask);
    EXPECT_GT(view.area, 150);
    EXPECT_LT(mismatch, 0.1 * view.area) << full.name;
    // Every mismatching pixel touches (8-neighbourhood) both a set and a clear pixel of the
    // coarse render: it lies on the edge.
    for (int y = 0; y < view.mask.height(); ++y)
      for (int x = 0; x < view.mask.width(); ++x) {
        if (coarse_render.Get(x, y) == view.mask.Get(x, y)) continue;
        bool set = false, clear = false;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int nx = x + dx, ny = y + dy;
            const bool value = nx >= 0 && ny >= 0 && nx < coarse_render.width() &&
                               ny < coarse_render.height() && coarse_render.Get(nx, ny);
            (value ? set : clear) = true;
          }
        EXPECT_TRUE(set && clear) << full.name << " pixel " << x << "," << y;
      }
    // A camera off by the naive principal point cx / f (3/8 px) agrees worse.
    Camera naive = view.camera;
    naive.cx = full.cx / 4;
    naive.cy = full.cy / 4;
    BitMask naive_render;
    renderer.Render(naive, skin.vertices, model.triangles(), &naive_render);
    EXPECT_GT(CountXor(naive_render, view.mask), mismatch) << full.name;
  }
}

TEST(ObservationTest, PreparesMaskAreaContourDistanceAndTruncation) {
  const Camera full = TestCamera(640, 480);
  const BitMask full_mask = EllipseMask(640, 480);
  ObservationOptions options;
  ViewObservation view;
  PrepareViewObservation(full, full_mask, options, &view);
  EXPECT_EQ(view.camera_name, full.name);
  EXPECT_EQ(view.factor, 4);
  EXPECT_EQ(view.camera.width, 160);
  EXPECT_EQ(view.camera.height, 120);
  EXPECT_EQ(view.mask, DownsampleMask(full_mask, 4));
  EXPECT_EQ(view.area, view.mask.Count());
  EXPECT_TRUE(view.usable);
  EXPECT_FLOAT_EQ(view.truncation_px, 0.25f * std::sqrt(static_cast<float>(view.area)));
  BitMask contour;
  ExtractOuterContour(view.mask, &contour);
  ASSERT_EQ(view.edge_distance.size(), 160u * 120u);
  // Brute force distance to the outer contour at a sample of pixels.
  for (int y = 0; y < 120; y += 7)
    for (int x = 0; x < 160; x += 5) {
      double best = std::numeric_limits<double>::infinity();
      for (int sy = 0; sy < 120; ++sy)
        for (int sx = 0; sx < 160; ++sx)
          if (contour.Get(sx, sy)) best = std::min(best, std::hypot(x - sx, y - sy));
      ASSERT_NEAR(view.edge_distance[y * 160 + x], best, 1e-4) << x << "," << y;
      if (contour.Get(x, y)) EXPECT_EQ(view.edge_distance[y * 160 + x], 0.0f);
    }

  // The 0/255 image path gives the same observation.
  GrayImage gray = MaskToGray(full_mask);
  for (std::uint8_t& value : gray.data) value = value ? 200 : 127;  // threshold 128
  ViewObservation from_gray;
  PrepareViewObservation(full, gray, options, &from_gray);
  EXPECT_EQ(from_gray.mask, view.mask);
  EXPECT_EQ(from_gray.edge_distance, view.edge_distance);
  EXPECT_EQ(from_gray.truncation_px, view.truncation_px);

  // Small masks: tau is at least 2 px.
  BitMask speck(640, 480);
  for (int y = 100; y < 108; ++y)
    for (int x = 200; x < 208; ++x) speck.Set(x, y);
  PrepareViewObservation(full, speck, options, &view);
  EXPECT_EQ(view.area, 4);
  EXPECT_EQ(view.truncation_px, 2.0f);
}

TEST(ObservationTest, EmptyMaskIsUnusable) {
  const Camera full = TestCamera(320, 240);
  FrameObservations frame;
  frame.views.resize(3);
  PrepareViewObservation(full, EllipseMask(320, 240), {}, &frame.views[0]);
  PrepareViewObservation(full, BitMask(320, 240), {}, &frame.views[1]);
  PrepareViewObservation(full, EllipseMask(320, 240), {}, &frame.views[2]);
  EXPECT_FALSE(frame.views[1].usable);
  EXPECT_EQ(frame.views[1].area, 0);
  EXPECT_EQ(frame.views[1].edge_distance.size(), 160u * 120u);
  EXPECT_EQ(frame.NumUsable(), 2);
  // Refreshing a usable view with an empty mask makes it unusable.
  PrepareViewObservation(full, BitMask(320, 240), {}, &frame.views[0]);
  EXPECT_EQ(frame.NumUsable(), 1);
}

TEST(ObservationTest, BadInputNamesTheCamera) {
  Camera full = TestCamera(640, 480);
  full.name = "left_cam";
  ViewObservation view;
  try {
    PrepareViewObservation(full, BitMask(320, 240), {}, &view);
    FAIL() << "no throw";
  } catch (const InvalidInputError& error) {
    EXPECT_THAT(error.what(), HasSubstr("left_cam"));
    EXPECT_THAT(error.what(), HasSubstr("320x240"));
  }
  try {
    PrepareViewObservation(full, GrayImage(640, 479), {}, &view);
    FAIL() << "no throw";
  } catch (const InvalidInputError& error) {
    EXPECT_THAT(error.what(), HasSubstr("left_cam"));
  }
  GrayImage inconsistent(640, 480);
  inconsistent.data.pop_back();
  EXPECT_THROW(PrepareViewObservation(full, inconsistent, {}, &view), InvalidInputError);
  ObservationOptions bad;
  bad.contour_truncation = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(bad.Check());
  EXPECT_THROW(PrepareViewObservation(full, BitMask(640, 480), bad, &view), InvalidInputError);
  bad = {};
  bad.tracking_size = 0;
  std::string why;
  EXPECT_FALSE(bad.Check(&why));
  EXPECT_THAT(why, HasSubstr("tracking_size"));
  Camera broken = full;
  broken.fx = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(PrepareViewObservation(broken, BitMask(640, 480), {}, &view), InvalidInputError);
}

TEST(ObservationTest, NoAllocationOnceWarm) {
  const Camera full = TestCamera(640, 480);
  const BitMask mask_a = EllipseMask(640, 480);
  BitMask mask_b = mask_a;
  for (int y = 0; y < 480; ++y) mask_b.Row(y)[2] = 0;  // a different frame
  GrayImage gray = MaskToGray(mask_b);
  ViewObservation view;
  PrepareViewObservation(full, mask_a, {}, &view);
  PrepareViewObservation(full, gray, {}, &view);
  const testing::AllocationCountScope scope;
  PrepareViewObservation(full, mask_b, {}, &view);
  PrepareViewObservation(full, gray, {}, &view);
  PrepareViewObservation(full, mask_a, {}, &view);
  EXPECT_EQ(scope.count(), 0);
}

}  // namespace
}  // namespace markerless
