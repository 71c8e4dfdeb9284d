// `markerless convert`: motions between ASF/AMC and BVH (and BVH -> BVH, ASF/AMC -> ASF/AMC).
// RunConvert (convert_command.cc) only maps flags onto ConvertOptions; ConvertMotionImpl does the
// work and is what tests call.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace markerless {

struct ConvertOptions {
  std::vector<std::filesystem::path> inputs;   // {X.bvh}, {S.asf, M.amc} or {S.asf} (motion_io.h)
  std::vector<std::filesystem::path> outputs;  // {X.bvh}, {S.asf, M.amc}, {S.asf} or {M.amc}
  double bvh_scale = 0.0;           // metres per input BVH unit; 0: detect from the skeleton size
  std::string out_unit = "cm";      // BVH output unit: m, cm, mm, inch or cmu (1/0.45 inch)
  std::string rotation_order = "ZYX";  // BVH output rotation channel order, e.g. ZYX, XYZ
  std::string frames;               // "A:B": frames A..B-1 (0-based, half-open; A or B may be
                                    // left out); empty: all frames
};

struct ConvertSummary {
  int num_frames = 0;    // frames written
  int num_joints = 0;    // joints of the written skeleton
  int num_channels = 0;  // values per frame
  double seconds = 0.0;  // duration of the written motion, num_frames * frame_time
  double frame_time = 0.0;
  std::vector<std::filesystem::path> outputs;
  std::string ToString() const;  // one line for the terminal
};

// Splits the command's file list: the first file is an input, and so is a second one when the
// first is .asf and the second .amc; the rest are outputs. InvalidInputError when nothing is
// left for output.
void SplitConvertPaths(const std::vector<std::string>& files, ConvertOptions* options);

// Metres per unit of a --out-unit name; InvalidInputError for an unknown name.
double MetresPerUnitFromName(const std::string& name);

// [first, last) frame range from "A:B" for a motion of num_frames frames; InvalidInputError for
// a malformed or empty range or one beyond the motion.
std::pair<int, int> ParseFrameRange(const std::string& text, int num_frames);

// Reads the inputs, cuts the frame range and writes the outputs (all or nothing: an error writes
// no output file). Throws markerless::Error subclasses.
ConvertSummary ConvertMotionImpl(const ConvertOptions& options);

}  // namespace markerless
