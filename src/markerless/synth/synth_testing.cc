#include "markerless/synth/synth_testing.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdlib>
#include <map>
#include <memory>
#include <mutex>
#include <system_error>

#include "markerless/body/body_builders.h"
#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/camera/rig.h"
#include "markerless/synth/capture_synthesizer.h"
#include "markerless/util/error.h"

namespace markerless::testing {

namespace fs = std::filesystem;

std::string TestCaptureOptions::Key() const {
  return fmt::format("ring{}_{}x{}_f{}_bg{}_{}_s{}{}", cameras, width, height, source_last_frame,
                     background_per_period, body, seed, video.empty() ? "" : "_" + video);
}

fs::path MakeTestCapture(const fs::path& out, const TestCaptureOptions& options) {
  const Skeleton skeleton = MakeSampleHumanoid();
  // Long enough for any source_last_frame a test asks for (the walk is periodic).
  const double duration_s = (options.source_last_frame + 1) / 120.0 + 0.05;
  const Motion motion = MakeWalkMotion(
      skeleton, {.duration_s = duration_s, .frame_rate_hz = 120.0, .path_radius_m = 1.0});
  BodyModel body;
  if (options.body == "procedural") {
    body = MakeProceduralBody(skeleton);
  } else if (options.body == "cylinders") {
    body = MakeCylinderBody(skeleton);
  } else {
    MARKERLESS_THROW(InvalidInputError, "test capture body must be procedural or cylinders, not '{}'",
                     options.body);
  }
  const Rig rig = MakePresetRig(fmt::format("ring:{}", options.cameras), options.width,
                                options.height);
  SynthOptions synth;
  synth.seed = options.seed;
  synth.last_frame = options.source_last_frame;
  synth.background_frames_per_period = options.background_per_period;
  synth.video = options.video;
  SynthesizeCapture(skeleton, motion, body, rig, synth, out);
  return out;
}

namespace {

// The per-process folder of shared captures, removed at exit.
struct SharedCaptures {
  fs::path base = fs::temp_directory_path() /
                  ("markerless_test_captures_" + std::to_string(::getpid()));
  std::mutex mutex;
  std::map<std::string, std::unique_ptr<fs::path>> by_key;
  ~SharedCaptures() {
    std::error_code ignored;
    fs::remove_all(base, ignored);
  }
};

SharedCaptures& Shared() {
  static SharedCaptures shared;
  return shared;
}

}  // namespace

const fs::path& SharedTestCapture(const TestCaptureOptions& options) {
  SharedCaptures& shared = Shared();
  const std::lock_guard<std::mutex> lock(shared.mutex);
  std::unique_ptr<fs::path>& entry = shared.by_key[options.Key()];
  if (!entry) {
    const fs::path dir = shared.base / options.Key();
    fs::remove_all(dir);
    fs::create_directories(shared.base);
    entry = std::make_unique<fs::path>(MakeTestCapture(dir, options));
  }
  return *entry;
}

fs::path CopyTestCapture(const fs::path& source, const fs::path& dir, const std::string& name) {
  const fs::path copy = dir / name;
  fs::copy(source, copy, fs::copy_options::recursive);
  return copy;
}

}  // namespace markerless::testing
