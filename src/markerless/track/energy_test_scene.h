// A test scene shared by the energy tests (energy_test.cc, incremental_energy_test.cc): the
// sample humanoid with the cylinder body or a coarse procedural skin (5 cm voxels), posed
// (pelvis at 0.95 m, heading 0.4 rad, left arm raised, right leg bent) and rendered through a
// 4-camera 640x480 ring; the observations are prepared at the tracking resolution (160 x 120).
#pragma once

#include <Eigen/Core>

#include <memory>

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/skinning.h"
#include "markerless/camera/rig.h"
#include "markerless/render/silhouette.h"
#include "markerless/track/observation.h"

namespace markerless::testing {

struct EnergyTestScene {
  Skeleton skeleton = MakeSampleHumanoid();
  std::unique_ptr<SkinningModel> model;
  Rig rig = MakePresetRig("ring:4", 640, 480);  // tracked at 160 x 120 (factor 4)
  Eigen::VectorXd truth;
  FrameObservations observations;

  explicit EnergyTestScene(bool cylinders) {
    if (cylinders) {
      model = std::make_unique<SkinningModel>(MakeCylinderBody(skeleton));
    } else {
      ProceduralBodyOptions options;
      options.voxel_size_m = 0.05;
      model = std::make_unique<SkinningModel>(MakeProceduralBody(skeleton, options));
    }
    truth = skeleton.RestFrame();
    truth[1] = 0.95;  // pelvis height [m]: feet on the floor
    truth[4] = 0.4;   // heading
    SetChannel("lhumerus", DofType::kRz, -0.9);
    SetChannel("rfemur", DofType::kRx, -0.5);
    SetChannel("rtibia", DofType::kRx, 0.7);
    // Observations rendered at full resolution, then prepared (downsampled) as real masks are.
    SkinningScratch skin(*model);
    PoseSkin(*model, truth, &skin);
    SilhouetteRenderer renderer;
    observations.views.resize(rig.cameras.size());
    for (std::size_t v = 0; v < rig.cameras.size(); ++v) {
      BitMask full;
      renderer.Render(rig.cameras[v], skin.vertices, model->triangles(), &full);
      PrepareViewObservation(rig.cameras[v], full, {}, &observations.views[v]);
    }
  }
  void SetChannel(const char* joint, DofType type, double value) {
    truth[*skeleton.FindChannel(skeleton.JointIndex(joint), type)] = value;
  }
};

}  // namespace markerless::testing
