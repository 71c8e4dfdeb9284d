// Synthetic multi-view captures with exact ground truth (`markerless synth`).
//
// SynthesizeCapture renders a motion of a body through a rig and writes one capture in the layout
// of io/capture.h (docs/CAPTURE_FORMAT.md):
//   calibration.yml                      the rig as written: perturbed when calibration error is set
//   frames/<camera>/NNNNNN.png           colour frames of the actor over the backdrop
//   background/<camera>/NNNNNN.png       background-only frames: background_periods consecutive
//                                        periods of background_frames_per_period frames each
//   ground_truth/motion.bvh              the output-rate motion in the calibration world (metres)
//   ground_truth/joints.json             15 HumanEva joints per frame, calibration world, metres
//   ground_truth/masks/<camera>/NNNNNN.png   the actor's exact pixel coverage (0 / 255)
//   ground_truth/calibration_true.yml    the exact rig the images were rendered with
//   capture.json                         manifest + provenance (tool, version, command line, seed,
//                                        sources, every option)
//
// Frames and time:
//  - The motion is given in its own frame (the skeleton's world: Y up for CMU data and the
//    humanoid). It is placed into the rig world by world_from_motion = Translation(offset) * R_up,
//    R_up = identity for world_up = +Y and the rotation of +90 deg about X (Y -> Z, Z -> -Y) for
//    world_up = +Z. The placement is folded into the root's channels (PlaceMotion), so the
//    written BVH, the joints and the images all live in the calibration world.
//  - Output frame i (0-based) shows source frame first_frame + round(i * source_rate / rate):
//    an integer ratio (120 -> 60 Hz) takes every k-th frame exactly, another ratio picks the
//    nearest source frame (no interpolation, so every ground-truth pose is a recorded pose).
//    Output rates above the source rate are rejected.
//  - Capture time [s] of output frame i: t0 + i / rate, with t0 = background_periods * period
//    length (period length = background_frames_per_period / rate + 0.5 s): background period p
//    frame k is at time p * period length + k / rate, before the actor frames, so no background
//    frame shares a time with an actor frame (what matters for video backdrops).
//
// Randomness: every draw comes from RandomStream(seed, SynthStreamId(purpose, index, camera)),
// and every (frame, camera) item is rendered independently, so the output is bit-identical for
// any thread count. Illumination: actor frames have global gain 1; background period p has gain
// 1 + period_gain_spread * u_p, u_p uniform in [-1, 1] (per-frame flicker is the sensor's).
//
// Calibration error (perturbs the WRITTEN calibration only; images use the exact rig): per
// camera, the orientation is turned by exactly calibration_rotation_error_deg about a random
// axis (cam_from_world' = R_err * cam_from_world), the centre moved by exactly
// calibration_translation_error_m in a random direction, and fx, fy scaled by (1 +- error) with
// a random sign.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "markerless/body/body_model.h"
#include "markerless/body/skeleton.h"
#include "markerless/camera/rig.h"
#include "markerless/synth/actor_renderer.h"

namespace markerless {

struct SynthOptions {
  int first_frame = 0;              // first source-motion frame (0-based, inclusive)
  int last_frame = -1;              // last source-motion frame (inclusive); -1: the motion's last
  double frame_rate_hz = 60.0;      // output rate; source frames subsampled/resampled to it
  int width = 640, height = 480;    // image size for preset rigs (LoadSynthRig); a calibration
                                    // file keeps its own sizes; SynthesizeCapture uses the rig's
  std::uint64_t seed = 1;           // seed of every random draw (RandomStream)
  std::string backdrop = "procedural";  // MakeBackdrop spec: "procedural" or "video:PATH"
  int background_frames_per_period = 20;  // background-only frames per period (0: none)
  int background_periods = 3;       // periods of background-only frames (>= 1)
  double period_gain_spread = 0.04; // illumination differs by up to this fraction between periods
  FrameRenderOptions render;        // actor appearance, floor shadows, sensor noise
  double calibration_rotation_error_deg = 0;  // perturb the WRITTEN calibration (see above)
  double calibration_translation_error_m = 0;
  double calibration_focal_error = 0;         // fraction of the focal length
  Eigen::Vector3d world_up = {0, 1, 0};       // rig world up: +Y or +Z (unit)
  Eigen::Vector3d motion_offset_m = {0, 0, 0};  // added to the placed motion (world frame) [m]
  bool centre_motion = false;       // also move the motion along the floor so the middle of its
                                    // root path (over the output frames) is over the origin
  // "" (PNG sequences), or a video extension "mkv" (FFV1, lossless), "mp4" or "avi" (lossy): the
  // frames and the background as one video per camera (frames/<camera>.<ext>,
  // background/<camera>.<ext>); ground-truth masks stay PNG (masks are never lossy).
  std::string video;
  bool overwrite = false;           // replace an existing output folder
  int threads = 0;                  // 0 = all cores; results identical for any count
  // Entries added to capture.json's provenance (the command adds its command line and sources).
  std::map<std::string, std::string> provenance;

