#include "markerless/synth/actor_renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "markerless/body/body_builders.h"
#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/render/mesh_painter.h"
#include "markerless/render/triangle_rasterizer.h"
#include "markerless/util/error.h"

namespace markerless {

namespace {

constexpr int kNormalTableBits = 12;
constexpr int kNormalTableSize = 1 << kNormalTableBits;
static_assert(kNormalTableSize == 4096, "matches ActorFrameRenderer::normal_table_");
constexpr int kNormalsPerDraw = 64 / kNormalTableBits;  // 5 table indices per 64-bit draw

ClothingPart ClothingOfBodyPart(BodyPart part) {
  switch (part) {
    case BodyPart::kNeck:
    case BodyPart::kHead:
    case BodyPart::kForearm:
    case BodyPart::kHand:
    case BodyPart::kFingers:
      return ClothingPart::kSkin;
    case BodyPart::kPelvis:
    case BodyPart::kThigh:
    case BodyPart::kShank:
      return ClothingPart::kTrousers;
    case BodyPart::kFoot:
    case BodyPart::kToes:
      return ClothingPart::kShoes;
    case BodyPart::kTorso:
    case BodyPart::kChest:
    case BodyPart::kClavicle:
    case BodyPart::kUpperArm:
    case BodyPart::kUnknown:
      return ClothingPart::kShirt;
  }
  return ClothingPart::kShirt;
}

// Standard normal quantile Phi^-1(p), Phi(z) = erfc(-z / sqrt(2)) / 2, by bisection (setup only).
double NormalQuantile(double p) {
  double low = -12.0, high = 12.0;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (low + high);
    if (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p) {
      low = mid;
    } else {
      high = mid;
    }
  }
  return 0.5 * (low + high);
}

// Taps k[0..r] of a normalised Gaussian, r = ceil(3 sigma): sum over -r..r of k[|i|] = 1.
std::vector<float> GaussianKernel(double sigma) {
  if (!(sigma > 0.0)) return {1.0f};
  const int radius = std::max(1, static_cast<int>(std::ceil(3.0 * sigma)));
  std::vector<double> taps(radius + 1);
  double sum = 0.0;
  for (int i = 0; i <= radius; ++i) {
    taps[i] = std::exp(-0.5 * i * i / (sigma * sigma));
    sum += i == 0 ? taps[i] : 2.0 * taps[i];
  }
  std::vector<float> kernel(radius + 1);
  for (int i = 0; i <= radius; ++i) kernel[i] = static_cast<float>(taps[i] / sum);
  return kernel;
}

// Separable Gaussian of an interleaved image with C channels (width x height), edge pixels
// repeated: out(x) = sum_i k[|i|] in(clamp(x + i)) along x, then along y. *tmp is scratch.
template <int C>
void BlurImage(const std::vector<float>& kernel, int width, int height, std::vector<float>* image,
               std::vector<float>* tmp) {
  const int radius = static_cast<int>(kernel.size()) - 1;
  if (radius == 0 || width == 0 || height == 0) return;
  tmp->resize(image->size());
  const float* k = kernel.data();
  const std::size_t row_size = static_cast<std::size_t>(width) * C;
  // Along x: image -> tmp.
  for (int y = 0; y < height; ++y) {
    const float* in = image->data() + y * row_size;
    float* out = tmp->data() + y * row_size;
    auto clamped = [&](int x, int i) {
      float sum = k[0] * in[x * C + i];
      for (int r = 1; r <= radius; ++r) {
        const int a = std::max(0, x - r), b = std::min(width - 1, x + r);
        sum += k[r] * (in[a * C + i] + in[b * C + i]);
      }
      return sum;
    };
    const int inner_begin = std::min(radius, width), inner_end = std::max(inner_begin, width - radius);
    for (int x = 0; x < inner_begin; ++x)
      for (int i = 0; i < C; ++i) out[x * C + i] = clamped(x, i);
    for (std::size_t j = static_cast<std::size_t>(inner_begin) * C;
         j < static_cast<std::size_t>(inner_end) * C; ++j) {
      float sum = k[0] * in[j];
      for (int r = 1; r <= radius; ++r) sum += k[r] * (in[j - r * C] + in[j + r * C]);
      out[j] = sum;
    }
    for (int x = inner_end; x < width; ++x)
      for (int i = 0; i < C; ++i) out[x * C + i] = clamped(x, i);
  }
  // Along y: tmp -> image, whole rows at a time.
  for (int y = 0; y < height; ++y) {
    float* out = image->data() + y * row_size;
    const float* centre = tmp->data() + y * row_size;
    for (std::size_t j = 0; j < row_size; ++j) out[j] = k[0] * centre[j];
    for (int r = 1; r <= radius; ++r) {
      const float* above = tmp->data() + std::max(0, y - r) * row_size;
      const float* below = tmp->data() + std::min(height - 1, y + r) * row_size;
      const float weight = k[r];
      for (std::size_t j = 0; j < row_size; ++j) out[j] += weight * (above[j] + below[j]);
    }
  }
}

// Any two unit vectors completing `up` to an orthonormal basis of the floor.
void FloorAxes(const Eigen::Vector3d& up, Eigen::Vector3d* e1, Eigen::Vector3d* e2) {
  const Eigen::Vector3d seed =
      std::abs(up.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  *e1 = (seed - seed.dot(up) * up).normalized();
  *e2 = up.cross(*e1);
}

// The actor's shadow on the floor: coverage of the light-projected triangles, blurred; cell
// (i, j) has its centre at floor coordinates (u0 + i cell, v0 + j cell) along (e1, e2).
struct ShadowMap {
  Eigen::Vector3f e1 = Eigen::Vector3f::UnitX(), e2 = Eigen::Vector3f::UnitZ();
  float u0 = 0.0f, v0 = 0.0f, inverse_cell = 1.0f;
  int nx = 0, ny = 0;
  std::vector<float> values;  // nx * ny, row j = v index, in [0, 1]

  float At(int i, int j) const {
    return i >= 0 && j >= 0 && i < nx && j < ny ? values[static_cast<std::size_t>(j) * nx + i] : 0.0f;
  }
  // Bilinear sample at a floor point (world frame); 0 outside the grid.
  float Sample(const float* p) const {
    const float u = (e1.x() * p[0] + e1.y() * p[1] + e1.z() * p[2] - u0) * inverse_cell;
    const float v = (e2.x() * p[0] + e2.y() * p[1] + e2.z() * p[2] - v0) * inverse_cell;
    if (!(u > -1.0f && v > -1.0f && u < static_cast<float>(nx) && v < static_cast<float>(ny)))
      return 0.0f;
    const int i = static_cast<int>(std::floor(u)), j = static_cast<int>(std::floor(v));
    const float fu = u - static_cast<float>(i), fv = v - static_cast<float>(j);
    return (1.0f - fv) * ((1.0f - fu) * At(i, j) + fu * At(i + 1, j)) +
           fv * ((1.0f - fu) * At(i, j + 1) + fu * At(i + 1, j + 1));
  }
};

// Fills *map (reusing its storage) from the posed mesh; *projected and *tmp are scratch.
void BuildShadowMap(std::span<const Eigen::Vector3f> vertices,
                    const std::vector<Eigen::Vector3i>& triangles, const Eigen::Vector3d& up,
                    const Eigen::Vector3d& light, double softness_m, ShadowMap* map,
                    std::vector<Eigen::Vector2d>* projected, std::vector<float>* tmp) {
  Eigen::Vector3d e1, e2;
  FloorAxes(up, &e1, &e2);
  map->e1 = e1.cast<float>();
  map->e2 = e2.cast<float>();
  map->nx = map->ny = 0;
  map->values.clear();
  // x' = x - ((up . x) / (up . l)) l, in floor coordinates (u, v) = (x' . e1, x' . e2).
  const double up_dot_light = up.dot(light);
  const double lu = light.dot(e1) / up_dot_light, lv = light.dot(e2) / up_dot_light;
  projected->resize(vertices.size());
  Eigen::Vector2d low = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d high = -low;
  for (std::size_t v = 0; v < vertices.size(); ++v) {
    const Eigen::Vector3d x = vertices[v].cast<double>();
    const double h = up.dot(x);
    (*projected)[v] = {x.dot(e1) - h * lu, x.dot(e2) - h * lv};
    low = low.cwiseMin((*projected)[v]);
    high = high.cwiseMax((*projected)[v]);
  }
  if (!(low.x() <= high.x())) return;
  // Cells of a third of the softness (0.5 .. 2 cm), coarser if the area would need > 2000^2.
  double cell = softness_m > 0.0 ? std::clamp(softness_m / 3.0, 0.005, 0.02) : 0.01;
  const double margin = 3.0 * softness_m;
  const Eigen::Vector2d extent = (high - low).array() + 2.0 * margin;
  cell = std::max(cell, extent.maxCoeff() / 2000.0);
  const double pad = margin + 2.0 * cell;
  map->nx = static_cast<int>(std::ceil((high.x() - low.x() + 2.0 * pad) / cell)) + 1;
  map->ny = static_cast<int>(std::ceil((high.y() - low.y() + 2.0 * pad) / cell)) + 1;
  const double u0 = low.x() - pad, v0 = low.y() - pad;
  map->u0 = static_cast<float>(u0);
  map->v0 = static_cast<float>(v0);
  map->inverse_cell = static_cast<float>(1.0 / cell);
  map->values.assign(static_cast<std::size_t>(map->nx) * map->ny, 0.0f);
  auto grid = [&](int v) {
    return Eigen::Vector2d(((*projected)[v].x() - u0) / cell, ((*projected)[v].y() - v0) / cell);
  };
  const int nx = map->nx, ny = map->ny;
  float* values = map->values.data();
  for (const Eigen::Vector3i& t : triangles) {
    RasterizeTriangle(grid(t[0]), grid(t[1]), grid(t[2]), nx, ny,
                      [&](int x, int y, double, double, double) {
                        values[static_cast<std::size_t>(y) * nx + x] = 1.0f;
                      });
  }
  if (softness_m > 0.0) BlurImage<1>(GaussianKernel(softness_m / cell), nx, ny, &map->values, tmp);
}

// Per-thread buffers reused from call to call (they grow, never shrink), so that a warm thread
// allocates nothing big per frame. Only ever used within one call on its own thread.
struct RenderScratch {
  MeshRaster raster;
  MeshRasterScratch raster_scratch;
  std::vector<float> composite, tmp;
  ShadowMap shadow;
  std::vector<Eigen::Vector2d> projected;
  std::optional<SilhouetteRenderer> silhouette;
};

RenderScratch& ThreadScratch() {
  thread_local RenderScratch scratch;
  return scratch;
}

bool IsFiniteNonNegative(double value) { return std::isfinite(value) && value >= 0.0; }

}  // namespace

const char* ClothingPartName(ClothingPart part) {
  switch (part) {
    case ClothingPart::kSkin: return "skin";
    case ClothingPart::kHair: return "hair";
    case ClothingPart::kShirt: return "shirt";
    case ClothingPart::kTrousers: return "trousers";
    case ClothingPart::kShoes: return "shoes";
  }
  return "unknown";
}

const Eigen::Vector3f& ActorAppearance::Albedo(ClothingPart part) const {
  switch (part) {
    case ClothingPart::kSkin: return skin;
    case ClothingPart::kHair: return hair;
    case ClothingPart::kShirt: return shirt;
    case ClothingPart::kTrousers: return trousers;
    case ClothingPart::kShoes: return shoes;
  }
  return shirt;
}

bool FrameRenderOptions::Check(const Eigen::Vector3d& world_up, std::string* problem) const {
  auto fail = [&](const std::string& what) {
    if (problem) *problem = what;
    return false;
  };
  const ActorAppearance& a = appearance;
  for (const Eigen::Vector3f* c : {&a.skin, &a.shirt, &a.trousers, &a.shoes, &a.hair}) {
    if (!c->allFinite() || c->minCoeff() < 0.0f)
      return fail(fmt::format("albedo ({}, {}, {}) must be finite and >= 0", c->x(), c->y(), c->z()));
  }
  if (!(a.texture_amplitude >= 0.0 && a.texture_amplitude < 1.0))
    return fail(fmt::format("texture_amplitude = {} must be in [0, 1)", a.texture_amplitude));
  if (!a.light_direction_world.allFinite() || !(a.light_direction_world.norm() > 0.0))
    return fail("light_direction_world must be finite and non-zero");
  if (!IsFiniteNonNegative(a.ambient) || !IsFiniteNonNegative(a.diffuse))
    return fail(fmt::format("ambient = {} and diffuse = {} must be >= 0", a.ambient, a.diffuse));
  if (!(shadows.strength >= 0.0 && shadows.strength <= 1.0))
    return fail(fmt::format("shadow strength = {} must be in [0, 1]", shadows.strength));
  if (!(shadows.softness_m >= 0.0 && shadows.softness_m <= 1.0))
    return fail(fmt::format("shadow softness_m = {} must be in [0, 1] m", shadows.softness_m));
  if (shadows.enabled) {
    const double elevation = world_up.dot(a.light_direction_world.normalized());
    if (!(elevation >= 0.05))
      return fail(fmt::format("the light must be above the horizon for shadows (world_up . l = {})",
                              elevation));
  }
  if (!IsFiniteNonNegative(sensor.noise_sigma))
    return fail(fmt::format("noise_sigma = {} must be >= 0", sensor.noise_sigma));
  if (!(sensor.gain_flicker_sigma >= 0.0 && sensor.gain_flicker_sigma < 1.0))
    return fail(fmt::format("gain_flicker_sigma = {} must be in [0, 1)", sensor.gain_flicker_sigma));
  if (!(sensor.blur_sigma_px >= 0.0 && sensor.blur_sigma_px <= 50.0))
    return fail(fmt::format("blur_sigma_px = {} must be in [0, 50]", sensor.blur_sigma_px));
  if (!(std::isfinite(near_m) && near_m > 0.0))
    return fail(fmt::format("near_m = {} must be > 0", near_m));
  return true;
}

std::vector<ClothingPart> ClassifyClothing(const BodyModel& body) {
  const Skeleton& skeleton = body.skeleton;
  const SkinMesh& skin = body.skin;
  skin.Validate(skeleton.NumJoints());
  const int num_joints = skeleton.NumJoints();
  std::vector<BodyPart> joint_part(num_joints);
  for (int j = 0; j < num_joints; ++j) joint_part[j] = BodyPartOfJoint(skeleton, j);

  // Dominant joint per triangle: the largest sum of its vertices' weights (ties: lower index).
  std::vector<BodyPart> triangle_part(skin.triangles.size(), BodyPart::kUnknown);
  std::vector<float> sum(num_joints, 0.0f);
  std::vector<int> touched;
  for (std::size_t t = 0; t < skin.triangles.size(); ++t) {
    touched.clear();
    for (int k = 0; k < 3; ++k) {
      const int v = skin.triangles[t][k];
      for (int e = skin.weights.offsets[v]; e < skin.weights.offsets[v + 1]; ++e) {
        const int j = skin.weights.joints[e];
        if (sum[j] == 0.0f) touched.push_back(j);
        sum[j] += skin.weights.weights[e];
      }
    }
    int best = -1;
    for (int j : touched) {
      if (best < 0 || sum[j] > sum[best] || (sum[j] == sum[best] && j < best)) best = j;
    }
    for (int j : touched) sum[j] = 0.0f;
    if (best >= 0) triangle_part[t] = joint_part[best];
  }

  std::vector<ClothingPart> parts(skin.triangles.size());
  for (std::size_t t = 0; t < parts.size(); ++t) parts[t] = ClothingOfBodyPart(triangle_part[t]);

  // Hair on the head triangles: the top of the head along the root-to-head axis and its back.
  std::optional<int> head = FindJointByCanonicalName(skeleton, "skullbase");
  for (int j = 0; j < num_joints && !head; ++j)
    if (joint_part[j] == BodyPart::kHead) head = j;
  if (!head || *head == 0) return parts;
  const Eigen::VectorXd bind =
      body.bind_frame.size() == skeleton.NumChannels() ? body.bind_frame : skeleton.RestFrame();
  JointTransforms world_from_joint;
  ComputeJointTransforms(skeleton, bind, &world_from_joint);
  const Eigen::Vector3d head_origin = world_from_joint[*head].translation();
  const Eigen::Vector3d axis_vector = head_origin - world_from_joint[0].translation();
  if (!(axis_vector.norm() > 1e-6)) return parts;
  const Eigen::Vector3d axis = axis_vector.normalized();
  std::optional<Eigen::Vector3d> forward;
  for (const auto& [left, right] : {std::pair{"l_shoulder", "r_shoulder"}, std::pair{"l_hip", "r_hip"}}) {
    const std::optional<int> l = FindJointByCanonicalName(skeleton, left);
    const std::optional<int> r = FindJointByCanonicalName(skeleton, right);
    if (!l || !r) continue;
    Eigen::Vector3d side = world_from_joint[*l].translation() - world_from_joint[*r].translation();
    side -= side.dot(axis) * axis;
    if (side.norm() > 1e-6) {
      forward = side.normalized().cross(axis);  // left x up = front (+X x +Y = +Z)
      break;
    }
  }
  double s_low = std::numeric_limits<double>::infinity(), s_high = -s_low;
  double f_low = s_low, f_high = -s_low;
  bool any = false;
  for (std::size_t t = 0; t < parts.size(); ++t) {
    if (triangle_part[t] != BodyPart::kHead) continue;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d d = skin.vertices[skin.triangles[t][k]].cast<double>() - head_origin;
      s_low = std::min(s_low, d.dot(axis));
      s_high = std::max(s_high, d.dot(axis));
      if (forward) {
        f_low = std::min(f_low, d.dot(*forward));
        f_high = std::max(f_high, d.dot(*forward));
      }
      any = true;
    }
  }
  if (!any || !(s_high - s_low > 1e-6)) return parts;
  const double f_mid = 0.5 * (f_low + f_high), f_radius = 0.5 * (f_high - f_low);
  for (std::size_t t = 0; t < parts.size(); ++t) {
    if (triangle_part[t] != BodyPart::kHead) continue;
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) centroid += skin.vertices[skin.triangles[t][k]].cast<double>();
    const Eigen::Vector3d d = centroid / 3.0 - head_origin;
    const double height = (d.dot(axis) - s_low) / (s_high - s_low);  // 0 bottom .. 1 top
    const bool back = forward && f_radius > 1e-6 && (d.dot(*forward) - f_mid) < -0.25 * f_radius;
    if (height > 0.78 || (height > 0.3 && back)) parts[t] = ClothingPart::kHair;
  }
  return parts;
}

