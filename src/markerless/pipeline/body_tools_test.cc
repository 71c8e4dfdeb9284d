#include "markerless/pipeline/body_tools.h"

#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/image/image_io.h"
#include "markerless/io/body_file.h"
#include "markerless/io/body_source.h"
#include "markerless/io/calibration_io.h"
#include "markerless/camera/rig.h"
#include "markerless/io/motion_io.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

int CountFiles(const std::filesystem::path& dir) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) count += entry.is_regular_file();
  return count;
}

TEST(BodyFile, BuildsAndSavesBuiltInBodies) {
  const auto dir = testing::MakeTempDir();
  for (const char* skin : {"procedural", "cylinders"}) {
    BodyFileOptions options;
    options.body = skin;
    options.out = dir / (std::string(skin) + ".glb");
    const BodyModel body = BuildBodyFile(options);
    EXPECT_EQ(body.layout.Size(), 25) << skin;
    const BodyModel loaded = LoadBody(options.out);
    EXPECT_EQ(loaded.skin.NumVertices(), body.skin.NumVertices());
    EXPECT_EQ(loaded.layout.Size(), 25);
    const nlohmann::json summary = SummariseFile(options.out);
    EXPECT_EQ(summary["vertices"], body.skin.NumVertices());
    EXPECT_EQ(summary["dof"], 25);
    // The file exists now: replaced only with overwrite.
    const std::string bytes = ReadFileToString(options.out);
    options.body = "procedural";
    EXPECT_THROW(BuildBodyFile(options), InvalidInputError);
    EXPECT_EQ(ReadFileToString(options.out), bytes);
    options.overwrite = true;
    BuildBodyFile(options);
  }
}

TEST(BodyFile, BadSkinOrOutputWritesNothing) {
  const auto dir = testing::MakeTempDir();
  BodyFileOptions options;
  options.body = "no_such_skin";
  options.out = dir / "body.glb";
  EXPECT_THROW(BuildBodyFile(options), InvalidInputError);
  options.body = "procedural";
  options.out = dir / "body.txt";
  EXPECT_THROW(BuildBodyFile(options), InvalidInputError);
  EXPECT_EQ(CountFiles(dir), 0);
}

TEST(Pose, WritesObjAndPngOfTheBindPose) {
  const auto dir = testing::MakeTempDir();
  PoseOptions options;
  options.body = "cylinders";
  options.out = dir / "rest";
  options.size = "200x300";
  const PoseResult result = WritePose(options);
  EXPECT_GT(result.num_vertices, 100);
  const RgbImage picture = ReadImageRgb(result.png_path);
  EXPECT_EQ(picture.width, 200);
  EXPECT_EQ(picture.height, 300);
  // The body covers a good part of the picture: count pixels that differ from the corner.
  int covered = 0;
  for (int y = 0; y < picture.height; ++y)
    for (int x = 0; x < picture.width; ++x)
      covered += picture.at(x, y, 0) != picture.at(0, 0, 0);
  EXPECT_GT(covered, 200 * 300 / 20);
  EXPECT_NE(ReadFileToString(result.obj_path).find("\nf "), std::string::npos);
  // Existing outputs are replaced only with overwrite.
  EXPECT_THROW(WritePose(options), InvalidInputError);
  options.overwrite = true;
  EXPECT_NO_THROW(WritePose(options));
}

TEST(Pose, FrameOutsideMotionIsAnError) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const auto dir = testing::MakeTempDir();
  PoseOptions options;
  options.body = "cylinders";
  options.skeleton = testing::SharedDataFile("cmu_asf_amc/07-walk.asf").string();
  options.motion = testing::SharedDataFile("cmu_asf_amc/07_05-walk.amc");
  options.frame = 100000;
  options.out = dir / "pose";
  EXPECT_THROW(WritePose(options), InvalidInputError);
  EXPECT_EQ(CountFiles(dir), 0);
  options.frame = 100;
  options.view = "camera";
  const PoseResult result = WritePose(options);
  EXPECT_TRUE(std::filesystem::exists(result.png_path));
}

