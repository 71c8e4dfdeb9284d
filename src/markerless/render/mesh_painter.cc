#include "markerless/render/mesh_painter.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "markerless/render/triangle_rasterizer.h"
#include "markerless/util/error.h"

namespace markerless {

struct MeshRasterScratch::Buffers {
  struct ClipVertex {
    Eigen::Vector3d position;  // view frame
    Eigen::Vector3d normal;    // view frame, towards the viewer (not normalised)
  };
  // One triangle of the fan of a (clipped) mesh triangle that won at least one z-test.
  struct Fan {
    Eigen::Vector3d normal[3];   // at its corners, as ClipVertex::normal
    Eigen::Vector3d face_normal; // unit, towards the viewer: where the interpolation is zero
    std::int32_t triangle;       // mesh triangle index
  };
  // The nearest fragment so far of a pixel: its depth and perspective-correct barycentric
  // weights of the fan's corners (valid only where fan_of_pixel >= 0).
  struct Fragment {
    double depth;
    double weight[3];
  };

  // Per vertex.
  std::vector<Eigen::Vector3d> vertices_in_view;
  std::vector<Eigen::Vector3d> unit_normals;  // normalised area-weighted sums (0 where none)
  std::vector<Eigen::Vector2d> vertex_pixels; // projections, valid where inside_all_planes
  std::vector<std::uint8_t> inside_all_planes;
  // Clip planes of the last camera view, and the cached monotonic-distortion radius.
  std::vector<Eigen::Vector4d> clip_planes;
  std::array<double, 5> radius_distortion{};
  double radius = -1.0;  // < 0: not computed yet
  // Per pixel: index into fans of the winner, -1 where empty. Between calls it holds -1
  // everywhere when fan_of_pixel_clean (the resolve pass resets it).
  std::vector<std::int32_t> fan_of_pixel;
  bool fan_of_pixel_clean = false;
  // Not initialised (a new buffer costs no page faults beyond the pixels covered).
  std::unique_ptr<Fragment[]> fragments;
  std::size_t fragments_size = 0;
  std::vector<Fan> fans;
  // Per triangle: the clipping polygon and its projection.
  std::vector<ClipVertex> polygon, clipped;
  std::vector<Eigen::Vector2d> pixels;
};

MeshRasterScratch::MeshRasterScratch() : buffers_(std::make_unique<Buffers>()) {}
MeshRasterScratch::~MeshRasterScratch() = default;
MeshRasterScratch::MeshRasterScratch(MeshRasterScratch&&) noexcept = default;
MeshRasterScratch& MeshRasterScratch::operator=(MeshRasterScratch&&) noexcept = default;

namespace {

using ClipVertex = MeshRasterScratch::Buffers::ClipVertex;

// How view-frame points (x right, y down, z forward) reach the image.
struct View {
  bool perspective = true;
  const Camera* camera = nullptr;          // perspective views
  double scale = 1.0, u0 = 0.0, v0 = 0.0;  // orthographic: (u, v) = (u0, v0) + scale (x, y)
  int width = 0, height = 0;
  // Half-spaces n . p + d >= 0 (xyz = n, w = d) that geometry is clipped to.
  std::span<const Eigen::Vector4d> clip_planes;

