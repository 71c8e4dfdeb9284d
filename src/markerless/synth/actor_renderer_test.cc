#include "markerless/synth/actor_renderer.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <thread>

#include "markerless/body/body_builders.h"
#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skinning.h"
#include "markerless/render/mesh_painter.h"
#include "markerless/render/silhouette.h"
#include "markerless/util/error.h"

namespace markerless {
namespace {

constexpr double kPi = std::numbers::pi;
const Eigen::Vector3d kUp(0, 1, 0);

// A flat-colour backdrop over an infinite floor y = 0: FloorPoints are the ray/floor
// intersections of the pixels whose rays go down (computed here, independently of the synth
// backdrops), NaN elsewhere.
class FlatBackdrop final : public Backdrop {
 public:
  FlatBackdrop(const Rig& rig, std::array<std::uint8_t, 3> colour) : colour_(colour) {
    for (const Camera& camera : rig.cameras) {
      Image<float, 3> points(camera.width, camera.height, std::numeric_limits<float>::quiet_NaN());
      const Eigen::Vector3d centre = camera.CentreInWorld();
      const Eigen::Matrix3d world_from_cam = camera.cam_from_world.linear().transpose();
      for (int y = 0; y < camera.height; ++y) {
        for (int x = 0; x < camera.width; ++x) {
          const Eigen::Vector2d n = camera.PixelToNormalized(Eigen::Vector2d(x, y));
          const Eigen::Vector3d ray = world_from_cam * Eigen::Vector3d(n.x(), n.y(), 1.0);
          const double t = -kUp.dot(centre) / kUp.dot(ray);
          if (!(t > 0.0)) continue;
          const Eigen::Vector3d p = centre + t * ray;
          for (int c = 0; c < 3; ++c) points.at(x, y, c) = static_cast<float>(p[c]);
        }
      }
      floor_.push_back(std::move(points));
      sizes_.emplace_back(camera.width, camera.height);
    }
  }
  void Render(int camera_index, double, RgbImage* image) const override {
    const auto [w, h] = sizes_[camera_index];
    if (image->width != w || image->height != h) *image = RgbImage(w, h);
    for (std::size_t p = 0; p < image->NumPixels(); ++p)
      for (int c = 0; c < 3; ++c) image->data[3 * p + c] = colour_[c];
  }
  const Image<float, 3>& FloorPoints(int camera_index) const override {
    return floor_[camera_index];
  }
  int NumCameras() const override { return static_cast<int>(floor_.size()); }

 private:
  std::array<std::uint8_t, 3> colour_;
  std::vector<Image<float, 3>> floor_;
  std::vector<std::pair<int, int>> sizes_;
};

// The sample humanoid with a procedural body, walking; cameras around the actor at one frame.
struct Scene {
  Skeleton skeleton;
  BodyModel body;
  Motion motion;
  std::unique_ptr<SkinningModel> model;
  int frame = 25;
  std::vector<Eigen::Vector3f> vertices;  // posed at `frame`
  JointTransforms world_from_joint;
  Eigen::Vector3d centre;  // of the posed vertices' bounding box
};

const Scene& GetScene() {
  static const Scene* scene = [] {
    auto* s = new Scene;
    s->skeleton = MakeSampleHumanoid();
    ProceduralBodyOptions body_options;
    body_options.voxel_size_m = 0.02;
    s->body = MakeProceduralBody(s->skeleton, body_options);
    s->motion = MakeWalkMotion(s->skeleton);
    s->model = std::make_unique<SkinningModel>(s->body);
    SkinningScratch scratch(*s->model);
    PoseSkin(*s->model, s->motion.Frame(s->frame), &scratch);
    s->vertices = scratch.vertices;
    s->world_from_joint = scratch.world_from_joint;
    Eigen::Vector3f low = Eigen::Vector3f::Constant(1e9f), high = -low;
    for (const Eigen::Vector3f& v : s->vertices) {
      low = low.cwiseMin(v);
      high = high.cwiseMax(v);
    }
    s->centre = (0.5f * (low + high)).cast<double>();
    return s;
  }();
  return *scene;
}

std::vector<Eigen::Vector3f> PosedVertices(int frame) {
  const Scene& scene = GetScene();
  SkinningScratch scratch(*scene.model);
  PoseSkin(*scene.model, scene.motion.Frame(frame), &scratch);
  return scratch.vertices;
}

// Front (+Z side, the actor faces +Z), left side, back, and a high view; all aim at the actor.
Rig MakeTestRig(int width, int height) {
  const Eigen::Vector3d c = GetScene().centre;
  const Eigen::Vector3d target(c.x(), 0.9, c.z());
  const double fov = 55.0 * kPi / 180.0;
  Rig rig;
  rig.cameras.push_back(
      MakeLookAtCamera("front", width, height, fov, target + Eigen::Vector3d(0.3, 0.7, 3.5), target, kUp));
  rig.cameras.push_back(
      MakeLookAtCamera("side", width, height, fov, target + Eigen::Vector3d(3.5, 0.5, 0.6), target, kUp));
  rig.cameras.push_back(
      MakeLookAtCamera("back", width, height, fov, target + Eigen::Vector3d(-0.4, 0.7, -3.5), target, kUp));
  rig.cameras.push_back(
      MakeLookAtCamera("high", width, height, fov, target + Eigen::Vector3d(-2.5, 2.3, 2.0), target, kUp));
  return rig;
}

FrameRenderOptions ExactOptions() {
  FrameRenderOptions options;
  options.sensor.noise_sigma = 0.0;
  options.sensor.gain_flicker_sigma = 0.0;
  options.sensor.blur_sigma_px = 0.0;
  return options;
}

BitMask CoverageOf(const MeshRaster& raster) {
  BitMask mask(raster.triangle.width, raster.triangle.height);
  for (int y = 0; y < mask.height(); ++y)
    for (int x = 0; x < mask.width(); ++x)
      if (raster.triangle.at(x, y) >= 0) mask.Set(x, y);
  return mask;
}

std::uint8_t Quantise(double v) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 255.0)));
}

