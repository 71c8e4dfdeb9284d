#include "markerless/pipeline/points_overlay_pipeline.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>

#include "markerless/io/capture.h"
#include "markerless/io/result_exports.h"
#include "markerless/io/trc.h"
#include "markerless/util/error.h"
#include "markerless/pipeline/import_pipeline.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;

struct PersonBox {
  std::string camera;
  int frame = 0;
  double x_min = 0, y_min = 0, x_max = 0, y_max = 0;
};

// testdata/pose2sim_person_boxes.csv: boxes annotated by hand (see the file's comment).
std::vector<PersonBox> ReadBoxes() {
  std::ifstream in(fs::path(MARKERLESS_TESTDATA_DIR) / "pose2sim_person_boxes.csv");
  EXPECT_TRUE(in.good());
  std::vector<PersonBox> boxes;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.starts_with("camera,")) continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream fields(line);
    PersonBox box;
    fields >> box.camera >> box.frame >> box.x_min >> box.y_min >> box.x_max >> box.y_max;
    EXPECT_FALSE(fields.fail()) << line;
    boxes.push_back(box);
  }
  return boxes;
}

// The Pose2Sim demo imported once per process (2 s: every video frame is decoded to count them).
struct TemporaryFolder {
  fs::path path;
  ~TemporaryFolder() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
};

const fs::path& Pose2SimCapture() {
  static const TemporaryFolder capture{[] {
    const fs::path data = testing::SharedDataFile("pose2sim_demo/single");
    ImportPipelineOptions options;
    options.recordings = (data / "videos" / "{camera}.mp4").string();
    options.calibration = data / "calibration" / "Calib.qca.txt";
    options.world_up = Eigen::Vector3d::UnitZ();
    options.accept_size_mismatch = true;  // cam01/cam02: 1080 px recorded, 1088 calibrated
    options.out = fs::temp_directory_path() / fmt::format("markerless_pose2sim_{}", ::getpid());
    options.overwrite = true;
    RunImportPipeline(options);
    return options.out;
  }()};
  return capture.path;
}

// Share of the file's points of each annotated frame and view that project into the person's
// box, grown by `margin_px`; also the worst point's distance outside its box.
struct BoxScore {
  int inside = 0, total = 0;
  double worst_outside_px = 0;
  std::string worst;  // where the worst point is
};
BoxScore ScoreAgainstBoxes(const Capture& capture, const MarkerTrajectories& points,
                           double margin_px) {
  BoxScore score;
  for (const PersonBox& box : ReadBoxes()) {
    const Camera& camera = capture.rig().Get(box.camera);
    for (const Eigen::Vector3d& point : points.positions.at(box.frame)) {
      ++score.total;
      const std::optional<Eigen::Vector2d> pixel =
          point.allFinite() ? camera.Project(point) : std::nullopt;
      if (!pixel) continue;
      const double dx = std::max({box.x_min - pixel->x(), pixel->x() - box.x_max, 0.0});
      const double dy = std::max({box.y_min - pixel->y(), pixel->y() - box.y_max, 0.0});
      const double outside = std::hypot(dx, dy);
      if (outside > score.worst_outside_px)
        score.worst = fmt::format("{} frame {} at ({:.0f}, {:.0f})", box.camera, box.frame,
                                  pixel->x(), pixel->y());
      score.worst_outside_px = std::max(score.worst_outside_px, outside);
      if (outside <= margin_px) ++score.inside;
    }
  }
  return score;
}

constexpr const char* kTrc = "pose2sim_demo/single/reference_pose3d_pose2sim_output/BalancingTrial_0-100.trc";

