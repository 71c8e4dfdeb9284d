#include "markerless/io/asf_amc.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/kinematics.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/random.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

using ::testing::HasSubstr;

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kCmuMetresPerUnit = 0.0254 / 0.45;

std::string ReadShared(const std::string& name) {
  return ReadFileToString(testing::SharedDataFile("cmu_asf_amc/" + name));
}

std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}

std::string JoinLines(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& line : lines) text += line + "\n";
  return text;
}

std::string Trim(const std::string& line) {
  const std::size_t first = line.find_first_not_of(" \t");
  if (first == std::string::npos) return "";
  return line.substr(first, line.find_last_not_of(" \t\r") + 1 - first);
}

// 1-based number of the first line (at or after `from`) whose trimmed text equals `content`.
int FindLine(const std::vector<std::string>& lines, const std::string& content, int from = 1) {
  for (int i = from - 1; i < static_cast<int>(lines.size()); ++i)
    if (Trim(lines[i]) == content) return i + 1;
  ADD_FAILURE() << "no line '" << content << "'";
  return 0;
}

// Max distance between the points of two skeletons whose joints are matched by name.
double MaxPointDistance(const Skeleton& a, const Eigen::VectorXd& frame_a, const Skeleton& b,
                        const Eigen::VectorXd& frame_b) {
  JointTransforms ta, tb;
  ComputeJointTransforms(a, frame_a, &ta);
  ComputeJointTransforms(b, frame_b, &tb);
  double max_distance = 0.0;
  for (int j = 0; j < a.NumJoints(); ++j) {
    const std::string name = j == 0 ? "root" : a.joint(j).name;
    const int k = b.JointIndex(name);
    max_distance = std::max(max_distance, (ta[j].translation() - tb[k].translation()).norm());
    // EndSitePosition is the joint origin where there is no end site.
    max_distance =
        std::max(max_distance, (EndSitePosition(a, ta, j) - EndSitePosition(b, tb, k)).norm());
  }
  return max_distance;
}

// Equal limits (infinite bounds exactly, finite ones to 1e-12).
void ExpectSameLimits(const ChannelLimits& a, const ChannelLimits& b, const std::string& name) {
  for (const auto& [x, y] : {std::pair{a.lower, b.lower}, std::pair{a.upper, b.upper}}) {
    if (std::isinf(x) || std::isinf(y)) {
      EXPECT_EQ(x, y) << name;
    } else {
      EXPECT_NEAR(x, y, 1e-12) << name;
    }
  }
}

// Calls f, expects a ParseError whose message contains every one of `parts`.
template <typename F>
void ExpectParseError(F f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no ParseError; expected one containing '" << parts[0] << "'";
  } catch (const ParseError& error) {
    for (const std::string& part : parts) EXPECT_THAT(error.what(), HasSubstr(part));
  }
}

struct CmuCase {
  const char* asf;
  const char* amc;
  int frames;
};
const CmuCase kCmuCases[] = {
    {"07-walk.asf", "07_05-walk.amc", 517},
    {"16.asf", "16_24.amc", 297},
    {"16.asf", "16_25.amc", 284},
};

TEST(AsfAmc, ReadsEveryCmuFile) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  for (const CmuCase& c : kCmuCases) {
    SCOPED_TRACE(c.amc);
    const AsfData asf = ReadAsf(testing::SharedDataFile(std::string("cmu_asf_amc/") + c.asf));
    const Skeleton& skeleton = asf.skeleton;
    EXPECT_EQ(asf.name, "VICON");
    EXPECT_DOUBLE_EQ(asf.units.length_scale, 0.45);
    EXPECT_TRUE(asf.units.degrees);
    ASSERT_EQ(skeleton.NumJoints(), 31);
    EXPECT_EQ(skeleton.NumChannels(), 62);
    EXPECT_EQ(skeleton.joint(0).name, "root");
    EXPECT_EQ(skeleton.joint(0).channels,
              (std::vector<DofType>{DofType::kTx, DofType::kTy, DofType::kTz, DofType::kRx,
                                    DofType::kRy, DofType::kRz}));
    EXPECT_EQ(skeleton.joint(0).rotation_order, EulerOrder::ZYX());
    // :bonedata order is already parents-first, so it is kept.
    EXPECT_EQ(skeleton.joint(1).name, "lhipjoint");
    EXPECT_EQ(skeleton.joint(2).name, "lfemur");
    EXPECT_EQ(skeleton.joint(30).name, "rthumb");
    EXPECT_TRUE(skeleton.joint(skeleton.JointIndex("lhipjoint")).channels.empty());
    const Joint& ltibia = skeleton.joint(skeleton.JointIndex("ltibia"));
    ASSERT_EQ(ltibia.channels, std::vector<DofType>{DofType::kRx});
    EXPECT_NEAR(ltibia.limits[0].lower, -10 * kDeg, 1e-12);
    EXPECT_NEAR(ltibia.limits[0].upper, 170 * kDeg, 1e-12);
    EXPECT_TRUE(skeleton.joint(skeleton.JointIndex("ltoes")).end_site.has_value());
    EXPECT_FALSE(ltibia.end_site.has_value());
    std::string why;
    EXPECT_TRUE(IsAsfCompatible(skeleton, &why)) << why;

    const Motion motion =
        ReadAmc(testing::SharedDataFile(std::string("cmu_asf_amc/") + c.amc), asf);
    EXPECT_EQ(motion.NumFrames(), c.frames);
    EXPECT_EQ(motion.frames.cols(), 62);
    EXPECT_DOUBLE_EQ(motion.frame_time, 1.0 / 120.0);
    EXPECT_TRUE(motion.frames.allFinite());
  }
  // Bone lengths of subject 07, converted: ltibia 7.40507 units is the offset of lfoot.
  const AsfData asf07 = ReadAsf(testing::SharedDataFile("cmu_asf_amc/07-walk.asf"));
  const Skeleton& s = asf07.skeleton;
  EXPECT_NEAR(s.joint(s.JointIndex("lfoot")).offset_in_parent.norm(), 7.40507 * kCmuMetresPerUnit,
              1e-9);
  EXPECT_NEAR(s.joint(s.JointIndex("ltibia")).offset_in_parent.norm(), 6.92462 * kCmuMetresPerUnit,
              1e-9);
  // ltoes: direction ~(0,0,1), length 1.00661, in its own frame.
  EXPECT_NEAR(s.joint(s.JointIndex("ltoes")).end_site->norm(), 1.00661 * kCmuMetresPerUnit, 1e-9);
  // First frame values, converted to metres and radians.
  const Motion motion = ReadAmc(testing::SharedDataFile("cmu_asf_amc/07_05-walk.amc"), asf07);
  EXPECT_NEAR(motion.frames(0, 0), 7.46593 * kCmuMetresPerUnit, 1e-12);
  EXPECT_NEAR(motion.frames(0, 5), -3.66776 * kDeg, 1e-12);
  const int lfemur_rx = *s.FindChannel(s.JointIndex("lfemur"), DofType::kRx);
  EXPECT_NEAR(motion.frames(0, lfemur_rx), -40.6897 * kDeg, 1e-12);
  const int lfoot_rz = *s.FindChannel(s.JointIndex("lfoot"), DofType::kRz);
  EXPECT_NEAR(motion.frames(0, lfoot_rz), 8.34667 * kDeg, 1e-12);
}

