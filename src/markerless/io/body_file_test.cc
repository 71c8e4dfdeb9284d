#include "markerless/io/body_file.h"

#include <assimp/scene.h>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <string>

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/kinematics.h"
#include "markerless/io/mesh_io.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/random.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

using Json = nlohmann::json;

// The sample humanoid with a few non-default fields: a rest rotation and an XYZ order on one
// joint, a finite limit on a translation channel.
Skeleton MakeTestSkeleton() {
  const Skeleton humanoid = MakeSampleHumanoid();
  Skeleton skeleton;
  for (Joint joint : humanoid.joints()) {
    if (joint.name == "lclavicle") {
      joint.parent_from_joint_rest = AxisRotation(Axis::kZ, 0.3) * AxisRotation(Axis::kX, -0.2);
      joint.rotation_order = EulerOrder::XYZ();
    }
    if (joint.name == "root") joint.limits[1] = {0.5, 1.5};  // Ty
    skeleton.AddJoint(std::move(joint));
  }
  return skeleton;
}

// A body of boxes, one per bone (joint origin -> each tip longer than 1 cm), built at a bind pose
// that is not the rest pose. A box's near corners are weighted 0.8 to its joint and 0.2 to the
// parent, its far corners 0.5 / 0.5 to the joint and the child joint at the tip (1 to the joint
// at an end site); one extra box at the thorax has 6 influences per vertex (JOINTS_1 / WEIGHTS_1).
// Box half-widths differ per joint, so no two vertices share a position.
BodyModel MakeBoxBody() {
  BodyModel body;
  body.name = "box_body";
  body.skeleton = MakeTestSkeleton();
  const Skeleton& skeleton = body.skeleton;
  body.bind_frame = skeleton.RestFrame();
  body.bind_frame[*skeleton.FindChannel(0, DofType::kTy)] = 1.0;
  body.bind_frame[*skeleton.FindChannel(skeleton.JointIndex("lhumerus"), DofType::kRz)] = -1.1;
  body.bind_frame[*skeleton.FindChannel(skeleton.JointIndex("rhumerus"), DofType::kRz)] = 1.1;
  body.bind_frame[*skeleton.FindChannel(skeleton.JointIndex("ltibia"), DofType::kRx)] = 0.3;
  body.bind_frame[*skeleton.FindChannel(skeleton.JointIndex("root"), DofType::kRy)] = 0.4;
  JointTransforms world_from_joint;
  ComputeJointTransforms(skeleton, body.bind_frame, &world_from_joint);

  // Unit-cube corner k = (x, y, z) bits; quads with outward counter-clockwise order.
  const int quads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  auto add_box = [&](int joint, const Eigen::Vector3d& tip,
                     const std::vector<std::pair<int, float>>& near_weights,
                     const std::vector<std::pair<int, float>>& far_weights) {
    const Eigen::Vector3d d = tip.normalized();
    const Eigen::Vector3d u = d.unitOrthogonal();
    const Eigen::Vector3d w = d.cross(u);  // (d, u, w) right-handed
    const double r = 0.02 + 0.0007 * joint + 0.0003 * body.skin.NumVertices() / 8.0;
    const int base = body.skin.NumVertices();
    for (int k = 0; k < 8; ++k) {
      const double along = (k & 1) ? 0.9 : 0.1;
      const Eigen::Vector3d local = along * tip + ((k & 2) ? r : -r) * u + ((k & 4) ? r : -r) * w;
      body.skin.vertices.push_back((world_from_joint[joint] * local).cast<float>());
      body.skin.weights.AddVertex((k & 1) ? far_weights : near_weights);
    }
    for (const auto& q : quads) {
      body.skin.triangles.emplace_back(base + q[0], base + q[1], base + q[2]);
      body.skin.triangles.emplace_back(base + q[0], base + q[2], base + q[3]);
    }
  };
  for (int j = 0; j < skeleton.NumJoints(); ++j) {
    const int parent = skeleton.joint(j).parent;
    std::vector<std::pair<int, float>> near = {{j, 1.0f}};
    if (parent >= 0) near = {{j, 0.8f}, {parent, 0.2f}};
    for (int child : skeleton.Children(j)) {
      const Eigen::Vector3d tip = skeleton.joint(child).offset_in_parent;
      if (tip.norm() >= 0.01) add_box(j, tip, near, {{j, 0.5f}, {child, 0.5f}});
    }
    if (skeleton.joint(j).end_site) add_box(j, *skeleton.joint(j).end_site, near, {{j, 1.0f}});
  }
  const std::vector<std::pair<int, float>> six = {
      {skeleton.JointIndex("thorax"), 0.3f},    {skeleton.JointIndex("upperback"), 0.2f},
      {skeleton.JointIndex("lowerneck"), 0.2f}, {skeleton.JointIndex("lclavicle"), 0.1f},
      {skeleton.JointIndex("rclavicle"), 0.1f}, {skeleton.JointIndex("lowerback"), 0.1f}};
  add_box(skeleton.JointIndex("thorax"), Eigen::Vector3d(0.0, 0.05, 0.15), six, six);
  body.skin.weights.Normalize();

  body.layout = AllChannelsLayout(skeleton);
  body.layout.base_frame = body.bind_frame;
  body.layout.dofs.erase(body.layout.dofs.begin() + 7);  // lfemur.Ry is not free
  body.layout.dofs[0].limits = {-2.0, 2.0};
  body.layout.dofs[4].limits.upper = 0.25;
  body.Validate();
  return body;
}

