#include "markerless/pipeline/synth_pipeline.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/io/body_file.h"
#include "markerless/io/calibration_io.h"
#include "markerless/io/capture.h"
#include "markerless/io/motion_io.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;

// The built-in walk, 0.2 s at 120 Hz -> 12 frames at 60 Hz, 2 cameras at 160x120.
SynthPipelineOptions SmallOptions(const fs::path& out) {
  SynthPipelineOptions options;
  options.walk_seconds = 0.2;
  options.rig = "ring:2";
  options.size = "160x120";
  options.synth.background_frames_per_period = 1;
  options.out = out;
  options.command_line = "markerless synth --test";
  return options;
}

template <typename ErrorType = Error>
void ExpectError(const SynthPipelineOptions& options, const std::string& fragment) {
  try {
    RunSynthPipeline(options);
    ADD_FAILURE() << "no error; expected one with '" << fragment << "'";
  } catch (const ErrorType& error) {
    EXPECT_NE(std::string(error.what()).find(fragment), std::string::npos) << error.what();
  }
  EXPECT_FALSE(fs::exists(options.out)) << options.out;
  EXPECT_FALSE(fs::exists(options.out.string() + ".partial"));
}

TEST(SynthPipeline, BuiltInWalkWritesAValidCaptureWithProvenance) {
  const fs::path out = testing::MakeTempDir() / "walk";
  const SynthSummary summary = RunSynthPipeline(SmallOptions(out));
  EXPECT_EQ(summary.frames, 12);
  EXPECT_EQ(summary.cameras, 2);
  EXPECT_EQ(summary.background_frames, 3);
  EXPECT_GE(summary.mask_joint_hit_rate, 0.99);
  const Capture capture = Capture::Open(out);
  EXPECT_EQ(capture.NumFrames(), 12);
  EXPECT_EQ(capture.NumBackgroundFrames(), 3);
  EXPECT_EQ(capture.ReadFrame(1, 0).width, 160);
  const auto& provenance = capture.manifest().provenance;
  EXPECT_EQ(provenance.at("command_line"), "markerless synth --test");
  EXPECT_NE(provenance.at("motion").find("built-in walk"), std::string::npos);
  EXPECT_NE(provenance.at("body").find("procedural"), std::string::npos);
  EXPECT_EQ(provenance.at("rig"), "ring:2");
  EXPECT_EQ(provenance.at("seed"), "1");
}

TEST(SynthPipeline, FrameRangeAndRateSelectTheSourceFrames) {
  SynthPipelineOptions options = SmallOptions(testing::MakeTempDir() / "range");
  options.frames = "3:19";  // source frames 3..19 at 120 Hz (both ends included)
  options.synth.frame_rate_hz = 40;  // every third: 3, 6, ..., 18
  const SynthSummary summary = RunSynthPipeline(options);
  EXPECT_EQ(summary.source_frames, (std::vector<int>{3, 6, 9, 12, 15, 18}));
  EXPECT_EQ(Capture::Open(options.out).manifest().frame_rate_hz, 40);
}

TEST(SynthPipeline, BadInputIsRejectedBeforeAnythingIsWritten) {
  const fs::path dir = testing::MakeTempDir();
  SynthPipelineOptions options = SmallOptions(dir / "out");
  options.frames = "0:10000";  // the walk has 24 frames
  ExpectError<InvalidInputError>(options, "0..23");
  options = SmallOptions(dir / "out");
  options.rig = "ring:x";
  ExpectError<InvalidInputError>(options, "ring:x");
  options = SmallOptions(dir / "out");
  options.rig = (dir / "missing.yml").string();
  ExpectError<InvalidInputError>(options, "missing.yml");
  options = SmallOptions(dir / "out");
  WriteFileAtomically(dir / "corrupt.yml", [](std::ostream& out) {
    out << "%YAML:1.0\n---\ncameras: [ {name: cam1, K: [1, 2\n";
  });
  options.rig = (dir / "corrupt.yml").string();
  ExpectError<Error>(options, "corrupt.yml");
  options = SmallOptions(dir / "out");
  options.size = "160by120";
  ExpectError<InvalidInputError>(options, "160by120");
  options = SmallOptions(dir / "out");
  options.calib_error = "1,2";
  ExpectError<InvalidInputError>(options, "--calib-error");
  options = SmallOptions(dir / "out");
  options.calib_error = "1,2,0.95";  // focal error too large
  ExpectError<InvalidInputError>(options, "focal");
  options = SmallOptions(dir / "out");
  options.synth.frame_rate_hz = 500;
  ExpectError<InvalidInputError>(options, "above the motion's rate");
  options = SmallOptions(dir / "out");
  options.motion = dir / "walk.amc";
  ExpectError<InvalidInputError>(options, "--skeleton S.asf");
  options = SmallOptions(dir / "out");
  options.motion = dir / "walk.txt";
  ExpectError<InvalidInputError>(options, "walk.txt");
  options = SmallOptions(dir / "out");
  options.body = "no_such_skin";
  ExpectError<InvalidInputError>(options, "no_such_skin");
  // A BVH motion has its own skeleton.
  const Skeleton humanoid = MakeSampleHumanoid();
  Motion rest;
  rest.frames = humanoid.RestFrame().transpose();
  WriteMotionFiles({dir / "rest.bvh"}, humanoid, rest);
  options = SmallOptions(dir / "out");
  options.motion = dir / "rest.bvh";
  options.skeleton = "humanoid";
  ExpectError<InvalidInputError>(options, "BVH");
}

