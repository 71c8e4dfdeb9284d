#include "markerless/eval/overlay.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "markerless/body/body_builders.h"
#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/kinematics.h"
#include "markerless/image/image_io.h"
#include "markerless/image/video_io.h"
#include "markerless/synth/synth_testing.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;

bool HasColour(const RgbImage& image, int x, int y, OverlayColour colour) {
  const std::uint8_t* p = image.pixel(x, y);
  return p[0] == colour.r && p[1] == colour.g && p[2] == colour.b;
}

// Pixel distance from every pixel to the nearest set pixel of `sites` (brute force; small images).
std::vector<double> BruteDistance(const BitMask& sites) {
  std::vector<Eigen::Vector2d> points;
  for (int y = 0; y < sites.height(); ++y)
    for (int x = 0; x < sites.width(); ++x)
      if (sites.Get(x, y)) points.emplace_back(x, y);
  std::vector<double> distance(static_cast<std::size_t>(sites.width()) * sites.height(),
                               std::numeric_limits<double>::infinity());
  for (int y = 0; y < sites.height(); ++y)
    for (int x = 0; x < sites.width(); ++x)
      for (const Eigen::Vector2d& p : points)
        distance[y * sites.width() + x] =
            std::min(distance[y * sites.width() + x], (p - Eigen::Vector2d(x, y)).norm());
  return distance;
}

TEST(StickFigureTest, BonesFormATreeOverAllJoints) {
  const auto bones = StickFigureBones();
  ASSERT_EQ(bones.size(), 14u);  // a tree over 15 joints
  std::set<int> reached = {static_cast<int>(EvalJoint::kPelvis)};
  // Every bone's parent is reached before it (listed from the pelvis outwards).
  for (const auto& [a, b] : bones) {
    EXPECT_TRUE(reached.contains(static_cast<int>(a))) << EvalJointName(a);
    EXPECT_TRUE(reached.insert(static_cast<int>(b)).second) << EvalJointName(b);
  }
  EXPECT_EQ(reached.size(), static_cast<std::size_t>(kNumEvalJoints));
}

TEST(DrawMaskOutlineTest, PaintsTheThickenedBoundaryOfARectangle) {
  BitMask mask(40, 30);
  for (int y = 8; y < 20; ++y)
    for (int x = 10; x < 30; ++x) mask.Set(x, y);
  for (int width : {1, 2, 3}) {
    RgbImage image(40, 30, 0);
    const std::int64_t painted = DrawMaskOutline(mask, width, kTrackedColour, &image);
    std::int64_t counted = 0;
    for (int y = 0; y < 30; ++y) {
      for (int x = 0; x < 40; ++x) {
        // Chebyshev distance to the rectangle's boundary ring [10, 29] x [8, 19].
        const bool inside = x >= 10 && x < 30 && y >= 8 && y < 20;
        const int d_in = std::min({x - 10, 29 - x, y - 8, 19 - y});
        const int d_out = std::max({10 - x, x - 29, 8 - y, y - 19});
        const int distance = inside ? d_in : d_out;  // 0 on the contour ring
        const bool expected = inside ? distance <= (width - 1) / 2 : distance <= width / 2;
        EXPECT_EQ(HasColour(image, x, y, kTrackedColour), expected)
            << "width " << width << " at " << x << "," << y;
        counted += HasColour(image, x, y, kTrackedColour);
      }
    }
    EXPECT_EQ(painted, counted);
  }
  RgbImage wrong(41, 30);
  EXPECT_THROW(DrawMaskOutline(mask, 2, kTrackedColour, &wrong), InvalidInputError);
  // Holes are not outlined (outer contour only).
  BitMask ring = mask;
  for (int y = 12; y < 16; ++y)
    for (int x = 16; x < 24; ++x) ring.Set(x, y, false);
  RgbImage a(40, 30, 0), b(40, 30, 0);
  DrawMaskOutline(mask, 1, kTruthColour, &a);
  DrawMaskOutline(ring, 1, kTruthColour, &b);
  EXPECT_EQ(a, b);
}