TEST(ActorRenderer, GroundTruthMaskEqualsSilhouetteRendererAndRasterCoverage) {
  const Scene& scene = GetScene();
  Rig rig = MakeTestRig(320, 240);
  // A mildly distorted camera, one so close that part of the body is behind it (near-plane
  // clipping), and one that sees the actor cut by the image border.
  Camera distorted = rig.cameras[0];
  distorted.name = "distorted";
  distorted.distortion = {-0.12, 0.03, 0.001, -0.001, 0.0};
  rig.cameras.push_back(distorted);
  const Eigen::Vector3d torso(scene.centre.x(), 1.1, scene.centre.z());
  rig.cameras.push_back(MakeLookAtCamera("inside", 320, 240, 100.0 * kPi / 180.0,
                                         torso + Eigen::Vector3d(0.05, 0.1, 0.0),
                                         torso + Eigen::Vector3d(0.0, -0.3, 1.0), kUp));
  rig.cameras.push_back(MakeLookAtCamera("border", 320, 240, 40.0 * kPi / 180.0,
                                         torso + Eigen::Vector3d(0.0, 0.0, 3.0),
                                         torso + Eigen::Vector3d(0.6, 0.3, 0.0), kUp));
  const FlatBackdrop backdrop(rig, {90, 200, 90});
  const ActorFrameRenderer renderer(scene.body, rig, backdrop, kUp, FrameRenderOptions{});
  SilhouetteRenderer silhouette;
  std::int64_t total_differ = 0;
  for (int frame : {0, 25, 70}) {
    const std::vector<Eigen::Vector3f> vertices = PosedVertices(frame);
    for (int c = 0; c < rig.NumCameras(); ++c) {
      SCOPED_TRACE(rig.cameras[c].name + " frame " + std::to_string(frame));
      RandomStream random(3, c);
      RgbImage colour;
      BitMask mask;
      renderer.Render(c, frame / 60.0, vertices, 1.0, random, &colour, &mask);
      ASSERT_EQ(mask.width(), 320);
      ASSERT_EQ(mask.height(), 240);
      if (rig.cameras[c].name == "inside") {
        // Placed in the torso at frame 25: surrounded by the (clipped) surface there.
        if (frame == 25) {
          EXPECT_GT(mask.Count(), 320 * 240 / 2);
        }
      } else {
        EXPECT_GT(mask.Count(), 500);
        EXPECT_LT(mask.Count(), 320 * 240);
      }
      BitMask reference;
      silhouette.Render(rig.cameras[c], vertices, scene.body.skin.triangles, &reference);
      EXPECT_EQ(CountXor(mask, reference), 0);
      EXPECT_TRUE(mask == reference);
      // RasterizeMesh snaps vertices to 1/256 px, the silhouette renderer to 1/16384 px: they may
      // only disagree where a pixel centre is within a few 1e-3 px of a projected edge.
      PaintOptions paint;
      paint.near_m = renderer.options().near_m;
      const BitMask coverage = CoverageOf(RasterizeMesh(rig.cameras[c], vertices, scene.body.skin.triangles, paint));
      const std::int64_t differ = CountXor(mask, coverage);
      EXPECT_LE(differ, 6);
      total_differ += differ;
      if (differ == 0) continue;
      std::vector<std::vector<Eigen::Vector2d>> polygons;
      silhouette.ProjectedPolygons(rig.cameras[c], vertices, scene.body.skin.triangles, &polygons);
      for (int y = 0; y < mask.height(); ++y) {
        for (int x = 0; x < mask.width(); ++x) {
          if (mask.Get(x, y) == coverage.Get(x, y)) continue;
          const Eigen::Vector2d p(x, y);
          double nearest = std::numeric_limits<double>::infinity();
          for (const std::vector<Eigen::Vector2d>& polygon : polygons) {
            for (std::size_t k = 0; k < polygon.size(); ++k) {
              const Eigen::Vector2d a = polygon[k], b = polygon[(k + 1) % polygon.size()];
              const double s = std::clamp((p - a).dot(b - a) / std::max(1e-300, (b - a).squaredNorm()), 0.0, 1.0);
              nearest = std::min(nearest, (p - (a + s * (b - a))).norm());
            }
          }
          EXPECT_LT(nearest, 5e-3) << "pixel " << x << " " << y;
        }
      }
    }
  }
  std::printf("mask vs RasterizeMesh coverage: %lld pixels differ in %d images\n",
              static_cast<long long>(total_differ), 3 * rig.NumCameras());
}

