// The tracker's silhouette renderer into bit-packed masks (BitMask, image/bit_mask.h).
//
// Pixel convention (camera.h): pixel (x, y) is column x, row y; its centre is at pixel
// coordinates (x, y).
//
// Coverage (SilhouetteRenderer): pixel (x, y) is set when its centre lies inside a projected
// triangle, top-left fill rule for centres exactly on an edge (triangle_rasterizer.h), either
// winding. Triangles are clipped in the camera frame exactly as render/mesh_painter.h does
// (near plane z = near_m, a guard band one image size beyond each border, and for distorted
// lenses the 16-gon inside the disc where the radial distortion is monotonic); the clipped
// polygon's vertices are projected with the full lens model and its edges are straight in the
// image. Vertices are projected in single precision and snapped to 1/16384 pixel (edge functions
// in 64-bit integers), so the mask equals the exact point-in-polygon test on the projected
// polygons except for pixel centres within 3.1e-5 px of an edge.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "markerless/camera/camera.h"
#include "markerless/image/bit_mask.h"
#include "markerless/image/image.h"

namespace markerless {

// True when every directed edge (a, b) of the triangles occurs exactly once and its reverse
// (b, a) exactly once: a closed, consistently oriented mesh (the condition for
// SilhouetteRenderOptions::closed_mesh). Allocates; call once per mesh.
bool IsClosedOrientedMesh(std::span<const Eigen::Vector3i> triangles);

struct SilhouetteRenderOptions {
  double near_m = 0.01;  // near clipping plane [m]
  // True: the mesh is closed and consistently oriented (IsClosedOrientedMesh), so triangles facing
  // away from the camera may be culled without changing the mask. The renderer culls only when no
  // vertex needs clipping (all in front of the near plane, inside the guard band and the
  // distortion disc); then every image point covered by a triangle is covered by one of each
  // orientation (the projected closed surface has degree 0), so the mask is exactly the same.
  bool closed_mesh = false;
  bool Check(std::string* problem = nullptr) const;  // near_m finite and > 0
};

// Renders the union of the triangles through the camera into a bit mask (see the file comment
// for the coverage rule). Vertices are projected once per call into scratch buffers; triangles
// wholly inside the clip volume are rasterised from them in two passes (a branch-free selection
// of the triangles with a pixel centre in their box and, when culling, facing the camera; then
// those, as 4 x 4 pixel blocks or scanline spans of 64-bit words), the others are clipped first.
// On x86-64 the projection and both passes use AVX2 when the CPU has it (picked at run time,
// bit-identical to the SSE2 baseline; -DMARKERLESS_SILHOUETTE_NO_AVX2 disables it). Holds scratch buffers: no allocation after warm-up (the first
// call at the largest mesh and image size). Not thread-safe; one per thread.
// Cameras are limited to 16384 x 16384 pixels (fixed-point range).
class SilhouetteRenderer {
 public:
  explicit SilhouetteRenderer(SilhouetteRenderOptions options = {});

  const SilhouetteRenderOptions& options() const { return options_; }

  // mask is resized to the camera size. InvalidInputError for a bad camera (Camera::Validate),
  // a triangle index outside the vertices or a vertex that is not finite.
  void Render(const Camera& camera, std::span<const Eigen::Vector3f> world_vertices,
              std::span<const Eigen::Vector3i> triangles, BitMask* mask);

  // Several triangle sets over one vertex array, each into its own mask, with one projection:
  // (*masks[k]) gets exactly what Render(camera, world_vertices, triangle_sets[k], ...) gives,
  // the culling decided over all of world_vertices as Render does, so that the union of the
  // masks is the mask of the union of the sets (the tracker keeps a body's parts apart:
  // track/incremental_energy.h). Returns true when no vertex needed clipping (then, with
  // closed_mesh, back faces were culled). Same errors as Render; InvalidInputError when the
  // counts of sets and masks differ.
  bool RenderEach(const Camera& camera, std::span<const Eigen::Vector3f> world_vertices,
                  std::span<const std::span<const Eigen::Vector3i>> triangle_sets,
                  std::span<BitMask* const> masks);

