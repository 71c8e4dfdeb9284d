#include "markerless/fuzz/fuzz_targets.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/tracking_layout.h"
#include "markerless/io/asf_amc.h"
#include "markerless/io/body_file.h"
#include "markerless/io/bvh.h"
#include "markerless/io/calibration_io.h"
#include "markerless/io/capture.h"
#include "markerless/io/joint_map_file.h"
#include "markerless/io/makehuman.h"
#include "markerless/io/mesh_io.h"
#include "markerless/io/motion_io.h"
#include "markerless/io/toml_reader.h"
#include "markerless/io/tracking_result.h"
#include "markerless/io/c3d.h"
#include "markerless/io/trc.h"
#include "markerless/util/error.h"

namespace markerless::fuzz {
namespace {

std::string Text(std::span<const std::uint8_t> data) {
  return std::string(reinterpret_cast<const char*>(data.data()), data.size());
}

// A folder of this process for the temporary input files (removed at exit).
class ScratchFolder {
 public:
  ScratchFolder()
      : path_(std::filesystem::temp_directory_path() /
              fmt::format("markerless_fuzz_{}", static_cast<long>(::getpid()))) {
    std::filesystem::create_directories(path_);
  }
  ~ScratchFolder() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

const std::filesystem::path& Scratch() {
  static const ScratchFolder folder;
  return folder.path();
}

// Writes `text` to the scratch file `name` and returns its path.
std::filesystem::path WriteInput(const std::string& name, std::string_view text) {
  const std::filesystem::path path = Scratch() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  return path;
}

// True when `message` ends with "' failed at <name>.cc:<line>)" (or .h) after a "(check '".
bool EndsLikeACheckFailure(std::string_view message) {
  constexpr std::string_view kFailedAt = "' failed at ";
  const std::size_t at = message.rfind(kFailedAt);
  if (at == std::string_view::npos || message.find("(check '") > at || message.back() != ')')
    return false;
  const std::string_view where =
      message.substr(at + kFailedAt.size(), message.size() - at - kFailedAt.size() - 1);
  const std::size_t colon = where.rfind(':');
  if (colon == std::string_view::npos || colon + 1 == where.size()) return false;
  const std::string_view file = where.substr(0, colon), line = where.substr(colon + 1);
  const auto is_name = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; };
  const bool source = (file.ends_with(".cc") || file.ends_with(".h")) &&
                      std::all_of(file.begin(), file.begin() + file.rfind('.'), is_name);
  return source && std::all_of(line.begin(), line.end(),
                               [](char c) { return c >= '0' && c <= '9'; });
}

// Runs `parse`; a markerless::Error is the parser rejecting the input, which is fine, unless its
// message carries a MARKERLESS_CHECK's internal text ("(check '...' failed at file:line)"): a
// check meant for programming errors that a file can reach, so a person would read internal
// text. That aborts, and the fuzzer reports it like a crash.
template <typename Parse>
void Guarded(Parse&& parse) {
  try {
    parse();
  } catch (const Error& error) {
    // ThrowCheckFailure (util/error.cc) ends the message with "(check '<condition>' failed at
    // <file>.cc:<line>)"; the parsers' own messages may quote input that holds such words, so
    // only that exact ending counts.
    if (EndsLikeACheckFailure(error.what())) {
      std::fprintf(stderr, "fuzz: a check meant for programming errors reached a user: %s\n",
                   error.what());
      std::abort();
    }
  }
}

// The ASF of the built-in humanoid, read back from the file the tool writes for it: the skeleton
// the AMC target reads motions for (its seeds were written the same way).
const AsfData& HumanoidAsf() {
  static const AsfData asf = [] {
    const Skeleton skeleton = MakeSampleHumanoid();
    WalkMotionOptions walk;
    walk.duration_s = 2.0 / walk.frame_rate_hz;
    const std::filesystem::path asf_path = Scratch() / "humanoid.asf";
    WriteMotionFiles({asf_path, Scratch() / "humanoid.amc"}, skeleton,
                     MakeWalkMotion(skeleton, walk));
    return ReadAsf(asf_path);
  }();
  return asf;
}

const DofLayout& HumanoidLayout() {
  static const DofLayout layout = MakeTrackingLayout(MakeSampleHumanoid());
  return layout;
}

// EasyMocap calibrations are a folder with intri.yml and extri.yml: the input holds both, split
// at the first line "%%extri" (all of it is intri.yml when there is none).
void EasyMocap(std::span<const std::uint8_t> data) {
  const std::string text = Text(data);
  constexpr std::string_view kSplit = "\n%%extri\n";
  const std::size_t split = text.find(kSplit);
  const std::filesystem::path folder = Scratch() / "easymocap";
  std::filesystem::create_directories(folder);
  WriteInput("easymocap/intri.yml", text.substr(0, split));
  WriteInput("easymocap/extri.yml",
             split == std::string::npos ? std::string() : text.substr(split + kSplit.size()));
  Guarded([&] { ReadCalibration(folder, CalibrationFormat::kEasyMocap); });
}

}  // namespace

const std::vector<FuzzTarget>& FuzzTargets() {
  static const std::vector<FuzzTarget> kTargets = {
      {"asf", "ASF skeleton (ParseAsf)",
       [](std::span<const std::uint8_t> data) {
         Guarded([&] { ParseAsf(Text(data), "fuzz.asf"); });
       }},
      {"amc", "AMC motion for the built-in humanoid's ASF (ParseAmc)",
       [](std::span<const std::uint8_t> data) {
         const AsfData& asf = HumanoidAsf();
         Guarded([&] { ParseAmc(Text(data), "fuzz.amc", asf); });
       }},
      {"bvh", "BVH skeleton and motion (ParseBvh)",
       [](std::span<const std::uint8_t> data) {
         Guarded([&] { ParseBvh(Text(data), "fuzz.bvh"); });
       }},
      {"calibration_yaml", "OpenCV YAML calibration (ReadCalibration, .yml)",
       [](std::span<const std::uint8_t> data) {
         const auto path = WriteInput("calibration.yml", Text(data));
         Guarded([&] { ReadCalibration(path, CalibrationFormat::kOpenCv); });
       }},
      {"calibration_json", "OpenCV JSON calibration (ReadCalibration, .json)",
       [](std::span<const std::uint8_t> data) {
         const auto path = WriteInput("calibration.json", Text(data));
         Guarded([&] { ReadCalibration(path, CalibrationFormat::kOpenCv); });
       }},
      {"calibration_toml", "Pose2Sim / anipose TOML calibration (toml++ and ReadCalibration)",
       [](std::span<const std::uint8_t> data) {
         const auto path = WriteInput("calibration.toml", Text(data));
         Guarded([&] { ReadCalibration(path, CalibrationFormat::kToml); });
       }},
      {"calibration_qualisys", "Qualisys .qca.txt calibration (ReadCalibration)",
       [](std::span<const std::uint8_t> data) {
         const auto path = WriteInput("calibration.qca.txt", Text(data));
         Guarded([&] { ReadCalibration(path, CalibrationFormat::kQualisys); });
       }},
      {"calibration_easymocap", "EasyMocap intri.yml + extri.yml (split at a line %%extri)",
       EasyMocap},
      {"capture_manifest", "capture.json (ReadCaptureManifest)",
       [](std::span<const std::uint8_t> data) {
         const auto path = WriteInput("capture.json", Text(data));
         Guarded([&] { ReadCaptureManifest(path); });
       }},
      {"joints_json", "joints JSON: ground truth and results' joints.json (ReadGroundTruthJoints)",
       [](std::span<const std::uint8_t> data) {
         const auto path = WriteInput("joints.json", Text(data));
         Guarded([&] { ReadGroundTruthJoints(path); });
       }},
      {"joints_csv", "joints CSV (ReadGroundTruthJoints)",
       [](std::span<const std::uint8_t> data) {
         const auto path = WriteInput("joints.csv", Text(data));
         Guarded([&] { ReadGroundTruthJoints(path); });
       }},
      {"joint_map", "joint map files of rigged characters, then applied to the humanoid (ParseJointMap, RenameJointsToCanonical)",
       [](std::span<const std::uint8_t> data) {
         Guarded([&] {
           const JointNameMap map = ParseJointMap(Text(data), "fuzz_map.json");
           RenameJointsToCanonical(MakeSampleHumanoid(), map, "fuzz_map.json");
         });
       }},
      {"trc", "TRC marker trajectories (ParseTrc)",
       [](std::span<const std::uint8_t> data) {
         Guarded([&] { ParseTrc(Text(data), "fuzz.trc"); });
       }},
      {"c3d", "C3D 3D-point files, any processor layout (ParseC3d)",
       [](std::span<const std::uint8_t> data) {
         Guarded([&] { ParseC3d(Text(data), "fuzz.c3d"); });
       }},
      {"state_csv", "pose files and results' state.csv, built-in humanoid layout (ReadStateCsv)",
       [](std::span<const std::uint8_t> data) {
         const DofLayout& layout = HumanoidLayout();
         const auto path = WriteInput("state.csv", Text(data));
         std::vector<int> frames;
         std::vector<Eigen::VectorXd> states;
         Guarded([&] { ReadStateCsv(path, layout, &frames, &states); });
       }},
      {"result_info", "a result's result.json (ReadTrackingResultInfo)",
       [](std::span<const std::uint8_t> data) {
         const std::filesystem::path folder = Scratch() / "result";
         std::filesystem::create_directories(folder);
         WriteInput("result/result.json", Text(data));
         Guarded([&] { ReadTrackingResultInfo(folder); });
       }},
      {"tracking_log", "a result's log.csv (ReadTrackingLog)",
       [](std::span<const std::uint8_t> data) {
         const auto path = WriteInput("log.csv", Text(data));
         Guarded([&] { ReadTrackingLog(path); });
       }},
      {"body_glb", "body files, binary glTF (LoadBody, .glb)",
       [](std::span<const std::uint8_t> data) {
         const auto path = WriteInput("body.glb", Text(data));
         Guarded([&] { LoadBody(path); });
       }},
      {"body_gltf", "body files, text glTF with embedded buffers (LoadBody, .gltf)",
       [](std::span<const std::uint8_t> data) {
         const auto path = WriteInput("body.gltf", Text(data));
         Guarded([&] { LoadBody(path); });
       }},
      {"makehuman_obj", "MakeHuman OBJ meshes (ReadObj, ReadMakeHumanBaseMesh)",
       [](std::span<const std::uint8_t> data) {
         const auto path = WriteInput("base.obj", Text(data));
         Guarded([&] { ReadObj(path); });
       }},
      {"makehuman_mhskel", "MakeHuman rigs .mhskel (ReadMakeHumanRig)",
       [](std::span<const std::uint8_t> data) {
         const auto path = WriteInput("rig.mhskel", Text(data));
         Guarded([&] { ReadMakeHumanRig(path); });
       }},
      {"makehuman_mhw", "MakeHuman skin weights .mhw (ReadMakeHumanWeights)",
       [](std::span<const std::uint8_t> data) {
         const auto path = WriteInput("weights.mhw", Text(data));
         Guarded([&] { ReadMakeHumanWeights(path); });
       }},
      {"makehuman_proxy", "MakeHuman proxies .proxy (ReadMakeHumanProxy)",
       [](std::span<const std::uint8_t> data) {
         const auto path = WriteInput("body.proxy", Text(data));
         Guarded([&] { ReadMakeHumanProxy(path); });
       }},
      {"mesh_import", "our wrapper of Assimp's import, OBJ input (ImportMesh)",
       [](std::span<const std::uint8_t> data) {
         const auto path = WriteInput("mesh.obj", Text(data));
         Guarded([&] { ImportMesh(path); });
       }},
  };
  return kTargets;
}

const FuzzTarget* FindFuzzTarget(std::string_view name) {
  for (const FuzzTarget& target : FuzzTargets())
    if (target.name == name) return &target;
  return nullptr;
}

}  // namespace markerless::fuzz
