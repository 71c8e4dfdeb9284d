#include "markerless/track/observation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "markerless/util/error.h"

namespace markerless {

bool ObservationOptions::Check(std::string* why) const {
  auto fail = [why](std::string message) {
    if (why) *why = std::move(message);
    return false;
  };
  if (tracking_size < 1) return fail(fmt::format("tracking_size {} must be >= 1", tracking_size));
  if (!std::isfinite(contour_truncation) || contour_truncation <= 0)
    return fail(fmt::format("contour_truncation {} must be finite and > 0", contour_truncation));
  return true;
}

int TrackingDownsampleFactor(const Camera& camera, int tracking_size) {
  MARKERLESS_CHECK(tracking_size >= 1, "camera '{}': tracking size {} must be >= 1", camera.name,
                   tracking_size);
  const int longer = std::max(camera.width, camera.height);
  const long factor = std::lround(static_cast<double>(longer) / tracking_size);
  return static_cast<int>(std::max(1L, factor));
}

namespace {

// *coarse = TrackingCamera(camera, factor), assigned field by field (reuses the name's storage).
void SetTrackingCamera(const Camera& camera, int factor, Camera* coarse) {
  MARKERLESS_CHECK(factor >= 1, "camera '{}': downsample factor {} must be >= 1", camera.name,
                   factor);
  coarse->name = camera.name;
  coarse->width = (camera.width + factor - 1) / factor;
  coarse->height = (camera.height + factor - 1) / factor;
  // Coarse pixel X covers fine pixels [f X, f X + f): its centre is fine u = f X + (f - 1) / 2,
  // so u_coarse = (u_fine + 0.5) / f - 0.5.
  coarse->fx = camera.fx / factor;
  coarse->fy = camera.fy / factor;
  coarse->cx = (camera.cx + 0.5) / factor - 0.5;
  coarse->cy = (camera.cy + 0.5) / factor - 0.5;
  coarse->distortion = camera.distortion;
  coarse->cam_from_world = camera.cam_from_world;
}

}  // namespace

Camera TrackingCamera(const Camera& camera, int factor) {
  Camera coarse;
  SetTrackingCamera(camera, factor, &coarse);
  return coarse;
}

int FrameObservations::NumUsable() const {
  int usable = 0;
  for (const ViewObservation& view : views) usable += view.usable ? 1 : 0;
  return usable;
}

void PrepareViewObservation(const Camera& full_camera, const BitMask& mask,
                            const ObservationOptions& options, ViewObservation* view) {
  std::string why;
  if (!options.Check(&why))
    MARKERLESS_THROW(InvalidInputError, "camera '{}': bad observation options: {}",
                     full_camera.name, why);
  full_camera.Validate();
  if (mask.width() != full_camera.width || mask.height() != full_camera.height)
    MARKERLESS_THROW(InvalidInputError,
                     "camera '{}': mask is {}x{} but the camera is {}x{} pixels", full_camera.name,
                     mask.width(), mask.height(), full_camera.width, full_camera.height);
  if (&mask == &view->mask)
    MARKERLESS_THROW(InvalidInputError, "camera '{}': mask aliases the observation's mask",
                     full_camera.name);

  view->camera_name = full_camera.name;
  view->factor = TrackingDownsampleFactor(full_camera, options.tracking_size);
  SetTrackingCamera(full_camera, view->factor, &view->camera);

  DownsampleMask(mask, view->factor, &view->mask);
  view->area = view->mask.Count();
  view->usable = view->area > 0;
  if (!view->usable) {
    view->edge_distance.assign(static_cast<std::size_t>(view->mask.width()) * view->mask.height(),
                               std::numeric_limits<float>::infinity());
    view->contour.Resize(view->mask.width(), view->mask.height());
    view->truncation_px = 2.0f;
    return;
  }
  ExtractOuterContour(view->mask, &view->contour);
  DistanceToSetPixels(view->contour, &view->edge_distance, &view->distance_scratch);
  view->truncation_px = static_cast<float>(
      std::max(2.0, options.contour_truncation * std::sqrt(static_cast<double>(view->area))));
}

void PrepareViewObservation(const Camera& full_camera, const GrayImage& mask,
                            const ObservationOptions& options, ViewObservation* view) {
  if (!mask.IsConsistent())
    MARKERLESS_THROW(InvalidInputError, "camera '{}': mask image data does not match its size",
                     full_camera.name);
  if (mask.width != full_camera.width || mask.height != full_camera.height)
    MARKERLESS_THROW(InvalidInputError,
                     "camera '{}': mask is {}x{} but the camera is {}x{} pixels", full_camera.name,
                     mask.width, mask.height, full_camera.width, full_camera.height);
  // Threshold at 128 into the reused full-resolution bit mask.
  view->full_mask.Resize(mask.width, mask.height);
  for (int y = 0; y < mask.height; ++y) {
    const std::uint8_t* in = mask.data.data() + static_cast<std::size_t>(y) * mask.width;
    std::uint64_t* out = view->full_mask.Row(y);
    for (int x0 = 0; x0 < mask.width; x0 += 64) {
      const int n = std::min(64, mask.width - x0);
      std::uint64_t word = 0;
      for (int i = 0; i < n; ++i) word |= static_cast<std::uint64_t>(in[x0 + i] >= 128) << i;
      out[x0 >> 6] = word;
    }
  }
  PrepareViewObservation(full_camera, view->full_mask, options, view);
}

}  // namespace markerless