Camera TestCamera() {
  return MakeLookAtCamera("cam", 320, 240, 1.0, {0, 1, 4}, {0, 1, 0}, {0, 1, 0});
}

EvalJointArray StandingJoints() {
  EvalJointArray joints;
  auto set = [&](EvalJoint j, double x, double y) { joints[static_cast<int>(j)] = {x, y, 0}; };
  set(EvalJoint::kPelvis, 0, 1.0);
  set(EvalJoint::kThorax, 0, 1.45);
  set(EvalJoint::kHead, 0, 1.65);
  set(EvalJoint::kLeftShoulder, 0.2, 1.42);
  set(EvalJoint::kLeftElbow, 0.45, 1.42);
  set(EvalJoint::kLeftWrist, 0.7, 1.42);
  set(EvalJoint::kRightShoulder, -0.2, 1.42);
  set(EvalJoint::kRightElbow, -0.45, 1.42);
  set(EvalJoint::kRightWrist, -0.7, 1.42);
  set(EvalJoint::kLeftHip, 0.1, 0.95);
  set(EvalJoint::kLeftKnee, 0.12, 0.52);
  set(EvalJoint::kLeftAnkle, 0.12, 0.1);
  set(EvalJoint::kRightHip, -0.1, 0.95);
  set(EvalJoint::kRightKnee, -0.12, 0.52);
  set(EvalJoint::kRightAnkle, -0.12, 0.1);
  return joints;
}

TEST(DrawStickFigureTest, DrawsDotsAtProjectedJointsAndBonesBetween) {
  const Camera camera = TestCamera();
  const EvalJointArray joints = StandingJoints();
  RgbImage image(camera.width, camera.height, 0);
  DrawStickFigure(camera, joints, kTruthColour, 2, 3, &image);
  for (int i = 0; i < kNumEvalJoints; ++i) {
    const std::string name = EvalJointName(static_cast<EvalJoint>(i));
    const Eigen::Vector2d p = *camera.Project(joints[i]);
    const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
    // Left side and midline: a filled dot; right side: a ring around a dark centre.
    if (name.rfind("r_", 0) == 0) {
      EXPECT_TRUE(HasColour(image, x, y, {0, 0, 0})) << name;
    } else {
      EXPECT_TRUE(HasColour(image, x, y, kTruthColour)) << name;
    }
  }
  // A bone: the midpoint of the left upper arm (no joint there) is painted.
  const Eigen::Vector2d mid = 0.5 * (*camera.Project(joints[static_cast<int>(EvalJoint::kLeftShoulder)]) +
                                     *camera.Project(joints[static_cast<int>(EvalJoint::kLeftElbow)]));
  EXPECT_TRUE(HasColour(image, static_cast<int>(std::lround(mid.x())),
                        static_cast<int>(std::lround(mid.y())), kTruthColour));
  // Far from every bone (image corner) nothing is drawn.
  EXPECT_TRUE(HasColour(image, 2, 2, {0, 0, 0}));
}

TEST(DrawStickFigureTest, RightSideJointsAreRings) {
  const Camera camera = TestCamera();
  EvalJointArray joints;
  joints.fill(Eigen::Vector3d(0, 1, 10));  // behind the camera: not drawn
  joints[static_cast<int>(EvalJoint::kRightElbow)] = {0.0, 1.0, 0.0};
  joints[static_cast<int>(EvalJoint::kLeftElbow)] = {0.5, 1.0, 0.0};
  RgbImage image(camera.width, camera.height, 0);
  const int radius = 8;
  DrawStickFigure(camera, joints, kTrackedColour, 2, radius, &image);
  const Eigen::Vector2d right = *camera.Project(joints[static_cast<int>(EvalJoint::kRightElbow)]);
  const Eigen::Vector2d left = *camera.Project(joints[static_cast<int>(EvalJoint::kLeftElbow)]);
  for (const bool ring : {true, false}) {
    const Eigen::Vector2d& p = ring ? right : left;
    const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
    EXPECT_EQ(HasColour(image, x, y, kTrackedColour), !ring);
    for (const auto& [dx, dy] : {std::pair{0, 5}, std::pair{0, -5}, std::pair{5, 0}, std::pair{-5, 0}})
      EXPECT_TRUE(HasColour(image, x + dx, y + dy, kTrackedColour)) << dx << "," << dy;
    EXPECT_TRUE(HasColour(image, x, y + radius + 3, {0, 0, 0}));  // outside the dot
  }
}

