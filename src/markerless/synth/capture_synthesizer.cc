#include "markerless/synth/capture_synthesizer.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skinning.h"
#include "markerless/geometry/rotation.h"
#include "markerless/image/bit_mask.h"
#include "markerless/image/image_io.h"
#include "markerless/image/video_io.h"
#include "markerless/io/body_file.h"
#include "markerless/io/body_source.h"
#include "markerless/io/bvh.h"
#include "markerless/io/calibration_io.h"
#include "markerless/io/capture.h"
#include "markerless/synth/backdrop.h"
#include "markerless/util/error.h"
#include "markerless/util/parallel.h"
#include "markerless/util/random.h"
#include "markerless/util/staged_directory.h"
#include "markerless/util/timer.h"

namespace markerless {
namespace {

constexpr const char* kToolVersion = "0.1.0";
constexpr double kPeriodGapS = 0.5;  // pause between background periods and before the actor
constexpr int kBlockFrames = 16;     // frames skinned and rendered per block (bounds memory)

bool IsUnitAxis(const Eigen::Vector3d& v, int axis) {
  return (v - Eigen::Vector3d::Unit(axis)).norm() < 1e-9;
}

// Relative path of image `index` of camera `camera` in the image sequence under `folder`.
std::string FramePath(std::string_view folder, std::string_view camera, int index) {
  return ExpandFramePattern(ImageSequence(folder, 1).pattern, camera, index);
}

// A random unit vector (normalised standard normal draw).
Eigen::Vector3d RandomUnitVector(RandomStream& random) {
  for (;;) {
    const Eigen::Vector3d v(random.Normal(), random.Normal(), random.Normal());
    if (v.norm() > 1e-6) return v.normalized();
  }
}

std::string FormatVector(const Eigen::Vector3d& v) {
  return fmt::format("{:.9g},{:.9g},{:.9g}", v.x(), v.y(), v.z());
}

// Per-thread rendering buffers (reused from item to item).
struct CameraFrameBuffers {
  RgbImage colour;
  BitMask mask;
};

}  // namespace

std::string SynthOptions::Check() const {
  if (!(std::isfinite(frame_rate_hz) && frame_rate_hz > 0))
    return fmt::format("frame rate {} Hz is not > 0", frame_rate_hz);
  if (first_frame < 0) return fmt::format("first frame {} is negative", first_frame);
  if (last_frame < -1 || (last_frame >= 0 && last_frame < first_frame))
    return fmt::format("frame range {}..{} is empty or reversed", first_frame, last_frame);
  if (width < 1 || height < 1 || width > 16384 || height > 16384)
    return fmt::format("image size {}x{} is not in 1..16384", width, height);
  if (background_frames_per_period < 0 || background_frames_per_period > 100000)
    return fmt::format("background frames per period {} is not in 0..100000",
                       background_frames_per_period);
  if (background_periods < 1 || background_periods > 100)
    return fmt::format("background periods {} is not in 1..100", background_periods);
  if (!video.empty() && video != "mkv" && video != "mp4" && video != "avi")
    return fmt::format("video format '{}' is not mkv, mp4 or avi", video);
  if (!(period_gain_spread >= 0 && period_gain_spread <= 0.5))
    return fmt::format("period gain spread {} is not in [0, 0.5]", period_gain_spread);
  if (!(calibration_rotation_error_deg >= 0 && calibration_rotation_error_deg <= 90))
    return fmt::format("calibration rotation error {} deg is not in [0, 90]",
                       calibration_rotation_error_deg);
  if (!(calibration_translation_error_m >= 0 && calibration_translation_error_m <= 10))
    return fmt::format("calibration translation error {} m is not in [0, 10]",
                       calibration_translation_error_m);
  if (!(calibration_focal_error >= 0 && calibration_focal_error < 0.9))
    return fmt::format("calibration focal error {} is not in [0, 0.9)", calibration_focal_error);
  if (!IsUnitAxis(world_up, 1) && !IsUnitAxis(world_up, 2))
    return fmt::format("world up ({}) is neither +Y (0,1,0) nor +Z (0,0,1)", FormatVector(world_up));
  if (!motion_offset_m.allFinite())
    return fmt::format("motion offset ({}) is not finite", FormatVector(motion_offset_m));
  if (threads < 0) return fmt::format("thread count {} is negative", threads);
  if (backdrop.empty()) return "no backdrop given";
  std::string problem;
  if (!render.Check(world_up, &problem)) return "render options: " + problem;
  return {};
}

std::string SynthSummary::ToString() const {
  std::string text = fmt::format(
      "synthesized {} frames x {} cameras (+{} background frames each) in {:.1f} s; "
      "ground-truth joints inside their mask: {:.2f}% of {} in the image ({:.1f}% of {} joint "
      "views); wrote {}",
      frames, cameras, background_frames, seconds, 100.0 * mask_joint_hit_rate, joints_in_image,
      joint_views > 0 ? 100.0 * joints_in_image / joint_views : 0.0, joint_views, out.string());
  for (std::size_t k = 0; k < actor_visible_fraction.size(); ++k)
    if (actor_visible_fraction[k] < 0.5)
      text += fmt::format("\nwarning: camera {} sees the actor in only {:.0f}% of the frames "
                          "(check the placement: --centre, --offset, --rig-up)",
                          k, 100.0 * actor_visible_fraction[k]);
  return text;
}

std::uint64_t SynthStreamId(SynthStream purpose, std::uint64_t index, std::uint64_t camera) {
  return (static_cast<std::uint64_t>(purpose) << 56) | ((index & 0xFFFFFFFFFFull) << 16) |
         (camera & 0xFFFFull);
}

std::vector<int> SourceFramesForRate(int first, int last, double source_rate_hz,
                                     double output_rate_hz) {
  MARKERLESS_CHECK(first >= 0 && last >= first, "source frame range {}..{} is empty", first, last);
  MARKERLESS_CHECK(std::isfinite(source_rate_hz) && source_rate_hz > 0,
                   "source rate {} Hz is not > 0", source_rate_hz);
  MARKERLESS_CHECK(std::isfinite(output_rate_hz) && output_rate_hz > 0,
                   "output rate {} Hz is not > 0", output_rate_hz);
  // Rates read as 1 / frame_time are a rounding away from whole numbers: snap them.
  auto snap = [](double rate) {
    const double whole = std::round(rate);
    return std::abs(rate - whole) < 1e-6 * rate ? whole : rate;
  };
  const double source = snap(source_rate_hz), output = snap(output_rate_hz);
  if (output > source * (1 + 1e-9))
    MARKERLESS_THROW(InvalidInputError,
                     "output rate {} Hz is above the motion's rate {} Hz (frames are subsampled, "
                     "never invented)",
                     output_rate_hz, source_rate_hz);
  const double step = source / output;  // source frames per output frame, >= 1
  std::vector<int> frames;
  for (std::int64_t i = 0;; ++i) {
    const std::int64_t frame = first + std::llround(static_cast<double>(i) * step);
    if (frame > last) break;
    frames.push_back(static_cast<int>(frame));
  }
  return frames;
}

Eigen::Isometry3d WorldFromMotion(const Eigen::Vector3d& world_up,
                                  const Eigen::Vector3d& offset_m) {
  Eigen::Isometry3d world_from_motion = Eigen::Isometry3d::Identity();
  if (IsUnitAxis(world_up, 2)) {
    world_from_motion.linear() = AxisRotation(Axis::kX, std::numbers::pi / 2);  // Y -> Z, Z -> -Y
  } else if (!IsUnitAxis(world_up, 1)) {
    MARKERLESS_THROW(InvalidInputError, "world up ({}) is neither +Y nor +Z",
                     FormatVector(world_up));
  }
  world_from_motion.translation() = offset_m;
  return world_from_motion;
}

Motion PlaceMotion(const Skeleton& skeleton, const Motion& motion,
                   const Eigen::Isometry3d& world_from_motion) {
  MARKERLESS_CHECK(skeleton.NumJoints() > 0, "cannot place a motion of an empty skeleton");
  MARKERLESS_CHECK(motion.frames.cols() == skeleton.NumChannels(),
                   "the motion has {} channels per frame, its skeleton {}", motion.frames.cols(),
                   skeleton.NumChannels());
  Motion placed = motion;
  const Joint& root = skeleton.joint(0);
  const Eigen::Matrix3d& w_r = world_from_motion.linear();
  const bool rotates = !w_r.isIdentity(1e-15);
  const DofType kTranslations[3] = {DofType::kTx, DofType::kTy, DofType::kTz};
  const DofType kRotations[3] = {DofType::kRx, DofType::kRy, DofType::kRz};
  std::array<std::optional<int>, 3> translation, rotation;
  for (int a = 0; a < 3; ++a) {
    translation[a] = skeleton.FindChannel(0, kTranslations[a]);
    rotation[a] = skeleton.FindChannel(0, kRotations[a]);
  }
  if (rotates) {
    for (int a = 0; a < 3; ++a)
      if (!rotation[a])
        MARKERLESS_THROW(InvalidInputError,
                         "cannot turn the motion into the rig's world: the root '{}' has no {} "
                         "channel (a rotated placement needs all three root rotations)",
                         root.name, DofTypeName(kRotations[a]));
  }
  // rest^T R_W rest: the world rotation expressed in the root's rest frame.
  const Eigen::Matrix3d correction =
      root.parent_from_joint_rest.transpose() * w_r * root.parent_from_joint_rest;
  Eigen::Vector3d previous_angles = Eigen::Vector3d::Zero();
  for (int f = 0; f < placed.NumFrames(); ++f) {
    double* values = placed.frames.row(f).data();
    const double* source = motion.frames.row(f).data();
    const int root_offset = skeleton.ChannelOffset(0);
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    for (int a = 0; a < 3; ++a)
      if (translation[a]) t[a] = source[*translation[a]];
    // t' = W (offset + t) - offset
    const Eigen::Vector3d new_t =
        world_from_motion * (root.offset_in_parent + t) - root.offset_in_parent;
    for (int a = 0; a < 3; ++a) {
      if (translation[a]) {
        values[*translation[a]] = new_t[a];
      } else if (std::abs(new_t[a]) > 1e-9) {
        MARKERLESS_THROW(InvalidInputError,
                         "cannot move the motion into the rig's world: the root '{}' has no {} "
                         "channel (frame {} needs {:.6g} m along it)",
                         root.name, DofTypeName(kTranslations[a]), f, new_t[a]);
      }
    }
    if (!rotates) continue;
    // R(q') = rest^T R_W rest R(q), decomposed in the root's rotation order.
    const Eigen::Matrix3d new_rotation =
        correction * JointMotionRotation(root, source + root_offset);
    Eigen::Vector3d angles = EulerFromRotation(new_rotation, root.rotation_order);
    if (f > 0) {
      for (int k = 0; k < 3; ++k)  // unwrap: the representative nearest the previous frame
        angles[k] += 2 * std::numbers::pi *
                     std::round((previous_angles[k] - angles[k]) / (2 * std::numbers::pi));
    }
    previous_angles = angles;
    for (int k = 0; k < 3; ++k) {
      const int axis = static_cast<int>(root.rotation_order.axes[k]);
      values[*rotation[axis]] = angles[k];
    }
  }
  return placed;
}

Rig TransformRigWorld(const Rig& rig, const Eigen::Isometry3d& new_from_old) {
  Rig transformed = rig;
  const Eigen::Isometry3d old_from_new = new_from_old.inverse();
  for (Camera& camera : transformed.cameras) camera.cam_from_world = camera.cam_from_world * old_from_new;
  return transformed;
}

Rig LoadSynthRig(const std::string& spec, int width, int height, const Eigen::Vector3d& world_up) {
  MARKERLESS_CHECK(!spec.empty(), "no rig given (a preset such as ring:4, or a calibration file)");
  Rig rig;
  if (IsPresetRigSpec(spec)) {
    rig = MakePresetRig(spec, width, height);
    // Presets are Y-up; R_up turns them into the Z-up world like the motion.
    rig = TransformRigWorld(rig, WorldFromMotion(world_up, Eigen::Vector3d::Zero()));
  } else {
    if (!std::filesystem::exists(spec))
      MARKERLESS_THROW(InvalidInputError,
                       "rig '{}' is neither a preset (ring:K[:key=value,...]) nor an existing "
                       "calibration file",
                       spec);
    rig = ReadCalibration(spec);
  }
  rig.Validate();
  return rig;
}

Rig PerturbCalibration(const Rig& rig, double rotation_error_deg, double translation_error_m,
                       double focal_error, std::uint64_t seed) {
  MARKERLESS_CHECK(std::isfinite(rotation_error_deg) && rotation_error_deg >= 0 &&
                       std::isfinite(translation_error_m) && translation_error_m >= 0 &&
                       std::isfinite(focal_error) && focal_error >= 0 && focal_error < 1,
                   "calibration errors ({} deg, {} m, {}) must be finite and >= 0 (focal < 1)",
                   rotation_error_deg, translation_error_m, focal_error);
  Rig perturbed = rig;
  for (int c = 0; c < perturbed.NumCameras(); ++c) {
    Camera& camera = perturbed.cameras[c];
    RandomStream random(seed, SynthStreamId(SynthStream::kCalibration, 0, c));
    const Eigen::Vector3d axis = RandomUnitVector(random);
    const Eigen::Vector3d direction = RandomUnitVector(random);
    const double sign = random.Uniform() < 0.5 ? -1.0 : 1.0;
    const Eigen::Vector3d centre = camera.CentreInWorld();
    // cam_from_world' = R_err cam_from_world (orientation), then centre' = centre + e d.
    const Eigen::Matrix3d rotation =
        Eigen::AngleAxisd(rotation_error_deg * std::numbers::pi / 180.0, axis).toRotationMatrix() *
        camera.cam_from_world.linear();
    const Eigen::Vector3d new_centre = centre + translation_error_m * direction;
    camera.cam_from_world.linear() = rotation;
    camera.cam_from_world.translation() = -rotation * new_centre;
    camera.fx *= 1.0 + sign * focal_error;
    camera.fy *= 1.0 + sign * focal_error;
  }
  return perturbed;
}

SynthSummary SynthesizeCapture(const Skeleton& skeleton, const Motion& motion,
                               const BodyModel& body, const Rig& rig, const SynthOptions& options,
                               const std::filesystem::path& out,
                               const std::function<void(int done, int total)>& progress) {
  namespace fs = std::filesystem;
  const Timer timer;
  // ---- Validate everything before anything is written. ----
  if (const std::string problem = options.Check(); !problem.empty())
    MARKERLESS_THROW(InvalidInputError, "synth options: {}", problem);
  MARKERLESS_CHECK(!out.empty(), "no output folder given");
  rig.Validate();
  body.Validate();
  CheckSameSkeleton(body.skeleton, skeleton);
  MARKERLESS_CHECK(motion.NumFrames() >= 1, "the motion has no frames");
  MARKERLESS_CHECK(motion.frames.cols() == skeleton.NumChannels(),
                   "the motion has {} channels per frame, its skeleton {}", motion.frames.cols(),
                   skeleton.NumChannels());
  MARKERLESS_CHECK(std::isfinite(motion.frame_time) && motion.frame_time > 0,
                   "the motion's frame time {} s is not > 0", motion.frame_time);
  const int last_frame = options.last_frame < 0 ? motion.NumFrames() - 1 : options.last_frame;
  if (options.first_frame >= motion.NumFrames() || last_frame >= motion.NumFrames())
    MARKERLESS_THROW(InvalidInputError,
                     "source frames {}..{} run past the end of the motion ({} frames, 0..{})",
                     options.first_frame, last_frame, motion.NumFrames(), motion.NumFrames() - 1);
  const double source_rate_hz = 1.0 / motion.frame_time;
  const std::vector<int> source_frames = SourceFramesForRate(
      options.first_frame, last_frame, source_rate_hz, options.frame_rate_hz);
  const int num_frames = static_cast<int>(source_frames.size());
  const int num_cameras = rig.NumCameras();

  Motion selected;
  selected.frame_time = 1.0 / options.frame_rate_hz;
  selected.frames.resize(num_frames, motion.frames.cols());
  for (int i = 0; i < num_frames; ++i) selected.frames.row(i) = motion.frames.row(source_frames[i]);
  MARKERLESS_CHECK(selected.frames.allFinite(), "the motion holds non-finite values");

  // Placement into the rig world (optionally centred over the origin along the floor).
  Eigen::Isometry3d world_from_motion = WorldFromMotion(options.world_up, options.motion_offset_m);
  if (options.centre_motion) {
    JointTransforms transforms;
    Eigen::Vector3d low = Eigen::Vector3d::Constant(1e300), high = -low;
    for (int i = 0; i < num_frames; ++i) {
      ComputeJointTransforms(skeleton, selected.frames.row(i).transpose(), &transforms);
      const Eigen::Vector3d root_in_world = world_from_motion * transforms[0].translation();
      low = low.cwiseMin(root_in_world);
      high = high.cwiseMax(root_in_world);
    }
    // The middle of the root path goes over the origin plus the offset's floor component.
    const auto along_floor = [&](const Eigen::Vector3d& x) -> Eigen::Vector3d {
      return x - options.world_up * options.world_up.dot(x);
    };
    const Eigen::Vector3d middle = 0.5 * (low + high);
    world_from_motion.pretranslate(-along_floor(middle) + along_floor(options.motion_offset_m));
  }
  const Motion placed = PlaceMotion(skeleton, selected, world_from_motion);
  const EvalJointSet eval_joints = MakeEvalJointSet(skeleton);

  if (fs::exists(out) && !options.overwrite)
    MARKERLESS_THROW(InvalidInputError, "{} exists; pass --overwrite to replace it", out.string());

  const std::unique_ptr<Backdrop> backdrop =
      MakeBackdrop(options.backdrop, rig, MixSeed(options.seed ^ SynthStreamId(SynthStream::kBackdrop, 0, 0)),
                   options.world_up);
  const ActorFrameRenderer renderer(body, rig, *backdrop, options.world_up, options.render);
  const bool perturb = options.calibration_rotation_error_deg > 0 ||
                       options.calibration_translation_error_m > 0 ||
                       options.calibration_focal_error > 0;
  const Rig written_rig =
      perturb ? PerturbCalibration(rig, options.calibration_rotation_error_deg,
                                   options.calibration_translation_error_m,
                                   options.calibration_focal_error, options.seed)
              : rig;
  const SkinningModel skinning(body);

  // Times and gains (file comment).
  const int bg_per_period = options.background_frames_per_period;
  const int num_background = bg_per_period * options.background_periods;
  const double period_length_s = bg_per_period / options.frame_rate_hz + kPeriodGapS;
  const double actor_start_s = bg_per_period > 0 ? options.background_periods * period_length_s : 0;
  std::vector<double> period_gain(options.background_periods);
  for (int p = 0; p < options.background_periods; ++p) {
    RandomStream random(options.seed, SynthStreamId(SynthStream::kPeriodGain, p, 0));
    period_gain[p] = 1.0 + options.period_gain_spread * random.Uniform(-1.0, 1.0);
  }

  // ---- Write. ----
  StagedDirectory staged(out, options.overwrite);
  const fs::path& root = staged.staging();
  const std::vector<std::string> names = rig.Names();
  for (const std::string& name : names) {
    fs::create_directories(root / "frames" / name);
    fs::create_directories(root / "ground_truth" / "masks" / name);
    if (num_background > 0) fs::create_directories(root / "background" / name);
  }
  WriteCalibration(root / "calibration.yml", written_rig);
  WriteCalibration(root / "ground_truth" / "calibration_true.yml", rig);
  WriteBvh(root / "ground_truth" / "motion.bvh", skeleton, placed, {.metres_per_unit = 1.0});
  // The actor body (its own skeleton, skin and layout), so a tracker can use the subject's exact
  // body; motion.bvh's frames are re-expressed for BVH, the placed frames apply to this skeleton.
  SaveBody(root / "ground_truth" / "body.glb", body);

  const int total_items = (num_frames + num_background) * num_cameras;
  int done_items = 0;
  if (progress) progress(0, total_items);  // rendering starts
  std::vector<std::array<Eigen::Vector3d, kNumEvalJoints>> joints(num_frames);
  std::vector<std::int64_t> in_image(static_cast<std::size_t>(num_frames) * num_cameras, 0);
  std::vector<std::int64_t> in_mask(in_image.size(), 0);
  std::vector<std::uint8_t> actor_visible(in_image.size(), 0);

  WorkerPool pool(options.threads);
  PerWorker<SkinningScratch> skin_scratch(pool, [&skinning] { return SkinningScratch(skinning); });
  PerWorker<CameraFrameBuffers> render_scratch(pool);
  std::vector<std::vector<Eigen::Vector3f>> block_vertices(kBlockFrames);

  for (int block_start = 0; block_start < num_frames; block_start += kBlockFrames) {
    const int block_size = std::min(kBlockFrames, num_frames - block_start);
    // Skin every frame of the block (one task per frame).
    pool.ForEach(block_size, [&](int i) {
      const int frame = block_start + i;
      SkinningScratch& scratch = skin_scratch.Local();
      PoseSkin(skinning, placed.frames.row(frame).transpose(), &scratch);
      block_vertices[i].assign(scratch.vertices.begin(), scratch.vertices.end());
      joints[frame] = EvalJointPositions(eval_joints, scratch.world_from_joint);
    });
    // Render every (frame, camera) of the block.
    pool.ForEach(block_size * num_cameras, [&](int item) {
      const int i = item / num_cameras, camera_index = item % num_cameras;
      const int frame = block_start + i;
      const Camera& camera = rig.cameras[camera_index];
      CameraFrameBuffers& scratch = render_scratch.Local();
      RandomStream random(options.seed,
                          SynthStreamId(SynthStream::kActorFrame, frame, camera_index));
      // Isolated: a nested parallel region inside must not pick up another item that would
      // reuse this thread's scratch.
      pool.Isolated([&] {
        renderer.Render(camera_index, actor_start_s + frame / options.frame_rate_hz,
                        block_vertices[i], 1.0, random, &scratch.colour, &scratch.mask);
      });
      WritePng(root / FramePath("frames", camera.name, frame), scratch.colour);
      WritePng(root / FramePath("ground_truth/masks", camera.name, frame),
               MaskToGray(scratch.mask));
      // The check: each ground-truth joint that projects into the image lands on the mask.
      std::int64_t inside = 0, hits = 0;
      for (const Eigen::Vector3d& joint_in_world : joints[frame]) {
        const std::optional<Eigen::Vector2d> pixel = camera.Project(joint_in_world);
        if (!pixel || !camera.InImage(*pixel)) continue;
        ++inside;
        // Pixel (x, y) covers [x - 0.5, x + 0.5) x [y - 0.5, y + 0.5) (camera.h).
        const int x = static_cast<int>(std::floor(pixel->x() + 0.5));
        const int y = static_cast<int>(std::floor(pixel->y() + 0.5));
        if (scratch.mask.Get(x, y)) ++hits;
      }
      in_image[static_cast<std::size_t>(frame) * num_cameras + camera_index] = inside;
      in_mask[static_cast<std::size_t>(frame) * num_cameras + camera_index] = hits;
      actor_visible[static_cast<std::size_t>(frame) * num_cameras + camera_index] =
          scratch.mask.Count() > 0;
    });
    done_items += block_size * num_cameras;
    if (progress) progress(done_items, total_items);
  }

  for (int block_start = 0; block_start < num_background; block_start += kBlockFrames) {
    const int block_size = std::min(kBlockFrames, num_background - block_start);
    pool.ForEach(block_size * num_cameras, [&](int item) {
      const int index = block_start + item / num_cameras, camera_index = item % num_cameras;
      const int period = index / bg_per_period, k = index % bg_per_period;
      CameraFrameBuffers& scratch = render_scratch.Local();
      RandomStream random(options.seed,
                          SynthStreamId(SynthStream::kBackgroundFrame, index, camera_index));
      pool.Isolated([&] {
        renderer.RenderBackgroundOnly(camera_index,
                                      period * period_length_s + k / options.frame_rate_hz,
                                      period_gain[period], random, &scratch.colour);
      });
      WritePng(root / FramePath("background", rig.cameras[camera_index].name, index),
               scratch.colour);
    });
    done_items += block_size * num_cameras;
    if (progress) progress(done_items, total_items);
  }

  GroundTruthJoints truth;
  for (int j = 0; j < kNumEvalJoints; ++j)
    truth.joint_names.push_back(EvalJointName(static_cast<EvalJoint>(j)));
  truth.frame_rate_hz = options.frame_rate_hz;
  truth.positions.resize(num_frames);
  for (int i = 0; i < num_frames; ++i) truth.positions[i].assign(joints[i].begin(), joints[i].end());
  WriteGroundTruthJoints(root / "ground_truth" / "joints.json", truth);

  SynthSummary summary;
  summary.frames = num_frames;
  summary.cameras = num_cameras;
  summary.background_frames = num_background;
  summary.source_frames = source_frames;
  summary.out = out;
  std::int64_t hits = 0;
  summary.joint_views =
      static_cast<std::int64_t>(num_frames) * num_cameras * kNumEvalJoints;
  summary.actor_visible_fraction.assign(num_cameras, 0.0);
  for (std::size_t k = 0; k < actor_visible.size(); ++k)
    summary.actor_visible_fraction[k % num_cameras] += actor_visible[k] / double(num_frames);
  for (std::size_t k = 0; k < in_image.size(); ++k) {
    summary.joints_in_image += in_image[k];
    hits += in_mask[k];
  }
  summary.mask_joint_hit_rate =
      summary.joints_in_image > 0 ? static_cast<double>(hits) / summary.joints_in_image : 0.0;

  CaptureManifest manifest;
  manifest.frame_rate_hz = options.frame_rate_hz;
  manifest.frame_count = num_frames;
  manifest.world_up = options.world_up;
  manifest.calibration = "calibration.yml";
  manifest.cameras = names;
  manifest.frames = ImageSequence("frames", num_frames);
  if (num_background > 0) manifest.background = ImageSequence("background", num_background);
  if (!options.video.empty()) {
    // The PNGs, rendered in parallel, become one video per camera (in order, one thread per
    // camera file), then go.
    auto to_video = [&](const std::string& folder, int count) {
      pool.ForEach(num_cameras, [&](int c) {
        const std::string& name = rig.cameras[c].name;
        VideoWriter writer(root / folder / fmt::format("{}.{}", name, options.video),
                           options.frame_rate_hz, rig.cameras[c].width, rig.cameras[c].height);
        for (int k = 0; k < count; ++k) writer.Write(ReadImageRgb(root / FramePath(folder, name, k)));
        writer.Close();
        fs::remove_all(root / folder / name);
      });
    };
    to_video("frames", num_frames);
    manifest.frames = VideoSequence("frames", num_frames, options.video);
    if (num_background > 0) {
      to_video("background", num_background);
      manifest.background = VideoSequence("background", num_background, options.video);
    }
  }
  manifest.background_periods = options.background_periods;
  manifest.ground_truth_masks = ImageSequence("ground_truth/masks", num_frames);
  manifest.ground_truth_motion = "ground_truth/motion.bvh";
  manifest.ground_truth_joints = "ground_truth/joints.json";

  nlohmann::json option_json = {
      {"source_first_frame", options.first_frame},
      {"source_last_frame", last_frame},
      {"source_rate_hz", source_rate_hz},
      {"frame_rate_hz", options.frame_rate_hz},
      {"seed", options.seed},
      {"backdrop", options.backdrop},
      {"background_frames_per_period", bg_per_period},
      {"background_periods", options.background_periods},
      {"period_gain_spread", options.period_gain_spread},
      {"noise_sigma", options.render.sensor.noise_sigma},
      {"gain_flicker_sigma", options.render.sensor.gain_flicker_sigma},
      {"blur_sigma_px", options.render.sensor.blur_sigma_px},
      {"shadows", options.render.shadows.enabled},
      {"shadow_strength", options.render.shadows.strength},
      {"shadow_softness_m", options.render.shadows.softness_m},
      {"texture_amplitude", options.render.appearance.texture_amplitude},
      {"calibration_rotation_error_deg", options.calibration_rotation_error_deg},
      {"calibration_translation_error_m", options.calibration_translation_error_m},
      {"calibration_focal_error", options.calibration_focal_error},
      {"centre_motion", options.centre_motion},
      {"motion_offset_m", {options.motion_offset_m.x(), options.motion_offset_m.y(),
                           options.motion_offset_m.z()}},
  };
  std::string world_from_motion_text;
  for (int r = 0; r < 3; ++r)
    world_from_motion_text += fmt::format(
        "{}{:.9g} {:.9g} {:.9g} {:.9g}", r ? "; " : "", world_from_motion.matrix()(r, 0),
        world_from_motion.matrix()(r, 1), world_from_motion.matrix()(r, 2),
        world_from_motion.matrix()(r, 3));
  manifest.provenance = options.provenance;
  manifest.provenance["tool"] = "markerless synth";
  manifest.provenance["version"] = kToolVersion;
  manifest.provenance["seed"] = std::to_string(options.seed);
  manifest.provenance["options"] = option_json.dump();
  manifest.provenance["source_frames"] =
      fmt::format("{}..{} of {} at {:.6g} Hz -> {} frames at {:.6g} Hz", options.first_frame,
                  last_frame, motion.NumFrames(), source_rate_hz, num_frames,
                  options.frame_rate_hz);
  manifest.provenance["world_from_motion"] = world_from_motion_text;
  manifest.provenance["ground_truth_frame"] =
      "motion.bvh, joints.json and the images are in the calibration world (the source motion "
      "placed by world_from_motion, folded into the root channels); metres";
  manifest.provenance["ground_truth_calibration"] = "ground_truth/calibration_true.yml";
  manifest.provenance["ground_truth_body"] = "ground_truth/body.glb";
  manifest.provenance["calibration_error"] =
      perturb ? fmt::format("calibration.yml perturbed: {} deg, {} m, focal {} (images rendered "
                            "with ground_truth/calibration_true.yml)",
                            options.calibration_rotation_error_deg,
                            options.calibration_translation_error_m,
                            options.calibration_focal_error)
              : "none (calibration.yml is exact)";
  if (!manifest.provenance.count("body")) manifest.provenance["body"] = body.name;
  manifest.provenance["mask_joint_hit_rate"] = fmt::format("{:.6f}", summary.mask_joint_hit_rate);
  WriteCaptureManifest(root / "capture.json", manifest);

  staged.Commit();
  summary.seconds = timer.ElapsedSeconds();
  return summary;
}

}  // namespace markerless
