#include "markerless/io/result_exports.h"

#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <map>
#include <string>

#include "markerless/body/humanoid.h"
#include "markerless/io/body_file.h"
#include "markerless/io/body_source.h"
#include "markerless/io/c3d.h"
#include "markerless/io/trc.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/random.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;

// A tracked-looking result: the sample humanoid with skin, states drawn inside the limits (root
// translations within +-0.5 m, so joints move by metres and the rotations are far from identity).
TrackingResult MakeResult(int first_frame, int count, std::uint64_t seed = 3) {
  TrackingResult result;
  result.info.first_frame = first_frame;
  result.info.frame_rate_hz = 50;
  result.body = BuildBody(MakeSampleHumanoid(), "procedural");
  RandomStream random(seed, 0);
  const DofLayout& layout = result.body.layout;
  for (int k = 0; k < count; ++k) {
    Eigen::VectorXd state(layout.Size());
    for (int i = 0; i < layout.Size(); ++i) {
      const ChannelLimits& limits = layout.dofs[i].limits;
      state[i] = random.Uniform(std::isfinite(limits.lower) ? limits.lower : -0.5,
                                std::isfinite(limits.upper) ? limits.upper : 0.5);
    }
    result.states.push_back(state);
    result.frames.push_back(first_frame + k);
  }
  result.joints = TrackedJoints(result.body, result.states, result.info.frame_rate_hz);
  return result;
}

// Global transforms of every node at animation key k, composed from Assimp's node tree: a node
// with a channel takes its key-k position / rotation, the others their own transformation.
std::map<std::string, Eigen::Matrix4d> NodePosesAtKey(const aiScene& scene, unsigned k) {
  std::map<std::string, const aiNodeAnim*> channels;
  const aiAnimation& animation = *scene.mAnimations[0];
  for (unsigned c = 0; c < animation.mNumChannels; ++c)
    channels[animation.mChannels[c]->mNodeName.C_Str()] = animation.mChannels[c];
  std::map<std::string, Eigen::Matrix4d> poses;
  auto visit = [&](auto&& self, const aiNode* node, const Eigen::Matrix4d& parent) -> void {
    Eigen::Matrix4d local;
    const aiMatrix4x4& m = node->mTransformation;
    local << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2,
        m.d3, m.d4;
    const auto it = channels.find(node->mName.C_Str());
    if (it != channels.end()) {
      const aiNodeAnim& channel = *it->second;
      Eigen::Vector3d t = local.block<3, 1>(0, 3);
      Eigen::Matrix3d r = local.block<3, 3>(0, 0);
      if (channel.mNumPositionKeys > 1) {
        const aiVector3D& p = channel.mPositionKeys[k].mValue;
        t = Eigen::Vector3d(p.x, p.y, p.z);
      }
      if (channel.mNumRotationKeys > 1) {
        const aiQuaternion& q = channel.mRotationKeys[k].mValue;
        r = Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
      }
      local.setIdentity();
      local.block<3, 3>(0, 0) = r;
      local.block<3, 1>(0, 3) = t;
    }
    const Eigen::Matrix4d global = parent * local;
    poses[node->mName.C_Str()] = global;
    for (unsigned c = 0; c < node->mNumChildren; ++c) self(self, node->mChildren[c], global);
  };
  visit(visit, scene.mRootNode, Eigen::Matrix4d::Identity());
  return poses;
}

double MaxJointErrorMm(const TrackingResult& result, const Eigen::Matrix3d& file_from_world,
                       const aiScene& scene) {
  double worst = 0.0;
  for (int k = 0; k < result.joints.NumFrames(); ++k) {
    const auto poses = NodePosesAtKey(scene, k);
    for (std::size_t i = 0; i < result.joints.joint_names.size(); ++i) {
      const auto it = poses.find("eval_" + result.joints.joint_names[i]);
      EXPECT_NE(it, poses.end()) << result.joints.joint_names[i];
      if (it == poses.end()) return 1e9;
      const Eigen::Vector3d expected = file_from_world * result.joints.positions[k][i];
      worst = std::max(worst, (it->second.block<3, 1>(0, 3) - expected).norm() * 1e3);
    }
  }
  return worst;
}

TEST(ResultExports, UpRotations) {
  // Z-up world: (x, y, z) -> (x, z, -y) for Y up; Y-up world: (x, y, z) -> (x, -z, y) for Z up.
  const Eigen::Vector3d p(0.1, 0.2, 0.3);
  EXPECT_TRUE((RotationTakingUpTo({0, 0, 1}, Eigen::Vector3d::UnitY()) * p)
                  .isApprox(Eigen::Vector3d(0.1, 0.3, -0.2), 1e-12));
  EXPECT_TRUE((RotationTakingUpTo({0, 2, 0}, Eigen::Vector3d::UnitZ()) * p)
                  .isApprox(Eigen::Vector3d(0.1, -0.3, 0.2), 1e-12));
  EXPECT_TRUE(RotationTakingUpTo({0, 1, 0}, Eigen::Vector3d::UnitY()).isIdentity(1e-12));
  EXPECT_THROW(RotationTakingUpTo({0, 0, 0}, Eigen::Vector3d::UnitY()), InvalidInputError);
}