TEST(DrawStickFigureTest, JointsBehindTheCameraOrFarOutsideAreSafe) {
  const Camera camera = TestCamera();
  EvalJointArray joints = StandingJoints();
  for (auto& j : joints) j.z() = 10.0;  // behind the camera (camera at z = 4 looking at -z)
  RgbImage image(camera.width, camera.height, 7);
  const RgbImage before = image;
  DrawStickFigure(camera, joints, kTrackedColour, 2, 4, &image);
  EXPECT_EQ(image, before);
  // One joint just in front of the camera plane projects ~1e6 px away: its bones are clipped.
  joints = StandingJoints();
  joints[static_cast<int>(EvalJoint::kHead)] = {1.0, 1.0, 4.0 - 1e-6};
  joints[static_cast<int>(EvalJoint::kLeftWrist)] = {std::nan(""), 0, 0};
  DrawStickFigure(camera, joints, kTrackedColour, 2, 4, &image);
  RgbImage wrong(10, 10);
  EXPECT_THROW(DrawStickFigure(camera, joints, kTrackedColour, 2, 4, &wrong), InvalidInputError);
}

TEST(OverlayStyleTest, WidthsScaleWithTheImage) {
  const OverlayStyle style;
  EXPECT_EQ(style.LineWidth(640, 480), 2);
  EXPECT_EQ(style.LineWidth(1280, 720), 4);
  EXPECT_EQ(style.LineWidth(160, 120), 1);
  EXPECT_EQ(style.JointRadius(640, 480), 4);
  EXPECT_EQ(style.JointRadius(80, 60), 1);
  OverlayStyle bad;
  bad.line_width_px = 0;
  std::string why;
  EXPECT_FALSE(bad.Check(&why));
  EXPECT_NE(why.find("line width"), std::string::npos);
}

TEST(DefaultSheetFramesTest, EvenlySpacedAndDeduplicated) {
  EXPECT_EQ(DefaultSheetFrames({10, 11, 12, 13, 14, 15, 16}, 4), (std::vector<int>{10, 12, 14, 16}));
  EXPECT_EQ(DefaultSheetFrames({3, 4}, 4), (std::vector<int>{3, 4}));
  EXPECT_EQ(DefaultSheetFrames({5}, 4), (std::vector<int>{5}));
  EXPECT_EQ(DefaultSheetFrames({1, 2, 3}, 1), (std::vector<int>{1}));
  EXPECT_TRUE(DefaultSheetFrames({}, 4).empty());
}

TEST(ContactSheetTest, SizeAndTilePlacementFollowTheLayout) {
  // 2 rows x 3 columns of differently sized tiles, each a solid distinct colour.
  std::vector<std::vector<RgbImage>> tiles(2);
  const int widths[3] = {40, 30, 50}, heights[2] = {20, 35};
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) {
      RgbImage tile(widths[c], heights[r]);
      for (std::size_t i = 0; i < tile.data.size(); i += 3) {
        tile.data[i] = static_cast<std::uint8_t>(100 + 40 * c);
        tile.data[i + 1] = static_cast<std::uint8_t>(60 + 90 * r);
        tile.data[i + 2] = 200;
      }
      tiles[r].push_back(tile);
    }
  const RgbImage sheet = MakeContactSheet(tiles, {"a", "b", "c"}, {"", ""}, TrackedLegend(true));
  const int g = kContactSheetGapPx;
  EXPECT_EQ(sheet.width, g + (40 + g) + (30 + g) + (50 + g));
  EXPECT_EQ(sheet.height, kContactSheetHeaderPx + (20 + g) + (35 + g));
  int y = kContactSheetHeaderPx;
  for (int r = 0; r < 2; ++r) {
    int x = g;
    for (int c = 0; c < 3; ++c) {
      // The tile's far corner pixel (no label there) is the tile's colour.
      const std::uint8_t* p = sheet.pixel(x + widths[c] - 1, y + heights[r] - 1);
      EXPECT_EQ(p[0], 100 + 40 * c);
      EXPECT_EQ(p[1], 60 + 90 * r);
      EXPECT_EQ(p[2], 200);
      x += widths[c] + g;
    }
    y += heights[r] + g;
  }
  EXPECT_THROW(MakeContactSheet(tiles, {"a", "b"}, {"", ""}, TrackedLegend(true)), InvalidInputError);
  EXPECT_THROW(MakeContactSheet(tiles, {"a", "b", "c"}, {""}, TrackedLegend(true)), InvalidInputError);
}

