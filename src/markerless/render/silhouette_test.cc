#include "markerless/render/silhouette.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/skeleton.h"
#include "markerless/body/skinning.h"
#include "markerless/io/makehuman.h"
#include "markerless/render/mesh_painter.h"
#include "markerless/render/triangle_rasterizer.h"
#include "markerless/util/allocation_counter.h"
#include "markerless/util/error.h"
#include "markerless/util/random.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

constexpr double kPi = std::numbers::pi;

bool PaddingIsZero(const BitMask& mask) {
  if (mask.empty()) return true;
  const std::uint64_t last = mask.LastWordMask();
  for (int y = 0; y < mask.height(); ++y)
    if (mask.Row(y)[mask.words_per_row() - 1] & ~last) return false;
  return true;
}

// --- The renderer against references ------------------------------------------------------

// Exact point-in-triangle coverage of the renderer's projected polygons (fans), in doubles, and
// the pixels whose centre lies within 1e-4 px (near_edge) or 1e-2 px (near_edge_loose) of an
// edge of any fan triangle.
struct Reference {
  BitMask covered;
  BitMask near_edge;
  BitMask near_edge_loose;
};

double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double length2 = ab.squaredNorm();
  const double s = length2 > 0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
  return (p - (a + s * ab)).norm();
}

Reference ReferenceCoverage(const std::vector<std::vector<Eigen::Vector2d>>& polygons, int width,
                            int height) {
  constexpr double kTight = 1e-4, kLoose = 1e-2;
  Reference reference{BitMask(width, height), BitMask(width, height), BitMask(width, height)};
  for (const std::vector<Eigen::Vector2d>& polygon : polygons) {
    for (std::size_t i = 1; i + 1 < polygon.size(); ++i) {
      const Eigen::Vector2d p[3] = {polygon[0], polygon[i], polygon[i + 1]};
      const double area =
          (p[1] - p[0]).x() * (p[2] - p[0]).y() - (p[1] - p[0]).y() * (p[2] - p[0]).x();
      const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({p[0].x(), p[1].x(), p[2].x()}) - 1)));
      const int x1 = std::min(width - 1, static_cast<int>(std::floor(std::max({p[0].x(), p[1].x(), p[2].x()}) + 1)));
      const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({p[0].y(), p[1].y(), p[2].y()}) - 1)));
      const int y1 = std::min(height - 1, static_cast<int>(std::floor(std::max({p[0].y(), p[1].y(), p[2].y()}) + 1)));
      double length[3];
      for (int k = 0; k < 3; ++k) length[k] = (p[(k + 2) % 3] - p[(k + 1) % 3]).norm();
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          const Eigen::Vector2d c(x, y);
          bool inside = area != 0.0;
          double distance = std::numeric_limits<double>::infinity();
          for (int k = 0; k < 3; ++k) {
            const Eigen::Vector2d& a = p[(k + 1) % 3];
            const Eigen::Vector2d& b = p[(k + 2) % 3];
            const double e = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
            if (!(e * area > 0.0)) inside = false;
            // The distance to the line bounds the distance to the segment from below.
            if (!(std::abs(e) > kLoose * length[k])) distance = std::min(distance, SegmentDistance(c, a, b));
          }
          if (inside) reference.covered.Set(x, y);
          if (distance <= kTight) reference.near_edge.Set(x, y);
          if (distance <= kLoose) reference.near_edge_loose.Set(x, y);
        }
      }
    }
  }
  return reference;
}

// Compares a mask with a reference: every differing pixel must be near an edge; returns how many
// differ.
std::int64_t CheckAgainst(const BitMask& mask, const Reference& reference,
                          const std::string& context) {
  std::int64_t differing = 0, bad = 0;
  for (int y = 0; y < mask.height(); ++y) {
    for (int x = 0; x < mask.width(); ++x) {
      if (mask.Get(x, y) == reference.covered.Get(x, y)) continue;
      ++differing;
      if (!reference.near_edge.Get(x, y)) {
        if (++bad <= 5)
          ADD_FAILURE() << context << ": pixel (" << x << ", " << y << ") is "
                        << (mask.Get(x, y) ? "set" : "clear") << ", the reference disagrees";
      }
    }
  }
  EXPECT_EQ(bad, 0) << context;
  return differing;
}

