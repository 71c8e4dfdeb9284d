#include "markerless/io/makehuman.h"

#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <fstream>
#include <map>
#include <set>

#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skin_binding.h"
#include "markerless/body/skinning.h"
#include "markerless/io/asf_amc.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/random.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

namespace fs = std::filesystem;

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// Runs f, expects ParseError whose message contains every needle.
template <typename F>
void ExpectParseError(F f, const std::vector<std::string>& needles) {
  try {
    f();
    ADD_FAILURE() << "no ParseError";
  } catch (const ParseError& error) {
    for (const std::string& needle : needles)
      EXPECT_NE(std::string(error.what()).find(needle), std::string::npos)
          << "'" << needle << "' not in: " << error.what();
  }
}

fs::path MakeHumanDir() { return testing::SharedDataFile("makehuman"); }

MakeHumanBodyOptions Options(const std::string& rig = "cmu_mb", const std::string& proxy = "",
                             int max_influences = 0, fs::path dir = {}) {
  MakeHumanBodyOptions options;
  options.data_dir = dir.empty() ? MakeHumanDir() : dir;
  options.rig = rig;
  options.proxy = proxy;
  options.max_influences = max_influences;
  return options;
}

// Signed volume of a triangle mesh: (1/6) sum a . (b x c) (> 0 for outward winding).
double SignedVolume(const std::vector<Eigen::Vector3f>& v, const std::vector<Eigen::Vector3i>& t) {
  double volume = 0.0;
  for (const Eigen::Vector3i& f : t)
    volume += v[f[0]].cast<double>().dot(v[f[1]].cast<double>().cross(v[f[2]].cast<double>()));
  return volume / 6.0;
}

struct EdgeStats {
  int same_direction_twice = 0;  // a directed edge used by two triangles: inconsistent winding
  int paired = 0;                // directed edges whose reverse exists
  int boundary = 0;
};
EdgeStats CountEdges(const std::vector<Eigen::Vector3i>& triangles) {
  std::map<std::pair<int, int>, int> count;
  for (const Eigen::Vector3i& t : triangles)
    for (int k = 0; k < 3; ++k) ++count[{t[k], t[(k + 1) % 3]}];
  EdgeStats stats;
  for (const auto& [edge, n] : count) {
    if (n > 1) ++stats.same_direction_twice;
    if (count.count({edge.second, edge.first}))
      ++stats.paired;
    else
      ++stats.boundary;
  }
  return stats;
}

Eigen::AlignedBox3f BoundingBox(const std::vector<Eigen::Vector3f>& vertices) {
  Eigen::AlignedBox3f box;
  for (const Eigen::Vector3f& v : vertices) box.extend(v);
  return box;
}

// ---------------------------------------------------------------------------------------------
// Synthetic files

