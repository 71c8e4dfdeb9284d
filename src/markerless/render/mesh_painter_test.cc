#include "markerless/render/mesh_painter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <numbers>

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/skinning.h"
#include "markerless/geometry/rotation.h"
#include "markerless/image/image_io.h"
#include "markerless/util/allocation_counter.h"
#include "markerless/util/error.h"
#include "markerless/util/random.h"
#include "markerless/util/testing.h"

namespace markerless {
namespace {

constexpr double kPi = std::numbers::pi;

struct Mesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
};

// Appends a triangle, wound counter-clockwise seen from `outside` (a direction away from the
// solid).
void AddTriangle(Mesh* mesh, int a, int b, int c, const Eigen::Vector3d& outside) {
  const Eigen::Vector3d pa = mesh->vertices[a].cast<double>(),
                        pb = mesh->vertices[b].cast<double>(),
                        pc = mesh->vertices[c].cast<double>();
  if ((pb - pa).cross(pc - pa).dot(outside) < 0) std::swap(b, c);
  mesh->triangles.emplace_back(a, b, c);
}

// A box: centre, rotation (world_from_box) and half extents [m]; 12 outward-facing triangles.
void AddBox(Mesh* mesh, const Eigen::Vector3d& centre, const Eigen::Matrix3d& rotation,
            const Eigen::Vector3d& half) {
  const int base = static_cast<int>(mesh->vertices.size());
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d s((k & 1) ? 1 : -1, (k & 2) ? 1 : -1, (k & 4) ? 1 : -1);
    mesh->vertices.push_back((centre + rotation * s.cwiseProduct(half)).cast<float>());
  }
  for (int axis = 0; axis < 3; ++axis) {
    for (int side = 0; side < 2; ++side) {
      int quad[4], n = 0;
      for (int k = 0; k < 8; ++k)
        if (((k >> axis) & 1) == side) quad[n++] = base + k;
      // quad holds the face's corners in bit order: 0 1 3 2 goes round it.
      Eigen::Vector3d outside = Eigen::Vector3d::Zero();
      outside[axis] = side ? 1.0 : -1.0;
      outside = rotation * outside;
      AddTriangle(mesh, quad[0], quad[1], quad[3], outside);
      AddTriangle(mesh, quad[0], quad[3], quad[2], outside);
    }
  }
}

// A UV sphere with `rings` latitude bands and `segments` longitudes.
Mesh MakeSphere(const Eigen::Vector3d& centre, double radius, int rings, int segments) {
  Mesh mesh;
  for (int i = 0; i <= rings; ++i) {
    const double theta = kPi * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double phi = 2 * kPi * j / segments;
      mesh.vertices.push_back(
          (centre + radius * Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::cos(theta),
                                             std::sin(theta) * std::sin(phi)))
              .cast<float>());
    }
  }
  auto index = [&](int i, int j) { return i * segments + (j % segments); };
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      const Eigen::Vector3d mid = (mesh.vertices[index(i, j)].cast<double>() +
                                   mesh.vertices[index(i + 1, j + 1)].cast<double>()) /
                                      2 -
                                  centre;
      if (i > 0) AddTriangle(&mesh, index(i, j), index(i + 1, j), index(i, j + 1), mid);
      if (i + 1 < rings)
        AddTriangle(&mesh, index(i, j + 1), index(i + 1, j), index(i + 1, j + 1), mid);
    }
  }
  return mesh;
}

// Boxes of the given thickness around each bone: a stand-in body for the sample humanoid.
// Every other box is 10% thinner, so that boxes overlapping at a joint share no face planes.
Mesh MakeBoneBoxes(const std::vector<WorldSegment>& bones, double thickness) {
  Mesh mesh;
  for (std::size_t i = 0; i < bones.size(); ++i) {
    const auto& [a, b] = bones[i];
    const double half_thickness = i % 2 ? 0.9 * thickness : thickness;
    const Eigen::Vector3d axis = b - a;
    const Eigen::Matrix3d rotation =
        RotationBetweenDirections(Eigen::Vector3d::UnitX(), axis.normalized());
    AddBox(&mesh, 0.5 * (a + b), rotation,
           Eigen::Vector3d(0.5 * axis.norm() + half_thickness, half_thickness, half_thickness));
  }
  return mesh;
}

// Area of the convex hull of 2D points (Andrew's monotone chain, then the shoelace formula).
double ConvexHullArea(std::vector<Eigen::Vector2d> points) {
  std::sort(points.begin(), points.end(), [](const auto& p, const auto& q) {
    return p.x() < q.x() || (p.x() == q.x() && p.y() < q.y());
  });
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2d> hull(2 * points.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (std::size_t i = points.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], points[i - 1]) <= 0) --k;
    hull[k++] = points[i - 1];
  }
  double area = 0;
  for (std::size_t i = 0; i + 1 < k; ++i)
    area += hull[i].x() * hull[i + 1].y() - hull[i + 1].x() * hull[i].y();
  return std::abs(area) / 2;
}