struct PosedMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
  Eigen::Vector3d centre;  // centroid of the vertices [m]
  Eigen::Vector3d inside;  // a point inside the body (on the pelvis-to-neck axis)
};

class PosedBody {
 public:
  explicit PosedBody(const BodyModel& body) : model_(body), scratch_(model_) {}
  PosedMesh Pose(RandomStream* random) {
    const Eigen::VectorXd frame = RandomFrameWithinLimits(model_.skeleton(), random, 0.4);
    PoseSkin(model_, frame, &scratch_);
    PosedMesh mesh{scratch_.vertices, model_.triangles(), Eigen::Vector3d::Zero(),
                   Eigen::Vector3d::Zero()};
    for (const Eigen::Vector3f& v : mesh.vertices) mesh.centre += v.cast<double>();
    mesh.centre /= static_cast<double>(mesh.vertices.size());
    // The root joint's origin lies inside the pelvis.
    mesh.inside = scratch_.world_from_joint[0].translation();
    return mesh;
  }
  const SkinningModel& model() const { return model_; }

 private:
  SkinningModel model_;
  SkinningScratch scratch_;
};

const BodyModel& ProceduralBody() {
  static const BodyModel body = [] {
    ProceduralBodyOptions options;
    options.voxel_size_m = 0.057;  // ~740 vertices, like the MakeHuman proxy
    return MakeProceduralBody(MakeSampleHumanoid(), options);
  }();
  return body;
}

enum class View { kWhole, kPartlyOutside, kClose, kInside };

Camera RandomCamera(View view, int width, int height, bool distorted, const PosedMesh& mesh,
                    RandomStream* random) {
  const double azimuth = random->Uniform(0.0, 2.0 * kPi);
  const Eigen::Vector3d around(std::sin(azimuth), 0.0, std::cos(azimuth));
  const Eigen::Vector3d up(0.0, 1.0, 0.0);
  Eigen::Vector3d eye, target;
  double fov = random->Uniform(0.6, 1.3);
  switch (view) {
    case View::kWhole:
      eye = mesh.centre + random->Uniform(3.0, 6.0) * around + Eigen::Vector3d(0, random->Uniform(-0.5, 1.0), 0);
      target = mesh.centre;
      break;
    case View::kPartlyOutside:
      eye = mesh.centre + random->Uniform(1.5, 3.0) * around;
      target = mesh.centre + Eigen::Vector3d(random->Uniform(-0.8, 0.8), random->Uniform(-0.8, 0.8),
                                             random->Uniform(-0.8, 0.8));
      break;
    case View::kClose:
      // 5-40 cm from the body's centre line: parts of the body are behind the camera.
      eye = mesh.centre + random->Uniform(0.05, 0.4) * around +
            Eigen::Vector3d(0, random->Uniform(-0.6, 0.6), 0);
      target = eye + random->Uniform(1.0, 2.0) *
                         Eigen::Vector3d(random->Normal(), 0.3 * random->Normal(), random->Normal()).normalized();
      fov = random->Uniform(1.2, 2.2);
      break;
    case View::kInside:
      eye = mesh.inside;
      target = eye + Eigen::Vector3d(random->Normal(), random->Normal(), random->Normal()).normalized();
      if (std::abs((target - eye).normalized().y()) > 0.95) target = eye + around;
      fov = random->Uniform(1.2, 2.2);
      break;
  }
  Camera camera = MakeLookAtCamera("test", width, height, fov, eye, target, up);
  camera.cx += random->Uniform(-3.0, 3.0);
  camera.cy += random->Uniform(-3.0, 3.0);
  camera.fy *= random->Uniform(0.97, 1.03);
  if (distorted) {
    if (random->Uniform() < 0.5) {  // barrel (the monotonic disc clips)
      camera.distortion = {random->Uniform(-0.35, -0.1), random->Uniform(0.0, 0.1),
                           random->Uniform(-0.002, 0.002), random->Uniform(-0.002, 0.002),
                           random->Uniform(-0.02, 0.0)};
    } else {  // pincushion
      camera.distortion = {random->Uniform(0.02, 0.15), random->Uniform(-0.01, 0.05),
                           random->Uniform(-0.002, 0.002), random->Uniform(-0.002, 0.002), 0.0};
    }
  }
  return camera;
}