ActorFrameRenderer::ActorFrameRenderer(const BodyModel& body, const Rig& rig,
                                       const Backdrop& backdrop, const Eigen::Vector3d& world_up,
                                       FrameRenderOptions options)
    : rig_(rig), backdrop_(&backdrop), options_(std::move(options)) {
  MARKERLESS_CHECK(world_up.allFinite() && std::abs(world_up.norm() - 1.0) < 1e-3,
                   "world_up ({}, {}, {}) must be a unit vector", world_up.x(), world_up.y(),
                   world_up.z());
  world_up_ = world_up.normalized();
  std::string problem;
  MARKERLESS_CHECK(options_.Check(world_up_, &problem), "FrameRenderOptions: {}", problem);
  rig_.Validate();
  MARKERLESS_CHECK(backdrop.NumCameras() >= rig_.NumCameras(),
                   "the backdrop has {} cameras, the rig {}", backdrop.NumCameras(),
                   rig_.NumCameras());
  body.skin.Validate(body.skeleton.NumJoints());
  num_vertices_ = body.skin.NumVertices();
  triangles_ = body.skin.triangles;
  closed_mesh_ = IsClosedOrientedMesh(triangles_);
  triangle_parts_ = ClassifyClothing(body);
  const ActorAppearance& appearance = options_.appearance;
  triangle_albedo_.resize(triangles_.size());
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    // u uniform in [-1, 1) from the top 24 bits of the hash.
    const std::uint64_t hash = MixSeed(MixSeed(appearance.texture_seed) ^ static_cast<std::uint64_t>(t));
    const double u = static_cast<double>(hash >> 40) / static_cast<double>(1 << 23) - 1.0;
    const float grain = static_cast<float>(1.0 + appearance.texture_amplitude * u);
    triangle_albedo_[t] = appearance.Albedo(triangle_parts_[t]) * grain;
  }
  blur_kernel_ = GaussianKernel(options_.sensor.blur_sigma_px);
  // Quantiles at the cell midpoints, rescaled so the table has exactly unit variance.
  std::array<double, kNormalTableSize> quantile;
  double variance = 0.0;
  for (int i = 0; i < kNormalTableSize; ++i) {
    quantile[i] = NormalQuantile((i + 0.5) / kNormalTableSize);
    variance += quantile[i] * quantile[i];
  }
  const double scale = 1.0 / std::sqrt(variance / kNormalTableSize);
  for (int i = 0; i < kNormalTableSize; ++i) normal_table_[i] = static_cast<float>(quantile[i] * scale);
}

