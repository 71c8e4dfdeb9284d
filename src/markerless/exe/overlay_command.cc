#include "markerless/exe/overlay_command.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <memory>
#include <set>
#include <string_view>
#include <system_error>

#include "markerless/exe/commands.h"
#include "markerless/io/capture.h"
#include "markerless/track/tracking_result.h"
#include "markerless/util/error.h"
#include "markerless/util/progress.h"
#include "markerless/util/staged_directory.h"

namespace markerless {

namespace fs = std::filesystem;

namespace {

std::string_view Trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  return text;
}

// A whole decimal integer (optional leading '-'), or nullopt.
std::optional<int> ParseInt(std::string_view text) {
  text = Trim(text);
  int value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || error != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

std::vector<std::string> SplitNames(const std::string& text) {
  std::vector<std::string> names;
  std::string_view rest = text;
  while (true) {
    const std::size_t comma = rest.find(',');
    const std::string_view name = Trim(rest.substr(0, comma));
    if (name.empty())
      MARKERLESS_THROW(InvalidInputError, "--cameras '{}': empty camera name", text);
    names.emplace_back(name);
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  return names;
}

}  // namespace

std::vector<int> ParseOverlayFrames(const std::string& text, const std::vector<int>& tracked,
                                    const std::string& flag) {
  const std::string_view spec = Trim(text);
  if (spec.empty()) return {};
  if (const std::size_t colon = spec.find(':'); colon != std::string_view::npos) {
    MARKERLESS_CHECK(!tracked.empty(), "{}: the result has no tracked frames", flag);
    const std::string_view a_text = Trim(spec.substr(0, colon));
    const std::string_view b_text = Trim(spec.substr(colon + 1));
    const std::optional<int> a = a_text.empty() ? tracked.front() : ParseInt(a_text);
    const std::optional<int> b = b_text.empty() ? tracked.back() : ParseInt(b_text);
    if (!a || !b)
      MARKERLESS_THROW(InvalidInputError,
                       "{} '{}': expected A:B (capture frames, inclusive) or a list a,b,c", flag,
                       text);
    if (*a > *b || *a < tracked.front() || *b > tracked.back())
      MARKERLESS_THROW(InvalidInputError,
                       "{} {}: out of range; the result tracked frames {}..{} (and A <= B)", flag,
                       text, tracked.front(), tracked.back());
    std::vector<int> frames;
    for (int frame : tracked)
      if (frame >= *a && frame <= *b) frames.push_back(frame);
    return frames;
  }
  std::set<int> frames;
  std::string_view rest = spec;
  while (true) {
    const std::size_t comma = rest.find(',');
    const std::optional<int> frame = ParseInt(rest.substr(0, comma));
    if (!frame)
      MARKERLESS_THROW(InvalidInputError,
                       "{} '{}': '{}' is not a frame number (expected A:B or a list a,b,c)", flag,
                       text, Trim(rest.substr(0, comma)));
    frames.insert(*frame);
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  return {frames.begin(), frames.end()};
}

OverlayCommandResult RunOverlayImpl(const OverlayCommandOptions& options,
                                    const std::function<void(int done, int total)>& progress) {
  MARKERLESS_CHECK(!options.capture.empty(), "no capture folder given");
  MARKERLESS_CHECK(!options.result.empty(), "no result folder given");
  if (std::string why; !options.overlay.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  const bool default_out = options.out.empty();
  const fs::path out = default_out ? options.result / "overlay" : options.out;
  if (!default_out && fs::exists(out) && !options.overwrite)
    MARKERLESS_THROW(InvalidInputError, "{} exists; pass --overwrite to replace it", out.string());

  const Capture capture = Capture::Open(options.capture);
  const TrackingResult result = ReadTrackingResult(options.result);
  if (!result.info.capture.empty()) {
    std::error_code ec_a, ec_b;
    const fs::path a = fs::weakly_canonical(result.info.capture, ec_a);
    const fs::path b = fs::weakly_canonical(capture.dir(), ec_b);
    if (!ec_a && !ec_b && a != b)
      spdlog::warn("{} was tracked on capture {}, drawing it on {}", options.result.string(),
                   result.info.capture.string(), capture.dir().string());
  }

  OverlayOptions overlay = options.overlay;
  overlay.frames = ParseOverlayFrames(options.frames, result.frames, "--frames");
  overlay.sheet_frames = ParseOverlayFrames(options.sheet_frames, result.frames, "--sheet-frames");
  if (!options.cameras.empty()) overlay.cameras = SplitNames(options.cameras);

  StagedDirectory staged(out, /*overwrite=*/default_out || options.overwrite);
  OverlayCommandResult command_result;
  command_result.out = out;
  command_result.summary = WriteOverlays(capture, result, overlay, staged.staging(), progress);
  staged.Commit();
  return command_result;
}

int RunOverlay(int argc, char** argv) {
  CLI::App app(
      "Draw a tracking result on the capture's camera images: the tracked body's silhouette\n"
      "outline and 15-joint stick figure in orange, the ground truth (joints and mask outline,\n"
      "when the capture has them) in blue; right-side joints are rings, left-side joints filled\n"
      "dots. Writes DIR/<camera>/NNNNNN.png per camera and frame, DIR/<camera>.mp4 and\n"
      "DIR/contact_sheet.png (all cameras x a few frames). DIR defaults to RESULT/overlay\n"
      "(replaced on every run). Output is identical for any --threads.",
      "markerless overlay");
  OverlayCommandOptions options;
  OverlayOptions& overlay = options.overlay;
  app.add_option("capture", options.capture, "Capture folder (docs/CAPTURE_FORMAT.md)")
      ->required();
  app.add_option("result", options.result, "Tracking-result folder (markerless track --out)")
      ->required();
  app.add_option("--out,-o", options.out, "Output folder (default RESULT/overlay)");
  app.add_flag("--overwrite", options.overwrite, "Replace an existing --out folder");
  app.add_option("--frames", options.frames,
                 "Capture frames to draw: A:B (inclusive; A or B may be left out) or a list "
                 "a,b,c (default: every tracked frame)");
  app.add_option("--cameras", options.cameras, "Comma-separated camera names (default: all)");
  bool no_video = false;
  app.add_flag("--no-video", no_video, "Do not write the per-camera videos");
  app.add_option("--sheet-frames", options.sheet_frames,
                 "Contact-sheet rows: tracked frames as A:B or a,b,c (default: --sheet-rows "
                 "evenly spaced drawn frames)");
  app.add_option("--sheet-rows", overlay.sheet_rows, "Default number of contact-sheet rows")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--scale", overlay.sheet_scale,
                 "Contact-sheet tile size relative to the camera image, in (0, 1]")
      ->check(CLI::Range(1e-3, 1.0))
      ->capture_default_str();
  app.add_option("--line-width", overlay.style.line_width_px,
                 "Outline and bone width [px at 640x480; scaled with the image]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--threads", overlay.threads, "Worker threads (0: all cores); output identical")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.footer(
      "Examples:\n"
      "  markerless overlay walk_capture walk_result\n"
      "  markerless overlay walk_capture walk_result --frames 0:59 --cameras cam1,cam3 "
      "--no-video\n"
      "  markerless overlay walk_capture walk_result --sheet-frames 10,40,70 --scale 0.33 "
      "--out figures --overwrite");
  CLI11_PARSE(app, argc, argv);
  overlay.video = !no_video;

  std::unique_ptr<ProgressBar> bar;
  const OverlayCommandResult result = RunOverlayImpl(options, [&bar](int done, int total) {
    if (!bar) bar = std::make_unique<ProgressBar>("overlay", total);
    bar->Update(done);
  });
  if (bar) bar->Finish();
  std::printf("%s\noverlays in %s (contact sheet: %s)\n", result.summary.ToString().c_str(),
              result.out.string().c_str(), (result.out / "contact_sheet.png").string().c_str());
  return 0;
}

}  // namespace markerless