TEST(ActorRenderer, ExactCompositingWithoutSensorEffects) {
  const Scene& scene = GetScene();
  const Rig rig = MakeTestRig(320, 240);
  const FlatBackdrop backdrop(rig, {90, 200, 90});
  FrameRenderOptions options = ExactOptions();
  options.shadows.enabled = false;
  const ActorFrameRenderer renderer(scene.body, rig, backdrop, kUp, options);
  const Eigen::Vector3d light = options.appearance.light_direction_world.normalized();
  for (double gain : {1.0, 0.8}) {
    for (int c = 0; c < rig.NumCameras(); ++c) {
      const Camera& camera = rig.cameras[c];
      RandomStream random(1, c);
      RgbImage colour;
      BitMask mask;
      renderer.Render(c, 0.0, scene.vertices, gain, random, &colour, &mask);
      PaintOptions paint;
      const MeshRaster raster = RasterizeMesh(camera, scene.vertices, scene.body.skin.triangles, paint);
      const Eigen::Vector3d light_in_view = camera.cam_from_world.linear() * light;
      int mismatches = 0, actor_pixels = 0, outline_pixels = 0;
      for (int y = 0; y < camera.height; ++y) {
        for (int x = 0; x < camera.width; ++x) {
          const int t = raster.triangle.at(x, y);
          if (mask.Get(x, y) != (t >= 0)) {
            ++outline_pixels;  // the rasterisers' snapping differs (see the test above)
            continue;
          }
          for (int ch = 0; ch < 3; ++ch) {
            double expected;
            if (t < 0) {
              expected = gain * (ch == 1 ? 200.0 : 90.0);
            } else {
              const float* n = raster.normal.pixel(x, y);
              const double lambert =
                  std::max(0.0, n[0] * light_in_view.x() + n[1] * light_in_view.y() + n[2] * light_in_view.z());
              expected = gain * 255.0 * renderer.triangle_albedo()[t][ch] *
                         (options.appearance.ambient + options.appearance.diffuse * lambert);
            }
            const int difference = std::abs(int{colour.at(x, y, ch)} - int{Quantise(expected)});
            ASSERT_LE(difference, 1) << x << " " << y << " " << ch;
            if (t < 0) {
              ASSERT_EQ(difference, 0);  // the backdrop passes through unchanged
            }
            mismatches += difference;
          }
          actor_pixels += t >= 0;
        }
      }
      EXPECT_GT(actor_pixels, 500);
      EXPECT_LE(outline_pixels, 6);
      EXPECT_LE(mismatches, actor_pixels * 3 / 100);  // rounding ties of float vs double only
    }
  }
}