TEST(AsfAmc, RestPoseOfCmuSkeletonIsUpright) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const AsfData asf = ReadAsf(testing::SharedDataFile("cmu_asf_amc/07-walk.asf"));
  const Skeleton& s = asf.skeleton;
  const std::vector<Eigen::Vector3d> p = ComputeJointPositions(s, s.RestFrame());
  // At rest every bone points along its ASF direction: ltibia runs from the knee along
  // (0.34202, -0.939693, 0), the foot forward (+Z), the head above the root.
  const Eigen::Vector3d shin = p[s.JointIndex("lfoot")] - p[s.JointIndex("ltibia")];
  EXPECT_NEAR((shin.normalized() - Eigen::Vector3d(0.34202, -0.939693, 0)).norm(), 0, 1e-5);
  EXPECT_GT(p[s.JointIndex("head")].y(), p[0].y() + 0.4);
  EXPECT_GT(p[s.JointIndex("lfemur")].x(), 0.0);  // left is +X
  EXPECT_LT(p[s.JointIndex("rfemur")].x(), 0.0);
  JointTransforms t;
  ComputeJointTransforms(s, s.RestFrame(), &t);
  const Eigen::Vector3d toe_tip = EndSitePosition(s, t, s.JointIndex("ltoes"));
  EXPECT_GT(toe_tip.z() - p[s.JointIndex("lfoot")].z(), 0.05);
}

// The walks must look like walks (catches gross convention errors; the reference test below
// pins the exact formulas).
TEST(AsfAmc, CmuWalksArePlausible) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  for (const CmuCase& c : kCmuCases) {
    SCOPED_TRACE(c.amc);
    const AsfData asf = ReadAsf(testing::SharedDataFile(std::string("cmu_asf_amc/") + c.asf));
    const Skeleton& s = asf.skeleton;
    const Motion motion =
        ReadAmc(testing::SharedDataFile(std::string("cmu_asf_amc/") + c.amc), asf);
    ASSERT_EQ(motion.NumFrames(), c.frames);

    std::vector<JointTransforms> poses(motion.NumFrames());
    for (int f = 0; f < motion.NumFrames(); ++f)
      ComputeJointTransforms(s, motion.Frame(f), &poses[f]);
    auto at = [&](int f, const std::string& name) {
      return poses[f][s.JointIndex(name)].translation();
    };

    // The root travels ~4 m horizontally (07_05: ~0.97 m/s for 4.3 s; 16_2x: ~1.6 m/s for
    // 2.4 s) in a straight line at a roughly constant height; 07_05 along one axis.
    const Eigen::Vector3d travel = at(motion.NumFrames() - 1, "root") - at(0, "root");
    const Eigen::Vector2d horizontal(travel.x(), travel.z());
    EXPECT_GT(horizontal.norm(), 3.0);
    EXPECT_LT(horizontal.norm(), 5.0);
    if (std::string(c.amc) == "07_05-walk.amc") {
      EXPECT_GT(horizontal.cwiseAbs().maxCoeff(), 0.95 * horizontal.norm());
    }
    double path = 0.0;
    for (int f = 12; f < motion.NumFrames(); f += 12) {
      const Eigen::Vector3d step = at(f, "root") - at(f - 12, "root");
      path += Eigen::Vector2d(step.x(), step.z()).norm();
    }
    EXPECT_GT(horizontal.norm(), 0.95 * path);
    EXPECT_LT(std::abs(travel.y()), 0.15);
    const Eigen::Vector3d forward = Eigen::Vector3d(travel.x(), 0, travel.z()).normalized();

    int bent_frames = 0;
    double min_ankle[2] = {1e9, 1e9};
    double min_toe[2] = {1e9, 1e9};
    for (int f = 0; f < motion.NumFrames(); ++f) {
      // Bone lengths stay constant: every joint stays at its offset from its parent.
      for (int j = 1; j < s.NumJoints(); ++j) {
        const double distance =
            (poses[f][j].translation() - poses[f][s.joint(j).parent].translation()).norm();
        ASSERT_NEAR(distance, s.joint(j).offset_in_parent.norm(), 1e-9) << s.joint(j).name;
      }
      // The head stays well above the pelvis.
      EXPECT_GT(at(f, "head").y(), at(f, "root").y() + 0.4) << "frame " << f;
      for (int side = 0; side < 2; ++side) {
        const std::string p = side == 0 ? "l" : "r";
        const Eigen::Vector3d hip = at(f, p + "femur");
        const Eigen::Vector3d knee = at(f, p + "tibia");
        const Eigen::Vector3d ankle = at(f, p + "foot");
        const double bend = std::acos(
            std::clamp((knee - hip).normalized().dot((ankle - knee).normalized()), -1.0, 1.0));
        if (bend > 20 * kDeg) {
          // The knee lies in front of the hip-ankle line: knees never bend backwards.
          const Eigen::Vector3d axis = (ankle - hip).normalized();
          const Eigen::Vector3d away = (knee - hip) - axis * axis.dot(knee - hip);
          EXPECT_GT(away.dot(forward), 0.03) << p << " knee, frame " << f;
          ++bent_frames;
        }
        min_ankle[side] = std::min(min_ankle[side], ankle.y());
        const int toes = s.JointIndex(p + "toes");
        min_toe[side] = std::min(min_toe[side], EndSitePosition(s, poses[f], toes).y());
      }
    }
    EXPECT_GT(bent_frames, motion.NumFrames() * 8 / 10);  // both knees bend in every stride
    // Both feet come down to the same floor. (In 07_05 the right toe tip goes ~7 cm lower than
    // the left one under every reading of the conventions, a property of that capture, so the
    // toes are compared for subject 16 only.)
    EXPECT_NEAR(min_ankle[0], min_ankle[1], 0.02);
    if (std::string(c.asf) == "16.asf") {
      EXPECT_NEAR(min_toe[0], min_toe[1], 0.02);
    }
    EXPECT_GT(std::min(min_ankle[0], min_ankle[1]), 0.0);
    EXPECT_LT(std::max(min_ankle[0], min_ankle[1]), 0.12);
  }
}

