#include "markerless/pipeline/convert.h"

#include <fmt/format.h>

#include <cmath>
#include <utility>

#include "markerless/geometry/rotation.h"
#include "markerless/io/motion_io.h"
#include "markerless/pipeline/motion_input.h"
#include "markerless/pipeline/option_values.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/require.h"

namespace markerless {

std::string ConvertSummary::ToString() const {
  std::string targets;
  for (const std::filesystem::path& path : outputs) targets += " " + path.string();
  return fmt::format("wrote {} frames, {} joints, {} channels, {:.2f} s at {:.4g} fps:{}",
                     num_frames, num_joints, num_channels, seconds,
                     frame_time > 0 ? 1.0 / frame_time : 0.0, targets);
}

double MetresPerUnitFromName(const std::string& name) {
  if (name == "m") return 1.0;
  if (name == "cm") return 0.01;
  if (name == "mm") return 0.001;
  if (name == "inch") return 0.0254;
  if (name == "cmu") return 0.0254 / 0.45;
  MARKERLESS_THROW(InvalidInputError, "unknown unit '{}' (expected m, cm, mm, inch or cmu)", name);
}

bool ConvertOptions::Check(std::string* why) const {
  const auto fail = [why](std::string message) {
    if (why) *why = std::move(message);
    return false;
  };
  if (!(std::isfinite(bvh_scale) && bvh_scale >= 0.0))
    return fail(fmt::format("--bvh-scale must be >= 0 (0: detect), got {}", bvh_scale));
  if (outputs.empty()) return fail("no output file given (--out)");
  try {
    MetresPerUnitFromName(out_unit);
  } catch (const InvalidInputError& error) {
    return fail(error.what());
  }
  if (!EulerOrder::FromString(rotation_order))
    return fail(fmt::format(
        "--rotation-order '{}' is not three distinct axis letters (e.g. ZYX, XYZ)",
        rotation_order));
  return true;
}

ConvertSummary ConvertMotion(const ConvertOptions& options) {
  if (std::string why; !options.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  MotionWriteOptions write;
  write.bvh_metres_per_unit = MetresPerUnitFromName(options.out_unit);
  write.bvh_rotation_order = *EulerOrder::FromString(options.rotation_order);
  // The input: --motion (with --skeleton for AMC), or --skeleton S.asf alone (its rest pose).
  std::vector<std::filesystem::path> inputs;
  if (options.motion.empty()) {
    MARKERLESS_REQUIRE(LowerExtension(options.skeleton) == ".asf",
                     "no motion given: --motion M.bvh, --motion M.amc --skeleton S.asf, or "
                     "--skeleton S.asf alone (its rest pose)");
    inputs = {options.skeleton};
  } else {
    inputs = MotionInput{.motion = options.motion, .skeleton = options.skeleton}.Files();
  }
  for (const std::filesystem::path& path : options.outputs)
    if (std::filesystem::exists(path) && !options.overwrite)
      MARKERLESS_THROW(InvalidInputError, "{} exists; pass --overwrite to replace it",
                       path.string());

  MotionSourceInfo info;
  SkeletonMotion data =
      ReadMotionFiles(inputs, {.bvh_metres_per_unit = options.bvh_scale}, &info);
  if (info.asf_units) write.asf_units = *info.asf_units;  // ASF -> ASF keeps the file's units
  const FrameRange range = ParseFrameRange(options.frames, data.motion.NumFrames());
  if (range.Count() != data.motion.NumFrames()) {
    FrameMatrix cut = data.motion.frames.middleRows(range.first, range.Count());
    data.motion.frames = std::move(cut);
  }
  WriteMotionFiles(options.outputs, data.skeleton, data.motion, write);

  ConvertSummary summary;
  summary.num_frames = data.motion.NumFrames();
  summary.num_joints = data.skeleton.NumJoints();
  summary.num_channels = data.skeleton.NumChannels();
  summary.frame_time = data.motion.frame_time;
  summary.seconds = data.motion.NumFrames() * data.motion.frame_time;
  summary.outputs = options.outputs;
  return summary;
}

}  // namespace markerless