void ExpectSameBody(const BodyModel& a, const BodyModel& b) {
  EXPECT_EQ(a.name, b.name);
  ASSERT_EQ(a.skeleton.NumJoints(), b.skeleton.NumJoints());
  for (int j = 0; j < a.skeleton.NumJoints(); ++j) {
    const Joint& x = a.skeleton.joint(j);
    const Joint& y = b.skeleton.joint(j);
    SCOPED_TRACE(x.name);
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.parent, y.parent);
    EXPECT_EQ(x.offset_in_parent, y.offset_in_parent);
    EXPECT_EQ(x.parent_from_joint_rest, y.parent_from_joint_rest);
    EXPECT_EQ(x.channels, y.channels);
    EXPECT_EQ(x.limits, y.limits);
    EXPECT_EQ(x.rotation_order, y.rotation_order);
    EXPECT_EQ(x.end_site, y.end_site);
  }
  EXPECT_EQ(a.bind_frame, b.bind_frame);
  EXPECT_EQ(a.skin.vertices, b.skin.vertices);
  EXPECT_EQ(a.skin.triangles, b.skin.triangles);
  EXPECT_EQ(a.skin.weights.offsets, b.skin.weights.offsets);
  EXPECT_EQ(a.skin.weights.joints, b.skin.weights.joints);
  ASSERT_EQ(a.skin.weights.weights.size(), b.skin.weights.weights.size());
  for (std::size_t k = 0; k < a.skin.weights.weights.size(); ++k)
    EXPECT_NEAR(a.skin.weights.weights[k], b.skin.weights.weights[k], 1e-6);
  EXPECT_EQ(a.layout.dofs, b.layout.dofs);
  EXPECT_EQ(a.layout.base_frame, b.layout.base_frame);
}

// Per vertex: joint name -> weight.
std::map<std::string, float> WeightsByName(const BodyModel& body, int v) {
  std::map<std::string, float> row;
  for (int k = body.skin.weights.offsets[v]; k < body.skin.weights.offsets[v + 1]; ++k)
    row[body.skeleton.joint(body.skin.weights.joints[k]).name] += body.skin.weights.weights[k];
  return row;
}

// For each vertex of `imported`, the nearest vertex of `original` (brute force), and the distance.
std::vector<std::pair<int, double>> MatchVertices(const BodyModel& original,
                                                  const BodyModel& imported) {
  std::vector<std::pair<int, double>> match;
  for (const Eigen::Vector3f& p : imported.skin.vertices) {
    int best = -1;
    double best_distance = 1e300;
    for (int v = 0; v < original.skin.NumVertices(); ++v) {
      const double d = (original.skin.vertices[v] - p).cast<double>().norm();
      if (d < best_distance) best_distance = d, best = v;
    }
    match.emplace_back(best, best_distance);
  }
  return match;
}

