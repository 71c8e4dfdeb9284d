// A built-in humanoid skeleton, so that tests and the demo need no external files
// (in the spirit of Pinocchio's buildModels::humanoid).
//
// Joints are named like the CMU ASF skeletons (root, lfemur, ltibia, lhumerus, ...), so every
// name mapping that works for CMU data works for it. Frame: Y up, the body faces +Z, its left side
// is +X, rest pose a T-pose, the root (pelvis) at the origin; a 1.75 m tall adult (height scales
// every offset). Every joint's children share one offset, so it is exactly representable
// in ASF. Rotation channels compose as ZYX (rotate about X first), like CMU's "rx ry rz".
#pragma once

#include "markerless/body/skeleton.h"

namespace markerless {

Skeleton MakeSampleHumanoid(double height_m = 1.75);

}  // namespace markerless
