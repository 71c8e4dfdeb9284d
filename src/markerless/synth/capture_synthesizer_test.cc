#include "markerless/synth/capture_synthesizer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "markerless/body/body_builders.h"
#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/geometry/rotation.h"
#include "markerless/image/image_io.h"
#include "markerless/io/asf_amc.h"
#include "markerless/io/bvh.h"
#include "markerless/io/calibration_io.h"
#include "markerless/io/capture.h"
#include "markerless/io/motion_io.h"
#include "markerless/render/silhouette.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/random.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;

// Small, fast fixture: the humanoid walking 0.2 s at 120 Hz (24 source frames -> 12 frames at
// 60 Hz), the procedural body, 3 cameras at 160x120, 2 background frames per period.
struct Scene {
  Skeleton skeleton = MakeSampleHumanoid();
  Motion motion;
  BodyModel body;
  Rig rig;
  Scene() {
    motion = MakeWalkMotion(skeleton, {.duration_s = 0.2, .frame_rate_hz = 120.0,
                                       .path_radius_m = 1.0});
    body = MakeProceduralBody(skeleton);
    rig = MakePresetRig("ring:3", 160, 120);
  }
};

const Scene& TheScene() {
  static const Scene scene;
  return scene;
}

SynthOptions SmallOptions() {
  SynthOptions options;
  options.background_frames_per_period = 2;
  options.seed = 7;
  return options;
}

// Every file under `dir` (relative path -> bytes).
std::map<std::string, std::string> ReadTree(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    if (entry.is_regular_file())
      files[fs::relative(entry.path(), dir).string()] = ReadFileToString(entry.path());
  return files;
}

std::map<std::string, std::string> Only(const std::map<std::string, std::string>& files,
                                        const std::string& prefix) {
  std::map<std::string, std::string> kept;
  for (const auto& [name, bytes] : files)
    if (name.rfind(prefix, 0) == 0) kept[name] = bytes;
  return kept;
}

// Evaluation joints of one frame of (skeleton, motion) in the motion's own frame.
std::array<Eigen::Vector3d, kNumEvalJoints> JointsOf(const Skeleton& skeleton,
                                                     const Motion& motion, int frame) {
  JointTransforms transforms;
  ComputeJointTransforms(skeleton, motion.Frame(frame), &transforms);
  return EvalJointPositions(MakeEvalJointSet(skeleton), transforms);
}

