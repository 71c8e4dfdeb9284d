// Camera images of a synthetic actor: the backdrop, the actor's soft shadow on the floor, the
// Lambert-shaded actor in clothing-like colours, then the sensor (optics blur, gain, noise), and
// the exact ground-truth mask.
//
// Conventions: world frame of the rig [m]; the floor is the plane world_up . x = 0. Pixel centres
// at integer pixel coordinates (camera.h). Colours are RGB in [0, 1] (albedo) or 8-bit levels
// (images, noise). The per-camera steps, in order:
//   1. I = backdrop (Backdrop::Render), as floats in [0, 255];
//   2. floor shadow: every pixel whose Backdrop::FloorPoints entry p is finite becomes
//      I *= 1 - strength * S(p), with S the actor's shadow map on the floor (below);
//   3. actor: the ground-truth mask is SilhouetteRenderer's mask of the posed mesh (pixel centre
//      inside a projected, near-clipped triangle, top-left rule), so it equals what the tracker
//      renders for the true pose bit for bit; every mask pixel takes the colour of its nearest
//      triangle t (z-buffered, render/mesh_painter.h RasterizeMesh)
//        255 * albedo_t * (ambient + diffuse * max(0, n . l)),
//      n the interpolated unit vertex normal and l the unit direction towards the light, both in
//      the view frame. The two rasterisers snap vertices to different grids (1/16384 and 1/256
//      px), so a mask pixel whose centre is within ~1e-3 px of the outline may have no raster
//      triangle; it is shaded like the first covered pixel (row-major) within 1, else 2 pixels.
//      Exactly the mask's pixels show the actor;
//   4. optics blur: separable Gaussian of blur_sigma_px (radius ceil(3 sigma), edge pixels repeated);
//   5. sensor: I' = g I + noise_sigma z, g = global_gain (1 + gain_flicker_sigma z0), z0 one N(0, 1)
//      draw per call and z independent N(0, 1) per pixel and channel; rounded and clamped to 0..255.
// Shadow map: the posed vertices are projected along the light onto the floor,
//   x' = x - ((up . x) / (up . l)) l,
// the projected triangles are rasterised (coverage 0/1) into a grid of square cells on the floor
// over their bounding area plus a margin, and the grid is blurred by a Gaussian of sigma
// softness_m; S(p) is the bilinear sample at p (0 outside the grid). The actor is not shadowed.
//
// Albedo: each triangle takes the clothing part of its dominant skin joint (the largest sum of its
// three vertices' weights), from body/body_builders.h BodyPartOfJoint (joint_map.h canonical names
// first, so CMU ASF, BVH and MakeHuman cmu_mb skeletons all work): head and neck skin (hair on
// the top and back of the head), torso, clavicles and upper arms shirt, forearms and hands skin,
// pelvis, thighs and shanks trousers, feet and toes shoes, unknown joints shirt. The cloth grain
// is a per-triangle factor 1 + texture_amplitude * u, u uniform in [-1, 1) from a hash
// (util/random.h MixSeed) of texture_seed and the triangle index: attached to the surface, the
// same in every view and every run.
//
// Randomness: only the RandomStream passed to each call (first the flicker draw, then the noise
// in pixel order), so a given seed gives bit-identical images on any thread. The noise uses a
// table of 4096 standard normal quantiles (rescaled to unit variance; tails cut at 3.7 sigma),
// indexed by 12-bit pieces of RandomStream::Bits.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "markerless/body/body_model.h"
#include "markerless/camera/rig.h"
#include "markerless/image/image.h"
#include "markerless/render/silhouette.h"
#include "markerless/synth/backdrop.h"
#include "markerless/util/random.h"

namespace markerless {

enum class ClothingPart : std::uint8_t { kSkin, kHair, kShirt, kTrousers, kShoes };
const char* ClothingPartName(ClothingPart part);  // "skin", "hair", "shirt", "trousers", "shoes"

struct ActorAppearance {  // clothing-like per-part albedo from the dominant skin joint of each triangle
  Eigen::Vector3f skin = {0.85f, 0.66f, 0.53f};  // albedo, RGB in [0, 1]
  Eigen::Vector3f shirt = {0.20f, 0.35f, 0.65f};
  Eigen::Vector3f trousers = {0.25f, 0.22f, 0.20f};
  Eigen::Vector3f shoes = {0.10f, 0.10f, 0.10f};
  Eigen::Vector3f hair = {0.15f, 0.10f, 0.07f};
  double texture_amplitude = 0.06;  // fine procedural cloth grain (fraction of albedo); 0 = flat
  std::uint64_t texture_seed = 1;   // which grain pattern
  Eigen::Vector3d light_direction_world = {0.4, 1.0, 0.6};  // towards the light (normalised internally)
  float ambient = 0.35f;  // shade = ambient + diffuse * max(0, n . l)
  float diffuse = 0.65f;