TEST(ReadObj, ReadsVerticesFacesGroupsAndRelativeIndices) {
  const fs::path dir = testing::MakeTempDir();
  WriteText(dir / "m.obj",
            "# c\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\ng first\nf 1/1 2/1 3/1 4/1\n"
            "g second\nf -4 -2 -1\ng first\nf 1 3 4\n");
  const ObjMesh mesh = ReadObj(dir / "m.obj");
  ASSERT_EQ(mesh.vertices.size(), 4u);
  EXPECT_EQ(mesh.vertices[2], Eigen::Vector3d(1, 1, 0));
  ASSERT_EQ(mesh.faces.size(), 3u);
  EXPECT_EQ(mesh.groups, (std::vector<std::string>{"first", "second"}));
  EXPECT_EQ(mesh.faces[1].vertices, (std::vector<int>{0, 2, 3}));
  EXPECT_EQ(mesh.faces[2].group, 0);
  const auto all = TriangulateObjFaces(mesh);
  ASSERT_EQ(all.size(), 4u);  // quad -> 2, plus 2 triangles
  EXPECT_EQ(all[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(all[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(TriangulateObjFaces(mesh, 0).size(), 3u);
  EXPECT_EQ(TriangulateObjFaces(mesh, 1).size(), 1u);
}

TEST(ReadObj, MalformedLinesNameFileLineAndToken) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path path = dir / "bad.obj";
  WriteText(path, "v 0 0 0\nv 1 0\n");
  ExpectParseError([&] { ReadObj(path); }, {"bad.obj:2", "vertex"});
  WriteText(path, "v 0 0 0\nv 1 nan 0\n");
  ExpectParseError([&] { ReadObj(path); }, {"bad.obj:2", "nan"});
  WriteText(path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
  ExpectParseError([&] { ReadObj(path); }, {"bad.obj:4", "'7'"});
  WriteText(path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x/3\n");
  ExpectParseError([&] { ReadObj(path); }, {"bad.obj:4", "x/3"});
  WriteText(path, "v 0 0 0\nv 1 0 0\nf 1 2\n");
  ExpectParseError([&] { ReadObj(path); }, {"bad.obj:3"});
  WriteText(path, "v 0 0 0\nv 1 0 0\nv 0 1 0\ng tights\nf 1 2 3\n");
  ExpectParseError([&] { ReadMakeHumanBaseMesh(path); }, {"bad.obj", "\"body\""});
  try {
    ReadObj(dir / "missing.obj");
    FAIL();
  } catch (const IoError& error) {
    EXPECT_NE(std::string(error.what()).find("missing.obj"), std::string::npos);
  }
}

TEST(ReadMakeHumanBaseMesh, CompactsTheBodyGroupVertices) {
  const fs::path dir = testing::MakeTempDir();
  WriteText(dir / "b.obj",
            "v 9 9 9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\ng helper\nf 1 2 5\ng body\nf 2 3 4\n");
  const MakeHumanBaseMesh base = ReadMakeHumanBaseMesh(dir / "b.obj");
  EXPECT_EQ(base.all_vertices.size(), 5u);
  EXPECT_EQ(base.body_vertex_ids, (std::vector<int>{1, 2, 3}));
  ASSERT_EQ(base.body_triangles.size(), 1u);
  EXPECT_EQ(base.body_triangles[0], Eigen::Vector3i(0, 1, 2));
}

constexpr const char* kTinyRig = R"({
  "name": "tiny",
  "joints": {"a_head": [0], "a_tail": [1, 2], "b_tail": [3]},
  "bones": {
    "B": {"head": "a_tail", "tail": "b_tail", "parent": "A", "roll": 0.5,
          "reference": ["x"], "weights_reference": ["x", "y", "x"]},
    "A": {"head": "a_head", "tail": "a_tail", "parent": null, "reference": ["root"]}
  }
})";

TEST(ReadMakeHumanRig, OrdersParentsFirstAndAveragesJointVertices) {
  const fs::path dir = testing::MakeTempDir();
  WriteText(dir / "tiny.mhskel", kTinyRig);
  const MakeHumanRig rig = ReadMakeHumanRig(dir / "tiny.mhskel");
  ASSERT_EQ(rig.bones.size(), 2u);
  EXPECT_EQ(rig.bones[0].name, "A");
  EXPECT_EQ(rig.bones[1].parent, "A");
  EXPECT_DOUBLE_EQ(rig.bones[1].roll, 0.5);
  EXPECT_EQ(rig.bones[1].weights_reference, (std::vector<std::string>{"x", "y", "x"}));
  const std::vector<Eigen::Vector3d> vertices = {{0, 0, 0}, {1, 0, 0}, {3, 2, 0}, {4, 4, 4}};
  EXPECT_TRUE(rig.JointPosition("a_tail", vertices).isApprox(Eigen::Vector3d(2, 1, 0)));
  EXPECT_THROW(rig.JointPosition("nope", vertices), InvalidInputError);

  // Weights: B takes x and y once each ("x" listed twice); "z" (unnamed, child of x in the
  // default rig) goes to x's taker; "root" -> A.
  MakeHumanRig default_rig;
  default_rig.bones = {{"root", "", "", "", 0, {}, {}}, {"x", "root", "", "", 0, {}, {}},
                       {"y", "x", "", "", 0, {}, {}}, {"z", "x", "", "", 0, {}, {}}};
  const MakeHumanWeights weights = {{"root", {{0, 1.0}}},
                                    {"x", {{1, 0.5}, {2, 0.25}}},
                                    {"y", {{1, 0.5}}},
                                    {"z", {{2, 0.75}}}};
  const SkinWeights w = RigVertexWeights(rig, default_rig, weights, 4);
  ASSERT_EQ(w.NumVertices(), 4);
  ASSERT_EQ(w.offsets[1] - w.offsets[0], 1);
  EXPECT_EQ(w.joints[w.offsets[0]], 0);
  ASSERT_EQ(w.offsets[2] - w.offsets[1], 1);
  EXPECT_EQ(w.joints[w.offsets[1]], 1);
  EXPECT_FLOAT_EQ(w.weights[w.offsets[1]], 1.0f);
  ASSERT_EQ(w.offsets[3] - w.offsets[2], 1);
  EXPECT_FLOAT_EQ(w.weights[w.offsets[2]], 1.0f);
  EXPECT_EQ(w.offsets[4], w.offsets[3]);  // vertex 3 unweighted
  EXPECT_THROW(RigVertexWeights(rig, default_rig, weights, 2), InvalidInputError);
}

TEST(ReadMakeHumanRig, MalformedJsonNamesFileLineOrKey) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path path = dir / "bad.mhskel";
  WriteText(path, "{\n \"bones\": {\n  \"A\": {\"head\": 3,,}\n");
  ExpectParseError([&] { ReadMakeHumanRig(path); }, {"bad.mhskel:3", "JSON"});
  WriteText(path, R"({"joints": {"h": [0]}, "bones": {"A": {"tail": "h"}}})");
  ExpectParseError([&] { ReadMakeHumanRig(path); }, {"bad.mhskel", "bones.A.head", "missing"});
  WriteText(path, R"({"joints": {"h": [0]}, "bones": {"A": {"head": 1, "tail": "h"}}})");
  ExpectParseError([&] { ReadMakeHumanRig(path); }, {"bones.A.head", "string"});
  WriteText(path, R"({"joints": {"h": [0]}, "bones": {"A": {"head": "q", "tail": "h"}}})");
  ExpectParseError([&] { ReadMakeHumanRig(path); }, {"bones.A", "'q'"});
  WriteText(path, R"({"joints": {"h": [-1]}, "bones": {"A": {"head": "h", "tail": "h"}}})");
  ExpectParseError([&] { ReadMakeHumanRig(path); }, {"joints.h[0]", "-1"});
  WriteText(path, R"({"joints": {"h": [0]}, "bones": {"A": {"head": "h", "tail": "h", "parent": "C"}}})");
  ExpectParseError([&] { ReadMakeHumanRig(path); }, {"bones.A.parent", "'C'"});
  WriteText(path, R"({"joints": {"h": [0]}, "bones": {"R": {"head": "h", "tail": "h"},
      "A": {"head": "h", "tail": "h", "parent": "B"}, "B": {"head": "h", "tail": "h", "parent": "A"}}})");
  ExpectParseError([&] { ReadMakeHumanRig(path); }, {"cycle"});
  WriteText(path, R"({"joints": {"h": [0]}, "bones": {"A": {"head": "h", "tail": "h"},
      "B": {"head": "h", "tail": "h"}}})");
  ExpectParseError([&] { ReadMakeHumanRig(path); }, {"exactly one"});
  WriteText(path, R"({"joints": {"h": [0]}, "bones": {"A": {"head": "h", "tail": "h", "roll": "x"}}})");
  ExpectParseError([&] { ReadMakeHumanRig(path); }, {"bones.A.roll"});
  EXPECT_THROW(ReadMakeHumanRig(dir / "none.mhskel"), IoError);
}