// The imported body is the original in another vertex order: same counts, each vertex within
// `tolerance` of a distinct original vertex, triangles mapping onto original triangles (as vertex
// sets), and (when `weights`) the same weights per joint name for every vertex with at most
// `max_influences` influences (the format's limit).
void ExpectSameGeometry(const BodyModel& original, const BodyModel& imported, double tolerance,
                        bool weights, int max_influences = 1 << 30) {
  ASSERT_EQ(imported.skin.NumVertices(), original.skin.NumVertices());
  ASSERT_EQ(imported.skin.NumTriangles(), original.skin.NumTriangles());
  const auto match = MatchVertices(original, imported);
  std::vector<bool> used(original.skin.NumVertices(), false);
  double worst = 0.0;
  for (std::size_t v = 0; v < match.size(); ++v) {
    worst = std::max(worst, match[v].second);
    EXPECT_FALSE(used[match[v].first])
        << "two vertices map onto original vertex " << match[v].first;
    used[match[v].first] = true;
  }
  EXPECT_LT(worst, tolerance);
  std::set<std::array<int, 3>> original_triangles;
  for (const Eigen::Vector3i& t : original.skin.triangles) {
    std::array<int, 3> key = {t[0], t[1], t[2]};
    std::sort(key.begin(), key.end());
    original_triangles.insert(key);
  }
  int missing = 0;
  for (const Eigen::Vector3i& t : imported.skin.triangles) {
    std::array<int, 3> key = {match[t[0]].first, match[t[1]].first, match[t[2]].first};
    std::sort(key.begin(), key.end());
    missing += original_triangles.count(key) == 0;
  }
  EXPECT_EQ(missing, 0);
  if (!weights) return;
  ASSERT_EQ(imported.skin.weights.NumVertices(), imported.skin.NumVertices());
  int mismatched = 0;
  for (int v = 0; v < imported.skin.NumVertices(); ++v) {
    const auto expected = WeightsByName(original, match[v].first);
    if (static_cast<int>(expected.size()) > max_influences) continue;
    const auto actual = WeightsByName(imported, v);
    bool same = expected.size() == actual.size();
    for (const auto& [name, weight] : expected)
      same = same && actual.count(name) && std::abs(actual.at(name) - weight) < 1e-5;
    mismatched += !same;
  }
  EXPECT_EQ(mismatched, 0);
}

std::string ReadBytes(const std::filesystem::path& path) { return ReadFileToString(path); }

void WriteBytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
}

class BodyFileTest : public ::testing::TestWithParam<std::string> {};

TEST_P(BodyFileTest, SaveLoadRoundTripIsExact) {
  const BodyModel body = MakeBoxBody();
  const auto path = testing::MakeTempDir() / ("body" + GetParam());
  SaveBody(path, body);
  const BodyModel loaded = LoadBody(path);
  ExpectSameBody(body, loaded);
  // Saving the loaded body again gives the same bytes (deterministic writer).
  const auto again = path.parent_path() / ("again" + GetParam());
  SaveBody(again, loaded);
  EXPECT_EQ(ReadBytes(path), ReadBytes(again));
}

TEST_P(BodyFileTest, CylinderBodyRoundTrip) {
  BodyModel body = MakeCylinderBody(MakeSampleHumanoid());
  body.name = "cylinders";
  const auto path = testing::MakeTempDir() / ("cylinders" + GetParam());
  SaveBody(path, body);
  ExpectSameBody(body, LoadBody(path));
}