TEST(ActorRenderer, ActorPixelsDifferFromTheBackground) {
  const Scene& scene = GetScene();
  const Rig rig = MakeTestRig(320, 240);
  const FlatBackdrop backdrop(rig, {90, 200, 90});
  FrameRenderOptions exact = ExactOptions();
  exact.shadows.enabled = false;
  const ActorFrameRenderer exact_renderer(scene.body, rig, backdrop, kUp, exact);
  const ActorFrameRenderer default_renderer(scene.body, rig, backdrop, kUp, FrameRenderOptions{});
  for (int c = 0; c < rig.NumCameras(); ++c) {
    RandomStream random(5, c);
    RgbImage colour;
    BitMask mask;
    exact_renderer.Render(c, 0.0, scene.vertices, 1.0, random, &colour, &mask);
    for (int y = 0; y < colour.height; ++y) {
      for (int x = 0; x < colour.width; ++x) {
        const bool background =
            colour.at(x, y, 0) == 90 && colour.at(x, y, 1) == 200 && colour.at(x, y, 2) == 90;
        ASSERT_EQ(background, !mask.Get(x, y)) << x << " " << y;
      }
    }
    // With noise, blur and shadows: the actor still stands out (green drops by > 20 levels).
    default_renderer.Render(c, 0.0, scene.vertices, 1.0, random, &colour, &mask);
    std::int64_t inside = 0, inside_distinct = 0;
    for (int y = 0; y < colour.height; ++y) {
      for (int x = 0; x < colour.width; ++x) {
        if (!mask.Get(x, y)) continue;
        ++inside;
        inside_distinct += colour.at(x, y, 1) < 180;
      }
    }
    EXPECT_GT(inside_distinct, inside * 97 / 100);
  }
}

TEST(ActorRenderer, ShadowDarkensTheFloorNearTheFeetAwayFromTheLight) {
  const Scene& scene = GetScene();
  const Rig rig = MakeTestRig(320, 240);
  const FlatBackdrop backdrop(rig, {160, 160, 160});
  FrameRenderOptions lit = ExactOptions();
  lit.shadows.enabled = false;
  FrameRenderOptions shadowed = ExactOptions();
  const ActorFrameRenderer lit_renderer(scene.body, rig, backdrop, kUp, lit);
  const ActorFrameRenderer shadow_renderer(scene.body, rig, backdrop, kUp, shadowed);
  const Eigen::Vector3d light = shadowed.appearance.light_direction_world.normalized();
  const Eigen::Vector3d light_horizontal = (light - light.dot(kUp) * kUp).normalized();
  // Where the feet are: the lowest 10 cm of the posed body, on the floor.
  Eigen::Vector3d feet = Eigen::Vector3d::Zero();
  int num_feet = 0;
  for (const Eigen::Vector3f& v : scene.vertices) {
    if (v.y() < 0.1f) {
      feet += Eigen::Vector3d(v.x(), 0.0, v.z());
      ++num_feet;
    }
  }
  ASSERT_GT(num_feet, 10);
  feet /= num_feet;
  // How far the feet reach towards the light; the shadow may start there, blurred by softness.
  double feet_reach = 0.0;
  for (const Eigen::Vector3f& v : scene.vertices)
    if (v.y() < 0.1f) feet_reach = std::max(feet_reach, (v.cast<double>() - feet).dot(light_horizontal));
  const double light_side_limit = feet_reach + 3.0 * shadowed.shadows.softness_m + 0.03;
  EXPECT_LT(light_side_limit, 0.6);
  // The shadow of the body's centre: projected along the light onto the floor.
  const Eigen::Vector3d centre_shadow = scene.centre - scene.centre.y() / light.y() * light;
  ASSERT_LT((centre_shadow - feet).dot(light_horizontal), -0.4);
  int cameras_seeing_centre_shadow = 0;
  for (int c = 0; c < rig.NumCameras(); ++c) {
    SCOPED_TRACE(rig.cameras[c].name);
    RandomStream r1(1, c), r2(1, c);
    RgbImage with, without;
    BitMask mask_with, mask_without;
    shadow_renderer.Render(c, 0.0, scene.vertices, 1.0, r1, &with, &mask_with);
    lit_renderer.Render(c, 0.0, scene.vertices, 1.0, r2, &without, &mask_without);
    ASSERT_TRUE(mask_with == mask_without);  // shadows never change the actor's coverage
    const Image<float, 3>& floor = backdrop.FloorPoints(c);
    int darkened = 0;
    double mean_along_light = 0.0;
    for (int y = 0; y < with.height; ++y) {
      for (int x = 0; x < with.width; ++x) {
        const int a = with.at(x, y, 0), b = without.at(x, y, 0);
        ASSERT_LE(a, b) << "brighter at " << x << " " << y;
        if (mask_with.Get(x, y)) {
          ASSERT_EQ(a, b);  // the actor itself is not shadowed
          continue;
        }
        if (a == b) continue;
        ASSERT_TRUE(std::isfinite(floor.at(x, y, 0))) << "a shadow off the floor at " << x << " " << y;
        const Eigen::Vector3d p(floor.at(x, y, 0), floor.at(x, y, 1), floor.at(x, y, 2));
        const double along = (p - feet).dot(light_horizontal);
        EXPECT_LT(along, light_side_limit) << "shadow on the light's side at " << x << " " << y;
        EXPECT_LT((p - feet).norm(), 2.5) << "shadow far from the actor at " << x << " " << y;
        mean_along_light += along;
        ++darkened;
      }
    }
    EXPECT_GT(darkened, 300);
    EXPECT_LT(mean_along_light / std::max(1, darkened), -0.2);
    // Near full darkening (1 - strength) at the shadow of the body's centre, where visible.
    const std::optional<Eigen::Vector2d> pixel = rig.cameras[c].Project(centre_shadow);
    if (pixel && rig.cameras[c].InImage(*pixel)) {
      const int x = static_cast<int>(std::lround(pixel->x())), y = static_cast<int>(std::lround(pixel->y()));
      if (!mask_with.Get(x, y)) {
        ++cameras_seeing_centre_shadow;
        EXPECT_LT(with.at(x, y, 1), 160 * (1.0 - 0.8 * shadowed.shadows.strength));
      }
    }
  }
  EXPECT_GE(cameras_seeing_centre_shadow, 2);
}

