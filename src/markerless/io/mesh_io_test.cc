#include "markerless/io/mesh_io.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/kinematics.h"
#include "markerless/io/body_file.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/random.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

// A one-triangle COLLADA file with the given <asset> block.
std::string ColladaTriangle(const std::string& asset) {
  return R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset>)" +
         asset + R"(</asset>
  <library_geometries>
    <geometry id="g" name="g"><mesh>
      <source id="g-pos"><float_array id="g-pos-array" count="9">0 0 0 100 0 0 0 0 200</float_array>
        <technique_common><accessor source="#g-pos-array" count="3" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common></source>
      <vertices id="g-vtx"><input semantic="POSITION" source="#g-pos"/></vertices>
      <triangles count="1"><input semantic="VERTEX" source="#g-vtx" offset="0"/><p>0 1 2</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes><visual_scene id="s" name="s">
    <node id="n" name="n"><instance_geometry url="#g"/></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
)";
}

void ExpectVertices(const BodyModel& body, const std::vector<Eigen::Vector3f>& expected) {
  ASSERT_EQ(body.skin.NumVertices(), static_cast<int>(expected.size()));
  for (std::size_t v = 0; v < expected.size(); ++v)
    EXPECT_LT((body.skin.vertices[v] - expected[v]).norm(), 1e-6)
        << "vertex " << v << ": " << body.skin.vertices[v].transpose() << " expected "
        << expected[v].transpose();
}

// COLLADA Z_UP with <unit meter="0.01">: raw (x, y, z) -> 0.01 * (x, z, -y) in Y-up metres.
TEST(MeshIo, ColladaUnitAndUpAxis) {
  const auto dir = testing::MakeTempDir();
  WriteText(dir / "zup_cm.dae",
            ColladaTriangle(R"(<unit name="centimeter" meter="0.01"/><up_axis>Z_UP</up_axis>)"));
  const BodyModel body = ImportMesh(dir / "zup_cm.dae");
  ExpectVertices(body, {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}});
  EXPECT_EQ(body.skin.NumTriangles(), 1);
  EXPECT_EQ(body.skeleton.NumJoints(), 0);
  EXPECT_TRUE(body.skin.weights.joints.empty());
  EXPECT_EQ(body.name, "zup_cm");

  MeshImportOptions metres;  // the unit replaced: the file's numbers are metres
  metres.metres_per_unit = 1.0;
  ExpectVertices(ImportMesh(dir / "zup_cm.dae", metres), {{0, 0, 0}, {100, 0, 0}, {0, 200, 0}});
  MeshImportOptions y_up;  // the up axis replaced: no rotation
  y_up.up_axis = FileUpAxis::kPlusY;
  ExpectVertices(ImportMesh(dir / "zup_cm.dae", y_up), {{0, 0, 0}, {1, 0, 0}, {0, 0, 2}});

  WriteText(dir / "yup_m.dae", ColladaTriangle(R"(<unit meter="1"/><up_axis>Y_UP</up_axis>)"));
  ExpectVertices(ImportMesh(dir / "yup_m.dae"), {{0, 0, 0}, {100, 0, 0}, {0, 0, 200}});
  MeshImportOptions z_up;
  z_up.up_axis = FileUpAxis::kPlusZ;
  z_up.metres_per_unit = 0.001;
  ExpectVertices(ImportMesh(dir / "yup_m.dae", z_up), {{0, 0, 0}, {0.1f, 0, 0}, {0, 0.2f, 0}});
}