// Another glTF reader (Assimp, through ImportMesh) sees the same mesh, skin and joints.
TEST_P(BodyFileTest, AssimpReadsOurFile) {
  const BodyModel body = MakeBoxBody();
  const auto path = testing::MakeTempDir() / ("body" + GetParam());
  SaveBody(path, body);
  const BodyModel imported = ImportMesh(path);
  ASSERT_EQ(imported.skin.NumVertices(), body.skin.NumVertices());
  ASSERT_EQ(imported.skin.NumTriangles(), body.skin.NumTriangles());
  EXPECT_EQ(imported.skin.vertices, body.skin.vertices);  // glTF keeps the vertex order
  EXPECT_EQ(imported.skin.triangles, body.skin.triangles);
  ASSERT_EQ(imported.skeleton.NumJoints(), body.skeleton.NumJoints());
  const std::vector<Eigen::Vector3d> expected =
      ComputeJointPositions(body.skeleton, body.bind_frame);
  const std::vector<Eigen::Vector3d> actual =
      ComputeJointPositions(imported.skeleton, imported.bind_frame);
  JointTransforms world_from_joint, imported_world_from_joint;
  ComputeJointTransforms(body.skeleton, body.bind_frame, &world_from_joint);
  ComputeJointTransforms(imported.skeleton, imported.bind_frame, &imported_world_from_joint);
  for (int j = 0; j < body.skeleton.NumJoints(); ++j) {
    const std::string& name = body.skeleton.joint(j).name;
    const int i = imported.skeleton.JointIndex(name);
    EXPECT_LT((actual[i] - expected[j]).norm(), 1e-5) << name;
    const int parent = body.skeleton.joint(j).parent;
    if (parent >= 0) {
      EXPECT_EQ(imported.skeleton.joint(imported.skeleton.joint(i).parent).name,
                body.skeleton.joint(parent).name);
    }
    // End sites come back from the "<joint>_end" nodes.
    EXPECT_EQ(imported.skeleton.joint(i).end_site.has_value(),
              body.skeleton.joint(j).end_site.has_value())
        << name;
    if (body.skeleton.joint(j).end_site) {
      EXPECT_LT((EndSitePosition(imported.skeleton, imported_world_from_joint, i) -
                 EndSitePosition(body.skeleton, world_from_joint, j))
                    .norm(),
                1e-5)
          << name;
    }
  }
  // Weights: Assimp 5.2 reads every JOINTS_n / WEIGHTS_n set or only the first; count both.
  int same = 0, first_four_only = 0;
  for (int v = 0; v < body.skin.NumVertices(); ++v) {
    const auto e = WeightsByName(body, v);
    const auto a = WeightsByName(imported, v);
    bool equal = e.size() == a.size();
    for (const auto& [n, w] : e) equal = equal && a.count(n) && std::abs(a.at(n) - w) < 1e-6;
    same += equal;
    first_four_only += !equal && e.size() > 4;
  }
  EXPECT_EQ(same + first_four_only, body.skin.NumVertices());
  EXPECT_GE(same, body.skin.NumVertices() - 8);  // at most the 6-influence box differs
  std::fprintf(stderr, "Assimp re-import of %s: %d/%d vertices with identical weights\n",
               GetParam().c_str(), same, body.skin.NumVertices());
}

INSTANTIATE_TEST_SUITE_P(Formats, BodyFileTest, ::testing::Values(".glb", ".gltf"),
                         [](const auto& info) { return info.param.substr(1); });

TEST(BodyFile, GltfEmbedsItsBufferAndHasTwoWeightSets) {
  const auto path = testing::MakeTempDir() / "body.gltf";
  SaveBody(path, MakeBoxBody());
  const Json doc = Json::parse(ReadBytes(path));
  EXPECT_EQ(doc["asset"]["version"], "2.0");
  ASSERT_EQ(doc["buffers"].size(), 1u);
  EXPECT_EQ(
      doc["buffers"][0]["uri"].get<std::string>().rfind("data:application/octet-stream;base64,", 0),
      0u);
  const Json& attributes = doc["meshes"][0]["primitives"][0]["attributes"];
  EXPECT_TRUE(attributes.contains("JOINTS_1"));
  EXPECT_TRUE(attributes.contains("WEIGHTS_1"));
  EXPECT_FALSE(attributes.contains("JOINTS_2"));
  EXPECT_EQ(doc["skins"][0]["joints"].size(),
            static_cast<std::size_t>(MakeTestSkeleton().NumJoints()));
  EXPECT_EQ(doc["asset"]["extras"]["markerless_body"]["version"], kBodyFileVersion);
}

// Assimp's own exporters write the body in other formats; ImportMesh reads each back.
TEST(BodyFile, AssimpExportersRoundTrip) {
  const BodyModel body = MakeBoxBody();
  const auto dir = testing::MakeTempDir();
  SaveBody(dir / "body.glb", body);
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile((dir / "body.glb").string(), 0);
  ASSERT_NE(scene, nullptr) << importer.GetErrorString();
  struct Case {
    const char* format;
    const char* file;
    bool keeps_weights;
    int max_influences;  // Assimp's glTF 2 exporter writes JOINTS_0 / WEIGHTS_0 only
  };
  // "fbxa" (ASCII FBX): Assimp 5.2 cannot re-read its own binary FBX export ("FBX-Tokenize ...
  // block offset is out of range"), see BinaryFbxExportIsNotReadable.
  const Case cases[] = {{"collada", "body.dae", true, 1 << 30},
                        {"fbxa", "body.fbx", true, 1 << 30},
                        {"glb2", "assimp.glb", true, 4},
                        {"gltf2", "assimp.gltf", true, 4},
                        {"obj", "body.obj", false, 0}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.format);
    Assimp::Exporter exporter;
    const std::filesystem::path path = dir / c.file;
    ASSERT_EQ(exporter.Export(scene, c.format, path.string()), AI_SUCCESS)
        << exporter.GetErrorString();
    MeshImportOptions options;
    // Assimp's FBX exporter labels its files centimetres (UnitScaleFactor 1) but writes the scene's
    // numbers (metres here) unchanged: read it as metres explicitly, and check the label below.
    if (std::string(c.format) == "fbxa") options.metres_per_unit = 1.0;
    const BodyModel imported = ImportMesh(path, options);
    ExpectSameGeometry(body, imported, 1e-4, c.keeps_weights, c.max_influences);
    if (c.keeps_weights) {
      EXPECT_EQ(imported.skeleton.NumJoints(), body.skeleton.NumJoints());
    } else {
      EXPECT_EQ(imported.skeleton.NumJoints(), 0);
      EXPECT_TRUE(imported.skin.weights.joints.empty());
      EXPECT_EQ(imported.skin.weights.NumVertices(), 0);
    }
    if (std::string(c.format) == "fbxa") {
      const BodyModel as_labelled = ImportMesh(path);  // UnitScaleFactor 1: centimetres
      ASSERT_EQ(as_labelled.skin.NumVertices(), imported.skin.NumVertices());
      for (int v = 0; v < imported.skin.NumVertices(); ++v)
        EXPECT_LT((as_labelled.skin.vertices[v] - 0.01f * imported.skin.vertices[v]).norm(), 1e-6);
    }
  }
}