TEST(ActorRenderer, NoiseHasTheRequestedStandardDeviation) {
  const Scene& scene = GetScene();
  const Rig rig = MakeTestRig(320, 240);
  const FlatBackdrop backdrop(rig, {100, 120, 140});
  for (double sigma : {2.0, 5.0}) {
    FrameRenderOptions options;
    options.sensor.noise_sigma = sigma;
    options.sensor.gain_flicker_sigma = 0.0;
    const ActorFrameRenderer renderer(scene.body, rig, backdrop, kUp, options);
    RandomStream random(11);
    RgbImage colour;
    renderer.RenderBackgroundOnly(0, 0.0, 1.0, random, &colour);
    for (int ch = 0; ch < 3; ++ch) {
      const double value = 100.0 + 20.0 * ch;
      double sum = 0.0, sum2 = 0.0, neighbour = 0.0;
      const int n = static_cast<int>(colour.NumPixels());
      for (int p = 0; p < n; ++p) {
        const double d = colour.data[3 * p + ch] - value;
        sum += d;
        sum2 += d * d;
        if (p + 1 < n) neighbour += d * (colour.data[3 * (p + 1) + ch] - value);
      }
      const double mean = sum / n, variance = sum2 / n - mean * mean;
      EXPECT_NEAR(mean, 0.0, 0.05) << sigma;
      EXPECT_NEAR(std::sqrt(variance), sigma, 0.15 * sigma);
      EXPECT_NEAR(std::sqrt(variance), std::sqrt(sigma * sigma + 1.0 / 12.0), 0.03 * sigma);
      EXPECT_LT(std::abs(neighbour / (n - 1)) / variance, 0.03);  // independent pixels
    }
  }
}

TEST(ActorRenderer, GainFlickerChangesTheMeanAndGlobalGainScalesIt) {
  const Scene& scene = GetScene();
  const Rig rig = MakeTestRig(160, 120);
  const FlatBackdrop backdrop(rig, {100, 120, 140});
  FrameRenderOptions options = ExactOptions();
  options.sensor.gain_flicker_sigma = 0.05;
  const ActorFrameRenderer flicker(scene.body, rig, backdrop, kUp, options);
  const ActorFrameRenderer steady(scene.body, rig, backdrop, kUp, ExactOptions());
  auto mean_of = [](const RgbImage& image) {
    double sum = 0.0;
    for (std::uint8_t v : image.data) sum += v;
    return sum / image.data.size();
  };
  std::vector<double> means;
  for (int k = 0; k < 40; ++k) {
    RandomStream random(21, k);
    RgbImage colour;
    flicker.RenderBackgroundOnly(0, 0.0, 1.0, random, &colour);
    means.push_back(mean_of(colour) / 120.0);
    steady.RenderBackgroundOnly(0, 0.0, 1.0, random, &colour);
    EXPECT_DOUBLE_EQ(mean_of(colour), 120.0);
    steady.RenderBackgroundOnly(0, 0.0, 0.5, random, &colour);
    EXPECT_DOUBLE_EQ(mean_of(colour), 60.0);
  }
  double sum = 0.0, sum2 = 0.0;
  for (double m : means) {
    sum += m;
    sum2 += m * m;
  }
  const double mean = sum / means.size();
  const double spread = std::sqrt(sum2 / means.size() - mean * mean);
  EXPECT_NEAR(mean, 1.0, 0.03);
  EXPECT_NEAR(spread, 0.05, 0.02);
}