const char* ViewName(View view) {
  switch (view) {
    case View::kWhole: return "whole";
    case View::kPartlyOutside: return "partly outside";
    case View::kClose: return "close";
    case View::kInside: return "inside";
  }
  return "?";
}

struct Totals {
  std::int64_t covered = 0, reference_differing = 0, painter_differing = 0, cases = 0;
  std::int64_t nonempty_cases = 0;
};

// Renders one view and checks it against the reference and against mesh_painter.
void CheckView(const Camera& camera, const PosedMesh& mesh, const std::string& context,
               Totals* totals) {
  SilhouetteRenderer renderer;
  BitMask mask;
  renderer.Render(camera, mesh.vertices, mesh.triangles, &mask);
  ASSERT_EQ(mask.width(), camera.width);
  ASSERT_EQ(mask.height(), camera.height);
  ASSERT_TRUE(PaddingIsZero(mask)) << context;
  std::vector<std::vector<Eigen::Vector2d>> polygons;
  renderer.ProjectedPolygons(camera, mesh.vertices, mesh.triangles, &polygons);
  // The renderer's snap moves vertices by <= 2^-15 px, well inside 1e-4 px.
  const Reference reference = ReferenceCoverage(polygons, camera.width, camera.height);
  totals->reference_differing += CheckAgainst(mask, reference, context + " vs reference");
  // mesh_painter snaps to 1/256 px (<= 2e-3 px) and projects in double precision.
  PaintOptions paint;
  paint.smooth_shading = false;
  const MeshRaster raster = RasterizeMesh(camera, mesh.vertices, mesh.triangles, paint);
  BitMask painted(camera.width, camera.height);
  for (int y = 0; y < camera.height; ++y)
    for (int x = 0; x < camera.width; ++x)
      if (raster.triangle.at(x, y) >= 0) painted.Set(x, y);
  const std::int64_t painter_differing = CountXor(mask, painted);
  if (painter_differing > 0) {
    const Reference painter_reference{painted, reference.near_edge_loose, {}};
    CheckAgainst(mask, painter_reference, context + " vs mesh_painter");
  }
  EXPECT_LE(std::abs(mask.Count() - raster.CountCovered()), painter_differing);
  totals->painter_differing += painter_differing;
  totals->covered += mask.Count();
  totals->cases += 1;
  totals->nonempty_cases += mask.Count() > 0;
}

void CheckBody(const BodyModel& body, std::uint64_t seed, int poses, Totals* totals) {
  PosedBody posed(body);
  RandomStream random(seed);
  const std::pair<int, int> sizes[] = {{80, 60}, {97, 61}, {160, 120}, {320, 240}, {640, 480}};
  for (int pose = 0; pose < poses; ++pose) {
    const PosedMesh mesh = posed.Pose(&random);
    for (const auto& [width, height] : sizes) {
      for (View view : {View::kWhole, View::kPartlyOutside, View::kClose, View::kInside}) {
        for (bool distorted : {false, true}) {
          const Camera camera = RandomCamera(view, width, height, distorted, mesh, &random);
          const std::string context = body.name + " pose " + std::to_string(pose) + " " +
                                      std::to_string(width) + "x" + std::to_string(height) + " " +
                                      ViewName(view) + (distorted ? " distorted" : "");
          CheckView(camera, mesh, context, totals);
          if (::testing::Test::HasFatalFailure()) return;
        }
      }
    }
  }
}

void ExpectFewEdgePixels(const Totals& totals) {
  std::printf("%lld views (%lld non-empty), %lld covered pixels; differing from the reference: "
              "%lld (all within 1e-4 px of an edge); from mesh_painter: %lld\n",
              static_cast<long long>(totals.cases), static_cast<long long>(totals.nonempty_cases),
              static_cast<long long>(totals.covered),
              static_cast<long long>(totals.reference_differing),
              static_cast<long long>(totals.painter_differing));
  EXPECT_GT(totals.nonempty_cases, totals.cases * 3 / 4);
  EXPECT_LE(totals.reference_differing, 1e-4 * totals.covered + 5);
  EXPECT_LE(totals.painter_differing, 2e-3 * totals.covered + 20);
}

