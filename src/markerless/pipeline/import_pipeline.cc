#include "markerless/pipeline/import_pipeline.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "markerless/image/image_io.h"
#include "markerless/image/video_io.h"
#include "markerless/io/calibration_io.h"
#include "markerless/pipeline/option_values.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/require.h"
#include "markerless/util/staged_directory.h"

namespace markerless {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kCamera = "{camera}";
constexpr std::string_view kFrame = "{frame}";

// A recording pattern: kind and checks of its placeholders.
struct Pattern {
  std::string text;
  bool images = false;  // has {frame}
};

Pattern CheckPattern(const std::string& text, const char* flag) {
  MARKERLESS_REQUIRE(!text.empty(), "{} is empty", flag);
  MARKERLESS_REQUIRE(text.find(kCamera) != std::string::npos,
                     "{} '{}' has no {{camera}} (e.g. videos/{{camera}}.mp4)", flag, text);
  MARKERLESS_REQUIRE(ExpandFramePattern(text, "", 0).find_first_of("{}") == std::string::npos,
                     "{} '{}' has a brace that is not {{camera}} or {{frame}}", flag, text);
  return Pattern{text, text.find(kFrame) != std::string::npos};
}

// Probes camera `name`'s recording: frames counted by decoding (videos) or by consecutive files
// (images, from 000000 or 000001), its rate and frame size. *first_index: the first image index.
ImportedCamera ProbeRecording(const Pattern& pattern, const std::string& name, const char* what,
                              int* first_index) {
  ImportedCamera camera;
  camera.name = name;
  *first_index = 0;
  if (!pattern.images) {
    camera.recording = ExpandFramePattern(pattern.text, name, 0);
    if (!fs::is_regular_file(camera.recording))
      MARKERLESS_THROW(IoError, "camera {}: the {} {} is missing", name, what,
                       camera.recording.string());
    VideoReader reader(camera.recording);
    camera.frame_rate_hz = reader.frame_rate_hz();
    camera.width = reader.width();
    camera.height = reader.height();
    RgbImage frame;
    while (reader.Read(&frame)) ++camera.frames;
    MARKERLESS_REQUIRE(camera.frames > 0, "camera {}: the {} {} has no decodable frame", name,
                       what, camera.recording.string());
    return camera;
  }
  auto image = [&](int index) { return fs::path(ExpandFramePattern(pattern.text, name, index)); };
  if (!fs::is_regular_file(image(0)) && fs::is_regular_file(image(1))) *first_index = 1;
  camera.recording = image(*first_index);
  if (!fs::is_regular_file(camera.recording))
    MARKERLESS_THROW(IoError, "camera {}: the {} images are missing: no {} (nor index 000001)", name,
                     what, camera.recording.string());
  while (fs::is_regular_file(image(*first_index + camera.frames))) ++camera.frames;
  const RgbImage first = ReadImageRgb(camera.recording);
  camera.width = first.width;
  camera.height = first.height;
  return camera;
}

// The names {camera} takes in files that match the pattern's file name (when {camera} is in the
// file name itself, e.g. videos/{camera}.mp4): the cameras a folder of recordings offers.
std::vector<std::string> CamerasOnDisk(const Pattern& pattern) {
  const fs::path path(pattern.text);
  const std::string file = path.filename().string();
  const std::size_t at = file.find(kCamera);
  std::vector<std::string> names;
  if (pattern.images || at == std::string::npos ||
      path.parent_path().string().find('{') != std::string::npos)
    return names;
  const std::string prefix = file.substr(0, at), suffix = file.substr(at + kCamera.size());
  const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(folder, error)) {
    const std::string name = entry.path().filename().string();
    if (name.size() > prefix.size() + suffix.size() && name.starts_with(prefix) &&
        name.ends_with(suffix))
      names.push_back(name.substr(prefix.size(), name.size() - prefix.size() - suffix.size()));
  }
  std::sort(names.begin(), names.end());
  return names;
}

