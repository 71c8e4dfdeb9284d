// A rigged character from another tool as the skin: a glTF whose bones carry Mixamo names with
// a namespace, or names of no convention at all plus a joint map file (io/body_source.h).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/joint_map.h"
#include "markerless/io/body_file.h"
#include "markerless/io/body_source.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;

// The cylinder body on the humanoid with its joints renamed by `rename`, written as a plain
// glTF (no Markerless extras: read through Assimp like any other tool's file).
fs::path WriteRig(const fs::path& path, const std::function<std::string(const Joint&, int)>& rename) {
  const BodyModel body = MakeCylinderBody(MakeSampleHumanoid());
  Skeleton renamed;
  for (int j = 0; j < body.skeleton.NumJoints(); ++j) {
    Joint joint = body.skeleton.joint(j);
    joint.name = rename(joint, j);
    renamed.AddJoint(joint);
  }
  BodyModel rig = body;
  rig.skeleton = renamed;
  rig.layout = DofLayout{};
  rig.layout.base_frame = renamed.RestFrame();
  SaveBody(path, rig);
  nlohmann::json doc = nlohmann::json::parse(ReadFileToString(path));
  doc["asset"].erase("extras");
  std::ofstream(path) << doc.dump();
  return path;
}

TEST(RiggedSkin, MixamoNamesAreFoundAndOtherNamesNeedAJointMap) {
  const fs::path dir = testing::MakeTempDir();
  const Skeleton humanoid = MakeSampleHumanoid();
  // Mixamo names behind a "mixamorig:" namespace: found by the name heuristic.
  const fs::path mixamo = WriteRig(dir / "mixamo.gltf", [&](const Joint& joint, int j) {
    const std::optional<std::string> canonical = CanonicalJointName(humanoid, j);
    const std::optional<std::string> name =
        canonical ? ConventionJointName(*canonical, JointNaming::kMixamo) : std::nullopt;
    return name ? "mixamorig:" + *name : "mixamorig:" + joint.name;
  });
  const BodyModel on_humanoid = BuildBody(humanoid, mixamo.string());
  EXPECT_EQ(on_humanoid.skeleton.NumJoints(), humanoid.NumJoints());
  EXPECT_EQ(on_humanoid.skin.NumVertices(), MakeCylinderBody(humanoid).skin.NumVertices());
  // Bound onto the same skeleton, the skin stays where it was.
  const BodyModel original = MakeCylinderBody(humanoid);
  double worst = 0;
  for (int v = 0; v < original.skin.NumVertices(); ++v)
    worst = std::max(worst, static_cast<double>(
                                (on_humanoid.skin.vertices[v] - original.skin.vertices[v]).norm()));
  EXPECT_LT(worst, 0.02);

  // Names of no convention: a clear error naming the missing joints and the fix ...
  const fs::path anonymous = WriteRig(dir / "anonymous.gltf",
                                      [](const Joint&, int j) { return "bone." + std::to_string(j); });
  const std::string message =
      testing::InvalidInputMessage([&] { BuildBody(humanoid, anonymous.string()); });
  for (const char* part : {"anonymous.gltf", "l_hip", "bone.3", "--joint-map"})
    EXPECT_NE(message.find(part), std::string::npos) << part << " in: " << message;
  EXPECT_EQ(message.find("check '"), std::string::npos) << message;
  // ... and with a joint map it binds.
  nlohmann::json map;
  for (int j = 0; j < humanoid.NumJoints(); ++j)
    if (const std::optional<std::string> canonical = CanonicalJointName(humanoid, j))
      map[*canonical] = "bone." + std::to_string(j);
  std::ofstream(dir / "map.json") << map.dump(2);
  BodySourceOptions options;
  options.joint_map = dir / "map.json";
  const BodyModel mapped = BuildBody(humanoid, anonymous.string(), options);
  EXPECT_EQ(mapped.skin.NumVertices(), original.skin.NumVertices());
  EXPECT_GT(mapped.layout.Size(), 20);
  // A map naming a bone the rig lacks: refused, naming the file and the bone.
  std::ofstream(dir / "bad_map.json") << "{\"l_hip\": \"femur_left\"}";
  options.joint_map = dir / "bad_map.json";
  const std::string bad = testing::InvalidInputMessage([&] { BuildBody(humanoid, anonymous.string(), options); });
  EXPECT_NE(bad.find("bad_map.json"), std::string::npos) << bad;
  EXPECT_NE(bad.find("femur_left"), std::string::npos) << bad;
}

}  // namespace
}  // namespace markerless