TEST(DownscaleImageTest, AveragesBoxes) {
  RgbImage image(4, 2, 0);
  for (int x = 0; x < 4; ++x)
    for (int y = 0; y < 2; ++y) image.at(x, y, 0) = x < 2 ? 100 : 200;
  const RgbImage small = DownscaleImage(image, 0.5);
  ASSERT_EQ(small.width, 2);
  ASSERT_EQ(small.height, 1);
  EXPECT_EQ(small.at(0, 0, 0), 100);
  EXPECT_EQ(small.at(1, 0, 0), 200);
}

// --- WriteOverlays on a synthetic capture ----------------------------------------------------

// The test capture's actor: the procedural body on the sample humanoid (AllChannelsLayout, so a
// state is a full frame) walking the synth_testing circle; capture frame i shows source frame 2i
// (120 -> 60 Hz), placed by the identity (Y up, no offset).
struct TruthResult {
  TrackingResult result;
  std::vector<EvalJointArray> joints;  // per result frame
};

TruthResult MakeTruthResult(const Capture& capture, const testing::TestCaptureOptions& options,
                            const Eigen::Vector3d& root_offset_m = Eigen::Vector3d::Zero()) {
  TruthResult truth;
  TrackingResult& result = truth.result;
  const Skeleton skeleton = MakeSampleHumanoid();
  result.body = MakeProceduralBody(skeleton);
  const double duration_s = (options.source_last_frame + 1) / 120.0 + 0.05;
  const Motion motion = MakeWalkMotion(
      skeleton, {.duration_s = duration_s, .frame_rate_hz = 120.0, .path_radius_m = 1.0});
  const EvalJointSet set = MakeEvalJointSet(skeleton);
  JointTransforms world_from_joint;
  result.info.first_frame = 0;
  result.info.frame_count = capture.NumFrames();
  result.info.frame_rate_hz = capture.manifest().frame_rate_hz;
  for (int i = 0; i < capture.NumFrames(); ++i) {
    Eigen::VectorXd frame = motion.Frame(2 * i);
    // Root translation channels are the first three of the humanoid's root.
    frame.head<3>() += root_offset_m;
    result.frames.push_back(i);
    result.states.push_back(result.body.layout.SelectState(frame));
    ComputeJointTransforms(skeleton, frame, &world_from_joint);
    truth.joints.push_back(EvalJointPositions(set, world_from_joint));
  }
  return truth;
}

class WriteOverlaysTest : public ::testing::Test {
 protected:
  static testing::TestCaptureOptions CaptureOptions() {
    testing::TestCaptureOptions options;
    options.width = 240;
    options.height = 180;
    return options;
  }
  void SetUp() override { dir_ = testing::SharedTestCapture(CaptureOptions()); }
  fs::path dir_;
};

TEST_F(WriteOverlaysTest, TheTestResultReproducesTheGroundTruthJoints) {
  const Capture capture = Capture::Open(dir_);
  const TruthResult truth = MakeTruthResult(capture, CaptureOptions());
  const std::vector<EvalJointArray> gt =
      JointsInEvalOrder(*capture.ReadGroundTruthJoints(), "ground truth");
  ASSERT_EQ(gt.size(), truth.joints.size());
  for (std::size_t k = 0; k < gt.size(); ++k)
    for (int i = 0; i < kNumEvalJoints; ++i)
      EXPECT_LT((gt[k][i] - truth.joints[k][i]).norm(), 1e-5) << "frame " << k << " joint " << i;
}