// Reference: the nearest triangle hit (camera depth >= near) by the ray through each pixel centre
// of a distortion-free camera, by Moller-Trumbore ray-triangle intersection in the camera frame.
struct RayHit {
  int triangle = -1;
  double depth = std::numeric_limits<double>::infinity();
};
RayHit CastRay(const Camera& camera, const Mesh& mesh, int x, int y, double near_m) {
  const Eigen::Vector3d direction((x - camera.cx) / camera.fx, (y - camera.cy) / camera.fy, 1.0);
  RayHit best;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    Eigen::Vector3d p[3];
    for (int k = 0; k < 3; ++k)
      p[k] = camera.cam_from_world * mesh.vertices[mesh.triangles[t][k]].cast<double>();
    const Eigen::Vector3d e1 = p[1] - p[0], e2 = p[2] - p[0];
    const Eigen::Vector3d h = direction.cross(e2);
    const double det = e1.dot(h);
    if (std::abs(det) < 1e-14) continue;
    const Eigen::Vector3d s = -p[0];
    const double u = s.dot(h) / det;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = direction.dot(q) / det;
    if (u < 0 || v < 0 || u + v > 1) continue;
    const double depth = e2.dot(q) / det;  // ray parameter == camera z since direction.z = 1
    if (depth >= near_m && depth < best.depth) best = {static_cast<int>(t), depth};
  }
  return best;
}

Camera FrontCamera(int width = 320, int height = 240) {
  return MakeLookAtCamera("front", width, height, 60.0 * kPi / 180.0, {0, 0, 0}, {0, 0, 1},
                          {0, -1, 0});  // identity pose: camera frame == world frame
}

int CountNonBackground(const RgbImage& image, const PaintOptions& options) {
  int count = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      for (int c = 0; c < 3; ++c)
        if (std::abs(image.at(x, y, c) - options.background[c] * 255.0f) > 1.0f) {
          ++count;
          break;
        }
  return count;
}

TEST(MeshPainter, CubeCoversItsProjectedConvexHull) {
  RandomStream random(41);
  const Camera camera =
      MakeLookAtCamera("c", 640, 480, 50.0 * kPi / 180.0, {0.3, 0.4, 3.0}, {0, 0, 0}, {0, 1, 0});
  for (int trial = 0; trial < 10; ++trial) {
    Mesh mesh;
    const Eigen::Matrix3d rotation =
        ExpRotation(Eigen::Vector3d(random.Normal(), random.Normal(), random.Normal()));
    AddBox(&mesh, Eigen::Vector3d(random.Uniform(-0.3, 0.3), random.Uniform(-0.2, 0.2), 0),
           rotation, Eigen::Vector3d(0.4, 0.3, 0.25));
    std::vector<Eigen::Vector2d> corners;
    for (const auto& v : mesh.vertices) corners.push_back(*camera.Project(v.cast<double>()));
    const double area = ConvexHullArea(corners);
    const MeshRaster raster = RasterizeMesh(camera, mesh.vertices, mesh.triangles);
    EXPECT_NEAR(raster.CountCovered(), area, 0.01 * area) << "trial " << trial;
    // A closed, outward-wound box shows no back faces.
    for (int t : raster.triangle.data)
      if (t >= 0) {
        ASSERT_EQ(raster.back_facing[t], 0);
      }
  }
}

TEST(MeshPainter, SphereCoversItsProjectedDisc) {
  // A sphere of radius r at distance d on the optical axis images as a disc of radius
  // f r / sqrt(d^2 - r^2).
  const Camera camera = FrontCamera(640, 480);
  const double r = 0.5, d = 3.0;
  const Mesh sphere = MakeSphere({0, 0, d}, r, 64, 128);
  const MeshRaster raster = RasterizeMesh(camera, sphere.vertices, sphere.triangles);
  const double radius = camera.fx * r / std::sqrt(d * d - r * r);
  const double area = kPi * radius * radius;
  EXPECT_NEAR(raster.CountCovered(), area, 0.01 * area);
  // The depth at the centre pixel is the sphere's near pole.
  EXPECT_NEAR(raster.depth.at(320, 240), d - r, 2e-3);
  // Scaled camera: the same picture at half size covers a quarter of the pixels.
  const MeshRaster half = RasterizeMesh(camera.Scaled(0.5), sphere.vertices, sphere.triangles);
  EXPECT_NEAR(half.CountCovered(), area / 4, 0.02 * area / 4);
}