// FBX GlobalSettings are honoured: an ASCII FBX edited to say Z-up (UpAxis 2) and metres
// (UnitScaleFactor 100 cm per unit) imports as (x, y, z) -> (x, z, -y), unscaled.
TEST(BodyFile, FbxUpAxisAndUnitScaleFactor) {
  const BodyModel body = MakeBoxBody();
  const auto dir = testing::MakeTempDir();
  SaveBody(dir / "body.glb", body);
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile((dir / "body.glb").string(), 0);
  ASSERT_NE(scene, nullptr) << importer.GetErrorString();
  Assimp::Exporter exporter;
  ASSERT_EQ(exporter.Export(scene, "fbxa", (dir / "yup.fbx").string()), AI_SUCCESS);
  std::string text = ReadBytes(dir / "yup.fbx");
  const auto replace = [&](const std::string& from, const std::string& to) {
    const std::size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  replace("P: \"UpAxis\", \"int\", \"Integer\", \"\", 1",
          "P: \"UpAxis\", \"int\", \"Integer\", \"\", 2");
  replace("P: \"UnitScaleFactor\", \"double\", \"Number\", \"\", 1",
          "P: \"UnitScaleFactor\", \"double\", \"Number\", \"\", 100");
  WriteBytes(dir / "zup_m.fbx", text);
  MeshImportOptions metres;
  metres.metres_per_unit = 1.0;
  metres.up_axis = FileUpAxis::kPlusY;
  const BodyModel as_is = ImportMesh(dir / "yup.fbx", metres);
  const BodyModel converted = ImportMesh(dir / "zup_m.fbx");
  ASSERT_EQ(converted.skin.NumVertices(), as_is.skin.NumVertices());
  double worst = 0.0;
  for (int v = 0; v < as_is.skin.NumVertices(); ++v) {
    const Eigen::Vector3f& p = as_is.skin.vertices[v];
    worst = std::max(
        worst,
        (converted.skin.vertices[v] - Eigen::Vector3f(p.x(), p.z(), -p.y())).cast<double>().norm());
  }
  EXPECT_LT(worst, 1e-6);
  // Joints turn with the mesh.
  const auto joints = ComputeJointPositions(converted.skeleton, converted.bind_frame);
  const auto joints_as_is = ComputeJointPositions(as_is.skeleton, as_is.bind_frame);
  ASSERT_EQ(joints.size(), joints_as_is.size());
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const Eigen::Vector3d& p = joints_as_is[j];
    EXPECT_LT((joints[j] - Eigen::Vector3d(p.x(), p.z(), -p.y())).norm(), 1e-6);
  }
}

