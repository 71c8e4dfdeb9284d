// `markerless synth --out DIR`: flags onto SynthPipelineOptions (pipeline/synth_pipeline.h), a
// progress bar, the summary line.
#include <CLI/CLI.hpp>

#include <cstdio>

#include "markerless/exe/cli_options.h"
#include "markerless/exe/commands.h"
#include "markerless/pipeline/synth_pipeline.h"

namespace markerless {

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
  SynthPipelineOptions options;
  SynthOptions& synth = options.synth;
  AddMotionFlags(&app, &options.motion, &options.skeleton,
                 "none: the built-in walk (120 Hz, on a 1 m circle about the origin)",
                 "without --motion, the skeleton of the built-in walk: 'humanoid' (default) or "
                 "S.asf");
  app.add_option("--walk-seconds", options.walk_seconds, "Length of the built-in walk [s]")
      ->capture_default_str();
  AddBodyFlag(&app, &options.body,
              "The rendered body (the actor), built on the motion's skeleton (a body file must "
              "have that skeleton; a mesh file is bound to it)");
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
  AddOutFlag(&app, &options.out, "Output capture folder");
  AddFramesFlag(&app, &options.frames,
                "Source-motion frames (a range past the motion's end is an error)");
  app.add_option("--rate", synth.frame_rate_hz,
                 "Output frame rate [Hz]: source frames are subsampled (120 -> 60 takes every "
                 "second frame; other ratios take the nearest source frame); not above the "
                 "source rate")
      ->capture_default_str();
  AddSizeFlag(&app, &options.size, "Image size of preset rigs (calibration files keep theirs):");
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
  app.add_flag("--no-shadows", no_shadows,
               "Render no soft shadows of the actor on the floor (segment's shadow handling is "
               "--no-shadow-suppression)");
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
  app.add_option("--video", synth.video,
                 "Write the frames and the background as one video per camera: mkv (FFV1, "
                 "lossless), mp4 or avi (lossy); default PNG sequences")
      ->check(CLI::IsMember({"mkv", "mp4", "avi"}));
  AddSeedFlag(&app, &synth.seed);
  AddThreadsFlag(&app, &synth.threads);
  AddOverwriteFlag(&app, &synth.overwrite, "the output folder");
  Verbosity verbosity;
  AddVerbosityFlags(&app, &verbosity);
  app.footer(
      "Examples:\n"
      "  markerless synth --out walk_capture                       (built-in humanoid walk)\n"
      "  markerless synth --skeleton 07-walk.asf --motion 07_05-walk.amc --body procedural \\\n"
      "      --rig ring:4 --out DIR --seed 7\n"
      "  markerless synth --motion 131_01.bvh --rig calib.toml --rig-up z --frames 600 \\\n"
      "      --backdrop video:demo.mp4 --calib-error 0.5,10,0.01 --out DIR");
  MARKERLESS_PARSE_FLAGS(app, argc, argv);
  ApplyVerbosity(verbosity);
  synth.render.shadows.enabled = !no_shadows;
  options.command_line = CommandLine("markerless synth", argc, argv);

  // The bar starts on the first report (the total is known only after loading), with done = 0,
  // so its rate counts from the start of rendering.
  CommandProgress bar("synth", verbosity);
  const SynthSummary summary =
      RunSynthPipeline(options, [&bar](int done, int total) { bar.Update(done, total); });
  bar.Finish();
  std::printf("%s\n", summary.ToString().c_str());
  return 0;
}

}  // namespace markerless