  Eigen::Vector2d ToPixel(const Eigen::Vector3d& p) const {
    if (perspective) return camera->ProjectCamPoint(p);
    return {u0 + scale * p.x(), v0 + scale * p.y()};
  }
};

double PlaneDistance(const Eigen::Vector4d& plane, const Eigen::Vector3d& p) {
  return plane.head<3>().dot(p) + plane.w();
}

// Sutherland-Hodgman: the part of the convex polygon `in` inside the half-space.
void ClipPolygon(const Eigen::Vector4d& plane, const std::vector<ClipVertex>& in,
                 std::vector<ClipVertex>* out) {
  out->clear();
  const std::size_t n = in.size();
  for (std::size_t i = 0; i < n; ++i) {
    const ClipVertex& current = in[i];
    const ClipVertex& next = in[(i + 1) % n];
    const double d_current = PlaneDistance(plane, current.position);
    const double d_next = PlaneDistance(plane, next.position);
    if (d_current >= 0.0) out->push_back(current);
    if ((d_current >= 0.0) != (d_next >= 0.0)) {
      const double t = d_current / (d_current - d_next);  // where the edge meets the plane
      out->push_back({current.position + t * (next.position - current.position),
                      current.normal + t * (next.normal - current.normal)});
    }
  }
}

// Clips the segment [a, b] to every plane; false when nothing is left.
bool ClipSegment(std::span<const Eigen::Vector4d> planes, Eigen::Vector3d* a,
                 Eigen::Vector3d* b) {
  for (const Eigen::Vector4d& plane : planes) {
    const double da = PlaneDistance(plane, *a), db = PlaneDistance(plane, *b);
    if (da < 0.0 && db < 0.0) return false;
    if (da < 0.0) *a = *a + (da / (da - db)) * (*b - *a);
    if (db < 0.0) *b = *b + (db / (db - da)) * (*a - *b);
  }
  return true;
}

// Smallest normalised radius where r (1 + k1 r^2 + k2 r^4 + k3 r^6) stops increasing, i.e.
// 1 + 3 k1 r^2 + 5 k2 r^4 + 7 k3 r^6 <= 0; infinity if it increases up to r = 5 (79 degrees).
double MonotonicDistortionRadius(const Camera& camera) {
  const auto& d = camera.distortion;
  for (double r = 0.0; r <= 5.0; r += 1e-3) {
    const double r2 = r * r;
    if (1.0 + r2 * (3.0 * d[0] + r2 * (5.0 * d[1] + r2 * 7.0 * d[4])) <= 0.0) return r;
  }
  return std::numeric_limits<double>::infinity();
}

// The view of a camera, its clip planes in *planes (cleared first). *radius caches
// MonotonicDistortionRadius for the distortion *radius_distortion (radius < 0: none yet).
View MakeCameraView(const Camera& camera, double near_m, std::vector<Eigen::Vector4d>* planes,
                    std::array<double, 5>* radius_distortion, double* radius_cache) {
  View view;
  view.perspective = true;
  view.camera = &camera;
  view.width = camera.width;
  view.height = camera.height;
  planes->clear();
  planes->emplace_back(0.0, 0.0, 1.0, -near_m);  // z >= near
  // Guard band: normalised x / z in [x_min, x_max] (one image size beyond each border), which
  // keeps projected coordinates small for the fixed-point rasteriser.
  const double guard = std::max(camera.width, camera.height);
  const double x_min = (-0.5 - guard - camera.cx) / camera.fx;
  const double x_max = (camera.width - 0.5 + guard - camera.cx) / camera.fx;
  const double y_min = (-0.5 - guard - camera.cy) / camera.fy;
  const double y_max = (camera.height - 0.5 + guard - camera.cy) / camera.fy;
  planes->emplace_back(1.0, 0.0, -x_min, 0.0);  // x - x_min z >= 0
  planes->emplace_back(-1.0, 0.0, x_max, 0.0);  // x_max z - x >= 0
  planes->emplace_back(0.0, 1.0, -y_min, 0.0);
  planes->emplace_back(0.0, -1.0, y_max, 0.0);
  if (camera.HasDistortion()) {
    // A 16-gon inside the disc where the distortion is monotonic:
    // cos(a) x + sin(a) y <= r z, with r such that the polygon's corners stay inside the disc.
    if (*radius_cache < 0.0 || *radius_distortion != camera.distortion) {
      *radius_cache = MonotonicDistortionRadius(camera);
      *radius_distortion = camera.distortion;
    }
    const double radius = *radius_cache;
    if (std::isfinite(radius)) {
      constexpr int kSides = 16;
      const double r = 0.98 * radius * std::cos(std::numbers::pi / kSides);
      for (int k = 0; k < kSides; ++k) {
        const double angle = 2.0 * std::numbers::pi * k / kSides;
        planes->emplace_back(-std::cos(angle), -std::sin(angle), r, 0.0);
      }
    }
  }
  view.clip_planes = *planes;
  return view;
}

// As above with its own storage for the planes and no cache.
View MakeCameraView(const Camera& camera, double near_m, std::vector<Eigen::Vector4d>* planes) {
  std::array<double, 5> radius_distortion{};
  double radius = -1.0;
  return MakeCameraView(camera, near_m, planes, &radius_distortion, &radius);
}

void CheckMesh(std::span<const Eigen::Vector3f> vertices,
               std::span<const Eigen::Vector3i> triangles) {
  for (std::size_t v = 0; v < vertices.size(); ++v) {
    if (!vertices[v].allFinite()) {
      MARKERLESS_THROW(InvalidInputError, "mesh vertex {} ({}, {}, {}) is not finite", v,
                       vertices[v].x(), vertices[v].y(), vertices[v].z());
    }
  }
  const int n = static_cast<int>(vertices.size());
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const Eigen::Vector3i& tri = triangles[t];
    if (tri.minCoeff() < 0 || tri.maxCoeff() >= n) {
      MARKERLESS_THROW(InvalidInputError,
                       "mesh triangle {} ({}, {}, {}) indexes outside the {} vertices", t, tri[0],
                       tri[1], tri[2], n);
    }
  }
}

void CheckOptions(const PaintOptions& options) {
  std::string problem;
  if (!options.Check(&problem)) MARKERLESS_THROW(InvalidInputError, "PaintOptions: {}", problem);
}

// Z-buffered rasterisation of the mesh, whose vertices are given in the view frame
// (buffers.vertices_in_view), into *raster.
// Pass 1 rasterises every triangle (the fan of its clipped polygon), keeping per pixel the
// nearest fragment's depth, fan and perspective-correct weights; pass 2 (the resolve) writes
// every output pixel once, interpolating the winner's corner normals.
void RasterizeInView(const View& view, std::span<const Eigen::Vector3i> triangles, bool smooth,
                     MeshRaster* raster, MeshRasterScratch::Buffers* buffers) {
  using Buffers = MeshRasterScratch::Buffers;
  Buffers& b = *buffers;
  const std::vector<Eigen::Vector3d>& vertices = b.vertices_in_view;
  const int width = view.width, height = view.height;
  const std::size_t num_pixels = static_cast<std::size_t>(width) * height;
  constexpr double kInfinity = std::numeric_limits<double>::infinity();

  // Unit vertex normals: normalised sums over the triangles (a, b, c) of (b - a) x (c - a).
  if (smooth) {
    b.unit_normals.assign(vertices.size(), Eigen::Vector3d::Zero());
    for (const Eigen::Vector3i& t : triangles) {
      const Eigen::Vector3d& a = vertices[t[0]];
      const Eigen::Vector3d face = (vertices[t[1]] - a).cross(vertices[t[2]] - a);
      for (int k = 0; k < 3; ++k) b.unit_normals[t[k]] += face;
    }
    for (Eigen::Vector3d& n : b.unit_normals) n = n.normalized();  // stays 0 where 0
  }
  // Vertices inside every clip plane, and their pixels: a triangle of three such vertices is
  // left as it is by the clipping.
  b.inside_all_planes.resize(vertices.size());
  b.vertex_pixels.resize(vertices.size());
  for (std::size_t v = 0; v < vertices.size(); ++v) {
    bool inside = true;
    for (const Eigen::Vector4d& plane : view.clip_planes)
      inside = inside && PlaneDistance(plane, vertices[v]) >= 0.0;
    b.inside_all_planes[v] = inside ? 1 : 0;
    if (inside) b.vertex_pixels[v] = view.ToPixel(vertices[v]);
  }

  if (!b.fan_of_pixel_clean || b.fan_of_pixel.size() != num_pixels)
    b.fan_of_pixel.assign(num_pixels, -1);
  b.fan_of_pixel_clean = false;
  if (b.fragments_size < num_pixels) {
    b.fragments.reset();
    b.fragments.reset(new Buffers::Fragment[num_pixels]);  // default-initialised: no memset
    b.fragments_size = num_pixels;
  }
  b.fans.clear();
  b.fans.reserve(2 * triangles.size());
  raster->back_facing.assign(triangles.size(), 0);
  std::int32_t* fan_of_pixel = b.fan_of_pixel.data();
  Buffers::Fragment* fragments = b.fragments.get();

  // Rasterises one fan triangle (pixels p, camera depths z, corner normals).
  auto rasterize_fan = [&](const Eigen::Vector2d& p0, const Eigen::Vector2d& p1,
                           const Eigen::Vector2d& p2, const double (&z)[3],
                           const Eigen::Vector3d* const (&normal)[3],
                           const Eigen::Vector3d& face_normal, std::int32_t t) {
    std::int32_t fan = -1;  // created at the first fragment that wins a z-test
    RasterizeTriangle(p0, p1, p2, width, height,
                      [&](int x, int y, double b0, double b1, double b2) {
                        double w[3] = {b0, b1, b2};
                        double depth;
                        if (view.perspective) {
                          // Perspective-correct: 1/z and attribute/z are affine on screen.
                          for (int k = 0; k < 3; ++k) w[k] /= z[k];
                          const double sum = w[0] + w[1] + w[2];
                          depth = 1.0 / sum;
                          for (double& weight : w) weight *= depth;
                        } else {
                          depth = w[0] * z[0] + w[1] * z[1] + w[2] * z[2];
                        }
                        const std::size_t index = static_cast<std::size_t>(y) * width + x;
                        const double nearest =
                            fan_of_pixel[index] >= 0 ? fragments[index].depth : kInfinity;
                        if (!(depth < nearest)) return;
                        if (fan < 0) {
                          fan = static_cast<std::int32_t>(b.fans.size());
                          b.fans.push_back(
                              {{*normal[0], *normal[1], *normal[2]}, face_normal, t});
                        }
                        fan_of_pixel[index] = fan;
                        fragments[index] = {depth, {w[0], w[1], w[2]}};
                      });
  };

  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const Eigen::Vector3i& tri = triangles[t];
    const Eigen::Vector3d& p0 = vertices[tri[0]];
    const Eigen::Vector3d face = (vertices[tri[1]] - p0).cross(vertices[tri[2]] - p0);
    if (!(face.squaredNorm() > 0.0)) continue;  // degenerate
    // Seen from behind when the outward normal points away from the viewer.
    const bool back = view.perspective ? face.dot(p0) > 0.0 : face.z() > 0.0;
    raster->back_facing[t] = back ? 1 : 0;
    const double sign = back ? -1.0 : 1.0;
    const Eigen::Vector3d face_normal = sign * face.normalized();
    Eigen::Vector3d corner_normal[3];
    for (int k = 0; k < 3; ++k) {
      corner_normal[k] = face_normal;
      if (smooth && b.unit_normals[tri[k]].squaredNorm() > 0.0)
        corner_normal[k] = sign * b.unit_normals[tri[k]];
    }
    const auto index = static_cast<std::int32_t>(t);
    if (b.inside_all_planes[tri[0]] && b.inside_all_planes[tri[1]] &&
        b.inside_all_planes[tri[2]]) {
      const double z[3] = {vertices[tri[0]].z(), vertices[tri[1]].z(), vertices[tri[2]].z()};
      const Eigen::Vector3d* const normal[3] = {&corner_normal[0], &corner_normal[1],
                                                &corner_normal[2]};
      rasterize_fan(b.vertex_pixels[tri[0]], b.vertex_pixels[tri[1]], b.vertex_pixels[tri[2]], z,
                    normal, face_normal, index);
      continue;
    }
    b.polygon.clear();
    for (int k = 0; k < 3; ++k) b.polygon.push_back({vertices[tri[k]], corner_normal[k]});
    for (const Eigen::Vector4d& plane : view.clip_planes) {
      ClipPolygon(plane, b.polygon, &b.clipped);
      std::swap(b.polygon, b.clipped);
      if (b.polygon.size() < 3) break;
    }
    if (b.polygon.size() < 3) continue;
    b.pixels.clear();
    for (const ClipVertex& vertex : b.polygon) b.pixels.push_back(view.ToPixel(vertex.position));
    // Fan of the convex clipped polygon.
    for (std::size_t i = 1; i + 1 < b.polygon.size(); ++i) {
      const ClipVertex* corner[3] = {&b.polygon[0], &b.polygon[i], &b.polygon[i + 1]};
      const double z[3] = {corner[0]->position.z(), corner[1]->position.z(),
                           corner[2]->position.z()};
      const Eigen::Vector3d* const normal[3] = {&corner[0]->normal, &corner[1]->normal,
                                                &corner[2]->normal};
      rasterize_fan(b.pixels[0], b.pixels[i], b.pixels[i + 1], z, normal, face_normal, index);
    }
  }

