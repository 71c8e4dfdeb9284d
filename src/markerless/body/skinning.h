// Linear blend skinning (skeletal subspace deformation), the hot path of every likelihood
// evaluation.
//
// For a frame q, vertex v with bind position v0 (skeleton world frame, metres) and normalised
// weights w_i over joints i moves to
//
//   v(q) = (sum_i w_i T_i(q)) v0,   T_i(q) = world_from_joint_i(q) * world_from_joint_i(bind)^-1
//
// (4x4 homogeneous rigid transforms; world_from_joint from forward kinematics, kinematics.h).
// T_i(q) is the joint's "skinning matrix" world_from_bind_i: it maps a point of the bind-pose
// mesh that moves rigidly with joint i to its posed position.
//
// Model/data split (Pinocchio style): a SkinningModel is built once from a BodyModel and is
// read-only afterwards, so one instance is shared by all threads; each thread owns a
// SkinningScratch. After the first call on a scratch, PoseSkin and ComputeSkinNormals allocate
// nothing. Arithmetic is single precision except forward kinematics (double).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/StdVector>

#include <span>
#include <vector>

#include "markerless/body/body_model.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skeleton.h"

namespace markerless {

// A homogeneous float transform [R t; 0 0 0 1] (the padded last row keeps vector loads aligned).
using SkinningMatrices = std::vector<Eigen::Matrix4f, Eigen::aligned_allocator<Eigen::Matrix4f>>;

// Vertices grouped by their number of influences K, so that the inner loops have a fixed trip
// count; within a group vertices keep mesh order (sequential writes).
struct SkinningGroup {
  int num_influences = 0;        // K
  std::vector<int> vertex;       // mesh index of each vertex of the group
  std::vector<int> joints;       // K per vertex
  std::vector<float> weights;    // K per vertex, summing to 1
  std::vector<Eigen::Vector4f, Eigen::aligned_allocator<Eigen::Vector4f>> bind_position;  // (v0, 1)

  int NumVertices() const { return static_cast<int>(vertex.size()); }
};

// The read-only part: skeleton, inverse bind transforms, weights laid out for speed, triangles.
class SkinningModel {
 public:
  // Copies what it needs from `body` (validated; weights renormalised per vertex).
  explicit SkinningModel(const BodyModel& body);

  const Skeleton& skeleton() const { return skeleton_; }
  int NumVertices() const { return num_vertices_; }
  int NumJoints() const { return skeleton_.NumJoints(); }
  const std::vector<Eigen::Vector3i>& triangles() const { return triangles_; }
  // joint_from_world at the bind pose, per joint: world_from_joint_i(bind)^-1 as [R t].
  const std::vector<Eigen::Matrix<float, 3, 4>>& bind_inverse() const { return bind_inverse_; }
  const std::vector<SkinningGroup>& groups() const { return groups_; }

 private:
  Skeleton skeleton_;
  int num_vertices_ = 0;
  std::vector<Eigen::Vector3i> triangles_;
  std::vector<Eigen::Matrix<float, 3, 4>> bind_inverse_;
  std::vector<SkinningGroup> groups_;
};

// The per-thread part. Default-constructed scratch is sized on the first call; the
// constructor from a model sizes it up front.
struct SkinningScratch {
  SkinningScratch() = default;
  explicit SkinningScratch(const SkinningModel& model);

  JointTransforms world_from_joint;     // FK of the last frame, per joint
  SkinningMatrices world_from_bind;     // T_i(q) per joint
  std::vector<Eigen::Vector3f> vertices;  // posed vertices [m], mesh order
  std::vector<Eigen::Vector3f> normals;   // unit vertex normals (ComputeSkinNormals only)
};

// FK + LBS: fills scratch->world_from_joint, world_from_bind and vertices for `frame`
// (skeleton.NumChannels() values; limits are not checked). Allocation-free after the first call.
void PoseSkin(const SkinningModel& model, const Eigen::Ref<const Eigen::VectorXd>& frame,
              SkinningScratch* scratch);

// LBS alone from given joint transforms (e.g. computed by the caller): fills world_from_bind
// and vertices. scratch->world_from_joint is not read.
void SkinFromJointTransforms(const SkinningModel& model, const JointTransforms& world_from_joint,
                             SkinningScratch* scratch);

// The skinning matrices alone: world_from_bind[i] = T_i(q) from world_from_joint (resized to the
// model's joints). SkinFromJointTransforms = this + the vertices.
void ComputeSkinningMatrices(const SkinningModel& model, const JointTransforms& world_from_joint,
                             SkinningMatrices* world_from_bind);

// Some of a model's vertices, skinned on their own (SkinSubset): e.g. the vertices that the joints
// moving in one annealing layer can move (track/incremental_energy.h). Subset vertex k is mesh
// vertex vertices[k]; it gets exactly the bits SkinFromJointTransforms gives that vertex (same
// influences in the same order, same arithmetic).
class SkinningSubset {
 public:
  SkinningSubset() = default;
  // InvalidInputError for an index outside the model's vertices.
  SkinningSubset(const SkinningModel& model, std::span<const int> vertices);

  int NumVertices() const { return num_vertices_; }
  // As SkinningModel::groups(), with SkinningGroup::vertex = the subset index.
  const std::vector<SkinningGroup>& groups() const { return groups_; }

 private:
  int num_vertices_ = 0;
  std::vector<SkinningGroup> groups_;
};

// (*vertices)[k] = the posed subset vertex k (resized to subset.NumVertices()), from skinning
// matrices computed by ComputeSkinningMatrices (or PoseSkin) for the subset's model.
void SkinSubset(const SkinningSubset& subset, const SkinningMatrices& world_from_bind,
                std::vector<Eigen::Vector3f>* vertices);

// Area-weighted vertex normals of scratch->vertices (outward for a counter-clockwise mesh):
//   n_v = normalise(sum over triangles t at v of (b - a) x (c - a)).
// A vertex of no (or only degenerate) triangles gets (0, 0, 0). Allocation-free after the first
// call.
void ComputeSkinNormals(const SkinningModel& model, SkinningScratch* scratch);

}  // namespace markerless
