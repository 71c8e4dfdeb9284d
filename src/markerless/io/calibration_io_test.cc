#include "markerless/io/calibration_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "markerless/geometry/rotation.h"
#include "markerless/io/toml_reader.h"
#include "markerless/io/trc.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/random.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

using ::testing::HasSubstr;

constexpr const char* kToml =
    "pose2sim_demo/single/calibration/Calib_qualisys_converted_by_pose2sim.toml";
constexpr const char* kQca = "pose2sim_demo/single/calibration/Calib.qca.txt";
constexpr const char* kTrc =
    "pose2sim_demo/single/reference_pose3d_pose2sim_output/BalancingTrial_0-100.trc";

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' not in the text";
  if (at == std::string::npos) return text;
  return text.replace(at, from.size(), to);
}

// The message of the ParseError reading `path` throws (test failure when none).
std::string ReadError(const std::filesystem::path& path,
                      CalibrationFormat format = CalibrationFormat::kAuto) {
  try {
    ReadCalibration(path, format);
  } catch (const ParseError& error) {
    return error.what();
  } catch (const Error& error) {
    ADD_FAILURE() << "not a ParseError: " << error.what();
    return error.what();
  }
  ADD_FAILURE() << "no error reading " << path;
  return "";
}

// A random rig with realistic lenses, poses and EasyMocap-compatible names.
Rig RandomRig(RandomStream* random, int num_cameras) {
  Rig rig;
  for (int i = 0; i < num_cameras; ++i) {
    Camera camera;
    camera.name = i % 2 == 0 ? fmt::format("cam_{:02d}", i) : fmt::format("{}", 10 + i);
    camera.width = 100 + static_cast<int>(random->Index(3000));
    camera.height = 100 + static_cast<int>(random->Index(3000));
    camera.fx = random->Uniform(0.5, 2.0) * camera.width;
    camera.fy = camera.fx * random->Uniform(0.95, 1.05);
    camera.cx = random->Uniform(0.3, 0.7) * camera.width;
    camera.cy = random->Uniform(0.3, 0.7) * camera.height;
    camera.distortion = {random->Normal(0, 0.1), random->Normal(0, 0.05), random->Normal(0, 1e-3),
                         random->Normal(0, 1e-3), i % 3 == 0 ? 0.0 : random->Normal(0, 0.01)};
    camera.cam_from_world.linear() =
        ExpRotation(Eigen::Vector3d(random->Normal(), random->Normal(), random->Normal()));
    camera.cam_from_world.translation() =
        Eigen::Vector3d(random->Normal(0, 3), random->Normal(0, 3), random->Normal(0, 3));
    rig.cameras.push_back(camera);
  }
  rig.Validate();
  return rig;
}

void ExpectRigsNear(const Rig& a, const Rig& b, double tolerance) {
  ASSERT_EQ(a.NumCameras(), b.NumCameras());
  for (int i = 0; i < a.NumCameras(); ++i) {
    const Camera& x = a.cameras[i];
    const Camera& y = b.cameras[i];
    SCOPED_TRACE(x.name);
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.width, y.width);
    EXPECT_EQ(x.height, y.height);
    EXPECT_NEAR(x.fx, y.fx, tolerance * std::abs(x.fx));
    EXPECT_NEAR(x.fy, y.fy, tolerance * std::abs(x.fy));
    EXPECT_NEAR(x.cx, y.cx, tolerance * std::abs(x.fx));
    EXPECT_NEAR(x.cy, y.cy, tolerance * std::abs(x.fy));
    for (int k = 0; k < 5; ++k) EXPECT_NEAR(x.distortion[k], y.distortion[k], tolerance);
    EXPECT_LE((x.cam_from_world.matrix() - y.cam_from_world.matrix()).cwiseAbs().maxCoeff(),
              tolerance);
  }
}

// Every writable format: (name, file or folder inside `dir`).
std::vector<std::pair<std::string, std::filesystem::path>> WritablePaths(
    const std::filesystem::path& dir) {
  return {{"opencv yaml", dir / "rig.yml"},
          {"opencv yaml (.yaml)", dir / "rig.yaml"},
          {"opencv json", dir / "rig.json"},
          {"toml", dir / "rig.toml"},
          {"easymocap", dir / "easymocap"}};
}

// ---------------------------------------------------------------------------------------------
// Real data: the Pose2Sim demo rig.

TEST(ReadCalibration, ReadsThePose2SimToml) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const Rig rig = ReadCalibration(testing::SharedDataFile(kToml));
  ASSERT_EQ(rig.NumCameras(), 4);
  EXPECT_EQ(rig.Names(), (std::vector<std::string>{"cam_01", "cam_02", "cam_03", "cam_04"}));
  const Camera& cam = rig.cameras[0];
  EXPECT_EQ(cam.width, 1088);
  EXPECT_EQ(cam.height, 1920);
  EXPECT_EQ(cam.fx, 1681.244873046875);
  EXPECT_EQ(cam.fy, 1681.075439453125);
  EXPECT_EQ(cam.cx, 532.97369384375);
  EXPECT_EQ(cam.cy, 948.137390140625);
  EXPECT_EQ(cam.distortion,
            (std::array<double, 5>{-0.000721609375, 0.002187234375, 9.5e-06, 1.078125e-05, 0.0}));
  EXPECT_NEAR((LogRotation(cam.cam_from_world.linear()) -
               Eigen::Vector3d(1.6882754799999993, 1.0483220499999997, -0.41955852000000016))
                  .norm(),
              0.0, 1e-14);
  EXPECT_EQ(cam.cam_from_world.translation(),
            Eigen::Vector3d(0.3211048899999996, 0.9563320600000009, 2.8907130499999996));
  // Z-up world: every camera sits 1.5 .. 2.5 m above the floor, looking roughly horizontally.
  for (const Camera& c : rig.cameras) {
    EXPECT_GT(c.CentreInWorld().z(), 1.5);
    EXPECT_LT(c.CentreInWorld().z(), 2.5);
    EXPECT_LT(std::abs(c.ViewDirectionInWorld().z()), 0.5);
  }
}