TEST(ActorRenderer, SameSeedGivesIdenticalImagesOnAnyThread) {
  const Scene& scene = GetScene();
  const Rig rig = MakeTestRig(320, 240);
  const FlatBackdrop backdrop(rig, {120, 110, 100});
  const ActorFrameRenderer renderer(scene.body, rig, backdrop, kUp, FrameRenderOptions{});
  const int n = rig.NumCameras();
  std::vector<RgbImage> serial(n), again(n);
  std::vector<BitMask> serial_masks(n), again_masks(n);
  for (int c = 0; c < n; ++c) {
    RandomStream random(99, c);
    renderer.Render(c, 0.0, scene.vertices, 1.0, random, &serial[c], &serial_masks[c]);
  }
  // Several threads at once, each camera several times.
  std::vector<std::thread> threads;
  std::vector<int> failures(n * 3, 0);
  for (int k = 0; k < n * 3; ++k) {
    threads.emplace_back([&, k] {
      const int c = k % n;
      RandomStream random(99, c);
      RgbImage colour;
      BitMask mask;
      renderer.Render(c, 0.0, scene.vertices, 1.0, random, &colour, &mask);
      failures[k] = !(colour == serial[c]) || !(mask == serial_masks[c]);
    });
  }
  for (std::thread& t : threads) t.join();
  for (int k = 0; k < n * 3; ++k) EXPECT_EQ(failures[k], 0) << k;
  // Another seed changes the noise but not the mask.
  RandomStream other(100, 0);
  RgbImage colour;
  BitMask mask;
  renderer.Render(0, 0.0, scene.vertices, 1.0, other, &colour, &mask);
  EXPECT_FALSE(colour == serial[0]);
  EXPECT_TRUE(mask == serial_masks[0]);
  // Background-only frames are deterministic too.
  RandomStream b1(7), b2(7);
  RgbImage bg1, bg2;
  renderer.RenderBackgroundOnly(1, 0.0, 1.0, b1, &bg1);
  renderer.RenderBackgroundOnly(1, 0.0, 1.0, b2, &bg2);
  EXPECT_TRUE(bg1 == bg2);
}

// Distinct flat albedos and pure ambient light, so a pixel shows exactly its part's albedo.
FrameRenderOptions PartColourOptions() {
  FrameRenderOptions options = ExactOptions();
  options.shadows.enabled = false;
  ActorAppearance& a = options.appearance;
  a.texture_amplitude = 0.0;
  a.ambient = 1.0f;
  a.diffuse = 0.0f;
  a.skin = {1.0f, 0.0f, 0.0f};
  a.shirt = {0.0f, 0.0f, 1.0f};
  a.trousers = {0.0f, 1.0f, 0.0f};
  a.shoes = {1.0f, 1.0f, 0.0f};
  a.hair = {1.0f, 0.0f, 1.0f};
  return options;
}

ClothingPart PartOfColour(const std::uint8_t* rgb) {
  const int r = rgb[0] > 127, g = rgb[1] > 127, b = rgb[2] > 127;
  if (r && !g && !b) return ClothingPart::kSkin;
  if (!r && !g && b) return ClothingPart::kShirt;
  if (!r && g && !b) return ClothingPart::kTrousers;
  if (r && g && !b) return ClothingPart::kShoes;
  if (r && !g && b) return ClothingPart::kHair;
  ADD_FAILURE() << "not a part colour: " << int{rgb[0]} << " " << int{rgb[1]} << " " << int{rgb[2]};
  return ClothingPart::kSkin;
}

