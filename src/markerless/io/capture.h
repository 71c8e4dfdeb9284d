// The capture layout used by every command (documented in docs/CAPTURE_FORMAT.md):
//
//   CAPTURE/capture.json                        manifest (CaptureManifest below)
//   CAPTURE/calibration.yml                     the rig (any format ReadCalibration reads)
//   CAPTURE/frames/<camera>/000000.png ...      per-camera frames (or frames/<camera>.mp4)
//   CAPTURE/background/<camera>/000000.png      optional background-only frames
//   CAPTURE/ground_truth/motion.bvh             optional ground-truth motion (BVH, metres)
//   CAPTURE/ground_truth/joints.json            optional evaluation joints per frame (.csv also)
//   CAPTURE/ground_truth/masks/<camera>/000000.png  optional ground-truth masks (0 / 255)
//   CAPTURE/masks/<camera>/000000.png           segmentation output (issue 4)
//
// Conventions: frame indices are 0-based and written 6-digit zero-padded ({frame} -> 000042);
// lengths in metres (length_unit "m", the only unit accepted); positions in the calibration's
// world frame, whose up direction is the manifest's world_up. Relative paths in the manifest are
// relative to the capture folder. Camera index k everywhere is manifest.cameras[k] (Capture
// reorders the calibration's cameras to that order).
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "markerless/camera/rig.h"
#include "markerless/image/image.h"
#include "markerless/image/video_io.h"

namespace markerless {

inline constexpr std::string_view kCaptureFormatName = "markerless-capture";
// Version 2 added a sequence's start_frame and camera_offsets (captures imported from a person's
// own recordings); version 1 manifests, without them, are still read.
inline constexpr int kCaptureFormatVersion = 2;
inline constexpr std::string_view kCaptureManifestFile = "capture.json";

// One per-camera set of frames.
struct FrameSequence {
  std::string kind = "images";  // "images" or "video" (masks: "images" only)
  // Relative path with {camera} and {frame} (6-digit zero-padded) for images, {camera} only for
  // video, e.g. "frames/{camera}/{frame}.png" or "frames/{camera}.mp4". No other braces.
  std::string pattern;
  int frame_count = 0;  // frames per camera
  // Which of the files' frames the sequence uses: its frame k of camera c is the files' frame
  // start_frame + camera_offsets[c] + k ({frame} of an image sequence, the video's k-th decoded
  // frame counting from 0). camera_offsets synchronises cameras that started recording at
  // different moments (a camera missing from the map has offset 0); start + offset must be >= 0.
  // ranged: the files may hold more frames than the sequence uses (imported recordings; written
  // as the key start_frame, even when 0); otherwise they hold exactly frame_count frames, which
  // Capture::Open checks. Masks, the capture's own files, are never ranged.
  int start_frame = 0;
  std::map<std::string, int> camera_offsets;
  bool ranged = false;
  bool present() const { return !pattern.empty(); }
  // start_frame + camera_offsets[camera] + frame.
  int FileFrame(const std::string& camera, int frame) const;
  bool Shifted() const { return ranged || start_frame != 0 || !camera_offsets.empty(); }
};

// An image sequence "<folder>/{camera}/{frame}.png" of frame_count frames.
FrameSequence ImageSequence(std::string_view folder, int frame_count);
// A per-camera video "<folder>/{camera}.<extension>" of frame_count frames.
FrameSequence VideoSequence(std::string_view folder, int frame_count,
                            std::string_view extension = "mp4");
// The pattern with {camera} = camera_name and {frame} = frame (6 digits, zero-padded).
std::string ExpandFramePattern(std::string_view pattern, std::string_view camera_name, int frame);

struct CaptureManifest {
  int format_version = kCaptureFormatVersion;
  double frame_rate_hz = 60.0;                  // capture rate of `frames` [Hz], > 0
  int frame_count = 0;                          // frames per camera, >= 1; == frames.frame_count
  std::string length_unit = "m";                // only "m"
  Eigen::Vector3d world_up = {0, 1, 0};         // unit up direction of the calibration world frame
  std::string calibration = "calibration.yml";  // relative path of the rig file (or folder)
  std::vector<std::string> cameras;  // must equal the calibration's camera names (any order)
  FrameSequence frames;              // required
  FrameSequence background;          // optional background-only frames
  int background_periods = 3;        // background frames = this many equal consecutive periods
  FrameSequence ground_truth_masks;  // optional, frame_count frames, kind "images"
  FrameSequence masks;               // optional (segmentation output), kind "images"
  std::string ground_truth_motion;   // optional relative path ("" = none), BVH in metres
  std::string ground_truth_joints;   // optional relative path (.json or .csv)
  std::map<std::string, std::string> provenance;  // tool, version, command line, seed, sources, ...
};

// Checks the values of a manifest (what ReadCaptureManifest checks after parsing); throws
// InvalidInputError naming the key, e.g. "frames.frame_count".
void ValidateCaptureManifest(const CaptureManifest& manifest);
// Validates, then writes JSON atomically.
void WriteCaptureManifest(const std::filesystem::path& path, const CaptureManifest& manifest);
// IoError when the file cannot be read; ParseError naming the file, the key (and its line where
// it can be found) for malformed JSON, unknown or missing keys, wrong types, bad values, or a
// format / format_version this build does not read.
CaptureManifest ReadCaptureManifest(const std::filesystem::path& path);

// Ground-truth joint positions.
//   JSON: {"joint_names": [...], "frame_rate_hz": r, "frames": [[[x, y, z], ...], ...]}
//   CSV:  optional comment lines "# frame_rate_hz=60" (others ignored), then the header
//         "frame,<joint>_x,<joint>_y,<joint>_z,..." and one row per frame, frames 0, 1, 2, ...
// A joint that was not measured in a frame (occluded markers, a dropped frame) is `null` in JSON
// and three empty fields in CSV, and NaN in all three coordinates in memory; evaluation excludes
// such frames (eval/evaluation.h), the tracker cannot start from one.
// Numbers are written with the shortest representation that reads back exactly.
struct GroundTruthJoints {
  std::vector<std::string> joint_names;  // HumanEva names (body/joint_map.h EvalJointName)
  double frame_rate_hz = 0;              // [Hz], > 0
  std::vector<std::vector<Eigen::Vector3d>> positions;  // [frame][joint], metres, world frame
  int NumFrames() const { return static_cast<int>(positions.size()); }
};
// The format follows the extension (.json or .csv; others: InvalidInputError). InvalidInputError
// for empty / duplicate / comma-containing names, a rate <= 0, a frame with the wrong number of
// joints or a coordinate that is infinite, or NaN without the other two (missing = all NaN). Atomic.
void WriteGroundTruthJoints(const std::filesystem::path& path, const GroundTruthJoints& joints);
// ParseError naming the file (and line for CSV) and the offending value.
GroundTruthJoints ReadGroundTruthJoints(const std::filesystem::path& path);

// An opened, validated capture. Open checks, in this order (each failure names the capture,
// and the camera, frame, file and sizes involved):
//   - capture.json present (IoError) and valid (ParseError, ReadCaptureManifest);
//   - the calibration file present (IoError) and valid (ReadCalibration, Rig::Validate);
//   - manifest cameras == calibration cameras, as sets (InvalidInputError listing both);
//   - for frames, background, ground_truth_masks and masks: every file present (IoError naming
//     the first missing one), no extra frame file at index frame_count (InvalidInputError), a
//     video's frame count equals frame_count (InvalidInputError), and the first frame of every
//     camera has that camera's calibration image size (InvalidInputError naming both sizes);
//   - ground-truth motion and joints files present; the joints file readable, with frame_count
//     frames.
// Reading methods are const but not thread-safe (video readers are cached per camera).
struct CaptureOpenOptions {
  // false: the capture is opened as if its manifest named no ground truth (masks, motion,
  // joints): those files are neither checked nor read, and the Capture offers none of them
  // (`track --no-ground-truth`).
  bool ground_truth = true;
};

class Capture {
 public:
  static Capture Open(const std::filesystem::path& dir, const CaptureOpenOptions& options = {});