TEST(SourceFramesForRate, SubsamplesIntegerRatiosExactlyAndOthersByNearestFrame) {
  EXPECT_EQ(SourceFramesForRate(0, 9, 120, 60), (std::vector<int>{0, 2, 4, 6, 8}));
  EXPECT_EQ(SourceFramesForRate(3, 10, 120, 60), (std::vector<int>{3, 5, 7, 9}));
  EXPECT_EQ(SourceFramesForRate(0, 5, 60, 60), (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(SourceFramesForRate(0, 8, 120, 30), (std::vector<int>{0, 4, 8}));
  // 120 -> 50 Hz: source times i * 2.4 frames, rounded to the nearest frame.
  EXPECT_EQ(SourceFramesForRate(0, 12, 120, 50), (std::vector<int>{0, 2, 5, 7, 10, 12}));
  // A rate read back as 1 / frame_time.
  EXPECT_EQ(SourceFramesForRate(0, 6, 1.0 / (1.0 / 120.0), 60), (std::vector<int>{0, 2, 4, 6}));
  EXPECT_THROW(SourceFramesForRate(0, 9, 60, 120), InvalidInputError);  // never upsampled
  EXPECT_THROW(SourceFramesForRate(5, 4, 120, 60), InvalidInputError);
  EXPECT_THROW(SourceFramesForRate(0, 4, 120, 0), InvalidInputError);
}

TEST(WorldFromMotion, TurnsYUpIntoZUp) {
  const Eigen::Isometry3d y = WorldFromMotion(Eigen::Vector3d::UnitY(), Eigen::Vector3d(1, 2, 3));
  EXPECT_TRUE(y.linear().isIdentity(0));
  EXPECT_EQ(y.translation(), Eigen::Vector3d(1, 2, 3));
  const Eigen::Isometry3d z = WorldFromMotion(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::Zero());
  EXPECT_TRUE((z.linear() * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitZ(), 1e-15));
  EXPECT_TRUE((z.linear() * Eigen::Vector3d::UnitZ()).isApprox(-Eigen::Vector3d::UnitY(), 1e-15));
  EXPECT_THROW(WorldFromMotion(Eigen::Vector3d::UnitX(), Eigen::Vector3d::Zero()),
               InvalidInputError);
}

TEST(PlaceMotion, EveryJointMovesByTheWorldTransform) {
  const Scene& scene = TheScene();
  RandomStream random(3);
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::Isometry3d world_from_motion = Eigen::Isometry3d::Identity();
    world_from_motion.linear() =
        ExpRotation(Eigen::Vector3d(random.Normal(), random.Normal(), random.Normal()));
    world_from_motion.translation() = Eigen::Vector3d(random.Normal(), random.Normal(), 0.5);
    const Motion placed = PlaceMotion(scene.skeleton, scene.motion, world_from_motion);
    ASSERT_EQ(placed.NumFrames(), scene.motion.NumFrames());
    for (int f = 0; f < placed.NumFrames(); f += 5) {
      const auto before = ComputeJointPositions(scene.skeleton, scene.motion.Frame(f));
      const auto after = ComputeJointPositions(scene.skeleton, placed.Frame(f));
      for (int j = 0; j < scene.skeleton.NumJoints(); ++j)
        EXPECT_LT((after[j] - world_from_motion * before[j]).norm(), 1e-9)
            << "trial " << trial << " frame " << f << " joint " << j;
    }
    // Unwrapped: consecutive root angles never jump by more than pi.
    for (int f = 1; f < placed.NumFrames(); ++f)
      for (int c = 0; c < 6; ++c)
        EXPECT_LT(std::abs(placed.frames(f, c) - placed.frames(f - 1, c)), std::numbers::pi);
  }
}

TEST(PlaceMotion, NamesTheMissingRootChannel) {
  Skeleton skeleton;
  Joint root;
  root.name = "root";
  root.channels = {DofType::kTx, DofType::kTy, DofType::kTz, DofType::kRy};  // heading only
  skeleton.AddJoint(root);
  Motion motion;
  motion.frames = FrameMatrix::Zero(2, 4);
  // A translation is fine, a tilt is not.
  const Motion moved =
      PlaceMotion(skeleton, motion, WorldFromMotion(Eigen::Vector3d::UnitY(), {1, 0, 2}));
  EXPECT_DOUBLE_EQ(moved.frames(1, 0), 1.0);
  EXPECT_DOUBLE_EQ(moved.frames(1, 2), 2.0);
  try {
    PlaceMotion(skeleton, motion, WorldFromMotion(Eigen::Vector3d::UnitZ(), {0, 0, 0}));
    FAIL() << "no error";
  } catch (const InvalidInputError& error) {
    EXPECT_NE(std::string(error.what()).find("Rx"), std::string::npos) << error.what();
  }
}

TEST(TransformRigWorld, ProjectsTransformedPointsToTheSamePixels) {
  const Rig rig = MakePresetRig("ring:4", 160, 120);
  const Eigen::Isometry3d new_from_old = WorldFromMotion(Eigen::Vector3d::UnitZ(), {0.3, -1, 2});
  const Rig moved = TransformRigWorld(rig, new_from_old);
  const Eigen::Vector3d point(0.2, 1.1, -0.4);
  for (int c = 0; c < rig.NumCameras(); ++c) {
    const auto a = rig.cameras[c].Project(point);
    const auto b = moved.cameras[c].Project(new_from_old * point);
    ASSERT_TRUE(a && b);
    EXPECT_LT((*a - *b).norm(), 1e-9);
  }
}

TEST(PerturbCalibration, MovesEachCameraByExactlyTheGivenAmounts) {
  const Rig rig = MakePresetRig("ring:4", 160, 120);
  const Rig same = PerturbCalibration(rig, 0, 0, 0, 5);
  for (int c = 0; c < rig.NumCameras(); ++c) {
    EXPECT_TRUE(same.cameras[c].cam_from_world.isApprox(rig.cameras[c].cam_from_world, 1e-15));
    EXPECT_EQ(same.cameras[c].fx, rig.cameras[c].fx);
  }
  const Rig perturbed = PerturbCalibration(rig, 0.5, 0.01, 0.02, 5);
  for (int c = 0; c < rig.NumCameras(); ++c) {
    const Camera& a = rig.cameras[c];
    const Camera& b = perturbed.cameras[c];
    EXPECT_NEAR(RotationAngleBetween(a.cam_from_world.linear(), b.cam_from_world.linear()),
                0.5 * std::numbers::pi / 180, 1e-12);
    EXPECT_NEAR((a.CentreInWorld() - b.CentreInWorld()).norm(), 0.01, 1e-12);
    EXPECT_NEAR(std::abs(b.fx / a.fx - 1), 0.02, 1e-12);
    EXPECT_DOUBLE_EQ(b.fx / a.fx, b.fy / a.fy);
    EXPECT_EQ(b.cx, a.cx);
  }
  // Reproducible from the seed, different for another seed.
  EXPECT_TRUE(PerturbCalibration(rig, 0.5, 0.01, 0.02, 5).cameras[1].cam_from_world.isApprox(
      perturbed.cameras[1].cam_from_world, 0));
  EXPECT_FALSE(PerturbCalibration(rig, 0.5, 0.01, 0.02, 6).cameras[1].cam_from_world.isApprox(
      perturbed.cameras[1].cam_from_world, 1e-9));
}

TEST(SynthOptions, CheckNamesTheBadField) {
  EXPECT_EQ(SynthOptions().Check(), "");
  SynthOptions options;
  options.frame_rate_hz = 0;
  EXPECT_NE(options.Check().find("frame rate"), std::string::npos);
  options = {};
  options.world_up = {1, 0, 0};
  EXPECT_NE(options.Check().find("world up"), std::string::npos);
  options = {};
  options.background_periods = 0;
  EXPECT_NE(options.Check().find("periods"), std::string::npos);
  options = {};
  options.render.sensor.noise_sigma = -1;
  EXPECT_NE(options.Check(), "");
  options = {};
  options.calibration_focal_error = std::nan("");
  EXPECT_NE(options.Check().find("focal"), std::string::npos);
}

// One synthesis shared by the tests that only read it.
class SynthesizedCapture : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(testing::MakeTempDir() / "capture");
    summary_ = new SynthSummary(SynthesizeCapture(TheScene().skeleton, TheScene().motion,
                                                  TheScene().body, TheScene().rig,
                                                  SmallOptions(), *dir_));
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete summary_;
  }
  static fs::path* dir_;
  static SynthSummary* summary_;
};
fs::path* SynthesizedCapture::dir_ = nullptr;
SynthSummary* SynthesizedCapture::summary_ = nullptr;

