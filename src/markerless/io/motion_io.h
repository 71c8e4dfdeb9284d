// Reading and writing a skeleton + motion in any supported file format, chosen by extension.
//
// Inputs:  {X.bvh}               BVH (bvh.h)
//          {S.asf, M.amc}        ASF skeleton + AMC motion, in either order (asf_amc.h)
//          {S.asf}               the ASF skeleton in its rest pose: one frame of zeros
// Outputs: {X.bvh}               BVH
//          {S.asf, M.amc}        ASF + AMC; a skeleton ASF cannot hold is first made compatible
//                                (ToIdentityRest where translation channels sit under a rest
//                                rotation, then ToAsfCompatible: connector joints), so the written
//                                files give the same joint world positions at every frame
//          {S.asf}               the skeleton only, made compatible the same way
//          {M.amc}               the motion only, for a skeleton that ASF can hold as it is (an
//                                AMC only makes sense with the ASF of its skeleton, e.g. the one
//                                the motion was read with); InvalidInputError otherwise
// Everything in memory is metres and radians (skeleton.h). AMC has no frame rate: a motion read
// from ASF/AMC has frame_time 1/120 s (the CMU rate).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "markerless/body/skeleton.h"
#include "markerless/body/skeleton_convert.h"
#include "markerless/geometry/rotation.h"
#include "markerless/io/asf_amc.h"

namespace markerless {

struct MotionReadOptions {
  double bvh_metres_per_unit = 0.0;  // metres per BVH file unit; 0: detect (bvh.h)
};

// What ReadMotionFiles found besides the skeleton and motion.
struct MotionSourceInfo {
  std::string format;                     // "bvh", "asf+amc" or "asf"
  double bvh_metres_per_unit = 0.0;       // BVH input: the unit used (given or detected)
  std::optional<AsfUnits> asf_units;      // ASF input: the file's units
};

struct MotionWriteOptions {
  double bvh_metres_per_unit = 0.01;               // BVH output unit (default centimetres)
  EulerOrder bvh_rotation_order = EulerOrder::ZYX();  // BVH rotation channel order
  AsfUnits asf_units;                              // ASF/AMC output units (default CMU's)
};

// Reads one of the input combinations above; InvalidInputError for any other combination, and the
// readers' IoError/ParseError for unreadable or malformed files.
SkeletonMotion ReadMotionFiles(const std::vector<std::filesystem::path>& inputs,
                               const MotionReadOptions& options = {},
                               MotionSourceInfo* info = nullptr);

// Writes one of the output combinations above. Every output is rendered in memory first and
// written with WriteFileAtomically, so invalid input writes no file at all.
void WriteMotionFiles(const std::vector<std::filesystem::path>& outputs, const Skeleton& skeleton,
                      const Motion& motion, const MotionWriteOptions& options = {});

// The skeleton and motion that WriteMotionFiles writes to ASF/AMC: unchanged if IsAsfCompatible,
// else converted as described above; InvalidInputError (with IsAsfCompatible's reason) if it
// still cannot be held, e.g. for joint names with spaces.
SkeletonMotion MakeAsfWritable(const Skeleton& skeleton, const Motion& motion);

}  // namespace markerless