TEST(ReadMakeHumanWeights, ReadsAndRejectsBadEntries) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path path = dir / "w.mhw";
  WriteText(path, R"({"weights": {"a": [[0, 0.5], [3, 1]], "b": []}})");
  const MakeHumanWeights weights = ReadMakeHumanWeights(path);
  ASSERT_EQ(weights.size(), 2u);
  EXPECT_EQ(weights.at("a")[1], (std::pair<int, double>{3, 1.0}));
  WriteText(path, R"({"weights": {"a": [[0, -0.5]]}})");
  ExpectParseError([&] { ReadMakeHumanWeights(path); }, {"w.mhw", "weights.a[0]", "negative"});
  WriteText(path, R"({"weights": {"a": [[0.5, 0.5]]}})");
  ExpectParseError([&] { ReadMakeHumanWeights(path); }, {"weights.a[0]", "vertex index"});
  WriteText(path, R"({"weights": {"a": [[1]]}})");
  ExpectParseError([&] { ReadMakeHumanWeights(path); }, {"weights.a[0]"});
  WriteText(path, R"({"weight": {}})");
  ExpectParseError([&] { ReadMakeHumanWeights(path); }, {"weights", "missing"});
}

TEST(ReadMakeHumanProxy, ReadsRefsScalesAndMapsPositions) {
  const fs::path dir = testing::MakeTempDir();
  const fs::path path = dir / "p.proxy";
  WriteText(path,
            "# c\nname p\nobj_file p.obj\nx_scale 0 1 0.5\ny_scale 0 2 2\nz_depth 50\nverts 0\n"
            " 0 1 2 0.5 0.25 0.25 0.1 0.2 0.3\n2\n");
  const MakeHumanProxy proxy = ReadMakeHumanProxy(path);
  EXPECT_EQ(proxy.name, "p");
  EXPECT_EQ(proxy.obj_file, "p.obj");
  ASSERT_EQ(proxy.vertices.size(), 2u);
  ASSERT_TRUE(proxy.scale[0] && proxy.scale[1]);
  EXPECT_FALSE(proxy.scale[2]);
  EXPECT_EQ(proxy.vertices[1].base_vertex, (std::array<int, 3>{2, 2, 2}));
  const std::vector<Eigen::Vector3d> base = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const auto positions = ProxyVertexPositions(proxy, base);
  // sx = |0 - 1| / 0.5 = 2, sy = |0 - 1| / 2 = 0.5, sz = 1.
  EXPECT_TRUE(positions[0].isApprox(Eigen::Vector3d(0.25 + 0.2, 0.25 + 0.1, 0.3)));
  EXPECT_TRUE(positions[1].isApprox(Eigen::Vector3d(0, 1, 0)));
  EXPECT_THROW(ProxyVertexPositions(proxy, {base[0], base[1]}), InvalidInputError);

  WriteText(path, "obj_file p.obj\nverts 0\n0 1 2 0.5 0.5\n");
  ExpectParseError([&] { ReadMakeHumanProxy(path); }, {"p.proxy:3", "1 or 9"});
  WriteText(path, "obj_file p.obj\nverts 0\n0 1 2 0.5 0.5 nan 0 0 0\n");
  ExpectParseError([&] { ReadMakeHumanProxy(path); }, {"p.proxy:3", "nan"});
  WriteText(path, "obj_file p.obj\nverts 0\n0 -1 2 0.5 0.5 0 0 0 0\n");
  ExpectParseError([&] { ReadMakeHumanProxy(path); }, {"p.proxy:3", "-1"});
  WriteText(path, "obj_file p.obj\nx_scale 1 2 0\nverts 0\n0\n");
  ExpectParseError([&] { ReadMakeHumanProxy(path); }, {"p.proxy:2", "denominator"});
  WriteText(path, "obj_file p.obj\n3 4 5\n");
  ExpectParseError([&] { ReadMakeHumanProxy(path); }, {"p.proxy:2", "outside"});
  WriteText(path, "name p\n");
  ExpectParseError([&] { ReadMakeHumanProxy(path); }, {"p.proxy", "verts"});
}

// ---------------------------------------------------------------------------------------------
// Real data

