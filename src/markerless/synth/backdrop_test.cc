#include "markerless/synth/backdrop.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <numbers>
#include <thread>
#include <vector>

#include "markerless/image/video_io.h"
#include "markerless/util/error.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

using ::testing::HasSubstr;

constexpr double kPi = std::numbers::pi;

// A 4-camera ring with real-lens distortion (barrel + tangential), so every ray goes through
// the full lens model.
Rig DistortedRing(const Eigen::Vector3d& up = {0, 1, 0}, int width = 320, int height = 240) {
  RingRigOptions options;
  options.world_up = up;
  options.target = 0.9 * up.normalized();
  options.width = width;
  options.height = height;
  options.heights_m = {1.2, 2.6};
  options.start_angle_rad = 0.3;
  Rig rig = MakeRingRig(options);
  for (Camera& camera : rig.cameras) camera.distortion = {-0.18, 0.04, 0.0012, -0.0008, 0.0};
  return rig;
}

bool SameBytes(const Image<float, 3>& a, const Image<float, 3>& b) {
  return a.width == b.width && a.height == b.height && a.data.size() == b.data.size() &&
         std::memcmp(a.data.data(), b.data.data(), a.data.size() * sizeof(float)) == 0;
}

double MeanAbsDifference(const RgbImage& a, const RgbImage& b) {
  EXPECT_EQ(a.data.size(), b.data.size());
  if (a.data.size() != b.data.size() || a.data.empty()) return 1e9;
  double sum = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) sum += std::abs(int(a.data[i]) - int(b.data[i]));
  return sum / static_cast<double>(a.data.size());
}

// Fraction of 8x8 blocks of the luma whose standard deviation is at least min_std levels.
double TexturedBlockFraction(const RgbImage& image, double min_std) {
  int textured = 0, blocks = 0;
  for (int by = 0; by + 8 <= image.height; by += 8) {
    for (int bx = 0; bx + 8 <= image.width; bx += 8) {
      double sum = 0, sum2 = 0;
      for (int y = by; y < by + 8; ++y)
        for (int x = bx; x < bx + 8; ++x) {
          const std::uint8_t* p = image.pixel(x, y);
          const double luma = 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
          sum += luma;
          sum2 += luma * luma;
        }
      const double mean = sum / 64, variance = std::max(0.0, sum2 / 64 - mean * mean);
      textured += std::sqrt(variance) >= min_std;
      ++blocks;
    }
  }
  return static_cast<double>(textured) / blocks;
}

// Checks the floor points of every camera: on the plane up . x = 0 and projecting back to their
// own pixel (full lens model). Returns the number of floor pixels.
int CheckFloorPoints(const Backdrop& backdrop, const Rig& rig, const Eigen::Vector3d& up) {
  int count = 0;
  double worst_px = 0, worst_height = 0;
  for (int k = 0; k < rig.NumCameras(); ++k) {
    const Image<float, 3>& points = backdrop.FloorPoints(k);
    const Camera& camera = rig.cameras[k];
    EXPECT_EQ(points.width, camera.width);
    EXPECT_EQ(points.height, camera.height);
    for (int y = 0; y < points.height; ++y) {
      for (int x = 0; x < points.width; ++x) {
        const float* p = points.pixel(x, y);
        const bool finite = std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
        const bool all_nan = std::isnan(p[0]) && std::isnan(p[1]) && std::isnan(p[2]);
        EXPECT_TRUE(finite || all_nan) << "camera " << k << " pixel " << x << "," << y;
        if (!finite) continue;
        ++count;
        const Eigen::Vector3d point(p[0], p[1], p[2]);
        const double distance = (point - camera.CentreInWorld()).norm();
        worst_height = std::max(worst_height, std::abs(point.dot(up.normalized())) / distance);
        const auto pixel = camera.Project(point);
        EXPECT_TRUE(pixel.has_value());
        if (pixel) worst_px = std::max(worst_px, (*pixel - Eigen::Vector2d(x, y)).norm());
      }
    }
  }
  EXPECT_LT(worst_px, 1e-3);
  // Relative to the distance (float storage): |up . x| / |x - c| below float precision.
  EXPECT_LT(worst_height, 1e-6);
  return count;
}

