// The overlay pipeline (`markerless overlay CAPTURE RESULT`, the demo, the experiment): draws a
// tracking result on the capture's camera images (eval/overlay.h): per camera and frame PNG
// overlays, a video per camera and a contact sheet of all views for chosen frames.
//
// Output folder (default RESULT/overlay; an existing one is replaced only with overwrite):
// <camera>/NNNNNN.png, <camera>.mp4, contact_sheet.png, staged in "<out>.partial" and renamed at
// the end, so a failure leaves the previous folder.
//
// Frame lists (--frames, --sheet-frames) name CAPTURE frame indices, each a tracked frame:
//   a range   the frame-range rule of every command (option_values.h) over the TRACKED frames:
//             "N" the first N tracked frames, "A:B" frames A..B (both included), "A:" / ":B"
//             from A / up to B
//   "a,b,c"   those frames (a list has at least one comma; one frame A is "A:A")
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "markerless/eval/overlay.h"

namespace markerless {

struct OverlayPipelineOptions {
  std::filesystem::path capture;  // the capture folder
  std::filesystem::path result;   // the tracking-result folder (markerless track --out)
  std::filesystem::path out;      // "" = RESULT/overlay
  bool overwrite = false;         // replace an existing output folder
  std::string frames;             // frames to draw ("" = every tracked frame; see the file comment)
  std::string cameras;            // comma-separated camera names ("" = all)
  std::string sheet_frames;       // contact-sheet rows ("" = sheet_rows evenly spaced drawn frames)
  OverlayOptions overlay;         // video, sheet scale and rows, style, threads

  // False (with the reason in *why) for an empty capture or result, or bad overlay options.
  bool Check(std::string* why = nullptr) const;
};

struct OverlayPipelineSummary {
  std::filesystem::path out;  // the overlay folder
  OverlaySummary summary;
  std::string ToString() const;  // the drawing summary and where the overlays are
};

// Parses a frame list (file comment) over the tracked frames `tracked` (consecutive, increasing).
// Returns the frames in increasing order without repeats. InvalidInputError naming `flag` and
// the text for malformed text, and (for a range) one outside the tracked frames or A > B; frames
// named one by one are checked by WriteOverlays.
std::vector<int> ParseOverlayFrames(const std::string& text, const std::vector<int>& tracked,
                                    const std::string& flag);

// Reads the capture and the result, checks them and writes the overlay folder. InvalidInputError
// for bad options, an output folder that exists without overwrite, and everything WriteOverlays
// rejects; the readers' IoError / ParseError for missing or malformed files.
OverlayPipelineSummary RunOverlayPipeline(
    const OverlayPipelineOptions& options,
    const std::function<void(int done, int total)>& progress = {});

}  // namespace markerless
