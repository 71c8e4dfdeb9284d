#include "markerless/camera/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "markerless/geometry/rotation.h"
#include "markerless/util/error.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

// A camera with a random pose, intrinsics and (optionally) a realistic lens distortion.
Camera RandomCamera(RandomStream* random, bool distorted) {
  Camera camera;
  camera.name = "random";
  camera.width = 640 + static_cast<int>(random->Index(1300));
  camera.height = static_cast<int>(camera.width * random->Uniform(0.56, 0.8));
  camera.fx = random->Uniform(0.6, 1.4) * camera.width;
  camera.fy = camera.fx * random->Uniform(0.98, 1.02);
  camera.cx = 0.5 * (camera.width - 1) + random->Uniform(-20, 20);
  camera.cy = 0.5 * (camera.height - 1) + random->Uniform(-20, 20);
  // A real lens's radial map r -> r (1 + k1 r^2 + k2 r^4 + k3 r^6) increases over the image
  // (and beyond); draw until that holds up to 1.5x the image's corner radius.
  const double corner_radius =
      std::hypot(0.5 * camera.width / camera.fx, 0.5 * camera.height / camera.fy);
  while (distorted) {
    camera.distortion = {random->Uniform(-0.3, 0.2), random->Uniform(-0.1, 0.1),
                         random->Uniform(-2e-3, 2e-3), random->Uniform(-2e-3, 2e-3),
                         random->Uniform(-0.03, 0.03)};
    const auto& d = camera.distortion;
    bool monotonic = true;
    for (double r = 0.0; r < 1.5 * corner_radius; r += 0.01) {
      const double r2 = r * r;  // d/dr [r radial(r^2)] = 1 + 3 k1 r^2 + 5 k2 r^4 + 7 k3 r^6
      monotonic = monotonic && 1.0 + r2 * (3 * d[0] + r2 * (5 * d[1] + r2 * 7 * d[4])) > 0.2;
    }
    if (monotonic) break;
  }
  camera.cam_from_world.linear() =
      ExpRotation(Eigen::Vector3d(random->Normal(), random->Normal(), random->Normal()));
  camera.cam_from_world.translation() =
      Eigen::Vector3d(random->Uniform(-3, 3), random->Uniform(-3, 3), random->Uniform(-3, 3));
  camera.Validate();
  return camera;
}

// A random world point that the camera sees on its image, at depth 0.5 .. 10 m.
Eigen::Vector3d RandomVisiblePoint(const Camera& camera, RandomStream* random) {
  const Eigen::Vector2d pixel(random->Uniform(-0.5, camera.width - 0.5),
                              random->Uniform(-0.5, camera.height - 0.5));
  return camera.Unproject(pixel, random->Uniform(0.5, 10.0));
}

TEST(Camera, ProjectionMatchesOpenCvProjectPoints) {
  RandomStream random(11);
  for (int trial = 0; trial < 20; ++trial) {
    const Camera camera = RandomCamera(&random, /*distorted=*/trial % 4 != 0);
    std::vector<cv::Point3d> points;
    for (int i = 0; i < 200; ++i) {
      // Points over the image and a margin around it (|normalised| up to ~1.2x the image).
      const Eigen::Vector3d x_in_cam(random.Uniform(-0.6, 0.6), random.Uniform(-0.45, 0.45), 1.0);
      const Eigen::Vector3d x_in_world =
          camera.cam_from_world.inverse() * (x_in_cam * random.Uniform(0.5, 10.0));
      points.emplace_back(x_in_world.x(), x_in_world.y(), x_in_world.z());
    }
    const Eigen::AngleAxisd angle_axis(camera.cam_from_world.linear());
    const Eigen::Vector3d rotation_vector = angle_axis.angle() * angle_axis.axis();
    const cv::Vec3d rvec(rotation_vector.x(), rotation_vector.y(), rotation_vector.z());
    const cv::Vec3d tvec(camera.cam_from_world.translation().x(),
                         camera.cam_from_world.translation().y(),
                         camera.cam_from_world.translation().z());
    const cv::Matx33d k(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
    const std::vector<double> dist(camera.distortion.begin(), camera.distortion.end());
    std::vector<cv::Point2d> expected;
    cv::projectPoints(points, rvec, tvec, k, dist, expected);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const auto pixel = camera.Project({points[i].x, points[i].y, points[i].z});
      ASSERT_TRUE(pixel.has_value());
      EXPECT_NEAR(pixel->x(), expected[i].x, 1e-6) << "trial " << trial << " point " << i;
      EXPECT_NEAR(pixel->y(), expected[i].y, 1e-6) << "trial " << trial << " point " << i;
    }
  }
}