TEST_F(SynthesizedCapture, ReopensAndValidatesWithTheExpectedCounts) {
  const Capture capture = Capture::Open(*dir_);
  EXPECT_EQ(capture.NumCameras(), 3);
  EXPECT_EQ(capture.NumFrames(), 12);  // 24 source frames at 120 Hz -> 60 Hz
  EXPECT_EQ(capture.NumBackgroundFrames(), 6);
  EXPECT_EQ(capture.manifest().background_periods, 3);
  EXPECT_DOUBLE_EQ(capture.manifest().frame_rate_hz, 60.0);
  EXPECT_TRUE(capture.HasGroundTruthMasks());
  EXPECT_EQ(summary_->frames, 12);
  EXPECT_EQ(summary_->cameras, 3);
  EXPECT_EQ(summary_->background_frames, 6);
  EXPECT_EQ(summary_->source_frames, (std::vector<int>{0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22}));
  EXPECT_FALSE(fs::exists(fs::path(dir_->string() + ".partial")));
  const RgbImage frame = capture.ReadFrame(2, 11);
  EXPECT_EQ(frame.width, 160);
  EXPECT_EQ(frame.height, 120);
  EXPECT_EQ(capture.ReadBackgroundFrame(0, 5).width, 160);
  const auto& provenance = capture.manifest().provenance;
  EXPECT_EQ(provenance.at("tool"), "markerless synth");
  EXPECT_EQ(provenance.at("seed"), "7");
  EXPECT_TRUE(provenance.count("options"));
  EXPECT_TRUE(fs::exists(*dir_ / "ground_truth" / "calibration_true.yml"));
  EXPECT_NE(summary_->ToString().find("12 frames x 3 cameras"), std::string::npos);
}