  // Resolve: every output pixel written once; fan_of_pixel reset to -1 on the way.
  raster->depth.width = raster->triangle.width = raster->normal.width = width;
  raster->depth.height = raster->triangle.height = raster->normal.height = height;
  raster->depth.data.resize(num_pixels);
  raster->triangle.data.resize(num_pixels);
  raster->normal.data.resize(3 * num_pixels);
  float* depth_out = raster->depth.data.data();
  std::int32_t* triangle_out = raster->triangle.data.data();
  float* normal_out = raster->normal.data.data();
  for (std::size_t p = 0; p < num_pixels; ++p) {
    const std::int32_t fan_index = fan_of_pixel[p];
    float* out = normal_out + 3 * p;
    if (fan_index < 0) {
      depth_out[p] = std::numeric_limits<float>::infinity();
      triangle_out[p] = -1;
      out[0] = out[1] = out[2] = 0.0f;
      continue;
    }
    fan_of_pixel[p] = -1;
    const Buffers::Fan& fan = b.fans[fan_index];
    const Buffers::Fragment& fragment = fragments[p];
    const double* w = fragment.weight;
    depth_out[p] = static_cast<float>(fragment.depth);
    triangle_out[p] = fan.triangle;
    Eigen::Vector3d normal = w[0] * fan.normal[0] + w[1] * fan.normal[1] + w[2] * fan.normal[2];
    normal = normal.squaredNorm() > 0.0 ? normal.normalized() : fan.face_normal;
    for (int c = 0; c < 3; ++c) out[c] = static_cast<float>(normal[c]);
  }
  b.fan_of_pixel_clean = true;
}

