// Angle units. Angles are radians everywhere in Markerless; file formats and people use degrees.
#pragma once

#include <numbers>

namespace markerless {

// One degree in radians: `30 * kDegree` is 30 degrees, `angle / kDegree` an angle in degrees.
inline constexpr double kDegree = std::numbers::pi / 180.0;

}  // namespace markerless
