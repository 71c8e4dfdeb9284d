#include "markerless/io/motion_io.h"

#include <sstream>

#include "markerless/io/bvh.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"

namespace markerless {
namespace {

// The paths with each extension, or an error naming what is accepted.
struct ByExtension {
  std::vector<std::filesystem::path> bvh, asf, amc, other;
};

ByExtension SortByExtension(const std::vector<std::filesystem::path>& paths) {
  ByExtension sorted;
  for (const std::filesystem::path& path : paths) {
    const std::string extension = LowerExtension(path);
    if (extension == ".bvh") sorted.bvh.push_back(path);
    else if (extension == ".asf") sorted.asf.push_back(path);
    else if (extension == ".amc") sorted.amc.push_back(path);
    else sorted.other.push_back(path);
  }
  return sorted;
}

std::string JoinPaths(const std::vector<std::filesystem::path>& paths) {
  std::string joined;
  for (const std::filesystem::path& path : paths) {
    if (!joined.empty()) joined += ' ';
    joined += path.string();
  }
  return joined.empty() ? "(none)" : joined;
}

bool NeedsIdentityRestForAsf(const Skeleton& skeleton) {
  for (int j = 1; j < skeleton.NumJoints(); ++j) {
    const Joint& joint = skeleton.joint(j);
    bool has_translation = false;
    for (DofType type : joint.channels) has_translation |= !IsRotation(type);
    if (has_translation &&
        (joint.parent_from_joint_rest - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-12)
      return true;
  }
  return false;
}

void WriteText(const std::filesystem::path& path, const std::string& text) {
  WriteFileAtomically(path, [&text](std::ostream& out) { out << text; });
}

}  // namespace

SkeletonMotion ReadMotionFiles(const std::vector<std::filesystem::path>& inputs,
                               const MotionReadOptions& options, MotionSourceInfo* info) {
  const ByExtension in = SortByExtension(inputs);
  MotionSourceInfo found;
  SkeletonMotion result;
  if (in.other.empty() && in.bvh.size() == 1 && in.asf.empty() && in.amc.empty()) {
    BvhData data = ReadBvh(in.bvh[0], {.metres_per_unit = options.bvh_metres_per_unit});
    found.format = "bvh";
    found.bvh_metres_per_unit = data.metres_per_unit;
    result.skeleton = std::move(data.skeleton);
    result.motion = std::move(data.motion);
  } else if (in.other.empty() && in.bvh.empty() && in.asf.size() == 1 && in.amc.size() <= 1) {
    AsfData asf = ReadAsf(in.asf[0]);
    if (in.amc.empty()) {
      found.format = "asf";
      result.motion.frames = FrameMatrix::Zero(1, asf.skeleton.NumChannels());
    } else {
      found.format = "asf+amc";
      result.motion = ReadAmc(in.amc[0], asf);
    }
    found.asf_units = asf.units;
    result.skeleton = std::move(asf.skeleton);
  } else {
    MARKERLESS_THROW(InvalidInputError,
                     "cannot read motion from '{}': give one .bvh file, an .asf and an .amc file, "
                     "or an .asf file alone (rest pose)",
                     JoinPaths(inputs));
  }
  if (info) *info = std::move(found);
  return result;
}

SkeletonMotion MakeAsfWritable(const Skeleton& skeleton, const Motion& motion) {
  std::string why;
  if (IsAsfCompatible(skeleton, &why)) return {skeleton, motion};
  SkeletonMotion converted = NeedsIdentityRestForAsf(skeleton) ? ToIdentityRest(skeleton, motion)
                                                               : SkeletonMotion{skeleton, motion};
  converted = ToAsfCompatible(converted.skeleton, converted.motion);
  if (!IsAsfCompatible(converted.skeleton, &why))
    MARKERLESS_THROW(InvalidInputError, "the skeleton cannot be written as ASF: {}", why);
  return converted;
}

void WriteMotionFiles(const std::vector<std::filesystem::path>& outputs, const Skeleton& skeleton,
                      const Motion& motion, const MotionWriteOptions& options) {
  const ByExtension out = SortByExtension(outputs);
  MARKERLESS_CHECK(motion.frames.cols() == skeleton.NumChannels(),
                   "the motion has {} values per frame, the skeleton {} channels",
                   motion.frames.cols(), skeleton.NumChannels());
  if (out.other.empty() && out.bvh.size() == 1 && out.asf.empty() && out.amc.empty()) {
    WriteBvh(out.bvh[0], skeleton, motion,
             {.metres_per_unit = options.bvh_metres_per_unit,
              .rotation_order = options.bvh_rotation_order});
    return;
  }
  if (out.other.empty() && out.bvh.empty() && out.asf.size() <= 1 && out.amc.size() <= 1 &&
      out.asf.size() + out.amc.size() >= 1) {
    SkeletonMotion writable;
    if (out.asf.empty()) {
      std::string why;
      if (!IsAsfCompatible(skeleton, &why))
        MARKERLESS_THROW(InvalidInputError,
                         "cannot write '{}' alone: its skeleton is not one an ASF file can hold "
                         "({}); write an .asf file with it",
                         out.amc[0].string(), why);
      writable = {skeleton, motion};
    } else {
      writable = MakeAsfWritable(skeleton, motion);
    }
    // Render everything first, so that an error writes no file.
    std::ostringstream asf_text, amc_text;
    if (!out.asf.empty()) WriteAsf(asf_text, writable.skeleton, options.asf_units);
    if (!out.amc.empty()) WriteAmc(amc_text, writable.skeleton, writable.motion, options.asf_units);
    if (!out.asf.empty()) WriteText(out.asf[0], asf_text.str());
    if (!out.amc.empty()) {
      try {
        WriteText(out.amc[0], amc_text.str());
      } catch (...) {
        // The .amc could not be written (e.g. its folder is missing): take back the .asf, so
        // that an error leaves no half of the pair behind.
        std::error_code ignored;
        if (!out.asf.empty()) std::filesystem::remove(out.asf[0], ignored);
        throw;
      }
    }
    return;
  }
  MARKERLESS_THROW(InvalidInputError,
                   "cannot write motion to '{}': give one .bvh file, an .asf and an .amc file, an "
                   ".asf file alone (skeleton) or an .amc file alone (for an ASF-compatible "
                   "skeleton)",
                   JoinPaths(outputs));
}

}  // namespace markerless
