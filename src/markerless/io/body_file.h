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

#include <filesystem>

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

}  // namespace markerless
