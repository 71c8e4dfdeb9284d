#include "markerless/pipeline/export_pipeline.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>

#include "markerless/body/humanoid.h"
#include "markerless/io/body_file.h"
#include "markerless/io/body_source.h"
#include "markerless/io/c3d.h"
#include "markerless/io/trc.h"
#include "markerless/synth/synth_testing.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// A result folder of `count` frames of the sample humanoid, tracked (so to speak) on `capture`.
fs::path WriteResult(const fs::path& dir, const fs::path& capture,
                     std::optional<Eigen::Vector3d> world_up, int count = 5) {
  TrackingResult result;
  result.info.capture = fs::absolute(capture);
  result.info.first_frame = 2;
  result.info.frame_rate_hz = 60;
  result.info.world_up = world_up;
  result.body = BuildBody(MakeSampleHumanoid(), "cylinders");
  for (int k = 0; k < count; ++k) {
    Eigen::VectorXd state = Eigen::VectorXd::Zero(result.body.layout.Size());
    state[0] = 0.01 * k;  // the first DOF (a root translation) moves
    result.states.push_back(state);
    result.frames.push_back(2 + k);
    TrackingLogRow row;
    row.frame = 2 + k;
    result.log.push_back(row);
  }
  fs::create_directories(dir);
  WriteTrackingResult(dir, result);
  return dir;
}

TEST(ExportPipeline, TrackWritesTheExportsAndExportRewritesThemIdentically) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path result = WriteResult(dir / "result", dir / "capture", Eigen::Vector3d(0, 0, 1));
  for (const char* name : {"motion.glb", "joints.trc", "joints.c3d"})
    ASSERT_TRUE(fs::exists(result / name)) << name;
  const TrackingResultInfo info = ReadTrackingResultInfo(result);
  ASSERT_TRUE(info.world_up.has_value());
  EXPECT_EQ(*info.world_up, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(info.joints_c3d, "joints.c3d");

  ExportPipelineOptions options;
  options.result = result;
  options.out = dir / "again";
  const ExportPipelineSummary summary = RunExportPipeline(options);
  ASSERT_EQ(summary.files.size(), 3u);
  EXPECT_EQ(summary.world_up, Eigen::Vector3d(0, 0, 1));
  EXPECT_THAT(summary.world_up_source, HasSubstr("result.json"));
  for (const char* name : {"motion.glb", "joints.trc", "joints.c3d"})
    EXPECT_EQ(ReadFileToString(dir / "again" / name), ReadFileToString(result / name)) << name;
}

TEST(ExportPipeline, OneFileByExtensionAndAnOverriddenUpAxis) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path result = WriteResult(dir / "result", dir / "capture", Eigen::Vector3d(0, 1, 0));
  ExportPipelineOptions options;
  options.result = result;
  options.out = dir / "opensim" / "walk.trc";
  options.world_up = Eigen::Vector3d(0, 0, 1);  // say the world was Z-up after all
  const ExportPipelineSummary summary = RunExportPipeline(options);
  ASSERT_EQ(summary.files, std::vector<fs::path>{dir / "opensim" / "walk.trc"});
  EXPECT_EQ(summary.world_up_source, "--world-up");
  EXPECT_FALSE(fs::exists(dir / "opensim" / "joints.c3d"));
  // Z-up world to Y-up TRC, Pose2Sim's axes: (x, y, z) -> (y, z, x).
  const MarkerTrajectories trc = ReadTrc(options.out);
  const GroundTruthJoints joints = ReadGroundTruthJoints(result / "joints.json");
  const Eigen::Vector3d& p = joints.positions[3][0];
  EXPECT_LE((trc.positions[3][0] - Eigen::Vector3d(p.y(), p.z(), p.x())).norm(), 1e-12);
}

TEST(ExportPipeline, Version1ResultsTakeTheUpAxisFromTheirCapture) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path& capture = testing::SharedTestCapture();
  const fs::path result = WriteResult(dir / "result", capture, std::nullopt);
  EXPECT_FALSE(fs::exists(result / "joints.trc"));  // no world_up: no exports written
  ExportPipelineOptions options;
  options.result = result;
  options.formats = {ExportFormat::kC3d};
  const ExportPipelineSummary summary = RunExportPipeline(options);
  EXPECT_THAT(summary.world_up_source, HasSubstr("capture.json"));
  ASSERT_EQ(summary.files, std::vector<fs::path>{result / "joints.c3d"});
  EXPECT_EQ(ReadC3d(result / "joints.c3d").NumFrames(), 5);

  // Without a readable capture, the message says what to give.
  const fs::path orphan = WriteResult(dir / "orphan", dir / "gone", std::nullopt);
  options.result = orphan;
  try {
    RunExportPipeline(options);
    ADD_FAILURE() << "exported without an up direction";
  } catch (const InvalidInputError& error) {
    EXPECT_THAT(error.what(), HasSubstr("--world-up"));
    EXPECT_THAT(error.what(), HasSubstr("gone"));
  }
  EXPECT_FALSE(fs::exists(orphan / "joints.c3d"));
}

TEST(ExportPipeline, BadRequestsAreRefusedBeforeWriting) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path result = WriteResult(dir / "result", dir / "capture", Eigen::Vector3d(0, 1, 0));
  auto refused = [&](ExportPipelineOptions options, const std::string& message) {
    try {
      RunExportPipeline(options);
      ADD_FAILURE() << "accepted; expected: " << message;
    } catch (const Error& error) {
      EXPECT_THAT(error.what(), HasSubstr(message));
    }
  };
  ExportPipelineOptions options;
  options.result = result;
  options.out = dir / "a.c3d";
  options.formats = {ExportFormat::kTrc};
  refused(options, "is a .c3d file but --format says trc");
  options.formats = {ExportFormat::kTrc, ExportFormat::kC3d};
  refused(options, "is one file");
  options.formats = {};
  options.out = dir / "motion.fbx";
  refused(options, "'.fbx' is not an export extension");
  options.out = "";
  options.result = dir / "nothing";
  refused(options, "result.json is missing");
  // An empty result (tracking failed at its first frame).
  const fs::path empty = WriteResult(dir / "empty", dir / "capture", Eigen::Vector3d(0, 1, 0), 0);
  options.result = empty;
  refused(options, "no tracked frames");
  // A result folder without its body.
  fs::remove(result / "body.glb");
  options.result = result;
  options.out = dir / "nobody";
  refused(options, "body.glb");
  EXPECT_FALSE(fs::exists(dir / "nobody"));
  EXPECT_FALSE(fs::exists(dir / "a.c3d"));
  EXPECT_FALSE(fs::exists(empty / "motion.glb"));
}

}  // namespace
}  // namespace markerless