  Capture(Capture&&) noexcept;
  Capture& operator=(Capture&&) noexcept;
  ~Capture();

  const std::filesystem::path& dir() const { return dir_; }
  const CaptureManifest& manifest() const { return manifest_; }
  const Rig& rig() const { return rig_; }  // cameras in manifest order
  int NumCameras() const { return rig_.NumCameras(); }
  int NumFrames() const { return manifest_.frame_count; }
  int NumBackgroundFrames() const {
    return manifest_.background.present() ? manifest_.background.frame_count : 0;
  }
  bool HasGroundTruthMasks() const { return manifest_.ground_truth_masks.present(); }

  // dir / ExpandFramePattern(sequence.pattern, camera name, frame).
  std::filesystem::path FramePath(const FrameSequence& sequence, int camera, int frame) const;

  // Frame `frame` of camera `camera` (image file, or decoded from the camera's video; reading
  // frames in increasing order decodes each once). InvalidInputError for indices out of range
  // or an image whose size differs from the calibration.
  RgbImage ReadFrame(int camera, int frame) const;
  RgbImage ReadBackgroundFrame(int camera, int index) const;       // InvalidInputError when absent
  GrayImage ReadGroundTruthMask(int camera, int frame) const;      // InvalidInputError when absent
  std::optional<GroundTruthJoints> ReadGroundTruthJoints() const;  // nullopt when absent

 private:
  Capture() = default;
  RgbImage ReadSequenceFrame(const FrameSequence& sequence, std::string_view what,
                             std::vector<std::unique_ptr<VideoReader>>& readers, int camera,
                             int frame) const;

  std::filesystem::path dir_;
  CaptureManifest manifest_;
  Rig rig_;
  mutable std::vector<std::unique_ptr<VideoReader>> frame_readers_;       // per camera, lazily
  mutable std::vector<std::unique_ptr<VideoReader>> background_readers_;  // per camera, lazily
};

}  // namespace markerless