// Assimp 5.2's binary FBX exporter writes files its own importer rejects; ImportMesh turns that
// into a ParseError naming the file and Assimp's message (a fixed Assimp would import the same
// mesh).
TEST(BodyFile, BinaryFbxExportIsNotReadable) {
  const BodyModel body = MakeBoxBody();
  const auto dir = testing::MakeTempDir();
  SaveBody(dir / "body.glb", body);
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile((dir / "body.glb").string(), 0);
  ASSERT_NE(scene, nullptr) << importer.GetErrorString();
  Assimp::Exporter exporter;
  ASSERT_EQ(exporter.Export(scene, "fbx", (dir / "binary.fbx").string()), AI_SUCCESS);
  MeshImportOptions options;
  options.metres_per_unit = 1.0;
  try {
    ExpectSameGeometry(body, ImportMesh(dir / "binary.fbx", options), 1e-4, true);
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("binary.fbx: Assimp cannot read it: FBX"),
              std::string::npos)
        << e.what();
  }
}

// ---------------------------------------------------------------------------------------------
// Bad input.

TEST(BodyFile, MissingAndEmptyFiles) {
  const auto dir = testing::MakeTempDir();
  EXPECT_THROW(LoadBody(dir / "missing.glb"), IoError);
  EXPECT_THROW(LoadBody(dir / "missing.gltf"), IoError);
  WriteBytes(dir / "empty.glb", "");
  WriteBytes(dir / "empty.gltf", "");
  for (const char* name : {"empty.glb", "empty.gltf"}) {
    try {
      LoadBody(dir / name);
      ADD_FAILURE() << name << " loaded";
    } catch (const ParseError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("empty"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(SaveBody(dir / "body.obj", MakeBoxBody()), InvalidInputError);
  BodyModel invalid = MakeBoxBody();
  invalid.skin.triangles.back()[0] = 100000;
  EXPECT_THROW(SaveBody(dir / "invalid.glb", invalid), InvalidInputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "invalid.glb"));
}

TEST(BodyFile, TruncatedGlbIsAParseError) {
  const auto dir = testing::MakeTempDir();
  SaveBody(dir / "body.glb", MakeBoxBody());
  const std::string bytes = ReadBytes(dir / "body.glb");
  int errors = 0;
  for (std::size_t length = 0; length < bytes.size();
       length += std::max<std::size_t>(1, bytes.size() / 300)) {
    WriteBytes(dir / "cut.glb", bytes.substr(0, length));
    try {
      LoadBody(dir / "cut.glb");
      ADD_FAILURE() << "a GLB cut at " << length << " of " << bytes.size() << " bytes loaded";
    } catch (const ParseError& e) {
      ++errors;
      EXPECT_NE(std::string(e.what()).find("cut.glb"), std::string::npos) << e.what();
    }
  }
  EXPECT_GT(errors, 250);
}

TEST(BodyFile, TruncatedGltfIsAParseError) {
  const auto dir = testing::MakeTempDir();
  SaveBody(dir / "body.gltf", MakeBoxBody());
  const std::string text = ReadBytes(dir / "body.gltf");
  for (std::size_t length = 0; length + 2 < text.size(); length += text.size() / 97) {
    WriteBytes(dir / "cut.gltf", text.substr(0, length));
    EXPECT_THROW(LoadBody(dir / "cut.gltf"), ParseError) << "cut at " << length;
  }
}

TEST(BodyFile, CorruptedJsonNamesTheLine) {
  const auto dir = testing::MakeTempDir();
  SaveBody(dir / "body.gltf", MakeBoxBody());
  std::string text = ReadBytes(dir / "body.gltf");
  const std::size_t at = text.find("\"skins\"");
  ASSERT_NE(at, std::string::npos);
  text.insert(at, "}}, ");
  const std::size_t line = 1 + std::count(text.begin(), text.begin() + at, '\n');
  WriteBytes(dir / "bad.gltf", text);
  try {
    LoadBody(dir / "bad.gltf");
    ADD_FAILURE() << "corrupted JSON loaded";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find("invalid JSON"), std::string::npos) << e.what();
  }
}

// Edits the JSON of a saved .gltf and expects a ParseError mentioning `needle`.
void ExpectEditFails(const std::function<void(Json&)>& edit, const std::string& needle) {
  const auto dir = testing::MakeTempDir();
  SaveBody(dir / "body.gltf", MakeBoxBody());
  Json doc = Json::parse(ReadBytes(dir / "body.gltf"));
  edit(doc);
  WriteBytes(dir / "edited.gltf", doc.dump(1));
  try {
    LoadBody(dir / "edited.gltf");
    ADD_FAILURE() << "edited file loaded; expected an error with '" << needle << "'";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("edited.gltf"), std::string::npos) << e.what();
  }
}