// The scratch of the functions that return new rasters or images: one per thread, kept (about
// 36 bytes per pixel of the largest image rasterised on the thread, plus ~150 bytes per
// triangle) so that repeated calls do not pay for page faults on fresh buffers.
MeshRasterScratch& ThreadScratch() {
  thread_local MeshRasterScratch scratch;
  return scratch;
}

std::uint8_t ToByte(float value) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(value, 0.0f, 1.0f) * 255.0f));
}

void SetPixel(RgbImage* image, int x, int y, const Eigen::Vector3f& colour) {
  std::uint8_t* out = image->pixel(x, y);
  for (int c = 0; c < 3; ++c) out[c] = ToByte(colour[c]);
}

// Lambert shading of a raster: albedo * (ambient + diffuse * max(0, n . l)).
RgbImage Shade(const MeshRaster& raster, const PaintOptions& options) {
  RgbImage image(raster.depth.width, raster.depth.height);
  const Eigen::Vector3f light = options.light_direction.normalized().cast<float>();
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const int t = raster.triangle.at(x, y);
      if (t < 0) {
        SetPixel(&image, x, y, options.background);
        continue;
      }
      const float* n = raster.normal.pixel(x, y);
      const float lambert = std::max(0.0f, n[0] * light.x() + n[1] * light.y() + n[2] * light.z());
      const Eigen::Vector3f& albedo = raster.back_facing[t] ? options.back_colour : options.colour;
      SetPixel(&image, x, y, albedo * (options.ambient + options.diffuse * lambert));
    }
  }
  return image;
}

