#include "markerless/exe/convert_command.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdio>

#include "markerless/exe/commands.h"
#include "markerless/io/motion_io.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"

namespace markerless {
namespace {

// A non-negative integer filling all of `text`.
std::optional<int> ParseIndex(std::string_view text) {
  int value = -1;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || error != std::errc() || end != text.data() + text.size() || value < 0)
    return std::nullopt;
  return value;
}

}  // namespace

std::string ConvertSummary::ToString() const {
  std::string targets;
  for (const std::filesystem::path& path : outputs) targets += " " + path.string();
  return fmt::format("wrote {} frames, {} joints, {} channels, {:.2f} s at {:.4g} fps:{}",
                     num_frames, num_joints, num_channels, seconds,
                     frame_time > 0 ? 1.0 / frame_time : 0.0, targets);
}

void SplitConvertPaths(const std::vector<std::string>& files, ConvertOptions* options) {
  options->inputs.clear();
  options->outputs.clear();
  std::size_t num_inputs = files.empty() ? 0 : 1;
  if (files.size() >= 2 && LowerExtension(files[0]) == ".asf" && LowerExtension(files[1]) == ".amc")
    num_inputs = 2;
  for (std::size_t i = 0; i < files.size(); ++i)
    (i < num_inputs ? options->inputs : options->outputs).emplace_back(files[i]);
  if (options->outputs.empty())
    MARKERLESS_THROW(InvalidInputError,
                     "no output file: give the inputs (IN.bvh, or SKELETON.asf MOTION.amc, or "
                     "SKELETON.asf) followed by the outputs (OUT.bvh, or OUT.asf OUT.amc, ...)");
}

double MetresPerUnitFromName(const std::string& name) {
  if (name == "m") return 1.0;
  if (name == "cm") return 0.01;
  if (name == "mm") return 0.001;
  if (name == "inch") return 0.0254;
  if (name == "cmu") return 0.0254 / 0.45;
  MARKERLESS_THROW(InvalidInputError, "unknown unit '{}' (expected m, cm, mm, inch or cmu)", name);
}

std::pair<int, int> ParseFrameRange(const std::string& text, int num_frames) {
  if (text.empty()) return {0, num_frames};
  const std::size_t colon = text.find(':');
  std::optional<int> first = 0, last = num_frames;
  if (colon == std::string::npos) {
    first = std::nullopt;
  } else {
    const std::string_view a(text.data(), colon);
    const std::string_view b(text.data() + colon + 1, text.size() - colon - 1);
    if (!a.empty()) first = ParseIndex(a);
    if (!b.empty()) last = ParseIndex(b);
  }
  if (!first || !last)
    MARKERLESS_THROW(InvalidInputError,
                     "frame range '{}' is not of the form A:B (0-based, B excluded, e.g. 0:100, "
                     "120:, :50)",
                     text);
  if (*last > num_frames)
    MARKERLESS_THROW(InvalidInputError,
                     "frame range '{}' runs past the end of the motion: it has {} frames (0:{} is "
                     "all)",
                     text, num_frames, num_frames);
  if (*first >= *last)
    MARKERLESS_THROW(InvalidInputError,
                     "frame range '{}' selects no frames of a motion with {} frames (0:{} is all)",
                     text, num_frames, num_frames);
  return {*first, *last};
}

ConvertSummary ConvertMotionImpl(const ConvertOptions& options) {
  if (!(std::isfinite(options.bvh_scale) && options.bvh_scale >= 0.0))
    MARKERLESS_THROW(InvalidInputError, "--bvh-scale must be >= 0 (0: detect), got {}",
                     options.bvh_scale);
  if (options.outputs.empty()) MARKERLESS_THROW(InvalidInputError, "no output file given");
  MotionWriteOptions write;
  write.bvh_metres_per_unit = MetresPerUnitFromName(options.out_unit);
  const std::optional<EulerOrder> order = EulerOrder::FromString(options.rotation_order);
  if (!order)
    MARKERLESS_THROW(InvalidInputError,
                     "--rotation-order '{}' is not three distinct axis letters (e.g. ZYX, XYZ)",
                     options.rotation_order);
  write.bvh_rotation_order = *order;

  MotionSourceInfo info;
  SkeletonMotion data =
      ReadMotionFiles(options.inputs, {.bvh_metres_per_unit = options.bvh_scale}, &info);
  if (info.asf_units) write.asf_units = *info.asf_units;  // ASF -> ASF keeps the file's units
  const auto [first, last] = ParseFrameRange(options.frames, data.motion.NumFrames());
  if (first != 0 || last != data.motion.NumFrames()) {
    FrameMatrix cut = data.motion.frames.middleRows(first, last - first);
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

int RunConvert(int argc, char** argv) {
  CLI::App app(
      "Convert a motion between ASF/AMC and BVH (also BVH -> BVH and ASF/AMC -> ASF/AMC).\n"
      "Joint world positions are kept at every frame: BVH output folds ASF rest rotations into\n"
      "the motion; ASF output adds channel-less connector joints where BVH siblings start at\n"
      "different points. AMC files carry no frame rate (read as 120 fps).",
      "markerless convert");
  std::vector<std::string> files;
  ConvertOptions options;
  app.add_option("files", files,
                 "Inputs, then outputs: IN.bvh | SKELETON.asf MOTION.amc | SKELETON.asf (rest "
                 "pose), followed by OUT.bvh | OUT.asf OUT.amc | OUT.asf | OUT.amc (for an "
                 "ASF-compatible skeleton, e.g. the input one)")
      ->required()
      ->expected(-2);  // two or more
  app.add_option("--bvh-scale", options.bvh_scale,
                 "Metres per unit of an input BVH file; 0 detects it from the skeleton size "
                 "(m, CMU units, inch, cm or mm)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--out-unit", options.out_unit, "Length unit of an output BVH file")
      ->check(CLI::IsMember({"m", "cm", "mm", "inch", "cmu"}))
      ->capture_default_str();
  app.add_option("--rotation-order", options.rotation_order,
                 "Rotation channel order of an output BVH file, leftmost factor first "
                 "(ZYX: R = Rz Ry Rx, written 'Zrotation Yrotation Xrotation')")
      ->capture_default_str();
  app.add_option("--frames", options.frames,
                 "Frame range A:B to keep (0-based, B excluded; e.g. 0:240, 120:, :60); "
                 "default all");
  app.footer(
      "Examples:\n"
      "  markerless convert 07-walk.asf 07_05-walk.amc walk.bvh\n"
      "  markerless convert 131_01.bvh 131.asf 131_01.amc --frames 0:600\n"
      "  markerless convert walk.bvh walk_m.bvh --out-unit m --rotation-order XYZ");
  CLI11_PARSE(app, argc, argv);
  SplitConvertPaths(files, &options);
  const ConvertSummary summary = ConvertMotionImpl(options);
  std::printf("%s\n", summary.ToString().c_str());
  return 0;
}

}  // namespace markerless
