#include "markerless/camera/rig.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <set>

#include "markerless/util/error.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

using ::testing::HasSubstr;
constexpr double kPi = std::numbers::pi;

using testing::InvalidInputMessage;

void ExpectRingGeometry(const Rig& rig, const RingRigOptions& options) {
  ASSERT_EQ(rig.NumCameras(), options.num_cameras);
  const Eigen::Vector3d up = options.world_up.normalized();
  std::set<std::string> names;
  for (int k = 0; k < rig.NumCameras(); ++k) {
    const Camera& camera = rig.cameras[k];
    SCOPED_TRACE(camera.name);
    EXPECT_NO_THROW(camera.Validate());
    names.insert(camera.name);
    EXPECT_EQ(camera.width, options.width);
    EXPECT_EQ(camera.height, options.height);
    // The target projects onto the image centre.
    const auto pixel = camera.Project(options.target);
    ASSERT_TRUE(pixel.has_value());
    EXPECT_NEAR(pixel->x(), 0.5 * (options.width - 1), 1e-9);
    EXPECT_NEAR(pixel->y(), 0.5 * (options.height - 1), 1e-9);
    // Height cycles through heights_m; horizontal distance is the radius.
    const Eigen::Vector3d centre = camera.CentreInWorld();
    EXPECT_NEAR(centre.dot(up), options.heights_m[k % options.heights_m.size()], 1e-9);
    const Eigen::Vector3d offset = centre - options.target;
    EXPECT_NEAR((offset - offset.dot(up) * up).norm(), options.radius_m, 1e-9);
    // Up is up in the image: a point above the target projects above the centre.
    const auto above = camera.Project(options.target + 0.1 * up);
    ASSERT_TRUE(above.has_value());
    EXPECT_LT(above->y(), pixel->y());
    EXPECT_NEAR(above->x(), pixel->x(), 1e-6);
    // Horizontal field of view.
    EXPECT_NEAR(2.0 * std::atan(0.5 * options.width / camera.fx), options.horizontal_fov_rad,
                1e-12);
  }
  EXPECT_EQ(static_cast<int>(names.size()), rig.NumCameras());
}

TEST(MakeRingRig, EveryCameraSeesTheTargetAtTheImageCentre) {
  RingRigOptions options;
  options.num_cameras = 7;
  options.heights_m = {0.5, 1.6, 2.8};
  options.radius_m = 3.3;
  options.target = {0.2, 1.0, -0.4};
  options.width = 321;
  options.height = 200;
  const Rig rig = MakeRingRig(options);
  ExpectRingGeometry(rig, options);
  EXPECT_NO_THROW(rig.Validate());
  EXPECT_EQ(rig.cameras[0].name, "cam1");
  EXPECT_EQ(rig.cameras[6].name, "cam7");
}

TEST(MakeRingRig, AzimuthZeroIsInFrontAndGrowsCounterClockwise) {
  RingRigOptions options;  // Y-up, 4 cameras, target (0, 0.9, 0)
  const Rig rig = MakeRingRig(options);
  const Eigen::Vector3d c0 = rig.cameras[0].CentreInWorld();
  const Eigen::Vector3d c1 = rig.cameras[1].CentreInWorld();
  EXPECT_NEAR(c0.x(), 0.0, 1e-12);
  EXPECT_NEAR(c0.z(), 4.0, 1e-12);  // +Z: in front of the humanoid
  EXPECT_NEAR(c1.x(), 4.0, 1e-12);  // counter-clockwise seen from +Y: +Z -> +X
  EXPECT_NEAR(c1.z(), 0.0, 1e-12);
}

TEST(MakeRingRig, WorksForAZUpWorld) {
  RingRigOptions options;
  options.world_up = {0, 0, 2};  // normalised internally
  options.target = {0.5, -0.3, 1.0};
  options.heights_m = {1.0, 3.0};
  options.num_cameras = 5;
  options.start_angle_rad = 0.3;
  ExpectRingGeometry(MakeRingRig(options), options);
}

TEST(MakeRingRig, RejectsBadOptions) {
  auto message = [](auto change) {
    RingRigOptions options;
    change(options);
    return InvalidInputMessage([&] { MakeRingRig(options); });
  };
  EXPECT_THAT(message([](RingRigOptions& o) { o.num_cameras = 0; }), HasSubstr("num_cameras"));
  EXPECT_THAT(message([](RingRigOptions& o) { o.radius_m = -1; }), HasSubstr("radius_m"));
  EXPECT_THAT(message([](RingRigOptions& o) { o.heights_m.clear(); }), HasSubstr("heights_m"));
  EXPECT_THAT(message([](RingRigOptions& o) { o.heights_m = {NAN}; }), HasSubstr("height"));
  EXPECT_THAT(message([](RingRigOptions& o) { o.world_up.setZero(); }), HasSubstr("world_up"));
  EXPECT_THAT(message([](RingRigOptions& o) { o.width = 0; }), HasSubstr("image size"));
  EXPECT_THAT(message([](RingRigOptions& o) { o.horizontal_fov_rad = kPi; }),
              HasSubstr("horizontal_fov_rad"));
}

