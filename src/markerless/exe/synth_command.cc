#include "markerless/exe/synth_command.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include "markerless/body/builtin_motion.h"
#include "markerless/camera/rig.h"
#include "markerless/exe/commands.h"
#include "markerless/exe/convert_command.h"
#include "markerless/io/body_file.h"
#include "markerless/io/motion_io.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/progress.h"

namespace markerless {
namespace {

std::optional<double> ParseNumber(std::string_view text) {
  double value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || error != std::errc() || end != text.data() + text.size() ||
      !std::isfinite(value))
    return std::nullopt;
  return value;
}

std::string QuoteArgument(const std::string& argument) {
  if (!argument.empty() && argument.find_first_of(" \t\"'\\$") == std::string::npos)
    return argument;
  std::string quoted = "'";
  for (char c : argument) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

struct LoadedMotion {
  SkeletonMotion data;
  std::string description;  // for the provenance
};

LoadedMotion LoadMotion(const SynthCommandOptions& options) {
  LoadedMotion loaded;
  if (options.motion.empty()) {
    const std::string spec = options.skeleton.empty() ? "humanoid" : options.skeleton;
    loaded.data.skeleton = LoadSkeletonSpec(spec, options.source);
    WalkMotionOptions walk;
    walk.duration_s = options.walk_seconds;
    walk.frame_rate_hz = 120.0;  // like the CMU captures, so 120 -> 60 Hz subsampling is the default
    walk.path_radius_m = 1.0;    // a circle about the origin: stays inside the preset rings
    MARKERLESS_CHECK(walk.Check(), "--walk-seconds {} is not a valid walk length",
                     options.walk_seconds);
    loaded.data.motion = MakeWalkMotion(loaded.data.skeleton, walk);
    loaded.description = fmt::format("built-in walk ({} s at 120 Hz, 1 m circle) on skeleton {}",
                                     options.walk_seconds, spec);
    return loaded;
  }
  const std::string extension = LowerExtension(options.motion);
  if (extension == ".bvh") {
    MARKERLESS_CHECK(options.skeleton.empty(),
                     "--skeleton '{}' is not used with a BVH motion (the BVH has its own "
                     "skeleton); leave it out",
                     options.skeleton);
    loaded.data = ReadMotionFiles({options.motion},
                                  {.bvh_metres_per_unit = options.source.bvh_metres_per_unit});
    loaded.description = options.motion.string();
  } else if (extension == ".amc") {
    MARKERLESS_CHECK(LowerExtension(options.skeleton) == ".asf",
                     "the AMC motion '{}' needs its ASF skeleton (--skeleton S.asf)",
                     options.motion.string());
    loaded.data = ReadMotionFiles({options.skeleton, options.motion});
    loaded.description = options.skeleton + " + " + options.motion.string();
  } else {
    MARKERLESS_THROW(InvalidInputError,
                     "--motion '{}' is neither a .bvh nor an .amc file", options.motion.string());
  }
  return loaded;
}

BodyModel LoadSynthBody(const SynthCommandOptions& options, const Skeleton& skeleton) {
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
  return BuildBody(skeleton, options.body, options.source);
}

}  // namespace

std::pair<int, int> ParseImageSize(const std::string& text) {
  const std::size_t x = text.find('x');
  if (x != std::string::npos) {
    const std::optional<double> w = ParseNumber(std::string_view(text).substr(0, x));
    const std::optional<double> h = ParseNumber(std::string_view(text).substr(x + 1));
    if (w && h && *w == std::floor(*w) && *h == std::floor(*h) && *w >= 1 && *h >= 1 &&
        *w <= 16384 && *h <= 16384)
      return {static_cast<int>(*w), static_cast<int>(*h)};
  }
  MARKERLESS_THROW(InvalidInputError,
                   "--size '{}' is not WIDTHxHEIGHT with sizes in 1..16384 (e.g. 640x480)", text);
}

std::array<double, 3> ParseTriple(const std::string& text, const std::string& what) {
  std::array<double, 3> values{};
  std::size_t start = 0;
  for (int k = 0; k < 3; ++k) {
    const std::size_t comma = k < 2 ? text.find(',', start) : text.size();
    const std::optional<double> value =
        comma == std::string::npos ? std::nullopt
                                   : ParseNumber(std::string_view(text).substr(start, comma - start));
    if (!value || (k == 2 && text.find(',', start) != std::string::npos))
      MARKERLESS_THROW(InvalidInputError, "{} '{}' is not three numbers separated by commas", what,
                       text);
    values[k] = *value;
    start = comma + 1;
  }
  return values;
}

Eigen::Vector3d ParseWorldUp(const std::string& text) {
  if (text == "y" || text == "Y" || text == "+y") return Eigen::Vector3d::UnitY();
  if (text == "z" || text == "Z" || text == "+z") return Eigen::Vector3d::UnitZ();
  MARKERLESS_THROW(InvalidInputError, "--rig-up '{}' is neither y nor z", text);
}

SynthSummary RunSynthImpl(const SynthCommandOptions& options,
                          const std::function<void(int done, int total)>& progress) {
  MARKERLESS_CHECK(!options.out.empty(), "no output folder given (--out DIR)");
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
  if (const std::string problem = synth.Check(); !problem.empty())
    MARKERLESS_THROW(InvalidInputError, "{}", problem);
  // Cheap checks before any loading.
  if (std::filesystem::exists(options.out) && !synth.overwrite)
    MARKERLESS_THROW(InvalidInputError, "{} exists; pass --overwrite to replace it",
                     options.out.string());

  const LoadedMotion motion = LoadMotion(options);
  const auto [first, end] = ParseFrameRange(options.frames, motion.data.motion.NumFrames());
  synth.first_frame = first;
  synth.last_frame = end - 1;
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

int RunSynth(int argc, char** argv) {
  CLI::App app(
      "Write a synthetic multi-view capture with exact ground truth: a motion (ASF+AMC, BVH, or\n"
      "the built-in walk) of a body rendered through a rig (preset ring or calibration file)\n"
      "over a procedural or real-video backdrop, with sensor noise, gain flicker, floor shadows\n"
      "and optional calibration error. Layout of DIR (docs/CAPTURE_FORMAT.md):\n"
      "  capture.json, calibration.yml, frames/<cam>/NNNNNN.png, background/<cam>/NNNNNN.png\n"
      "  (3 periods), ground_truth/{motion.bvh, joints.json, masks/<cam>/, calibration_true.yml}.\n"
      "All ground truth is in the calibration world, metres. Output is bit-identical for a given\n"
      "--seed whatever --threads; the capture appears complete or not at all (DIR.partial is\n"
      "renamed at the end).",
      "markerless synth");
  SynthCommandOptions options;
  SynthOptions& synth = options.synth;
  app.add_option("--skeleton", options.skeleton,
                 "Skeleton: S.asf (with --motion M.amc), or 'humanoid' / S.asf without --motion "
                 "for the built-in walk; default humanoid when there is no motion");
  app.add_option("--motion", options.motion,
                 "Motion: M.amc (with --skeleton S.asf) or M.bvh alone; none: the built-in walk "
                 "(120 Hz, on a 1 m circle about the origin)");
  app.add_option("--walk-seconds", options.walk_seconds, "Length of the built-in walk [s]")
      ->capture_default_str();
  app.add_option("--body", options.body,
                 "Body: procedural | cylinders | makehuman[:proxy741|male1591|female1605] | a "
                 "body file (.glb/.gltf from `markerless body`, same skeleton as the motion) | a "
                 "mesh file bound to the motion's skeleton")
      ->capture_default_str();
  app.add_option("--makehuman-dir", options.source.makehuman_dir,
                 "Folder of the MakeHuman assets (for --body makehuman...)");
  app.add_option("--bvh-scale", options.source.bvh_metres_per_unit,
                 "Metres per unit of a BVH motion (0: detect)")
      ->capture_default_str();
  app.add_option("--rig", options.rig,
                 "Rig: a preset 'ring:K[:radius=R,height=H1/H2,fov=DEG,target_height=H,start=DEG]' "
                 "(Y-up, looking at the origin) or a calibration file (.yml/.json OpenCV, .toml, "
                 ".qca.txt, EasyMocap folder); a file's image sizes win over --size")
      ->capture_default_str();
  app.add_option("--rig-up", options.rig_up,
                 "World up of the rig: y, or z (the Y-up motion is turned +90 deg about X into the "
                 "Z-up world; a preset ring is turned the same way)")
      ->check(CLI::IsMember({"y", "z"}))
      ->capture_default_str();
  app.add_option("--out,-o", options.out, "Output capture folder")->required();
  app.add_option("--frames", options.frames,
                 "Source frames A:B (0-based, B excluded; A or B may be left out); a range past "
                 "the motion's end is an error; default all");
  app.add_option("--rate", synth.frame_rate_hz,
                 "Output frame rate [Hz]: source frames are subsampled (120 -> 60 takes every "
                 "second frame; other ratios take the nearest source frame); not above the "
                 "source rate")
      ->capture_default_str();
  app.add_option("--size", options.size,
                 "Image size WIDTHxHEIGHT of preset rigs (calibration files keep theirs)")
      ->capture_default_str();
  app.add_option("--backdrop", synth.backdrop,
                 "Backdrop: 'procedural' (textured room) or 'video:PATH' (crops/warps of a real "
                 "video, e.g. video:../shared/data/sports2d/demo.mp4)")
      ->capture_default_str();
  app.add_option("--background-frames", synth.background_frames_per_period,
                 "Background-only frames per period (3 periods, slightly different illumination, "
                 "captured before the actor); 0: none")
      ->capture_default_str();
  app.add_option("--noise", synth.render.sensor.noise_sigma,
                 "Sensor noise sigma [8-bit levels]")
      ->capture_default_str();
  app.add_option("--flicker", synth.render.sensor.gain_flicker_sigma,
                 "Gain flicker sigma per frame and camera (multiplicative)")
      ->capture_default_str();
  app.add_option("--blur", synth.render.sensor.blur_sigma_px, "Optics blur sigma [pixels]")
      ->capture_default_str();
  bool no_shadows = false;
  app.add_flag("--no-shadows", no_shadows, "No soft shadows of the actor on the floor");
  app.add_option("--calib-error", options.calib_error,
                 "ROT_DEG,TRANS_MM,FOCAL_FRACTION: perturb the WRITTEN calibration of each camera "
                 "by exactly this rotation (random axis), centre shift (random direction) and "
                 "focal scale (1 +- f); images use the exact rig, kept in "
                 "ground_truth/calibration_true.yml");
  app.add_option("--offset", options.offset,
                 "X,Y,Z [m]: move the placed motion in the rig world");
  app.add_flag("--centre", synth.centre_motion,
               "Move the motion along the floor so the middle of its root path is over the "
               "origin (plus --offset). With a calibration-file rig this is the default, over the "
               "floor point below the rig's gaze point (nearest all optical axes), unless "
               "--offset or --no-centre is given");
  app.add_flag("--no-centre", options.no_centre,
               "Calibration-file rigs: place the motion as it is (plus --offset)");
  app.add_option("--seed", synth.seed, "Seed of every random draw")->capture_default_str();
  app.add_option("--threads", synth.threads, "Worker threads (0: all cores); output identical")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_flag("--overwrite", synth.overwrite, "Replace an existing output folder");
  app.footer(
      "Examples:\n"
      "  markerless synth --out walk_capture                       (built-in humanoid walk)\n"
      "  markerless synth --skeleton 07-walk.asf --motion 07_05-walk.amc --body procedural \\\n"
      "      --rig ring:4 --out DIR --seed 7\n"
      "  markerless synth --motion 131_01.bvh --rig calib.toml --rig-up z --frames 0:600 \\\n"
      "      --backdrop video:demo.mp4 --calib-error 0.5,10,0.01 --out DIR");
  CLI11_PARSE(app, argc, argv);
  synth.render.shadows.enabled = !no_shadows;
  options.command_line = "markerless synth";
  for (int i = 1; i < argc; ++i) options.command_line += " " + QuoteArgument(argv[i]);

  // The bar starts on the first report (the total is known only after loading), with done = 0,
  // so its rate counts from the start of rendering.
  std::unique_ptr<ProgressBar> bar;
  const SynthSummary summary = RunSynthImpl(options, [&bar](int done, int total) {
    if (!bar) {
      bar = std::make_unique<ProgressBar>("synth", total);
      if (done == 0) return;
    }
    bar->Update(done);
  });
  if (bar) bar->Finish();
  std::printf("%s\n", summary.ToString().c_str());
  return 0;
}

}  // namespace markerless