// Fraction of the overlay's tracked-colour pixels (that were not that colour in the camera image)
// within 3 px of the ground-truth mask's outer contour.
double OutlineNearTruthFraction(const Capture& capture, const fs::path& out, int camera, int frame,
                                std::int64_t* count) {
  const RgbImage overlay =
      ReadImageRgb(out / capture.rig().cameras[camera].name / fmt::format("{:06}.png", frame));
  const RgbImage original = capture.ReadFrame(camera, frame);
  BitMask contour;
  ExtractOuterContour(MaskFromGray(capture.ReadGroundTruthMask(camera, frame)), &contour);
  const std::vector<double> distance = BruteDistance(contour);
  std::int64_t near = 0, total = 0;
  for (int y = 0; y < overlay.height; ++y)
    for (int x = 0; x < overlay.width; ++x) {
      if (!HasColour(overlay, x, y, kTrackedColour) || HasColour(original, x, y, kTrackedColour))
        continue;
      ++total;
      near += distance[y * overlay.width + x] <= 3.0;
    }
  *count = total;
  return total ? static_cast<double>(near) / total : 0.0;
}

TEST_F(WriteOverlaysTest, TrackedOutlineFollowsTheTruthMaskAndAShiftedOneDoesNot) {
  const Capture capture = Capture::Open(dir_);
  OverlayOptions options;
  options.style.skeleton = false;
  options.style.truth = false;
  options.style.text = false;
  options.video = false;
  for (const Eigen::Vector3d& offset : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.15, 0, 0.1)}) {
    const fs::path out = testing::MakeTempDir() / "overlay";
    fs::create_directories(out);
    const TruthResult truth = MakeTruthResult(capture, CaptureOptions(), offset);
    WriteOverlays(capture, truth.result, options, out);
    for (int c = 0; c < capture.NumCameras(); ++c) {
      for (int frame : {0, capture.NumFrames() - 1}) {
        std::int64_t count = 0;
        const double fraction = OutlineNearTruthFraction(capture, out, c, frame, &count);
        EXPECT_GT(count, 100) << "camera " << c << " frame " << frame;
        if (offset.isZero()) {
          EXPECT_GT(fraction, 0.97) << "camera " << c << " frame " << frame;
        } else {
          EXPECT_LT(fraction, 0.6) << "camera " << c << " frame " << frame;
        }
      }
    }
  }
}

TEST_F(WriteOverlaysTest, StickFiguresAreDrawnAtTheProjectedJoints) {
  const Capture capture = Capture::Open(dir_);
  TruthResult truth = MakeTruthResult(capture, CaptureOptions());
  // Tracked joints given explicitly, 0.27 m off the truth so both figures are visible.
  truth.result.joints.frame_rate_hz = 60;
  for (int i = kNumEvalJoints - 1; i >= 0; --i)
    truth.result.joints.joint_names.insert(truth.result.joints.joint_names.begin(),
                                           EvalJointName(static_cast<EvalJoint>(i)));
  std::vector<EvalJointArray> tracked = truth.joints;
  for (auto& frame : tracked)
    for (auto& joint : frame) joint += Eigen::Vector3d(0.25, 0.1, 0);
  for (const auto& frame : tracked)
    truth.result.joints.positions.emplace_back(frame.begin(), frame.end());
  OverlayOptions options;
  options.style.outline = false;
  options.style.text = false;
  options.video = false;
  options.frames = {3};
  const fs::path out = testing::MakeTempDir() / "overlay";
  fs::create_directories(out);
  const OverlaySummary summary = WriteOverlays(capture, truth.result, options, out);
  EXPECT_TRUE(summary.truth_joints);
  EXPECT_NEAR(summary.mean_joint_error_mm, 1000 * std::hypot(0.25, 0.1), 1e-6);
  const std::vector<EvalJointArray> gt =
      JointsInEvalOrder(*capture.ReadGroundTruthJoints(), "ground truth");
  int hits[2] = {0, 0}, in_image[2] = {0, 0};  // tracked, truth
  for (int c = 0; c < capture.NumCameras(); ++c) {
    const Camera& camera = capture.rig().cameras[c];
    const RgbImage overlay = ReadImageRgb(out / camera.name / "000003.png");
    for (int i = 0; i < kNumEvalJoints; ++i) {
      if (std::string(EvalJointName(static_cast<EvalJoint>(i))).rfind("r_", 0) == 0) continue;
      for (int which : {0, 1}) {
        const Eigen::Vector3d& joint = which == 0 ? tracked[3][i] : gt[3][i];
        const std::optional<Eigen::Vector2d> p = camera.Project(joint);
        if (!p || !camera.InImage(*p)) continue;
        const int x = static_cast<int>(std::lround(p->x())), y = static_cast<int>(std::lround(p->y()));
        ++in_image[which];
        hits[which] += HasColour(overlay, x, y, which == 0 ? kTrackedColour : kTruthColour);
      }
    }
  }
  ASSERT_GT(in_image[0], 10);
  ASSERT_GT(in_image[1], 10);
  // Dots may cover each other where limbs cross (tracked is drawn over truth); nearly all show.
  EXPECT_GE(hits[0], in_image[0] * 9 / 10);
  EXPECT_GE(hits[1], in_image[1] * 7 / 10);
}