TEST(MakeHumanRealData, BaseMeshIsTheOutwardOrientedBodyGroup) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const MakeHumanBaseMesh base = ReadMakeHumanBaseMesh(MakeHumanDir() / "base.obj");
  EXPECT_EQ(base.all_vertices.size(), 19158u);
  ASSERT_EQ(base.body_vertex_ids.size(), 13380u);
  for (int i = 0; i < 13380; ++i) ASSERT_EQ(base.body_vertex_ids[i], i);
  EXPECT_EQ(base.body_triangles.size(), 26756u);  // 13378 quads
  std::vector<Eigen::Vector3f> v;
  for (int i = 0; i < 13380; ++i) v.push_back(base.all_vertices[i].cast<float>());
  const EdgeStats edges = CountEdges(base.body_triangles);
  EXPECT_EQ(edges.same_direction_twice, 0);  // consistent winding
  EXPECT_LT(edges.boundary, edges.paired / 50);
  // Outward: positive volume (dm^3) of a human body (~ 60-80 litres = 60-80 dm^3).
  const double volume = SignedVolume(v, base.body_triangles);
  std::printf("base body: %d paired / %d boundary directed edges, signed volume %.1f dm^3\n",
              edges.paired, edges.boundary, volume);
  EXPECT_GT(volume, 40.0);
  EXPECT_LT(volume, 120.0);
}

TEST(MakeHumanRealData, CmuRigBodyHasSensibleJointsWeightsAndOrientation) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const auto start = std::chrono::steady_clock::now();
  const BodyModel body = LoadMakeHumanBody(Options());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("LoadMakeHumanBody(cmu_mb, base): %.3f s\n", seconds);
  EXPECT_EQ(body.name, "makehuman_cmu_mb");
  const Skeleton& s = body.skeleton;
  ASSERT_EQ(s.NumJoints(), 31);
  EXPECT_EQ(s.joint(0).name, "Hips");
  EXPECT_EQ(s.joint(0).channels.size(), 6u);
  EXPECT_EQ(s.NumChannels(), 6 + 30 * 3);
  const auto positions = ComputeJointPositions(s, body.bind_frame);
  const auto at = [&](const char* name) { return positions[s.JointIndex(name)]; };
  EXPECT_LT((at("LeftUpLeg") - Eigen::Vector3d(0.110, 0.049, 0.012)).norm(), 0.002);
  EXPECT_LT((at("LeftLeg") - Eigen::Vector3d(0.158, -0.369, 0.032)).norm(), 0.002);
  EXPECT_LT((at("LeftFoot") - Eigen::Vector3d(0.220, -0.745, -0.001)).norm(), 0.002);
  // Left = +X, mirror symmetric; the feet point forward (+Z); the head is on top.
  for (const char* bone : {"UpLeg", "Leg", "Foot", "Arm", "ForeArm", "Hand"}) {
    const Eigen::Vector3d l = at((std::string("Left") + bone).c_str());
    const Eigen::Vector3d r = at((std::string("Right") + bone).c_str());
    EXPECT_GT(l.x(), 0.05) << bone;
    EXPECT_LT((l - Eigen::Vector3d(-r.x(), r.y(), r.z())).norm(), 1e-3) << bone;
  }
  JointTransforms world_from_joint;
  ComputeJointTransforms(s, body.bind_frame, &world_from_joint);
  const Eigen::Vector3d toe = EndSitePosition(s, world_from_joint, s.JointIndex("LeftToeBase"));
  EXPECT_GT(toe.z() - at("LeftFoot").z(), 0.1);
  EXPECT_GT(at("Head").y(), at("Neck").y());
  // A-pose: the upper arm points down and out at roughly 45 degrees.
  const Eigen::Vector3d arm = (at("LeftForeArm") - at("LeftArm")).normalized();
  EXPECT_GT(arm.x(), 0.5);
  EXPECT_LT(arm.y(), -0.5);

  // Skin: base body, every vertex weighted, sums 1.
  const SkinMesh& skin = body.skin;
  ASSERT_EQ(skin.NumVertices(), 13380);
  EXPECT_EQ(skin.NumTriangles(), 26756);
  for (int v = 0; v < skin.NumVertices(); ++v) {
    double sum = 0.0;
    ASSERT_GT(skin.weights.offsets[v + 1], skin.weights.offsets[v]) << v;
    for (int k = skin.weights.offsets[v]; k < skin.weights.offsets[v + 1]; ++k)
      sum += skin.weights.weights[k];
    ASSERT_NEAR(sum, 1.0, 1e-5) << v;
  }
  const Eigen::AlignedBox3f box = BoundingBox(skin.vertices);
  EXPECT_NEAR(box.sizes().y(), 1.666, 0.01);  // height in metres
  EXPECT_NEAR(box.min().y(), -0.817, 0.01);   // the mesh's own origin: soles at y = -0.817 m
  // Face forward: the nose (the front-most head vertex) is at +Z, near x = 0.
  int nose = -1;
  for (int v = 0; v < skin.NumVertices(); ++v)
    if (skin.vertices[v].y() > 0.70 && (nose < 0 || skin.vertices[v].z() > skin.vertices[nose].z()))
      nose = v;
  EXPECT_GT(skin.vertices[nose].z(), 0.1);
  EXPECT_NEAR(skin.vertices[nose].x(), 0.0, 0.01);
  // Vertices dominated by a left bone lie at +X; dominant bones sit near their vertices.
  int checked = 0;
  for (int v = 0; v < skin.NumVertices(); ++v) {
    int best = skin.weights.offsets[v];
    for (int k = best; k < skin.weights.offsets[v + 1]; ++k)
      if (skin.weights.weights[k] > skin.weights.weights[best]) best = k;
    const std::string& name = s.joint(skin.weights.joints[best]).name;
    if (skin.weights.weights[best] < 0.9f) continue;
    if (name.rfind("Left", 0) == 0 || (name[0] == 'L' && name != "LowerBack")) {
      EXPECT_GT(skin.vertices[v].x(), 0.0f) << v << " " << name;
      ++checked;
    }
    EXPECT_LT((skin.vertices[v].cast<double>() - positions[skin.weights.joints[best]]).norm(), 0.45)
        << v << " " << name;
  }
  EXPECT_GT(checked, 2000);
}

