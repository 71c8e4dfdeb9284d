// The textual option values every pipeline takes, parsed in one place so that a value means the
// same in every command (README "The markerless tool"):
//
//   frame ranges  ""     every frame
//                 "N"    the first N frames
//                 "A:B"  frames A..B, BOTH ENDS INCLUDED (0-based frame indices)
//                 "A:"   frame A to the last frame;   ":B"  the first frame to frame B
//   image sizes   "WIDTHxHEIGHT" in pixels, e.g. 640x480
//   triples       "a,b,c" (three finite numbers)
//   world up      "y" or "z"
//
// A range is over the frames available (a motion's 0..n-1, a capture's 0..n-1, or the frames a
// result tracked): indices are absolute, and "the first / last frame" are the available ones.
#pragma once

#include <Eigen/Core>

#include <array>
#include <string>
#include <string_view>
#include <utility>

namespace markerless {

// Frames first..last, both included.
struct FrameRange {
  int first = 0;
  int last = -1;
  int Count() const { return last - first + 1; }
  bool operator==(const FrameRange&) const = default;
};

// Parses `spec` (file comment) over the available frames `available` (first <= last).
// InvalidInputError naming `flag` and the value for malformed text, N outside 1..count, or A, B
// outside the available frames or A > B.
FrameRange ParseFrameRange(const std::string& spec, FrameRange available,
                           std::string_view flag = "--frames");
// The same over frames 0..frame_count-1 (InvalidInputError when frame_count < 1).
FrameRange ParseFrameRange(const std::string& spec, int frame_count,
                           std::string_view flag = "--frames");

// "640x480" -> (640, 480); InvalidInputError naming `flag` for anything else (sizes 1..16384).
std::pair<int, int> ParseImageSize(const std::string& text, std::string_view flag = "--size");
// "a,b,c" -> three finite numbers; `what` names the flag in the error.
std::array<double, 3> ParseTriple(const std::string& text, const std::string& what);
// "y" -> +Y, "z" -> +Z; InvalidInputError naming `flag` otherwise.
Eigen::Vector3d ParseWorldUp(const std::string& text, std::string_view flag = "--rig-up");

}  // namespace markerless
