#include "markerless/eval/evaluation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/random.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = std::numbers::pi / 180.0;

// A standing pose of the 15 evaluation joints [m], in EvalJoint order: Y up, facing +Z, left = +X.
std::vector<Eigen::Vector3d> StandingPose() {
  return {
      {0, 1.0, 0},        {0, 1.5, 0},       {0, 1.7, 0.02},      // pelvis, thorax, head
      {0.2, 1.45, 0},     {0.45, 1.45, 0.05}, {0.7, 1.45, 0.1},   // left arm
      {-0.2, 1.45, 0},    {-0.45, 1.45, 0.05}, {-0.7, 1.45, 0.1}, // right arm
      {0.1, 0.95, 0},     {0.1, 0.5, 0.03},  {0.1, 0.08, 0},      // left leg
      {-0.1, 0.95, 0},    {-0.1, 0.5, 0.03}, {-0.1, 0.08, 0},     // right leg
  };
}

GroundTruthJoints MakeJoints(const std::vector<std::vector<Eigen::Vector3d>>& frames) {
  GroundTruthJoints joints;
  joints.joint_names.assign(EvalJointNames().begin(), EvalJointNames().end());
  joints.frame_rate_hz = 60;
  joints.positions = frames;
  return joints;
}

std::vector<Eigen::Vector3d> Translated(std::vector<Eigen::Vector3d> pose,
                                        const Eigen::Vector3d& shift) {
  for (Eigen::Vector3d& p : pose) p += shift;
  return pose;
}

// Every joint rotated by R about `centre`.
std::vector<Eigen::Vector3d> Rotated(std::vector<Eigen::Vector3d> pose, const Eigen::Matrix3d& r,
                                     const Eigen::Vector3d& centre) {
  for (Eigen::Vector3d& p : pose) p = centre + r * (p - centre);
  return pose;
}

