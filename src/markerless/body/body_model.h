// A body model: a skeleton plus a triangle-mesh skin bound to it with per-vertex weights, and the
// tracking DOF layout. Deformed by linear blend skinning (skinning.h).
//
// Frames and units: vertices are in the skeleton's world frame at the bind pose, in metres.
// Triangles are counter-clockwise seen from outside (outward normals by the right-hand rule).
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "markerless/body/dof_layout.h"
#include "markerless/body/skeleton.h"

namespace markerless {

// Sparse skin weights in compressed rows: the influences of vertex v are entries
// [offsets[v], offsets[v + 1]) of joints/weights. offsets.size() == NumVertices() + 1.
struct SkinWeights {
  std::vector<int> offsets = {0};
  std::vector<int> joints;     // joint index in the skeleton
  std::vector<float> weights;  // > 0

  int NumVertices() const { return static_cast<int>(offsets.size()) - 1; }
  // Appends the influences of the next vertex (zero weights are dropped).
  void AddVertex(const std::vector<std::pair<int, float>>& influences);
  // Scales each vertex's weights to sum to 1; throws InvalidInputError naming the first vertex
  // whose weights are all zero, negative or not finite.
  void Normalize();
  // Keeps each vertex's `max_influences` (>= 1, else InvalidInputError) largest weights; does not
  // renormalise (call Normalize afterwards).
  void Prune(int max_influences);
};

struct SkinMesh {
  std::vector<Eigen::Vector3f> vertices;   // bind pose, skeleton world frame [m]
  std::vector<Eigen::Vector3i> triangles;  // vertex indices, counter-clockwise from outside
  SkinWeights weights;                     // one row per vertex

  int NumVertices() const { return static_cast<int>(vertices.size()); }
  int NumTriangles() const { return static_cast<int>(triangles.size()); }
  // Throws InvalidInputError when indices are out of range, a vertex is not finite, or the
  // weights are malformed (offsets not 0 .. joints.size(), joints/weights of different sizes),
  // do not cover every vertex or name a joint outside [0, num_joints).
  void Validate(int num_joints) const;
};

struct BodyModel {
  std::string name;
  Skeleton skeleton;
  Eigen::VectorXd bind_frame;  // channel values of the pose the skin is bound in (usually rest)
  SkinMesh skin;
  DofLayout layout;            // the tracking state over this skeleton

  void Validate() const;
};

}  // namespace markerless