TEST(MakeHumanRealData, OtherRigsLoad) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const BodyModel full = LoadMakeHumanBody(Options("default"));
  EXPECT_EQ(full.skeleton.NumJoints(), 163);
  const BodyModel game = LoadMakeHumanBody(Options("game_engine"));
  EXPECT_EQ(game.skeleton.NumJoints(), 53);
  for (const BodyModel* body : {&full, &game}) {
    EXPECT_EQ(body->skin.NumVertices(), 13380);
    body->Validate();
  }
  const BodyModel pruned =
      LoadMakeHumanBody(Options("default", "", 4));
  for (int v = 0; v < pruned.skin.NumVertices(); ++v)
    ASSERT_LE(pruned.skin.weights.offsets[v + 1] - pruned.skin.weights.offsets[v], 4);
}

TEST(MakeHumanRealData, ProxiesMapOntoTheBaseBody) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const BodyModel base = LoadMakeHumanBody(Options());
  const Eigen::AlignedBox3f base_box = BoundingBox(base.skin.vertices);
  const std::map<std::string, std::pair<int, int>> expected = {
      {"proxy741", {741, 730}}, {"male1591", {1591, 1570}}, {"female1605", {1605, 1584}}};
  for (const auto& [name, counts] : expected) {
    SCOPED_TRACE(name);
    const auto start = std::chrono::steady_clock::now();
    const BodyModel body = LoadMakeHumanBody(Options("cmu_mb", name));
    std::printf("LoadMakeHumanBody(cmu_mb, %s): %.3f s\n", name.c_str(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    EXPECT_EQ(body.name, "makehuman_cmu_mb_" + name);
    EXPECT_EQ(body.skin.NumVertices(), counts.first);
    EXPECT_GE(body.skin.NumTriangles(), counts.second);
    body.Validate();
    // The mapped vertices fill the base body's box (within 3 cm on every side).
    const Eigen::AlignedBox3f box = BoundingBox(body.skin.vertices);
    EXPECT_LT((box.min() - base_box.min()).cwiseAbs().maxCoeff(), 0.03f);
    EXPECT_LT((box.max() - base_box.max()).cwiseAbs().maxCoeff(), 0.03f);
    // Same outward winding as the base mesh: positive volume close to the base body's.
    const double volume = SignedVolume(body.skin.vertices, body.skin.triangles);
    const double base_volume = SignedVolume(base.skin.vertices, base.skin.triangles);
    EXPECT_NEAR(volume / base_volume, 1.0, 0.15);
    EXPECT_EQ(CountEdges(body.skin.triangles).same_direction_twice, 0);
    // Each proxy vertex's weights follow the base vertices near it: its dominant joint is the
    // dominant joint of one of the 20 nearest base vertices.
    int agree = 0;
    for (int v = 0; v < body.skin.NumVertices(); ++v) {
      auto dominant = [](const SkinWeights& w, int i) {
        int best = w.offsets[i];
        for (int k = best; k < w.offsets[i + 1]; ++k)
          if (w.weights[k] > w.weights[best]) best = k;
        return w.joints[best];
      };
      std::vector<std::pair<float, int>> near;
      for (int b = 0; b < base.skin.NumVertices(); ++b)
        near.emplace_back((base.skin.vertices[b] - body.skin.vertices[v]).squaredNorm(), b);
      std::partial_sort(near.begin(), near.begin() + 20, near.end());
      const int joint = dominant(body.skin.weights, v);
      for (int k = 0; k < 20; ++k)
        if (dominant(base.skin.weights, near[k].second) == joint) {
          ++agree;
          break;
        }
    }
    EXPECT_GT(agree, 0.97 * body.skin.NumVertices());
  }
}

TEST(MakeHumanRealData, ProxyObjStoredPositionsAreCloseToTheMapping) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const MakeHumanBaseMesh base = ReadMakeHumanBaseMesh(MakeHumanDir() / "base.obj");
  const MakeHumanProxy proxy = ReadMakeHumanProxy(MakeHumanDir() / "proxymeshes/proxy741.proxy");
  const ObjMesh obj = ReadObj(MakeHumanDir() / "proxymeshes" / proxy.obj_file);
  const auto mapped = ProxyVertexPositions(proxy, base.all_vertices);
  ASSERT_EQ(mapped.size(), obj.vertices.size());
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < mapped.size(); ++i) shift += mapped[i] - obj.vertices[i];
  shift /= static_cast<double>(mapped.size());
  double sum = 0.0, worst = 0.0, residual = 0.0;
  for (std::size_t i = 0; i < mapped.size(); ++i) {
    const double d = (mapped[i] - obj.vertices[i]).norm();
    sum += d;
    worst = std::max(worst, d);
    residual += (mapped[i] - obj.vertices[i] - shift).norm();
  }
  residual /= static_cast<double>(mapped.size());
  std::printf("proxy741 .obj vs mapping [dm]: mean %.3f, max %.3f, mean shift (%.3f %.3f %.3f), "
              "residual after the shift %.3f\n",
              sum / mapped.size(), worst, shift.x(), shift.y(), shift.z(), residual);
  // The .obj stores an older reference shape, ~0.44 dm lower (measured: mean 0.54 dm, max 0.91 dm).
  EXPECT_LT(sum / mapped.size(), 0.7);
  EXPECT_LT(worst, 1.2);
  EXPECT_LT(residual, 0.35);
  EXPECT_LT(std::abs(shift.x()), 0.01);  // left-right symmetric either way
}

