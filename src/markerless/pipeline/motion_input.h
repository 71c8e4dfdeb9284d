// The one motion-input syntax of every command: `--motion FILE` (a .bvh, or an .amc with
// `--skeleton FILE.asf`). A BVH carries its own skeleton, so --skeleton is then an error rather
// than silently ignored; an AMC without its ASF is an error.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "markerless/body/skeleton.h"
#include "markerless/io/motion_io.h"

namespace markerless {

struct MotionInput {
  std::filesystem::path motion;    // M.bvh or M.amc
  std::filesystem::path skeleton;  // S.asf for an AMC motion; empty for a BVH
  double bvh_metres_per_unit = 0;  // metres per BVH unit; 0: detect

  // The files ReadMotionFiles reads ({M.bvh} or {S.asf, M.amc}). InvalidInputError naming the
  // flags for an empty --motion, an extension other than .bvh / .amc, --skeleton with a BVH, or
  // an AMC without an .asf --skeleton.
  std::vector<std::filesystem::path> Files() const;
  // "M.bvh" or "S.asf + M.amc" (for provenance and messages).
  std::string Description() const;
};

// Reads the motion (Files()); the readers' IoError / ParseError for bad files.
SkeletonMotion ReadMotionInput(const MotionInput& input, MotionSourceInfo* info = nullptr);

}  // namespace markerless