TEST(Camera, UnprojectThenProjectRoundTrips) {
  RandomStream random(12);
  for (bool distorted : {false, true}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Camera camera = RandomCamera(&random, distorted);
      for (int i = 0; i < 100; ++i) {
        const Eigen::Vector2d pixel(random.Uniform(-0.5, camera.width - 0.5),
                                    random.Uniform(-0.5, camera.height - 0.5));
        const double depth = random.Uniform(0.2, 20.0);
        const Eigen::Vector3d x_in_world = camera.Unproject(pixel, depth);
        EXPECT_NEAR((camera.cam_from_world * x_in_world).z(), depth, 1e-9 * depth);
        const auto back = camera.Project(x_in_world);
        ASSERT_TRUE(back.has_value());
        EXPECT_LT((*back - pixel).norm(), 1e-7) << "distorted " << distorted;
      }
    }
  }
}

TEST(Camera, ProjectThenUnprojectRoundTrips) {
  RandomStream random(13);
  for (bool distorted : {false, true}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Camera camera = RandomCamera(&random, distorted);
      for (int i = 0; i < 100; ++i) {
        const Eigen::Vector3d x_in_world = RandomVisiblePoint(camera, &random);
        const double depth = (camera.cam_from_world * x_in_world).z();
        const Eigen::Vector3d back = camera.Unproject(*camera.Project(x_in_world), depth);
        EXPECT_LT((back - x_in_world).norm(), 1e-9);
      }
    }
  }
}

TEST(Camera, UndistortInvertsDistort) {
  RandomStream random(14);
  for (int trial = 0; trial < 50; ++trial) {
    const Camera camera = RandomCamera(&random, /*distorted=*/true);
    for (int i = 0; i < 100; ++i) {
      const Eigen::Vector2d p(random.Uniform(-0.7, 0.7), random.Uniform(-0.5, 0.5));
      const Eigen::Vector2d distorted = camera.DistortNormalized(p);
      EXPECT_LT((camera.UndistortNormalized(distorted) - p).norm(), 1e-12);
    }
  }
  // The distortion formula itself, on one hand-computed point.
  Camera camera;
  camera.distortion = {0.1, 0.01, 0.001, 0.002, 0.001};
  const double x = 0.3, y = -0.2, r2 = x * x + y * y;
  const double radial = 1 + 0.1 * r2 + 0.01 * r2 * r2 + 0.001 * r2 * r2 * r2;
  const Eigen::Vector2d d = camera.DistortNormalized({x, y});
  EXPECT_NEAR(d.x(), x * radial + 2 * 0.001 * x * y + 0.002 * (r2 + 2 * x * x), 1e-15);
  EXPECT_NEAR(d.y(), y * radial + 0.001 * (r2 + 2 * y * y) + 2 * 0.002 * x * y, 1e-15);
}

TEST(Camera, ScaledKeepsThePixelCentreConvention) {
  RandomStream random(15);
  for (bool distorted : {false, true}) {
    const Camera camera = RandomCamera(&random, distorted);
    for (double factor : {0.5, 0.25, 1.0 / 3.0, 2.0}) {
      const Camera scaled = camera.Scaled(factor);
      scaled.Validate();
      EXPECT_EQ(scaled.width, std::lround(camera.width * factor));
      EXPECT_EQ(scaled.height, std::lround(camera.height * factor));
      const double sx = static_cast<double>(scaled.width) / camera.width;
      const double sy = static_cast<double>(scaled.height) / camera.height;
      for (int i = 0; i < 100; ++i) {
        const Eigen::Vector3d x_in_world = RandomVisiblePoint(camera, &random);
        const Eigen::Vector2d full = *camera.Project(x_in_world);
        const Eigen::Vector2d small = *scaled.Project(x_in_world);
        EXPECT_NEAR(small.x(), (full.x() + 0.5) * sx - 0.5, 1e-8);
        EXPECT_NEAR(small.y(), (full.y() + 0.5) * sy - 0.5, 1e-8);
      }
      // The image's outer edges map onto the scaled image's outer edges.
      const Eigen::Vector3d corner = camera.Unproject({-0.5, -0.5}, 2.0);
      EXPECT_LT((*scaled.Project(corner) - Eigen::Vector2d(-0.5, -0.5)).norm(), 1e-8);
      const Eigen::Vector3d far_corner =
          camera.Unproject({camera.width - 0.5, camera.height - 0.5}, 2.0);
      EXPECT_LT(
          (*scaled.Project(far_corner) - Eigen::Vector2d(scaled.width - 0.5, scaled.height - 0.5))
              .norm(),
          1e-8);
    }
  }
  Camera camera = RandomCamera(&random, false);
  EXPECT_THROW(camera.Scaled(0.0), InvalidInputError);
  EXPECT_THROW(camera.Scaled(std::nan("")), InvalidInputError);
  EXPECT_THROW(camera.Scaled(1e-6), InvalidInputError);
}