TEST(MeshPainter, RasterMatchesRayCasting) {
  RandomStream random(42);
  const Camera camera = FrontCamera(160, 120);
  PaintOptions options;
  options.near_m = 0.05;
  Mesh mesh;
  for (int t = 0; t < 40; ++t) {
    // Random triangles in front, some crossing the near plane or reaching behind the camera.
    const double z_centre = t % 4 == 0 ? 0.3 : random.Uniform(1.0, 4.0);
    const Eigen::Vector3d centre(random.Uniform(-0.6, 0.6) * z_centre,
                                 random.Uniform(-0.4, 0.4) * z_centre, z_centre);
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d offset(random.Uniform(-0.8, 0.8), random.Uniform(-0.8, 0.8),
                                   random.Uniform(-0.8, 0.8));
      mesh.vertices.push_back((centre + offset).cast<float>());
    }
    mesh.triangles.emplace_back(3 * t, 3 * t + 1, 3 * t + 2);
  }
  const MeshRaster raster = RasterizeMesh(camera, mesh.vertices, mesh.triangles, options);
  int mismatched = 0, covered = 0;
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const RayHit hit = CastRay(camera, mesh, x, y, options.near_m);
      if (hit.triangle >= 0) ++covered;
      if (raster.triangle.at(x, y) != hit.triangle) {
        ++mismatched;  // a pixel centre within ~1/256 pixel of an edge or an intersection
        continue;
      }
      if (hit.triangle >= 0) {
        EXPECT_NEAR(raster.depth.at(x, y), hit.depth, 1e-3 * hit.depth);
      }
    }
  }
  EXPECT_GT(covered, camera.width * camera.height / 4);
  EXPECT_LT(covered, camera.width * camera.height);
  EXPECT_LE(mismatched, 20) << "of " << covered << " covered pixels";
  std::printf("ray casting: %d of %d covered pixels differ\n", mismatched, covered);
}

TEST(MeshPainter, ZBufferKeepsTheNearerTriangle) {
  const Camera camera = FrontCamera();
  for (bool near_first : {true, false}) {
    Mesh mesh;
    for (double z : {2.0, 3.0}) {
      const int base = static_cast<int>(mesh.vertices.size());
      mesh.vertices.emplace_back(-z, -z, z);
      mesh.vertices.emplace_back(z, -z, z);
      mesh.vertices.emplace_back(0.0, z, z);
      mesh.triangles.emplace_back(base, base + 1, base + 2);
    }
    if (!near_first) std::swap(mesh.triangles[0], mesh.triangles[1]);
    const int near_index = near_first ? 0 : 1;
    const MeshRaster raster = RasterizeMesh(camera, mesh.vertices, mesh.triangles);
    EXPECT_EQ(raster.triangle.at(160, 120), near_index);
    EXPECT_NEAR(raster.depth.at(160, 120), 2.0, 1e-6);
    // Both triangles have the same image, so the nearer one owns every covered pixel.
    for (int t : raster.triangle.data)
      if (t >= 0) {
        ASSERT_EQ(t, near_index);
      }
  }
}

TEST(MeshPainter, TrianglePartlyBehindTheCameraIsClipped) {
  // A floor triangle 0.5 m below the camera (y down), from 2 m behind to 6 m in front. Its visible
  // part images below the horizon (v > cy); unclipped, the part behind the camera would project
  // above it.
  const Camera camera = FrontCamera();
  PaintOptions options;
  Mesh mesh;
  mesh.vertices = {{-1.0f, 0.5f, -2.0f}, {1.0f, 0.5f, -2.0f}, {0.0f, 0.5f, 6.0f}};
  mesh.triangles = {{0, 1, 2}};
  const MeshRaster raster = RasterizeMesh(camera, mesh.vertices, mesh.triangles, options);
  int covered = 0, reference = 0;
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      if (CastRay(camera, mesh, x, y, options.near_m).triangle >= 0) ++reference;
      if (raster.triangle.at(x, y) < 0) continue;
      ++covered;
      ASSERT_GT(y, camera.cy) << "pixel " << x << "," << y << " above the horizon";
      ASSERT_GE(raster.depth.at(x, y), options.near_m * 0.999);
    }
  }
  EXPECT_GT(covered, 1000);
  EXPECT_NEAR(covered, reference, 0.01 * reference);
  // Wholly behind the camera: nothing.
  mesh.vertices = {{-1.0f, 0.5f, -2.0f}, {1.0f, 0.5f, -2.0f}, {0.0f, 0.5f, -0.1f}};
  EXPECT_EQ(RasterizeMesh(camera, mesh.vertices, mesh.triangles).CountCovered(), 0);
  // Painted with a bone from behind to in front: the bone shows only below the horizon.
  options.joint_radius_px = 0;
  const RgbImage image = PaintMesh(camera, {}, {}, options, {{{0.0, 0.5, -2.0}, {0.0, 0.5, 6.0}}});
  int bone_pixels = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      if (image.at(x, y, 2) != 255) continue;  // bone colour has full blue
      ++bone_pixels;
      ASSERT_GT(y, camera.cy);
    }
  }
  EXPECT_GT(bone_pixels, 100);
}