// The pattern as written into capture.json: relative to the capture folder.
std::string RelativePattern(const std::string& pattern, const fs::path& capture) {
  const fs::path absolute = fs::absolute(fs::path(pattern)).lexically_normal();
  const fs::path relative =
      absolute.lexically_relative(fs::absolute(capture).lexically_normal());
  MARKERLESS_REQUIRE(!relative.empty(),
                     "{} cannot be referred to from the capture folder {} by a relative path",
                     pattern, capture.string());
  return relative.generic_string();
}

std::string Join(const std::vector<std::string>& names) {
  std::string text;
  for (const std::string& name : names) text += (text.empty() ? "" : ", ") + name;
  return text;
}

}  // namespace

std::string ImportPipelineSummary::ToString() const {
  return fmt::format("imported {} cameras x {} frames at {} Hz{} into {}", cameras.size(),
                     manifest.frame_count, manifest.frame_rate_hz,
                     manifest.background.present()
                         ? fmt::format(" (+{} background frames each)", manifest.background.frame_count)
                         : std::string(" (no background frames)"),
                     capture.string());
}

ImportPipelineSummary RunImportPipeline(const ImportPipelineOptions& options) {
  MARKERLESS_REQUIRE(!options.out.empty(), "--out: no capture folder given");
  MARKERLESS_REQUIRE(!options.calibration.empty(), "--calibration: no calibration file given");
  MARKERLESS_REQUIRE(options.background.empty() || options.background_frames.empty(),
                     "--background and --background-frames are two sources of background frames; "
                     "give one");
  MARKERLESS_REQUIRE(options.background_periods >= 1, "--background-periods {} is not >= 1",
                     options.background_periods);
  MARKERLESS_REQUIRE(options.frame_rate_hz >= 0 && std::isfinite(options.frame_rate_hz),
                     "--rate {} is not a rate", options.frame_rate_hz);
  const Pattern recordings = CheckPattern(options.recordings, "--videos");
  std::optional<Pattern> clean_plate;
  if (!options.background.empty()) clean_plate = CheckPattern(options.background, "--background");

  if (!fs::exists(options.calibration))
    MARKERLESS_THROW(IoError, "--calibration {} does not exist", options.calibration.string());
  Rig rig = ReadCalibration(options.calibration);
  const std::vector<std::string> calibrated = rig.Names();
  std::vector<std::string> names = options.cameras.empty() ? calibrated : options.cameras;
  for (const std::string& name : names)
    MARKERLESS_REQUIRE(rig.Find(name) != nullptr, "--cameras: {} has no camera '{}' (it has {})",
                       options.calibration.string(), name, Join(calibrated));
  for (const auto& [name, offset] : options.offsets)
    MARKERLESS_REQUIRE(std::find(names.begin(), names.end(), name) != names.end(),
                       "--offset: '{}' is not one of the imported cameras ({})", name, Join(names));
  for (const std::string& name : CamerasOnDisk(recordings))
    MARKERLESS_REQUIRE(rig.Find(name) != nullptr,
                       "{} is a recording of camera '{}', which the calibration {} does not have "
                       "(it has {}); calibrate it, or leave the file out of the folder",
                       ExpandFramePattern(recordings.text, name, 0), name,
                       options.calibration.string(), Join(calibrated));

  ImportPipelineSummary summary;
  const int cameras = static_cast<int>(names.size());
  std::vector<int> first_index(cameras, 0);
  auto warn = [&](std::string message) {
    spdlog::warn("{}", message);
    summary.warnings.push_back(std::move(message));
  };
  bool size_adjusted = false;
  for (int c = 0; c < cameras; ++c) {
    ImportedCamera camera = ProbeRecording(recordings, names[c], "recording", &first_index[c]);
    const auto it = options.offsets.find(names[c]);
    camera.offset = it == options.offsets.end() ? 0 : it->second;
    Camera& calibration = rig.cameras[rig.IndexOf(names[c])];
    camera.calibrated_width = calibration.width;
    camera.calibrated_height = calibration.height;
    if (camera.width != calibration.width || camera.height != calibration.height) {
      MARKERLESS_REQUIRE(options.accept_size_mismatch,
                         "camera {}: {} is {}x{}, the calibration {} says {}x{}; give "
                         "--accept-size-mismatch to keep the intrinsics for the recorded size "
                         "(right when the frames were cropped or padded at the right/bottom "
                         "edge), or calibrate at the recorded size",
                         names[c], camera.recording.string(), camera.width, camera.height,
                         options.calibration.string(), calibration.width, calibration.height);
      warn(fmt::format("camera {}: recorded {}x{}, calibrated {}x{}: the capture's calibration.yml "
                       "takes the recorded size with the calibrated intrinsics unchanged",
                       names[c], camera.width, camera.height, calibration.width,
                       calibration.height));
      calibration.width = camera.width;
      calibration.height = camera.height;
      size_adjusted = true;
    }
    summary.cameras.push_back(camera);
  }

  // Rate.
  double rate = options.frame_rate_hz;
  const auto& first_camera = summary.cameras[0];
  if (!recordings.images) {
    for (const ImportedCamera& camera : summary.cameras) {
      const double reference = rate > 0 ? rate : first_camera.frame_rate_hz;
      if (camera.frame_rate_hz > 0 && reference > 0 &&
          std::abs(camera.frame_rate_hz - reference) > 1e-3 * reference) {
        MARKERLESS_REQUIRE(rate > 0,
                           "the recordings' frame rates disagree: camera {} ({}) is at {} Hz, "
                           "camera {} at {} Hz; give --rate if they really are in step",
                           camera.name, camera.recording.string(), camera.frame_rate_hz,
                           first_camera.name, first_camera.frame_rate_hz);
        warn(fmt::format("camera {}: the video says {} Hz, --rate says {} Hz", camera.name,
                         camera.frame_rate_hz, rate));
      }
    }
    if (rate == 0) rate = first_camera.frame_rate_hz;
  }
  MARKERLESS_REQUIRE(rate > 0, "the frame rate is unknown ({}); give --rate",
                     recordings.images ? "image sequences have none" : "the videos do not say it");

  // The common timeline: its frame t is camera c's recording frame t + offset_c - min_offset
  // (min_offset = the smallest offset, or 0), so that no camera needs a frame before its first.
  int min_offset = 0;
  for (const ImportedCamera& camera : summary.cameras) {
    MARKERLESS_REQUIRE(camera.offset > -camera.frames && camera.offset < camera.frames,
                       "--offset {}={}: its recording has {} frames", camera.name, camera.offset,
                       camera.frames);
    min_offset = std::min(min_offset, camera.offset);
  }
  int common = std::numeric_limits<int>::max();
  for (const ImportedCamera& camera : summary.cameras)
    common = std::min(common, camera.frames - (camera.offset - min_offset));
  MARKERLESS_REQUIRE(common >= 1, "with the offsets, the cameras share no frame");
  FrameRange range{0, common - 1};
  if (!options.frames.empty()) {
    try {
      range = ParseFrameRange(options.frames, common);
    } catch (const InvalidInputError& error) {
      MARKERLESS_THROW(InvalidInputError,
                       "{} (the recordings give every camera {} common frames, 0..{}; the "
                       "shortest is camera {})",
                       error.what(), common, common - 1,
                       std::min_element(summary.cameras.begin(), summary.cameras.end(),
                                        [&](const auto& a, const auto& b) {
                                          return a.frames - (a.offset - min_offset) <
                                                 b.frames - (b.offset - min_offset);
                                        })
                           ->name);
    }
  }

  CaptureManifest& m = summary.manifest;
  m.frame_rate_hz = rate;
  m.frame_count = range.Count();
  m.world_up = options.world_up.normalized();
  m.cameras = names;
  const fs::path capture = options.out;
  m.frames.kind = recordings.images ? "images" : "video";
  m.frames.pattern = RelativePattern(recordings.text, capture);
  m.frames.frame_count = m.frame_count;
  m.frames.ranged = true;
  // Sequence frame k of camera c = file frame start + offset_c + k, where the file frame counts
  // from the first image index (images) or 0 (video).
  m.frames.start_frame = first_index[0] + range.first - min_offset;
  for (int c = 0; c < cameras; ++c) {
    const int delta = first_index[c] - first_index[0] + summary.cameras[c].offset;
    if (delta != 0) m.frames.camera_offsets[names[c]] = delta;
  }

  // Background frames.
  if (clean_plate) {
    m.background.kind = clean_plate->images ? "images" : "video";
    m.background.pattern = RelativePattern(clean_plate->text, capture);
    m.background.ranged = true;
    int count = std::numeric_limits<int>::max();
    std::vector<int> background_first(cameras, 0);
    for (int c = 0; c < cameras; ++c) {
      const ImportedCamera plate =
          ProbeRecording(*clean_plate, names[c], "clean-plate recording", &background_first[c]);
      const ImportedCamera& camera = summary.cameras[c];
      MARKERLESS_REQUIRE(plate.width == camera.width && plate.height == camera.height,
                         "camera {}: the clean plate {} is {}x{}, the recording {} is {}x{}",
                         names[c], plate.recording.string(), plate.width, plate.height,
                         camera.recording.string(), camera.width, camera.height);
      count = std::min(count, plate.frames);
    }
    m.background.start_frame = background_first[0];
    for (int c = 0; c < cameras; ++c)
      if (background_first[c] != background_first[0])
        m.background.camera_offsets[names[c]] = background_first[c] - background_first[0];
    m.background.frame_count = count;
  } else if (!options.background_frames.empty()) {
    const FrameRange background = ParseFrameRange(options.background_frames, common, "--background-frames");
    m.background = m.frames;
    m.background.start_frame = first_index[0] + background.first - min_offset;
    m.background.frame_count = background.Count();
    if (background.last >= range.first && background.first <= range.last)
      warn(fmt::format("--background-frames {} overlaps the tracked frames {}:{}; the person "
                       "must be out of view in every background frame",
                       options.background_frames, range.first, range.last));
  }
  if (m.background.present()) {
    m.background_periods = options.background_periods;
    const int usable = m.background.frame_count / m.background_periods * m.background_periods;
    MARKERLESS_REQUIRE(usable >= m.background_periods,
                       "{} background frames are fewer than the {} background periods",
                       m.background.frame_count, m.background_periods);
    if (usable != m.background.frame_count)
      warn(fmt::format("{} background frames: the last {} are left out so that they split into {} "
                       "equal periods",
                       m.background.frame_count, m.background.frame_count - usable,
                       m.background_periods));
    m.background.frame_count = usable;
  } else {
    warn("no background frames (--background or --background-frames): `segment` cannot learn "
         "the empty scene; give masks another way or re-import with background frames");
  }

  m.provenance = {{"tool", "markerless import"},
                  {"source_recordings", fs::absolute(recordings.text).lexically_normal().string()},
                  {"source_calibration", fs::absolute(options.calibration).lexically_normal().string()}};
  StagedDirectory staged(capture, options.overwrite);
  if (size_adjusted) {
    m.calibration = "calibration.yml";
    WriteCalibration(staged.staging() / m.calibration, rig);
    m.provenance["calibration_note"] =
        "image sizes set to the recordings' (--accept-size-mismatch), intrinsics unchanged";
  } else {
    m.calibration = RelativePattern(options.calibration.string(), capture);
  }
  WriteCaptureManifest(staged.staging() / kCaptureManifestFile, m);
  // The capture must open: every check Capture::Open makes, on the files as written.
  staged.Commit();
  try {
    Capture::Open(capture);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(capture, ignored);
    throw;
  }
  summary.capture = capture;
  return summary;
}

}  // namespace markerless