TEST_F(SynthesizedCapture, GroundTruthJointsFallInsideTheirMasks) {
  EXPECT_GE(summary_->mask_joint_hit_rate, 0.99);
  // Recomputed from the files: joints.json projected through the calibration onto the masks.
  const Capture capture = Capture::Open(*dir_);
  const std::optional<GroundTruthJoints> joints = capture.ReadGroundTruthJoints();
  ASSERT_TRUE(joints);
  ASSERT_EQ(joints->NumFrames(), 12);
  ASSERT_EQ(joints->joint_names.size(), kNumEvalJoints);
  EXPECT_EQ(joints->joint_names[0], "pelvis");
  std::int64_t inside = 0, hits = 0;
  for (int c = 0; c < capture.NumCameras(); ++c) {
    const Camera& camera = capture.rig().cameras[c];
    for (int f = 0; f < capture.NumFrames(); ++f) {
      const GrayImage mask = capture.ReadGroundTruthMask(c, f);
      ASSERT_EQ(mask.width, camera.width);
      std::int64_t set = 0;
      for (std::uint8_t value : mask.data) {
        EXPECT_TRUE(value == 0 || value == 255);
        set += value == 255;
      }
      EXPECT_GT(set, 100) << "camera " << c << " frame " << f;  // the actor is in view
      for (const Eigen::Vector3d& joint : joints->positions[f]) {
        const auto pixel = camera.Project(joint);
        if (!pixel || !camera.InImage(*pixel)) continue;
        ++inside;
        hits += mask.at(static_cast<int>(std::floor(pixel->x() + 0.5)),
                        static_cast<int>(std::floor(pixel->y() + 0.5))) == 255;
      }
    }
  }
  EXPECT_EQ(inside, summary_->joints_in_image);
  EXPECT_EQ(inside, 12 * 3 * kNumEvalJoints);  // the whole actor is in every view
  EXPECT_DOUBLE_EQ(static_cast<double>(hits) / inside, summary_->mask_joint_hit_rate);
}

TEST_F(SynthesizedCapture, GroundTruthIsTheSubsampledSourceMotion) {
  const Scene& scene = TheScene();
  const GroundTruthJoints joints = ReadGroundTruthJoints(*dir_ / "ground_truth" / "joints.json");
  for (int i = 0; i < joints.NumFrames(); ++i) {
    const auto expected = JointsOf(scene.skeleton, scene.motion, 2 * i);  // Y-up: identity placement
    for (int j = 0; j < kNumEvalJoints; ++j)
      EXPECT_LT((joints.positions[i][j] - expected[j]).norm(), 1e-9) << "frame " << i;
  }
  // The BVH holds the same poses at 60 Hz, in metres.
  const BvhData bvh = ReadBvh(*dir_ / "ground_truth" / "motion.bvh");
  EXPECT_DOUBLE_EQ(bvh.metres_per_unit, 1.0);
  EXPECT_NEAR(bvh.motion.frame_time, 1.0 / 60, 1e-9);
  Motion every_other;
  every_other.frame_time = 1.0 / 60;
  every_other.frames.resize(12, scene.motion.frames.cols());
  for (int i = 0; i < 12; ++i) every_other.frames.row(i) = scene.motion.frames.row(2 * i);
  EXPECT_LT(MaxJointPositionDifference(scene.skeleton, every_other, bvh.skeleton, bvh.motion), 1e-6);
}