// An independent evaluation of the Acclaim formulas as the CMU/USC mocap player reads them
// (Lin, Safonova, Bhat, Barbic: skeleton.cpp, displaySkeleton.cpp):
//   C_b = Rz(az) Ry(ay) Rx(ax)                     from "axis ax ay az XYZ"
//   W_b = W_parent * C_parent^-1 * C_b * Rz(rz) Ry(ry) Rx(rx)   (AMC values, missing ones 0)
//   W_root = Rz(rz) Ry(ry) Rx(rx), start_root = (tx, ty, tz)
//   start_b = end_parent,  end_b = start_b + W_b * C_b^-1 * unit(direction_b) * length_b
// computed straight from the file text, compared with Skeleton + ComputeJointTransforms.
TEST(AsfAmc, MatchesReferenceAcclaimFormulas) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  struct RefBone {
    Eigen::Vector3d direction = Eigen::Vector3d::Zero();
    double length = 0.0;
    Eigen::Vector3d axis = Eigen::Vector3d::Zero();  // degrees
    std::vector<std::string> dofs;
    std::vector<std::string> children;
  };
  auto rx = [](double deg) { return Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitX()); };
  auto ry = [](double deg) { return Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitY()); };
  auto rz = [](double deg) { return Eigen::AngleAxisd(deg * kDeg, Eigen::Vector3d::UnitZ()); };
  for (const CmuCase& c : kCmuCases) {
    SCOPED_TRACE(c.amc);
    std::map<std::string, RefBone> bones;
    bones["root"];
    {
      std::istringstream in(ReadShared(c.asf));
      std::string line, current;
      bool hierarchy = false;
      while (std::getline(in, line)) {
        std::istringstream words(line);
        std::string key;
        if (!(words >> key)) continue;
        if (key == ":hierarchy") hierarchy = true;
        if (hierarchy) {
          if (key == ":hierarchy" || key == "begin" || key == "end") continue;
          for (std::string child; words >> child;) bones[key].children.push_back(child);
        } else if (key == "name") {
          words >> current;
        } else if (key == "direction") {
          words >> bones[current].direction.x() >> bones[current].direction.y() >>
              bones[current].direction.z();
        } else if (key == "length") {
          words >> bones[current].length;
        } else if (key == "axis" && !current.empty()) {
          words >> bones[current].axis.x() >> bones[current].axis.y() >> bones[current].axis.z();
        } else if (key == "dof") {
          for (std::string dof; words >> dof;) bones[current].dofs.push_back(dof);
        }
      }
    }
    bones["root"].dofs = {"tx", "ty", "tz", "rx", "ry", "rz"};
    // AMC frames: frame -> bone -> values.
    std::vector<std::map<std::string, std::vector<double>>> frames;
    {
      std::istringstream in(ReadShared(c.amc));
      std::string line;
      while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#' || line[0] == ':') continue;
        std::istringstream words(line);
        std::string name;
        words >> name;
        if (std::isdigit(static_cast<unsigned char>(name[0]))) {
          frames.emplace_back();
          continue;
        }
        for (double v; words >> v;) frames.back()[name].push_back(v);
      }
    }
    ASSERT_EQ(static_cast<int>(frames.size()), c.frames);

    const AsfData asf = ReadAsf(testing::SharedDataFile(std::string("cmu_asf_amc/") + c.asf));
    const Motion motion =
        ReadAmc(testing::SharedDataFile(std::string("cmu_asf_amc/") + c.amc), asf);
    const Skeleton& s = asf.skeleton;
    double max_error = 0.0;
    for (int f = 0; f < c.frames; f += 7) {
      JointTransforms transforms;
      ComputeJointTransforms(s, motion.Frame(f), &transforms);
      // Depth-first from the root with the reference formulas.
      std::function<void(const std::string&, const Eigen::Matrix3d&, const Eigen::Matrix3d&,
                         const Eigen::Vector3d&)>
          visit = [&](const std::string& name, const Eigen::Matrix3d& world_parent,
                      const Eigen::Matrix3d& c_parent, const Eigen::Vector3d& start) {
            const RefBone& bone = bones.at(name);
            const Eigen::Matrix3d c_bone =
                (rz(bone.axis.z()) * ry(bone.axis.y()) * rx(bone.axis.x())).toRotationMatrix();
            double r[3] = {0, 0, 0};
            Eigen::Vector3d t = Eigen::Vector3d::Zero();
            const std::vector<double>& values = frames[f][name];
            for (std::size_t k = 0; k < bone.dofs.size(); ++k) {
              const std::string& dof = bone.dofs[k];
              (dof[0] == 'r' ? r[dof[1] - 'x'] : t[dof[1] - 'x']) = values.at(k);
            }
            const Eigen::Matrix3d motion_rotation =
                (rz(r[2]) * ry(r[1]) * rx(r[0])).toRotationMatrix();
            const Eigen::Matrix3d world =
                world_parent * c_parent.transpose() * c_bone * motion_rotation;
            const Eigen::Vector3d origin =
                name == "root" ? Eigen::Vector3d(t * kCmuMetresPerUnit) : start;
            const double norm = bone.direction.norm();
            const Eigen::Vector3d end = origin + (norm > 0 ? 1.0 / norm : 0.0) * bone.length *
                                                     kCmuMetresPerUnit *
                                                     (world * c_bone.transpose() * bone.direction);
            const int j = s.JointIndex(name);
            max_error = std::max(max_error, (transforms[j].translation() - origin).norm());
            if (s.joint(j).end_site)
              max_error = std::max(max_error, (EndSitePosition(s, transforms, j) - end).norm());
            for (const std::string& child : bone.children) visit(child, world, c_bone, end);
          };
      visit("root", Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity(),
            Eigen::Vector3d::Zero());
    }
    EXPECT_LT(max_error, 1e-9);
  }
}

