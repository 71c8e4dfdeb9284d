// Binding a skin to a skeleton of other proportions, and skin weights from bone distances.
//
// BindSkinToSkeleton re-targets a skinned body (e.g. the MakeHuman mesh, A-pose) onto a target
// skeleton in its rest pose (e.g. a CMU subject's ASF skeleton, T-pose). Bones are matched by
// canonical (H-Anim) joint name (joint_map.h). Each matched source joint j (target joint k) gets an
// affine map A_j(x) = M_j x + t_j, and every skin vertex moves to
//
//   x' = sum_j w_j A_j(x)        (w = the source skin weights, unmatched joints merged into their
//                                 nearest matched ancestor; like linear blend skinning)
//
// A_j is built from matched point pairs: the joint origin, the origins of its nearest matched
// descendants (whose targets descend from k), and for a leaf its end site.
//   - One bone (exactly one descendant or end site, both bones >= min_bone_length_m): the bone
//     segment maps exactly onto the target's: with d = the source bone direction, R the smallest
//     rotation taking d onto the target direction, s = target/source length,
//       M_j = R (s d d^T + g (I - d d^T)),   t_j = head_t - M_j head_s,
//     so the head and tail land on the target's, and the cross-section scales by g.
//   - Otherwise (branch joints: pelvis, chest, wrist; degenerate bones): a similarity with the
//     rotation R of the nearest matched ancestor (identity for the root), M_j = g R, and t_j the
//     least-squares translation over the joint's point pairs (their centroids coincide).
//   - A leaf bone (its end site as the tail) uses s = g unless stretch_leaves: end sites are no
//     measured joints (MakeHuman's toe bone is 2 cm, a CMU toe 6 cm).
//   g is the girth scale: options.girth_scale, or automatically the ratio of summed target to
//   source lengths of the non-leaf one-bone maps (overall stature).
// The blend weights w used for x' (and, with smooth_skin_weights, the result's skin weights) are
// first smoothed over the mesh (Jacobi iterations of w_i <- w_i / 2 + mean of the neighbours' w / 2, about
// 2 (smoothing_radius / median edge)^2 of them): where the skin weights change fast (armpits,
// the ball of the foot) neighbouring maps disagree and blending alone would tear triangles;
// regions weighted to one bone keep its map exactly.
// Rest frames: vertices and joints are taken at source.bind_frame and at target's rest frame
// (zeros); the result is bound at target rest. Joint frame orientations (ASF axes) do not matter:
// skinning uses world_from_joint(q) world_from_joint(bind)^-1.
// Units: metres. Requires both skeletons' naming conventions to be detected (joint_map.h).
#pragma once

#include <Eigen/Core>

#include <string>
#include <utility>
#include <vector>

#include "markerless/body/body_model.h"
#include "markerless/body/skeleton.h"

namespace markerless {

struct SkinBindingOptions {
  double girth_scale = 0.0;        // cross-section scale g; 0 = automatic (stature ratio)
  double min_bone_length_m = 0.01; // shorter source or target bones use the similarity map
  int max_influences = 0;          // keep each vertex's largest weights after re-indexing (0 = all)
  bool stretch_leaves = false;     // scale leaf bones to the target's end sites (else by g)
  double smoothing_radius_m = 0.03;  // spread blend-weight jumps over ~this (0 = off), see above
  bool smooth_skin_weights = true;   // the result's skin weights are the smoothed ones too
                                     // (weights under 1% dropped); else the source's, re-indexed

  // Empty when the options are valid, else what is wrong.
  std::string Check() const;
};

struct SkinBindingSummary {
  std::vector<std::pair<std::string, std::string>> matched;  // (source joint, target joint)
  std::vector<std::string> merged_source_joints;  // unmatched source joints with skin weight
  std::vector<std::string> unweighted_target_joints;  // target joints that got no weight
  double girth_scale = 1.0;        // g used
  // Largest |A_j(p) - p'| over the point pairs (p, p') of the similarity maps: how far the
  // branch maps miss the target joints [m] (the one-bone maps are exact).
  double max_branch_residual_m = 0.0;
  std::string max_branch_residual_joint;
  int smoothing_iterations = 0;    // blend-weight smoothing iterations run
};

// Re-targets `source` onto `target` (see the file comment). Result: a BodyModel over `target`
// (bind_frame = target rest, layout = all channels, name = source.name + "_on_target"), the same
// triangles, weights re-indexed to target joints and normalised. Throws InvalidInputError when a
// convention is not detected, fewer than 2 joints match, or a weighted source joint has no matched
// ancestor (e.g. an unmatched root).
BodyModel BindSkinToSkeleton(const BodyModel& source, const Skeleton& target,
                             const SkinBindingOptions& options = {},
                             SkinBindingSummary* summary = nullptr);

struct DistanceWeightOptions {
  double falloff_m = 0.03;       // w_j = exp(-((d_j - d_min) / falloff)^2)
  double cutoff_m = 0.08;        // ignore bones farther than d_min + cutoff
  int max_influences = 4;        // largest weights kept per vertex
  bool use_normals = true;       // a bone counts only if the vertex faces away from it (see below)
  double min_facing_cosine = -0.2;  // ... i.e. n . (v - q) >= this * |v - q|

  std::string Check() const;
};

// Skin weights from distances to the skeleton's bones at the frame `bind_frame`: the bones of
// joint j are the segments from its origin to each of its bone tips (Skeleton::BoneTips; a point
// when it has none). d_j = distance from the vertex to the nearest of them, d_min = min_j d_j;
//   w_j ∝ exp(-((d_j - d_min) / falloff)^2)   for d_j <= d_min + cutoff,
// the max_influences largest kept and normalised. With use_normals, a bone whose nearest point q
// lies in front of the surface (n . (v - q) < min_facing_cosine |v - q|, n the area-weighted vertex
// normal) is skipped — the arm for a vertex on the side of the chest — unless every bone is.
// Overwrites skin->weights; vertices are in the skeleton's world frame at bind_frame [m].
void AssignWeightsByDistance(const Skeleton& skeleton, const Eigen::Ref<const Eigen::VectorXd>& bind_frame,
                             SkinMesh* skin, const DistanceWeightOptions& options = {});

}  // namespace markerless