TEST(ReadCalibration, QualisysRigAgreesWithThePose2SimToml) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const Rig toml = ReadCalibration(testing::SharedDataFile(kToml));
  const Rig qca = ReadCalibration(testing::SharedDataFile(kQca));
  EXPECT_EQ(qca.Names(), (std::vector<std::string>{"cam01", "cam02", "cam03", "cam04"}));
  ASSERT_EQ(qca.NumCameras(), toml.NumCameras());
  double worst_pose = 0.0, worst_k = 0.0, worst_distortion = 0.0;
  for (int i = 0; i < qca.NumCameras(); ++i) {
    const Camera& q = qca.cameras[i];
    const Camera& t = toml.cameras[i];
    EXPECT_EQ(q.width, t.width);
    EXPECT_EQ(q.height, t.height);
    worst_k = std::max({worst_k, std::abs(q.fx - t.fx), std::abs(q.fy - t.fy),
                        std::abs(q.cx - t.cx), std::abs(q.cy - t.cy)});
    worst_pose = std::max(
        worst_pose, (q.cam_from_world.matrix() - t.cam_from_world.matrix()).cwiseAbs().maxCoeff());
    // Pose2Sim's TOML holds the .qca distortion divided by 64 (its converter's quirk).
    for (int k = 0; k < 4; ++k) {
      worst_distortion =
          std::max(worst_distortion,
                   std::abs(q.distortion[k] - 64 * t.distortion[k]) / std::abs(q.distortion[k]));
    }
    EXPECT_EQ(q.distortion[4], 0.0);
  }
  EXPECT_LT(worst_k, 1e-4);
  EXPECT_LT(worst_pose, 1e-4);
  EXPECT_LT(worst_distortion, 1e-4);
  std::printf(
      "qca vs toml: max |K diff| %.3g px, max |[R t] diff| %.3g, max relative "
      "distortion diff (qca vs 64 toml) %.3g\n",
      worst_k, worst_pose, worst_distortion);
}

// The .trc keypoints in the calibration world: (X, Y, Z) = (trc z, trc x, trc y).
std::vector<Eigen::Vector3d> TrcPointsInWorld() {
  const MarkerTrajectories trc = ReadTrc(testing::SharedDataFile(kTrc));
  std::vector<Eigen::Vector3d> points;
  for (const auto& frame : trc.positions)
    for (const Eigen::Vector3d& p : frame) points.emplace_back(p.z(), p.x(), p.y());
  return points;
}

// max |Camera::Project - cv::projectPoints| over the points, and the fraction inside the image.
std::pair<double, double> CompareWithOpenCv(const Camera& camera, const cv::Vec3d& rvec,
                                            const cv::Vec3d& tvec, const cv::Matx33d& k,
                                            const std::vector<double>& distortion,
                                            const std::vector<Eigen::Vector3d>& points) {
  std::vector<cv::Point3d> cv_points;
  for (const Eigen::Vector3d& p : points) cv_points.emplace_back(p.x(), p.y(), p.z());
  std::vector<cv::Point2d> expected;
  cv::projectPoints(cv_points, rvec, tvec, k, distortion, expected);
  double worst = 0.0;
  int inside = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto pixel = camera.Project(points[i]);
    EXPECT_TRUE(pixel.has_value());
    if (!pixel) continue;
    worst = std::max(worst, std::hypot(pixel->x() - expected[i].x, pixel->y() - expected[i].y));
    inside += camera.InImage(*pixel) ? 1 : 0;
  }
  return {worst, static_cast<double>(inside) / points.size()};
}

TEST(ReadCalibration, TrcKeypointsProjectLikeOpenCvThroughTheTomlRig) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::filesystem::path path = testing::SharedDataFile(kToml);
  const Rig rig = ReadCalibration(path);
  const std::vector<Eigen::Vector3d> points = TrcPointsInWorld();
  ASSERT_EQ(points.size(), 2100u);
  // Reference parameters straight from the file's numbers (not through our Camera).
  const TomlDocument document = ParseToml(ReadFileToString(path), path.string());
  for (int i = 0; i < rig.NumCameras(); ++i) {
    const TomlTable& table = document.tables[1 + i];
    auto numbers = [&](const TomlValue& v) {
      std::vector<double> out;
      for (const TomlValue& e : v.array) out.push_back(e.number);
      return out;
    };
    const std::vector<double> r = numbers(*table.Find("rotation"));
    const std::vector<double> t = numbers(*table.Find("translation"));
    cv::Matx33d k;
    for (int row = 0; row < 3; ++row) {
      const std::vector<double> values = numbers(table.Find("matrix")->array[row]);
      for (int col = 0; col < 3; ++col) k(row, col) = values[col];
    }
    const auto [worst, inside] =
        CompareWithOpenCv(rig.cameras[i], cv::Vec3d(r[0], r[1], r[2]), cv::Vec3d(t[0], t[1], t[2]),
                          k, numbers(*table.Find("distortions")), points);
    EXPECT_LT(worst, 1e-3) << rig.cameras[i].name;
    EXPECT_GT(inside, 0.95) << rig.cameras[i].name;
    std::printf(
        "%s (toml): max |ours - cv::projectPoints| = %.3g px over %zu points, %.1f%% in "
        "the image\n",
        rig.cameras[i].name.c_str(), worst, points.size(), 100 * inside);
  }
}

TEST(ReadCalibration, TrcKeypointsProjectLikeOpenCvThroughTheQualisysRig) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const Rig rig = ReadCalibration(testing::SharedDataFile(kQca));
  const std::vector<Eigen::Vector3d> points = TrcPointsInWorld();
  for (const Camera& camera : rig.cameras) {
    cv::Matx33d rotation;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) rotation(r, c) = camera.cam_from_world.linear()(r, c);
    cv::Vec3d rvec;
    cv::Rodrigues(rotation, rvec);
    const Eigen::Vector3d t = camera.cam_from_world.translation();
    const cv::Matx33d k(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
    const std::vector<double> distortion(camera.distortion.begin(), camera.distortion.end());
    const auto [worst, inside] =
        CompareWithOpenCv(camera, rvec, cv::Vec3d(t.x(), t.y(), t.z()), k, distortion, points);
    EXPECT_LT(worst, 1e-3) << camera.name;
    EXPECT_GT(inside, 0.95) << camera.name;
    std::printf(
        "%s (qca, k1 = %.4f): max |ours - cv::projectPoints| = %.3g px, %.1f%% in the "
        "image\n",
        camera.name.c_str(), camera.distortion[0], worst, 100 * inside);
  }
}