TEST(SummariseFile, SummarisesRealFiles) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const auto asf = testing::SharedDataFile("cmu_asf_amc/07-walk.asf");
  const nlohmann::json skeleton = SummariseFile(asf);
  EXPECT_EQ(skeleton["joints"], 31);
  EXPECT_EQ(skeleton["channels"], 62);
  EXPECT_EQ(skeleton["dof"], 25);
  const nlohmann::json motion =
      SummariseFile(testing::SharedDataFile("cmu_asf_amc/07_05-walk.amc"), asf);
  EXPECT_EQ(motion["frames"], 517);
  const nlohmann::json bvh = SummariseFile(testing::SharedDataFile("cmu_bvh/131_01.bvh"));
  EXPECT_EQ(bvh["frames"], 994);
  EXPECT_EQ(bvh["joints"], 31);
  EXPECT_NE(FormatSummary(bvh).find("frames: 994"), std::string::npos);
  EXPECT_THROW(SummariseFile(testing::SharedDataFile("cmu_asf_amc/07_05-walk.amc")),
               InvalidInputError);
  EXPECT_THROW(SummariseFile(testing::SharedDataFile("README.md")), InvalidInputError);
}

// Writes the sample humanoid's built-in walk as PATH (.bvh) and returns PATH.
std::filesystem::path WriteHumanoidWalk(const std::filesystem::path& path) {
  const Skeleton skeleton = MakeSampleHumanoid();
  WriteMotionFiles({path}, skeleton, MakeWalkMotion(skeleton));
  return path;
}

TEST(BodySource, OnlyExactMakehumanSpecsAreBuiltIn) {
  EXPECT_TRUE(IsBuiltInSkinSpec("makehuman"));
  EXPECT_TRUE(IsBuiltInSkinSpec("makehuman:proxy741"));
  EXPECT_TRUE(IsBuiltInSkinSpec("cylinders"));
  // A body file whose name starts with "makehuman" is a file, not a spec.
  EXPECT_FALSE(IsBuiltInSkinSpec("makehuman_s07.glb"));
  EXPECT_FALSE(IsBuiltInSkinSpec("makehuman.glb"));
}

TEST(Pose, BodyFileNamedMakehumanKeepsItsSkeleton) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const auto dir = testing::MakeTempDir();
  BodyFileOptions build;
  build.skeleton = testing::SharedDataFile("cmu_asf_amc/07-walk.asf").string();
  build.body = "cylinders";
  build.out = dir / "makehuman_s07.glb";
  BuildBodyFile(build);
  std::filesystem::copy_file(build.out, dir / "s07.glb");
  PoseOptions options;
  options.size = "64x64";
  options.body = (dir / "makehuman_s07.glb").string();
  options.out = dir / "a";
  const PoseResult a = WritePose(options);
  options.body = (dir / "s07.glb").string();
  options.out = dir / "b";
  const PoseResult b = WritePose(options);
  // Both are the same body file, posed on its own (ASF) skeleton, not rebuilt on the humanoid.
  EXPECT_EQ(ReadFileToString(a.obj_path), ReadFileToString(b.obj_path));
}

TEST(Pose, FlagsThatWouldBeIgnoredAreErrors) {
  const auto dir = testing::MakeTempDir();
  BodyFileOptions build;
  build.out = dir / "body.glb";
  BuildBodyFile(build);
  PoseOptions options;
  options.body = build.out.string();
  options.out = dir / "pose";
  options.skeleton = "humanoid";  // a body file has its own skeleton
  EXPECT_THROW(WritePose(options), InvalidInputError);
  options.skeleton.clear();
  options.frame = 50;  // no motion: there is no frame 50
  EXPECT_THROW(WritePose(options), InvalidInputError);
  options.body = "cylinders";
  options.frame = 0;
  options.skeleton = "humanoid";
  options.motion = WriteHumanoidWalk(dir / "walk.bvh");  // the BVH gives the skeleton
  EXPECT_THROW(WritePose(options), InvalidInputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "pose.obj"));
  EXPECT_FALSE(std::filesystem::exists(dir / "pose.png"));
}

TEST(Pose, FrameIsCheckedBeforeTheBodyIsBuilt) {
  const auto dir = testing::MakeTempDir();
  PoseOptions options;
  options.body = "makehuman";  // would need --makehuman-dir: the frame error must come first
  options.motion = WriteHumanoidWalk(dir / "walk.bvh");
  options.frame = 100000;
  options.out = dir / "pose";
  try {
    WritePose(options);
    ADD_FAILURE() << "no error";
  } catch (const InvalidInputError& error) {
    EXPECT_NE(std::string(error.what()).find("outside the motion"), std::string::npos)
        << error.what();
  }
}

