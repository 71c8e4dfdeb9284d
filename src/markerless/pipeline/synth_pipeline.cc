#include "markerless/pipeline/synth_pipeline.h"

#include <fmt/format.h>

#include <tuple>
#include <utility>

#include "markerless/body/builtin_motion.h"
#include "markerless/camera/rig.h"
#include "markerless/io/body_file.h"
#include "markerless/pipeline/body_tools.h"
#include "markerless/pipeline/motion_input.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/require.h"

namespace markerless {
namespace {

struct LoadedMotion {
  SkeletonMotion data;
  std::string description;  // for the provenance
};

LoadedMotion LoadMotion(const SynthPipelineOptions& options) {
  LoadedMotion loaded;
  if (options.motion.empty()) {
    const std::string spec = options.skeleton.empty() ? "humanoid" : options.skeleton;
    loaded.data.skeleton = LoadSkeletonSpec(spec, options.source);
    WalkMotionOptions walk;
    walk.duration_s = options.walk_seconds;
    walk.frame_rate_hz = 120.0;  // like the CMU captures, so 120 -> 60 Hz subsampling is the default
    walk.path_radius_m = 1.0;    // a circle about the origin: stays inside the preset rings
    MARKERLESS_REQUIRE(walk.Check(), "--walk-seconds {} is not a valid walk length",
                     options.walk_seconds);
    loaded.data.motion = MakeWalkMotion(loaded.data.skeleton, walk);
    loaded.description = fmt::format("built-in walk ({} s at 120 Hz, 1 m circle) on skeleton {}",
                                     options.walk_seconds, spec);
    return loaded;
  }
  const MotionInput input{.motion = options.motion,
                          .skeleton = options.skeleton,
                          .bvh_metres_per_unit = options.source.bvh_metres_per_unit};
  loaded.data = ReadMotionInput(input);
  loaded.description = input.Description();
  return loaded;
}

BodyModel LoadSynthBody(const SynthPipelineOptions& options, const Skeleton& skeleton) {
  const std::string extension = LowerExtension(options.body);
  if (!IsBuiltInSkinSpec(options.body) && (extension == ".glb" || extension == ".gltf")) {
    BodyModel body = LoadBody(options.body);
    if (body.skeleton.NumJoints() > 0 &&
        body.skin.weights.NumVertices() == body.skin.NumVertices()) {
      // A Markerless body file: its skeleton must be the motion's.
      CheckSameSkeleton(body.skeleton, skeleton);
      return body;
    }
    // A plain mesh: bound to the motion's skeleton.
  }
  BodySourceOptions source = options.source;
  if (source.makehuman_dir.empty())  // as track: the shared data's MakeHuman folder
    source.makehuman_dir = MakeBodySourceOptions(source.layout, {}).makehuman_dir;
  return BuildBody(skeleton, options.body, source);
}

// options.synth with the textual options (up, size, calibration error, offset) applied.
SynthOptions ResolvedSynthOptions(const SynthPipelineOptions& options) {
  SynthOptions synth = options.synth;
  synth.world_up = ParseWorldUp(options.rig_up);
  std::tie(synth.width, synth.height) = ParseImageSize(options.size);
  if (!options.calib_error.empty()) {
    const std::array<double, 3> error = ParseTriple(options.calib_error, "--calib-error");
    synth.calibration_rotation_error_deg = error[0];
    synth.calibration_translation_error_m = error[1] / 1000.0;  // given in mm
    synth.calibration_focal_error = error[2];
  }
  if (!options.offset.empty()) {
    const std::array<double, 3> offset = ParseTriple(options.offset, "--offset");
    synth.motion_offset_m = Eigen::Vector3d(offset[0], offset[1], offset[2]);
  }
  return synth;
}

}  // namespace

bool SynthPipelineOptions::Check(std::string* why) const {
  const auto fail = [why](std::string message) {
    if (why) *why = std::move(message);
    return false;
  };
  if (out.empty()) return fail("no output folder given (--out DIR)");
  try {
    ParseWorldUp(rig_up);
    ParseImageSize(size);
    if (!calib_error.empty()) ParseTriple(calib_error, "--calib-error");
    if (!offset.empty()) ParseTriple(offset, "--offset");
  } catch (const InvalidInputError& error) {
    return fail(error.what());
  }
  if (const std::string problem = ResolvedSynthOptions(*this).Check(); !problem.empty())
    return fail(problem);
  return true;
}

SynthSummary RunSynthPipeline(const SynthPipelineOptions& options,
                              const std::function<void(int done, int total)>& progress) {
  if (std::string why; !options.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  SynthOptions synth = ResolvedSynthOptions(options);
  // Cheap checks before any loading.
  if (std::filesystem::exists(options.out) && !synth.overwrite)
    MARKERLESS_THROW(InvalidInputError, "{} exists; pass --overwrite to replace it",
                     options.out.string());

  const LoadedMotion motion = LoadMotion(options);
  const FrameRange frames = ParseFrameRange(options.frames, motion.data.motion.NumFrames());
  synth.first_frame = frames.first;
  synth.last_frame = frames.last;
  const Rig rig = LoadSynthRig(options.rig, synth.width, synth.height, synth.world_up);
  if (!IsPresetRigSpec(options.rig) && options.offset.empty() && !options.no_centre &&
      rig.NumCameras() >= 2) {
    const Eigen::Vector3d gaze = RigGazePoint(rig);
    synth.centre_motion = true;
    synth.motion_offset_m = gaze - synth.world_up * synth.world_up.dot(gaze);
    synth.provenance["placement"] = fmt::format(
        "centred over ({:.3f}, {:.3f}, {:.3f}) m, the floor point below the rig's gaze point",
        synth.motion_offset_m.x(), synth.motion_offset_m.y(), synth.motion_offset_m.z());
  }
  const BodyModel body = LoadSynthBody(options, motion.data.skeleton);

  synth.provenance["command_line"] = options.command_line;
  synth.provenance["motion"] = motion.description;
  synth.provenance["body"] = options.body + " (" + body.name + ", " +
                             std::to_string(body.skin.NumVertices()) + " vertices)";
  synth.provenance["rig"] = options.rig;
  synth.provenance["rig_up"] = options.rig_up;
  return SynthesizeCapture(motion.data.skeleton, motion.data.motion, body, rig, synth, options.out,
                           progress);
}

}  // namespace markerless