TEST(WriteCalibration, TheRealRigRoundTripsThroughEveryWritableFormat) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::filesystem::path dir = testing::MakeTempDir();
  for (const char* source : {kToml, kQca}) {
    const Rig rig = ReadCalibration(testing::SharedDataFile(source));
    for (const auto& [name, path] : WritablePaths(dir)) {
      SCOPED_TRACE(name);
      WriteCalibration(path, rig);
      ExpectRigsNear(ReadCalibration(path), rig, 1e-12);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Round trips of random rigs.

TEST(WriteCalibration, RandomRigsRoundTripThroughEveryWritableFormat) {
  const std::filesystem::path dir = testing::MakeTempDir();
  RandomStream random(21);
  for (int trial = 0; trial < 12; ++trial) {
    const Rig rig = RandomRig(&random, 1 + trial % 6);
    for (const auto& [name, path] : WritablePaths(dir)) {
      SCOPED_TRACE(name);
      WriteCalibration(path, rig);
      const Rig back = ReadCalibration(path);
      ExpectRigsNear(back, rig, 1e-9);
      // OpenCV files store R itself: writing what was read gives the same file.
      if (name.starts_with("opencv")) {
        const std::string first = ReadFileToString(path);
        WriteCalibration(path, back);
        EXPECT_EQ(ReadFileToString(path), first);
      }
    }
  }
}

TEST(WriteCalibration, ExplicitFormatsAndEasyMocapFilePaths) {
  const std::filesystem::path dir = testing::MakeTempDir();
  RandomStream random(4);
  const Rig rig = RandomRig(&random, 3);
  // An OpenCV YAML under an unusual extension, read with the format named.
  WriteCalibration(dir / "rig.calib", rig, CalibrationFormat::kOpenCv);
  ExpectRigsNear(ReadCalibration(dir / "rig.calib", CalibrationFormat::kOpenCv), rig, 1e-9);
  // EasyMocap written to "folder/" and read through the path of intri.yml or extri.yml.
  WriteCalibration(dir / "em" / "", rig);
  EXPECT_TRUE(std::filesystem::exists(dir / "em" / "intri.yml"));
  EXPECT_TRUE(std::filesystem::exists(dir / "em" / "extri.yml"));
  ExpectRigsNear(ReadCalibration(dir / "em" / "intri.yml"), rig, 1e-9);
  ExpectRigsNear(ReadCalibration(dir / "em" / "extri.yml"), rig, 1e-9);
  WriteCalibration(dir / "em2" / "extri.yml", rig);
  ExpectRigsNear(ReadCalibration(dir / "em2"), rig, 1e-9);
}

TEST(WriteCalibration, FilesAreReadableByOpenCvAsEasyMocapAndOpenCvToolsExpect) {
  const std::filesystem::path dir = testing::MakeTempDir();
  RandomStream random(9);
  const Rig rig = RandomRig(&random, 2);
  WriteCalibration(dir / "rig.yml", rig);
  WriteCalibration(dir / "em", rig);
  cv::FileStorage opencv((dir / "rig.yml").string(), cv::FileStorage::READ);
  cv::Mat k, distortion, r, t;
  opencv["cameras"][1]["K"] >> k;
  opencv["cameras"][1]["distortion"] >> distortion;
  opencv["cameras"][1]["R"] >> r;
  opencv["cameras"][1]["t"] >> t;
  const Camera& camera = rig.cameras[1];
  EXPECT_EQ(k.at<double>(0, 0), camera.fx);
  EXPECT_EQ(k.at<double>(1, 2), camera.cy);
  EXPECT_EQ(distortion.cols, 5);
  EXPECT_EQ(distortion.at<double>(0, 4), camera.distortion[4]);
  EXPECT_EQ(r.at<double>(2, 1), camera.cam_from_world.linear()(2, 1));
  EXPECT_EQ(t.rows, 3);
  EXPECT_EQ(t.at<double>(2, 0), camera.cam_from_world.translation().z());
  // EasyMocap's read_camera: names list, K_/dist_/H_/W_ in intri.yml, R_ (Rodrigues), T_.
  cv::FileStorage intri((dir / "em" / "intri.yml").string(), cv::FileStorage::READ);
  cv::FileStorage extri((dir / "em" / "extri.yml").string(), cv::FileStorage::READ);
  EXPECT_EQ(intri["names"][1].string(), camera.name);
  EXPECT_EQ(static_cast<int>(intri["H_" + camera.name]), camera.height);
  EXPECT_EQ(static_cast<int>(intri["W_" + camera.name]), camera.width);
  cv::Mat rvec, rotation;
  extri["R_" + camera.name] >> rvec;
  ASSERT_EQ(rvec.rows, 3);
  cv::Rodrigues(rvec, rotation);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(rotation.at<double>(i, j), camera.cam_from_world.linear()(i, j), 1e-12);
}

TEST(WriteCalibration, RejectsWhatAFormatCannotHold) {
  const std::filesystem::path dir = testing::MakeTempDir();
  RandomStream random(2);
  Rig rig = RandomRig(&random, 2);
  EXPECT_THROW(WriteCalibration(dir / "rig.qca.txt", rig), InvalidInputError);
  EXPECT_THROW(WriteCalibration(dir / "rig.txt", rig), InvalidInputError);
  rig.cameras[0].name = "cam.1";  // not a FileStorage key
  EXPECT_THROW(WriteCalibration(dir / "em", rig), InvalidInputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "em" / "intri.yml"));
  // ... but fine in the formats that store names as values.
  rig.cameras[0].name = "cam \"one\" [left]";
  for (const char* file : {"rig.yml", "rig.json", "rig.toml"}) {
    WriteCalibration(dir / file, rig);
    EXPECT_EQ(ReadCalibration(dir / file).cameras[0].name, rig.cameras[0].name) << file;
  }
  rig.cameras[0].name = "metadata";
  EXPECT_THROW(WriteCalibration(dir / "m.toml", rig), InvalidInputError);
  rig.cameras[0].name = rig.cameras[1].name;  // invalid rig: nothing written
  EXPECT_THROW(WriteCalibration(dir / "dup.yml", rig), InvalidInputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "dup.yml"));
}

// ---------------------------------------------------------------------------------------------
// Bad input.