TEST(Pose, PlainMeshIsNotABody) {
  const auto dir = testing::MakeTempDir();
  PoseOptions options;
  options.body = "cylinders";
  options.size = "32x32";
  options.out = dir / "mesh";
  const PoseResult mesh = WritePose(options);
  options.body = mesh.obj_path.string();
  options.out = dir / "pose";
  try {
    WritePose(options);
    ADD_FAILURE() << "no error";
  } catch (const InvalidInputError& error) {
    EXPECT_NE(std::string(error.what()).find("markerless body --body"), std::string::npos)
        << error.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "pose.obj"));
}

TEST(Pose, FailedPictureLeavesNoObj) {
  const auto dir = testing::MakeTempDir();
  std::filesystem::create_directory(dir / "pose.png");  // PREFIX.png cannot be written
  PoseOptions options;
  options.body = "cylinders";
  options.size = "32x32";
  options.out = dir / "pose";
  options.overwrite = true;  // past the "exists" check: the write itself fails
  // (file_util's rename lets a std::filesystem_error through here, not an IoError.)
  EXPECT_ANY_THROW(WritePose(options));
  EXPECT_FALSE(std::filesystem::exists(dir / "pose.obj"));
}

TEST(MotionFiles, FailedAmcTakesBackTheAsf) {
  const auto dir = testing::MakeTempDir();
  const Skeleton skeleton = MakeSampleHumanoid();
  EXPECT_THROW(WriteMotionFiles({dir / "walk.asf", dir / "missing" / "walk.amc"}, skeleton,
                                MakeWalkMotion(skeleton)),
               IoError);
  EXPECT_EQ(CountFiles(dir), 0);
}

TEST(SummariseFile, SummarisesSkeletonsWithoutATrackingLayout) {
  const auto dir = testing::MakeTempDir();
  {
    std::ofstream out(dir / "arm.bvh");
    out << "HIERARCHY\nROOT Base\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition "
           "Zrotation Xrotation Yrotation\n JOINT Arm\n {\n  OFFSET 0 10 0\n  CHANNELS 3 "
           "Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 10 0\n  }\n }\n}\n"
           "MOTION\nFrames: 2\nFrame Time: 0.0333333\n0 0 0 0 0 0 0 0 0\n0 0 0 0 0 0 10 0 0\n";
  }
  const nlohmann::json summary = SummariseFile(dir / "arm.bvh");
  EXPECT_EQ(summary["joints"], 2);
  EXPECT_EQ(summary["frames"], 2);
  EXPECT_FALSE(summary.contains("dof"));
  EXPECT_TRUE(summary.contains("tracking_layout"));
}

TEST(SummariseFile, SummarisesCalibrationFilesInEveryFormat) {
  const auto dir = testing::MakeTempDir();
  const Rig rig = MakePresetRig("ring:3", 320, 240);
  for (const char* name : {"rig.yml", "rig.json", "rig.toml", "easymocap"}) {
    WriteCalibration(dir / name, rig);
    const nlohmann::json summary = SummariseFile(dir / name);
    EXPECT_EQ(summary["kind"].get<std::string>().rfind("calibration (", 0), 0u) << name;
    ASSERT_EQ(summary["cameras"].size(), 3u) << name;
    EXPECT_NE(summary["cameras"][1].get<std::string>().find("cam2 320x240"), std::string::npos);
    EXPECT_NE(FormatSummary(summary).find("cam3 320x240"), std::string::npos);
  }
}

TEST(SummariseFile, SummarisesTheRealQualisysCalibration) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const nlohmann::json summary =
      SummariseFile(testing::SharedDataFile("pose2sim_demo/single/calibration/Calib.qca.txt"));
  EXPECT_EQ(summary["kind"], "calibration (qualisys)");
  ASSERT_EQ(summary["cameras"].size(), 4u);
  EXPECT_NE(summary["cameras"][0].get<std::string>().find("cam01 1088x1920"), std::string::npos);
}

TEST(SummariseFile, NamesWhatItCannotSummarise) {
  const auto dir = testing::MakeTempDir();
  std::ofstream(dir / "notes.xyz") << "hello";
  try {
    SummariseFile(dir / "notes.xyz");
    FAIL() << "expected an error";
  } catch (const InvalidInputError& error) {
    EXPECT_NE(std::string(error.what()).find("notes.xyz"), std::string::npos);
    EXPECT_NE(std::string(error.what()).find("capture"), std::string::npos);
  }
}

}  // namespace
}  // namespace markerless