TEST(MakeHumanRealData, MissingFilesAreIoErrorsNamingThePath) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const fs::path dir = testing::MakeTempDir();
  try {
    LoadMakeHumanBody(Options("cmu_mb", "", 0, dir));
    FAIL();
  } catch (const IoError& error) {
    EXPECT_NE(std::string(error.what()).find("base.obj"), std::string::npos);
  }
  try {
    LoadMakeHumanBody(Options("nosuchrig"));
    FAIL();
  } catch (const IoError& error) {
    EXPECT_NE(std::string(error.what()).find("nosuchrig.mhskel"), std::string::npos);
  }
  try {
    LoadMakeHumanBody(Options("cmu_mb", "nosuchproxy"));
    FAIL();
  } catch (const IoError& error) {
    EXPECT_NE(std::string(error.what()).find("nosuchproxy.proxy"), std::string::npos);
  }
}

// Garbage and truncated files: a typed Error or success, never a crash (run under ASan too).
template <typename F>
void ExpectNoCrash(F f) {
  try {
    f();
  } catch (const Error&) {
  }
}

TEST(MakeHumanRealData, TruncatedAndGarbageFilesNeverCrash) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const fs::path dir = testing::MakeTempDir();
  const fs::path path = dir / "f";
  struct Case {
    std::string file;
    int cuts;
    std::function<void()> read;
  };
  const std::vector<Case> cases = {
      {"rigs/cmu_mb.mhskel", 40, [&] { ReadMakeHumanRig(path); }},
      {"proxymeshes/proxy741.proxy", 40, [&] { ReadMakeHumanProxy(path); }},
      {"proxymeshes/proxy741.obj", 40, [&] { ReadObj(path); }},
      {"base.obj", 8, [&] { ReadMakeHumanBaseMesh(path); }},
      {"rigs/default_weights.mhw", 8, [&] { ReadMakeHumanWeights(path); }},
  };
  RandomStream random(17);
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    const std::string text = ReadFileToString(MakeHumanDir() / c.file);
    for (int i = 1; i < c.cuts; ++i) {
      const std::size_t cut = text.size() * i / c.cuts;
      WriteText(path, text.substr(0, cut));
      if (c.file.find(".mhskel") != std::string::npos || c.file.find(".mhw") != std::string::npos) {
        // A truncated JSON document is always malformed, and the error names the file.
        ExpectParseError(c.read, {path.string()});
      } else {
        ExpectNoCrash(c.read);
      }
    }
    for (int trial = 0; trial < 20; ++trial) {
      std::string garbage = text.substr(0, std::min<std::size_t>(text.size(), 4000));
      for (int k = 0; k < 40; ++k)
        garbage[random.Index(garbage.size())] = static_cast<char>(random.Bits() & 0xFF);
      WriteText(path, garbage);
      ExpectNoCrash(c.read);
      std::string bytes(500, '\0');
      for (char& b : bytes) b = static_cast<char>(random.Bits() & 0xFF);
      WriteText(path, bytes);
      ExpectNoCrash(c.read);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Binding MakeHuman onto a CMU subject's ASF skeleton (body/skin_binding.h) and posing it.

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

Eigen::Vector3d ClosestOnSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                 const Eigen::Vector3d& x, double* u_out = nullptr) {
  const double u = (x - a).dot(b - a) / (b - a).squaredNorm();
  if (u_out) *u_out = u;
  return a + std::clamp(u, 0.0, 1.0) * (b - a);
}

// Largest and smallest ratio of a posed to a rest edge length over all triangle edges.
std::pair<double, double> EdgeRatioRange(const std::vector<Eigen::Vector3f>& rest,
                                         const std::vector<Eigen::Vector3f>& posed,
                                         const std::vector<Eigen::Vector3i>& triangles) {
  double worst = 1.0, least = 1.0;
  for (const Eigen::Vector3i& t : triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      const double r0 = (rest[a] - rest[b]).norm();
      if (r0 <= 1e-7) continue;
      const double ratio = (posed[a] - posed[b]).norm() / r0;
      worst = std::max(worst, ratio);
      least = std::min(least, ratio);
    }
  return {worst, least};
}

class MakeHumanOnCmu : public ::testing::TestWithParam<std::string> {};