TEST(SilhouetteRendererTest, ProceduralBodyMatchesTheReferenceAndMeshPainter) {
  Totals totals;
  CheckBody(ProceduralBody(), 101, 4, &totals);
  ExpectFewEdgePixels(totals);
}

TEST(SilhouetteRendererTest, MakeHumanBodiesMatchTheReferenceAndMeshPainter) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  MakeHumanBodyOptions options;
  options.data_dir = testing::SharedDataFile("makehuman");
  options.proxy = "proxy741";
  Totals totals;
  CheckBody(LoadMakeHumanBody(options), 202, 3, &totals);
  options.proxy = "";  // the 13380-vertex base body
  CheckBody(LoadMakeHumanBody(options), 203, 1, &totals);
  ExpectFewEdgePixels(totals);
}

// Near-plane clipping: a triangle through the camera plane is clipped, not dropped.
TEST(SilhouetteRendererTest, TrianglesBehindTheCameraAreClippedNotDropped) {
  const Camera camera = MakeLookAtCamera("c", 160, 120, kPi / 2, Eigen::Vector3d::Zero(),
                                         Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, -1, 0));
  // A large floor-like triangle reaching from behind the camera to far in front, below it.
  const std::vector<Eigen::Vector3f> vertices = {{-5, 1, -3}, {5, 1, -3}, {0, 1, 20}};
  const std::vector<Eigen::Vector3i> triangles = {{0, 1, 2}};
  SilhouetteRenderer renderer;
  BitMask mask;
  renderer.Render(camera, vertices, triangles, &mask);
  EXPECT_GT(mask.Count(), 160 * 30);  // the lower part of the image
  EXPECT_FALSE(mask.Get(80, 10));     // nothing above the horizon
  std::vector<std::vector<Eigen::Vector2d>> polygons;
  renderer.ProjectedPolygons(camera, vertices, triangles, &polygons);
  ASSERT_EQ(polygons.size(), 1u);
  EXPECT_GE(polygons[0].size(), 4u);  // clipped to a polygon
  const Reference reference = ReferenceCoverage(polygons, 160, 120);
  CheckAgainst(mask, reference, "floor");
  // Wholly behind: nothing.
  const std::vector<Eigen::Vector3f> behind = {{-1, 0, -1}, {1, 0, -1}, {0, 1, -2}};
  renderer.Render(camera, behind, triangles, &mask);
  EXPECT_EQ(mask.Count(), 0);
}

// With fx = fy = 1, cx = cy = 0 and vertices at depth 1, projected coordinates equal the
// vertices' x and y.
Camera UnitCamera(int width, int height) {
  Camera camera;
  camera.name = "unit";
  camera.width = width;
  camera.height = height;
  camera.fx = camera.fy = 1.0;
  return camera;
}