TEST(BodyFile, AccessorsAndBuffersAreValidated) {
  const auto attribute = [](Json& doc, const char* name) -> Json& {
    return doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"][name].get<int>()];
  };
  ExpectEditFails([&](Json& d) { attribute(d, "POSITION")["count"] = 1000000; },
                  "accessor 0 (POSITION) reads bytes");
  ExpectEditFails([&](Json& d) { attribute(d, "POSITION")["byteOffset"] = 8; },
                  "accessor 0 (POSITION) reads bytes");
  ExpectEditFails([&](Json& d) { d["bufferViews"][1]["byteOffset"] = 1 << 30; },
                  "buffer view 1 (of accessor 1 (NORMAL)) spans bytes");
  ExpectEditFails([&](Json& d) { attribute(d, "WEIGHTS_0")["componentType"] = 5123; },
                  "accessor 3 (WEIGHTS_0) has componentType 5123");
  ExpectEditFails([&](Json& d) { attribute(d, "JOINTS_0")["type"] = "VEC3"; },
                  "(JOINTS_0) has type \"VEC3\"");
  ExpectEditFails([&](Json& d) { d["meshes"][0]["primitives"][0]["indices"] = 99; },
                  "refers to accessors 99");
  ExpectEditFails([&](Json& d) { attribute(d, "POSITION")["bufferView"] = -1; },
                  "not a non-negative integer");
  ExpectEditFails([&](Json& d) { d["buffers"][0]["byteLength"] = 1 << 30; }, "buffer 0 holds");
  ExpectEditFails([&](Json& d) { d["buffers"][0]["uri"] = "body.bin"; }, "not an embedded base64");
  ExpectEditFails(
      [&](Json& d) {
        std::string uri = d["buffers"][0]["uri"];
        uri[uri.size() / 2] = '*';
        d["buffers"][0]["uri"] = uri;
      },
      "invalid base64");
  ExpectEditFails([&](Json& d) { d["asset"]["extras"]["markerless_body"]["version"] = 99; },
                  "body file version 99");
  ExpectEditFails(
      [&](Json& d) { d["asset"]["extras"]["markerless_body"]["joints"][3]["parent"] = 7; },
      "parent index 7");
  ExpectEditFails(
      [&](Json& d) { d["asset"]["extras"]["markerless_body"]["joints"][0]["name"] = 3; },
      "bad glTF / markerless_body field");
  ExpectEditFails([&](Json& d) { d["asset"]["extras"]["markerless_body"]["num_vertices"] = 5; },
                  "the extras say 5");
  ExpectEditFails([&](Json& d) { d["skins"][0]["joints"][2] = 0; }, "skin 0 joint 2 is node 0");
}

TEST(BodyFile, CorruptedIndicesAndWeightsAreReported) {
  const auto dir = testing::MakeTempDir();
  const BodyModel body = MakeBoxBody();
  SaveBody(dir / "body.glb", body);
  std::string bytes = ReadBytes(dir / "body.glb");
  // Locate the index data through the JSON chunk, then overwrite the first index.
  const uint32_t json_length = *reinterpret_cast<const uint32_t*>(bytes.data() + 12);
  const Json doc = Json::parse(bytes.substr(20, json_length));
  const int indices = doc["meshes"][0]["primitives"][0]["indices"];
  const int view = doc["accessors"][indices]["bufferView"];
  const std::size_t bin_start = 20 + json_length + 8;
  const std::size_t at = bin_start + doc["bufferViews"][view]["byteOffset"].get<std::size_t>();
  const uint32_t bad_index = 123456;
  std::memcpy(bytes.data() + at, &bad_index, 4);
  WriteBytes(dir / "bad_index.glb", bytes);
  try {
    LoadBody(dir / "bad_index.glb");
    ADD_FAILURE() << "bad index loaded";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("element 0 is 123456"), std::string::npos) << e.what();
  }
  // A NaN position names the vertex.
  bytes = ReadBytes(dir / "body.glb");
  const int positions = doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"];
  const std::size_t position_at =
      bin_start +
      doc["bufferViews"][doc["accessors"][positions]["bufferView"].get<int>()]["byteOffset"]
          .get<std::size_t>();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(bytes.data() + position_at + 12 * 5 + 4, &nan, 4);
  WriteBytes(dir / "nan.glb", bytes);
  try {
    LoadBody(dir / "nan.glb");
    ADD_FAILURE() << "NaN vertex loaded";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("vertex 5 is not finite"), std::string::npos) << e.what();
  }
}