// Round trips of the CMU skeleton and walk through streams and files, in CMU units and in
// (1 unit = 1 inch, radians).
TEST(AsfAmc, CmuRoundTripThroughStreamsAndFiles) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const AsfData asf = ReadAsf(testing::SharedDataFile("cmu_asf_amc/07-walk.asf"));
  const Motion motion = ReadAmc(testing::SharedDataFile("cmu_asf_amc/07_05-walk.amc"), asf);
  const Skeleton& s = asf.skeleton;
  const std::filesystem::path dir = testing::MakeTempDir();
  for (const AsfUnits units : {AsfUnits{}, AsfUnits{1.0, false}}) {
    for (const bool through_files : {false, true}) {
      SCOPED_TRACE(::testing::Message()
                   << "scale " << units.length_scale << " files " << through_files);
      AsfData back;
      Motion motion_back;
      if (through_files) {
        WriteAsf(dir / "walk.asf", s, units);
        WriteAmc(dir / "walk.amc", s, motion, units);
        back = ReadAsf(dir / "walk.asf");
        motion_back = ReadAmc(dir / "walk.amc", back);
      } else {
        std::ostringstream asf_out, amc_out;
        WriteAsf(asf_out, s, units);
        WriteAmc(amc_out, s, motion, units);
        back = ParseAsf(asf_out.str(), "walk.asf");
        EXPECT_THAT(amc_out.str(), HasSubstr(units.degrees ? ":DEGREES" : ":RADIANS"));
        motion_back = ParseAmc(amc_out.str(), "walk.amc", back);
      }
      EXPECT_DOUBLE_EQ(back.units.length_scale, units.length_scale);
      EXPECT_EQ(back.units.degrees, units.degrees);
      const Skeleton& b = back.skeleton;
      ASSERT_EQ(b.NumJoints(), s.NumJoints());
      for (int j = 0; j < s.NumJoints(); ++j) {
        EXPECT_EQ(b.joint(j).name, s.joint(j).name);
        EXPECT_EQ(b.joint(j).parent, s.joint(j).parent);
        EXPECT_EQ(b.joint(j).channels, s.joint(j).channels);
        EXPECT_EQ(b.joint(j).rotation_order, s.joint(j).rotation_order);
        EXPECT_EQ(b.joint(j).end_site.has_value(), s.joint(j).end_site.has_value());
        ASSERT_EQ(b.joint(j).limits.size(), s.joint(j).limits.size());
        for (std::size_t c = 0; c < s.joint(j).limits.size(); ++c)
          ExpectSameLimits(b.joint(j).limits[c], s.joint(j).limits[c], s.joint(j).name);
      }
      EXPECT_LT(MaxPointDistance(s, s.RestFrame(), b, b.RestFrame()), 1e-7);
      ASSERT_EQ(motion_back.NumFrames(), motion.NumFrames());
      double max_distance = 0.0;
      for (int f = 0; f < motion.NumFrames(); ++f) {
        // The original frame on the re-read skeleton (same channel layout) and the re-read frame.
        max_distance =
            std::max(max_distance, MaxPointDistance(s, motion.Frame(f), b, motion.Frame(f)));
        max_distance =
            std::max(max_distance, MaxPointDistance(s, motion.Frame(f), b, motion_back.Frame(f)));
      }
      EXPECT_LT(max_distance, 1e-7);
      EXPECT_LT((motion_back.frames - motion.frames).cwiseAbs().maxCoeff(), 1e-9);
    }
  }
}

// A skeleton exercising what ASF can hold: a rotated root with an offset, rotation orders other
// than ZYX with channels stored in another order, 1- and 2-dof joints, translation dofs on a
// bone, translation limits, unbounded limits, a leaf without end site.
Skeleton MakeVariedSkeleton() {
  using D = DofType;
  Skeleton s;
  Joint root;
  root.name = "root";
  root.offset_in_parent = {0.1, 0.9, -0.2};
  root.parent_from_joint_rest = RotationFromEuler({0.3, -0.2, 0.5}, EulerOrder::XYZ());
  root.channels = {D::kTx, D::kTy, D::kTz, D::kRz, D::kRx, D::kRy};
  root.rotation_order = *EulerOrder::FromString("ZXY");
  s.AddJoint(root);
  auto add = [&](const char* name, int parent, Eigen::Vector3d offset, Eigen::Matrix3d rest,
                 std::vector<DofType> channels, EulerOrder order,
                 std::vector<ChannelLimits> limits = {}) {
    Joint joint;
    joint.name = name;
    joint.parent = parent;
    joint.offset_in_parent = offset;
    joint.parent_from_joint_rest = rest;
    joint.channels = std::move(channels);
    joint.rotation_order = order;
    joint.limits = std::move(limits);
    return s.AddJoint(joint);
  };
  const Eigen::Matrix3d r1 = RotationFromEuler({0.4, 0.1, -0.7}, EulerOrder::ZYX());
  const Eigen::Matrix3d r2 = RotationFromEuler({-1.2, 0.6, 0.2}, *EulerOrder::FromString("YZX"));
  const int a = add("spine", 0, Eigen::Vector3d::Zero(), r1, {D::kRx, D::kRy, D::kRz},
                    EulerOrder::XYZ(), {{-1.0, 1.0}, {-0.5, 2.0}, {}});
  const int b = add("neck", a, {0.0, 0.3, 0.05}, r2, {D::kRy, D::kRx},
                    *EulerOrder::FromString("YXZ"), {{-0.3, 0.3}, {-1.5, 0.2}});
  const int slide =
      add("slide", b, {0.02, 0.1, 0.0}, Eigen::Matrix3d::Identity(), {D::kTy, D::kRz, D::kTx},
          EulerOrder::ZYX(), {{-0.05, 0.1}, {-0.2, 0.2}, {}});
  s.mutable_joint(slide).end_site = Eigen::Vector3d(0.0, 0.12, 0.01);
  const int arm = add("arm", a, {0.0, 0.3, 0.05}, r2 * r1, {D::kRz}, *EulerOrder::FromString("XZY"),
                      {{-2.0, 0.1}});
  s.mutable_joint(arm).end_site = Eigen::Vector3d(0.25, -0.01, 0.0);
  add("leaf", 0, Eigen::Vector3d::Zero(), r1.transpose(), {}, EulerOrder::ZYX());
  return s;
}

Eigen::VectorXd RandomFrame(const Skeleton& s, RandomStream* random) {
  Eigen::VectorXd frame(s.NumChannels());
  for (int j = 0; j < s.NumJoints(); ++j) {
    const Joint& joint = s.joint(j);
    for (std::size_t c = 0; c < joint.channels.size(); ++c) {
      const double lower = std::max(joint.limits[c].lower, -3.0);
      const double upper = std::min(joint.limits[c].upper, 3.0);
      frame[s.ChannelOffset(j) + static_cast<int>(c)] = random->Uniform(lower, upper);
    }
  }
  return frame;
}