// ---------------------------------------------------------------------------------------------
// Procedural scene

TEST(ProceduralScene, SameSeedIsBitIdenticalOtherSeedsDiffer) {
  const Rig rig = DistortedRing();
  ProceduralSceneOptions options;
  options.seed = 11;
  const ProceduralScene a(rig, options), b(rig, options);
  options.seed = 12;
  const ProceduralScene c(rig, options);
  ASSERT_EQ(a.NumCameras(), 4);
  RgbImage ia, ib, ic;
  for (int k = 0; k < 4; ++k) {
    a.Render(k, 0.0, &ia);
    b.Render(k, 0.0, &ib);
    c.Render(k, 0.0, &ic);
    EXPECT_EQ(ia, ib) << "camera " << k;
    EXPECT_TRUE(SameBytes(a.FloorPoints(k), b.FloorPoints(k)));
    EXPECT_GT(MeanAbsDifference(ia, ic), 5.0) << "camera " << k;
    // Static: any time gives the same image.
    a.Render(k, 12.345, &ib);
    EXPECT_EQ(ia, ib);
  }
}

TEST(ProceduralScene, CamerasSeeDifferentViews) {
  const Rig rig = DistortedRing();
  const ProceduralScene scene(rig, {});
  RgbImage first, other;
  scene.Render(0, 0, &first);
  for (int k = 1; k < 4; ++k) {
    scene.Render(k, 0, &other);
    EXPECT_GT(MeanAbsDifference(first, other), 5.0) << "camera " << k;
  }
}