TEST(MeshPainter, DistortedCameraFollowsTheLens) {
  // Each vertex goes through the lens model: a mesh's coverage tracks the distorted projection
  // of its outline (a fine mesh, so that straight screen edges are close to the curved image).
  Camera camera = FrontCamera(640, 480);
  camera.distortion = {-0.25, 0.05, 0.0, 0.0, 0.0};
  Mesh sphere = MakeSphere({0.6, 0.3, 2.5}, 0.4, 64, 128);
  const MeshRaster raster = RasterizeMesh(camera, sphere.vertices, sphere.triangles);
  // Reference: pixel centres whose undistorted ray hits the sphere.
  int reference = 0;
  const Eigen::Vector3d centre(0.6, 0.3, 2.5);
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector2d n = camera.PixelToNormalized({x, y});
      const Eigen::Vector3d ray = Eigen::Vector3d(n.x(), n.y(), 1.0).normalized();
      const double along = ray.dot(centre);
      if ((centre - along * ray).norm() < 0.4) ++reference;
    }
  }
  EXPECT_NEAR(raster.CountCovered(), reference, 0.015 * reference);
}

TEST(MeshPainter, LensPolynomialDoesNotFoldFarGeometryIntoTheImage) {
  // Strong barrel distortion: r_d = r (1 - 0.5 r^2) stops increasing at r = 1 / sqrt(1.5) and
  // turns negative beyond r = sqrt(2), so a point at r = 1.6 would "project" near the centre on
  // the opposite side.
  Camera camera = FrontCamera(640, 480);
  camera.fx = camera.fy = 300.0;
  camera.distortion = {-0.5, 0.0, 0.0, 0.0, 0.0};
  const double far_x = 1.6;  // r_d = 1.6 (1 - 1.28) = -0.448
  EXPECT_TRUE(camera.InImage(camera.ProjectCamPoint({far_x, 0.0, 1.0})));  // the fold
  Mesh mesh;
  mesh.vertices = {{1.6f, -0.3f, 1.0f}, {2.5f, -0.3f, 1.0f}, {2.0f, 0.4f, 1.0f}};
  mesh.triangles = {{0, 1, 2}};
  EXPECT_EQ(RasterizeMesh(camera, mesh.vertices, mesh.triangles).CountCovered(), 0);
  // Inside the monotonic disc it is drawn.
  mesh.vertices = {{0.2f, -0.1f, 1.0f}, {0.5f, -0.1f, 1.0f}, {0.35f, 0.2f, 1.0f}};
  EXPECT_GT(RasterizeMesh(camera, mesh.vertices, mesh.triangles).CountCovered(), 1000);
}

TEST(MeshPainter, LambertShading) {
  const Camera camera = FrontCamera();
  PaintOptions options;
  options.smooth_shading = false;
  options.colour = {1.0f, 1.0f, 1.0f};
  options.ambient = 0.2f;
  options.diffuse = 0.8f;
  options.light_direction = {0.0, 0.0, -1.0};  // from the camera
  for (double angle_deg : {0.0, 60.0}) {
    Mesh mesh;
    AddBox(&mesh, {0, 0, 3}, AxisRotation(Axis::kY, angle_deg * kPi / 180.0), {0.5, 0.5, 0.01});
    const RgbImage image = PaintMesh(camera, mesh.vertices, mesh.triangles, options);
    const double expected = 255.0 * (0.2 + 0.8 * std::cos(angle_deg * kPi / 180.0));
    EXPECT_NEAR(image.at(160, 120, 0), expected, 1.0) << angle_deg;
  }
  // Reversed winding (inside-out) shows the back colour.
  Mesh mesh;
  AddBox(&mesh, {0, 0, 3}, Eigen::Matrix3d::Identity(), {0.5, 0.5, 0.5});
  for (auto& tri : mesh.triangles) std::swap(tri[1], tri[2]);
  options.back_colour = {0.0f, 1.0f, 0.0f};
  const RgbImage image = PaintMesh(camera, mesh.vertices, mesh.triangles, options);
  EXPECT_EQ(image.at(160, 120, 0), 0);
  EXPECT_GT(image.at(160, 120, 1), 200);
}