TEST(CalibrationFormat, DetectionAndNames) {
  const std::filesystem::path dir = testing::MakeTempDir();
  EXPECT_EQ(DetectCalibrationFormat("a/b.TOML", false), CalibrationFormat::kToml);
  EXPECT_EQ(DetectCalibrationFormat("Calib.qca.txt", false), CalibrationFormat::kQualisys);
  EXPECT_EQ(DetectCalibrationFormat("c.qca", false), CalibrationFormat::kQualisys);
  EXPECT_EQ(DetectCalibrationFormat("x/intri.yml", false), CalibrationFormat::kEasyMocap);
  EXPECT_EQ(DetectCalibrationFormat("x/extri.yml", false), CalibrationFormat::kEasyMocap);
  EXPECT_EQ(DetectCalibrationFormat(dir, false), CalibrationFormat::kEasyMocap);
  EXPECT_EQ(DetectCalibrationFormat("c.yaml", false), CalibrationFormat::kOpenCv);
  EXPECT_EQ(DetectCalibrationFormat("c.json", false), CalibrationFormat::kOpenCv);
  try {
    ReadCalibration(dir / "calib.txt");
    ADD_FAILURE();
  } catch (const InvalidInputError& error) {
    EXPECT_THAT(error.what(), HasSubstr("calib.txt"));
    EXPECT_THAT(error.what(), HasSubstr("cannot tell the calibration format"));
  }
  for (CalibrationFormat format :
       {CalibrationFormat::kAuto, CalibrationFormat::kOpenCv, CalibrationFormat::kToml,
        CalibrationFormat::kQualisys, CalibrationFormat::kEasyMocap}) {
    EXPECT_EQ(ParseCalibrationFormat(CalibrationFormatName(format)), format);
  }
  EXPECT_EQ(ParseCalibrationFormat("OpenCV"), CalibrationFormat::kOpenCv);
  EXPECT_THROW(ParseCalibrationFormat("colmap"), InvalidInputError);
}

TEST(ReadCalibration, MissingFilesAreIoErrors) {
  const std::filesystem::path dir = testing::MakeTempDir();
  for (const char* file : {"no.toml", "no.yml", "no.json", "no.qca.txt"})
    EXPECT_THROW(ReadCalibration(dir / file), IoError) << file;
  RandomStream random(1);
  WriteCalibration(dir / "em", RandomRig(&random, 2));
  std::filesystem::remove(dir / "em" / "extri.yml");
  try {
    ReadCalibration(dir / "em");
    ADD_FAILURE();
  } catch (const IoError& error) {
    EXPECT_THAT(error.what(), HasSubstr("extri.yml"));
  }
}

const std::string kGoodToml =
    "[cam_01]\n"
    "name = \"cam_01\"\n"
    "size = [ 1088.0, 1920.0]\n"
    "matrix = [ [ 1681.2, 0.0, 532.9], [ 0.0, 1681.0, 948.1], [ 0.0, 0.0, 1.0]]\n"
    "distortions = [ -0.0007, 0.002, 9.5e-06, 1.0e-05]\n"
    "rotation = [ 1.68, 1.04, -0.41]\n"
    "translation = [ 0.32, 0.95, 2.89]\n"
    "fisheye = false\n"
    "\n"
    "[cam_02]\n"
    "name = \"cam_02\"\n"
    "size = [ 1088.0, 1920.0]\n"
    "matrix = [ [ 1673.7, 0.0, 534.4], [ 0.0, 1673.7, 963.2], [ 0.0, 0.0, 1.0]]\n"
    "distortions = [ -0.0007, 0.002, 1.5e-05, 4.5e-06, 0.001]\n"
    "rotation = [ 1.34, 1.59, -1.19]\n"
    "translation = [ -0.11, 0.77, 3.06]\n"
    "fisheye = false\n"
    "\n"
    "[metadata]\n"
    "adjusted = false\n"
    "error = 0.0\n";

TEST(ReadCalibration, BadTomlNamesFileLineCameraAndKey) {
  const std::filesystem::path path = testing::MakeTempDir() / "calib.toml";
  WriteText(path, kGoodToml);
  const Rig rig = ReadCalibration(path);
  ASSERT_EQ(rig.NumCameras(), 2);
  EXPECT_EQ(rig.cameras[1].distortion[4], 0.001);

  auto error_of = [&](const std::string& text) {
    WriteText(path, text);
    return ReadError(path);
  };
  const std::string prefix = path.string() + ":";
  EXPECT_THAT(error_of(Replace(kGoodToml, "translation = [ 0.32, 0.95, 2.89]\n", "")),
              HasSubstr(prefix + "1: camera 'cam_01': key 'translation': missing"));
  EXPECT_THAT(error_of(Replace(kGoodToml, ", [ 0.0, 0.0, 1.0]]\ndistortions = [ -0.0007, 0.002, 9",
                               "]\ndistortions = [ -0.0007, 0.002, 9")),
              HasSubstr(prefix + "4: camera 'cam_01': key 'matrix': expected 3 rows"));
  EXPECT_THAT(error_of(Replace(kGoodToml, "[ 0.0, 1681.0, 948.1]", "[ 0.0, 1681.0]")),
              HasSubstr("key 'matrix': expected 3 values, found 2"));
  EXPECT_THAT(error_of(Replace(kGoodToml, "rotation = [ 1.34", "rotation = [ nan")),
              HasSubstr(prefix + "15: camera 'cam_02': key 'rotation': value 1 is NaN"));
  EXPECT_THAT(error_of(Replace(kGoodToml, "rotation = [ 1.34, 1.59, -1.19]", "rotation = [ 1, 2]")),
              HasSubstr("camera 'cam_02': key 'rotation': expected 3 values, found 2"));
  EXPECT_THAT(error_of(Replace(kGoodToml, "name = \"cam_02\"", "name = \"cam_01\"")),
              HasSubstr("two cameras named 'cam_01'"));
  EXPECT_THAT(
      error_of(Replace(kGoodToml, "fisheye = false\n\n[cam_02]", "fisheye = true\n\n[cam_02]")),
      HasSubstr(prefix + "8: camera 'cam_01': key 'fisheye': fisheye cameras are not supported"));
  EXPECT_THAT(error_of(Replace(kGoodToml, "[ 1088.0, 1920.0]", "[ 1088.5, 1920.0]")),
              HasSubstr("key 'size': image size 1088.5"));
  EXPECT_THAT(error_of(Replace(kGoodToml, "[ 1681.2, 0.0,", "[ 1681.2, 3.0,")),
              HasSubstr("key 'matrix': skew"));
  EXPECT_THAT(error_of(Replace(kGoodToml, "[ 0.0, 0.0, 1.0]]\ndistortions = [ -0.0007, 0.002, 1",
                               "[ 0.0, 0.0, 2.0]]\ndistortions = [ -0.0007, 0.002, 1")),
              HasSubstr("camera 'cam_02': key 'matrix': not an intrinsic matrix"));
  EXPECT_THAT(error_of(Replace(kGoodToml, "1.0e-05]", "1.0e-05, 0, 0, 0]")),
              HasSubstr("key 'distortions': expected 4, 5, 8, 12 or 14"));
  EXPECT_THAT(error_of(Replace(kGoodToml, "1.0e-05]", "1.0e-05, 0, 0, 0.1, 0]")),
              HasSubstr("distortion coefficient k5 = 0.1 is not zero"));
  EXPECT_THAT(error_of(Replace(kGoodToml, "name = \"cam_01\"", "name = 3")),
              HasSubstr(prefix + "2: camera 'cam_01': key 'name': expected a string"));
  EXPECT_THAT(error_of(Replace(kGoodToml, "[ 1681.2, 0.0, 532.9]", "[ -1681.2, 0.0, 532.9]")),
              HasSubstr("camera 'cam_01': fx = -1681.2 must be finite and > 0"));
  EXPECT_THAT(error_of("[metadata]\nerror = 0.0\n"), HasSubstr("no camera tables"));
  EXPECT_THAT(error_of(Replace(kGoodToml, "size = [ 1088.0", "size = [ 1088.0 1920.0]\n#")),
              HasSubstr(prefix + "3: Error while parsing array"));  // toml++'s words
  // A table name is the default camera name.
  const Rig unnamed = [&] {
    WriteText(path, Replace(kGoodToml, "name = \"cam_01\"\n", ""));
    return ReadCalibration(path);
  }();
  EXPECT_EQ(unnamed.cameras[0].name, "cam_01");
}

