// MakeHuman (CC0) assets as a skinned BodyModel: the base mesh (base.obj), the rigs (*.mhskel),
// the skin weights (default_weights.mhw) and the low-poly proxies (*.proxy + *.obj).
//
// File conventions (makehuman/SOURCE.txt):
//   - Units are decimetres; Y up; the body faces +Z and its left side is +X (left-arm and
//     left-leg bones ".L" / "Left*" have x > 0). These are the CMU data's axes (humanoid.h), so no
//     rotation is applied: the loader only scales by 0.1 to metres. The origin is the mesh's own
//     (about the navel height of the A-pose body: y from -0.817 m at the soles to 0.849 m at the
//     top of the head), NOT the floor.
//   - The rest pose is MakeHuman's A-pose (arms about 45 degrees down).
//   - base.obj holds 19158 vertices; the "body" group is the skin (13380 vertices 0..13379, quads);
//     the other groups are helper geometry (joint-* cubes whose vertices define the rig joints).
//   - A rig joint "<name>" is the mean of the base vertices listed in the .mhskel "joints" table.
//   - default_weights.mhw gives weights for the 163-bone default rig over all 19158 base vertices;
//     another rig's bone takes the summed weights of the default bones in its "weights_reference"
//     (or, absent that, "reference") list; default bones no rig bone names give their weights to
//     the rig bone that takes their nearest named default-rig ancestor. Weights are normalised
//     per vertex (the file's sums are 0.95..1.06 on the body).
//   - A proxy vertex is   p = w0 b[i0] + w1 b[i1] + w2 b[i2] + S d,   S = diag(sx, sy, sz),
//     with b the base vertices, (i, w, d) its .proxy "verts" line and s_axis = |b[v1] - b[v2]|_axis
//     / den from the "x_scale v1 v2 den" lines (1 when absent). A one-id line means weight 1 and no
//     offset. The proxy's faces come from its .obj (its stored vertex positions are ignored: they
//     are an older reference shape, ~4.4 cm lower). Proxy skin weights are the same blend of the
//     base vertices' normalised weights (the blend may extrapolate: negative results are clipped
//     before normalising).
//   - Checked on the shipped files: the body group is closed (every edge shared by two faces) and
//     its quads are counter-clockwise seen from outside (signed volume +55 dm^3); the proxies
//     share that winding.
//
// Errors: a missing/unreadable file -> IoError naming the path; malformed content -> ParseError
// "path:line: ..." (line 0 when the problem is not on one line, e.g. a missing JSON key, which is
// then named).
#pragma once

#include <Eigen/Core>

#include <array>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "markerless/body/body_model.h"

namespace markerless {

// A polygon mesh as read from an OBJ file (positions and faces only; texture/normal indices dropped).
struct ObjMesh {
  struct Face {
    std::vector<int> vertices;  // 0-based indices into `vertices`, file order
    int group = -1;             // index into `groups`; -1 before any "g" line
  };
  std::vector<Eigen::Vector3d> vertices;  // file units and axes
  std::vector<Face> faces;
  std::vector<std::string> groups;        // group names in order of first appearance

  std::optional<int> FindGroup(const std::string& name) const;
};

// Reads "v" and "f" lines (and "g"); other statements are ignored. Faces need >= 3 vertices;
// negative (relative) indices are resolved. ParseError names file, line and the bad token.
ObjMesh ReadObj(const std::filesystem::path& path);

// Fan-triangulates faces (v0, v_k, v_k+1), keeping their winding. Only faces of `group` when >= 0.
std::vector<Eigen::Vector3i> TriangulateObjFaces(const ObjMesh& mesh, int group = -1);

// The MakeHuman base mesh split into the skin ("body" group) and the full vertex list.
struct MakeHumanBaseMesh {
  std::vector<Eigen::Vector3d> all_vertices;      // every base.obj vertex [dm], file axes
  std::vector<int> body_vertex_ids;               // skin vertex i = all_vertices[body_vertex_ids[i]]
  std::vector<Eigen::Vector3i> body_triangles;    // over skin vertex indices, counter-clockwise
                                                  // from outside
};

// Reads base.obj keeping the "body" group (ParseError line 0 if there is none). Skin vertices are
// the vertices the group uses, in increasing base index (0..13379 for the shipped file).
MakeHumanBaseMesh ReadMakeHumanBaseMesh(const std::filesystem::path& path);

struct MakeHumanBone {
  std::string name;
  std::string parent;      // "" for a root bone
  std::string head_joint;  // joint names in MakeHumanRig::joints
  std::string tail_joint;
  double roll = 0.0;       // [rad] (Blender bone roll; informational)
  std::vector<std::string> reference;          // default-rig bones this bone corresponds to
  std::vector<std::string> weights_reference;  // default-rig bones whose weights it takes
};

struct MakeHumanRig {
  std::string name;                                 // the file's "name"
  std::vector<MakeHumanBone> bones;                 // parents before children (file key order
                                                    // otherwise)
  std::map<std::string, std::vector<int>> joints;   // joint name -> base.obj vertex ids
  std::string weights_file;                         // "weights_file" ("" when absent)

