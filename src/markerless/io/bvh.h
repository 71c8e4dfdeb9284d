// Biovision Hierarchy (BVH) motion files.
//
// Conventions of the files read and written here:
//  - Joint frames have no rest rotation (every joint frame is parallel to the world at rest);
//    OFFSET is the joint origin in its parent frame, in file units.
//  - "CHANNELS 3 Zrotation Yrotation Xrotation" means R = Rz Ry Rx (the leftmost listed channel is
//    the leftmost factor, rotation.h's order ZYX); with fewer than three rotation channels the order
//    is completed with the missing axes (their angle is 0). Any channel order is read.
//  - Position channels are added to OFFSET in the parent frame (skeleton.h's t(q)); written root
//    positions have OFFSET 0 0 0, so readers that take root positions as absolute agree.
//  - Angles in the file are degrees; Skeleton/Motion use radians and metres (skeleton.h).
#pragma once

#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>

#include "markerless/body/skeleton.h"
#include "markerless/geometry/rotation.h"

namespace markerless {

struct BvhReadOptions {
  // Metres per file unit; 0: detect from the rest-pose size of the skeleton (see ReadBvh).
  double metres_per_unit = 0.0;
};

struct BvhData {
  Skeleton skeleton;  // metres, radians, identity rest rotations
  Motion motion;
  double metres_per_unit = 1.0;  // the file unit used (given or detected)
};

// Detected unit, from the rest-pose extent E (largest side of the bounding box of all joints and end
// sites, in file units):  E in [1, 2.5]: metres; [17, 45]: CMU units (0.0254 / 0.45 m, 1/0.45 inch);
// [45, 100]: inches; [100, 250]: centimetres; [1000, 2500]: millimetres; else InvalidInputError
// asking for an explicit scale.
// Errors: IoError when the file cannot be read; ParseError "path:line: ..." naming the offending
// token for any malformed content (braces, keywords, channel names, counts, NaN/inf, missing MOTION).
BvhData ReadBvh(const std::filesystem::path& path, const BvhReadOptions& options = {});
// The same from the text of a file; path_for_messages only appears in error messages.
BvhData ParseBvh(const std::string& text, const std::string& path_for_messages,
                 const BvhReadOptions& options = {});

// The metres per unit that ReadBvh detects for a rest-pose extent (see above), if any.
std::optional<double> DetectBvhUnit(double extent_in_file_units);

struct BvhWriteOptions {
  double metres_per_unit = 0.01;               // file unit: centimetres
  EulerOrder rotation_order = EulerOrder::ZYX();  // order of every joint's rotation channels
  bool Check() const;  // metres_per_unit finite and > 0
};

// Writes HIERARCHY + MOTION. The root gets six channels (X/Y/Z position, then rotations in
// options.rotation_order); other joints three rotation channels (none if the joint has no channel)
// preceded by X/Y/Z position channels if they have translation channels. Values carry 10
// significant digits (joint positions reproduce to well under 1e-6 m). The skeleton is first
// converted with ToIdentityRest(skeleton, motion, options.rotation_order) (skeleton_convert.h): rest
// rotations are folded in, and rotations are re-expressed in that order where the joint's own order
// differs. Joints are written depth first (children in index order), which fixes the order of the
// channels on a motion line. InvalidInputError for a
// motion that does not fit the skeleton or holds non-finite values; the file version writes
// through WriteFileAtomically (no partial file on error).
void WriteBvh(const std::filesystem::path& path, const Skeleton& skeleton, const Motion& motion,
              const BvhWriteOptions& options = {});
void WriteBvh(std::ostream& out, const Skeleton& skeleton, const Motion& motion,
              const BvhWriteOptions& options = {});

}  // namespace markerless