TEST(MeshPainter, OrthographicViewsFollowTheirConventions) {
  // A big cube at the origin with small marker cubes at +X, +Y and +Z.
  PaintOptions options;
  options.width = 200;
  options.height = 200;
  options.margin = 0.0;
  options.smooth_shading = false;
  auto marker_centre = [&](const std::string& view, const Eigen::Vector3d& offset) {
    Mesh mesh;
    AddBox(&mesh, {0, 0, 0}, Eigen::Matrix3d::Identity(), {0.3, 0.3, 0.3});
    const int first_marker_triangle = static_cast<int>(mesh.triangles.size());
    AddBox(&mesh, offset, Eigen::Matrix3d::Identity(), {0.1, 0.1, 0.1});
    options.back_colour = options.colour = {1.0f, 1.0f, 1.0f};
    const RgbImage plain = PaintMeshOrthographic(mesh.vertices, mesh.triangles, view, options);
    // Paint the marker distinctively by giving it reversed winding.
    for (std::size_t t = first_marker_triangle; t < mesh.triangles.size(); ++t)
      std::swap(mesh.triangles[t][1], mesh.triangles[t][2]);
    options.back_colour = {0.0f, 0.0f, 1.0f};
    const RgbImage marked = PaintMeshOrthographic(mesh.vertices, mesh.triangles, view, options);
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    int count = 0;
    for (int y = 0; y < marked.height; ++y)
      for (int x = 0; x < marked.width; ++x)
        if (marked.at(x, y, 0) == 0 && marked.at(x, y, 2) > 0 && plain.at(x, y, 0) > 0) {
          sum += Eigen::Vector2d(x, y);
          ++count;
        }
    EXPECT_GT(count, 0) << view;
    return Eigen::Vector2d(sum / std::max(count, 1) - Eigen::Vector2d(99.5, 99.5));
  };
  const Eigen::Vector3d x(0.5, 0, 0), y(0, 0.5, 0), z(0, 0, 0.5);
  EXPECT_GT(marker_centre("front", x).x(), 20);   // +X right
  EXPECT_LT(marker_centre("front", y).y(), -20);  // +Y up
  EXPECT_LT(marker_centre("back", x).x(), -20);   // +X left
  EXPECT_LT(marker_centre("side", z).x(), -20);   // +Z (the front) left
  EXPECT_LT(marker_centre("side", y).y(), -20);
  EXPECT_GT(marker_centre("top", z).y(), 20);  // the front at the bottom
  EXPECT_GT(marker_centre("top", x).x(), 20);
  EXPECT_THROW(PaintMeshOrthographic({}, {}, "diagonal", options), InvalidInputError);
}

TEST(MeshPainter, HumanoidIsTallerThanWideWithArmsDown) {
  const Skeleton skeleton = MakeSampleHumanoid();
  auto boxes_for = [&](const Eigen::VectorXd& frame) {
    JointTransforms transforms;
    ComputeJointTransforms(skeleton, frame, &transforms);
    return MakeBoneBoxes(SkeletonBones(skeleton, transforms), 0.04);
  };
  PaintOptions options;
  options.draw_skeleton = false;
  options.width = 400;
  options.height = 400;
  // Bounding box (width, height) of the painted pixels.
  auto extent = [&](const Mesh& mesh, const std::string& view) {
    const RgbImage image = PaintMeshOrthographic(mesh.vertices, mesh.triangles, view, options);
    int x0 = image.width, x1 = -1, y0 = image.height, y1 = -1;
    for (int yy = 0; yy < image.height; ++yy)
      for (int xx = 0; xx < image.width; ++xx)
        if (image.at(xx, yy, 0) != image.at(0, 0, 0)) {
          x0 = std::min(x0, xx), x1 = std::max(x1, xx), y0 = std::min(y0, yy),
          y1 = std::max(y1, yy);
        }
    return Eigen::Vector2d(x1 - x0 + 1, y1 - y0 + 1);
  };
  Eigen::VectorXd frame = skeleton.RestFrame();
  const Eigen::Vector2d t_pose = extent(boxes_for(frame), "front");
  EXPECT_NEAR(t_pose.x() / t_pose.y(), 1.0, 0.2);  // arm span ~ height
  // Arms down: the left arm (+X) turns -90 degrees about Z, the right one +90.
  frame[*skeleton.FindChannel(skeleton.JointIndex("lhumerus"), DofType::kRz)] = -kPi / 2;
  frame[*skeleton.FindChannel(skeleton.JointIndex("rhumerus"), DofType::kRz)] = kPi / 2;
  const Mesh arms_down = boxes_for(frame);
  const Eigen::Vector2d front = extent(arms_down, "front");
  const Eigen::Vector2d side = extent(arms_down, "side");
  EXPECT_GT(front.y() / front.x(), 2.5);
  EXPECT_LT(side.x(), front.x());  // thinner from the side than from the front
  EXPECT_GT(side.y() / side.x(), 3.0);
}