TEST(ProceduralScene, RenderFromManyThreadsEqualsSerial) {
  const Rig rig = DistortedRing();
  const ProceduralScene scene(rig, {});
  std::vector<RgbImage> serial(4);
  for (int k = 0; k < 4; ++k) scene.Render(k, 0.5, &serial[k]);
  std::vector<std::vector<RgbImage>> results(6, std::vector<RgbImage>(4));
  std::vector<std::thread> threads;
  for (int t = 0; t < 6; ++t) {
    threads.emplace_back([&, t] {
      for (int repeat = 0; repeat < 5; ++repeat)
        for (int k = 0; k < 4; ++k) scene.Render((k + t) % 4, 0.1 * repeat, &results[t][(k + t) % 4]);
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (int t = 0; t < 6; ++t)
    for (int k = 0; k < 4; ++k) EXPECT_EQ(results[t][k], serial[k]) << "thread " << t << " camera " << k;
}

TEST(ProceduralScene, FloorPointsLieOnTheFloorAndProjectBack) {
  const Rig rig = DistortedRing();
  const ProceduralScene scene(rig, {});
  const int count = CheckFloorPoints(scene, rig, {0, 1, 0});
  EXPECT_GT(count, rig.NumCameras() * 320 * 240 / 5);  // the ring looks down at the floor
}

TEST(ProceduralScene, RaysGoingDownInsideTheRoomSeeTheFloorOthersDoNot) {
  const Rig rig = DistortedRing();
  const ProceduralScene scene(rig, {});
  const double half = scene.room_half_size_m();
  int checked_floor = 0, checked_other = 0;
  for (int k = 0; k < rig.NumCameras(); ++k) {
    const Camera& camera = rig.cameras[k];
    const Eigen::Vector3d origin = camera.CentreInWorld();
    const Image<float, 3>& points = scene.FloorPoints(k);
    for (int y = 0; y < camera.height; y += 3) {
      for (int x = 0; x < camera.width; x += 3) {
        const Eigen::Vector3d ray = camera.Unproject({double(x), double(y)}, 1.0) - origin;
        const bool has_floor = std::isfinite(points.pixel(x, y)[0]);
        if (ray.y() >= 0) {  // at or above the horizon: never floor
          EXPECT_FALSE(has_floor) << k << " " << x << "," << y;
          ++checked_other;
          continue;
        }
        const Eigen::Vector3d hit = origin + (-origin.y() / ray.y()) * ray;
        const double reach = std::max(std::abs(hit.x()), std::abs(hit.z()));
        if (reach < half - 1e-6) {  // the floor hit is inside the room: nothing is in front of it
          EXPECT_TRUE(has_floor) << k << " " << x << "," << y;
          ++checked_floor;
        } else if (reach > half + 1e-6) {  // the ray meets a wall first
          EXPECT_FALSE(has_floor) << k << " " << x << "," << y;
          ++checked_other;
        }
      }
    }
    // The bottom image row of a camera looking down at the volume is all floor.
    for (int x = 0; x < camera.width; ++x) EXPECT_TRUE(std::isfinite(points.pixel(x, camera.height - 1)[0]));
  }
  EXPECT_GT(checked_floor, 1000);
  EXPECT_GT(checked_other, 1000);
}

TEST(ProceduralScene, HasTextureAtSeveralScalesAndContrastScalesIt) {
  const Rig rig = DistortedRing({0, 1, 0}, 640, 480);
  const ProceduralScene scene(rig, {});
  ProceduralSceneOptions flat_options;
  flat_options.texture_contrast = 0;
  const ProceduralScene flat(rig, flat_options);
  RgbImage image, flat_image;
  for (int k = 0; k < rig.NumCameras(); ++k) {
    scene.Render(k, 0, &image);
    flat.Render(k, 0, &flat_image);
    // Fine scale: most 8x8 blocks have some grain; not a flat-shaded picture.
    EXPECT_GT(TexturedBlockFraction(image, 1.5), 0.6) << "camera " << k;
    // Edges: a good share of blocks hold strong structure (grout, frames, stripes).
    EXPECT_GT(TexturedBlockFraction(image, 12.0), 0.08) << "camera " << k;
    // Without texture only the shading gradients, the surface boundaries and edges remain.
    EXPECT_LT(TexturedBlockFraction(flat_image, 1.5), 0.5 * TexturedBlockFraction(image, 1.5))
        << "camera " << k;
  }
}

TEST(ProceduralScene, ZUpWorldGivesTheSameImagesAsTheRotatedYUpWorld) {
  // The ring presets and the scene pick the same floor axes for any up, so a Z-up world is the
  // Y-up one rotated: the images agree up to rounding.
  const Rig rig_y = DistortedRing({0, 1, 0});
  const Rig rig_z = DistortedRing({0, 0, 1});
  ProceduralSceneOptions options_y, options_z;
  options_z.world_up = {0, 0, 1};
  const ProceduralScene scene_y(rig_y, options_y), scene_z(rig_z, options_z);
  EXPECT_GT(CheckFloorPoints(scene_z, rig_z, {0, 0, 1}), 4 * 320 * 240 / 5);
  RgbImage a, b;
  for (int k = 0; k < 4; ++k) {
    scene_y.Render(k, 0, &a);
    scene_z.Render(k, 0, &b);
    EXPECT_LT(MeanAbsDifference(a, b), 0.05) << "camera " << k;
    // The bottom row looks down at the floor at z = 0.
    const Image<float, 3>& points = scene_z.FloorPoints(k);
    EXPECT_NEAR(points.pixel(160, 239)[2], 0.0, 1e-5);
  }
}

TEST(ProceduralScene, AnyUnitUpVector) {
  const Eigen::Vector3d up = Eigen::Vector3d(0.3, 0.9, -0.2).normalized();
  const Rig rig = DistortedRing(up);
  ProceduralSceneOptions options;
  options.world_up = up * 3.0;  // normalised internally
  const ProceduralScene scene(rig, options);
  EXPECT_GT(CheckFloorPoints(scene, rig, up), 4 * 320 * 240 / 5);
}

TEST(ProceduralScene, RoomGrowsAroundFarCameras) {
  RingRigOptions ring;
  ring.radius_m = 9.0;
  ring.width = 64;
  ring.height = 48;
  const Rig rig = MakeRingRig(ring);
  const ProceduralScene scene(rig, {});
  EXPECT_GE(scene.room_half_size_m(), 9.0);
  EXPECT_GT(CheckFloorPoints(scene, rig, {0, 1, 0}), 0);
}

TEST(ProceduralScene, BadInput) {
  const Rig rig = DistortedRing();
  ProceduralSceneOptions options;
  options.room_half_size_m = -1;
  EXPECT_THROW(ProceduralScene(rig, options), InvalidInputError);
  options = {};
  options.world_up = {0, 0, 0};
  EXPECT_THROW(ProceduralScene(rig, options), InvalidInputError);
  options = {};
  options.floor_tile_m = std::nan("");
  EXPECT_THROW(ProceduralScene(rig, options), InvalidInputError);
  EXPECT_THROW(ProceduralScene(Rig{}, {}), InvalidInputError);
  // A camera below the floor.
  Rig low = rig;
  low.cameras[2] = MakeLookAtCamera("cam3", 32, 24, 1.0, {0, -0.5, 3}, {0, 0.5, 0}, {0, 1, 0});
  try {
    ProceduralScene scene(low, {});
    FAIL() << "no error for a camera below the floor";
  } catch (const InvalidInputError& error) {
    EXPECT_THAT(error.what(), HasSubstr("cam3"));
  }
  const ProceduralScene scene(rig, {});
  RgbImage image;
  EXPECT_THROW(scene.Render(4, 0, &image), InvalidInputError);
  EXPECT_THROW(scene.FloorPoints(-1), InvalidInputError);
}

// ---------------------------------------------------------------------------------------------
// Specs

TEST(MakeBackdrop, ProceduralSpecs) {
  const Rig rig = DistortedRing({0, 1, 0}, 64, 48);
  ProceduralSceneOptions options;
  options.seed = 7;
  const ProceduralScene reference(rig, options);
  RgbImage expected, image;
  reference.Render(1, 0, &expected);
  MakeBackdrop("procedural", rig, 7, {0, 1, 0})->Render(1, 0, &image);
  EXPECT_EQ(image, expected);
  MakeBackdrop("procedural:7", rig, 99, {0, 1, 0})->Render(1, 0, &image);
  EXPECT_EQ(image, expected);
  MakeBackdrop("procedural:8", rig, 7, {0, 1, 0})->Render(1, 0, &image);
  EXPECT_NE(image, expected);
}

TEST(MakeBackdrop, BadSpecs) {
  const Rig rig = DistortedRing({0, 1, 0}, 64, 48);
  for (const char* spec : {"", "procedural:", "procedural:abc", "procedural:-3", "procedural:7x",
                           "Procedural", "video:", "clouds", "scene.png", "ring:4"}) {
    try {
      MakeBackdrop(spec, rig, 1, {0, 1, 0});
      ADD_FAILURE() << "no error for '" << spec << "'";
    } catch (const InvalidInputError& error) {
      EXPECT_THAT(error.what(), HasSubstr("procedural")) << spec;  // lists the accepted forms
    }
  }
}

TEST(MakeBackdrop, MissingOrBrokenVideoIsAnIoErrorNamingTheFile) {
  const Rig rig = DistortedRing({0, 1, 0}, 64, 48);
  const std::filesystem::path missing = testing::MakeTempDir() / "missing.mp4";
  for (const std::string& spec : {missing.string(), "video:" + missing.string()}) {
    try {
      MakeBackdrop(spec, rig, 1, {0, 1, 0});
      ADD_FAILURE() << "no error for " << spec;
    } catch (const IoError& error) {
      EXPECT_THAT(error.what(), HasSubstr("missing.mp4"));
    }
  }
  const std::filesystem::path garbage = testing::MakeTempDir() / "garbage.mp4";
  std::ofstream(garbage) << "this is not a video\n";
  EXPECT_THROW(MakeBackdrop(garbage.string(), rig, 1, {0, 1, 0}), IoError);
}

TEST(IsVideoPath, Extensions) {
  EXPECT_TRUE(IsVideoPath("a/b/demo.mp4"));
  EXPECT_TRUE(IsVideoPath("CLIP.MOV"));
  EXPECT_TRUE(IsVideoPath("x.webm"));
  EXPECT_FALSE(IsVideoPath(".mp4"));
  EXPECT_FALSE(IsVideoPath("demo.mp4.txt"));
  EXPECT_FALSE(IsVideoPath("procedural"));
}

// ---------------------------------------------------------------------------------------------
// Video backdrop on the real Sports2D video

std::filesystem::path DemoVideo() { return testing::SharedDataFile("sports2d/demo.mp4"); }

class VideoBackdropTest : public ::testing::Test {
 protected:
  static const Rig& TestRig() {
    static const Rig rig = DistortedRing({0, 1, 0}, 320, 240);
    return rig;
  }
  // Decoded once for the whole suite (decoding the 230 frames takes seconds).
  static const VideoBackdrop& Backdrop() {
    static const std::unique_ptr<VideoBackdrop> backdrop =
        std::make_unique<VideoBackdrop>(DemoVideo(), TestRig(), VideoBackdropOptions{});
    return *backdrop;
  }
};

TEST_F(VideoBackdropTest, DecodesTheWholeVideo) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const VideoBackdrop& backdrop = Backdrop();
  EXPECT_EQ(backdrop.video_width(), 1768);
  EXPECT_EQ(backdrop.video_height(), 994);
  EXPECT_EQ(backdrop.num_video_frames(), 230);
  EXPECT_NEAR(backdrop.video_frame_rate_hz(), 30.0, 1e-6);
  EXPECT_EQ(backdrop.NumCameras(), 4);
}

TEST_F(VideoBackdropTest, CropsStayInsideTheAllowedRegion) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const VideoBackdrop& backdrop = Backdrop();
  const FractionRect region = VideoBackdropOptions{}.allowed_region;
  const double x0 = region.x0 * 1768 - 0.5, x1 = region.x1 * 1768 - 0.5;
  const double y0 = region.y0 * 994 - 0.5, y1 = region.y1 * 994 - 0.5;
  std::vector<double> heights;
  for (int k = 0; k < backdrop.NumCameras(); ++k) {
    const VideoCropWindow& window = backdrop.crop_window(k);
    EXPECT_NEAR(window.crop_width / window.crop_height, 320.0 / 240.0, 1e-9);
    EXPECT_LE(std::abs(window.rotation_rad), 4.0 * kPi / 180.0 + 1e-12);
    EXPECT_GE(window.time_offset_s, 0.0);
    EXPECT_LE(window.time_offset_s, 3.0);
    heights.push_back(window.crop_height);
    for (const Eigen::Vector2d& corner : window.Corners()) {
      EXPECT_GE(corner.x(), x0) << "camera " << k;
      EXPECT_LE(corner.x(), x1) << "camera " << k;
      EXPECT_GE(corner.y(), y0) << "camera " << k;
      EXPECT_LE(corner.y(), y1) << "camera " << k;
    }
  }
  // Crops vary in size and time between cameras.
  EXPECT_GT(*std::max_element(heights.begin(), heights.end()) -
                *std::min_element(heights.begin(), heights.end()), 5.0);
  EXPECT_NE(backdrop.crop_window(0).time_offset_s, backdrop.crop_window(1).time_offset_s);
}

TEST_F(VideoBackdropTest, ImagesDifferBetweenCamerasAndOverTime) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const VideoBackdrop& backdrop = Backdrop();
  std::vector<RgbImage> at_zero(4);
  for (int k = 0; k < 4; ++k) {
    backdrop.Render(k, 0.0, &at_zero[k]);
    ASSERT_EQ(at_zero[k].width, 320);
    ASSERT_EQ(at_zero[k].height, 240);
  }
  for (int k = 1; k < 4; ++k) EXPECT_GT(MeanAbsDifference(at_zero[0], at_zero[k]), 8.0) << k;
  for (int k = 0; k < 4; ++k) {
    RgbImage later;
    backdrop.Render(k, 2.0, &later);  // 60 video frames later: leaves, light and exposure change
    EXPECT_GT(MeanAbsDifference(at_zero[k], later), 2.0) << k;
    // Consecutive video frames are close (the same view, a 30th of a second apart).
    RgbImage next;
    backdrop.Render(k, 1.0 / 30.0, &next);
    EXPECT_LT(MeanAbsDifference(at_zero[k], next), MeanAbsDifference(at_zero[k], later)) << k;
  }
}