TEST_F(SynthesizedCapture, SameSeedIsBitIdenticalForAnyThreadCountAndAnotherSeedDiffers) {
  const Scene& scene = TheScene();
  const fs::path base = testing::MakeTempDir();
  SynthOptions options = SmallOptions();
  options.threads = 1;
  SynthesizeCapture(scene.skeleton, scene.motion, scene.body, scene.rig, options, base / "one");
  options.threads = 2;
  SynthesizeCapture(scene.skeleton, scene.motion, scene.body, scene.rig, options, base / "two");
  options.seed = 8;
  SynthesizeCapture(scene.skeleton, scene.motion, scene.body, scene.rig, options, base / "other");
  const auto first = ReadTree(*dir_), one = ReadTree(base / "one"), two = ReadTree(base / "two"),
             other = ReadTree(base / "other");
  ASSERT_EQ(Only(first, "frames/").size(), 36u);
  ASSERT_EQ(Only(first, "background/").size(), 18u);
  ASSERT_EQ(Only(first, "ground_truth/masks/").size(), 36u);
  for (const char* folder : {"frames/", "background/", "ground_truth/"}) {
    EXPECT_TRUE(Only(first, folder) == Only(one, folder)) << folder;
    EXPECT_TRUE(Only(first, folder) == Only(two, folder)) << folder;
  }
  EXPECT_EQ(first.at("calibration.yml"), two.at("calibration.yml"));
  // Another seed: other noise in every frame, the same actor coverage.
  const auto frames = Only(first, "frames/"), other_frames = Only(other, "frames/");
  for (const auto& [name, bytes] : frames) EXPECT_NE(bytes, other_frames.at(name)) << name;
  EXPECT_TRUE(Only(first, "ground_truth/masks/") == Only(other, "ground_truth/masks/"));
}

TEST_F(SynthesizedCapture, CalibrationErrorChangesTheCalibrationButNotTheImages) {
  const Scene& scene = TheScene();
  SynthOptions options = SmallOptions();
  options.calibration_rotation_error_deg = 1.0;
  options.calibration_translation_error_m = 0.02;
  options.calibration_focal_error = 0.01;
  const fs::path dir = testing::MakeTempDir() / "calib_error";
  SynthesizeCapture(scene.skeleton, scene.motion, scene.body, scene.rig, options, dir);
  const auto exact = ReadTree(*dir_), perturbed = ReadTree(dir);
  for (const char* folder : {"frames/", "background/", "ground_truth/masks/"})
    EXPECT_TRUE(Only(exact, folder) == Only(perturbed, folder)) << folder;
  EXPECT_EQ(exact.at("ground_truth/calibration_true.yml"),
            perturbed.at("ground_truth/calibration_true.yml"));
  EXPECT_NE(exact.at("calibration.yml"), perturbed.at("calibration.yml"));
  const Rig written = ReadCalibration(dir / "calibration.yml");
  const Rig truth = ReadCalibration(dir / "ground_truth" / "calibration_true.yml");
  ASSERT_EQ(written.NumCameras(), 3);
  for (int c = 0; c < 3; ++c) {
    const Camera& a = truth.cameras[c];
    const Camera& b = written.cameras[c];
    EXPECT_NEAR(RotationAngleBetween(a.cam_from_world.linear(), b.cam_from_world.linear()),
                std::numbers::pi / 180, 1e-6);
    EXPECT_NEAR((a.CentreInWorld() - b.CentreInWorld()).norm(), 0.02, 1e-6);
    EXPECT_NEAR(std::abs(b.fx / a.fx - 1), 0.01, 1e-6);
    EXPECT_NEAR((a.cam_from_world.matrix() - scene.rig.cameras[c].cam_from_world.matrix()).norm(),
                0, 1e-9);
  }
  // The capture still opens (the manifest names the perturbed file).
  EXPECT_NO_THROW(Capture::Open(dir));
}

TEST(SynthesizeCapture, ZUpWorldTurnsMotionAndRigTogether) {
  const Scene& scene = TheScene();
  SynthOptions options = SmallOptions();
  options.world_up = Eigen::Vector3d::UnitZ();
  const Rig rig = LoadSynthRig("ring:3", 160, 120, options.world_up);
  const fs::path dir = testing::MakeTempDir() / "zup";
  const SynthSummary summary =
      SynthesizeCapture(scene.skeleton, scene.motion, scene.body, rig, options, dir);
  EXPECT_GE(summary.mask_joint_hit_rate, 0.99);
  const Capture capture = Capture::Open(dir);
  EXPECT_TRUE(capture.manifest().world_up.isApprox(Eigen::Vector3d::UnitZ()));
  const GroundTruthJoints joints = *capture.ReadGroundTruthJoints();
  const Eigen::Matrix3d z_from_y = AxisRotation(Axis::kX, std::numbers::pi / 2);
  for (int i = 0; i < joints.NumFrames(); ++i) {
    const auto expected = JointsOf(scene.skeleton, scene.motion, 2 * i);
    for (int j = 0; j < kNumEvalJoints; ++j)
      EXPECT_LT((joints.positions[i][j] - z_from_y * expected[j]).norm(), 1e-9);
    EXPECT_GT(joints.positions[i][2].z(), 1.3);  // the head is high along +Z
  }
  // The BVH is in the same Z-up world.
  const BvhData bvh = ReadBvh(dir / "ground_truth" / "motion.bvh");
  JointTransforms transforms;
  ComputeJointTransforms(bvh.skeleton, bvh.motion.Frame(3), &transforms);
  EXPECT_LT((transforms[0].translation() - joints.positions[3][0]).norm(), 1e-6);
}

