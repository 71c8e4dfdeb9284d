// A built-in walking motion for skeletons with CMU-style joints (MakeSampleHumanoid), so the demo and
// tests need no motion-capture files.
//
// A periodic gait: hips flex/extend, knees flex in swing, arms hang and swing in opposition to the
// legs, the pelvis bobs and the torso counter-rotates. The path is a straight line or a circle
// around the origin (keeps the actor inside a capture volume). Frame: Y up (the humanoid's).
#pragma once

#include "markerless/body/skeleton.h"

namespace markerless {

struct WalkMotionOptions {
  double duration_s = 2.0;       // length of the motion
  double frame_rate_hz = 60.0;   // frames per second
  double cycle_s = 1.1;          // duration of one gait cycle (two steps)
  double speed_mps = 1.0;        // walking speed along the path
  double path_radius_m = 0.0;    // 0: straight along +Z from start; > 0: a circle about the origin
  double hip_swing_deg = 22.0;   // peak hip flexion/extension
  double knee_swing_deg = 55.0;  // peak knee flexion in swing
  double arm_swing_deg = 18.0;   // peak shoulder swing
  double start_phase = 0.0;      // gait phase at t = 0, in cycles
  bool Check() const;            // true when every field is finite and in range
};

// The motion for `skeleton`, which must have the CMU ASF joint names of MakeSampleHumanoid
// (root, lfemur, ltibia, lhumerus, lradius, ...) with its channels; throws InvalidInputError
// naming a missing joint or a bad option.
Motion MakeWalkMotion(const Skeleton& skeleton, const WalkMotionOptions& options = {});

}  // namespace markerless