// Pixels whose centre is within width / 2 of the segment [a, b].
void DrawSegment(RgbImage* image, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double width,
                 const Eigen::Vector3f& colour) {
  const double half = 0.5 * width;
  if (!(half > 0.0) || !a.allFinite() || !b.allFinite()) return;
  const int x_begin = std::max(0, static_cast<int>(std::ceil(std::min(a.x(), b.x()) - half)));
  const int x_end =
      std::min(image->width - 1, static_cast<int>(std::floor(std::max(a.x(), b.x()) + half)));
  const int y_begin = std::max(0, static_cast<int>(std::ceil(std::min(a.y(), b.y()) - half)));
  const int y_end =
      std::min(image->height - 1, static_cast<int>(std::floor(std::max(a.y(), b.y()) + half)));
  const Eigen::Vector2d ab = b - a;
  const double length2 = ab.squaredNorm();
  for (int y = y_begin; y <= y_end; ++y) {
    for (int x = x_begin; x <= x_end; ++x) {
      const Eigen::Vector2d p(x, y);
      const double s = length2 > 0.0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
      if ((p - (a + s * ab)).squaredNorm() <= half * half) SetPixel(image, x, y, colour);
    }
  }
}

void DrawDisc(RgbImage* image, const Eigen::Vector2d& centre, double radius,
              const Eigen::Vector3f& colour) {
  DrawSegment(image, centre, centre, 2.0 * radius, colour);
}