TEST_P(MakeHumanOnCmu, LimbsFollowTheAsfBonesAndWalkingStretchesLittle) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const std::string proxy = GetParam();
  const BodyModel source = LoadMakeHumanBody(Options("cmu_mb", proxy));
  const AsfData asf = ReadAsf(testing::SharedDataFile("cmu_asf_amc/07-walk.asf"));
  const Motion motion = ReadAmc(testing::SharedDataFile("cmu_asf_amc/07_05-walk.amc"), asf);
  const Skeleton& target = asf.skeleton;

  auto start = std::chrono::steady_clock::now();
  SkinBindingSummary summary;
  const BodyModel bound = BindSkinToSkeleton(source, target, {}, &summary);
  std::printf("[%s] bind: %.3f s, %zu joints matched, girth %.3f, max branch residual %.3f m (%s)\n",
              proxy.c_str(), Seconds(start), summary.matched.size(), summary.girth_scale,
              summary.max_branch_residual_m, summary.max_branch_residual_joint.c_str());
  EXPECT_EQ(summary.matched.size(), 29u);  // all but LHipJoint/RHipJoint (no H-Anim row)
  std::vector<std::string> merged = summary.merged_source_joints;
  std::sort(merged.begin(), merged.end());
  EXPECT_EQ(merged, (std::vector<std::string>{"LHipJoint", "RHipJoint"}));
  EXPECT_GT(summary.girth_scale, 0.85);
  EXPECT_LT(summary.girth_scale, 1.2);
  EXPECT_LT(summary.max_branch_residual_m, 0.08);
  bound.Validate();
  EXPECT_EQ(bound.skin.NumVertices(), source.skin.NumVertices());
  EXPECT_EQ(bound.bind_frame, target.RestFrame());

  // At the target rest pose (T-pose) the limbs lie along the target bones: strongly weighted
  // vertices sit at limb-radius distance from their bone segment, spread along all of it, and
  // their distance is the source's times the girth scale (one-bone maps are exact for them).
  const auto target_joints = ComputeJointPositions(target, target.RestFrame());
  const auto source_joints = ComputeJointPositions(source.skeleton, source.bind_frame);
  const SkinWeights& w = bound.skin.weights;
  const SkinWeights& ws = source.skin.weights;
  for (const char* limb : {"lfemur", "ltibia", "lhumerus", "lradius", "rfemur", "rtibia",
                           "rhumerus", "rradius"}) {
    SCOPED_TRACE(limb);
    const int k = target.JointIndex(limb);
    const int child = target.Children(k).at(0);
    const int j = source.skeleton.JointIndex(
        summary.matched[std::find_if(summary.matched.begin(), summary.matched.end(),
                                     [&](const auto& m) { return m.second == limb; }) -
                        summary.matched.begin()]
            .first);
    const int js_child = source.skeleton.Children(j).at(0);
    double sum_t = 0.0, sum_s = 0.0;
    int n = 0, along = 0;
    for (int v = 0; v < bound.skin.NumVertices(); ++v) {
      float weight = 0.0f;  // the source (file) weight: the bound weights are smoothed
      for (int e = ws.offsets[v]; e < ws.offsets[v + 1]; ++e)
        if (ws.joints[e] == j) weight = ws.weights[e];
      if (weight < 0.8f) continue;
      double u = 0.0;
      const Eigen::Vector3d x = bound.skin.vertices[v].cast<double>();
      sum_t += (x - ClosestOnSegment(target_joints[k], target_joints[child], x, &u)).norm();
      along += u > -0.1 && u < 1.1;
      const Eigen::Vector3d xs = source.skin.vertices[v].cast<double>();
      sum_s += (xs - ClosestOnSegment(source_joints[j], source_joints[js_child], xs)).norm();
      ++n;
    }
    ASSERT_GE(n, proxy.empty() ? 100 : 4);
    const double mean_t = sum_t / n;
    std::printf("[%s] %-8s %5d vertices, mean distance to bone %.3f m (source %.3f m)\n",
                proxy.c_str(), limb, n, mean_t, sum_s / n);
    EXPECT_GT(mean_t, 0.02);
    EXPECT_LT(mean_t, 0.10);
    EXPECT_NEAR(mean_t, summary.girth_scale * sum_s / n, 0.1 * mean_t);
    EXPECT_GT(along, 0.95 * n);
  }
  // The hands reach the ASF hands: vertices of the hand joints are near the target's hand.
  for (const char* side : {"l", "r"}) {
    const int hand = target.JointIndex(std::string(side) + "hand");
    const int wrist = target.JointIndex(std::string(side) + "wrist");
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    int n = 0;
    for (int v = 0; v < bound.skin.NumVertices(); ++v) {
      int best = w.offsets[v];
      for (int e = best; e < w.offsets[v + 1]; ++e)
        if (w.weights[e] > w.weights[best]) best = e;
      const int jb = w.joints[best];
      if (jb == hand || jb == wrist || target.joint(jb).parent == hand) {
        mean += bound.skin.vertices[v].cast<double>();
        ++n;
      }
    }
    ASSERT_GT(n, 5);
    mean /= n;
    std::printf("[%s] %s hand: %d vertices, centroid %.3f m from the ASF %shand joint\n",
                proxy.c_str(), side, n, (mean - target_joints[hand]).norm(), side);
    EXPECT_LT((mean - target_joints[hand]).norm(), 0.08);
  }
  // The arms are raised to the T-pose: the left hand centroid is far out on +X at shoulder height.
  const auto [rest_max, rest_min] = EdgeRatioRange(source.skin.vertices, bound.skin.vertices,
                                                   bound.skin.triangles);
  std::printf("[%s] binding: edge length / source edge in [%.3f, %.3f] (girth %.3f)\n",
              proxy.c_str(), rest_min, rest_max, summary.girth_scale);
  // Raising the A-pose arms to the T-pose stretches the armpit crease (measured: base mesh
  // [0.32, 3.26], proxy741 [0.37, 2.19] with the default 3 cm weight smoothing).
  EXPECT_LT(rest_max, 3.5);
  EXPECT_GT(rest_min, 0.25);

  // Walk: pose every frame of 07_05 by LBS; no triangle edge stretches past 3x its rest length.
  const SkinningModel model(bound);
  SkinningScratch scratch(model);
  double worst = 1.0, least = 1.0, worst_100 = 0.0;
  int worst_frame = -1;
  start = std::chrono::steady_clock::now();
  for (int f = 0; f < motion.NumFrames(); ++f) {
    PoseSkin(model, motion.frames.row(f).transpose(), &scratch);
    const auto [hi, lo] = EdgeRatioRange(bound.skin.vertices, scratch.vertices, bound.skin.triangles);
    if (hi > worst) {
      worst = hi;
      worst_frame = f;
    }
    least = std::min(least, lo);
    if (f == 100) worst_100 = hi;
  }
  std::printf("[%s] walk 07_05 (%d frames, %.3f s): max edge stretch %.3f (frame %d), frame 100 "
              "%.3f, min ratio %.3f\n",
              proxy.c_str(), motion.NumFrames(), Seconds(start), worst, worst_frame, worst_100,
              least);
  ASSERT_GT(motion.NumFrames(), 100);
  // The bar: no edge stretched past 3x (measured: base 2.06, proxy741 1.61). Lowering the arms
  // to the sides collapses the armpit crease LBS-style (measured min 0.13 / 0.30).
  EXPECT_LT(worst, 3.0);
  EXPECT_GT(least, 0.1);
  // Frame 100 moves the mesh with the skeleton: its centroid stays near the posed root.
  PoseSkin(model, motion.frames.row(100).transpose(), &scratch);
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3f& p : scratch.vertices) centroid += p.cast<double>();
  centroid /= static_cast<double>(scratch.vertices.size());
  EXPECT_LT((centroid - scratch.world_from_joint[0].translation()).norm(), 0.25);
}