// ASF + AMC round trip of `s` with random frames; joints matched by name, frames through the
// re-read skeleton's (possibly permuted) channel layout.
void CheckRoundTrip(const Skeleton& s, const AsfUnits& units, std::uint64_t seed) {
  std::string why;
  ASSERT_TRUE(IsAsfCompatible(s, &why)) << why;
  RandomStream random(seed);
  Motion motion;
  motion.frames.resize(40, s.NumChannels());
  for (int f = 0; f < 40; ++f) motion.frames.row(f) = RandomFrame(s, &random).transpose();
  std::ostringstream asf_out, amc_out;
  WriteAsf(asf_out, s, units);
  WriteAmc(amc_out, s, motion, units);
  const AsfData back = ParseAsf(asf_out.str(), "varied.asf");
  const Motion motion_back = ParseAmc(amc_out.str(), "varied.amc", back);
  const Skeleton& b = back.skeleton;
  ASSERT_EQ(b.NumJoints(), s.NumJoints());
  ASSERT_EQ(motion_back.NumFrames(), 40);
  EXPECT_LT(MaxPointDistance(s, s.RestFrame(), b, b.RestFrame()), 1e-7);
  double max_distance = 0.0;
  for (int f = 0; f < 40; ++f)
    max_distance =
        std::max(max_distance, MaxPointDistance(s, motion.Frame(f), b, motion_back.Frame(f)));
  EXPECT_LT(max_distance, 1e-7);
  // Limits and rotation orders (restricted to the channels) survive, channel by channel.
  for (int j = 1; j < s.NumJoints(); ++j) {
    const Joint& sj = s.joint(j);
    const Joint& bj = b.joint(b.JointIndex(sj.name));
    ASSERT_EQ(bj.channels.size(), sj.channels.size());
    for (std::size_t c = 0; c < sj.channels.size(); ++c) {
      const auto it = std::find(bj.channels.begin(), bj.channels.end(), sj.channels[c]);
      ASSERT_NE(it, bj.channels.end());
      ExpectSameLimits(bj.limits[it - bj.channels.begin()], sj.limits[c], sj.name);
    }
    auto restricted = [](const Joint& joint) {
      std::vector<Axis> axes;
      for (Axis axis : joint.rotation_order.axes)
        for (DofType type : joint.channels)
          if (IsRotation(type) && DofAxis(type) == axis) axes.push_back(axis);
      return axes;
    };
    EXPECT_EQ(restricted(bj), restricted(sj)) << sj.name;
  }
}

TEST(AsfAmc, VariedSkeletonRoundTrips) {
  const Skeleton s = MakeVariedSkeleton();
  CheckRoundTrip(s, AsfUnits{}, 1);
  CheckRoundTrip(s, AsfUnits{1.0, false}, 2);
  CheckRoundTrip(s, AsfUnits{100.0, true}, 3);
  // Through files as well.
  const std::filesystem::path dir = testing::MakeTempDir();
  WriteAsf(dir / "varied.asf", s);
  const AsfData back = ReadAsf(dir / "varied.asf");
  EXPECT_LT(MaxPointDistance(s, s.RestFrame(), back.skeleton, back.skeleton.RestFrame()), 1e-7);
  // Channels stored in another order come back in the written dof order.
  const Joint& root = back.skeleton.joint(0);
  EXPECT_EQ(root.channels, (std::vector<DofType>{DofType::kTx, DofType::kTy, DofType::kTz,
                                                 DofType::kRy, DofType::kRx, DofType::kRz}));
  EXPECT_EQ(root.rotation_order.ToString(), "ZXY");
  EXPECT_EQ(back.skeleton.joint(back.skeleton.JointIndex("slide")).channels,
            (std::vector<DofType>{DofType::kTy, DofType::kTx, DofType::kRz}));
}