TEST(ActorRenderer, BodyPartsHaveTheirClothingColours) {
  const Scene& scene = GetScene();
  const Rig rig = MakeTestRig(640, 480);
  const FlatBackdrop backdrop(rig, {128, 128, 128});
  const FrameRenderOptions options = PartColourOptions();
  const ActorFrameRenderer renderer(scene.body, rig, backdrop, kUp, options);
  const Skeleton& skeleton = scene.skeleton;
  auto origin = [&](const char* canonical) {
    const std::optional<int> j = FindJointByCanonicalName(skeleton, canonical);
    EXPECT_TRUE(j.has_value()) << canonical;
    return scene.world_from_joint[*j].translation();
  };
  auto mid = [&](const char* a, const char* b) { return 0.5 * (origin(a) + origin(b)); };
  const Eigen::Vector3d head =
      EvalJointPositions(MakeEvalJointSet(skeleton), scene.world_from_joint)[static_cast<int>(EvalJoint::kHead)];
  struct Probe {
    const char* what;
    Eigen::Vector3d point;
    ClothingPart part;
    std::vector<int> cameras;  // where the point is on the visible surface
  };
  const std::vector<Probe> probes = {
      {"left foot", mid("l_ankle", "l_metatarsal"), ClothingPart::kShoes, {0, 1, 3}},
      {"right foot", mid("r_ankle", "r_metatarsal"), ClothingPart::kShoes, {0, 2}},
      {"left shin", mid("l_knee", "l_ankle"), ClothingPart::kTrousers, {0, 1, 2}},
      {"left thigh", mid("l_hip", "l_knee"), ClothingPart::kTrousers, {0, 1, 2}},
      {"left forearm", mid("l_elbow", "l_wrist"), ClothingPart::kSkin, {1}},
      {"left upper arm", mid("l_shoulder", "l_elbow"), ClothingPart::kShirt, {1}},
      {"chest", mid("vt6", "vc7"), ClothingPart::kShirt, {0}},
      {"upper back", mid("vt6", "vc7"), ClothingPart::kShirt, {2}},
      {"face", head, ClothingPart::kSkin, {0}},
      {"back of the head", head, ClothingPart::kHair, {2}},
      {"top of the head", head + Eigen::Vector3d(0, 0.05, 0), ClothingPart::kHair, {3}},
  };
  std::vector<RgbImage> images(rig.NumCameras());
  for (int c = 0; c < rig.NumCameras(); ++c) {
    RandomStream random(1, c);
    BitMask mask;
    renderer.Render(c, 0.0, scene.vertices, 1.0, random, &images[c], &mask);
  }
  for (const Probe& probe : probes) {
    for (int c : probe.cameras) {
      SCOPED_TRACE(std::string(probe.what) + " in " + rig.cameras[c].name);
      const std::optional<Eigen::Vector2d> pixel = rig.cameras[c].Project(probe.point);
      ASSERT_TRUE(pixel && rig.cameras[c].InImage(*pixel));
      const std::uint8_t* rgb = images[c].pixel(static_cast<int>(std::lround(pixel->x())),
                                                static_cast<int>(std::lround(pixel->y())));
      EXPECT_STREQ(ClothingPartName(PartOfColour(rgb)), ClothingPartName(probe.part));
      // Exact albedo: ambient 1, no grain.
      const Eigen::Vector3f& albedo = options.appearance.Albedo(probe.part);
      for (int ch = 0; ch < 3; ++ch) EXPECT_EQ(int{rgb[ch]}, int{Quantise(255.0 * albedo[ch])});
    }
  }
}

// Every clothing part is present and the classification follows the joint roles, not the names.
TEST(ActorRenderer, ClothingWorksForEveryNamingConvention) {
  const Scene& scene = GetScene();
  const std::vector<ClothingPart> parts = ClassifyClothing(scene.body);
  ASSERT_EQ(parts.size(), scene.body.skin.triangles.size());
  std::array<int, 5> counts{};
  for (ClothingPart p : parts) ++counts[static_cast<int>(p)];
  for (int k = 0; k < 5; ++k) EXPECT_GT(counts[k], 20) << ClothingPartName(static_cast<ClothingPart>(k));
  EXPECT_GT(counts[static_cast<int>(ClothingPart::kShirt)], counts[static_cast<int>(ClothingPart::kShoes)]);
  for (JointNaming naming : {JointNaming::kCmuBvh, JointNaming::kMakeHumanCmu}) {
    SCOPED_TRACE(JointNamingName(naming));
    BodyModel renamed = scene.body;
    Skeleton skeleton;
    for (int j = 0; j < scene.skeleton.NumJoints(); ++j) {
      Joint joint = scene.skeleton.joint(j);
      if (const std::optional<std::string> canonical = CanonicalJointName(scene.skeleton, j)) {
        if (const std::optional<std::string> name = ConventionJointName(*canonical, naming))
          joint.name = *name;
      } else {
        joint.name = "Extra" + std::to_string(j);  // e.g. CMU's hip joints: no table row
      }
      skeleton.AddJoint(joint);
    }
    ASSERT_EQ(DetectJointNaming(skeleton), naming);
    renamed.skeleton = skeleton;
    const std::vector<ClothingPart> renamed_parts = ClassifyClothing(renamed);
    int differ = 0;
    for (std::size_t t = 0; t < parts.size(); ++t) differ += parts[t] != renamed_parts[t];
    // Only triangles of joints without a table row (the CMU hip bones, weighted to the
    // channel-less pelvis bones) may change, and they are few.
    EXPECT_LT(differ, static_cast<int>(parts.size()) / 50);
  }
  // The rigid cylinder body too.
  const BodyModel cylinder = MakeCylinderBody(scene.skeleton);
  const std::vector<ClothingPart> cylinder_parts = ClassifyClothing(cylinder);
  counts = {};
  for (ClothingPart p : cylinder_parts) ++counts[static_cast<int>(p)];
  for (int k = 0; k < 5; ++k) EXPECT_GT(counts[k], 0) << ClothingPartName(static_cast<ClothingPart>(k));
}