// Rotation by `angle` [rad] about the unit `axis` (right-hand rule).
Eigen::Matrix3d RotationAbout(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

constexpr int J(EvalJoint joint) { return static_cast<int>(joint); }

TEST(TorsoFrameTest, StandingPoseFacesPlusZ) {
  const auto pose = StandingPose();
  const auto frame = TorsoFrame(pose[J(EvalJoint::kPelvis)], pose[J(EvalJoint::kThorax)],
                                pose[J(EvalJoint::kLeftHip)], pose[J(EvalJoint::kRightHip)]);
  ASSERT_TRUE(frame.has_value());
  // Columns (forward, left, up) = (+Z, +X, +Y).
  EXPECT_TRUE(frame->col(0).isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
  EXPECT_TRUE(frame->col(1).isApprox(Eigen::Vector3d::UnitX(), 1e-12));
  EXPECT_TRUE(frame->col(2).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
}

TEST(TorsoFrameTest, OrthonormalRightHandedWithTiltedHips) {
  // Hips not orthogonal to up: Gram-Schmidt keeps up exact and makes left orthogonal.
  const Eigen::Vector3d pelvis(0.3, 1.0, -0.2), thorax(0.35, 1.5, -0.1);
  const auto frame = TorsoFrame(pelvis, thorax, {0.5, 1.1, -0.2}, {0.1, 0.9, -0.25});
  ASSERT_TRUE(frame.has_value());
  EXPECT_TRUE((frame->transpose() * *frame).isIdentity(1e-12));
  EXPECT_NEAR(frame->determinant(), 1.0, 1e-12);
  EXPECT_TRUE(frame->col(2).isApprox((thorax - pelvis).normalized(), 1e-12));
  EXPECT_GT(frame->col(1).x(), 0.9);  // left still points from the right hip to the left hip
}

TEST(TorsoFrameTest, DegenerateIsNullopt) {
  const Eigen::Vector3d p(0, 1, 0);
  EXPECT_FALSE(TorsoFrame(p, p, {0.1, 1, 0}, {-0.1, 1, 0}).has_value());            // no up
  EXPECT_FALSE(TorsoFrame(p, {0, 1.5, 0}, {0, 1.2, 0}, {0, 0.8, 0}).has_value());   // hips along up
  EXPECT_FALSE(TorsoFrame(p, {0, kNaN, 0}, {0.1, 1, 0}, {-0.1, 1, 0}).has_value());
}

TEST(EvaluateJointsTest, TranslationBy10mmGives10mmAndZeroRootAligned) {
  const auto pose = StandingPose();
  const Eigen::Vector3d shift = Eigen::Vector3d(1, 2, 2) / 3.0 * 0.010;  // |shift| = 10 mm
  const GroundTruthJoints truth = MakeJoints({pose, pose, pose});
  const GroundTruthJoints estimate = MakeJoints({Translated(pose, shift), Translated(pose, shift)});
  const Evaluation e = EvaluateJoints(truth, estimate, /*first_frame=*/1);
  ASSERT_EQ(e.frames.size(), 2u);
  EXPECT_EQ(e.frames[0].frame, 1);
  EXPECT_EQ(e.frames[1].frame, 2);
  for (const FrameEvaluation& f : e.frames) {
    EXPECT_TRUE(f.evaluated);
    EXPECT_NEAR(f.mpjpe_mm, 10.0, 1e-9);
    EXPECT_NEAR(f.root_aligned_mm, 0.0, 1e-9);
    EXPECT_NEAR(f.orientation_deg, 0.0, 1e-6);
    for (double d : f.joint_mm) EXPECT_NEAR(d, 10.0, 1e-9);
  }
  EXPECT_EQ(e.summary.frames, 2);
  EXPECT_EQ(e.summary.frames_excluded, 0);
  EXPECT_EQ(e.summary.frames_over_threshold, 0);
  EXPECT_NEAR(e.summary.mpjpe_mm, 10.0, 1e-9);
  EXPECT_NEAR(e.summary.mpjpe_std_mm, 0.0, 1e-9);
  EXPECT_NEAR(e.summary.root_aligned_mm, 0.0, 1e-9);
  for (double d : e.summary.per_joint_mm) EXPECT_NEAR(d, 10.0, 1e-9);
  EXPECT_THAT(e.OneLine(), HasSubstr("mpjpe 10.0 mm"));
  EXPECT_THAT(e.Table(), HasSubstr("r_ankle"));
}

TEST(EvaluateJointsTest, TorsoRotatedAboutUpBy30DegreesGives30) {
  const auto pose = StandingPose();
  const Eigen::Vector3d pelvis = pose[J(EvalJoint::kPelvis)];
  const Eigen::Matrix3d r = RotationAbout(Eigen::Vector3d::UnitY(), 30 * kDeg);
  const Evaluation e =
      EvaluateJoints(MakeJoints({pose}), MakeJoints({Rotated(pose, r, pelvis)}), 0);
  EXPECT_NEAR(e.frames[0].orientation_deg, 30.0, 1e-9);
  EXPECT_NEAR(e.summary.orientation_deg, 30.0, 1e-9);
  // Rotating about the pelvis leaves it in place: root alignment changes nothing, and the pelvis
  // and thorax (on the axis) have no error.
  EXPECT_NEAR(e.frames[0].root_aligned_mm, e.frames[0].mpjpe_mm, 1e-9);
  EXPECT_NEAR(e.frames[0].joint_mm[J(EvalJoint::kPelvis)], 0.0, 1e-9);
  EXPECT_NEAR(e.frames[0].joint_mm[J(EvalJoint::kThorax)], 0.0, 1e-9);
  // The left wrist is 0.7 m from the axis (plus 0.1 m forward): chord 2 r sin(15 deg).
  const Eigen::Vector3d w = pose[J(EvalJoint::kLeftWrist)];
  const double radius = std::hypot(w.x(), w.z());
  EXPECT_NEAR(e.frames[0].joint_mm[J(EvalJoint::kLeftWrist)],
              1000 * 2 * radius * std::sin(15 * kDeg), 1e-9);
}

TEST(EvaluateJointsTest, OrientationErrorIsTheRotationAngleForRandomRotations) {
  RandomStream random(17, 0);
  const auto pose = StandingPose();
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d axis =
        Eigen::Vector3d(random.Normal(), random.Normal(), random.Normal()).normalized();
    const double angle = random.Uniform(0.01, std::numbers::pi - 0.01);
    const Eigen::Vector3d centre(random.Uniform(-1, 1), random.Uniform(0, 2), random.Uniform(-1, 1));
    const Eigen::Vector3d shift(random.Normal(), random.Normal(), random.Normal());
    const auto moved = Translated(Rotated(pose, RotationAbout(axis, angle), centre), shift);
    const Evaluation e = EvaluateJoints(MakeJoints({pose}), MakeJoints({moved}), 0);
    EXPECT_NEAR(e.frames[0].orientation_deg, angle / kDeg, 1e-7) << "trial " << trial;
  }
}

TEST(EvaluateJointsTest, JointsAreMatchedByNameNotPosition) {
  const auto pose = StandingPose();
  const Eigen::Vector3d shift(0, 0, 0.02);
  std::vector<Eigen::Vector3d> moved = Translated(pose, shift);
  moved[J(EvalJoint::kLeftWrist)] += Eigen::Vector3d(0.03, 0, 0);  // this joint: |(0.03, 0, 0.02)|
  const Evaluation reference = EvaluateJoints(MakeJoints({pose}), MakeJoints({moved}), 0);

  // The estimate lists its joints reversed, plus an extra joint; the truth has an extra joint too.
  GroundTruthJoints estimate;
  estimate.frame_rate_hz = 60;
  estimate.joint_names = {"nose"};
  estimate.positions.emplace_back(1, Eigen::Vector3d(5, 5, 5));
  for (int j = kNumEvalJoints - 1; j >= 0; --j) {
    estimate.joint_names.push_back(EvalJointNames()[j]);
    estimate.positions[0].push_back(moved[j]);
  }
  GroundTruthJoints truth = MakeJoints({pose});
  truth.joint_names.push_back("tail");
  truth.positions[0].push_back(Eigen::Vector3d(-9, 0, 0));
  const Evaluation shuffled = EvaluateJoints(truth, estimate, 0);
  for (int j = 0; j < kNumEvalJoints; ++j)
    EXPECT_NEAR(shuffled.frames[0].joint_mm[j], reference.frames[0].joint_mm[j], 1e-12) << j;
  EXPECT_NEAR(shuffled.frames[0].joint_mm[J(EvalJoint::kLeftWrist)], 1000 * std::hypot(0.03, 0.02),
              1e-9);
  EXPECT_NEAR(shuffled.frames[0].joint_mm[J(EvalJoint::kHead)], 20.0, 1e-9);
  EXPECT_NEAR(shuffled.frames[0].orientation_deg, reference.frames[0].orientation_deg, 1e-12);
}

TEST(EvaluateJointsTest, InvalidTruthFramesAreExcludedAndCountedNotAveraged) {
  const auto pose = StandingPose();
  auto truth_frames = std::vector<std::vector<Eigen::Vector3d>>(8, pose);
  truth_frames[4][J(EvalJoint::kLeftKnee)].y() = kNaN;  // capture frame 4: non-finite
  truth_frames[5].pop_back();                          // capture frame 5: a joint missing
  const GroundTruthJoints truth = MakeJoints(truth_frames);
  // Capture frames 3..6 with errors 10, 1000, 500, 20 mm: the two huge ones fall on invalid truth.
  const GroundTruthJoints estimate = MakeJoints({
      Translated(pose, {0.010, 0, 0}), Translated(pose, {1.0, 0, 0}),
      Translated(pose, {0, 0.5, 0}), Translated(pose, {0, 0, 0.020})});
  const Evaluation e = EvaluateJoints(truth, estimate, 3, {}, "truth.json", "estimate.json");
  ASSERT_EQ(e.frames.size(), 4u);
  EXPECT_TRUE(e.frames[0].evaluated);
  EXPECT_FALSE(e.frames[1].evaluated);
  EXPECT_FALSE(e.frames[2].evaluated);
  EXPECT_TRUE(e.frames[3].evaluated);
  EXPECT_THAT(e.frames[1].excluded_reason, HasSubstr("l_knee is not finite"));
  EXPECT_THAT(e.frames[2].excluded_reason, HasSubstr("14 joints, 15 names"));
  EXPECT_TRUE(std::isnan(e.frames[1].mpjpe_mm));
  EXPECT_EQ(e.summary.frames, 2);
  EXPECT_EQ(e.summary.frames_excluded, 2);
  EXPECT_NEAR(e.summary.mpjpe_mm, 15.0, 1e-9);
  EXPECT_NEAR(e.summary.mpjpe_std_mm, 5.0, 1e-9);  // population std of {10, 20}
  EXPECT_NEAR(e.summary.median_mpjpe_mm, 15.0, 1e-9);
  EXPECT_NEAR(e.summary.max_frame_error_mm, 20.0, 1e-9);
  EXPECT_EQ(e.summary.max_error_frame, 6);
  EXPECT_EQ(e.summary.frames_over_threshold, 0);
  for (double d : e.summary.per_joint_mm) EXPECT_NEAR(d, 15.0, 1e-9);
  EXPECT_THAT(e.OneLine(), HasSubstr("2 excluded"));
}

TEST(EvaluateJointsTest, FramesOverThreshold) {
  const auto pose = StandingPose();
  const std::vector<double> errors_m = {0.05, 0.15, 0.0999, 0.2, 0.1001};
  std::vector<std::vector<Eigen::Vector3d>> estimate_frames;
  for (double e : errors_m) estimate_frames.push_back(Translated(pose, {0, e, 0}));
  const GroundTruthJoints truth = MakeJoints(std::vector(errors_m.size(), pose));
  const Evaluation e = EvaluateJoints(truth, MakeJoints(estimate_frames), 0);
  EXPECT_EQ(e.summary.frames_over_threshold, 3);
  EXPECT_NEAR(e.summary.fraction_over_threshold, 3.0 / 5.0, 1e-12);
  EXPECT_EQ(e.summary.max_error_frame, 3);
  EXPECT_NEAR(e.summary.median_mpjpe_mm, 100.1, 1e-9);
  const Evaluation strict = EvaluateJoints(truth, MakeJoints(estimate_frames), 0, {.threshold_mm = 160});
  EXPECT_EQ(strict.summary.frames_over_threshold, 1);
  EXPECT_EQ(strict.summary.threshold_mm, 160);
}

TEST(EvaluateJointsTest, DegenerateTorsoKeepsPositionErrorButNoOrientation) {
  const auto pose = StandingPose();
  auto collapsed = pose;
  collapsed[J(EvalJoint::kThorax)] = collapsed[J(EvalJoint::kPelvis)];
  const Eigen::Matrix3d r = RotationAbout(Eigen::Vector3d::UnitY(), 10 * kDeg);
  const Evaluation e = EvaluateJoints(
      MakeJoints({pose, pose}), MakeJoints({collapsed, Rotated(pose, r, pose[0])}), 0);
  EXPECT_TRUE(e.frames[0].evaluated);
  EXPECT_TRUE(std::isnan(e.frames[0].orientation_deg));
  EXPECT_NEAR(e.frames[0].mpjpe_mm, 500.0 / 15, 1e-9);
  EXPECT_EQ(e.summary.frames, 2);
  EXPECT_EQ(e.summary.orientation_undefined, 1);
  EXPECT_NEAR(e.summary.orientation_deg, 10.0, 1e-9);
}

TEST(EvaluateJointsTest, BadInputThrowsNamingTheFile) {
  const auto pose = StandingPose();
  const GroundTruthJoints truth = MakeJoints({pose, pose, pose});
  auto expect_error = [&](const GroundTruthJoints& t, const GroundTruthJoints& e, int first,
                          const std::string& text, EvaluationOptions options = {}) {
    try {
      EvaluateJoints(t, e, first, options, "capture/joints.json", "result/joints.json");
      ADD_FAILURE() << "no error; expected '" << text << "'";
    } catch (const InvalidInputError& error) {
      EXPECT_THAT(error.what(), HasSubstr(text));
    }
  };
  // Joint names that do not match.
  GroundTruthJoints renamed = MakeJoints({pose});
  renamed.joint_names[J(EvalJoint::kRightAnkle)] = "RightFoot";
  expect_error(truth, renamed, 0, "result/joints.json: joint names do not match");
  expect_error(truth, renamed, 0, "missing r_ankle");
  expect_error(renamed, MakeJoints({pose}), 0, "capture/joints.json: joint names do not match");
  // Different lengths: estimate frames outside the truth's.
  expect_error(truth, MakeJoints({pose, pose}), 2, "different lengths");
  expect_error(truth, MakeJoints({pose, pose}), 2, "covers frames 2..3");
  expect_error(truth, MakeJoints({pose}), -1, "different lengths");
  expect_error(truth, MakeJoints({}), 0, "has no frame");
  // A broken estimate is an error, not an excluded frame.
  GroundTruthJoints nan_estimate = MakeJoints({pose});
  nan_estimate.positions[0][J(EvalJoint::kHead)].x() = kNaN;
  expect_error(truth, nan_estimate, 0, "frame 0 joint head is not finite");
  GroundTruthJoints short_estimate = MakeJoints({pose});
  short_estimate.positions[0].pop_back();
  expect_error(truth, short_estimate, 0, "14 joints, 15 names");
  expect_error(truth, MakeJoints({pose}), 0, "threshold_mm", {.threshold_mm = 0});
  expect_error(truth, MakeJoints({pose}), 0, "threshold_mm", {.threshold_mm = kNaN});
}

// --- files --------------------------------------------------------------------------------------

Evaluation SampleEvaluation() {
  const auto pose = StandingPose();
  auto truth_frames = std::vector<std::vector<Eigen::Vector3d>>(6, pose);
  truth_frames[4][0].x() = kNaN;  // capture frame 4 (the 40 mm estimate) excluded
  const Eigen::Matrix3d r = RotationAbout(Eigen::Vector3d::UnitY(), 20 * kDeg);
  return EvaluateJoints(MakeJoints(truth_frames),
                        MakeJoints({Translated(pose, {0.01, 0, 0}), Rotated(pose, r, pose[0]),
                                    Translated(pose, {0, 0.3, 0}), Translated(pose, {0, 0, 0.04})}),
                        1);
}

TEST(EvaluationFilesTest, SummaryJsonParsesBack) {
  const fs::path dir = testing::MakeTempDir();
  const Evaluation e = SampleEvaluation();
  WriteEvaluationSummary(dir / "summary.json", e, {{"capture", "/some/capture"}});
  const nlohmann::json j = nlohmann::json::parse(ReadFileToString(dir / "summary.json"));
  EXPECT_EQ(j["format"], "markerless-evaluation");
  EXPECT_EQ(j["frames"], 3);
  EXPECT_EQ(j["frames_excluded"], 1);
  EXPECT_EQ(j["frames_over_100mm"], 1);
  EXPECT_DOUBLE_EQ(j["fraction_over_100mm"].get<double>(), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(j["mpjpe_mm"].get<double>(), e.summary.mpjpe_mm);
  EXPECT_DOUBLE_EQ(j["mpjpe_std_mm"].get<double>(), e.summary.mpjpe_std_mm);
  EXPECT_DOUBLE_EQ(j["mpjpe_root_aligned_mm"].get<double>(), e.summary.root_aligned_mm);
  EXPECT_NEAR(j["orientation_error_deg"].get<double>(), 20.0 / 3.0, 1e-9);
  EXPECT_DOUBLE_EQ(j["max_frame_error_mm"].get<double>(), 300.0);
  EXPECT_EQ(j["max_error_frame"], 3);
  EXPECT_EQ(j["first_frame"], 1);
  EXPECT_EQ(j["last_frame"], 4);
  ASSERT_EQ(j["per_joint_mm"].size(), 15u);
  for (int k = 0; k < kNumEvalJoints; ++k)
    EXPECT_DOUBLE_EQ(j["per_joint_mm"][EvalJointNames()[k]].get<double>(), e.summary.per_joint_mm[k]);
  ASSERT_EQ(j["excluded"].size(), 1u);
  EXPECT_EQ(j["excluded"][0]["frame"], 4);
  EXPECT_THAT(j["excluded"][0]["reason"].get<std::string>(), HasSubstr("pelvis is not finite"));
  EXPECT_EQ(j["inputs"]["capture"], "/some/capture");
}

TEST(EvaluationFilesTest, SummaryWithoutEvaluatedFramesWritesNulls) {
  const auto pose = StandingPose();
  auto bad = pose;
  bad[2].z() = kNaN;
  const Evaluation e = EvaluateJoints(MakeJoints({bad, bad}), MakeJoints({pose, pose}), 0);
  EXPECT_EQ(e.summary.frames, 0);
  EXPECT_EQ(e.summary.frames_excluded, 2);
  const fs::path path = testing::MakeTempDir() / "summary.json";
  WriteEvaluationSummary(path, e);
  const nlohmann::json j = nlohmann::json::parse(ReadFileToString(path));
  EXPECT_TRUE(j["mpjpe_mm"].is_null());
  EXPECT_TRUE(j["orientation_error_deg"].is_null());
  EXPECT_TRUE(j["per_joint_mm"]["head"].is_null());
  EXPECT_EQ(j["frames"], 0);
  EXPECT_EQ(j["frames_excluded"], 2);
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream stream(line);
  for (std::string field; std::getline(stream, field, ',');) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

TEST(EvaluationFilesTest, PerFrameCsvParsesBackExactly) {
  const fs::path path = testing::MakeTempDir() / "per_frame.csv";
  const Evaluation e = SampleEvaluation();
  WriteEvaluationCsv(path, e);
  std::stringstream text(ReadFileToString(path));
  std::string line;
  ASSERT_TRUE(std::getline(text, line));
  const std::vector<std::string> header = Split(line);
  ASSERT_EQ(header.size(), 5u + kNumEvalJoints);
  EXPECT_EQ(header[0], "frame");
  EXPECT_EQ(header[2], "mpjpe_mm");
  EXPECT_EQ(header[3], "root_aligned_mm");
  EXPECT_EQ(header[4], "orientation_deg");
  EXPECT_EQ(header[5], "pelvis_mm");
  EXPECT_EQ(header.back(), "r_ankle_mm");
  for (const FrameEvaluation& f : e.frames) {
    ASSERT_TRUE(std::getline(text, line));
    const std::vector<std::string> row = Split(line);
    ASSERT_EQ(row.size(), header.size()) << line;
    EXPECT_EQ(std::stoi(row[0]), f.frame);
    EXPECT_EQ(row[1], f.evaluated ? "1" : "0");
    if (!f.evaluated) {
      for (std::size_t c = 2; c < row.size(); ++c) EXPECT_EQ(row[c], "") << c;
      continue;
    }
    EXPECT_EQ(std::stod(row[2]), f.mpjpe_mm);  // shortest exact text: bit-identical
    EXPECT_EQ(std::stod(row[3]), f.root_aligned_mm);
    EXPECT_EQ(std::stod(row[4]), f.orientation_deg);
    for (int j = 0; j < kNumEvalJoints; ++j) EXPECT_EQ(std::stod(row[5 + j]), f.joint_mm[j]);
  }
  EXPECT_FALSE(std::getline(text, line));
}

}  // namespace
}  // namespace markerless