// An OpenCV-format camera entry with replaceable parts.
std::string OpenCvYaml(const std::string& camera_two_extra = "",
                       const std::string& distortion = "[ -0.1, 0.01, 0.001, 0.002, 0.0 ]",
                       const std::string& k = "[ 800., 0., 320., 0., 810., 240., 0., 0., 1. ]") {
  return "%YAML:1.0\n---\n"
         "cameras:\n"
         "   -\n"
         "      name: left\n"
         "      image_width: 640\n"
         "      image_height: 480\n"
         "      K: !!opencv-matrix\n"
         "         rows: 3\n"
         "         cols: 3\n"
         "         dt: d\n"
         "         data: " +
         k +
         "\n"
         "      distortion: !!opencv-matrix\n"
         "         rows: 1\n"
         "         cols: 5\n"
         "         dt: d\n"
         "         data: " +
         distortion +
         "\n"
         "      R: [ [1, 0, 0], [0, 1, 0], [0, 0, 1] ]\n"
         "      t: [ 0.1, 0.2, 3.0 ]\n"
         "   -\n"
         "      name: right\n"
         "      image_width: 640\n"
         "      image_height: 480\n"
         "      K: [ [800., 0., 320.], [0., 810., 240.], [0., 0., 1.] ]\n"
         "      distortion: [ -0.1, 0.01, 0.001, 0.002 ]\n"
         "      rvec: [ 0.0, 0.5, 0.0 ]\n"
         "      t: [ -0.5, 0.2, 3.0 ]\n" +
         camera_two_extra;
}

TEST(ReadCalibration, OpenCvAcceptsMatricesSequencesRvecAndFourCoefficients) {
  const std::filesystem::path path = testing::MakeTempDir() / "calib.yml";
  WriteText(path, OpenCvYaml());
  const Rig rig = ReadCalibration(path);
  ASSERT_EQ(rig.NumCameras(), 2);
  EXPECT_EQ(rig.cameras[0].fy, 810.0);
  EXPECT_EQ(rig.cameras[1].distortion, (std::array<double, 5>{-0.1, 0.01, 0.001, 0.002, 0.0}));
  EXPECT_NEAR(
      RotationAngleBetween(rig.cameras[1].cam_from_world.linear(), AxisRotation(Axis::kY, 0.5)),
      0.0, 1e-15);
  // 8 coefficients with zero k4..k6 are fine; R and a consistent rvec together are fine.
  WriteText(path, Replace(OpenCvYaml(), "rvec: [ 0.0, 0.5, 0.0 ]",
                          "rvec: [ 0.0, 0.5, 0.0 ]\n      R: [ [0.8775825618903728, 0, "
                          "0.479425538604203], [0, 1, 0], [-0.479425538604203, 0, "
                          "0.8775825618903728] ]"));
  EXPECT_NO_THROW(ReadCalibration(path));
  WriteText(
      path,
      Replace(
          OpenCvYaml(), "cols: 5\n         dt: d\n         data: [ -0.1, 0.01, 0.001, 0.002, 0.0 ]",
          "cols: 8\n         dt: d\n         data: [ -0.1, 0.01, 0.001, 0.002, 0.0, 0, 0, 0 ]"));
  EXPECT_EQ(ReadCalibration(path).cameras[0].distortion[0], -0.1);
}

