// Triangle-mesh import through Assimp (glTF 2.0 .gltf/.glb, FBX, COLLADA .dae, OBJ and the other
// formats Assimp reads), and a plain OBJ writer.
//
// Output frame and units: the returned BodyModel is Y-up, in metres. The file's unit and up axis
// are honoured unless overridden (MeshImportOptions):
//   glTF  metres, +Y up (by the glTF spec)
//   FBX   GlobalSettings UnitScaleFactor (centimetres per unit) and UpAxis / UpAxisSign
//   COLLADA <asset><unit meter> and <up_axis> (Assimp applies them to the root node)
//   OBJ and others: no unit in the file, taken as metres, +Y up.
// A file whose up axis is +Z is brought to +Y up by (x, y, z) -> (x, z, -y), i.e. Rx(-90 deg), so
// a Z-up file whose body faces -Y faces +Z afterwards.
//
// Skin: the bones named by the file's skin (plus the nodes on the paths between them and their
// lowest common ancestor) become the Skeleton, parents before children, in the file's node order.
// Each joint sits at its bone's bind position, world_from_bone_bind = world_from_mesh_node *
// inverse(offset_matrix) (Assimp's offset matrix is the inverse bind matrix); joints that are not
// bones of any mesh take their node's scene pose. With keep_bone_orientations == false the joint
// frames are world-aligned (identity parent_from_joint_rest, offset_in_parent = difference of the
// world positions); with true, parent_from_joint_rest is the bones' relative bind rotation (scale
// removed by polar decomposition). Channels: root Tx Ty Tz Rx Ry Rz, other joints Rx Ry Rz, order
// ZYX, unbounded limits; bind_frame = the rest frame (zeros); layout = AllChannelsLayout.
// A leaf joint whose node has exactly one child node that is neither a bone nor a mesh holder nor
// a parent (a Blender/Maya "_end" tip node) gets that node's position as its end site.
// Vertices are world positions at the bind pose: world_from_mesh_node * vertex. Weights are taken
// from the file and normalised per vertex; a mesh without bones in a skinned file is bound rigidly
// to its nearest ancestor joint node (else the root joint). Without any skin (e.g. OBJ) the
// skeleton is empty and skin.weights is empty (offsets = {0}): the caller assigns weights later.
// All meshes of the file are merged into one skin; non-triangle primitives (points, lines) are
// dropped after triangulation.
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <vector>

#include "markerless/body/body_model.h"

namespace markerless {

// The up axis a mesh file is read with.
enum class FileUpAxis {
  kFromFile,  // the file's metadata (FBX UpAxis, COLLADA up_axis); +Y when it has none
  kPlusY,     // +Y is up: no rotation
  kPlusZ,     // +Z is up: rotated to +Y up by (x, y, z) -> (x, z, -y)
};

struct MeshImportOptions {
  // Metres per file unit. 0: from the file (glTF metres, FBX UnitScaleFactor / 100, COLLADA
  // <unit meter>, 1 for formats without units); > 0: this value replaces the file's unit.
  double metres_per_unit = 0.0;
  // Which axis of the file is up; the result is always +Y up.
  FileUpAxis up_axis = FileUpAxis::kFromFile;
  // Merge vertices with bitwise-equal positions and equal skin weights (importers split vertices
  // at normal / UV seams, and COLLADA, FBX and OBJ are de-indexed per face corner). Vertex order
  // is the order of first use.
  bool weld_vertices = true;
  // false: world-aligned joint frames; true: joint frames follow the bones' bind orientations.
  bool keep_bone_orientations = false;

  bool Check() const;  // true when metres_per_unit is finite and >= 0
};

// Imports a triangle mesh and, when present, its skin (see the file comment). The body's name is
// the file's stem. Throws IoError when the file cannot be read, ParseError (naming the file and
// Assimp's message, or the offending vertex / weight) when it is malformed, and InvalidInputError
// "<path> has no mesh" when it holds no triangles.
BodyModel ImportMesh(const std::filesystem::path& path, const MeshImportOptions& options = {});

// Writes a Wavefront OBJ ("v x y z" lines, then 1-based "f a b c" lines), atomically.
// Throws InvalidInputError when a triangle names a vertex out of range or a vertex is not finite.
void WriteObj(const std::filesystem::path& path, const std::vector<Eigen::Vector3f>& vertices,
              const std::vector<Eigen::Vector3i>& triangles);

}  // namespace markerless