TEST(MeshIo, ObjUnitsAndUpAxisOptions) {
  const auto dir = testing::MakeTempDir();
  WriteText(dir / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 0 1\nf 1 2 3\n");
  ExpectVertices(ImportMesh(dir / "tri.obj"), {{0, 0, 0}, {1, 0, 0}, {0, 0, 1}});
  MeshImportOptions options;
  options.up_axis = FileUpAxis::kPlusZ;
  options.metres_per_unit = 0.1;
  ExpectVertices(ImportMesh(dir / "tri.obj", options), {{0, 0, 0}, {0.1f, 0, 0}, {0, 0.1f, 0}});
  options.metres_per_unit = -1.0;
  EXPECT_FALSE(options.Check());
  EXPECT_THROW(ImportMesh(dir / "tri.obj", options), InvalidInputError);
}

// WriteObj -> ImportMesh gives the same mesh; OBJ groups (meshes) are merged.
TEST(MeshIo, WriteObjRoundTripAndGroupsMerge) {
  const auto dir = testing::MakeTempDir();
  const BodyModel body = MakeCylinderBody(MakeSampleHumanoid());
  WriteObj(dir / "cylinders.obj", body.skin.vertices, body.skin.triangles);
  MeshImportOptions options;
  options.weld_vertices = false;
  const BodyModel unwelded = ImportMesh(dir / "cylinders.obj", options);
  EXPECT_EQ(unwelded.skin.NumVertices(), 3 * body.skin.NumTriangles());  // one per face corner
  const BodyModel imported = ImportMesh(dir / "cylinders.obj");
  EXPECT_EQ(imported.skin.NumTriangles(), body.skin.NumTriangles());
  EXPECT_TRUE(imported.skin.weights.joints.empty());
  EXPECT_EQ(imported.skeleton.NumJoints(), 0);
  // Each imported triangle is an original triangle (same corner positions, same order); Assimp's
  // fast_atof is not correctly rounded, so positions agree to a float ulp or so.
  double worst = 0.0;
  for (int t = 0; t < body.skin.NumTriangles(); ++t)
    for (int k = 0; k < 3; ++k)
      worst = std::max(worst, (imported.skin.vertices[imported.skin.triangles[t][k]] -
                               body.skin.vertices[body.skin.triangles[t][k]])
                                  .cast<double>()
                                  .norm());
  EXPECT_LT(worst, 1e-6);

  WriteText(dir / "groups.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nv 6 5 5\nv 5 6 5\n"
            "g first\nf 1 2 3\ng second\nf 4 5 6\nf 4 6 5\n");
  const BodyModel groups = ImportMesh(dir / "groups.obj");
  EXPECT_EQ(groups.skin.NumVertices(), 6);
  EXPECT_EQ(groups.skin.NumTriangles(), 3);
}

TEST(MeshIo, WriteObjRejectsBadInput) {
  const auto dir = testing::MakeTempDir();
  EXPECT_THROW(WriteObj(dir / "bad.obj", {{0, 0, 0}, {1, 0, 0}}, {{0, 1, 2}}), InvalidInputError);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(WriteObj(dir / "nan.obj", {{0, 0, 0}, {1, nan, 0}, {0, 1, 0}}, {{0, 1, 2}}),
               InvalidInputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.obj"));
  EXPECT_FALSE(std::filesystem::exists(dir / "nan.obj"));
}

// A skinned glTF (written by SaveBody) imports with joints at the bind positions, world-aligned
// or with the bind orientations kept; skinning at the rest frame reproduces the bind mesh.
TEST(MeshIo, SkinnedGltfJointsAtBindPose) {
  const auto dir = testing::MakeTempDir();
  BodyModel body = MakeCylinderBody(MakeSampleHumanoid());
  SaveBody(dir / "cylinders.glb", body);
  const std::vector<Eigen::Vector3d> expected =
      ComputeJointPositions(body.skeleton, body.bind_frame);
  for (bool keep : {false, true}) {
    SCOPED_TRACE(keep);
    MeshImportOptions options;
    options.keep_bone_orientations = keep;
    const BodyModel imported = ImportMesh(dir / "cylinders.glb", options);
    ASSERT_EQ(imported.skeleton.NumJoints(), body.skeleton.NumJoints());
    EXPECT_EQ(imported.skeleton.joint(0).channels.size(), 6u);
    EXPECT_EQ(imported.skeleton.joint(1).channels.size(), 3u);
    EXPECT_EQ(imported.layout.Size(), imported.skeleton.NumChannels());
    const std::vector<Eigen::Vector3d> actual =
        ComputeJointPositions(imported.skeleton, imported.bind_frame);
    for (int j = 0; j < body.skeleton.NumJoints(); ++j)
      EXPECT_LT(
          (actual[imported.skeleton.JointIndex(body.skeleton.joint(j).name)] - expected[j]).norm(),
          1e-5);
    for (int j = 0; j < imported.skeleton.NumJoints(); ++j)
      EXPECT_TRUE(imported.skeleton.joint(j).parent_from_joint_rest.isIdentity(keep ? 1e-5 : 0.0));
    EXPECT_EQ(imported.skin.vertices, body.skin.vertices);
    EXPECT_EQ(imported.skin.weights.NumVertices(), body.skin.NumVertices());
  }
}

TEST(MeshIo, MakeHumanBaseObj) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  MeshImportOptions options;
  options.metres_per_unit = 0.1;  // MakeHuman's base mesh is in decimetres
  const BodyModel body = ImportMesh(testing::SharedDataFile("makehuman/base.obj"), options);
  std::fprintf(stderr, "base.obj: %d vertices, %d triangles\n", body.skin.NumVertices(),
               body.skin.NumTriangles());
  // Assimp's OBJ importer makes one vertex per face corner (and one mesh per group); welding by
  // position gives back the file's 19158 vertices. 18486 quads -> 36972 triangles.
  EXPECT_EQ(body.skin.NumVertices(), 19158);
  EXPECT_EQ(body.skin.NumTriangles(), 2 * 18486);
  EXPECT_TRUE(body.skin.weights.joints.empty());
  EXPECT_EQ(body.skeleton.NumJoints(), 0);
  Eigen::Vector3f low = body.skin.vertices[0], high = low;
  for (const Eigen::Vector3f& v : body.skin.vertices)
    low = low.cwiseMin(v), high = high.cwiseMax(v);
  std::fprintf(stderr, "base.obj extent [m]: x %.3f..%.3f y %.3f..%.3f z %.3f..%.3f\n", low.x(),
               high.x(), low.y(), high.y(), low.z(), high.z());
  // Y-up, about 1.7 m tall with the helper geometry (the body group spans y -0.817 .. 0.849).
  EXPECT_NEAR(high.y(), 0.849, 0.01);
  EXPECT_GT(high.y() - low.y(), 1.6);
  EXPECT_LT(high.y() - low.y(), 1.8);
  EXPECT_LT(high.x() - low.x(), high.y() - low.y());
}

// ---------------------------------------------------------------------------------------------
// Bad input.

TEST(MeshIo, MissingEmptyAndMeshlessFiles) {
  const auto dir = testing::MakeTempDir();
  EXPECT_THROW(ImportMesh(dir / "missing.obj"), IoError);
  for (const char* name : {"empty.obj", "empty.dae", "empty.glb", "empty.fbx"}) {
    WriteText(dir / name, "");
    try {
      ImportMesh(dir / name);
      ADD_FAILURE() << name << " imported";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
  WriteText(dir / "points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  try {
    ImportMesh(dir / "points.obj");
    ADD_FAILURE() << "points.obj imported";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("points.obj"), std::string::npos) << e.what();
  }
  WriteText(dir / "nomesh.dae", R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit meter="1"/><up_axis>Y_UP</up_axis></asset>
  <library_visual_scenes><visual_scene id="s"><node id="n" name="n"/></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
)");
  try {
    ImportMesh(dir / "nomesh.dae");
    ADD_FAILURE() << "nomesh.dae imported";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("nomesh.dae has no mesh"), std::string::npos) << e.what();
  }
}

TEST(MeshIo, NanVertexIsNamed) {
  const auto dir = testing::MakeTempDir();
  WriteText(dir / "nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n");
  try {
    ImportMesh(dir / "nan.obj");
    ADD_FAILURE() << "nan.obj imported";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("nan.obj"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("vertex 1"), std::string::npos) << e.what();
  }
}

// Truncations and byte flips of real exports never crash the importer.
TEST(MeshIo, CorruptFilesNeverCrash) {
  const auto dir = testing::MakeTempDir();
  const BodyModel body = MakeCylinderBody(MakeSampleHumanoid());
  SaveBody(dir / "body.glb", body);
  WriteObj(dir / "body.obj", body.skin.vertices, body.skin.triangles);
  WriteText(dir / "body.dae", ColladaTriangle(R"(<unit meter="0.01"/><up_axis>Z_UP</up_axis>)"));
  RandomStream random(7, 6);
  int imported = 0, errors = 0;
  for (const char* name : {"body.glb", "body.obj", "body.dae"}) {
    const std::string original = ReadFileToString(dir / name);
    const std::filesystem::path corrupt = dir / (std::string("corrupt") + LowerExtension(name));
    for (int trial = 0; trial < 40; ++trial) {
      std::string bytes = original;
      if (trial % 2 == 0) {
        bytes.resize(random.Index(bytes.size()));
      } else {
        for (int f = 0; f < 3; ++f)
          bytes[random.Index(bytes.size())] = static_cast<char>(random.Index(256));
      }
      WriteText(corrupt, bytes);
      try {
        ImportMesh(corrupt);
        ++imported;
      } catch (const Error&) {
        ++errors;
      }
    }
  }
  std::fprintf(stderr, "corrupt meshes: %d imported, %d errors\n", imported, errors);
  EXPECT_EQ(imported + errors, 120);
  EXPECT_GT(errors, 0);
}

}  // namespace
}  // namespace markerless