TEST_F(VideoBackdropTest, PingPongLooping) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const VideoBackdrop& backdrop = Backdrop();
  const int n = backdrop.num_video_frames();
  const double fps = backdrop.video_frame_rate_hz();
  for (int k = 0; k < 2; ++k) {
    const double offset = backdrop.crop_window(k).time_offset_s;
    int previous = backdrop.FrameIndexAt(k, 0.0);
    EXPECT_EQ(previous, static_cast<int>(std::floor(offset * fps + 0.5)));
    bool saw_first = false, saw_last = false;
    // Three periods at 60 Hz: the index moves by at most one video frame per step, stays in
    // range, turns around at both ends.
    for (int step = 1; step < 3 * 2 * n * 2; ++step) {
      const int index = backdrop.FrameIndexAt(k, step / 60.0);
      EXPECT_GE(index, 0);
      EXPECT_LT(index, n);
      EXPECT_LE(std::abs(index - previous), 1) << "step " << step;
      saw_first |= index == 0;
      saw_last |= index == n - 1;
      previous = index;
    }
    EXPECT_TRUE(saw_first);
    EXPECT_TRUE(saw_last);
    // Periodic with period 2 (n - 1) frames; symmetric about the last frame.
    const double period_s = 2.0 * (n - 1) / fps;
    for (double t : {0.0, 0.7, 3.3}) {
      EXPECT_EQ(backdrop.FrameIndexAt(k, t), backdrop.FrameIndexAt(k, t + period_s));
      EXPECT_EQ(backdrop.FrameIndexAt(k, t), backdrop.FrameIndexAt(k, t - 2 * period_s));
    }
    const double last_s = (n - 1) / fps - offset;  // time at which camera k shows frame n - 1
    for (int d = 1; d < 5; ++d) {
      EXPECT_EQ(backdrop.FrameIndexAt(k, last_s - d / fps), n - 1 - d);
      EXPECT_EQ(backdrop.FrameIndexAt(k, last_s + d / fps), n - 1 - d);
      // So the pictures either side of the turn are identical.
      RgbImage before, after;
      backdrop.Render(k, last_s - d / fps, &before);
      backdrop.Render(k, last_s + d / fps, &after);
      EXPECT_EQ(before, after);
    }
  }
}