// Exact ties: triangles on a 1/4-pixel grid (UnitCamera) put many pixel centres exactly on edges.
// The renderer and RasterizeTriangle (triangle_rasterizer.h) apply the same top-left rule.
TEST(SilhouetteRendererTest, TopLeftRuleMatchesTriangleRasterizerOnExactTies) {
  const Camera camera = UnitCamera(70, 40);
  RandomStream random(7);
  SilhouetteRenderer renderer;
  BitMask mask;
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<Eigen::Vector3f> vertices;
    Eigen::Vector2d p[3];
    const double span = trial % 3 == 0 ? 120.0 : 12.0;
    for (int k = 0; k < 3; ++k) {
      p[k] = Eigen::Vector2d(std::round(random.Uniform(-span / 4, 70 + span / 4) * 4) / 4,
                             std::round(random.Uniform(-span / 4, 40 + span / 4) * 4) / 4);
      if (trial % 3 != 0 && k > 0) p[k] = p[0] + (p[k] - Eigen::Vector2d(35, 20)) / 4;
      p[k] = (p[k] * 4).array().round() / 4;
      vertices.emplace_back(static_cast<float>(p[k].x()), static_cast<float>(p[k].y()), 1.0f);
    }
    const std::vector<Eigen::Vector3i> triangles = {{0, 1, 2}};
    renderer.Render(camera, vertices, triangles, &mask);
    BitMask expected(70, 40);
    RasterizeTriangle(p[0], p[1], p[2], 70, 40,
                      [&](int x, int y, double, double, double) { expected.Set(x, y); });
    ASSERT_TRUE(mask == expected) << "trial " << trial << "\n"
                                  << MaskToString(mask) << "\n" << MaskToString(expected);
  }
  // Two triangles sharing a diagonal through pixel centres cover each pixel of the square once;
  // their union is the square's pixel set under the top-left rule.
  const std::vector<Eigen::Vector3f> square = {{10, 10, 1}, {30, 10, 1}, {30, 30, 1}, {10, 30, 1}};
  renderer.Render(camera, square, std::vector<Eigen::Vector3i>{{0, 1, 2}, {0, 2, 3}}, &mask);
  EXPECT_EQ(mask.Count(), 20 * 20);  // x, y in [10, 30): left and top edges in, right and bottom out
  EXPECT_TRUE(mask.Get(10, 10) && !mask.Get(30, 10) && !mask.Get(10, 30));
}

TEST(SilhouetteRendererTest, ClosedMeshCullingGivesTheSameMask) {
  const BodyModel& body = ProceduralBody();
  ASSERT_TRUE(IsClosedOrientedMesh(body.skin.triangles));
  PosedBody posed(body);
  RandomStream random(33);
  SilhouetteRenderOptions closed;
  closed.closed_mesh = true;
  SilhouetteRenderer culling(closed), plain;
  BitMask a, b;
  int compared = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const PosedMesh mesh = posed.Pose(&random);
    const View view = static_cast<View>(trial % 4);
    const int width = trial % 2 ? 160 : 333, height = trial % 2 ? 120 : 250;
    const Camera camera = RandomCamera(view, width, height, trial % 3 == 0, mesh, &random);
    culling.Render(camera, mesh.vertices, mesh.triangles, &a);
    plain.Render(camera, mesh.vertices, mesh.triangles, &b);
    ASSERT_TRUE(a == b) << "trial " << trial << " (" << ViewName(view) << "): " << CountXor(a, b)
                        << " pixels differ";
    compared += a.Count() > 0;
  }
  EXPECT_GT(compared, 20);
}

TEST(SilhouetteRendererTest, ClosedMeshOptionCullsBackFacesOfOpenMeshes) {
  // One triangle, seen from its back (clockwise from the camera): culled only with closed_mesh.
  // mesh_painter calls it back-facing too.
  const Camera camera = MakeLookAtCamera("c", 80, 60, kPi / 2, Eigen::Vector3d(0, 0, -3),
                                         Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 1, 0));
  const std::vector<Eigen::Vector3f> vertices = {{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}};
  for (const Eigen::Vector3i& triangle : {Eigen::Vector3i(0, 1, 2), Eigen::Vector3i(0, 2, 1)}) {
    const std::vector<Eigen::Vector3i> triangles = {triangle};
    const MeshRaster raster = RasterizeMesh(camera, vertices, triangles);
    SilhouetteRenderOptions closed;
    closed.closed_mesh = true;
    SilhouetteRenderer culling(closed), plain;
    BitMask a, b;
    culling.Render(camera, vertices, triangles, &a);
    plain.Render(camera, vertices, triangles, &b);
    EXPECT_GT(b.Count(), 100);
    EXPECT_EQ(b.Count(), raster.CountCovered());
    EXPECT_EQ(a.Count(), raster.back_facing[0] ? 0 : b.Count());
  }
  EXPECT_FALSE(IsClosedOrientedMesh(std::vector<Eigen::Vector3i>{{0, 1, 2}}));
  EXPECT_TRUE(IsClosedOrientedMesh(
      std::vector<Eigen::Vector3i>{{0, 1, 2}, {0, 3, 1}, {1, 3, 2}, {2, 3, 0}}));  // tetrahedron
  EXPECT_FALSE(IsClosedOrientedMesh(
      std::vector<Eigen::Vector3i>{{0, 1, 2}, {0, 1, 3}, {1, 3, 2}, {2, 3, 0}}));  // one flipped
}

