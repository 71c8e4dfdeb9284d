// Motion conversion (`markerless convert`): between ASF/AMC and BVH (and BVH -> BVH, ASF/AMC ->
// ASF/AMC), optionally cutting a frame range. Every output is written atomically and replaced
// only with overwrite; an error writes no output file.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace markerless {

struct ConvertOptions {
  std::filesystem::path motion;     // M.bvh or M.amc; empty: the --skeleton ASF's rest pose
  std::filesystem::path skeleton;   // S.asf of an AMC motion (or alone: its rest pose, one frame)
  std::vector<std::filesystem::path> outputs;  // {X.bvh}, {S.asf, M.amc}, {S.asf} or {M.amc}
  bool overwrite = false;           // replace existing output files
  double bvh_scale = 0.0;           // metres per input BVH unit; 0: detect from the skeleton size
  std::string out_unit = "cm";      // BVH output unit: m, cm, mm, inch or cmu (1/0.45 inch)
  std::string rotation_order = "ZYX";  // BVH output rotation channel order, e.g. ZYX, XYZ
  std::string frames;               // frames to keep (option_values.h: N, A:B inclusive, A:, :B);
                                    // empty: all frames

  // False (with the reason in *why) for no output, a negative or non-finite bvh_scale, an
  // unknown unit or rotation order.
  bool Check(std::string* why = nullptr) const;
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

// Metres per unit of a --out-unit name; InvalidInputError for an unknown name.
double MetresPerUnitFromName(const std::string& name);

// Reads the inputs, cuts the frame range and writes the outputs (all or nothing: an error writes
// no output file). InvalidInputError for bad options, existing outputs without overwrite, a
// motion input that is not --motion M.bvh / --motion M.amc --skeleton S.asf / --skeleton S.asf;
// the readers' and writers' errors otherwise.
ConvertSummary ConvertMotion(const ConvertOptions& options);

}  // namespace markerless
