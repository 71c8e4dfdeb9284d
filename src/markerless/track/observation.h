// Per-frame, per-view observations for the tracker's energy (energy.h), prepared once per frame
// (not per particle): the observed silhouette downsampled to the tracking resolution, its area,
// and the distance transform of its outer contour.
//
// Tracking resolution: a camera of W x H pixels is tracked at factor f =
// TrackingDownsampleFactor(camera, tracking_size), i.e. on the grid of DownsampleMask(mask, f):
// coarse pixel (X, Y) covers the fine pixels [f X, f X + f) x [f Y, f Y + f). With the pixel-centre
// convention (camera.h) the coarse pixel centre X sits at fine coordinate f X + (f - 1) / 2, so
//   u_coarse = (u_fine + 0.5) / f - 0.5,
// which TrackingCamera applies to the principal point (and 1/f to the focal lengths).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "markerless/camera/camera.h"
#include "markerless/image/bit_mask.h"
#include "markerless/image/image.h"
#include "markerless/track/distance_transform.h"

namespace markerless {

struct ObservationOptions {
  int tracking_size = 160;           // target longer side [px] at the tracking resolution (>= 1)
  double contour_truncation = 0.25;  // tau = this * sqrt(observed area) [px at tracking res], >= 2 px
  bool Check(std::string* why = nullptr) const;
};

// Integer box-downsample factor for a camera: max(1, round(max(width, height) / tracking_size)).
// InvalidInputError for tracking_size < 1.
int TrackingDownsampleFactor(const Camera& camera, int tracking_size);

// The camera whose pixel grid is DownsampleMask(full mask, factor): size ceil(w/f) x ceil(h/f),
// fx' = fx / f, fy' = fy / f, cx' = (cx + 0.5) / f - 0.5 (same for cy), distortion unchanged.
// InvalidInputError for factor < 1.
Camera TrackingCamera(const Camera& camera, int factor);

struct ViewObservation {
  std::string camera_name;
  Camera camera;                     // at the tracking resolution
  int factor = 1;                    // downsample factor from the full camera
  BitMask mask;                      // observed silhouette at the tracking resolution
  std::int64_t area = 0;             // set pixels of mask
  std::vector<float> edge_distance;  // per pixel [px] distance to the nearest observed outer-contour pixel
  float truncation_px = 0;           // tau [px at the tracking resolution]
  bool usable = false;               // false when the observed mask is empty (view skipped in E)

  // Preparation buffers (reused between frames).
  BitMask full_mask;                  // the full-resolution mask (GrayImage input only)
  BitMask contour;                    // outer contour of mask
  DistanceTransformScratch distance_scratch;
};

struct FrameObservations {
  std::vector<ViewObservation> views;
  int NumUsable() const;
};

// Builds/refreshes one view's observation from a full-resolution 0/255 mask (>= 128 = person) or a
// full-resolution BitMask. Reuses the storage in *view (no allocation once warm). InvalidInputError
// naming the camera when the mask size differs from the camera's, for a bad camera or bad options.
// An empty mask gives usable = false (edge_distance all +inf, truncation_px = 2).
void PrepareViewObservation(const Camera& full_camera, const GrayImage& mask,
                            const ObservationOptions& options, ViewObservation* view);
void PrepareViewObservation(const Camera& full_camera, const BitMask& mask,
                            const ObservationOptions& options, ViewObservation* view);

}  // namespace markerless