// Random byte flips never crash the loader: it returns a valid body or throws markerless::Error.
TEST(BodyFile, RandomCorruptionNeverCrashes) {
  const auto dir = testing::MakeTempDir();
  SaveBody(dir / "body.glb", MakeBoxBody());
  SaveBody(dir / "body.gltf", MakeBoxBody());
  RandomStream random(20240611, 6);
  int loaded = 0, errors = 0;
  for (const char* name : {"body.glb", "body.gltf"}) {
    const std::string original = ReadBytes(dir / name);
    const std::filesystem::path corrupt = dir / (std::string("corrupt") + LowerExtension(name));
    for (int trial = 0; trial < 150; ++trial) {
      std::string bytes = original;
      const int flips = 1 + static_cast<int>(random.Index(4));
      for (int f = 0; f < flips; ++f)
        bytes[random.Index(bytes.size())] = static_cast<char>(random.Index(256));
      WriteBytes(corrupt, bytes);
      try {
        const BodyModel body = LoadBody(corrupt);
        body.Validate();
        ++loaded;
      } catch (const Error&) {
        ++errors;
      }
    }
  }
  std::fprintf(stderr, "random corruption: %d loaded, %d errors\n", loaded, errors);
  EXPECT_EQ(loaded + errors, 300);
}

// A glTF without our extras is read through ImportMesh.
TEST(BodyFile, ForeignGltfFallsBackToImportMesh) {
  const auto dir = testing::MakeTempDir();
  const BodyModel body = MakeBoxBody();
  SaveBody(dir / "body.gltf", body);
  Json doc = Json::parse(ReadBytes(dir / "body.gltf"));
  doc["asset"].erase("extras");
  WriteBytes(dir / "foreign.gltf", doc.dump());
  const BodyModel imported = LoadBody(dir / "foreign.gltf");
  EXPECT_EQ(imported.name, "foreign");
  EXPECT_EQ(imported.skin.vertices, body.skin.vertices);
  EXPECT_EQ(imported.skeleton.NumJoints(), body.skeleton.NumJoints());
  // Without any mesh it says so.
  doc.erase("meshes");
  for (Json& node : doc["nodes"]) node.erase("mesh");
  WriteBytes(dir / "nomesh.gltf", doc.dump());
  try {
    LoadBody(dir / "nomesh.gltf");
    ADD_FAILURE() << "a glTF without meshes loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("nomesh.gltf"), std::string::npos) << e.what();
  }
}

// What Assimp would dereference is checked first (fuzzing: a file without "asset" crashed it).
TEST(BodyFile, ForeignGltfIsCheckedBeforeAssimpReadsIt) {
  using ::testing::HasSubstr;
  const auto dir = testing::MakeTempDir();
  SaveBody(dir / "body.gltf", MakeBoxBody());
  Json doc = Json::parse(ReadBytes(dir / "body.gltf"));
  doc["asset"].erase("extras");
  const auto error_of = [&](const Json& edited) {
    WriteBytes(dir / "edited.gltf", edited.dump());
    try {
      LoadBody(dir / "edited.gltf");
    } catch (const ParseError& e) {
      return std::string(e.what());
    }
    return std::string("(loaded)");
  };
  Json no_asset = doc;
  no_asset.erase("asset");
  EXPECT_THAT(error_of(no_asset), HasSubstr("edited.gltf: not a glTF 2.0 file"));
  Json old_version = doc;
  old_version["asset"]["version"] = "1.0";
  EXPECT_THAT(error_of(old_version), HasSubstr("not a glTF 2.0 file"));
  Json bad_view = doc;
  bad_view["accessors"][0]["bufferView"] = 99;
  EXPECT_THAT(error_of(bad_view),
              HasSubstr("accessors[0] \"bufferView\" is 99, not an index into \"bufferViews\""));
  Json bad_joint = doc;
  bad_joint["skins"][0]["joints"][0] = -1;
  EXPECT_THAT(error_of(bad_joint), HasSubstr("skins[0] \"joints\"[0] is -1"));
  Json bad_attribute = doc;
  bad_attribute["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 1000;
  EXPECT_THAT(error_of(bad_attribute), HasSubstr("attribute POSITION is 1000"));
  Json no_matrices = doc;
  no_matrices["skins"][0].erase("inverseBindMatrices");
  EXPECT_THAT(error_of(no_matrices), HasSubstr("skins[0] has no \"inverseBindMatrices\""));
  EXPECT_EQ(error_of(doc), "(loaded)");
}

}  // namespace
}  // namespace markerless
