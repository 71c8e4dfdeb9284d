// Shaded pictures of triangle meshes (a posed body) for people to look at: a z-buffered,
// Lambert-shaded software rasteriser, through a Camera or in fitted orthographic views, with an
// optional skeleton drawn on top. Not the tracker's hot path (that is the silhouette renderer).
//
// Conventions: vertices in the world frame [m]; triangles counter-clockwise seen from outside
// (body_model.h). The view frame is the camera frame (x right, y down, z forward, camera.h);
// pixel centres are at integer pixel coordinates and coverage follows triangle_rasterizer.h
// (pixel centre inside, top-left fill rule).
// Camera views clip every triangle against the near plane z = near_m (so nothing behind the
// camera is drawn) and a guard band around the image, then project the clipped polygon's
// vertices with the full lens model; edges are straight in the (distorted) image, which is exact
// for pinhole cameras and close for the small triangles of a body mesh. For distorted cameras
// the triangles are also clipped to the disc where the radial distortion is monotonic, so that
// the lens polynomial cannot fold far-off geometry back into the image.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "markerless/body/kinematics.h"
#include "markerless/body/skeleton.h"
#include "markerless/camera/camera.h"
#include "markerless/image/image.h"

namespace markerless {

// A line segment in the world frame [m], e.g. a bone from a joint to its child.
using WorldSegment = std::pair<Eigen::Vector3d, Eigen::Vector3d>;

struct PaintOptions {
  int width = 640;  // image size of orthographic views [pixels]; camera views use the camera's
  int height = 480;
  // Direction towards the light in the view frame (x right, y down, z forward; normalised
  // internally): from the upper left, on the viewer's side.
  Eigen::Vector3d light_direction = Eigen::Vector3d(-0.35, -0.55, -1.0);
  float ambient = 0.25f;  // shade = ambient + diffuse * max(0, n . l), times the albedo
  float diffuse = 0.75f;
  Eigen::Vector3f colour = Eigen::Vector3f(0.80f, 0.72f, 0.62f);  // albedo, RGB in [0, 1]
  // Albedo where a triangle is seen from behind (inside-out winding, or looking into a clipped
  // mesh), so that such faults stand out.
  Eigen::Vector3f back_colour = Eigen::Vector3f(0.85f, 0.25f, 0.25f);
  Eigen::Vector3f background = Eigen::Vector3f(0.12f, 0.13f, 0.16f);  // RGB in [0, 1]
  bool smooth_shading = true;  // interpolate area-weighted vertex normals; false: flat faces
  double near_m = 0.01;        // near clipping plane of camera views [m]
  double margin = 0.05;        // orthographic views: empty border, fraction of the image size
  bool draw_skeleton = true;   // draw the bones passed in (lines and joint dots, over the mesh)
  Eigen::Vector3f bone_colour = Eigen::Vector3f(0.10f, 0.80f, 1.00f);
  Eigen::Vector3f joint_colour = Eigen::Vector3f(1.00f, 0.85f, 0.20f);
  double bone_width_px = 2.0;    // line width [pixels]
  double joint_radius_px = 3.0;  // dot radius at both ends of each bone [pixels]; 0: no dots

  // False (with the reason in *problem when given) if a field is out of range or not finite.
  bool Check(std::string* problem = nullptr) const;
};

// What a camera sees of a mesh, per pixel.
struct MeshRaster {
  FloatImage depth;        // camera z [m] of the nearest surface; +infinity where empty
  Int32Image triangle;     // index of the nearest triangle; -1 where empty
  Image<float, 3> normal;  // unit normal in the view frame, turned towards the viewer; 0 if empty
  std::vector<std::uint8_t> back_facing;  // per triangle: 1 when its outside faces away
  int CountCovered() const;               // pixels with a triangle
};

// Working memory of RasterizeMesh, owned by the caller and reused from call to call (it grows,
// never shrinks). Its contents are internal; one scratch serves one call at a time (keep one
// per thread).
class MeshRasterScratch {
 public:
  struct Buffers;  // defined in mesh_painter.cc
  MeshRasterScratch();
  ~MeshRasterScratch();
  MeshRasterScratch(MeshRasterScratch&&) noexcept;
  MeshRasterScratch& operator=(MeshRasterScratch&&) noexcept;
  Buffers& buffers() { return *buffers_; }

 private:
  std::unique_ptr<Buffers> buffers_;
};

// Rasterises the mesh through the camera (z-buffer on camera depth, near-plane clipping) into
// *raster, which is resized to camera.width x camera.height and overwritten entirely (its old
// contents do not matter). After one call at a given image size and mesh size, later calls with
// the same raster and scratch allocate nothing. Per-pixel normals are computed once per covered
// pixel, from the triangle that won the z-test. Throws InvalidInputError for a bad camera,
// options, a triangle index out of range or a vertex that is not finite (*raster is then
// unspecified).
void RasterizeMesh(const Camera& camera, std::span<const Eigen::Vector3f> vertices,
                   std::span<const Eigen::Vector3i> triangles, const PaintOptions& options,
                   MeshRaster* raster, MeshRasterScratch* scratch);

// The same into a new raster (about 6 MB at 640x480, allocated per call), with a scratch kept
// per thread by mesh_painter.cc (about 36 bytes per pixel of the largest image rasterised on
// the thread): for pictures and tests, not per frame.
MeshRaster RasterizeMesh(const Camera& camera, const std::vector<Eigen::Vector3f>& vertices,
                         const std::vector<Eigen::Vector3i>& triangles,
                         const PaintOptions& options = {});

// A Lambert-shaded picture of the mesh through the camera (camera.width x camera.height), with
// the bones drawn on top when options.draw_skeleton (parts behind the near plane are cut off).
RgbImage PaintMesh(const Camera& camera, const std::vector<Eigen::Vector3f>& vertices,
                   const std::vector<Eigen::Vector3i>& triangles, const PaintOptions& options = {},
                   const std::vector<WorldSegment>& bones = {});

// An orthographic picture (options.width x options.height) of the mesh and bones, scaled
// uniformly to fill the image less the margin, for a Y-up world whose subject faces +Z:
//   "front": looking along -Z (at the subject's front), Y up; world +X is image right
//   "back":  looking along +Z, Y up; world -X is image right
//   "side":  looking along -X (at the subject's left side), Y up; world -Z is image right
//   "top":   looking down along -Y, world +X right, the subject's front (+Z) at the bottom
// Throws InvalidInputError for another view name (listing these).
RgbImage PaintMeshOrthographic(const std::vector<Eigen::Vector3f>& vertices,
                               const std::vector<Eigen::Vector3i>& triangles,
                               const std::string& view, const PaintOptions& options = {},
                               const std::vector<WorldSegment>& bones = {});

// The bones of a posed skeleton as world segments: from each joint's origin to each of its bone
// tips (children's origins and end site, Skeleton::BoneTips); zero-length bones are left out.
std::vector<WorldSegment> SkeletonBones(const Skeleton& skeleton,
                                        const JointTransforms& world_from_joint);

}  // namespace markerless
