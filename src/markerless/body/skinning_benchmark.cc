// Forward kinematics + linear blend skinning per pose, one thread.
// Targets: <= 10 us for a ~741-vertex mesh, <= 150 us for a ~13k-vertex mesh.
// Built-in bodies always; the MakeHuman bodies (741-vertex proxy, 13380-vertex base mesh) when the
// shared data folder is there ($MARKERLESS_DATA, else the build's default).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/skinning.h"
#include "markerless/io/makehuman.h"
#include "markerless/util/benchmark_main.h"
#include "markerless/util/data_path.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

// 64 random poses inside the limits (unbounded channels within +-0.5), cycled through.
std::vector<Eigen::VectorXd> RandomFrames(const Skeleton& skeleton) {
  RandomStream random(1);
  std::vector<Eigen::VectorXd> frames;
  for (int i = 0; i < 64; ++i) frames.push_back(RandomFrameWithinLimits(skeleton, &random, 0.5));
  return frames;
}

enum class Stage { kPoseSkin, kFkOnly, kLbsOnly, kPoseSkinAndNormals };

void RunSkinning(benchmark::State& state, std::shared_ptr<const BodyModel> body, Stage stage) {
  const SkinningModel model(*body);
  SkinningScratch scratch(model);
  const std::vector<Eigen::VectorXd> frames = RandomFrames(body->skeleton);
  PoseSkin(model, frames[0], &scratch);
  std::size_t i = 0;
  for (auto _ : state) {
    const Eigen::VectorXd& frame = frames[i++ % frames.size()];
    switch (stage) {
      case Stage::kPoseSkin: PoseSkin(model, frame, &scratch); break;
      case Stage::kFkOnly:
        ComputeJointTransforms(model.skeleton(), frame, &scratch.world_from_joint);
        break;
      case Stage::kLbsOnly: SkinFromJointTransforms(model, scratch.world_from_joint, &scratch); break;
      case Stage::kPoseSkinAndNormals:
        PoseSkin(model, frame, &scratch);
        ComputeSkinNormals(model, &scratch);
        break;
    }
    benchmark::DoNotOptimize(scratch.vertices.data());
    benchmark::ClobberMemory();
  }
  int influences = 0;
  for (const SkinningGroup& group : model.groups())
    influences += group.num_influences * group.NumVertices();
  state.counters["vertices"] = model.NumVertices();
  state.counters["joints"] = model.NumJoints();
  state.counters["influences_per_vertex"] =
      static_cast<double>(influences) / std::max(model.NumVertices(), 1);
}

void Register(const std::string& name, std::shared_ptr<const BodyModel> body) {
  const std::pair<const char*, Stage> stages[] = {{"PoseSkin", Stage::kPoseSkin},
                                                  {"FkOnly", Stage::kFkOnly},
                                                  {"LbsOnly", Stage::kLbsOnly},
                                                  {"PoseSkinAndNormals", Stage::kPoseSkinAndNormals}};
  for (const auto& [stage_name, stage] : stages)
    benchmark::RegisterBenchmark((std::string(stage_name) + "/" + name).c_str(), RunSkinning, body,
                                 stage)
        ->Unit(benchmark::kMicrosecond);
}

void RegisterAll() {
  const Skeleton skeleton = MakeSampleHumanoid();
  Register("Cylinder12Sides", std::make_shared<BodyModel>(MakeCylinderBody(skeleton)));
  ProceduralBodyOptions coarse;
  coarse.voxel_size_m = 0.057;  // ~741 vertices
  Register("ProceduralCoarse", std::make_shared<BodyModel>(MakeProceduralBody(skeleton, coarse)));
  ProceduralBodyOptions fine;
  fine.voxel_size_m = 0.0135;  // ~13k vertices
  Register("ProceduralFine", std::make_shared<BodyModel>(MakeProceduralBody(skeleton, fine)));

  const std::optional<std::filesystem::path> data = SharedDataDir();
  if (!data) {
    std::fprintf(stderr, "*** shared data folder '%s' missing: MakeHuman cases skipped ***\n",
                 SharedDataDirSetting().string().c_str());
    return;
  }
  for (const char* proxy : {"proxy741", ""}) {
    for (int max_influences : {4, 0}) {
      MakeHumanBodyOptions options;
      options.data_dir = *data / "makehuman";
      options.rig = "cmu_mb";
      options.proxy = proxy;
      options.max_influences = max_influences;
      const std::string name = std::string("MakeHuman_") + (*proxy ? proxy : "base13380") +
                               (max_influences ? "_max4" : "_all");
      Register(name, std::make_shared<BodyModel>(LoadMakeHumanBody(options)));
    }
  }
}

}  // namespace
}  // namespace markerless

int main(int argc, char** argv) {
  return markerless::testing::RunBenchmarks(argc, argv, markerless::RegisterAll);
}