TEST(SilhouetteRendererTest, NoAllocationAfterWarmUp) {
  const BodyModel& body = ProceduralBody();
  PosedBody posed(body);
  RandomStream random(44);
  std::vector<PosedMesh> meshes;
  std::vector<Camera> cameras;
  for (int i = 0; i < 16; ++i) {
    meshes.push_back(posed.Pose(&random));
    cameras.push_back(RandomCamera(static_cast<View>(i % 4), i % 2 ? 320 : 160, i % 2 ? 240 : 120,
                                   i % 3 == 0, meshes.back(), &random));
  }
  SilhouetteRenderOptions options;
  options.closed_mesh = true;
  SilhouetteRenderer renderer(options);
  BitMask mask;
  for (int i = 0; i < 16; ++i) renderer.Render(cameras[i], meshes[i].vertices, meshes[i].triangles, &mask);
  const testing::AllocationCountScope scope;
  std::int64_t covered = 0;
  for (int round = 0; round < 3; ++round) {
    for (int i = 0; i < 16; ++i) {
      renderer.Render(cameras[i], meshes[i].vertices, meshes[i].triangles, &mask);
      covered += mask.Count();
    }
  }
  EXPECT_EQ(scope.count(), 0);
  EXPECT_GT(covered, 0);
}

TEST(SilhouetteRendererTest, ReducedResolutionsOfTheSameCamera) {
  // Camera::Scaled(0.25) renders the same silhouette as a 4x box-downsample, up to pixels on the
  // silhouette's edge.
  PosedBody posed(ProceduralBody());
  RandomStream random(55);
  const PosedMesh mesh = posed.Pose(&random);
  const Camera camera = RandomCamera(View::kWhole, 640, 480, false, mesh, &random);
  SilhouetteRenderer renderer;
  BitMask fine, coarse;
  renderer.Render(camera, mesh.vertices, mesh.triangles, &fine);
  renderer.Render(camera.Scaled(0.25), mesh.vertices, mesh.triangles, &coarse);
  const BitMask downsampled = DownsampleMask(fine, 4);
  ASSERT_EQ(coarse.width(), downsampled.width());
  BitMask contour, coarse_contour;
  ExtractOuterContour(downsampled, &contour);
  ExtractOuterContour(coarse, &coarse_contour);
  EXPECT_GT(coarse.Count(), 100);
  EXPECT_LE(CountXor(coarse, downsampled), contour.Count() + coarse_contour.Count());
}

TEST(SilhouetteRendererTest, BadInput) {
  EXPECT_THROW(SilhouetteRenderer(SilhouetteRenderOptions{0.0, false}), InvalidInputError);
  EXPECT_THROW(SilhouetteRenderer(SilhouetteRenderOptions{std::nan(""), false}), InvalidInputError);
  const Camera camera = MakeLookAtCamera("c", 80, 60, 1.0, Eigen::Vector3d(0, 0, -3),
                                         Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 1, 0));
  SilhouetteRenderer renderer;
  BitMask mask;
  std::vector<Eigen::Vector3f> vertices = {{-1, -1, 0}, {1, -1, 0}, {0, 1, 0}};
  EXPECT_THROW(renderer.Render(camera, vertices, std::vector<Eigen::Vector3i>{{0, 1, 3}}, &mask),
               InvalidInputError);
  EXPECT_THROW(renderer.Render(camera, vertices, std::vector<Eigen::Vector3i>{{0, -1, 2}}, &mask),
               InvalidInputError);
  // Extreme indices after a valid triangle (the index check runs before anything is drawn).
  for (int bad_index : {std::numeric_limits<int>::min(), std::numeric_limits<int>::max(), 3}) {
    EXPECT_THROW(renderer.Render(camera, vertices,
                                 std::vector<Eigen::Vector3i>{{0, 1, 2}, {2, bad_index, 0}}, &mask),
                 InvalidInputError)
        << bad_index;
  }
  vertices[1].y() = std::nanf("");
  try {
    renderer.Render(camera, vertices, std::vector<Eigen::Vector3i>{{0, 1, 2}}, &mask);
    ADD_FAILURE() << "no exception for a NaN vertex";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("vertex 1"), std::string::npos) << e.what();
  }
  Camera bad = camera;
  bad.fx = -1;
  EXPECT_THROW(renderer.Render(bad, vertices, {}, &mask), InvalidInputError);
  Camera huge = camera.Scaled(300.0);  // 24000 x 18000
  EXPECT_THROW(renderer.Render(huge, {}, {}, &mask), InvalidInputError);
  // An empty mesh renders an empty mask of the camera's size.
  renderer.Render(camera, {}, {}, &mask);
  EXPECT_EQ(mask.width(), 80);
  EXPECT_EQ(mask.Count(), 0);
}