TEST(SynthesizeCapture, RefusesAnExistingFolderWithoutOverwriteAndLeavesItUntouched) {
  const Scene& scene = TheScene();
  const fs::path dir = testing::MakeTempDir() / "existing";
  fs::create_directories(dir);
  WriteFileAtomically(dir / "keep.txt", [](std::ostream& out) { out << "mine"; });
  SynthOptions options = SmallOptions();
  EXPECT_THROW(SynthesizeCapture(scene.skeleton, scene.motion, scene.body, scene.rig, options, dir),
               InvalidInputError);
  EXPECT_EQ(ReadFileToString(dir / "keep.txt"), "mine");
  EXPECT_FALSE(fs::exists(dir / "capture.json"));
  options.overwrite = true;
  SynthesizeCapture(scene.skeleton, scene.motion, scene.body, scene.rig, options, dir);
  EXPECT_FALSE(fs::exists(dir / "keep.txt"));
  EXPECT_NO_THROW(Capture::Open(dir));
}

TEST(SynthesizeCapture, FailureMidwayLeavesNoFolderAndKeepsAnOldOne) {
  const Scene& scene = TheScene();
  const fs::path base = testing::MakeTempDir();
  auto fail_after_first_block = [](int done, int total) {
    EXPECT_LT(done, total);
    throw IoError("simulated failure");
  };
  EXPECT_THROW(SynthesizeCapture(scene.skeleton, scene.motion, scene.body, scene.rig,
                                 SmallOptions(), base / "new", fail_after_first_block),
               IoError);
  EXPECT_FALSE(fs::exists(base / "new"));
  EXPECT_FALSE(fs::exists(base / "new.partial"));
  // With --overwrite, an old capture survives a failed replacement.
  fs::create_directories(base / "old");
  WriteFileAtomically(base / "old" / "keep.txt", [](std::ostream& out) { out << "old"; });
  SynthOptions options = SmallOptions();
  options.overwrite = true;
  EXPECT_THROW(SynthesizeCapture(scene.skeleton, scene.motion, scene.body, scene.rig, options,
                                 base / "old", fail_after_first_block),
               IoError);
  EXPECT_EQ(ReadFileToString(base / "old" / "keep.txt"), "old");
  EXPECT_FALSE(fs::exists(base / "old.partial"));
}

TEST(SynthesizeCapture, RejectsBadInputBeforeWritingAnything) {
  const Scene& scene = TheScene();
  const fs::path dir = testing::MakeTempDir() / "bad";
  auto expect_rejected = [&](const SynthOptions& options, const Motion& motion,
                             const std::string& fragment) {
    try {
      SynthesizeCapture(scene.skeleton, motion, scene.body, scene.rig, options, dir);
      ADD_FAILURE() << "no error for " << fragment;
    } catch (const InvalidInputError& error) {
      EXPECT_NE(std::string(error.what()).find(fragment), std::string::npos) << error.what();
    }
    EXPECT_FALSE(fs::exists(dir));
    EXPECT_FALSE(fs::exists(dir.string() + ".partial"));
  };
  SynthOptions options = SmallOptions();
  options.last_frame = scene.motion.NumFrames();  // one past the end
  expect_rejected(options, scene.motion, "past the end");
  options = SmallOptions();
  options.first_frame = 100;
  options.last_frame = 120;
  expect_rejected(options, scene.motion, "past the end");
  options = SmallOptions();
  options.frame_rate_hz = 240;  // above the 120 Hz source
  expect_rejected(options, scene.motion, "above the motion's rate");
  options = SmallOptions();
  options.backdrop = "no-such-backdrop";
  expect_rejected(options, scene.motion, "no-such-backdrop");
  Motion nan_motion = scene.motion;
  nan_motion.frames(4, 4) = std::nan("");  // a selected (even) frame
  expect_rejected(SmallOptions(), nan_motion, "non-finite");
  Motion wrong_width = scene.motion;
  wrong_width.frames.conservativeResize(Eigen::NoChange, 5);
  expect_rejected(SmallOptions(), wrong_width, "channels");

  // A body of another skeleton (one joint renamed).
  Skeleton renamed;
  for (const Joint& joint : scene.skeleton.joints()) {
    Joint copy = joint;
    if (copy.name == "head") copy.name = "skull";
    renamed.AddJoint(copy);
  }
  EXPECT_THROW(SynthesizeCapture(scene.skeleton, scene.motion, MakeProceduralBody(renamed),
                                 scene.rig, SmallOptions(), dir),
               InvalidInputError);
  EXPECT_FALSE(fs::exists(dir));
  EXPECT_THROW(SynthesizeCapture(scene.skeleton, scene.motion, scene.body, Rig{}, SmallOptions(),
                                 dir),
               InvalidInputError);
  EXPECT_FALSE(fs::exists(dir));
}