  std::optional<int> FindBone(const std::string& name) const;
  // Mean of the joint's base vertices (file units). InvalidInputError for an unknown joint.
  Eigen::Vector3d JointPosition(const std::string& joint,
                                const std::vector<Eigen::Vector3d>& base_vertices) const;
};

// Reads a .mhskel JSON file. ParseError for bad JSON (with its line), missing/mistyped keys
// (named, e.g. "bones.LeftArm.head"), unknown parents/joints, cycles, negative vertex ids.
MakeHumanRig ReadMakeHumanRig(const std::filesystem::path& path);

// Bone name -> (base vertex id, weight) list, as in a .mhw file.
using MakeHumanWeights = std::map<std::string, std::vector<std::pair<int, double>>>;

// Reads a .mhw JSON file ({"weights": {bone: [[vertex, weight], ...]}}). ParseError for bad
// JSON, negative ids, non-finite or negative weights.
MakeHumanWeights ReadMakeHumanWeights(const std::filesystem::path& path);

// Per-vertex weights over the rig's bones (indices into rig.bones), for base vertices
// 0..num_vertices-1, unnormalised: see the file comment for the mapping from the default rig.
// For the default rig itself pass default_rig == rig. Vertices without weight get an empty row.
SkinWeights RigVertexWeights(const MakeHumanRig& rig, const MakeHumanRig& default_rig,
                             const MakeHumanWeights& default_weights, int num_vertices);

struct MakeHumanProxy {
  struct VertexRef {
    std::array<int, 3> base_vertex = {0, 0, 0};
    std::array<double, 3> weight = {1.0, 0.0, 0.0};
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // [dm] before scaling
  };
  struct ScaleRef {
    int vertex_a = 0;
    int vertex_b = 0;
    double denominator = 1.0;  // [dm]
  };
  std::string name;
  std::string obj_file;                          // relative to the .proxy file
  std::array<std::optional<ScaleRef>, 3> scale;  // x, y, z
  std::vector<VertexRef> vertices;               // one per proxy .obj vertex
};

// Reads a .proxy text file (keywords it does not use are skipped).
MakeHumanProxy ReadMakeHumanProxy(const std::filesystem::path& path);

// Proxy vertex positions on the given base vertices (file units); InvalidInputError when a
// reference is outside base_vertices.
std::vector<Eigen::Vector3d> ProxyVertexPositions(const MakeHumanProxy& proxy,
                                                  const std::vector<Eigen::Vector3d>& base_vertices);

struct MakeHumanBodyOptions {
  std::filesystem::path data_dir;  // the makehuman folder (contains base.obj, rigs/, proxymeshes/)
  std::string rig = "cmu_mb";      // "cmu_mb" (31 CMU-named bones), "default" (163), "game_engine"
  std::string proxy;               // "" = the 13380-vertex base body; "proxy741", "male1591",
                                   // "female1605"
  int max_influences = 0;          // keep each vertex's largest weights (0 = keep all)
};

// The skinned body in metres, file axes (Y up, facing +Z, left = +X), bound at its rest pose:
//   skeleton: one joint per rig bone, named as the bone, at the bone head; identity rest
//     rotations (joint frames aligned with the world); the root (the parentless bone) has channels
//     Tx Ty Tz Rx Ry Rz, every other joint Rx Ry Rz, rotation_order ZYX, unbounded limits;
//     leaves get end_site = tail - head. bind_frame = rest (zeros), layout = all channels.
//   skin: the base body or the proxy, weights normalised (and pruned if asked).
// name: "makehuman_<rig>" or "makehuman_<rig>_<proxy>".
BodyModel LoadMakeHumanBody(const MakeHumanBodyOptions& options);

}  // namespace markerless
