// Acclaim ASF (skeleton) and AMC (motion) files, as used by the CMU motion capture database.
//
// Units. ASF lengths are in file units with metres = value * 0.0254 / length_scale
// (":units length 0.45" means 1 unit = 1/0.45 inch); angles are degrees or radians (ASF
// ":units angle deg|rad", AMC ":DEGREES"/":RADIANS"; an AMC without either uses the ASF's unit).
// Everything returned is in metres and radians (skeleton.h).
//
// Mapping of ASF into a Skeleton (parent_from_joint = T(offset + t) * rest * R(q), skeleton.h):
//  - Joint 0 is "root"; every ASF bone becomes one joint, whose origin is the bone's START (the
//    end of its parent bone). Joints are stored parents before children, in :bonedata order
//    where that order allows it.
//  - "axis ax ay az XYZ" gives the bone frame C in world at rest. The letters name the order in
//    which the rotations are applied to a vector, first letter first, with the angles in letter
//    order: C = R_L2(a2) * R_L1(a1) * R_L0(a0); for XYZ, C = Rz(az) * Ry(ay) * Rx(ax). The root's
//    C comes from its "orientation" angles and "axis" letters.
//  - The bone vector is normalize(direction) * length (world axes, at rest).
//  - parent_from_joint_rest = C_parent^-1 * C; offset_in_parent = the parent bone's vector in the
//    parent frame, C_parent^-1 * direction_parent * length_parent (zero for the root's children:
//    the root bone has no length). The root's offset_in_parent is its "position".
//  - "dof rx ry rz" lists the channels in AMC value order and means "rotate about the first listed
//    axis first": rotation_order is the listing reversed (rx ry rz -> ZYX), completed with the
//    missing axes (which contribute no rotation). The root's "order TX TY TZ RX RY RZ" likewise.
//  - Translation dofs (tx ty tz) are expressed in the bone frame C (as in the Acclaim transform
//    C^-1 M C B); our t(q) is in the parent frame, so a non-root bone with translation dofs must
//    have the same axis as its parent (else ParseError). The root's translation is in world.
//  - A leaf bone's end_site is its bone vector in its own frame, C^-1 * direction * length
//    (none for a zero-length leaf).
//  - "limits (lo hi)" per dof go into Joint::limits (converted; "inf"/"-inf" allowed).
//  - The "l" (bone length) dof is not supported (ParseError). AMC carries no frame rate:
//    Motion::frame_time is left at 1/120 s (the CMU rate).
//
// Writing: WriteAsf writes any skeleton for which IsAsfCompatible is true so that reading it back
// gives the same joint world positions for any frame. The dofs of a joint are written
// translations first (in channel order), then rotations in the reverse of rotation_order, so the
// rotation order is kept; when a joint's channels are stored in another order, the re-read
// skeleton has them permuted (WriteAmc writes values in the written dof order, so ASF + AMC stay
// consistent). The root joint is always written as "root"; root limits are not representable in
// ASF and are dropped.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "markerless/body/skeleton.h"

namespace markerless {

// ASF units: metres = file_value * MetresPerUnit(); angles in degrees or radians.
struct AsfUnits {
  double length_scale = 0.45;  // ":units length": file units per inch (CMU: 0.45)
  bool degrees = true;         // ":units angle deg" (true) or "rad" (false)
  double MetresPerUnit() const { return 0.0254 / length_scale; }
};

struct AsfData {
  Skeleton skeleton;  // metres, radians, world = the file's axes (CMU: Y up)
  AsfUnits units;     // the file's units
  std::string name;   // ":name", empty if absent
};

// Reads an ASF file; IoError if unreadable, ParseError "path:line: ..." if malformed.
AsfData ReadAsf(const std::filesystem::path& path);
// Parses ASF text; path_for_messages only names the file in error messages.
AsfData ParseAsf(const std::string& text, const std::string& path_for_messages);

// Reads an AMC file for the skeleton of `asf` (bones are matched by name; each frame must give
// every bone that has dofs). Frame numbers must increase by one.
Motion ReadAmc(const std::filesystem::path& path, const AsfData& asf);
Motion ParseAmc(const std::string& text, const std::string& path_for_messages, const AsfData& asf);

// Writes the skeleton in the given units; InvalidInputError (naming the joint) unless
// IsAsfCompatible(skeleton). Files are written atomically.
void WriteAsf(const std::filesystem::path& path, const Skeleton& skeleton,
              const AsfUnits& units = {});
void WriteAsf(std::ostream& out, const Skeleton& skeleton, const AsfUnits& units = {});

// Writes ":FULLY-SPECIFIED", ":DEGREES" or ":RADIANS", then frames numbered 1..N, one line per
// joint with channels (joint order), values in the dof order WriteAsf writes. InvalidInputError
// unless the skeleton is ASF-compatible and every frame has NumChannels() finite values.
void WriteAmc(const std::filesystem::path& path, const Skeleton& skeleton, const Motion& motion,
              const AsfUnits& units = {});
void WriteAmc(std::ostream& out, const Skeleton& skeleton, const Motion& motion,
              const AsfUnits& units = {});

// Whether WriteAsf can represent the skeleton exactly: all children of a joint share one
// offset_in_parent (the parent's bone vector), a joint with children has no separate end site,
// the root's children have zero offset and the root no end site, non-root joints with
// translation channels have an identity rest rotation, joint names are single tokens that are
// not numbers (and not "root" except for joint 0), and limits have lower <= upper. If not, *why
// (when given) says which joint breaks it. Root limits are ignored (ASF has none; they are
// dropped).
bool IsAsfCompatible(const Skeleton& skeleton, std::string* why = nullptr);

// The order in which WriteAsf/WriteAmc write a joint's channels, as indices into
// joint.channels: translations in channel order, then rotations in reverse rotation_order.
std::vector<int> AsfDofOrder(const Joint& joint);

}  // namespace markerless