TEST_F(VideoBackdropTest, PixelsSampleTheVideoThroughTheDocumentedWarp) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const VideoBackdrop& backdrop = Backdrop();
  const int camera = 1;
  const int frame_index = backdrop.FrameIndexAt(camera, 0.0);
  VideoReader reader(DemoVideo());
  reader.Seek(frame_index);
  RgbImage frame;
  ASSERT_TRUE(reader.Read(&frame));
  RgbImage image;
  backdrop.Render(camera, 0.0, &image);
  const VideoCropWindow& window = backdrop.crop_window(camera);
  const double c = std::cos(window.rotation_rad), s = std::sin(window.rotation_rad);
  const double flip = window.flip ? -1.0 : 1.0;
  double sum = 0;
  int count = 0;
  for (int v = 5; v < 240; v += 17) {
    for (int u = 5; u < 320; u += 23) {
      const double lx = flip * (u - 159.5) * window.crop_width / 320;
      const double ly = (v - 119.5) * window.crop_height / 240;
      const Eigen::Vector2d p = window.centre + Eigen::Vector2d(c * lx - s * ly, s * lx + c * ly);
      // Bilinear sample of the full-resolution frame.
      const int x = static_cast<int>(std::floor(p.x())), y = static_cast<int>(std::floor(p.y()));
      const double fx = p.x() - x, fy = p.y() - y;
      for (int ch = 0; ch < 3; ++ch) {
        const double value = (1 - fy) * ((1 - fx) * frame.at(x, y, ch) + fx * frame.at(x + 1, y, ch)) +
                             fy * ((1 - fx) * frame.at(x, y + 1, ch) + fx * frame.at(x + 1, y + 1, ch));
        sum += std::abs(value - image.at(u, v, ch));
        ++count;
      }
    }
  }
  EXPECT_LT(sum / count, 1.5);  // OpenCV's bilinear weights are quantised to 1/32 pixel
}