TEST(ReadCalibration, BadOpenCvFilesNameFileCameraAndKey) {
  const std::filesystem::path dir = testing::MakeTempDir();
  const std::filesystem::path path = dir / "calib.yml";
  auto error_of = [&](const std::string& text) {
    WriteText(path, text);
    return ReadError(path);
  };
  const std::string prefix = path.string() + ": ";
  EXPECT_THAT(
      error_of(Replace(OpenCvYaml(),
                       "      K: [ [800., 0., 320.], [0., 810., 240.], [0., 0., 1.] ]\n", "")),
      HasSubstr(prefix + "camera 'right': key 'K': missing"));
  EXPECT_THAT(error_of(Replace(OpenCvYaml(), ", [0., 0., 1.] ]", " ]")),
              HasSubstr("camera 'right': key 'K': expected a 3x3 matrix, found 2x3"));
  EXPECT_THAT(error_of(OpenCvYaml("", "[ -0.1, .nan, 0.001, 0.002, 0.0 ]")),
              HasSubstr("camera 'left': key 'distortion': value 2 is NaN (must be finite)"));
  EXPECT_THAT(
      error_of(OpenCvYaml("", "[ -0.1, 0.01, 0.001, 0.002 ]")),
      HasSubstr("camera 'left': key 'distortion': a 1x5 matrix needs 5 values, data has 4"));
  EXPECT_THAT(
      error_of(Replace(
          OpenCvYaml(), "cols: 5\n         dt: d\n         data: [ -0.1, 0.01, 0.001, 0.002, 0.0 ]",
          "cols: 8\n         dt: d\n         data: [ -0.1, 0.01, 0.001, 0.002, 0.0, 0.3, 0, 0 ]")),
      HasSubstr("camera 'left': key 'distortion': distortion coefficient k4 = 0.3 is not "
                "zero: Markerless models k1 k2 p1 p2 k3 only"));
  EXPECT_THAT(error_of(Replace(OpenCvYaml(), "name: right", "name: left")),
              HasSubstr(prefix + "rig has two cameras named 'left'"));
  EXPECT_THAT(error_of(Replace(OpenCvYaml(), "[0, 1, 0], [0, 0, 1]", "[0, 2, 0], [0, 0, 1]")),
              HasSubstr("camera 'left': key 'R': not a rotation matrix"));
  EXPECT_THAT(
      error_of(Replace(OpenCvYaml(), "rvec: [ 0.0, 0.5, 0.0 ]",
                       "rvec: [ 0.0, 0.5, 0.0 ]\n      R: [ [1, 0, 0], [0, 1, 0], [0, 0, 1] ]")),
      HasSubstr("camera 'right': key 'rvec': disagrees with R by 0.5 rad"));
  EXPECT_THAT(error_of(Replace(OpenCvYaml(), "      rvec: [ 0.0, 0.5, 0.0 ]\n", "")),
              HasSubstr("camera 'right': key 'R': missing (give R, a 3x3 matrix, or rvec)"));
  EXPECT_THAT(error_of(Replace(OpenCvYaml(), "t: [ -0.5, 0.2, 3.0 ]", "t: [ -0.5, 0.2 ]")),
              HasSubstr("camera 'right': key 't': expected 3 values, found 2"));
  EXPECT_THAT(
      error_of(Replace(OpenCvYaml(), "image_width: 640\n      image_height: 480\n      K: [",
                       "image_width: wide\n      image_height: 480\n      K: [")),
      HasSubstr("camera 'right': key 'image_width': expected a number"));
  EXPECT_THAT(error_of(Replace(OpenCvYaml(), "      name: right\n", "")),
              HasSubstr("camera '#1': key 'name': missing"));
  EXPECT_THAT(error_of("%YAML:1.0\n---\nother: 1\n"), HasSubstr(prefix + "key 'cameras': missing"));
  EXPECT_THAT(error_of("%YAML:1.0\n---\nnames: [a]\n"), HasSubstr("looks like EasyMocap"));
  EXPECT_THAT(error_of("%YAML:1.0\n---\ncameras: [1, 2]\n"),
              HasSubstr("camera '#0': expected a map"));
  EXPECT_THAT(error_of("%YAML:1.0\n---\na: [ 1, 2\n"), HasSubstr("malformed OpenCV FileStorage"));
  EXPECT_THAT(error_of("%YAML:1.0\n---\na: " + std::string(100000, '[') + "\n"),
              HasSubstr(path.string() + ":3: nested more than 64 levels deep"));
  EXPECT_THAT(error_of("{\"a\": " + std::string(100000, '{') + "\n"),
              HasSubstr("nested more than 64 levels deep"));
  // Inputs on which OpenCV 4.6's own YAML parser loops forever (found by fuzzing, when it still
  // read these files): yaml-cpp reads or refuses them at once, each a ParseError naming the file.
  for (const std::string& text :
       {std::string("%YAML:1.0\n    x: t\n  a  -\n\n"),
        std::string("%YAML:1.0\n---\ncameras:\n  - name: a\n     K: 1\n   t: 2\n"),
        std::string("%YAML:1.[\n -L\n-\n-"), std::string("%YAML:1.\n--- - m\n0\n--"),
        std::string("%YAML:1.\n---\n!n -1\nm\n-"), std::string("%YAML:1.0\n----ab\nK\nK\n"),
        std::string("%YAML:1.0\n - 1\n- 2\n- 3")})
    EXPECT_THAT(error_of(text), HasSubstr(path.string())) << text;
  EXPECT_THAT(
      error_of("%YAML:1.0\n---\ncameras:\n  - name: a\n     K: 1\n   t: 2\n"),
      HasSubstr(path.string() + ":5: malformed OpenCV FileStorage file: illegal map value"));
  // Aliases cannot blow a small file up into a huge tree.
  std::string aliases = "%YAML:1.0\na0: &a0 [1, 1]\n";
  for (int k = 1; k <= 24; ++k)
    aliases += fmt::format("a{}: &a{} [*a{}, *a{}]\n", k, k, k - 1, k - 1);
  EXPECT_THAT(error_of(aliases), HasSubstr("more than 1000000 values"));
  // JSON too.
  const std::filesystem::path json = dir / "calib.json";
  WriteText(json,
            "{ \"cameras\": [ { \"name\": \"j\", \"image_width\": 10, \"image_height\": 10, "
            "\"K\": [[5, 0, 5], [0, 5, 5], [0, 0, 1]], \"distortion\": [0, 0, 0, 0], "
            "\"R\": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], \"t\": [0, 0, \"x\"] } ] }");
  EXPECT_THAT(ReadError(json), HasSubstr(json.string() + ": camera 'j': key 't': matrix "
                                                         "elements must be numbers"));
}

TEST(ReadCalibration, BadEasyMocapFilesNameFileCameraAndKey) {
  const std::filesystem::path dir = testing::MakeTempDir();
  RandomStream random(6);
  const Rig rig = RandomRig(&random, 2);
  const std::string name = rig.cameras[1].name;
  WriteCalibration(dir, rig);
  const std::string intri = ReadFileToString(dir / "intri.yml");
  const std::string extri = ReadFileToString(dir / "extri.yml");
  auto error_of = [&](const std::string& new_intri, const std::string& new_extri) {
    WriteText(dir / "intri.yml", new_intri);
    WriteText(dir / "extri.yml", new_extri);
    return ReadError(dir);
  };
  const std::string h_line = "H_" + name + ": " + std::to_string(rig.cameras[1].height) + "\n";
  EXPECT_THAT(error_of(Replace(intri, h_line, ""), extri),
              HasSubstr((dir / "intri.yml").string() + ": camera '" + name + "': key 'H_" + name +
                        "': missing: EasyMocap stores the image size only when it knows it; add "
                        "'H_" +
                        name + ": <height>'"));
  EXPECT_THAT(error_of(Replace(intri, "K_" + name, "Q_" + name), extri),
              HasSubstr("intri.yml: camera '" + name + "': key 'K_" + name + "': missing"));
  EXPECT_THAT(error_of(intri, Replace(extri, "T_" + name, "Q_" + name)),
              HasSubstr("extri.yml: camera '" + name + "': key 'T_" + name + "': missing"));
  // Rot_ alone is enough; R_ alone is enough; both must agree.
  {
    std::string only_rot = extri;
    const std::size_t r = only_rot.find("R_" + name + ":");
    const std::size_t rot = only_rot.find("Rot_" + name + ":");
    only_rot.erase(r, rot - r);
    WriteText(dir / "intri.yml", intri);
    WriteText(dir / "extri.yml", only_rot);
    ExpectRigsNear(ReadCalibration(dir), rig, 1e-9);
  }
  EXPECT_THAT(
      error_of(
          intri,
          Replace(extri,
                  "R_" + name + ": !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ ",
                  "R_" + name +
                      ": !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n   data: [ 0.5 + ")),
      HasSubstr("extri.yml"));
  // A missing dist_ reads as no distortion (as in EasyMocap).
  {
    std::string no_dist = intri;
    const std::size_t d = no_dist.find("dist_" + name + ":");
    const std::size_t h = no_dist.find("H_" + name + ":");
    no_dist.erase(d, h - d);
    WriteText(dir / "intri.yml", no_dist);
    WriteText(dir / "extri.yml", extri);
    EXPECT_FALSE(ReadCalibration(dir).cameras[1].HasDistortion());
  }
}