// Draws bones given in the view frame: clipped to the view's planes, projected (in pieces when
// the lens bends straight lines), joint dots at ends that survived clipping.
void DrawBones(const View& view, const std::vector<WorldSegment>& bones_in_view,
               const PaintOptions& options, RgbImage* image) {
  const int pieces = view.perspective && view.camera->HasDistortion() ? 16 : 1;
  auto inside = [&](const Eigen::Vector3d& p) {
    for (const Eigen::Vector4d& plane : view.clip_planes)
      if (PlaneDistance(plane, p) < 0.0) return false;
    return true;
  };
  for (const auto& [start, end] : bones_in_view) {
    Eigen::Vector3d a = start, b = end;
    if (!ClipSegment(view.clip_planes, &a, &b)) continue;
    Eigen::Vector2d previous = view.ToPixel(a);
    for (int k = 1; k <= pieces; ++k) {
      const Eigen::Vector2d next = view.ToPixel(a + (b - a) * (static_cast<double>(k) / pieces));
      DrawSegment(image, previous, next, options.bone_width_px, options.bone_colour);
      previous = next;
    }
  }
  if (options.joint_radius_px <= 0.0) return;
  for (const auto& [start, end] : bones_in_view) {
    for (const Eigen::Vector3d* p : {&start, &end}) {
      if (inside(*p))
        DrawDisc(image, view.ToPixel(*p), options.joint_radius_px, options.joint_colour);
    }
  }
}

// view_from_world rotation of an orthographic view name (rows: image right, image down, forward).
Eigen::Matrix3d OrthographicRotation(const std::string& view) {
  Eigen::Matrix3d r;
  if (view == "front") {
    r << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  } else if (view == "back") {
    r << -1, 0, 0, 0, -1, 0, 0, 0, 1;
  } else if (view == "side") {
    r << 0, 0, -1, 0, -1, 0, -1, 0, 0;
  } else if (view == "top") {
    r << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  } else {
    MARKERLESS_THROW(InvalidInputError,
                     "unknown orthographic view '{}' (expected front, back, side or top)", view);
  }
  return r;
}

}  // namespace

bool PaintOptions::Check(std::string* problem) const {
  auto fail = [&](const std::string& what) {
    if (problem) *problem = what;
    return false;
  };
  if (width < 1 || height < 1)
    return fail(fmt::format("image size {}x{} must be at least 1x1", width, height));
  if (!light_direction.allFinite() || !(light_direction.norm() > 0.0))
    return fail("light_direction must be finite and non-zero");
  if (!(std::isfinite(ambient) && ambient >= 0.0f))
    return fail(fmt::format("ambient = {} must be >= 0", ambient));
  if (!(std::isfinite(diffuse) && diffuse >= 0.0f))
    return fail(fmt::format("diffuse = {} must be >= 0", diffuse));
  for (const Eigen::Vector3f* c : {&colour, &back_colour, &background, &bone_colour, &joint_colour})
    if (!c->allFinite()) return fail("colours must be finite");
  if (!(std::isfinite(near_m) && near_m > 0.0))
    return fail(fmt::format("near_m = {} must be > 0", near_m));
  if (!(margin >= 0.0 && margin < 0.5))
    return fail(fmt::format("margin = {} must be in [0, 0.5)", margin));
  if (!(std::isfinite(bone_width_px) && bone_width_px >= 0.0))
    return fail(fmt::format("bone_width_px = {} must be >= 0", bone_width_px));
  if (!(std::isfinite(joint_radius_px) && joint_radius_px >= 0.0))
    return fail(fmt::format("joint_radius_px = {} must be >= 0", joint_radius_px));
  return true;
}

int MeshRaster::CountCovered() const {
  return static_cast<int>(std::count_if(triangle.data.begin(), triangle.data.end(),
                                        [](std::int32_t t) { return t >= 0; }));
}

void RasterizeMesh(const Camera& camera, std::span<const Eigen::Vector3f> vertices,
                   std::span<const Eigen::Vector3i> triangles, const PaintOptions& options,
                   MeshRaster* raster, MeshRasterScratch* scratch) {
  MARKERLESS_CHECK(raster != nullptr && scratch != nullptr,
                   "RasterizeMesh: raster and scratch must not be null");
  camera.Validate();
  CheckOptions(options);
  CheckMesh(vertices, triangles);
  MeshRasterScratch::Buffers& buffers = scratch->buffers();
  buffers.vertices_in_view.resize(vertices.size());
  for (std::size_t v = 0; v < vertices.size(); ++v)
    buffers.vertices_in_view[v] = camera.cam_from_world * vertices[v].cast<double>();
  const View view = MakeCameraView(camera, options.near_m, &buffers.clip_planes,
                                   &buffers.radius_distortion, &buffers.radius);
  RasterizeInView(view, triangles, options.smooth_shading, raster, &buffers);
}