  const Eigen::Vector3f& Albedo(ClothingPart part) const;
};

struct ShadowOptions {
  bool enabled = true;
  double strength = 0.45;    // darkening at full shadow, in [0, 1]
  double softness_m = 0.06;  // Gaussian sigma of the shadow's edge on the floor [m]; 0 = hard
};

struct SensorOptions {
  double noise_sigma = 2.0;          // per-pixel Gaussian noise [8-bit levels]
  double gain_flicker_sigma = 0.01;  // per frame and camera, multiplicative
  double blur_sigma_px = 0.5;        // optics blur of the composited image [pixels] (0 = none)
};

struct FrameRenderOptions {
  ActorAppearance appearance;
  ShadowOptions shadows;
  SensorOptions sensor;
  double near_m = 0.01;  // near clipping plane of the actor's rasterisation [m]

  // False (with the reason in *problem when given) when a field is out of range or not finite.
  // With shadows enabled the light must be above the horizon: world_up . l >= 0.05 |l|.
  bool Check(const Eigen::Vector3d& world_up, std::string* problem = nullptr) const;
};

// The clothing part of each triangle of body.skin (rule in the file comment; hair: head triangles
// in the top 22% of the head's extent along the root-to-head direction at the bind pose, or in
// its upper 70% and behind its centre by more than a quarter of its front-back radius, the front
// being left x up with left = l_shoulder - r_shoulder).
std::vector<ClothingPart> ClassifyClothing(const BodyModel& body);

// Composites one camera image: backdrop, soft shadow of the actor on the floor (light from
// appearance.light_direction_world, shadow map on the floor plane), the Lambert-shaded actor,
// optics blur, gain and noise. The ground-truth mask is exactly the actor's pixel coverage (pixel
// centre inside a visible triangle, same rule as SilhouetteRenderer), before blur.
// Thread-safe const methods; each call takes its own RandomStream. Holds references to nothing
// but `backdrop`, which must outlive the renderer. Buffers of the camera size are per-thread
// scratch reused from call to call (nothing is allocated once a thread has rendered a frame of
// that size). Timings: build/benchmarks/synth_synth_benchmark.
class ActorFrameRenderer {
 public:
  // Throws InvalidInputError for a bad body, rig or options, a non-unit or non-finite world_up.
  ActorFrameRenderer(const BodyModel& body, const Rig& rig, const Backdrop& backdrop,
                     const Eigen::Vector3d& world_up, FrameRenderOptions options);

  // world_vertices: the posed skin (BodyModel triangles). global_gain: illumination of this period/frame.
  // Throws InvalidInputError for a camera index out of range, a vertex count other than the body's,
  // a vertex that is not finite, or a backdrop image / floor map of another size than the camera.
  void Render(int camera_index, double time_s, std::span<const Eigen::Vector3f> world_vertices,
              double global_gain, RandomStream& random, RgbImage* colour,
              BitMask* ground_truth_mask) const;
  // The same pipeline without the actor and without its shadow.
  void RenderBackgroundOnly(int camera_index, double time_s, double global_gain,
                            RandomStream& random, RgbImage* colour) const;

  const FrameRenderOptions& options() const { return options_; }
  const Rig& rig() const { return rig_; }
  int NumVertices() const { return num_vertices_; }
  const std::vector<ClothingPart>& triangle_parts() const { return triangle_parts_; }
  // Albedo of each triangle including the cloth grain, RGB in [0, 1].
  const std::vector<Eigen::Vector3f>& triangle_albedo() const { return triangle_albedo_; }

 private:
  // Step 5 on the (blurred) composite, into *colour.
  void Finish(const std::vector<float>& composite, int width, int height, double global_gain,
              RandomStream& random, RgbImage* colour) const;

  Rig rig_;
  const Backdrop* backdrop_;
  Eigen::Vector3d world_up_;
  FrameRenderOptions options_;
  int num_vertices_ = 0;
  std::vector<Eigen::Vector3i> triangles_;
  bool closed_mesh_ = false;  // IsClosedOrientedMesh: the silhouette renderer may cull back faces
  std::vector<ClothingPart> triangle_parts_;
  std::vector<Eigen::Vector3f> triangle_albedo_;
  std::vector<float> blur_kernel_;         // normalised taps, centre first: k[0..radius]
  std::array<float, 4096> normal_table_{};  // standard normal quantiles, unit variance
};

}  // namespace markerless