TEST(MeshPainter, SkeletonBonesJoinJointsToTheirTips) {
  const Skeleton skeleton = MakeSampleHumanoid();
  Eigen::VectorXd frame = skeleton.RestFrame();
  frame[*skeleton.FindChannel(skeleton.JointIndex("lfemur"), DofType::kRx)] = -0.5;
  JointTransforms transforms;
  ComputeJointTransforms(skeleton, frame, &transforms);
  const std::vector<WorldSegment> bones = SkeletonBones(skeleton, transforms);
  std::size_t expected = 0;
  for (int j = 0; j < skeleton.NumJoints(); ++j)
    for (const Eigen::Vector3d& tip : skeleton.BoneTips(j)) expected += tip.norm() > 1e-9;
  EXPECT_EQ(bones.size(), expected);
  // The left thigh runs from the femur's origin to the tibia's origin.
  const Eigen::Vector3d hip = transforms[skeleton.JointIndex("lfemur")].translation();
  const Eigen::Vector3d knee = transforms[skeleton.JointIndex("ltibia")].translation();
  bool found = false;
  for (const auto& [a, b] : bones) found = found || ((a - hip).norm() < 1e-12 && (b - knee).norm() < 1e-12);
  EXPECT_TRUE(found);
  transforms.pop_back();
  EXPECT_THROW(SkeletonBones(skeleton, transforms), InvalidInputError);
}

TEST(MeshPainter, BadInputThrows) {
  const Camera camera = FrontCamera();
  Mesh mesh;
  AddBox(&mesh, {0, 0, 3}, Eigen::Matrix3d::Identity(), {0.5, 0.5, 0.5});
  Mesh bad = mesh;
  bad.triangles[5][1] = 8;
  try {
    RasterizeMesh(camera, bad.vertices, bad.triangles);
    ADD_FAILURE();
  } catch (const InvalidInputError& error) {
    EXPECT_NE(std::string(error.what()).find("triangle 5"), std::string::npos) << error.what();
  }
  bad = mesh;
  bad.vertices[3].y() = std::nanf("");
  EXPECT_THROW(PaintMesh(camera, bad.vertices, bad.triangles), InvalidInputError);
  EXPECT_THROW(PaintMeshOrthographic(bad.vertices, bad.triangles, "front"), InvalidInputError);
  PaintOptions options;
  options.near_m = 0.0;
  EXPECT_THROW(PaintMesh(camera, mesh.vertices, mesh.triangles, options), InvalidInputError);
  std::string problem;
  EXPECT_FALSE(options.Check(&problem));
  EXPECT_NE(problem.find("near_m"), std::string::npos);
  EXPECT_TRUE(PaintOptions().Check());
  Camera broken = camera;
  broken.fx = 0;
  EXPECT_THROW(PaintMesh(broken, mesh.vertices, mesh.triangles), InvalidInputError);
  // Empty scenes paint the background.
  const RgbImage empty = PaintMeshOrthographic({}, {}, "front", PaintOptions());
  EXPECT_EQ(CountNonBackground(empty, PaintOptions()), 0);
}

// Writes a preview of a posed humanoid (bone boxes, skeleton on top) through a distorted camera,
// beside its front orthographic view, to $MARKERLESS_PREVIEW_PNG (or the test's temp folder).
TEST(MeshPainter, WritesAPreviewOfAPosedBody) {
  const Skeleton skeleton = MakeSampleHumanoid();
  Eigen::VectorXd frame = skeleton.RestFrame();
  auto set = [&](const char* joint, DofType type, double degrees) {
    frame[*skeleton.FindChannel(skeleton.JointIndex(joint), type)] = degrees * kPi / 180.0;
  };
  set("root", DofType::kRy, 30);
  set("lhumerus", DofType::kRz, -70);
  set("rhumerus", DofType::kRz, 60);
  set("rhumerus", DofType::kRy, -40);
  set("rradius", DofType::kRy, 80);
  set("lfemur", DofType::kRx, -35);
  set("ltibia", DofType::kRx, 50);
  set("rfemur", DofType::kRx, 20);
  JointTransforms transforms;
  ComputeJointTransforms(skeleton, frame, &transforms);
  const std::vector<WorldSegment> bones = SkeletonBones(skeleton, transforms);
  Mesh body = MakeBoneBoxes(bones, 0.05);
  const Mesh head = MakeSphere(transforms[skeleton.JointIndex("head")] * Eigen::Vector3d(0, 0.1, 0),
                               0.11, 16, 32);
  for (const auto& tri : head.triangles)
    body.triangles.push_back(tri +
                             Eigen::Vector3i::Constant(static_cast<int>(body.vertices.size())));
  body.vertices.insert(body.vertices.end(), head.vertices.begin(), head.vertices.end());
  // A floor tile under the feet, for the perspective view.
  Mesh scene = body;
  const int floor = static_cast<int>(scene.vertices.size());
  scene.vertices.insert(
      scene.vertices.end(),
      {{-1.2f, -1.0f, -1.2f}, {1.2f, -1.0f, -1.2f}, {1.2f, -1.0f, 1.2f}, {-1.2f, -1.0f, 1.2f}});
  scene.triangles.insert(scene.triangles.end(),
                         {{floor, floor + 2, floor + 1}, {floor, floor + 3, floor + 2}});

  Camera camera = MakeLookAtCamera("preview", 480, 480, 55.0 * kPi / 180.0, {1.1, 0.5, 2.3},
                                   {0, -0.1, 0}, {0, 1, 0});
  camera.distortion = {-0.12, 0.02, 0.0, 0.0, 0.0};
  PaintOptions options;
  options.width = 320;
  options.height = 480;
  options.smooth_shading = false;  // boxes have flat faces
  std::vector<RgbImage> panels;
  panels.push_back(PaintMesh(camera, scene.vertices, scene.triangles, options, bones));
  for (const char* view : {"front", "side"})
    panels.push_back(PaintMeshOrthographic(body.vertices, body.triangles, view, options, bones));
  int total_width = 0;
  for (const RgbImage& panel : panels) {
    EXPECT_GT(CountNonBackground(panel, options), 15000);
    total_width += panel.width;
  }
  RgbImage all(total_width, 480);
  int x0 = 0;
  for (const RgbImage& panel : panels) {
    for (int y = 0; y < 480; ++y)
      for (int x = 0; x < panel.width; ++x)
        for (int c = 0; c < 3; ++c) all.at(x0 + x, y, c) = panel.at(x, y, c);
    x0 += panel.width;
  }
  const char* target = std::getenv("MARKERLESS_PREVIEW_PNG");
  const std::filesystem::path path =
      target ? std::filesystem::path(target) : testing::MakeTempDir() / "preview.png";
  WritePng(path, all);
  EXPECT_EQ(ReadImageRgb(path), all);
  std::printf("preview: %s\n", path.string().c_str());
}