  // For tests and debugging (allocates): the projected, clipped polygon of every triangle that
  // Render rasterises, in pixel coordinates before the fixed-point snap (triangle t -> (*polygons)[t],
  // empty when it is culled, degenerate or clipped away). Render covers the fan
  // (p0, p_i, p_i+1) of each polygon. Back faces are never culled here.
  void ProjectedPolygons(const Camera& camera, std::span<const Eigen::Vector3f> world_vertices,
                         std::span<const Eigen::Vector3i> triangles,
                         std::vector<std::vector<Eigen::Vector2d>>* polygons);

 private:
  // A vertex of a polygon being clipped.
  struct ClipVertex {
    Eigen::Vector3d position;  // camera frame [m]
    int vertex = -1;           // mesh vertex index, or -1 for a point made by clipping
  };

  void SetUpCamera(const Camera& camera);
  // Projects every vertex (float; SSE2 four at a time on x86-64) into pixel_ / fixed_ /
  // clip_code_ / box_; returns the OR of the codes.
  std::uint32_t ProjectVertices(const Camera& camera,
                                std::span<const Eigen::Vector3f> world_vertices);
  // Rasterises triangles of the vertices ProjectVertices projected (any_code: its result) into
  // mask (already sized and cleared, or holding earlier triangles of the same call).
  void RasterizeProjected(const Camera& camera, std::span<const Eigen::Vector3f> world_vertices,
                          std::span<const Eigen::Vector3i> triangles, std::uint32_t any_code,
                          bool cull, BitMask* mask);
  // Clips a triangle that is not wholly inside the clip volume; its projected polygon goes to
  // polygon_pixels_ / polygon_fixed_. Returns the number of polygon vertices (0: nothing left).
  int ClipTriangle(const Camera& camera, std::span<const Eigen::Vector3f> world_vertices,
                   const Eigen::Vector3i& triangle);

  SilhouetteRenderOptions options_;

  // Camera-dependent setup, cached between calls with the same lens.
  std::array<double, 5> cached_distortion_{};
  bool has_cached_radius_ = false;
  double monotonic_radius_ = 0.0;  // normalised radius of the monotonic disc (inf: none)
  std::vector<Eigen::Vector4d> clip_planes_;  // n . p + d >= 0, mesh_painter's planes in order
  double disc_inner_radius2_ = 0.0;           // squared inradius of the disc 16-gon (inf: none)

  // Per-vertex scratch.
  std::vector<std::int32_t> fixed_;        // 2 per vertex: x, y [1/16384 px]; kOutside when clipped
  std::vector<std::uint32_t> clip_code_;   // kClip* bits per vertex
  std::vector<float> pixel_;               // 2 per vertex: projected (u, v) [px] (float)
  std::vector<std::uint64_t> box_;         // per vertex: pixel-centre box, 4 x int16 (see .cc)
  std::vector<std::int32_t> clip_triangles_;  // triangles with a vertex outside the clip volume
  std::vector<std::int32_t> kept_;            // triangles to rasterise from the projection
  // Per-triangle clipping scratch.
  std::vector<ClipVertex> polygon_, clipped_;
  std::vector<Eigen::Vector2d> polygon_pixels_;
  std::vector<std::int64_t> polygon_fixed_;  // 2 per polygon vertex [1/16384 px]
  std::vector<int> polygon_source_;          // mesh vertex of each polygon vertex, -1: new
  std::vector<Eigen::Vector2d> clipped_pixels_;  // image-plane clipping (far projections)
  std::vector<int> clipped_sources_;
};

namespace silhouette_internal {
// Test hook: false makes SilhouetteRenderer take the SSE2 / scalar paths even where the CPU has
// AVX2 (so tests can compare both); true (the default) restores run-time dispatch. Not while
// another thread renders.
void AllowAvx2ForTesting(bool allowed);
}  // namespace silhouette_internal

}  // namespace markerless
