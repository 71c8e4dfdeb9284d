// Exact Euclidean distance transform of a bit mask (Felzenszwalb & Huttenlocher, "Distance
// Transforms of Sampled Functions", 2012): the squared distance is separable, so a 1D lower
// envelope of parabolas is computed along every column and then along every row. O(w h), no
// OpenCV.
//
// Pixel convention (camera.h): pixel (x, y) has its centre at (x, y); distances are between pixel
// centres, in pixels.
#pragma once

#include <vector>

#include "markerless/image/bit_mask.h"

namespace markerless {

// Reusable buffers of DistanceToSetPixels (one per thread; no allocation once warm).
struct DistanceTransformScratch {
  std::vector<float> column;      // squared column distances after the column pass, w*h
  std::vector<int> hull_index;    // parabola apexes v of the lower envelope
  std::vector<float> hull_start;  // z: where each parabola starts to be the minimum
};

// distance->size() == w*h afterwards, row-major: distance [px] from each pixel centre to the
// nearest set pixel centre of `sites` (0 on set pixels); +inf
// (std::numeric_limits<float>::infinity()) everywhere when sites has no set pixel. With
// scratch == nullptr temporary buffers are allocated.
void DistanceToSetPixels(const BitMask& sites, std::vector<float>* distance,
                         DistanceTransformScratch* scratch = nullptr);

// The same, squared distances [px^2] (exact integers as floats up to 2^24).
void SquaredDistanceToSetPixels(const BitMask& sites, std::vector<float>* squared_distance,
                                DistanceTransformScratch* scratch = nullptr);

}  // namespace markerless