INSTANTIATE_TEST_SUITE_P(BaseAndProxy, MakeHumanOnCmu, ::testing::Values("", "proxy741"),
                         [](const auto& info) {
                           return info.param.empty() ? std::string("base") : info.param;
                         });

TEST(MakeHumanRealData, DistanceWeightsMostlyAgreeWithTheFileWeights) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  const BodyModel body = LoadMakeHumanBody(Options());
  SkinMesh skin = body.skin;
  skin.weights = {};
  const auto start = std::chrono::steady_clock::now();
  AssignWeightsByDistance(body.skeleton, body.bind_frame, &skin);
  const double seconds = Seconds(start);
  auto dominant = [](const SkinWeights& w, int v) {
    int best = w.offsets[v];
    for (int e = best; e < w.offsets[v + 1]; ++e)
      if (w.weights[e] > w.weights[best]) best = e;
    return w.joints[best];
  };
  const Skeleton& s = body.skeleton;
  int same = 0, adjacent = 0;
  std::map<std::pair<std::string, std::string>, int> confusion;
  for (int v = 0; v < skin.NumVertices(); ++v) {
    double sum = 0.0;
    for (int e = skin.weights.offsets[v]; e < skin.weights.offsets[v + 1]; ++e)
      sum += skin.weights.weights[e];
    ASSERT_NEAR(sum, 1.0, 1e-5);
    ASSERT_LE(skin.weights.offsets[v + 1] - skin.weights.offsets[v], 4);
    const int a = dominant(skin.weights, v), b = dominant(body.skin.weights, v);
    same += a == b;
    if (a != b) ++confusion[{s.joint(b).name, s.joint(a).name}];
    adjacent += a == b || s.joint(a).parent == b || s.joint(b).parent == a ||
                (s.joint(a).parent >= 0 && s.joint(a).parent == s.joint(b).parent);
  }
  const double n = skin.NumVertices();
  std::vector<std::pair<int, std::pair<std::string, std::string>>> sorted;
  for (const auto& [k, c] : confusion) sorted.emplace_back(c, k);
  std::sort(sorted.rbegin(), sorted.rend());
  for (int i = 0; i < std::min<int>(3, static_cast<int>(sorted.size())); ++i)
    std::printf("  file %s -> distance %s: %d vertices\n", sorted[i].second.first.c_str(),
                sorted[i].second.second.c_str(), sorted[i].first);
  std::printf("distance weights (%.3f s): dominant joint = file's for %.1f%% of vertices, "
              "= or adjacent for %.1f%%\n", seconds, 100 * same / n, 100 * adjacent / n);
  // Measured 67.8% / 88.7%: the face below the skull-base joint goes to the neck, and MakeHuman's
  // short finger bones lose the finger tips to the palm bone.
  EXPECT_GT(same, 0.6 * n);
  EXPECT_GT(adjacent, 0.85 * n);
}

}  // namespace
}  // namespace markerless