// A posed procedural body (~10.7k vertices) of the sample humanoid; pose 0 is the rest pose.
Mesh PosedProceduralBody(int pose) {
  static const SkinningModel* model = new SkinningModel(MakeProceduralBody(MakeSampleHumanoid()));
  SkinningScratch scratch(*model);
  RandomStream random(7, pose);
  PoseSkin(*model,
           pose == 0 ? model->skeleton().RestFrame()
                     : RandomFrameWithinLimits(model->skeleton(), &random, 0.5),
           &scratch);
  return {scratch.vertices, model->triangles()};
}

Eigen::Vector3d Centroid(const Mesh& mesh) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3f& v : mesh.vertices) centroid += v.cast<double>();
  return centroid / static_cast<double>(mesh.vertices.size());
}

void ExpectSameRaster(const MeshRaster& actual, const MeshRaster& expected,
                      const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_TRUE(actual.depth == expected.depth);  // bit for bit (infinity where empty)
  EXPECT_TRUE(actual.triangle == expected.triangle);
  EXPECT_TRUE(actual.normal == expected.normal);
  EXPECT_EQ(actual.back_facing, expected.back_facing);
  EXPECT_TRUE(actual.depth.IsConsistent() && actual.triangle.IsConsistent() &&
              actual.normal.IsConsistent());
}

// One raster and scratch reused through cameras of different sizes, distortion, clipping
// (a camera close to the body and one inside it), options and poses, with a failed call in
// between, gives bit for bit what a fresh raster and scratch give, and what the
// value-returning function gives.
TEST(MeshPainter, ReusedRasterAndScratchMatchFreshOnes) {
  struct Case {
    std::string name;
    Camera camera;
    int pose = 0;
    bool smooth = true;
    double near_m = 0.01;
  };
  std::vector<Mesh> bodies = {PosedProceduralBody(0), PosedProceduralBody(1),
                              PosedProceduralBody(2)};
  const Eigen::Vector3d centre = Centroid(bodies[0]);
  std::vector<Case> cases;
  for (int k = 0; k < 3; ++k) {
    const double angle = 2.0 * kPi * k / 3;
    cases.push_back({"ring" + std::to_string(k),
                     MakeLookAtCamera("ring", 640, 480, kPi / 3,
                                      centre + Eigen::Vector3d(3 * std::sin(angle), 0.5,
                                                               3 * std::cos(angle)),
                                      centre, {0, 1, 0}),
                     k});
  }
  cases.push_back({"ring0 flat", cases[0].camera, 0, false});
  // Aimed at the body it draws (pose 1's root may stand up to 0.5 m from pose 0's).
  const Eigen::Vector3d centre1 = Centroid(bodies[1]);
  cases.push_back({"close", MakeLookAtCamera("close", 320, 240, kPi / 2,
                                             centre1 + Eigen::Vector3d(0.15, 0.2, 0.25), centre1,
                                             {0, 1, 0}), 1});
  cases.push_back({"inside", MakeLookAtCamera("inside", 200, 150, kPi / 2, centre,
                                              centre + Eigen::Vector3d(0.1, 0.2, 1), {0, 1, 0}),
                   2, true, 0.05});
  Camera distorted = MakeLookAtCamera("distorted", 400, 300, 1.9,
                                      centre + Eigen::Vector3d(1.0, 0.2, 1.2), centre, {0, 1, 0});
  distorted.distortion = {-0.25, 0.05, 0.001, -0.002, 0.01};
  cases.push_back({"distorted", distorted, 1});
  cases.push_back({"ring1 again", cases[1].camera, 1});
  cases.push_back({"1x1", MakeLookAtCamera("tiny", 1, 1, kPi / 3,
                                           centre + Eigen::Vector3d(0, 0, 3), centre, {0, 1, 0})});
  cases.push_back({"ring2 again", cases[2].camera, 2});

  MeshRaster reused;  // starts with stale contents of another size
  reused.depth = FloatImage(7, 5, 3.0f);
  reused.triangle = Int32Image(7, 5, 99);
  reused.normal = Image<float, 3>(7, 5, 1.0f);
  reused.back_facing.assign(3, 1);
  MeshRasterScratch scratch;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    PaintOptions options;
    options.smooth_shading = c.smooth;
    options.near_m = c.near_m;
    const Mesh& body = bodies[c.pose];
    RasterizeMesh(c.camera, body.vertices, body.triangles, options, &reused, &scratch);
    MeshRaster fresh;
    MeshRasterScratch fresh_scratch;
    RasterizeMesh(c.camera, body.vertices, body.triangles, options, &fresh, &fresh_scratch);
    ExpectSameRaster(reused, fresh, c.name);
    ExpectSameRaster(RasterizeMesh(c.camera, body.vertices, body.triangles, options), fresh,
                     c.name + " (value-returning)");
    EXPECT_EQ(reused.depth.width, c.camera.width);
    EXPECT_EQ(reused.depth.height, c.camera.height);
    if (c.camera.width > 1) {
      EXPECT_GT(reused.CountCovered(), 1000) << c.name;
    }
    if (i == 4) {  // a call that fails validation leaves the scratch usable
      Mesh bad = body;
      bad.vertices[5].y() = std::numeric_limits<float>::quiet_NaN();
      EXPECT_THROW(RasterizeMesh(c.camera, bad.vertices, bad.triangles, options, &reused,
                                 &scratch),
                   InvalidInputError);
    }
  }
}