TEST_F(VideoBackdropTest, RenderFromManyThreadsEqualsSerial) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const VideoBackdrop& backdrop = Backdrop();
  const std::vector<double> times = {0.0, 0.4, 1.9, 7.0, 12.5};
  std::vector<RgbImage> serial;
  for (int k = 0; k < 4; ++k)
    for (double t : times) backdrop.Render(k, t, &serial.emplace_back());
  std::vector<std::vector<RgbImage>> results(4);
  std::vector<std::thread> threads;
  for (int thread = 0; thread < 4; ++thread) {
    threads.emplace_back([&, thread] {
      for (int k = 0; k < 4; ++k)
        for (double t : times) backdrop.Render((k + thread) % 4, t, &results[thread].emplace_back());
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (int thread = 0; thread < 4; ++thread) {
    for (int k = 0; k < 4; ++k)
      for (std::size_t i = 0; i < times.size(); ++i)
        EXPECT_EQ(results[thread][k * times.size() + i],
                  serial[((k + thread) % 4) * times.size() + i]);
  }
}

TEST_F(VideoBackdropTest, FloorPointsAreTheInfiniteFloorBelowTheHorizon) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const VideoBackdrop& backdrop = Backdrop();
  const Rig& rig = TestRig();
  EXPECT_GT(CheckFloorPoints(backdrop, rig, {0, 1, 0}), 4 * 320 * 240 / 4);
  for (int k = 0; k < 4; ++k) {
    const Camera& camera = rig.cameras[k];
    const Image<float, 3>& points = backdrop.FloorPoints(k);
    for (int y = 0; y < 240; y += 7) {
      for (int x = 0; x < 320; x += 7) {
        const Eigen::Vector3d ray = camera.Unproject({double(x), double(y)}, 1.0) - camera.CentreInWorld();
        EXPECT_EQ(std::isfinite(points.pixel(x, y)[0]), ray.y() < 0) << k << " " << x << "," << y;
      }
    }
  }
}

TEST_F(VideoBackdropTest, SeedsRegionsAndWorkingWidth) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  // A second decode with other options: the left part of the frame, a small working width.
  VideoBackdropOptions options;
  options.seed = 5;
  options.allowed_region = {0.0, 0.0, 0.25, 0.5};
  options.max_working_width = 200;
  options.allow_flip = false;
  options.max_rotation_deg = 0;
  const VideoBackdrop backdrop(DemoVideo(), TestRig(), options);
  EXPECT_NE(backdrop.crop_window(0).centre, Backdrop().crop_window(0).centre);
  for (int k = 0; k < 4; ++k) {
    const VideoCropWindow& window = backdrop.crop_window(k);
    EXPECT_FALSE(window.flip);
    EXPECT_EQ(window.rotation_rad, 0.0);
    for (const Eigen::Vector2d& corner : window.Corners()) {
      EXPECT_GE(corner.x(), -0.5);
      EXPECT_LE(corner.x(), 0.25 * 1768 - 0.5);
      EXPECT_GE(corner.y(), -0.5);
      EXPECT_LE(corner.y(), 0.5 * 994 - 0.5);
    }
  }
  // Same options, same result (the decode is deterministic too).
  const VideoBackdrop again(DemoVideo(), TestRig(), options);
  RgbImage a, b;
  for (int k = 0; k < 4; ++k) {
    backdrop.Render(k, 1.5, &a);
    again.Render(k, 1.5, &b);
    EXPECT_EQ(a, b);
  }
}

TEST_F(VideoBackdropTest, BadOptions) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  VideoBackdropOptions options;
  options.allowed_region = {0.5, 0.0, 0.4, 1.0};
  EXPECT_THROW(VideoBackdrop(DemoVideo(), TestRig(), options), InvalidInputError);
  options = {};
  options.min_crop_fraction = 0.8;
  options.max_crop_fraction = 0.5;
  EXPECT_THROW(VideoBackdrop(DemoVideo(), TestRig(), options), InvalidInputError);
  options = {};
  options.max_working_width = 0;
  EXPECT_THROW(VideoBackdrop(DemoVideo(), TestRig(), options), InvalidInputError);
}

}  // namespace
}  // namespace markerless