TEST(AsfAmc, SampleHumanoidCompatibility) {
  // The built-in humanoid is exactly representable in ASF and round-trips.
  std::string why;
  const Skeleton humanoid = MakeSampleHumanoid();
  EXPECT_TRUE(IsAsfCompatible(humanoid, &why)) << why;
  CheckRoundTrip(humanoid, AsfUnits{}, 4);

  // Moving lowerback off the root breaks it, and the writer refuses without writing a file.
  Skeleton broken;
  for (Joint joint : humanoid.joints()) {
    if (joint.name == "lowerback") joint.offset_in_parent = Eigen::Vector3d(0, 0.02, 0);
    broken.AddJoint(joint);
  }
  EXPECT_FALSE(IsAsfCompatible(broken, &why));
  EXPECT_THAT(why, HasSubstr("lowerback"));
  std::ostringstream out;
  EXPECT_THROW(WriteAsf(out, broken), InvalidInputError);
  const std::filesystem::path path = testing::MakeTempDir() / "humanoid.asf";
  EXPECT_THROW(WriteAsf(path, broken), InvalidInputError);
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(AsfAmc, IncompatibleSkeletonsSayWhy) {
  auto expect_incompatible = [](const Skeleton& s, const std::string& part) {
    std::string why;
    EXPECT_FALSE(IsAsfCompatible(s, &why));
    EXPECT_THAT(why, HasSubstr(part));
  };
  auto base = [] {
    Skeleton s;
    Joint root;
    root.name = "root";
    s.AddJoint(root);
    Joint a;
    a.name = "a";
    a.parent = 0;
    a.channels = {DofType::kRx};
    s.AddJoint(a);
    return s;
  };
  {
    Skeleton s = base();
    Joint b, c;
    b.name = "b";
    b.parent = 1;
    b.offset_in_parent = {0, 1, 0};
    c.name = "c";
    c.parent = 1;
    c.offset_in_parent = {0, 0.5, 0};
    s.AddJoint(b);
    s.AddJoint(c);
    expect_incompatible(s, "'a' has children at different offsets");
  }
  {
    Skeleton s = base();
    Joint b;
    b.name = "b";
    b.parent = 1;
    b.offset_in_parent = {0, 1, 0};
    s.AddJoint(b);
    s.mutable_joint(1).end_site = Eigen::Vector3d(1, 0, 0);
    expect_incompatible(s, "'a' has both children and an end site");
  }
  {
    Skeleton s = base();
    Joint b;
    b.name = "b";
    b.parent = 1;
    b.channels = {DofType::kTx};
    b.parent_from_joint_rest = AxisRotation(Axis::kY, 0.5);
    s.AddJoint(b);
    expect_incompatible(s, "'b' has translation channels and a rest rotation");
  }
  for (const char* name : {"has space", "12", "end", "#x", ":a"}) {
    Skeleton s = base();
    Joint b;
    b.name = name;
    b.parent = 1;
    s.AddJoint(b);
    expect_incompatible(s, "ASF cannot hold");
  }
  {
    Skeleton s = base();
    s.mutable_joint(1).limits[0] = {0.5, -0.5};
    expect_incompatible(s, "joint 'a' channel Rx has limits [0.5, -0.5]");
  }
  std::string why;
  EXPECT_TRUE(IsAsfCompatible(base(), &why)) << why;
  // Motions must match the skeleton.
  Motion motion;
  motion.frames.resize(2, 3);
  motion.frames.setZero();
  std::ostringstream out;
  EXPECT_THROW(WriteAmc(out, base(), motion), InvalidInputError);
  motion.frames.resize(2, 1);
  motion.frames << 0.1, std::nan("");
  EXPECT_THROW(WriteAmc(out, base(), motion), InvalidInputError);
}

TEST(AsfAmc, ToleratesCommentsCrlfWhitespaceAndBoneOrder) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::string asf_text = ReadShared("07-walk.asf");
  const std::string amc_text = ReadShared("07_05-walk.amc");
  const AsfData asf = ParseAsf(asf_text, "07-walk.asf");
  const Motion motion = ParseAmc(amc_text, "07_05-walk.amc", asf);

  // CRLF, tabs, trailing comments, comment lines.
  std::string crlf;
  for (const std::string& line : SplitLines(asf_text)) {
    std::string changed = line;
    std::replace(changed.begin(), changed.end(), ' ', '\t');
    crlf += "# a comment line\r\n" + changed + "   # trailing comment\r\n";
  }
  const AsfData asf_crlf = ParseAsf(crlf, "crlf.asf");
  std::string amc_crlf;
  for (const std::string& line : SplitLines(amc_text)) amc_crlf += line + "\r\n";
  const Motion motion_crlf = ParseAmc(amc_crlf, "crlf.amc", asf_crlf);
  ASSERT_EQ(motion_crlf.NumFrames(), motion.NumFrames());
  EXPECT_EQ((motion_crlf.frames - motion.frames).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(
      MaxPointDistance(asf.skeleton, motion.Frame(100), asf_crlf.skeleton, motion_crlf.Frame(100)),
      0.0);

  // Bone blocks and hierarchy lines in reverse order: joints are still stored parents first.
  const std::vector<std::string> lines = SplitLines(asf_text);
  const int bonedata = FindLine(lines, ":bonedata");
  const int hierarchy = FindLine(lines, ":hierarchy");
  std::vector<std::vector<std::string>> blocks;
  for (int i = bonedata; i < hierarchy - 1; ++i) {
    if (Trim(lines[i]) == "begin") blocks.emplace_back();
    blocks.back().push_back(lines[i]);
  }
  ASSERT_EQ(blocks.size(), 30u);
  std::vector<std::string> shuffled(lines.begin(), lines.begin() + bonedata);
  for (auto it = blocks.rbegin(); it != blocks.rend(); ++it)
    shuffled.insert(shuffled.end(), it->begin(), it->end());
  shuffled.push_back(":hierarchy");
  shuffled.push_back("begin");
  const int end = static_cast<int>(lines.size());
  ASSERT_EQ(Trim(lines[end - 1]), "end");
  for (int k = end - 1; k >= hierarchy + 2; --k) shuffled.push_back(lines[k - 1]);
  shuffled.push_back("end");
  const AsfData asf_shuffled = ParseAsf(JoinLines(shuffled), "shuffled.asf");
  const Skeleton& sh = asf_shuffled.skeleton;
  ASSERT_EQ(sh.NumJoints(), 31);
  EXPECT_NE(sh.joint(1).name, "lhipjoint");  // the order did change
  for (int j = 1; j < sh.NumJoints(); ++j) EXPECT_LT(sh.joint(j).parent, j);
  const Motion motion_shuffled = ParseAmc(amc_text, "07_05-walk.amc", asf_shuffled);
  for (int f = 0; f < motion.NumFrames(); f += 50)
    EXPECT_LT(MaxPointDistance(asf.skeleton, motion.Frame(f), sh, motion_shuffled.Frame(f)), 1e-12);

  // :documentation text may be anything; no frame lines at all is an empty motion.
  const Motion empty = ParseAmc(":FULLY-SPECIFIED\n:DEGREES\n", "empty.amc", asf);
  EXPECT_EQ(empty.NumFrames(), 0);
  EXPECT_EQ(empty.frames.cols(), 62);
}

// Replaces line `number` (1-based) of `text`.
std::string WithLine(const std::string& text, int number, const std::string& replacement) {
  std::vector<std::string> lines = SplitLines(text);
  lines[number - 1] = replacement;
  return JoinLines(lines);
}
std::string WithoutLine(const std::string& text, int number) {
  std::vector<std::string> lines = SplitLines(text);
  lines.erase(lines.begin() + (number - 1));
  return JoinLines(lines);
}

TEST(AsfAmc, BadAsfNamesFileLineAndValue) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::string text = ReadShared("07-walk.asf");
  const std::vector<std::string> lines = SplitLines(text);
  const std::string file = "07-walk.asf";
  auto parse = [&](const std::string& t) { return [t, file] { ParseAsf(t, file); }; };
  auto at = [&](int line) { return file + ":" + std::to_string(line) + ":"; };
  const int lfemur = FindLine(lines, "name lfemur");
  const int lfemur_length = FindLine(lines, "length 6.92462", lfemur);
  const int lfemur_dof = FindLine(lines, "dof rx ry rz", lfemur);

  ExpectParseError(parse(WithLine(text, lfemur_length, "lenght 6.92462")),
                   {at(lfemur_length), "unknown keyword 'lenght'"});
  ExpectParseError(parse(WithLine(text, lfemur_length, "length 6.9x2")),
                   {at(lfemur_length), "'6.9x2' is not a number"});
  ExpectParseError(parse(WithLine(text, lfemur_length, "length nan")),
                   {at(lfemur_length), "'nan'"});
  ExpectParseError(parse(WithLine(text, lfemur_length, "length inf")),
                   {at(lfemur_length), "'inf'"});
  ExpectParseError(parse(WithLine(text, lfemur_dof, "dof rx ry rx")),
                   {at(lfemur_dof), "dof 'rx' listed twice"});
  ExpectParseError(parse(WithLine(text, lfemur_dof, "dof rx ry l")),
                   {at(lfemur_dof), "dof 'l' (bone length) is not supported"});
  ExpectParseError(parse(WithLine(text, lfemur_dof, "dof rx ry qz")),
                   {at(lfemur_dof), "unknown dof 'qz'"});
  // Two limits for three dofs: the continuation line of the third limit removed.
  ExpectParseError(parse(WithoutLine(text, lfemur_dof + 3)),
                   {at(lfemur_dof + 1), "2 limits for 3 dofs"});
  ExpectParseError(parse(WithLine(text, lfemur_dof + 1, "limits (-160.0 20.0) (1 2)")),
                   {at(lfemur_dof + 1), "4 limits for 3 dofs"});
  ExpectParseError(parse(WithLine(text, lfemur_dof + 1, "limits (-160.0 20.0")),
                   {at(lfemur_dof + 1), "expected ')'"});
  ExpectParseError(parse(WithLine(text, lfemur_dof + 1, "limits (20.0 -160.0)")),
                   {at(lfemur_dof + 1), "lower bound 20 above upper bound -160"});
  const int units = FindLine(lines, "angle deg");
  ExpectParseError(parse(WithLine(text, units, "angle grad")), {at(units), "'grad'"});
  ExpectParseError(parse(WithLine(text, units, ":bogus")), {at(units), "unknown keyword ':bogus'"});
  // Hierarchy: an undefined bone, two parents, a cycle.
  const int hip_line = FindLine(lines, "lhipjoint lfemur");
  ExpectParseError(parse(WithLine(text, hip_line, "lhipjoint lfemurr")),
                   {at(hip_line), "bone 'lfemurr' in :hierarchy is not defined in :bonedata"});
  ExpectParseError(parse(WithLine(text, hip_line, "lhipjoint lfemur ltibia")),
                   {at(FindLine(lines, "lfemur ltibia")),
                    "bone 'ltibia' has two parents, 'lhipjoint' and 'lfemur'"});
  // lfemur -> ltibia -> lfoot -> ltoes -> lfemur, cut off from the root.
  try {
    ParseAsf(WithLine(text, hip_line, "ltoes lfemur"), file);
    ADD_FAILURE() << "cycle not detected";
  } catch (const ParseError& error) {
    EXPECT_THAT(error.what(), HasSubstr("part of a cycle"));
    const int first = hip_line, last = FindLine(lines, "lfoot ltoes");
    EXPECT_GE(static_cast<int>(error.line()), first);
    EXPECT_LE(static_cast<int>(error.line()), last);
    EXPECT_THAT(error.what(), HasSubstr(at(static_cast<int>(error.line()))));
  }
  // A bone missing from :hierarchy.
  ExpectParseError(parse(WithLine(text, hip_line, "lhipjoint")), {"names no children"});
  const int rthumb_line = FindLine(lines, "rwrist rhand rthumb");
  const int rthumb_begin = FindLine(lines, "name rthumb") - 2;
  ExpectParseError(parse(WithLine(text, rthumb_line, "rwrist rhand")),
                   {at(rthumb_begin), "bone 'rthumb' is not attached to the root"});
  // No :root section (its lines then belong to :documentation).
  const int root_line = FindLine(lines, ":root");
  ExpectParseError(parse(WithoutLine(text, root_line)), {"missing :root section"});
  // A bone block without 'end' runs into :hierarchy.
  const int last_end = FindLine(lines, ":hierarchy") - 1;
  ExpectParseError(parse(WithoutLine(text, last_end)),
                   {at(last_end), "':hierarchy' inside a bone block"});
}