void ActorFrameRenderer::Finish(const std::vector<float>& composite, int width, int height,
                                double global_gain, RandomStream& random,
                                RgbImage* colour) const {
  MARKERLESS_CHECK(std::isfinite(global_gain) && global_gain >= 0.0,
                   "global_gain = {} must be finite and >= 0", global_gain);
  const double flicker = 1.0 + options_.sensor.gain_flicker_sigma * random.Normal();
  const float gain = static_cast<float>(global_gain * std::max(0.0, flicker));
  const float sigma = static_cast<float>(options_.sensor.noise_sigma);
  if (colour->width != width || colour->height != height || !colour->IsConsistent())
    *colour = RgbImage(width, height);
  std::uint8_t* out = colour->data.data();
  const std::size_t n = composite.size();
  auto quantise = [](float v) {
    return static_cast<std::uint8_t>(std::clamp(v, 0.0f, 255.0f) + 0.5f);
  };
  if (sigma > 0.0f) {
    const float* table = normal_table_.data();
    std::size_t i = 0;
    while (i < n) {
      std::uint64_t bits = random.Bits();
      const std::size_t end = std::min(n, i + kNormalsPerDraw);
      for (; i < end; ++i, bits >>= kNormalTableBits)
        out[i] = quantise(gain * composite[i] + sigma * table[bits & (kNormalTableSize - 1)]);
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) out[i] = quantise(gain * composite[i]);
  }
}