TEST(ActorRenderer, ClothGrainIsDeterministicAndBounded) {
  const Scene& scene = GetScene();
  const Rig rig = MakeTestRig(64, 48);
  const FlatBackdrop backdrop(rig, {0, 0, 0});
  FrameRenderOptions options;
  const ActorFrameRenderer a(scene.body, rig, backdrop, kUp, options);
  const ActorFrameRenderer b(scene.body, rig, backdrop, kUp, options);
  options.appearance.texture_seed = 2;
  const ActorFrameRenderer c(scene.body, rig, backdrop, kUp, options);
  EXPECT_EQ(a.triangle_albedo(), b.triangle_albedo());
  EXPECT_NE(a.triangle_albedo(), c.triangle_albedo());
  double sum = 0.0;
  for (std::size_t t = 0; t < a.triangle_albedo().size(); ++t) {
    const Eigen::Vector3f& base = options.appearance.Albedo(a.triangle_parts()[t]);
    const Eigen::Vector3f& albedo = a.triangle_albedo()[t];
    const float factor = albedo.sum() / base.sum();
    EXPECT_NEAR(factor, 1.0, options.appearance.texture_amplitude + 1e-6);
    EXPECT_TRUE(albedo.isApprox(base * factor, 1e-5f));
    sum += factor;
  }
  EXPECT_NEAR(sum / a.triangle_albedo().size(), 1.0, 0.005);
}

TEST(ActorRenderer, RejectsBadInput) {
  const Scene& scene = GetScene();
  const Rig rig = MakeTestRig(64, 48);
  const FlatBackdrop backdrop(rig, {0, 0, 0});
  const ActorFrameRenderer renderer(scene.body, rig, backdrop, kUp, FrameRenderOptions{});
  RandomStream random(1);
  RgbImage colour;
  BitMask mask;
  EXPECT_THROW(renderer.Render(4, 0.0, scene.vertices, 1.0, random, &colour, &mask), InvalidInputError);
  EXPECT_THROW(renderer.Render(-1, 0.0, scene.vertices, 1.0, random, &colour, &mask), InvalidInputError);
  std::vector<Eigen::Vector3f> fewer(scene.vertices.begin(), scene.vertices.end() - 1);
  EXPECT_THROW(renderer.Render(0, 0.0, fewer, 1.0, random, &colour, &mask), InvalidInputError);
  std::vector<Eigen::Vector3f> nan = scene.vertices;
  nan[10].x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(renderer.Render(0, 0.0, nan, 1.0, random, &colour, &mask), InvalidInputError);
  EXPECT_THROW(renderer.Render(0, 0.0, scene.vertices, -1.0, random, &colour, &mask), InvalidInputError);
  EXPECT_THROW(renderer.RenderBackgroundOnly(0, 0.0, std::nan(""), random, &colour), InvalidInputError);
  FrameRenderOptions below;
  below.appearance.light_direction_world = {0.3, -1.0, 0.0};
  EXPECT_THROW(ActorFrameRenderer(scene.body, rig, backdrop, kUp, below), InvalidInputError);
  below.shadows.enabled = false;  // a light from below is fine without shadows
  EXPECT_NO_THROW(ActorFrameRenderer(scene.body, rig, backdrop, kUp, below));
  FrameRenderOptions bad;
  bad.sensor.noise_sigma = -1.0;
  EXPECT_THROW(ActorFrameRenderer(scene.body, rig, backdrop, kUp, bad), InvalidInputError);
  EXPECT_THROW(ActorFrameRenderer(scene.body, rig, backdrop, Eigen::Vector3d(0, 2, 0), FrameRenderOptions{}),
               InvalidInputError);
  Rig bigger = rig;
  bigger.cameras.push_back(rig.cameras[0]);
  bigger.cameras.back().name = "extra";
  EXPECT_THROW(ActorFrameRenderer(scene.body, bigger, backdrop, kUp, FrameRenderOptions{}),
               InvalidInputError);  // the backdrop has fewer cameras
}

}  // namespace
}  // namespace markerless