TEST(SilhouetteRendererTest, ExtremePincushionProjectionsStayBounded) {
  // A lens whose polynomial sends guard-band points beyond the fixed-point range: those polygons
  // are clipped in the image plane, and coverage inside the image is still the reference's.
  Camera camera = MakeLookAtCamera("c", 160, 120, 2.4, Eigen::Vector3d(0, 0, -1),
                                   Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 1, 0));
  camera.distortion = {0.5, 0.5, 0.0, 0.0, 5.0};
  std::vector<Eigen::Vector3f> vertices = {{-30, -30, 0.5}, {30, -30, 0.5}, {0, 30, 0.5},
                                           {-0.3f, -0.2f, 0}, {0.4f, -0.1f, 0}, {0, 0.4f, 0}};
  const std::vector<Eigen::Vector3i> triangles = {{0, 1, 2}, {3, 4, 5}};
  SilhouetteRenderer renderer;
  BitMask mask;
  renderer.Render(camera, vertices, triangles, &mask);
  std::vector<std::vector<Eigen::Vector2d>> polygons;
  renderer.ProjectedPolygons(camera, vertices, triangles, &polygons);
  int on_box = 0;
  for (const auto& polygon : polygons) {
    for (const Eigen::Vector2d& p : polygon) {
      EXPECT_LE(p.cwiseAbs().maxCoeff(), 40000.0);
      on_box += p.cwiseAbs().maxCoeff() == 40000.0;
    }
  }
  EXPECT_GT(on_box, 0);  // the image-plane clip was needed
  CheckAgainst(mask, ReferenceCoverage(polygons, 160, 120), "pincushion");
  EXPECT_GT(mask.Count(), 0);
}

// Renders with the AVX2 kernels (where the CPU has them) and with the SSE2 / scalar baseline.
void RenderBothPaths(SilhouetteRenderer* renderer, const Camera& camera,
                     std::span<const Eigen::Vector3f> vertices,
                     std::span<const Eigen::Vector3i> triangles, BitMask* fast, BitMask* baseline) {
  renderer->Render(camera, vertices, triangles, fast);
  silhouette_internal::AllowAvx2ForTesting(false);
  renderer->Render(camera, vertices, triangles, baseline);
  silhouette_internal::AllowAvx2ForTesting(true);
}

// The AVX2 kernels (projection, selection, batched small boxes) must give the baseline's bits.
void ExpectPathsAgree(const BodyModel& body, std::uint64_t seed, int trials) {
  PosedBody posed(body);
  RandomStream random(seed);
  SilhouetteRenderOptions closed;
  closed.closed_mesh = IsClosedOrientedMesh(body.skin.triangles);
  SilhouetteRenderer culling(closed), plain;
  const std::pair<int, int> sizes[] = {{80, 60}, {97, 61}, {130, 97}, {160, 120}, {333, 250}};
  BitMask fast, baseline;
  std::int64_t covered = 0;
  for (int trial = 0; trial < trials; ++trial) {
    const PosedMesh mesh = posed.Pose(&random);
    const View view = static_cast<View>(trial % 4);
    const auto [width, height] = sizes[trial % 5];
    const Camera camera = RandomCamera(view, width, height, trial % 3 == 0, mesh, &random);
    for (SilhouetteRenderer* renderer : {&culling, &plain}) {
      RenderBothPaths(renderer, camera, mesh.vertices, mesh.triangles, &fast, &baseline);
      ASSERT_TRUE(fast == baseline) << body.name << " trial " << trial << " (" << ViewName(view)
                                    << ", " << width << "x" << height << "): "
                                    << CountXor(fast, baseline) << " pixels differ";
      covered += fast.Count();
    }
  }
  EXPECT_GT(covered, 0);
}