TEST(AsfAmc, MissingFileIsIoError) {
  EXPECT_THROW(ReadAsf(testing::MakeTempDir() / "missing.asf"), IoError);
}

TEST(AsfAmc, BadAmcNamesFileLineAndValue) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const AsfData asf = ReadAsf(testing::SharedDataFile("cmu_asf_amc/07-walk.asf"));
  const std::string text = ReadShared("07_05-walk.amc");
  const std::vector<std::string> lines = SplitLines(text);
  const std::string file = "07_05-walk.amc";
  auto parse = [&](const std::string& t) { return [t, file, &asf] { ParseAmc(t, file, asf); }; };
  auto at = [&](int line) { return "walk.amc:" + std::to_string(line) + ":"; };
  const int frame3 = FindLine(lines, "3");
  const int lfemur3 = frame3 + 26;
  ASSERT_EQ(lines[lfemur3 - 1].substr(0, 7), "lfemur ");
  ExpectParseError(parse(WithLine(text, lfemur3, "lfemurx 1 2 3")),
                   {at(lfemur3), "bone 'lfemurx' is not in the ASF skeleton"});
  ExpectParseError(parse(WithLine(text, lfemur3, "lfemur 1 2")),
                   {at(lfemur3), "bone 'lfemur' has 3 dofs in the ASF, but this line has 2"});
  ExpectParseError(parse(WithLine(text, lfemur3, "lfemur 1 2 3 4")), {at(lfemur3), "has 4"});
  ExpectParseError(parse(WithLine(text, lfemur3, "lfemur 1 nan 3")), {at(lfemur3), "'nan'"});
  ExpectParseError(parse(WithLine(text, lfemur3, "lfemur 1 -inf 3")), {at(lfemur3), "'-inf'"});
  ExpectParseError(parse(WithLine(text, lfemur3, "lfemur 1 2,5 3")), {at(lfemur3), "'2,5'"});
  ExpectParseError(parse(WithLine(text, lfemur3, "ltibia 5")),
                   {at(lfemur3 + 1), "bone 'ltibia' given twice in frame 3"});
  ExpectParseError(parse(WithLine(text, frame3, "4")),
                   {at(frame3), "frame number 4 out of sequence (expected 3)"});
  ExpectParseError(parse(WithLine(text, 3, ":QUATERNIONS")), {at(3), "':QUATERNIONS'"});
  ExpectParseError(parse(WithLine(text, frame3, ":DEGREES")), {at(frame3), "after the first"});
  ExpectParseError(parse(WithLine(text, 4, "root 1 2 3 4 5 6")), {at(4), "before the first frame"});
  // A bone missing in the middle: named at its frame's number line.
  ExpectParseError(parse(WithoutLine(text, lfemur3)),
                   {at(frame3), "frame 3 has no line for bone 'lfemur'"});
  // Truncated last frame: the file cut after its rfemur line.
  const int last_frame = FindLine(lines, "517");
  std::vector<std::string> cut(lines.begin(), lines.begin() + last_frame + 22);
  ASSERT_EQ(cut.back().substr(0, 7), "rfemur ");
  ExpectParseError(parse(JoinLines(cut)),
                   {at(last_frame), "frame 517 has no line for bone 'lfemur' (file truncated?)"});
}