// After a first call at a size, a call at that size through another camera (and another pose)
// reuses every buffer: the raster's data stay where they are, and nothing is allocated.
TEST(MeshPainter, SecondCallAtTheSameSizeAllocatesNothing) {
  const Mesh rest = PosedProceduralBody(0), posed = PosedProceduralBody(3);
  const Eigen::Vector3d centre = Centroid(rest);
  const Camera front = MakeLookAtCamera("front", 640, 480, kPi / 3,
                                        centre + Eigen::Vector3d(0, 0.5, 3), centre, {0, 1, 0});
  Camera side = MakeLookAtCamera("side", 640, 480, kPi / 3, centre + Eigen::Vector3d(2.5, 0.3, 0),
                                 centre, {0, 1, 0});
  side.distortion = {-0.1, 0.01, 0.0, 0.0, 0.0};
  const PaintOptions options;
  MeshRaster raster;
  MeshRasterScratch scratch;
  RasterizeMesh(front, rest.vertices, rest.triangles, options, &raster, &scratch);
  RasterizeMesh(side, posed.vertices, posed.triangles, options, &raster, &scratch);
  const void* data[4] = {raster.depth.data.data(), raster.triangle.data.data(),
                         raster.normal.data.data(), raster.back_facing.data()};
  const std::size_t capacity[4] = {raster.depth.data.capacity(), raster.triangle.data.capacity(),
                                   raster.normal.data.capacity(), raster.back_facing.capacity()};
  {
    // The counter sees both operator new calls (the vector and its buffer), once each.
    const testing::AllocationCountScope probe_scope;
    auto probe = std::make_unique<std::vector<int>>(1000);
    EXPECT_EQ(probe_scope.count(), 2);
  }
  long allocations = 0;
  {
    const testing::AllocationCountScope scope;
    RasterizeMesh(front, posed.vertices, posed.triangles, options, &raster, &scratch);
    RasterizeMesh(side, rest.vertices, rest.triangles, options, &raster, &scratch);
    allocations = scope.count();
  }
  EXPECT_EQ(raster.depth.data.data(), data[0]);
  EXPECT_EQ(raster.triangle.data.data(), data[1]);
  EXPECT_EQ(raster.normal.data.data(), data[2]);
  EXPECT_EQ(raster.back_facing.data(), data[3]);
  EXPECT_EQ(raster.depth.data.capacity(), capacity[0]);
  EXPECT_EQ(raster.triangle.data.capacity(), capacity[1]);
  EXPECT_EQ(raster.normal.data.capacity(), capacity[2]);
  EXPECT_EQ(raster.back_facing.capacity(), capacity[3]);
  EXPECT_GT(raster.CountCovered(), 1000);
  EXPECT_EQ(allocations, 0);  // operator new in every build, malloc too where CountsMalloc()
}

}  // namespace
}  // namespace markerless
