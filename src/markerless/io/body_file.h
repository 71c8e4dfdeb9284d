// A body model (skeleton, skin, DOF layout) saved as ONE glTF 2.0 file that other tools open:
// binary .glb, or .gltf text with its buffer embedded as a base64 data URI.
//
// What the file holds (little-endian, glTF conventions: metres, +Y up as the body itself):
//   nodes     one per joint, in joint order (node j = joint j), with TRS = the joint's
//             parent_from_joint at bind_frame (skeleton.h); a child node "<joint>_end" per end
//             site; last, the mesh node "<name>_mesh" with mesh 0 and skin 0.
//   mesh 0    one triangle primitive: POSITION and NORMAL (float VEC3; normals area-weighted),
//             indices (uint32), and JOINTS_k (uint16 VEC4) / WEIGHTS_k (float VEC4), k = 0, 1, ...
//             as many sets as the largest vertex's influence count needs (4 per set); each vertex
//             fills its slots with its weights in SkinWeights order, then zeros.
//   skin 0    joints = the joint nodes, inverseBindMatrices = inverse(world_from_joint) at
//             bind_frame (float MAT4).
//   asset.extras.markerless_body   everything needed to rebuild the BodyModel exactly: format
//             version, body name, per joint (name, parent, offset, rest rotation row-major,
//             channels, limits with null for an infinite bound, rotation order, end site),
//             bind_frame, and the DofLayout (dofs with name, joint, frame index, limits;
//             base_frame). Doubles are written with round-trip precision.
// Vertices, triangles and weights are float32 / uint32 in the buffers, so LoadBody(SaveBody(b))
// reproduces b exactly (weights of exactly 0 are dropped, as SkinWeights::AddVertex does).
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <string>
#include <vector>

#include "markerless/body/body_model.h"

namespace markerless {

// The version written into asset.extras.markerless_body.version; LoadBody reads versions <= it.
inline constexpr int kBodyFileVersion = 1;

// Saves `body` (which must pass BodyModel::Validate) as .glb or .gltf, chosen by the extension,
// atomically. Throws InvalidInputError for an invalid body or another extension, IoError when the
// file cannot be written.
void SaveBody(const std::filesystem::path& path, const BodyModel& body);

// Loads a body saved by SaveBody. A glTF without markerless_body extras, and any other mesh format
// (FBX, COLLADA, OBJ), is imported through ImportMesh with default options instead.
// Throws IoError for a missing or unreadable file, ParseError naming the file (and the JSON line,
// accessor or buffer) for a malformed one.
BodyModel LoadBody(const std::filesystem::path& path);

// A motion of the body for SaveAnimatedBody.
struct BodyAnimation {
  std::string name = "motion";  // the glTF animation's name
  double frame_rate_hz = 0;     // samples per second, > 0: sample k is at time k / frame_rate_hz
  // Skeleton frames (body.skeleton channel values, skeleton.h units), one per sample, >= 1.
  std::vector<Eigen::VectorXd> frames;
  // The rotation of a root node "world" above the skeleton: file axes from the body's world axes
  // (e.g. the Z-up calibration world of a capture turned to glTF's +Y up). Identity: none needed,
  // but the node is written all the same.
  Eigen::Matrix3d file_from_world = Eigen::Matrix3d::Identity();
  // Adds one node per evaluation joint, named "eval_<name>" (body/joint_map.h EvalJointName),
  // a child of the joint it moves with, at its fixed point in that joint's frame. Needs a skeleton
  // that names the evaluation joints (else InvalidInputError from MakeEvalJointSet).
  bool evaluation_points = true;
};

// Saves the body as SaveBody does, plus an animation: the mesh node and the "world" node (whose
// children are the skeleton's root joints) are the scene's roots; the animation holds, for every
// joint with channels, a rotation sampler (unit quaternions x, y, z, w, each on the side of the
// previous one so that LINEAR interpolation takes the short way) and, for joints with translation
// channels, a translation sampler, all LINEAR over one float time accessor (seconds). Joints
// without channels keep their bind-pose TRS. LoadBody reads the body back (the animation is
// ignored). InvalidInputError for a rate <= 0, no frames, a frame of the wrong size or with a
// non-finite value, a non-rotation file_from_world.
void SaveAnimatedBody(const std::filesystem::path& path, const BodyModel& body,
                      const BodyAnimation& animation);
// The bytes of the .glb file SaveAnimatedBody writes, in memory (e.g. to embed in a page).
std::string AnimatedBodyGlb(const BodyModel& body, const BodyAnimation& animation);

}  // namespace markerless