TEST_F(WriteOverlaysTest, WritesFramesVideosAndContactSheet) {
  const Capture capture = Capture::Open(dir_);
  const TruthResult truth = MakeTruthResult(capture, CaptureOptions());
  const fs::path out = testing::MakeTempDir() / "overlay";
  fs::create_directories(out);
  int calls = 0, last_done = 0, last_total = 0;
  OverlayOptions options;
  const OverlaySummary summary =
      WriteOverlays(capture, truth.result, options, out, [&](int done, int total) {
        ++calls;
        last_done = done;
        last_total = total;
      });
  const int n = capture.NumFrames();
  EXPECT_EQ(summary.images, n * capture.NumCameras());
  EXPECT_EQ(calls, summary.images);
  EXPECT_EQ(last_done, last_total);
  EXPECT_TRUE(summary.truth_joints);
  EXPECT_TRUE(summary.truth_masks);
  EXPECT_LT(summary.mean_joint_error_mm, 0.01);
  EXPECT_EQ(summary.sheet_frames, DefaultSheetFrames(summary.frames, 4));
  for (const Camera& camera : capture.rig().cameras) {
    int pngs = 0;
    for (const auto& entry : fs::directory_iterator(out / camera.name)) {
      const RgbImage image = ReadImageRgb(entry.path());
      EXPECT_EQ(image.width, camera.width);
      EXPECT_EQ(image.height, camera.height);
      ++pngs;
    }
    EXPECT_EQ(pngs, n);
    VideoReader video(out / (camera.name + ".mp4"));
    EXPECT_EQ(video.width(), camera.width);
    EXPECT_EQ(video.height(), camera.height);
    int decoded = 0;
    RgbImage frame;
    while (video.Read(&frame)) ++decoded;
    EXPECT_EQ(decoded, n);
    // The first overlay differs from the camera image (something was drawn).
    EXPECT_NE(ReadImageRgb(out / camera.name / "000000.png"), capture.ReadFrame(0, 0));
  }
  const RgbImage sheet = ReadImageRgb(out / "contact_sheet.png");
  const int tile_w = static_cast<int>(std::lround(CaptureOptions().width * 0.5));
  const int tile_h = static_cast<int>(std::lround(CaptureOptions().height * 0.5));
  const int g = kContactSheetGapPx;
  const int rows = static_cast<int>(summary.sheet_frames.size());
  EXPECT_EQ(sheet.width, g + capture.NumCameras() * (tile_w + g));
  EXPECT_EQ(sheet.height, kContactSheetHeaderPx + rows * (tile_h + g));
  EXPECT_EQ(summary.sheet_width, sheet.width);
  EXPECT_EQ(summary.sheet_height, sheet.height);
}