TEST(SynthPipeline, BodyFileMustHaveTheMotionSkeleton) {
  const fs::path dir = testing::MakeTempDir();
  const Skeleton humanoid = MakeSampleHumanoid();
  SaveBody(dir / "humanoid.glb", MakeProceduralBody(humanoid));
  SynthPipelineOptions options = SmallOptions(dir / "ok");
  options.body = (dir / "humanoid.glb").string();
  EXPECT_GE(RunSynthPipeline(options).mask_joint_hit_rate, 0.99);
  // A body whose skeleton differs by one joint name.
  Skeleton renamed;
  for (const Joint& joint : humanoid.joints()) {
    Joint copy = joint;
    if (copy.name == "lradius") copy.name = "left_forearm";
    renamed.AddJoint(copy);
  }
  SaveBody(dir / "renamed.glb", MakeProceduralBody(renamed));
  options = SmallOptions(dir / "bad");
  options.body = (dir / "renamed.glb").string();
  ExpectError<InvalidInputError>(options, "lradius");
}

TEST(SynthPipeline, CalibrationFileSizesWinOverSize) {
  const fs::path dir = testing::MakeTempDir();
  // A calibration of 2 cameras at 96x72 (and --size 160x120 given): the frames are 96x72.
  WriteCalibration(dir / "rig.yml", MakePresetRig("ring:2:radius=3.5", 96, 72));
  SynthPipelineOptions options = SmallOptions(dir / "out");
  options.rig = (dir / "rig.yml").string();
  const SynthSummary summary = RunSynthPipeline(options);
  EXPECT_GE(summary.mask_joint_hit_rate, 0.99);
  const Capture capture = Capture::Open(dir / "out");
  EXPECT_EQ(capture.ReadFrame(0, 0).width, 96);
  EXPECT_EQ(capture.ReadGroundTruthMask(1, 5).height, 72);
  EXPECT_EQ(capture.rig().cameras[0].width, 96);
}

TEST(SynthPipeline, ZUpRigAndOffsetPlaceTheMotion) {
  const fs::path dir = testing::MakeTempDir();
  SynthPipelineOptions y = SmallOptions(dir / "y");
  RunSynthPipeline(y);
  SynthPipelineOptions z = SmallOptions(dir / "z");
  z.rig_up = "z";
  z.offset = "0.25,-0.5,0";
  const SynthSummary summary = RunSynthPipeline(z);
  EXPECT_GE(summary.mask_joint_hit_rate, 0.99);
  const GroundTruthJoints joints_y = *Capture::Open(dir / "y").ReadGroundTruthJoints();
  const GroundTruthJoints joints_z = *Capture::Open(dir / "z").ReadGroundTruthJoints();
  ASSERT_EQ(joints_y.NumFrames(), joints_z.NumFrames());
  for (int f = 0; f < joints_y.NumFrames(); ++f)
    for (int j = 0; j < kNumEvalJoints; ++j) {
      const Eigen::Vector3d& a = joints_y.positions[f][j];  // (x, y, z) Y-up
      const Eigen::Vector3d expected(a.x() + 0.25, -a.z() - 0.5, a.y());
      EXPECT_LT((joints_z.positions[f][j] - expected).norm(), 1e-9);
    }
}

TEST(SynthPipeline, FailureMidwayLeavesNothing) {
  const fs::path out = testing::MakeTempDir() / "fail";
  EXPECT_THROW(RunSynthPipeline(SmallOptions(out),
                            [](int, int) { throw IoError("disk full (simulated)"); }),
               IoError);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out.string() + ".partial"));
}

TEST(SynthPipeline, CmuAsfAmcAt120HzTo60Hz) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const fs::path asf = testing::SharedDataFile("cmu_asf_amc/07-walk.asf");
  const fs::path amc = testing::SharedDataFile("cmu_asf_amc/07_05-walk.amc");
  SynthPipelineOptions options = SmallOptions(testing::MakeTempDir() / "cmu");
  options.skeleton = asf.string();
  options.motion = amc;
  options.frames = "100:139";
  options.rig = "ring:4";
  options.synth.seed = 7;
  const SynthSummary summary = RunSynthPipeline(options);
  EXPECT_EQ(summary.frames, 20);
  EXPECT_GE(summary.mask_joint_hit_rate, 0.99);
  const SkeletonMotion cmu = ReadMotionFiles({asf, amc});
  const GroundTruthJoints joints = *Capture::Open(options.out).ReadGroundTruthJoints();
  const EvalJointSet set = MakeEvalJointSet(cmu.skeleton);
  JointTransforms transforms;
  for (int i = 0; i < 20; ++i) {
    ComputeJointTransforms(cmu.skeleton, cmu.motion.Frame(100 + 2 * i), &transforms);
    const auto expected = EvalJointPositions(set, transforms);
    for (int j = 0; j < kNumEvalJoints; ++j)
      EXPECT_LT((joints.positions[i][j] - expected[j]).norm(), 1e-9) << i;
  }
  // Past the end of the 517-frame motion: an error, not a clamp.
  options.out = testing::MakeTempDir() / "cmu_past_end";
  options.frames = "500:600";
  ExpectError<InvalidInputError>(options, "0..516");
}

}  // namespace
}  // namespace markerless