TEST(SilhouetteRendererTest, Avx2AndBaselinePathsGiveIdenticalMasks) {
  ExpectPathsAgree(ProceduralBody(), 66, 200);
}

TEST(SilhouetteRendererTest, Avx2AndBaselinePathsGiveIdenticalMasksForMakeHuman) {
  MARKERLESS_REQUIRE_SHARED_DATA();
  MakeHumanBodyOptions options;
  options.data_dir = testing::SharedDataFile("makehuman");
  options.proxy = "proxy741";
  ExpectPathsAgree(LoadMakeHumanBody(options), 67, 200);
}

// Exact ties for many small triangles in one call (the batched kernels run on 8 or more): a soup
// of triangles with vertices on a 1/4-pixel grid (UnitCamera), boxes of 1 to 5 pixel
// centres a side, some next to the mask words' boundaries at x = 64 and 128. Each path must give
// the union of RasterizeTriangle's pixels; with closed_mesh (no clipping here) the triangles of
// positive image area (clockwise, x right, y down) are culled.
TEST(SilhouetteRendererTest, TopLeftRuleOnExactTiesForManySmallTriangles) {
  const Camera camera = UnitCamera(140, 40);
  RandomStream random(8);
  SilhouetteRenderOptions closed;
  closed.closed_mesh = true;
  SilhouetteRenderer plain, culling(closed);
  BitMask fast, baseline;
  auto quarter = [](double v) { return std::round(v * 4) / 4; };
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<Eigen::Vector3f> vertices;
    std::vector<Eigen::Vector3i> triangles;
    BitMask expected(140, 40), expected_front(140, 40);
    const int count = 8 + trial % 40;
    for (int t = 0; t < count; ++t) {
      const double extent = trial % 2 ? 2.5 : 5.0;
      const double x0 = t % 4 == 0 ? 64.0 * (1 + t % 8 / 4) + random.Uniform(-3.0, 1.0)
                                   : random.Uniform(-2.0, 141.0);
      const Eigen::Vector2d origin(quarter(x0), quarter(random.Uniform(-2.0, 41.0)));
      Eigen::Vector2d p[3];
      for (int k = 0; k < 3; ++k) {
        p[k] = origin + Eigen::Vector2d(quarter(random.Uniform(0.0, extent)),
                                        quarter(random.Uniform(0.0, extent)));
        vertices.emplace_back(static_cast<float>(p[k].x()), static_cast<float>(p[k].y()), 1.0f);
      }
      triangles.emplace_back(3 * t, 3 * t + 1, 3 * t + 2);
      const Eigen::Vector2d u = p[1] - p[0], v = p[2] - p[0];
      const bool front = u.x() * v.y() - u.y() * v.x() < 0;  // exact on the 1/4 grid
      RasterizeTriangle(p[0], p[1], p[2], 140, 40, [&](int x, int y, double, double, double) {
        expected.Set(x, y);
        if (front) expected_front.Set(x, y);
      });
    }
    for (SilhouetteRenderer* renderer : {&plain, &culling}) {
      RenderBothPaths(renderer, camera, vertices, triangles, &fast, &baseline);
      const BitMask& want = renderer == &plain ? expected : expected_front;
      ASSERT_TRUE(fast == want) << "trial " << trial << " AVX2 path\n" << MaskToString(fast)
                                << "\n" << MaskToString(want);
      ASSERT_TRUE(baseline == want) << "trial " << trial << " baseline path";
    }
  }
}

}  // namespace
}  // namespace markerless