// Pose2Sim's own triangulated keypoints (another tool's output, Y-up), read into the imported
// capture's Z-up world, land on the person in every view of the annotated frames.
TEST(PointsOverlay, Pose2SimKeypointsLandOnThePersonInEveryView) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const Capture capture = Capture::Open(Pose2SimCapture(), {.ground_truth = false});
  const MarkerTrajectories points =
      ReadJointsFileInWorld(testing::SharedDataFile(kTrc), capture.manifest().world_up);
  ASSERT_EQ(points.NumMarkers(), 21);
  ASSERT_EQ(points.NumFrames(), 100);
  const BoxScore score = ScoreAgainstBoxes(capture, points, /*margin_px=*/25);
  EXPECT_EQ(score.total, 8 * 21);
  EXPECT_EQ(score.inside, score.total) << "worst point " << score.worst_outside_px
                                       << " px outside its box: " << score.worst;

  // The check can fail: the same points read in the wrong axes (as if the TRC were in the
  // calibration's world frame) miss the boxes.
  const MarkerTrajectories raw = ReadTrc(testing::SharedDataFile(kTrc));
  const BoxScore wrong = ScoreAgainstBoxes(capture, raw, 25);
  EXPECT_LT(wrong.inside, wrong.total / 4) << wrong.inside << " of " << wrong.total;
}

// The demo's calibration says 1088 px wide, cam01's video is 1080: refused without the flag.
TEST(PointsOverlay, Pose2SimImportRefusesTheSizeMismatchWithoutTheFlag) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const fs::path data = testing::SharedDataFile("pose2sim_demo/single");
  ImportPipelineOptions options;
  options.recordings = (data / "videos" / "{camera}.mp4").string();
  options.calibration = data / "calibration" / "Calib.qca.txt";
  options.world_up = Eigen::Vector3d::UnitZ();
  options.out = testing::MakeTempDir() / "refused";
  try {
    RunImportPipeline(options);
    ADD_FAILURE() << "imported a 1080-px video against a 1088-px calibration";
  } catch (const InvalidInputError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("camera cam01"), std::string::npos) << message;
    EXPECT_NE(message.find("1080x1920"), std::string::npos) << message;
    EXPECT_NE(message.find("1088x1920"), std::string::npos) << message;
    EXPECT_NE(message.find("--accept-size-mismatch"), std::string::npos) << message;
  }
  EXPECT_FALSE(fs::exists(options.out));
  // With the flag: 4 cameras x 100 frames at 60 Hz, two warnings for the 1080-px views, one for
  // the missing background.
  const Capture capture = Capture::Open(Pose2SimCapture(), {.ground_truth = false});
  EXPECT_EQ(capture.NumCameras(), 4);
  EXPECT_EQ(capture.NumFrames(), 100);
  EXPECT_EQ(capture.manifest().frame_rate_hz, 60);
  EXPECT_EQ(capture.rig().Get("cam01").width, 1080);
  EXPECT_EQ(capture.rig().Get("cam03").width, 1088);
  EXPECT_FALSE(capture.manifest().background.present());
}

TEST(PointsOverlay, WritesOverlaysAndAContactSheet) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  PointsOverlayOptions options;
  options.capture = Pose2SimCapture();
  options.joints = testing::SharedDataFile(kTrc);
  options.frames = "0,50";
  options.out = testing::MakeTempDir() / "overlay";
  const PointsOverlaySummary summary = RunPointsOverlayPipeline(options);
  EXPECT_EQ(summary.frames, (std::vector<int>{0, 50}));
  EXPECT_EQ(summary.points_valid, 2 * 4 * 21);
  EXPECT_EQ(summary.points_drawn, summary.points_valid);
  for (const char* file : {"cam01/000000.png", "cam04/000050.png", "contact_sheet.png"})
    EXPECT_TRUE(fs::is_regular_file(options.out / file)) << file;
  // A file longer than the capture from --first-frame is refused before anything is written.
  options.first_frame = 5;
  options.out = testing::MakeTempDir() / "late";
  EXPECT_THROW(RunPointsOverlayPipeline(options), InvalidInputError);
  EXPECT_FALSE(fs::exists(options.out));
}

}  // namespace
}  // namespace markerless