const std::string kGoodQca =
    "<?xml version='1.0' encoding='ASCII'?>\n"
    "<calibration source=\"x\">\n"
    "  <!-- a comment <camera> -->\n"
    "  <cameras>\n"
    "    <camera active=\"1\" model=\"Miqus Video\" serial=\"cam10\" viewrotation=\"0\">\n"
    "      <fov_video bottom=\"1079\" left=\"0\" right=\"1919\" top=\"0\"/>\n"
    "      <transform r11=\"1\" r12=\"0\" r13=\"0\" r21=\"0\" r22=\"1\" r23=\"0\" r31=\"0\" "
    "r32=\"0\" r33=\"1\" x=\"1000\" y=\"-2000\" z=\"1500\"/>\n"
    "      <intrinsic centerPointU=\"61440\" centerPointV=\"34560\" focalLengthU=\"96000\" "
    "focalLengthV=\"96064\" radialDistortion1=\"-0.05\" radialDistortion2=\"0.1\" "
    "radialDistortion3=\"0.01\" skew=\"0\" tangentalDistortion1=\"0.001\" "
    "tangentalDistortion2=\"-0.002\"/>\n"
    "    </camera>\n"
    "    <camera active=\"1\" model=\"Miqus M3\" serial=\"marker1\" viewrotation=\"0\">\n"
    "      <fov_video bottom=\"1023\" left=\"0\" right=\"1023\" top=\"0\"/>\n"
    "    </camera>\n"
    "    <camera active=\"1\" model=\"none\" serial=\"cam9\" viewrotation=\"0\">\n"
    "      <fov_video bottom=\"1079\" left=\"64\" right=\"1919\" top=\"32\"/>\n"
    "      <transform r11=\"1\" r12=\"0\" r13=\"0\" r21=\"0\" r22=\"0\" r23=\"-1\" r31=\"0\" "
    "r32=\"1\" r33=\"0\" x=\"0\" y=\"0\" z=\"1000\"/>\n"
    "      <intrinsic centerPointU=\"61440\" centerPointV=\"34560\" focalLengthU=\"96000\" "
    "focalLengthV=\"96000\" radialDistortion1=\"0\" radialDistortion2=\"0\" "
    "radialDistortion3=\"0\" skew=\"0\" tangentalDistortion1=\"0\" tangentalDistortion2=\"0\"/>\n"
    "    </camera>\n"
    "  </cameras>\n"
    "</calibration>\n";