// Parsers never crash: garbage, mutated and truncated files either parse or throw Error.
template <typename F>
void ExpectParsesOrThrowsError(F f, const std::string& what) {
  try {
    f();
  } catch (const Error&) {
  } catch (const std::exception& error) {
    ADD_FAILURE() << what << ": threw a non-markerless exception: " << error.what();
  }
}

TEST(AsfAmc, GarbageNeverCrashes) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::string asf_text = ReadShared("07-walk.asf");
  const std::string amc_text = ReadShared("07_05-walk.amc");
  const AsfData asf = ParseAsf(asf_text, "07-walk.asf");
  const std::string amc_head = amc_text.substr(0, 20000);  // ~20 frames
  const char* kVocabulary[] = {
      ":root",     ":bonedata", ":hierarchy", ":units", "begin",  "end", "name", "lfemur",
      "root",      "dof",       "rx",         "tz",     "limits", "(-1", "2)",   "(",
      ")",         "axis",      "XYZ",        "1e308",  "-0",     "nan", "\n",   "\n",
      "direction", "length",    "1",          "2",      "order",  "TX",  "#",    ":DEGREES"};
  int parsed = 0;
  for (int i = 0; i < 300; ++i) {
    RandomStream random(7, i);
    std::string bytes(random.Index(2000), '\0');
    for (char& c : bytes) c = static_cast<char>(random.Index(256));
    std::string tokens;
    for (int k = 0, n = static_cast<int>(random.Index(300)); k < n; ++k)
      tokens += std::string(kVocabulary[random.Index(std::size(kVocabulary))]) + " ";
    // Real files with a few random bytes changed.
    std::string mutated_asf = asf_text, mutated_amc = amc_head;
    for (int k = 0; k < 3; ++k) {
      mutated_asf[random.Index(mutated_asf.size())] = static_cast<char>(random.Index(256));
      mutated_amc[random.Index(mutated_amc.size())] = static_cast<char>(random.Index(256));
    }
    for (const std::string* input : {&bytes, &tokens, &mutated_asf, &mutated_amc}) {
      ExpectParsesOrThrowsError([&] { ParseAsf(*input, "garbage.asf"); }, "ASF");
      ExpectParsesOrThrowsError([&] { ParseAmc(*input, "garbage.amc", asf); }, "AMC");
    }
    // Digits changed into other digits: (almost always) still valid, with odd bones.
    std::string digits_asf = asf_text;
    for (int k = 0; k < 5; ++k) {
      std::size_t at = random.Index(digits_asf.size());
      while (!std::isdigit(static_cast<unsigned char>(digits_asf[at])))
        at = (at + 1) % digits_asf.size();
      digits_asf[at] = static_cast<char>('0' + random.Index(10));
    }
    ExpectParsesOrThrowsError(
        [&] {
          ParseAsf(digits_asf, "digits.asf");
          ++parsed;
        },
        "digits");
  }
  EXPECT_GT(parsed, 250);
}

TEST(AsfAmc, TruncationsNeverCrash) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::string asf_text = ReadShared("07-walk.asf");
  const std::string amc_text = ReadShared("07_05-walk.amc");
  const AsfData asf = ParseAsf(asf_text, "07-walk.asf");
  int asf_failures = 0;
  for (std::size_t n = 0; n < asf_text.size(); n += 7) {
    try {
      ParseAsf(asf_text.substr(0, n), "cut.asf");
    } catch (const ParseError&) {
      ++asf_failures;
    }
  }
  EXPECT_GT(asf_failures, 900);  // almost every cut is detected (missing 'end' etc.)
  int amc_failures = 0;
  int amc_total = 0;
  for (std::size_t n = 0; n < 30000; n += 31, ++amc_total) {
    try {
      ParseAmc(amc_text.substr(0, n), "cut.amc", asf);
    } catch (const ParseError&) {
      ++amc_failures;
    }
  }
  // A cut inside a frame is a missing bone or a short line, except cuts right after a
  // complete frame or inside a number (which leave a shorter valid number).
  EXPECT_GT(amc_failures, amc_total * 9 / 10);
}

// The built-in walk (body/builtin_motion.h) drives a CMU skeleton, whose joint frames are turned
// by the bones' `axis` entries, as it drives the sample humanoid: its rotations are given about
// the world's axes. The arms hang (wrists well below the shoulders, not raised as when the
// rotations were applied in the ASF frames), the forearms flex forward, a toe touches the floor
// and the legs swing in antiphase.
TEST(AsfAmc, BuiltInWalkDrivesACmuSkeleton) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const AsfData asf = ReadAsf(testing::SharedDataFile("cmu_asf_amc/07-walk.asf"));
  const Skeleton& skeleton = asf.skeleton;
  const Motion motion = MakeWalkMotion(skeleton, {.duration_s = 2.2, .speed_mps = 1.0});
  const auto index = [&](const char* name) { return skeleton.JointIndex(name); };
  for (int f = 0; f < motion.NumFrames(); f += 6) {
    const auto p = ComputeJointPositions(skeleton, motion.Frame(f));
    for (const char* side : {"l", "r"}) {
      const Eigen::Vector3d shoulder = p[index(fmt::format("{}humerus", side).c_str())];
      const Eigen::Vector3d elbow = p[index(fmt::format("{}radius", side).c_str())];
      const Eigen::Vector3d wrist = p[index(fmt::format("{}wrist", side).c_str())];
      EXPECT_LT(wrist.y(), shoulder.y() - 0.4) << side << " arm, frame " << f;
      EXPECT_GT(wrist.z(), elbow.z()) << side << " forearm, frame " << f;
    }
    JointTransforms transforms;
    ComputeJointTransforms(skeleton, motion.Frame(f), &transforms);
    double lowest = 1e9;
    for (int j = 0; j < skeleton.NumJoints(); ++j)
      lowest = std::min(lowest, EndSitePosition(skeleton, transforms, j).y());
    EXPECT_NEAR(lowest, 0.0, 0.06) << "frame " << f;
  }
  const int quarter = static_cast<int>(1.1 / 4 * 60);
  const auto p = ComputeJointPositions(skeleton, motion.Frame(quarter));
  EXPECT_GT(std::abs(p[index("lfoot")].z() - p[index("rfoot")].z()), 0.3);
}

}  // namespace
}  // namespace markerless