void ActorFrameRenderer::Render(int camera_index, double time_s,
                                std::span<const Eigen::Vector3f> world_vertices,
                                double global_gain, RandomStream& random, RgbImage* colour,
                                BitMask* ground_truth_mask) const {
  MARKERLESS_CHECK(camera_index >= 0 && camera_index < rig_.NumCameras(),
                   "camera index {} outside the rig's {} cameras", camera_index, rig_.NumCameras());
  MARKERLESS_CHECK(static_cast<int>(world_vertices.size()) == num_vertices_,
                   "{} posed vertices for a body of {} vertices", world_vertices.size(),
                   num_vertices_);
  MARKERLESS_CHECK(colour != nullptr && ground_truth_mask != nullptr,
                   "colour and ground_truth_mask must not be null");
  const Camera& camera = rig_.cameras[camera_index];
  const int width = camera.width, height = camera.height;
  RenderScratch& scratch = ThreadScratch();

  // 1. Backdrop.
  backdrop_->Render(camera_index, time_s, colour);
  MARKERLESS_CHECK(colour->width == width && colour->height == height && colour->IsConsistent(),
                   "backdrop image of camera '{}' is {}x{}, the camera {}x{}", camera.name,
                   colour->width, colour->height, width, height);

  // The ground-truth mask: the tracker's silhouette renderer, so the two agree bit for bit.
  SilhouetteRenderOptions silhouette_options;
  silhouette_options.near_m = options_.near_m;
  silhouette_options.closed_mesh = closed_mesh_;
  if (!scratch.silhouette || scratch.silhouette->options().near_m != silhouette_options.near_m ||
      scratch.silhouette->options().closed_mesh != silhouette_options.closed_mesh)
    scratch.silhouette.emplace(silhouette_options);
  scratch.silhouette->Render(camera, world_vertices, triangles_, ground_truth_mask);

  // Nearest triangle and view-frame normal per pixel, for the shading.
  PaintOptions paint;
  paint.near_m = options_.near_m;
  paint.smooth_shading = true;
  RasterizeMesh(camera, world_vertices, triangles_, paint, &scratch.raster,
                &scratch.raster_scratch);
  const MeshRaster& raster = scratch.raster;

  // 2. Shadow map on the floor (shared by every pixel of this call).
  const Eigen::Vector3d light = options_.appearance.light_direction_world.normalized();
  const Image<float, 3>* floor = nullptr;
  if (options_.shadows.enabled && options_.shadows.strength > 0.0) {
    floor = &backdrop_->FloorPoints(camera_index);
    if (floor->empty()) {
      floor = nullptr;
    } else {
      MARKERLESS_CHECK(floor->width == width && floor->height == height && floor->IsConsistent(),
                       "backdrop floor points of camera '{}' are {}x{}, the camera {}x{}",
                       camera.name, floor->width, floor->height, width, height);
      BuildShadowMap(world_vertices, triangles_, world_up_, light, options_.shadows.softness_m,
                     &scratch.shadow, &scratch.projected, &scratch.tmp);
      if (scratch.shadow.values.empty()) floor = nullptr;
    }
  }
  const ShadowMap& shadow = scratch.shadow;

  // 3. Composite: the actor on the mask's pixels, else the (shadowed) backdrop.
  const Eigen::Vector3f light_in_view = (camera.cam_from_world.linear() * light).cast<float>();
  const float ambient = options_.appearance.ambient, diffuse = options_.appearance.diffuse;
  const float strength = static_cast<float>(options_.shadows.strength);
  std::vector<float>& composite = scratch.composite;
  composite.resize(static_cast<std::size_t>(width) * height * 3);
  const std::uint8_t* backdrop_pixels = colour->data.data();
  for (int y = 0; y < height; ++y) {
    const std::uint64_t* mask_row = ground_truth_mask->Row(y);
    for (int x = 0; x < width; ++x) {
      const std::size_t p = static_cast<std::size_t>(y) * width + x;
      float* out = composite.data() + 3 * p;
      if ((mask_row[x >> 6] >> (x & 63)) & 1u) {
        // The two rasterisers snap vertices differently (silhouette.h, triangle_rasterizer.h),
        // so a pixel centre within ~1e-3 px of the outline may lack a raster triangle: it takes
        // that of the first covered pixel (row-major) within 1, else 2 pixels.
        std::size_t q = p;
        if (raster.triangle.data[p] < 0) {
          for (int r = 1; r <= 2 && q == p; ++r)
            for (int dy = -r; dy <= r && q == p; ++dy)
              for (int dx = -r; dx <= r && q == p; ++dx)
                if (raster.triangle.Contains(x + dx, y + dy) && raster.triangle.at(x + dx, y + dy) >= 0)
                  q = static_cast<std::size_t>(y + dy) * width + (x + dx);
        }
        const std::int32_t t = raster.triangle.data[q];
        const float* n = raster.normal.data.data() + 3 * q;
        const float lambert =
            t < 0 ? 0.0f
                  : std::max(0.0f, n[0] * light_in_view.x() + n[1] * light_in_view.y() +
                                       n[2] * light_in_view.z());
        const float shade = 255.0f * (ambient + diffuse * lambert);
        const Eigen::Vector3f& albedo =
            t < 0 ? options_.appearance.shirt : triangle_albedo_[static_cast<std::size_t>(t)];
        for (int c = 0; c < 3; ++c) out[c] = albedo[c] * shade;
        continue;
      }
      float factor = 1.0f;
      if (floor != nullptr) {
        const float* point = floor->data.data() + 3 * p;
        if (std::isfinite(point[0]) && std::isfinite(point[1]) && std::isfinite(point[2]))
          factor = 1.0f - strength * shadow.Sample(point);
      }
      for (int c = 0; c < 3; ++c) out[c] = factor * static_cast<float>(backdrop_pixels[3 * p + c]);
    }
  }

  // 4.-5. Optics blur, gain and noise.
  BlurImage<3>(blur_kernel_, width, height, &composite, &scratch.tmp);
  Finish(composite, width, height, global_gain, random, colour);
}

void ActorFrameRenderer::RenderBackgroundOnly(int camera_index, double time_s, double global_gain,
                                              RandomStream& random, RgbImage* colour) const {
  MARKERLESS_CHECK(camera_index >= 0 && camera_index < rig_.NumCameras(),
                   "camera index {} outside the rig's {} cameras", camera_index, rig_.NumCameras());
  MARKERLESS_CHECK(colour != nullptr, "colour must not be null");
  const Camera& camera = rig_.cameras[camera_index];
  const int width = camera.width, height = camera.height;
  backdrop_->Render(camera_index, time_s, colour);
  MARKERLESS_CHECK(colour->width == width && colour->height == height && colour->IsConsistent(),
                   "backdrop image of camera '{}' is {}x{}, the camera {}x{}", camera.name,
                   colour->width, colour->height, width, height);
  RenderScratch& scratch = ThreadScratch();
  scratch.composite.assign(colour->data.begin(), colour->data.end());
  BlurImage<3>(blur_kernel_, width, height, &scratch.composite, &scratch.tmp);
  Finish(scratch.composite, width, height, global_gain, random, colour);
}

}  // namespace markerless