TEST(Camera, PointsBehindTheCameraDoNotProject) {
  Camera camera = MakeLookAtCamera("front", 640, 480, 1.0, {0, 0, 5}, {0, 0, 0}, {0, 1, 0});
  EXPECT_TRUE(camera.Project({0, 0, 0}).has_value());
  EXPECT_FALSE(camera.Project({0, 0, 6}).has_value());  // behind
  EXPECT_FALSE(camera.Project({1, 0, 5}).has_value());  // on the camera plane
  EXPECT_FALSE(camera.Project({0, 0, 4.5}, /*min_depth=*/1.0).has_value());
  EXPECT_TRUE(camera.Project({0, 0, 3.5}, /*min_depth=*/1.0).has_value());
}

TEST(Camera, LookAtCameraSeesTheTargetUprightAtTheCentre) {
  const Eigen::Vector3d eye(1.0, 2.0, 5.0), target(0.2, 1.0, -0.3);
  const double fov = 60.0 * std::numbers::pi / 180.0;
  const Camera camera = MakeLookAtCamera("c", 640, 480, fov, eye, target, {0, 1, 0});
  EXPECT_LT((camera.CentreInWorld() - eye).norm(), 1e-12);
  EXPECT_LT((camera.ViewDirectionInWorld() - (target - eye).normalized()).norm(), 1e-12);
  const Eigen::Vector2d centre = *camera.Project(target);
  EXPECT_NEAR(centre.x(), 319.5, 1e-9);
  EXPECT_NEAR(centre.y(), 239.5, 1e-9);
  // World up is image up (smaller v).
  EXPECT_LT(camera.Project(target + Eigen::Vector3d(0, 0.1, 0))->y(), centre.y());
  // Camera at +Z looking at -Z with Y up: world +X is image right.
  const Camera front = MakeLookAtCamera("f", 640, 480, fov, {0, 0, 5}, {0, 0, 0}, {0, 1, 0});
  EXPECT_GT(front.Project({0.5, 0, 0})->x(), 319.5);
  // A point at half the horizontal fov lands on the image's right edge (u = width - 0.5).
  const Eigen::Vector3d edge(5.0 * std::tan(0.5 * fov), 0, 0);
  EXPECT_NEAR(front.Project(edge)->x(), 639.5, 1e-9);
  EXPECT_THROW(MakeLookAtCamera("bad", 640, 480, fov, eye, eye, {0, 1, 0}), InvalidInputError);
  EXPECT_THROW(MakeLookAtCamera("bad", 640, 480, fov, {0, 5, 0}, {0, 0, 0}, {0, 1, 0}),
               InvalidInputError);
  EXPECT_THROW(MakeLookAtCamera("bad", 640, 480, 0.0, eye, target, {0, 1, 0}), InvalidInputError);
}

// Validate() throws InvalidInputError whose message names the camera and the bad value.
void ExpectInvalid(const Camera& camera, const std::string& needle) {
  try {
    camera.Validate();
    ADD_FAILURE() << "Validate accepted a camera with bad " << needle;
  } catch (const InvalidInputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("'" + camera.name + "'"), std::string::npos) << message;
    EXPECT_NE(message.find(needle), std::string::npos) << message;
  }
}

TEST(Camera, ValidateRejectsBadValues) {
  const Camera good = MakeLookAtCamera("cam7", 640, 480, 1.0, {0, 0, 5}, {0, 0, 0}, {0, 1, 0});
  EXPECT_NO_THROW(good.Validate());
  Camera c = good;
  c.fx = std::nan("");
  ExpectInvalid(c, "fx = nan");
  c = good;
  c.fy = 0.0;
  ExpectInvalid(c, "fy = 0");
  c = good;
  c.cx = std::numeric_limits<double>::infinity();
  ExpectInvalid(c, "cx = inf");
  c = good;
  c.width = 0;
  ExpectInvalid(c, "0x480");
  c = good;
  c.distortion[3] = std::nan("");
  ExpectInvalid(c, "p2 = nan");
  c = good;
  c.cam_from_world.linear() *= 2.0;
  ExpectInvalid(c, "not a rotation");
  c = good;
  c.cam_from_world.translation().x() = std::nan("");
  ExpectInvalid(c, "not finite");
  ExpectInvalid(Camera{}, "size");  // default-constructed: no size, no focal length
}

}  // namespace
}  // namespace markerless
