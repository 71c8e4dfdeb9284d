// `markerless overlay CAPTURE RESULT`: draws a tracking result on the capture's camera images
// (eval/overlay.h): per camera and frame PNG overlays, a video per camera and a contact sheet of
// all views for chosen frames. RunOverlay (overlay_command.cc) maps flags onto
// OverlayCommandOptions; RunOverlayImpl does the work and is what tests call.
//
// Output folder (default RESULT/overlay, always replaced; an explicit --out DIR that exists needs
// --overwrite): <camera>/NNNNNN.png, <camera>.mp4, contact_sheet.png, staged in "<out>.partial"
// and renamed at the end, so a failure leaves the previous folder.
//
// Frame lists (--frames, --sheet-frames) name CAPTURE frame indices, each a tracked frame:
//   "A:B"     frames A..B inclusive (as `markerless track --frames`); A or B may be left out
//             (the first / last tracked frame); tracked frames only
//   "a,b,c"   those frames (a single number is one frame)
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "markerless/eval/overlay.h"

namespace markerless {

struct OverlayCommandOptions {
  std::filesystem::path capture;  // the capture folder
  std::filesystem::path result;   // the tracking-result folder (markerless track --out)
  std::filesystem::path out;      // "" = RESULT/overlay
  bool overwrite = false;         // replace an existing explicit --out folder
  std::string frames;             // frames to draw ("" = every tracked frame; see the file comment)
  std::string cameras;            // comma-separated camera names ("" = all)
  std::string sheet_frames;       // contact-sheet rows ("" = sheet_rows evenly spaced drawn frames)
  OverlayOptions overlay;         // video, sheet scale and rows, style, threads
};

struct OverlayCommandResult {
  std::filesystem::path out;  // the overlay folder
  OverlaySummary summary;
};

// Parses a frame list (file comment) over the tracked frames `tracked` (increasing). Returns the
// frames in increasing order without repeats. InvalidInputError naming `flag` and the text for
// malformed text, and (for A:B) a range outside the tracked frames or A > B; frames named one by
// one are checked by WriteOverlays.
std::vector<int> ParseOverlayFrames(const std::string& text, const std::vector<int>& tracked,
                                    const std::string& flag);

// Reads the capture and the result, checks them and writes the overlay folder. InvalidInputError
// for an explicit --out that exists without overwrite, and everything WriteOverlays rejects; the
// readers' IoError / ParseError for missing or malformed files.
OverlayCommandResult RunOverlayImpl(const OverlayCommandOptions& options,
                                    const std::function<void(int done, int total)>& progress = {});

}  // namespace markerless