TEST_F(WriteOverlaysTest, FrameAndCameraSelectionAndThreadInvariance) {
  const Capture capture = Capture::Open(dir_);
  const TruthResult truth = MakeTruthResult(capture, CaptureOptions());
  const std::string second = capture.rig().cameras[1].name;
  OverlayOptions options;
  options.frames = {4, 2, 2};
  options.sheet_frames = {1};
  options.cameras = {second};
  options.video = false;
  std::vector<std::string> bytes;
  for (int threads : {1, 2}) {
    options.threads = threads;
    const fs::path out = testing::MakeTempDir() / "overlay";
    fs::create_directories(out);
    const OverlaySummary summary = WriteOverlays(capture, truth.result, options, out);
    EXPECT_EQ(summary.frames, (std::vector<int>{2, 4}));
    EXPECT_EQ(summary.sheet_frames, (std::vector<int>{1}));
    EXPECT_EQ(summary.cameras, (std::vector<std::string>{second}));
    EXPECT_FALSE(fs::exists(out / capture.rig().cameras[0].name));
    EXPECT_FALSE(fs::exists(out / (second + ".mp4")));
    std::vector<std::string> files;
    for (const auto& entry : fs::directory_iterator(out / second))
      files.push_back(entry.path().filename().string());
    std::sort(files.begin(), files.end());
    EXPECT_EQ(files, (std::vector<std::string>{"000002.png", "000004.png"}));
    const RgbImage sheet = ReadImageRgb(out / "contact_sheet.png");
    EXPECT_EQ(sheet.height, kContactSheetHeaderPx + 90 + kContactSheetGapPx);
    bytes.push_back(ReadFileToString(out / second / "000004.png") +
                    ReadFileToString(out / "contact_sheet.png"));
  }
  EXPECT_EQ(bytes[0], bytes[1]);
}

TEST_F(WriteOverlaysTest, BadInputIsRejectedBeforeDrawing) {
  const Capture capture = Capture::Open(dir_);
  const TruthResult truth = MakeTruthResult(capture, CaptureOptions());
  const fs::path out = testing::MakeTempDir() / "overlay";
  fs::create_directories(out);
  auto expect_error = [&](const TrackingResult& result, const OverlayOptions& options,
                          const std::string& needle) {
    try {
      WriteOverlays(capture, result, options, out);
      ADD_FAILURE() << "no error; expected one containing '" << needle << "'";
    } catch (const InvalidInputError& error) {
      EXPECT_NE(std::string(error.what()).find(needle), std::string::npos) << error.what();
    }
    EXPECT_TRUE(fs::is_empty(out)) << needle;
  };
  OverlayOptions options;
  {
    TrackingResult result = truth.result;
    result.frames.back() = capture.NumFrames() + 3;
    expect_error(result, options, fmt::format("tracked frame {} is outside", capture.NumFrames() + 3));
  }
  {
    TrackingResult result = truth.result;
    result.states[1].conservativeResize(result.states[1].size() - 1);
    expect_error(result, options, "values, the body layout");
  }
  {
    TrackingResult result = truth.result;
    result.joints.joint_names = {"pelvis"};
    result.joints.positions.assign(result.frames.size(), {Eigen::Vector3d::Zero()});
    expect_error(result, options, "no joint 'thorax'");
  }
  {
    TrackingResult result = truth.result;
    result.frames.pop_back();
    expect_error(result, options, "states for");
  }
  OverlayOptions bad = options;
  bad.cameras = {"nosuchcam"};
  expect_error(truth.result, bad, "no camera 'nosuchcam' (cameras: ");
  bad = options;
  bad.frames = {capture.NumFrames()};
  expect_error(truth.result, bad, fmt::format("frame {} was not tracked", capture.NumFrames()));
  bad = options;
  bad.sheet_frames = {-1};
  expect_error(truth.result, bad, "contact-sheet frame -1 was not tracked");
  bad = options;
  bad.sheet_scale = 1.5;
  expect_error(truth.result, bad, "scale");
}

}  // namespace
}  // namespace markerless