  // Empty when the options are valid, else what is wrong (the first problem).
  std::string Check() const;
};

struct SynthSummary {
  int frames = 0;                   // output frames per camera
  int cameras = 0;
  int background_frames = 0;        // background-only frames per camera (all periods)
  double seconds = 0;               // wall time of the synthesis
  double mask_joint_hit_rate = 0;   // fraction of (joint, view, frame) projecting into the image
                                    // whose pixel is set in the ground-truth mask
  std::int64_t joints_in_image = 0; // the denominator of mask_joint_hit_rate
  std::int64_t joint_views = 0;     // all (joint, view, frame), in the image or not
  // Per camera: the fraction of frames whose ground-truth mask is not empty. ToString warns
  // about cameras that see the actor in fewer than half of the frames (a placement problem).
  std::vector<double> actor_visible_fraction;
  std::vector<int> source_frames;   // source frame of each output frame
  std::filesystem::path out;
  std::string ToString() const;     // one line for the terminal
};

// Renders and writes the capture (layout above) to `out`. Everything is validated before anything
// is written (InvalidInputError naming the problem: options, rig, a motion for another skeleton,
// a frame range past the motion's end, an existing `out` without overwrite, a root whose channels
// cannot carry the placement); the capture is staged in "<out>.partial" and renamed at the end,
// so any failure (also one thrown by `progress`) leaves neither. progress(done, total) is called
// on the calling thread after each block of (frame, camera) images.
SynthSummary SynthesizeCapture(const Skeleton& skeleton, const Motion& motion,
                               const BodyModel& body, const Rig& rig, const SynthOptions& options,
                               const std::filesystem::path& out,
                               const std::function<void(int done, int total)>& progress = {});

// --- Building blocks (public for the command and tests) --------------------------------------

// Source frame of every output frame for source frames [first, last] (inclusive) at
// source_rate_hz resampled to output_rate_hz (see the file comment). InvalidInputError for an
// empty or out-of-order range or output_rate_hz > source_rate_hz.
std::vector<int> SourceFramesForRate(int first, int last, double source_rate_hz,
                                     double output_rate_hz);

// world_from_motion = Translation(offset) * R_up (file comment); InvalidInputError unless
// world_up is +Y or +Z.
Eigen::Isometry3d WorldFromMotion(const Eigen::Vector3d& world_up, const Eigen::Vector3d& offset_m);

// The motion whose root pose is world_from_motion * (root pose of `motion`) at every frame, for
// the same skeleton: root translation channels t' = W (offset + t) - offset, rotation channels
// R(q') = rest^-1 R_W rest R(q) in the root's rotation order (angles unwrapped frame to frame).
// Every other joint is unchanged, so FK(q') = W * FK(q) for every joint. InvalidInputError
// naming the missing channel when the root cannot carry W (a rotation needs all three rotation
// channels, a translation the translation channels along its nonzero components).
Motion PlaceMotion(const Skeleton& skeleton, const Motion& motion,
                   const Eigen::Isometry3d& world_from_motion);

// Rig from a spec: a preset ("ring:K...", camera/rig.h; width x height; built Y-up and rotated
// by R_up into a Z-up world when world_up is +Z) or a calibration file (io/calibration_io.h; its
// sizes win over width x height, and it is already in its own world).
Rig LoadSynthRig(const std::string& spec, int width, int height, const Eigen::Vector3d& world_up);

// The rig with every camera's pose expressed in a new world: cam_from_new = cam_from_old *
// old_from_new.
Rig TransformRigWorld(const Rig& rig, const Eigen::Isometry3d& new_from_old);

// The written calibration: each camera perturbed as the file comment says, draws from
// RandomStream(seed, SynthStreamId(kCalibration, 0, camera)).
Rig PerturbCalibration(const Rig& rig, double rotation_error_deg, double translation_error_m,
                       double focal_error, std::uint64_t seed);

// Purposes of random streams; the stream id is (purpose << 56) | (index << 16) | camera.
enum class SynthStream : std::uint64_t {
  kActorFrame = 1, kBackgroundFrame = 2, kPeriodGain = 3, kCalibration = 4, kBackdrop = 5
};
std::uint64_t SynthStreamId(SynthStream purpose, std::uint64_t index, std::uint64_t camera);

}  // namespace markerless