TEST(ReadCalibration, QualisysConversionOnASyntheticFile) {
  const std::filesystem::path path = testing::MakeTempDir() / "calib.qca.txt";
  WriteText(path, kGoodQca);
  const Rig rig = ReadCalibration(path);
  // The marker-only camera is skipped; natural order puts cam9 before cam10.
  ASSERT_EQ(rig.Names(), (std::vector<std::string>{"cam9", "cam10"}));
  WriteText(path, Replace(kGoodQca, "model=\"none\"", "model=\"Oqus 7\""));
  EXPECT_EQ(ReadCalibration(path).Names(), (std::vector<std::string>{"cam10"}));
  WriteText(path, kGoodQca);
  const Camera& a = rig.cameras[1];
  EXPECT_EQ(a.width, 1920);
  EXPECT_EQ(a.height, 1080);
  EXPECT_EQ(a.fx, 1500.0);
  EXPECT_EQ(a.fy, 1501.0);
  EXPECT_EQ(a.cx, 960.0);
  EXPECT_EQ(a.cy, 540.0);
  EXPECT_EQ(a.distortion, (std::array<double, 5>{-0.05, 0.1, 0.001, -0.002, 0.01}));
  EXPECT_TRUE(
      a.cam_from_world.linear().isApprox(Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix()));
  EXPECT_NEAR((a.CentreInWorld() - Eigen::Vector3d(1.0, -2.0, 1.5)).norm(), 0.0, 1e-15);
  const Camera& b = rig.cameras[0];
  EXPECT_EQ(b.width, 1856);
  EXPECT_EQ(b.height, 1048);
  EXPECT_EQ(b.cx, 960.0 - 64);
  EXPECT_EQ(b.cy, 540.0 - 32);
  // M = Rx(90 deg): the QTM camera looks along its -Z, which is world -(row 3 of M) = -Y.
  EXPECT_NEAR((b.ViewDirectionInWorld() - Eigen::Vector3d(0, -1, 0)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((b.CentreInWorld() - Eigen::Vector3d(0, 0, 1)).norm(), 0.0, 1e-15);
}

TEST(ReadCalibration, BadQualisysFilesNameFileLineCameraAndKey) {
  const std::filesystem::path path = testing::MakeTempDir() / "calib.qca.txt";
  auto error_of = [&](const std::string& text) {
    WriteText(path, text);
    return ReadError(path);
  };
  const std::string prefix = path.string() + ":";
  EXPECT_THAT(error_of(Replace(kGoodQca, "focalLengthU=\"96000\"", "focalLengthU=\"abc\"")),
              HasSubstr(prefix + "8: camera 'cam10': key '<intrinsic> focalLengthU': 'abc' is not "
                                 "a finite number"));
  EXPECT_THAT(error_of(Replace(kGoodQca, " x=\"1000\"", "")),
              HasSubstr(prefix + "7: camera 'cam10': key '<transform> x': attribute missing"));
  EXPECT_THAT(error_of(Replace(kGoodQca, "r22=\"1\"", "r22=\"nan\"")),
              HasSubstr("camera 'cam10': key '<transform> r22': 'nan' is not a finite number"));
  EXPECT_THAT(error_of(Replace(kGoodQca, "r22=\"1\"", "r22=\"2\"")),
              HasSubstr("camera 'cam10': key '<transform>': not a rotation matrix"));
  EXPECT_THAT(error_of(Replace(kGoodQca, "serial=\"cam10\" viewrotation=\"0\"",
                               "serial=\"cam10\" viewrotation=\"90\"")),
              HasSubstr(prefix + "5: camera 'cam10': key 'viewrotation': '90' is not supported"));
  EXPECT_THAT(error_of(Replace(kGoodQca, "serial=\"cam10\"", "serial=\"cam9\"")),
              HasSubstr("rig has two cameras named 'cam9'"));
  EXPECT_THAT(
      error_of(Replace(kGoodQca, "<fov_video bottom=\"1079\" left=\"0\" right=\"1919\" top=\"0\"/>",
                       "")),
      HasSubstr(prefix + "5: camera 'cam10': key '<fov_video>': element missing"));
  EXPECT_THAT(error_of(Replace(kGoodQca, "right=\"1919\" top=\"0\"", "right=\"-5\" top=\"0\"")),
              HasSubstr("camera 'cam10': key '<fov_video>': image size -4"));
  EXPECT_THAT(error_of(Replace(kGoodQca, "skew=\"0\" tangentalDistortion1=\"0.001\"",
                               "skew=\"50\" tangentalDistortion1=\"0.001\"")),
              HasSubstr("camera 'cam10': key '<intrinsic>': skew"));
  EXPECT_THAT(error_of(Replace(kGoodQca, "serial=\"cam10\"", "")),
              HasSubstr(prefix + "5: <camera> has no serial attribute"));
  EXPECT_THAT(error_of(Replace(kGoodQca, "<calibration source", "<calib source")),
              HasSubstr(prefix + "2: not a Qualisys calibration: the root element is <calib>"));
  EXPECT_THAT(error_of(Replace(kGoodQca, "source=\"x\"", "source=x")),
              HasSubstr(prefix + "2: attribute 'source' of <calibration> has an unquoted value"));
  EXPECT_THAT(error_of(kGoodQca.substr(0, kGoodQca.find("</camera>"))),
              HasSubstr("unterminated <camera> element"));
  EXPECT_THAT(error_of(kGoodQca.substr(0, kGoodQca.find("centerPointV"))),
              HasSubstr("unterminated <intrinsic> tag"));
}

// ---------------------------------------------------------------------------------------------
// Garbage and truncations: errors, never crashes or other exceptions.

void ExpectReadsOrThrowsError(const std::filesystem::path& path, const std::string& text,
                              const char* what) {
  WriteText(path, text);
  try {
    ReadCalibration(path);
  } catch (const Error&) {
  } catch (const std::exception& error) {
    ADD_FAILURE() << what << " " << path << ": unexpected exception " << error.what();
  }
}

std::vector<std::pair<std::filesystem::path, std::string>> SampleFiles(
    const std::filesystem::path& dir) {
  RandomStream random(12);
  const Rig rig = RandomRig(&random, 3);
  std::vector<std::pair<std::filesystem::path, std::string>> files;
  for (const char* name : {"s.yml", "s.json", "s.toml"}) {
    WriteCalibration(dir / name, rig);
    files.emplace_back(dir / name, ReadFileToString(dir / name));
  }
  WriteCalibration(dir / "em", rig);
  files.emplace_back(dir / "em" / "intri.yml", ReadFileToString(dir / "em" / "intri.yml"));
  files.emplace_back(dir / "em" / "extri.yml", ReadFileToString(dir / "em" / "extri.yml"));
  files.emplace_back(dir / "s.qca.txt", kGoodQca);
  files.emplace_back(dir / "g.toml", kGoodToml);
  files.emplace_back(dir / "g.yml", OpenCvYaml());
  return files;
}

TEST(ReadCalibration, GarbageNeverCrashes) {
  const std::filesystem::path dir = testing::MakeTempDir();
  const auto files = SampleFiles(dir);
  RandomStream random(31);
  for (const auto& [path, text] : files) {
    for (int trial = 0; trial < 80; ++trial) {
      std::string bytes(random.Index(600), '\0');
      for (char& c : bytes) c = static_cast<char>(random.Index(256));
      if (trial % 3 == 1) bytes = "%YAML:1.0\n" + bytes;
      ExpectReadsOrThrowsError(path, bytes, "random bytes");
      std::string mutated = text;
      for (int k = 0; k < 3; ++k) {
        mutated[random.Index(mutated.size())] = trial % 2 ? static_cast<char>(random.Index(256))
                                                          : "[]{}:,\"'\n -#<>=/"[random.Index(16)];
      }
      ExpectReadsOrThrowsError(path, mutated, "mutated");
    }
    WriteText(path, text);  // restore (EasyMocap needs both files)
  }
}

TEST(ReadCalibration, TruncatedFilesFailCleanly) {
  const std::filesystem::path dir = testing::MakeTempDir();
  for (const auto& [path, text] : SampleFiles(dir)) {
    int failures = 0, cuts = 0;
    for (std::size_t n = 0; n < text.size(); n += 11, ++cuts) {
      WriteText(path, text.substr(0, n));
      try {
        ReadCalibration(path);
      } catch (const ParseError&) {
        ++failures;
      }
    }
    WriteText(path, text);
    // Only cuts at camera boundaries (TOML tables, ...) can leave a valid, smaller rig.
    EXPECT_GT(failures, cuts * 8 / 10) << path;
  }
}

TEST(ReadCalibration, TruncatedRealFilesFailCleanly) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::filesystem::path dir = testing::MakeTempDir();
  for (const auto& [source, name] :
       {std::pair{kToml, "cut.toml"}, std::pair{kQca, "cut.qca.txt"}}) {
    const std::string text = ReadFileToString(testing::SharedDataFile(source));
    int failures = 0, cuts = 0;
    for (std::size_t n = 0; n < text.size(); n += 9, ++cuts) {
      WriteText(dir / name, text.substr(0, n));
      try {
        ReadCalibration(dir / name);
      } catch (const ParseError&) {
        ++failures;
      }
    }
    EXPECT_GT(failures, cuts * 9 / 10) << source;
  }
}

}  // namespace
}  // namespace markerless
