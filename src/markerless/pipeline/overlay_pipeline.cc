#include "markerless/pipeline/overlay_pipeline.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <optional>
#include <set>
#include <string_view>
#include <system_error>
#include <utility>

#include "markerless/io/capture.h"
#include "markerless/io/tracking_result.h"
#include "markerless/pipeline/option_values.h"
#include "markerless/util/error.h"
#include "markerless/util/require.h"
#include "markerless/util/staged_directory.h"
#include "markerless/util/strings.h"

namespace markerless {

namespace fs = std::filesystem;

namespace {

// A whole decimal integer (optional leading '-'), or nullopt.
std::optional<int> ParseInt(std::string_view text) {
  text = TrimWhitespace(text);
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
    const std::string_view name = TrimWhitespace(rest.substr(0, comma));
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
  const std::string_view spec = TrimWhitespace(text);
  if (spec.empty()) return {};
  if (spec.find(',') == std::string_view::npos) {
    MARKERLESS_REQUIRE(!tracked.empty(), "{}: the result has no tracked frames", flag);
    const FrameRange range =
        ParseFrameRange(std::string(spec), FrameRange{tracked.front(), tracked.back()}, flag);
    std::vector<int> frames;
    for (int frame : tracked)
      if (frame >= range.first && frame <= range.last) frames.push_back(frame);
    return frames;
  }
  std::set<int> frames;
  std::string_view rest = spec;
  while (true) {
    const std::size_t comma = rest.find(',');
    const std::optional<int> frame = ParseInt(rest.substr(0, comma));
    if (!frame)
      MARKERLESS_THROW(InvalidInputError,
                       "{} '{}': '{}' is not a frame number (expected a range N, A:B, A:, :B or "
                       "a list a,b,c)",
                       flag, text, TrimWhitespace(rest.substr(0, comma)));
    frames.insert(*frame);
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  return {frames.begin(), frames.end()};
}

bool OverlayPipelineOptions::Check(std::string* why) const {
  const auto fail = [why](std::string message) {
    if (why) *why = std::move(message);
    return false;
  };
  if (capture.empty()) return fail("no capture folder given");
  if (result.empty()) return fail("no result folder given");
  std::string reason;
  if (!overlay.Check(&reason)) return fail(reason);
  return true;
}

std::string OverlayPipelineSummary::ToString() const {
  return fmt::format("{}\noverlays in {} (contact sheet: {})", summary.ToString(), out.string(),
                     (out / "contact_sheet.png").string());
}

OverlayPipelineSummary RunOverlayPipeline(
    const OverlayPipelineOptions& options,
    const std::function<void(int done, int total)>& progress) {
  if (std::string why; !options.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  const fs::path out = options.out.empty() ? options.result / "overlay" : options.out;
  if (fs::exists(out) && !options.overwrite)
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

  StagedDirectory staged(out, options.overwrite);
  OverlayPipelineSummary command_result;
  command_result.out = out;
  command_result.summary = WriteOverlays(capture, result, overlay, staged.staging(), progress);
  staged.Commit();
  return command_result;
}

}  // namespace markerless