// The glTF re-read by Assimp: one clip with a key per tracked frame at k / rate, and the
// evaluation-joint nodes within 1 mm of joints.json (turned to Y up) at every frame.
TEST(ResultExports, GltfAnimationReproducesTheJointsThroughAssimp) {
  const fs::path dir = testing::MakeTempDir();
  for (const Eigen::Vector3d& world_up : {Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1)}) {
    SCOPED_TRACE(world_up.transpose());
    const TrackingResult result = MakeResult(7, 12);
    for (const char* name : {"motion.glb", "motion.gltf"}) {
      SCOPED_TRACE(name);
      WriteResultExport(dir / name, ExportFormat::kGltf, result, world_up);
      Assimp::Importer importer;
      const aiScene* scene = importer.ReadFile((dir / name).string(), 0);
      ASSERT_NE(scene, nullptr) << importer.GetErrorString();
      ASSERT_EQ(scene->mNumAnimations, 1u);
      const aiAnimation& animation = *scene->mAnimations[0];
      ASSERT_GT(animation.mNumChannels, 0u);
      const double ticks = animation.mTicksPerSecond > 0 ? animation.mTicksPerSecond : 1.0;
      for (unsigned c = 0; c < animation.mNumChannels; ++c) {
        const aiNodeAnim& channel = *animation.mChannels[c];
        ASSERT_EQ(channel.mNumRotationKeys, 12u) << channel.mNodeName.C_Str();
        for (unsigned k = 0; k < 12; ++k)
          EXPECT_NEAR(channel.mRotationKeys[k].mTime / ticks, k / 50.0, 1e-6);
      }
      ASSERT_EQ(scene->mNumMeshes, 1u);
      EXPECT_GT(scene->mMeshes[0]->mNumBones, 0u);
      const double error_mm =
          MaxJointErrorMm(result, RotationTakingUpTo(world_up, Eigen::Vector3d::UnitY()), *scene);
      EXPECT_LE(error_mm, 1.0);
      EXPECT_LE(error_mm, 0.05) << "float32 keys should be far better than the 1 mm target";
      // Still a body file.
      const BodyModel body = LoadBody(dir / name);
      EXPECT_EQ(body.skeleton.NumJoints(), result.body.skeleton.NumJoints());
      EXPECT_EQ(body.skin.NumVertices(), result.body.skin.NumVertices());
    }
  }
}

// The animation is exact, not merely close: a wrong frame order or a missing root translation
// would move the joints by centimetres.
TEST(ResultExports, GltfComparisonDetectsAnOtherMotion) {
  const fs::path dir = testing::MakeTempDir();
  const TrackingResult result = MakeResult(0, 4, 3);
  TrackingResult other = MakeResult(0, 4, 4);
  WriteResultExport(dir / "other.glb", ExportFormat::kGltf, other, {0, 1, 0});
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile((dir / "other.glb").string(), 0);
  ASSERT_NE(scene, nullptr);
  EXPECT_GT(MaxJointErrorMm(result, Eigen::Matrix3d::Identity(), *scene), 20.0);
}

TEST(ResultExports, TrcAndC3dHoldTheJointsInTheirAxes) {
  const fs::path dir = testing::MakeTempDir();
  const TrackingResult result = MakeResult(30, 9);
  const Eigen::Vector3d world_up(0, 0, 1);  // a Z-up laboratory world
  WriteResultExport(dir / "joints.trc", ExportFormat::kTrc, result, world_up);
  WriteResultExport(dir / "joints.c3d", ExportFormat::kC3d, result, world_up);

  const MarkerTrajectories trc = ReadTrc(dir / "joints.trc");
  EXPECT_EQ(trc.units, "mm");
  EXPECT_EQ(trc.frame_rate_hz, 50);
  EXPECT_EQ(trc.marker_names, result.joints.joint_names);
  ASSERT_EQ(trc.NumFrames(), 9);
  C3dFileInfo info;
  const MarkerTrajectories c3d = ReadC3d(dir / "joints.c3d", &info);
  EXPECT_EQ(info.first_frame_number, 31);  // 1-based capture frame
  EXPECT_EQ(info.y_screen, "+Z");
  EXPECT_EQ(c3d.marker_names, result.joints.joint_names);
  ASSERT_EQ(c3d.NumFrames(), 9);
  double trc_worst = 0, c3d_worst = 0;
  for (int k = 0; k < 9; ++k) {
    EXPECT_NEAR(trc.times_s[k], k / 50.0, 1e-12);
    for (int i = 0; i < 15; ++i) {
      const Eigen::Vector3d& p = result.joints.positions[k][i];
      const Eigen::Vector3d y_up(p.y(), p.z(), p.x());  // Pose2Sim's axes for a Z-up world
      trc_worst = std::max(trc_worst, (trc.positions[k][i] - y_up).norm());
      c3d_worst = std::max(c3d_worst, (c3d.positions[k][i] - p).norm());  // already Z up
    }
  }
  EXPECT_LE(trc_worst * 1e3, 1e-9);   // text with round-trip precision
  EXPECT_LE(c3d_worst * 1e3, 1e-3);   // float32 millimetres
  // The TRC's Frame# column starts at the capture frame + 1.
  const std::string text = ReadFileToString(dir / "joints.trc");
  EXPECT_NE(text.find("\n31\t0\t"), std::string::npos) << text.substr(0, 400);
}

TEST(ResultExports, RefusesAnEmptyResultAndAWrongExtension) {
  const fs::path dir = testing::MakeTempDir();
  const TrackingResult empty = MakeResult(0, 0);
  EXPECT_THROW(WriteResultExport(dir / "a.trc", ExportFormat::kTrc, empty, {0, 1, 0}),
               InvalidInputError);
  EXPECT_THROW(WriteResultExport(dir / "a.obj", ExportFormat::kGltf, MakeResult(0, 2), {0, 1, 0}),
               InvalidInputError);
  EXPECT_FALSE(fs::exists(dir / "a.trc"));
  EXPECT_FALSE(fs::exists(dir / "a.obj"));
}

}  // namespace
}  // namespace markerless
