// Small synthetic captures for tests (library markerless_synth_testing; tests only).
//
// A test capture is the sample humanoid (body/humanoid.h) walking on a circle of radius 1 m
// (body/builtin_motion.h), filmed by a ring of cameras (camera/rig.h MakePresetRig "ring:K") in the
// procedural room with sensor noise, gain flicker and floor shadows (SynthOptions defaults), with
// three background periods and every ground-truth file synth writes (masks, joints, motion, body).
// Tests that only read a capture share one per process (SharedTestCapture); tests that change
// files work on a copy (CopyTestCapture).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace markerless::testing {

struct TestCaptureOptions {
  int cameras = 2;                // ring cameras
  int width = 160;                // image size [px]
  int height = 120;
  int source_last_frame = 14;     // last frame of the 120 Hz walk: (last + 1) / 2 frames at 60 Hz
  int background_per_period = 5;  // background-only frames per period (0: none)
  std::string body = "procedural";  // "procedural" or "cylinders" (built on the humanoid)
  std::uint64_t seed = 3;
  std::string video;              // "" PNG sequences, or SynthOptions::video ("mkv", ...)
  // A short text naming the options (used as the shared capture's folder name).
  std::string Key() const;
};

// Synthesises a capture into `out` (which must not exist) and returns `out`.
std::filesystem::path MakeTestCapture(const std::filesystem::path& out,
                                      const TestCaptureOptions& options = {});

// The capture for `options`, synthesised once per process under the system temp folder (outside
// the per-test MakeTempDir folders, which are emptied on every call) and removed at exit. Read it,
// do not change it.
const std::filesystem::path& SharedTestCapture(const TestCaptureOptions& options = {});

// A copy of `source` at dir / name (e.g. dir = a test's MakeTempDir()).
std::filesystem::path CopyTestCapture(const std::filesystem::path& source,
                                      const std::filesystem::path& dir, const std::string& name);

}  // namespace markerless::testing