TEST(MakePresetRig, ParsesEveryKey) {
  const Rig rig =
      MakePresetRig("ring:8:radius=3.5,height=0.8/2.4,fov=50,target_height=1.1,start=90", 320, 240);
  RingRigOptions options;
  options.num_cameras = 8;
  options.radius_m = 3.5;
  options.heights_m = {0.8, 2.4};
  options.horizontal_fov_rad = 50.0 * kPi / 180.0;
  options.target = {0, 1.1, 0};
  options.start_angle_rad = kPi / 2;
  options.width = 320;
  options.height = 240;
  ExpectRingGeometry(rig, options);
  // start = 90 deg puts camera 0 at +X.
  EXPECT_NEAR(rig.cameras[0].CentreInWorld().x(), 3.5, 1e-12);
  EXPECT_NEAR(rig.cameras[0].CentreInWorld().z(), 0.0, 1e-12);
}

TEST(MakePresetRig, DefaultsMatchRingRigOptions) {
  const Rig rig = MakePresetRig("ring:4", 640, 480);
  RingRigOptions options;
  const Rig expected = MakeRingRig(options);
  ASSERT_EQ(rig.NumCameras(), 4);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(rig.cameras[k].name, expected.cameras[k].name);
    EXPECT_TRUE(rig.cameras[k].cam_from_world.isApprox(expected.cameras[k].cam_from_world, 1e-15));
    EXPECT_EQ(rig.cameras[k].fx, expected.cameras[k].fx);
  }
}

TEST(MakePresetRig, BadSpecsNameTheBadPart) {
  auto message = [](std::string_view spec) {
    return InvalidInputMessage([&] { MakePresetRig(spec, 640, 480); });
  };
  EXPECT_THAT(message("ring:0"), HasSubstr("'0'"));
  EXPECT_THAT(message("ring:x"), HasSubstr("'x'"));
  EXPECT_THAT(message("ring:2.5"), HasSubstr("'2.5'"));
  EXPECT_THAT(message("ring:"), HasSubstr("camera count"));
  EXPECT_THAT(message("ring:4:radius=-1"), HasSubstr("'radius=-1'"));
  EXPECT_THAT(message("ring:4:radius=abc"), HasSubstr("'radius=abc'"));
  EXPECT_THAT(message("ring:4:colour=red"), HasSubstr("unknown key in 'colour=red'"));
  EXPECT_THAT(message("ring:4:height"), HasSubstr("'height'"));
  EXPECT_THAT(message("ring:4:height=1//2"), HasSubstr("'height=1//2'"));
  EXPECT_THAT(message("ring:4:fov=180"), HasSubstr("'fov=180'"));
  EXPECT_THAT(message("ring:4:"), HasSubstr("empty key list"));
  EXPECT_THAT(message("ring:4:radius=2,"), HasSubstr("key=value"));
  EXPECT_THAT(message("sphere:4"), HasSubstr("unknown preset"));
  EXPECT_THAT(InvalidInputMessage([] { MakePresetRig("ring:4", 0, 480); }), HasSubstr("0x480"));
  // Every message names the whole spec too.
  EXPECT_THAT(message("ring:4:radius=-1"), HasSubstr("'ring:4:radius=-1'"));
}

TEST(IsPresetRigSpec, OnlyRingPrefix) {
  EXPECT_TRUE(IsPresetRigSpec("ring:4"));
  EXPECT_TRUE(IsPresetRigSpec("ring:"));
  EXPECT_FALSE(IsPresetRigSpec("calib/ring.toml"));
  EXPECT_FALSE(IsPresetRigSpec("ring"));
}

TEST(Rig, LookupsAndScaling) {
  const Rig rig = MakePresetRig("ring:3", 640, 480);
  EXPECT_EQ(rig.Names(), (std::vector<std::string>{"cam1", "cam2", "cam3"}));
  EXPECT_EQ(rig.IndexOf("cam2"), 1);
  EXPECT_EQ(rig.IndexOf("cam9"), -1);
  EXPECT_EQ(rig.Find("cam9"), nullptr);
  EXPECT_EQ(rig.Find("cam3"), &rig.cameras[2]);
  EXPECT_EQ(&rig.Get("cam1"), &rig.cameras[0]);
  const std::string message = InvalidInputMessage([&] { rig.Get("cam9"); });
  EXPECT_THAT(message, HasSubstr("'cam9'"));
  EXPECT_THAT(message, HasSubstr("cam1, cam2, cam3"));

  const Rig half = rig.Scaled(0.5);
  ASSERT_EQ(half.NumCameras(), 3);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(half.cameras[k].width, 320);
    EXPECT_EQ(half.cameras[k].name, rig.cameras[k].name);
    // The target still projects onto the (half-size) image centre.
    const auto pixel = half.cameras[k].Project({0, 0.9, 0});
    ASSERT_TRUE(pixel.has_value());
    EXPECT_NEAR(pixel->x(), 159.5, 1e-9);
    EXPECT_NEAR(pixel->y(), 119.5, 1e-9);
  }
}

TEST(Rig, ValidateNamesTheProblem) {
  Rig rig;
  EXPECT_THAT(InvalidInputMessage([&] { rig.Validate(); }), HasSubstr("no cameras"));
  rig = MakePresetRig("ring:3", 64, 48);
  rig.cameras[2].name = "cam1";
  EXPECT_THAT(InvalidInputMessage([&] { rig.Validate(); }), HasSubstr("two cameras named 'cam1'"));
  rig.cameras[2].name = "";
  EXPECT_THAT(InvalidInputMessage([&] { rig.Validate(); }),
              HasSubstr("camera 2 has an empty name"));
  rig.cameras[2].name = "cam3";
  rig.cameras[1].fx = NAN;
  EXPECT_THAT(InvalidInputMessage([&] { rig.Validate(); }), HasSubstr("'cam2'"));
}

}  // namespace
}  // namespace markerless