MeshRaster RasterizeMesh(const Camera& camera, const std::vector<Eigen::Vector3f>& vertices,
                         const std::vector<Eigen::Vector3i>& triangles,
                         const PaintOptions& options) {
  MeshRaster raster;
  RasterizeMesh(camera, vertices, triangles, options, &raster, &ThreadScratch());
  return raster;
}

RgbImage PaintMesh(const Camera& camera, const std::vector<Eigen::Vector3f>& vertices,
                   const std::vector<Eigen::Vector3i>& triangles, const PaintOptions& options,
                   const std::vector<WorldSegment>& bones) {
  RgbImage image = Shade(RasterizeMesh(camera, vertices, triangles, options), options);
  if (options.draw_skeleton && !bones.empty()) {
    std::vector<WorldSegment> bones_in_cam;
    for (const auto& [a, b] : bones)
      bones_in_cam.emplace_back(camera.cam_from_world * a, camera.cam_from_world * b);
    std::vector<Eigen::Vector4d> planes;
    DrawBones(MakeCameraView(camera, options.near_m, &planes), bones_in_cam, options, &image);
  }
  return image;
}

RgbImage PaintMeshOrthographic(const std::vector<Eigen::Vector3f>& vertices,
                               const std::vector<Eigen::Vector3i>& triangles,
                               const std::string& view_name, const PaintOptions& options,
                               const std::vector<WorldSegment>& bones) {
  const Eigen::Matrix3d view_from_world = OrthographicRotation(view_name);
  CheckOptions(options);
  CheckMesh(vertices, triangles);
  MeshRasterScratch& scratch = ThreadScratch();
  std::vector<Eigen::Vector3d>& vertices_in_view = scratch.buffers().vertices_in_view;
  vertices_in_view.resize(vertices.size());
  for (std::size_t v = 0; v < vertices.size(); ++v)
    vertices_in_view[v] = view_from_world * vertices[v].cast<double>();
  std::vector<WorldSegment> bones_in_view;
  if (options.draw_skeleton) {
    for (const auto& [a, b] : bones)
      bones_in_view.emplace_back(view_from_world * a, view_from_world * b);
  }
  // Fit the bounding box of everything drawn (its x, y extent) into the image less the margin.
  Eigen::Vector2d low = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d high = -low;
  auto extend = [&](const Eigen::Vector3d& p) {
    low = low.cwiseMin(p.head<2>());
    high = high.cwiseMax(p.head<2>());
  };
  for (const Eigen::Vector3d& p : vertices_in_view) extend(p);
  for (const auto& [a, b] : bones_in_view) {
    extend(a);
    extend(b);
  }
  View view;
  view.perspective = false;
  view.width = options.width;
  view.height = options.height;
  if (low.x() <= high.x()) {
    const Eigen::Vector2d extent = (high - low).cwiseMax(1e-9);
    view.scale = std::min(options.width * (1.0 - 2.0 * options.margin) / extent.x(),
                          options.height * (1.0 - 2.0 * options.margin) / extent.y());
    const Eigen::Vector2d centre = 0.5 * (low + high);
    view.u0 = 0.5 * (options.width - 1) - view.scale * centre.x();
    view.v0 = 0.5 * (options.height - 1) - view.scale * centre.y();
  }
  MeshRaster raster;
  RasterizeInView(view, triangles, options.smooth_shading, &raster, &scratch.buffers());
  RgbImage image = Shade(raster, options);
  if (!bones_in_view.empty()) DrawBones(view, bones_in_view, options, &image);
  return image;
}

std::vector<WorldSegment> SkeletonBones(const Skeleton& skeleton,
                                        const JointTransforms& world_from_joint) {
  MARKERLESS_CHECK(static_cast<int>(world_from_joint.size()) == skeleton.NumJoints(),
                   "{} joint transforms for a skeleton of {} joints", world_from_joint.size(),
                   skeleton.NumJoints());
  std::vector<WorldSegment> bones;
  for (int j = 0; j < skeleton.NumJoints(); ++j) {
    const Eigen::Vector3d origin = world_from_joint[j].translation();
    for (const Eigen::Vector3d& tip : skeleton.BoneTips(j)) {
      if (tip.norm() < 1e-9) continue;
      bones.emplace_back(origin, world_from_joint[j] * tip);
    }
  }
  return bones;
}

}  // namespace markerless
