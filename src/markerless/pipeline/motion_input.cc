#include "markerless/pipeline/motion_input.h"

#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/require.h"

namespace markerless {

std::vector<std::filesystem::path> MotionInput::Files() const {
  MARKERLESS_REQUIRE(!motion.empty(), "no motion given (--motion M.bvh, or --motion M.amc "
                                    "--skeleton S.asf)");
  const std::string extension = LowerExtension(motion);
  if (extension == ".bvh") {
    MARKERLESS_REQUIRE(skeleton.empty(),
                     "--skeleton '{}' is not used with a BVH motion (the BVH has its own "
                     "skeleton); leave it out",
                     skeleton.string());
    return {motion};
  }
  if (extension == ".amc") {
    MARKERLESS_REQUIRE(LowerExtension(skeleton) == ".asf",
                     "the AMC motion '{}' needs its ASF skeleton (--skeleton S.asf)",
                     motion.string());
    return {skeleton, motion};
  }
  MARKERLESS_THROW(InvalidInputError, "--motion '{}' is neither a .bvh nor an .amc file",
                   motion.string());
}

std::string MotionInput::Description() const {
  return skeleton.empty() ? motion.string() : skeleton.string() + " + " + motion.string();
}

SkeletonMotion ReadMotionInput(const MotionInput& input, MotionSourceInfo* info) {
  return ReadMotionFiles(input.Files(), {.bvh_metres_per_unit = input.bvh_metres_per_unit}, info);
}

}  // namespace markerless