TEST(SynthesizeCapture, CmuWalkAt120HzSubsampledTo60Hz) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const SkeletonMotion cmu =
      ReadMotionFiles({testing::SharedDataFile("cmu_asf_amc/07-walk.asf"),
                       testing::SharedDataFile("cmu_asf_amc/07_05-walk.amc")});
  ASSERT_NEAR(cmu.motion.frame_time, 1.0 / 120, 1e-12);
  const BodyModel body = MakeProceduralBody(cmu.skeleton);
  SynthOptions options = SmallOptions();
  options.first_frame = 200;
  options.last_frame = 239;
  const Rig rig = MakePresetRig("ring:4", 160, 120);
  const fs::path dir = testing::MakeTempDir() / "cmu";
  const SynthSummary summary =
      SynthesizeCapture(cmu.skeleton, cmu.motion, body, rig, options, dir);
  EXPECT_EQ(summary.frames, 20);
  EXPECT_GE(summary.mask_joint_hit_rate, 0.99);
  EXPECT_GT(summary.joints_in_image, 20 * 4 * kNumEvalJoints / 2);
  const Capture capture = Capture::Open(dir);
  const GroundTruthJoints joints = *capture.ReadGroundTruthJoints();
  ASSERT_EQ(joints.NumFrames(), 20);
  for (int i = 0; i < 20; ++i) {
    const auto expected = JointsOf(cmu.skeleton, cmu.motion, 200 + 2 * i);
    for (int j = 0; j < kNumEvalJoints; ++j)
      EXPECT_LT((joints.positions[i][j] - expected[j]).norm(), 1e-9) << "frame " << i;
  }
}

TEST(SynthesizeCapture, RealZUpCalibrationOfPose2Sim) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  // The Qualisys rig of the Pose2Sim demo (Z-up, 1088x1920, distortion), at 1/8 size.
  const Rig rig = ReadCalibration(testing::SharedDataFile(
                                      "pose2sim_demo/single/calibration/"
                                      "Calib_qualisys_converted_by_pose2sim.toml"))
                      .Scaled(0.125);
  const Scene& scene = TheScene();
  SynthOptions options = SmallOptions();
  options.world_up = Eigen::Vector3d::UnitZ();
  const fs::path dir = testing::MakeTempDir() / "pose2sim";
  const SynthSummary summary =
      SynthesizeCapture(scene.skeleton, scene.motion, scene.body, rig, options, dir);
  EXPECT_GE(summary.mask_joint_hit_rate, 0.99);
  EXPECT_GT(summary.joints_in_image, summary.frames * summary.cameras * kNumEvalJoints / 4);
  const Capture capture = Capture::Open(dir);
  EXPECT_EQ(capture.rig().cameras[0].width, 136);
  const GroundTruthJoints joints = *capture.ReadGroundTruthJoints();
  // Head above the pelvis along the calibration's +Z.
  EXPECT_GT(joints.positions[0][2].z() - joints.positions[0][0].z(), 0.5);
}

}  // namespace
}  // namespace markerless
