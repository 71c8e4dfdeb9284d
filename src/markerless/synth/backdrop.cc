#include "markerless/synth/backdrop.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "markerless/image/video_io.h"
#include "markerless/util/error.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// ---------------------------------------------------------------------------------------------
// Shared geometry.

// An orthonormal right-handed frame (e1, e2, up) of the world: up = world_up normalised,
// e1 = world +Z projected onto the floor plane (+X when up is within ~25 deg of +-Z), e2 = up x e1
// (the same choice as camera/rig.h's ring presets).
struct FloorFrame {
  Eigen::Vector3d e1, e2, up;
};

FloorFrame MakeFloorFrame(const Eigen::Vector3d& world_up) {
  MARKERLESS_CHECK(world_up.allFinite() && world_up.norm() > 1e-9,
                   "world_up must be a finite non-zero vector, got ({}, {}, {})", world_up.x(),
                   world_up.y(), world_up.z());
  FloorFrame frame;
  frame.up = world_up.normalized();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d reference = std::abs(frame.up.dot(z)) > 0.9 ? Eigen::Vector3d::UnitX() : z;
  frame.e1 = (reference - reference.dot(frame.up) * frame.up).normalized();
  frame.e2 = frame.up.cross(frame.e1);
  return frame;
}

// Unit world direction of the ray through a pixel (full lens model).
Eigen::Vector3d PixelRayInWorld(const Camera& camera, double u, double v) {
  const Eigen::Vector2d n = camera.PixelToNormalized({u, v});
  return (camera.cam_from_world.linear().transpose() * Eigen::Vector3d(n.x(), n.y(), 1.0))
      .normalized();
}

// Ray-floor intersections of every pixel ray going down from a camera above the floor
// (origin . up > 0, direction . up < 0): x = o + t d with t = -(o . up) / (d . up); NaN elsewhere.
Image<float, 3> InfiniteFloorPoints(const Camera& camera, const Eigen::Vector3d& up) {
  Image<float, 3> points(camera.width, camera.height, kNaN);
  const Eigen::Vector3d origin = camera.CentreInWorld();
  const double height = origin.dot(up);
  if (!(height > 0)) return points;
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector3d d = PixelRayInWorld(camera, x, y);
      const double down = d.dot(up);
      if (!(down < -1e-12)) continue;
      const Eigen::Vector3d p = origin + (-height / down) * d;
      float* out = points.pixel(x, y);
      out[0] = static_cast<float>(p.x());
      out[1] = static_cast<float>(p.y());
      out[2] = static_cast<float>(p.z());
    }
  }
  return points;
}

// ---------------------------------------------------------------------------------------------
// Seeded hash-based value noise (pure functions of the key and the coordinates).

// Uniform in [0, 1) from a key and two lattice indices.
inline double Hash01(std::uint64_t key, std::int64_t i, std::int64_t j) {
  const std::uint64_t h = MixSeed(key + static_cast<std::uint64_t>(i) * 0x9E3779B97F4A7C15ull +
                                  static_cast<std::uint64_t>(j) * 0xC2B2AE3D27D4EB4Full);
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

// Value noise in [0, 1]: lattice values at integer points, smoothstep-weighted bilinear blend.
inline double ValueNoise(std::uint64_t key, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  double tx = x - fx, ty = y - fy;
  tx = tx * tx * (3 - 2 * tx);
  ty = ty * ty * (3 - 2 * ty);
  const double v00 = Hash01(key, ix, iy), v10 = Hash01(key, ix + 1, iy);
  const double v01 = Hash01(key, ix, iy + 1), v11 = Hash01(key, ix + 1, iy + 1);
  return (v00 + (v10 - v00) * tx) + ((v01 + (v11 - v01) * tx) - (v00 + (v10 - v00) * tx)) * ty;
}

inline double Clamp01(double x) { return std::clamp(x, 0.0, 1.0); }

// Weight of a detail of size `scale` seen through a pixel footprint `footprint` (both [m]):
// 1 when the detail spans >= 4 footprints, fading to 0 at 4/3 footprints (no aliasing).
inline double DetailFade(double footprint, double scale) {
  return Clamp01(1.5 - 2.0 * footprint / scale);
}

// Zero-mean fractal noise in about [-0.5, 0.5]: octaves of size scale, scale/2.7, ...,
// each faded by the pixel footprint.
inline double Fbm(std::uint64_t key, double s, double t, double scale, int octaves, double footprint) {
  double sum = 0, amplitude = 0.5;
  for (int o = 0; o < octaves; ++o) {
    const double fade = DetailFade(footprint, scale);
    if (fade <= 0) break;
    sum += fade * amplitude * (ValueNoise(key + o, s / scale, t / scale) - 0.5) * 2.0;
    scale /= 2.7;
    amplitude *= 0.6;
  }
  return sum;
}

// Box-filtered coverage of a step at 0 (inside for x > 0) by a pixel footprint w.
inline double Step(double x, double w) { return Clamp01(x / w + 0.5); }

// Box-filtered coverage of the axis-aligned rectangle [s0, s1] x [t0, t1].
inline double RectCoverage(double s, double t, double s0, double s1, double t0, double t1,
                           double w) {
  return Step(s - s0, w) * Step(s1 - s, w) * Step(t - t0, w) * Step(t1 - t, w);
}

// Coverage of periodic lines of width line_width every `period` (line centres at multiples of
// the period) by a footprint w; fades to the mean coverage when the period is not resolved.
inline double PeriodicLines(double x, double period, double line_width, double w) {
  const double phase = x / period - std::floor(x / period);      // [0, 1)
  const double d = std::min(phase, 1.0 - phase) * period;          // distance to the nearest line
  const double sharp = Clamp01((0.5 * line_width - d) / w + 0.5);
  const double mean = std::min(1.0, line_width / period);
  const double fade = Clamp01((w / period - 0.25) / 0.75);
  return sharp + (mean - sharp) * fade;
}

using Colour = Eigen::Vector3d;  // linear-ish RGB in [0, 1]

inline Colour Mix(const Colour& a, const Colour& b, double t) { return a + (b - a) * t; }

Colour RandomColour(RandomStream& random, double saturation_low, double saturation_high,
                    double value_low, double value_high) {
  // HSV -> RGB.
  const double h = random.Uniform() * 6.0;
  const double s = random.Uniform(saturation_low, saturation_high);
  const double v = random.Uniform(value_low, value_high);
  const int sector = static_cast<int>(h) % 6;
  const double f = h - std::floor(h);
  const double p = v * (1 - s), q = v * (1 - s * f), r = v * (1 - s * (1 - f));
  switch (sector) {
    case 0: return {v, r, p};
    case 1: return {q, v, p};
    case 2: return {p, v, r};
    case 3: return {p, q, v};
    case 4: return {r, p, v};
    default: return {v, p, q};
  }
}

// ---------------------------------------------------------------------------------------------
// The procedural room: a description drawn once from the seed, then pure per-pixel shading.

enum class DecorationKind { kDoor, kPoster, kCabinet, kWindow };

// A rectangle on a wall: s along the wall, h up from the floor [m].
struct Decoration {
  DecorationKind kind = DecorationKind::kPoster;
  double s0 = 0, s1 = 0, h0 = 0, h1 = 0;
  Colour colour = Colour::Zero(), colour2 = Colour::Zero();
  std::array<Colour, 5> palette{};
  int pattern = 0;       // poster: 0 stripes, 1 disc, 2 blocks, 3 text lines; cabinet: door count
  double param = 0;      // pattern parameter (e.g. stripe count)
  bool handle_left = false;
};

struct WallStyle {
  Colour lower = Colour::Zero(), upper = Colour::Zero();  // below / above the rail
  double rail_height = 1.0;       // [m]; <= 0: no rail, upper colour everywhere
  Colour rail = Colour::Zero();
  Colour baseboard = Colour::Zero();
  double stripe_period = 0;       // vertical wallpaper stripes [m]; 0 = none
  double stripe_contrast = 0;
  double band_height = 0;         // a horizontal stripe band near the top [m]; 0 = none
  Colour band = Colour::Zero();
  double brightness = 1;          // per-wall illumination
  std::vector<Decoration> decorations;
};

struct RoomDescription {
  double half_size = 6, height = 4, tile = 0.5;
  std::uint64_t key = 0;          // noise key
  Colour tile_a = Colour::Zero(), tile_b = Colour::Zero(), grout = Colour::Zero();
  bool checker = false;
  double grout_width = 0.01;
  bool has_rug = false;
  double rug_a0 = 0, rug_a1 = 0, rug_b0 = 0, rug_b1 = 0;
  Colour rug = Colour::Zero(), rug_stripe = Colour::Zero();
  double rug_stripe_period = 0.2;
  Colour ceiling = Colour::Zero();
  std::array<WallStyle, 4> walls;
  double contrast = 1;
};

RoomDescription DescribeRoom(const ProceduralSceneOptions& options, double half_size, double height) {
  RoomDescription room;
  room.half_size = half_size;
  room.height = height;
  room.tile = options.floor_tile_m;
  room.contrast = options.texture_contrast;
  room.key = MixSeed(options.seed ^ 0x5CE7E5CE7Eull);
  RandomStream random(options.seed, 0x726F6F6Dull);  // "room"

  // Floor: one of a few tile materials, optionally two-tone (checker).
  static const std::array<Colour, 5> kFloorBases = {
      Colour(0.62, 0.60, 0.56), Colour(0.55, 0.40, 0.28), Colour(0.66, 0.42, 0.32),
      Colour(0.32, 0.34, 0.37), Colour(0.74, 0.72, 0.66)};
  room.tile_a = kFloorBases[random.Index(kFloorBases.size())];
  room.checker = random.Uniform() < 0.5;
  room.tile_b = room.checker ? room.tile_a * random.Uniform(0.55, 0.75) : room.tile_a * 0.93;
  room.grout = room.tile_a * random.Uniform(0.35, 0.6);
  room.grout_width = random.Uniform(0.006, 0.014);
  room.has_rug = random.Uniform() < 0.7;
  {
    const double ra = random.Uniform(0.8, 1.5), rb = random.Uniform(0.6, 1.2);
    const double ca = random.Uniform(-half_size * 0.5, half_size * 0.5);
    const double cb = random.Uniform(-half_size * 0.5, half_size * 0.5);
    room.rug_a0 = ca - ra; room.rug_a1 = ca + ra; room.rug_b0 = cb - rb; room.rug_b1 = cb + rb;
    room.rug = RandomColour(random, 0.3, 0.7, 0.3, 0.6);
    room.rug_stripe = RandomColour(random, 0.2, 0.6, 0.5, 0.85);
    room.rug_stripe_period = random.Uniform(0.12, 0.35);
  }
  room.ceiling = Colour::Constant(random.Uniform(0.78, 0.88));

  for (int w = 0; w < 4; ++w) {
    WallStyle& wall = room.walls[w];
    RandomStream wall_random(options.seed, 0x77616C6C00ull + w);  // "wall" + index
    wall.upper = RandomColour(wall_random, 0.05, 0.3, 0.65, 0.9);
    wall.lower = wall_random.Uniform() < 0.5 ? RandomColour(wall_random, 0.1, 0.45, 0.4, 0.75)
                                             : wall.upper;
    wall.rail_height = wall_random.Uniform() < 0.6 ? wall_random.Uniform(0.85, 1.15) : 0.0;
    if (wall.rail_height <= 0) wall.lower = wall.upper;
    wall.rail = RandomColour(wall_random, 0.0, 0.3, 0.3, 0.95);
    wall.baseboard = RandomColour(wall_random, 0.0, 0.2, 0.15, 0.9);
    if (wall_random.Uniform() < 0.35) {
      wall.stripe_period = wall_random.Uniform(0.12, 0.3);
      wall.stripe_contrast = wall_random.Uniform(0.06, 0.14);
    }
    if (wall_random.Uniform() < 0.4) {
      wall.band_height = wall_random.Uniform(2.4, std::max(2.5, height - 0.4));
      wall.band = RandomColour(wall_random, 0.3, 0.7, 0.3, 0.7);
    }
    wall.brightness = wall_random.Uniform(0.82, 1.05);

    // Decorations in slots along the wall, left to right, with random gaps.
    double s = -half_size + wall_random.Uniform(0.2, 1.2);
    for (int item = 0; item < 24; ++item) {
      Decoration d;
      const double r = wall_random.Uniform();
      d.kind = r < 0.22 ? DecorationKind::kDoor
               : r < 0.55 ? DecorationKind::kPoster
               : r < 0.8  ? DecorationKind::kCabinet
                          : DecorationKind::kWindow;
      double width = 0;
      switch (d.kind) {
        case DecorationKind::kDoor:
          width = wall_random.Uniform(0.82, 1.0);
          d.h0 = 0;
          d.h1 = std::min(height - 0.2, wall_random.Uniform(2.0, 2.2));
          d.colour = wall_random.Uniform() < 0.5 ? Colour(0.45, 0.30, 0.18) * wall_random.Uniform(0.8, 1.3)
                                                 : RandomColour(wall_random, 0.0, 0.4, 0.3, 0.9);
          d.colour2 = d.colour * 0.7;
          d.handle_left = wall_random.Uniform() < 0.5;
          break;
        case DecorationKind::kPoster:
          width = wall_random.Uniform(0.45, 1.2);
          d.h0 = wall_random.Uniform(0.95, 1.5);
          d.h1 = std::min(height - 0.15, d.h0 + width * wall_random.Uniform(0.7, 1.45));
          d.pattern = static_cast<int>(wall_random.Index(4));
          d.param = static_cast<double>(3 + wall_random.Index(5));
          d.colour = RandomColour(wall_random, 0.0, 0.2, 0.8, 0.97);  // border
          for (Colour& c : d.palette) c = RandomColour(wall_random, 0.4, 0.95, 0.2, 0.95);
          break;
        case DecorationKind::kCabinet:
          width = wall_random.Uniform(0.8, 2.2);
          d.h0 = 0;
          d.h1 = wall_random.Uniform(0.7, 1.2);
          d.pattern = std::max(1, static_cast<int>(std::lround(width / wall_random.Uniform(0.4, 0.6))));
          d.colour = RandomColour(wall_random, 0.0, 0.5, 0.25, 0.9);
          d.colour2 = Colour::Constant(wall_random.Uniform(0.05, 0.2));  // handles / gaps
          break;
        case DecorationKind::kWindow:
          width = wall_random.Uniform(0.9, 1.6);
          d.h0 = wall_random.Uniform(0.9, 1.1);
          d.h1 = std::min(height - 0.2, d.h0 + wall_random.Uniform(1.0, 1.5));
          d.colour = Colour(0.62, 0.76, 0.92) * wall_random.Uniform(0.9, 1.08);  // sky
          d.colour2 = Colour::Constant(wall_random.Uniform(0.85, 0.97));      // frame
          break;
      }
      if (s + width > half_size - 0.2) break;
      d.s0 = s;
      d.s1 = s + width;
      wall.decorations.push_back(d);
      s += width + wall_random.Uniform(0.25, 1.6);
    }
  }
  return room;
}

// Colour of a decoration at wall coordinates (s, h) (inside its rectangle), footprint w [m].
Colour ShadeDecoration(const Decoration& d, std::uint64_t key,
                       double s, double h, double w) {
  const double ls = s - d.s0, lh = h - d.h0;  // local coordinates from the bottom-left corner
  const double width = d.s1 - d.s0, height = d.h1 - d.h0;
  switch (d.kind) {
    case DecorationKind::kDoor: {
      // Frame border, two inset panels, a handle; wood grain along h.
      Colour c = d.colour * (1.0 + 0.12 * Fbm(key + 11, s * 8.0, h * 0.6, 0.6, 3, w));
      const double inset = 0.12;
      const double panel_split = height * 0.55;
      const double lower_panel = RectCoverage(ls, lh, inset, width - inset, inset, panel_split - inset / 2, w);
      const double upper_panel = RectCoverage(ls, lh, inset, width - inset, panel_split + inset / 2, height - inset, w);
      const double panel_edges =
          lower_panel * (1 - RectCoverage(ls, lh, inset + 0.02, width - inset - 0.02, inset + 0.02,
                                          panel_split - inset / 2 - 0.02, w)) +
          upper_panel * (1 - RectCoverage(ls, lh, inset + 0.02, width - inset - 0.02,
                                          panel_split + inset / 2 + 0.02, height - inset - 0.02, w));
      c = Mix(c, d.colour2, 0.8 * panel_edges);
      const double frame = 1 - RectCoverage(ls, lh, 0.04, width - 0.04, -1.0, height - 0.04, w);
      c = Mix(c, d.colour * 0.55, frame);
      const double hs = d.handle_left ? 0.09 : width - 0.09;
      const double handle = RectCoverage(ls, lh, hs - 0.06, hs + 0.06, 0.98, 1.03, w);
      return Mix(c, Colour(0.75, 0.72, 0.6), handle);
    }
    case DecorationKind::kPoster: {
      const double border = 0.035;
      const double inside = RectCoverage(ls, lh, border, width - border, border, height - border, w);
      const double x = (ls - border) / std::max(1e-6, width - 2 * border);   // [0, 1] across
      const double y = (lh - border) / std::max(1e-6, height - 2 * border);  // [0, 1] up
      Colour art;
      switch (d.pattern) {
        case 0: {  // horizontal colour stripes, both boundaries box-filtered
          const int n = static_cast<int>(d.param);
          const double position = std::clamp(y, 0.0, 1.0) * n;  // stripe units
          const int k = std::min(static_cast<int>(position), n - 1);
          const double t = position - k;                          // [0, 1] inside stripe k
          const double stripe_w = w / std::max(1e-6, height - 2 * border) * n;  // footprint
          art = d.palette[k % 5];
          art = Mix(art, d.palette[(k + 4) % 5], Step(-t, stripe_w) * (k > 0));
          art = Mix(art, d.palette[(k + 1) % 5], Step(t - 1.0, stripe_w) * (k < n - 1));
          break;
        }
        case 1: {  // a disc on a background
          const double dx = (x - 0.5) * (width - 2 * border), dy = (y - 0.55) * (height - 2 * border);
          const double radius = 0.32 * std::min(width, height);
          art = Mix(d.palette[0], d.palette[1], Step(radius - std::hypot(dx, dy), w));
          break;
        }
        case 2: {  // a grid of coloured blocks
          const int nx = 2 + static_cast<int>(d.param) % 3, ny = 3;
          const int bx = std::clamp(static_cast<int>(std::floor(x * nx)), 0, nx - 1);
          const int by = std::clamp(static_cast<int>(std::floor(y * ny)), 0, ny - 1);
          art = d.palette[(bx + 2 * by) % 5];
          const double gap_s = PeriodicLines(ls - border, (width - 2 * border) / nx, 0.02, w);
          const double gap_h = PeriodicLines(lh - border, (height - 2 * border) / ny, 0.02, w);
          art = Mix(art, d.colour, std::max(gap_s, gap_h));
          break;
        }
        default: {  // a title block and lines of "text"
          art = d.colour * 0.97;
          const double title = RectCoverage(x, y, 0.08, 0.92, 0.78, 0.92, w / width);
          art = Mix(art, d.palette[0], title);
          const double line_period = 0.035;
          const double lines = PeriodicLines(lh, line_period, 0.014, w) *
                               RectCoverage(x, y, 0.08, 0.92 - 0.3 * Hash01(key, static_cast<std::int64_t>(lh / line_period), 7), 0.08, 0.7, w / width);
          art = Mix(art, Colour::Constant(0.15), 0.85 * lines);
          break;
        }
      }
      return Mix(d.colour, art, inside);
    }
    case DecorationKind::kCabinet: {
      Colour c = d.colour * (1.0 + 0.06 * Fbm(key + 21, s, h, 0.3, 2, w));
      const int doors = std::max(1, d.pattern);
      const double door_width = width / doors;
      const double gaps = PeriodicLines(ls, door_width, 0.012, w) * Step(height - 0.05 - lh, w);
      const double top = 1 - Step(height - 0.04 - lh, w);  // worktop
      const double plinth = 1 - Step(lh - 0.08, w);
      c = Mix(c, d.colour2, std::max(gaps, plinth * 0.7));
      c = Mix(c, d.colour * 0.6 + Colour::Constant(0.3), top);
      // A handle near the inner edge of each door (doors open in pairs).
      const int door_index = static_cast<int>(std::floor(ls / door_width));
      const double hx = door_index * door_width + ((door_index % 2) ? 0.06 : door_width - 0.06);
      const double handle = RectCoverage(ls, lh, hx - 0.012, hx + 0.012, height - 0.3, height - 0.14, w);
      return Mix(c, d.colour2, handle);
    }
    case DecorationKind::kWindow: {
      // Sky gradient with clouds, frame and a mullion cross.
      const double y = lh / height;
      Colour c = Mix(d.colour * 0.92, d.colour * 1.08, y);
      const double cloud = Clamp01(2.0 * (ValueNoise(key + 31, s / 0.35, h / 0.2) - 0.45));
      c = Mix(c, Colour::Constant(0.96), 0.8 * cloud * DetailFade(w, 0.2));
      const double frame = 1 - RectCoverage(ls, lh, 0.06, width - 0.06, 0.06, height - 0.06, w);
      const double mullion = std::max(Clamp01((0.025 - std::abs(ls - width / 2)) / w + 0.5),
                                      Clamp01((0.025 - std::abs(lh - height * 0.6)) / w + 0.5));
      return Mix(c, d.colour2, std::max(frame, mullion));
    }
  }
  return d.colour;
}

// Which surface of the room a ray meets.
enum class Surface { kFloor, kCeiling, kWall };

Colour ShadeFloor(const RoomDescription& room, double a, double b, double w) {
  const std::uint64_t key = room.key;
  const double ia = std::floor(a / room.tile), ib = std::floor(b / room.tile);
  const auto ta = static_cast<std::int64_t>(ia), tb = static_cast<std::int64_t>(ib);
  const bool odd = ((ta + tb) & 1) != 0;
  Colour tile = room.checker && odd ? room.tile_b : room.tile_a;
  const double tile_variation = Hash01(key + 1, ta, tb) - 0.5;
  const double tile_fade = DetailFade(w, room.tile);
  tile *= 1.0 + 0.14 * tile_variation * tile_fade;
  if (room.checker) tile = Mix(Mix(room.tile_a, room.tile_b, 0.5), tile, tile_fade);
  const double grain = Fbm(key + 2, a, b, 0.22, 4, w);
  Colour c = tile * (1.0 + 0.22 * grain);
  const double grout = std::max(PeriodicLines(a, room.tile, room.grout_width, w),
                                PeriodicLines(b, room.tile, room.grout_width, w));
  c = Mix(c, room.grout, grout);
  if (room.has_rug) {
    const double rug = RectCoverage(a, b, room.rug_a0, room.rug_a1, room.rug_b0, room.rug_b1, w);
    if (rug > 0) {
      Colour r = room.rug * (1.0 + 0.25 * Fbm(key + 3, a, b, 0.05, 2, w));
      const double stripes = PeriodicLines(a - room.rug_a0, room.rug_stripe_period, room.rug_stripe_period * 0.35, w);
      r = Mix(r, room.rug_stripe, stripes);
      const double fringe = 1 - RectCoverage(a, b, room.rug_a0 + 0.06, room.rug_a1 - 0.06,
                                             room.rug_b0 + 0.06, room.rug_b1 - 0.06, w);
      r = Mix(r, room.rug_stripe * 0.8, fringe);
      c = Mix(c, r, rug);
    }
  }
  // Ambient occlusion near the walls.
  const double to_wall = room.half_size - std::max(std::abs(a), std::abs(b));
  return c * (1.0 - 0.3 * std::exp(-to_wall / 0.45));
}

Colour ShadeCeiling(const RoomDescription& room, double a, double b, double w) {
  const double panel = 0.6;
  Colour c = room.ceiling * (1.0 + 0.08 * Fbm(room.key + 41, a, b, 0.15, 2, w));
  const auto pa = static_cast<std::int64_t>(std::floor(a / panel));
  const auto pb = static_cast<std::int64_t>(std::floor(b / panel));
  if (Hash01(room.key + 42, pa / 2, pb / 2) < 0.12 && ((pa ^ pb) & 1) == 0) {
    c = Mix(c, Colour::Constant(1.0), DetailFade(w, panel));  // light panel
  }
  const double grid = std::max(PeriodicLines(a, panel, 0.02, w), PeriodicLines(b, panel, 0.02, w));
  return Mix(c, room.ceiling * 0.6, grid);
}

// Wall `wall` at coordinate s along it, height h.
Colour ShadeWall(const RoomDescription& room, int wall_index, double s, double h, double w) {
  const WallStyle& wall = room.walls[wall_index];
  const std::uint64_t key = room.key + 100 + 10 * wall_index;
  Colour base = wall.rail_height > 0 ? Mix(wall.lower, wall.upper, Step(h - wall.rail_height, w))
                                     : wall.upper;
  if (wall.stripe_period > 0) {
    const double stripes = PeriodicLines(s, wall.stripe_period, wall.stripe_period * 0.5, w);
    base *= 1.0 - wall.stripe_contrast * (stripes - 0.5);
  }
  Colour c = base * (1.0 + 0.12 * Fbm(key, s, h, 0.35, 4, w));  // plaster
  if (wall.rail_height > 0) {
    const double rail = Step(h - (wall.rail_height - 0.03), w) * Step(wall.rail_height + 0.03 - h, w);
    c = Mix(c, wall.rail, rail);
  }
  if (wall.band_height > 0) {
    const double band = Step(h - wall.band_height, w) * Step(wall.band_height + 0.12 - h, w);
    c = Mix(c, wall.band, band);
  }
  const double baseboard = Step(0.1 - h, w);
  c = Mix(c, wall.baseboard, baseboard);
  for (const Decoration& d : wall.decorations) {
    const double coverage = RectCoverage(s, h, d.s0, d.s1, d.h0, d.h1, w);
    if (coverage <= 0) continue;
    c = Mix(c, ShadeDecoration(d, key + 1, s, h, w), coverage);
  }
  // Ambient occlusion at the floor, the ceiling and the corners; per-wall light.
  const double occlusion = 1.0 - 0.22 * std::exp(-h / 0.3) - 0.15 * std::exp(-(room.height - h) / 0.3) -
                           0.22 * std::exp(-(room.half_size - std::abs(s)) / 0.45);
  return c * (occlusion * wall.brightness);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// ProceduralScene

ProceduralScene::ProceduralScene(const Rig& rig, const ProceduralSceneOptions& options) {
  rig.Validate();
  MARKERLESS_CHECK(std::isfinite(options.room_half_size_m) && options.room_half_size_m > 0,
                   "room_half_size_m must be > 0, got {}", options.room_half_size_m);
  MARKERLESS_CHECK(std::isfinite(options.wall_height_m) && options.wall_height_m > 0,
                   "wall_height_m must be > 0, got {}", options.wall_height_m);
  MARKERLESS_CHECK(std::isfinite(options.floor_tile_m) && options.floor_tile_m > 0,
                   "floor_tile_m must be > 0, got {}", options.floor_tile_m);
  MARKERLESS_CHECK(std::isfinite(options.texture_contrast) && options.texture_contrast >= 0,
                   "texture_contrast must be >= 0, got {}", options.texture_contrast);
  MARKERLESS_CHECK(std::isfinite(options.vignetting) && options.vignetting >= 0 && options.vignetting < 1,
                   "vignetting must be in [0, 1), got {}", options.vignetting);
  const FloorFrame frame = MakeFloorFrame(options.world_up);

  // Grow the room so that every camera centre is at least 0.5 m inside.
  double half_size = options.room_half_size_m, height = options.wall_height_m;
  for (const Camera& camera : rig.cameras) {
    const Eigen::Vector3d c = camera.CentreInWorld();
    const double ch = c.dot(frame.up);
    if (!(ch > 0)) {
      MARKERLESS_THROW(InvalidInputError,
                       "procedural scene: camera '{}' is at height {} m, not above the floor "
                       "(world_up . x = 0 with world_up = ({}, {}, {})); is the rig's world up "
                       "another axis (markerless synth --rig-up z)?",
                       camera.name, ch, frame.up.x(), frame.up.y(), frame.up.z());
    }
    half_size = std::max({half_size, std::abs(c.dot(frame.e1)) + 0.5, std::abs(c.dot(frame.e2)) + 0.5});
    height = std::max(height, ch + 0.5);
  }
  room_half_size_m_ = half_size;
  wall_height_m_ = height;
  const RoomDescription room = DescribeRoom(options, half_size, height);
  const double contrast = options.texture_contrast;

  images_.reserve(rig.cameras.size());
  floor_points_.reserve(rig.cameras.size());
  for (const Camera& camera : rig.cameras) {
    RgbImage image(camera.width, camera.height);
    Image<float, 3> floor(camera.width, camera.height, kNaN);
    const Eigen::Vector3d origin = camera.CentreInWorld();
    const double oa = origin.dot(frame.e1), ob = origin.dot(frame.e2), oh = origin.dot(frame.up);
    const Eigen::Matrix3d world_from_cam = camera.cam_from_world.linear().transpose();
    const double half_w = 0.5 * camera.width, half_h = 0.5 * camera.height;
    const double corner2 = half_w * half_w + half_h * half_h;
    const double pixel_angle = 1.0 / std::max(camera.fx, camera.fy);  // [rad] near the axis
    for (int y = 0; y < camera.height; ++y) {
      for (int x = 0; x < camera.width; ++x) {
        const Eigen::Vector2d n = camera.PixelToNormalized({double(x), double(y)});
        const Eigen::Vector3d ray_in_cam(n.x(), n.y(), 1.0);
        const double ray_norm = ray_in_cam.norm();
        const Eigen::Vector3d d = world_from_cam * (ray_in_cam / ray_norm);
        const double da = d.dot(frame.e1), db = d.dot(frame.e2), dh = d.dot(frame.up);
        // Exit of the ray from the box [-L, L]^2 x [0, H] (the camera is inside it).
        double t = std::numeric_limits<double>::infinity();
        Surface surface = Surface::kWall;
        int wall = 0;
        if (da > 1e-12) { const double ta = (half_size - oa) / da; if (ta < t) { t = ta; wall = 0; } }
        if (da < -1e-12) { const double ta = (-half_size - oa) / da; if (ta < t) { t = ta; wall = 1; } }
        if (db > 1e-12) { const double tb = (half_size - ob) / db; if (tb < t) { t = tb; wall = 2; } }
        if (db < -1e-12) { const double tb = (-half_size - ob) / db; if (tb < t) { t = tb; wall = 3; } }
        double cos_incidence = 0;
        if (dh < -1e-12) {
          const double th = -oh / dh;
          if (th < t) { t = th; surface = Surface::kFloor; }
        } else if (dh > 1e-12) {
          const double th = (height - oh) / dh;
          if (th < t) { t = th; surface = Surface::kCeiling; }
        }
        const double pa = oa + t * da, pb = ob + t * db, ph = oh + t * dh;
        Colour c;
        // Pixel footprint on the surface [m]: distance x the pixel's angular size (about
        // 1 / (f |ray|) off axis) / cos(incidence), the cosine floored at 0.05.
        const double along = t * pixel_angle / ray_norm;
        switch (surface) {
          case Surface::kFloor:
          case Surface::kCeiling: cos_incidence = std::abs(dh); break;
          case Surface::kWall: cos_incidence = (wall < 2) ? std::abs(da) : std::abs(db); break;
        }
        const double footprint = along / std::max(cos_incidence, 0.05);
        if (surface == Surface::kFloor) {
          c = ShadeFloor(room, pa, pb, footprint);
          const Eigen::Vector3d p = pa * frame.e1 + pb * frame.e2;  // h = 0 exactly
          float* out = floor.pixel(x, y);
          out[0] = static_cast<float>(p.x());
          out[1] = static_cast<float>(p.y());
          out[2] = static_cast<float>(p.z());
        } else if (surface == Surface::kCeiling) {
          c = ShadeCeiling(room, pa, pb, footprint);
        } else {
          // s runs along each wall, counter-clockwise seen from above.
          const double s = wall == 0 ? pb : wall == 1 ? -pb : wall == 2 ? -pa : pa;
          c = ShadeWall(room, wall, s, ph, footprint);
        }
        // Contrast about a flat per-surface colour, then distance falloff and vignetting.
        if (contrast != 1.0) {
          const Colour flat = surface == Surface::kFloor   ? Mix(room.tile_a, room.tile_b, 0.5)
                              : surface == Surface::kCeiling ? room.ceiling
                                                           : room.walls[wall].upper * room.walls[wall].brightness;
          c = flat + contrast * (c - flat);
        }
        const double du = x - (camera.width - 1) * 0.5, dv = y - (camera.height - 1) * 0.5;
        const double light = (1.0 / (1.0 + 0.02 * t)) * (1.0 - options.vignetting * (du * du + dv * dv) / corner2);
        std::uint8_t* out = image.pixel(x, y);
        for (int k = 0; k < 3; ++k) {
          out[k] = static_cast<std::uint8_t>(std::lround(std::clamp(255.0 * c[k] * light, 0.0, 255.0)));
        }
      }
    }
    images_.push_back(std::move(image));
    floor_points_.push_back(std::move(floor));
  }
}

void ProceduralScene::Render(int camera_index, double /*time_s*/, RgbImage* image) const {
  MARKERLESS_CHECK(camera_index >= 0 && camera_index < NumCameras(),
                   "camera index {} out of range [0, {})", camera_index, NumCameras());
  const RgbImage& source = images_[camera_index];
  image->width = source.width;
  image->height = source.height;
  image->data.resize(source.data.size());
  std::copy(source.data.begin(), source.data.end(), image->data.begin());
}

const Image<float, 3>& ProceduralScene::FloorPoints(int camera_index) const {
  MARKERLESS_CHECK(camera_index >= 0 && camera_index < NumCameras(),
                   "camera index {} out of range [0, {})", camera_index, NumCameras());
  return floor_points_[camera_index];
}

std::unique_ptr<Backdrop> MakeProceduralScene(const Rig& rig, const ProceduralSceneOptions& options) {
  return std::make_unique<ProceduralScene>(rig, options);
}

// ---------------------------------------------------------------------------------------------
// VideoBackdrop

std::array<Eigen::Vector2d, 4> VideoCropWindow::Corners() const {
  const double c = std::cos(rotation_rad), s = std::sin(rotation_rad);
  const double flip_sign = flip ? -1.0 : 1.0;
  std::array<Eigen::Vector2d, 4> corners;
  const std::array<Eigen::Vector2d, 4> local = {
      Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(0.5, -0.5), Eigen::Vector2d(0.5, 0.5),
      Eigen::Vector2d(-0.5, 0.5)};
  for (int k = 0; k < 4; ++k) {
    const double lx = flip_sign * local[k].x() * crop_width, ly = local[k].y() * crop_height;
    corners[k] = centre + Eigen::Vector2d(c * lx - s * ly, s * lx + c * ly);
  }
  return corners;
}

VideoBackdrop::VideoBackdrop(const std::filesystem::path& video, const Rig& rig,
                             const VideoBackdropOptions& options) {
  rig.Validate();
  const FractionRect& region = options.allowed_region;
  MARKERLESS_CHECK(region.x0 >= 0 && region.x0 < region.x1 && region.x1 <= 1 && region.y0 >= 0 &&
                       region.y0 < region.y1 && region.y1 <= 1,
                   "allowed_region must satisfy 0 <= x0 < x1 <= 1 and 0 <= y0 < y1 <= 1, got "
                   "[{}, {}] x [{}, {}]", region.x0, region.x1, region.y0, region.y1);
  MARKERLESS_CHECK(options.min_crop_fraction > 0 && options.min_crop_fraction <= options.max_crop_fraction &&
                       options.max_crop_fraction <= 1,
                   "crop fractions must satisfy 0 < min <= max <= 1, got min {} max {}",
                   options.min_crop_fraction, options.max_crop_fraction);
  MARKERLESS_CHECK(options.max_rotation_deg >= 0 && options.max_rotation_deg <= 30,
                   "max_rotation_deg must be in [0, 30], got {}", options.max_rotation_deg);
  MARKERLESS_CHECK(options.time_offset_max_s >= 0 && std::isfinite(options.time_offset_max_s),
                   "time_offset_max_s must be >= 0, got {}", options.time_offset_max_s);
  MARKERLESS_CHECK(options.max_working_width >= 16, "max_working_width must be >= 16, got {}",
                   options.max_working_width);
  const FloorFrame frame = MakeFloorFrame(options.world_up);

  VideoReader reader(video);
  video_width_ = reader.width();
  video_height_ = reader.height();
  frame_rate_hz_ = reader.frame_rate_hz() > 0 ? reader.frame_rate_hz() : 30.0;
  // The kept region in whole pixels.
  const int rx0 = std::clamp(static_cast<int>(std::floor(region.x0 * video_width_)), 0, video_width_ - 1);
  const int rx1 = std::clamp(static_cast<int>(std::ceil(region.x1 * video_width_)), rx0 + 1, video_width_);
  const int ry0 = std::clamp(static_cast<int>(std::floor(region.y0 * video_height_)), 0, video_height_ - 1);
  const int ry1 = std::clamp(static_cast<int>(std::ceil(region.y1 * video_height_)), ry0 + 1, video_height_);
  const int region_w = rx1 - rx0, region_h = ry1 - ry0;
  const double scale = std::min(1.0, static_cast<double>(options.max_working_width) / region_w);
  const int kept_w = std::max(1, static_cast<int>(std::lround(region_w * scale)));
  const int kept_h = std::max(1, static_cast<int>(std::lround(region_h * scale)));
  const double scale_x = static_cast<double>(kept_w) / region_w;
  const double scale_y = static_cast<double>(kept_h) / region_h;
  region_origin_ = Eigen::Vector2d(rx0, ry0);
  working_scale_ = scale_x;

  RgbImage decoded;
  while (reader.Read(&decoded)) {
    MARKERLESS_CHECK(decoded.width == video_width_ && decoded.height == video_height_,
                     "video '{}': frame {} is {}x{}, expected {}x{}", video.string(),
                     frames_.size(), decoded.width, decoded.height, video_width_, video_height_);
    const cv::Mat full(decoded.height, decoded.width, CV_8UC3, decoded.data.data());
    const cv::Mat roi = full(cv::Rect(rx0, ry0, region_w, region_h));
    RgbImage kept(kept_w, kept_h);
    cv::Mat kept_mat(kept_h, kept_w, CV_8UC3, kept.data.data());
    if (kept_w == region_w && kept_h == region_h) {
      roi.copyTo(kept_mat);
    } else {
      cv::resize(roi, kept_mat, kept_mat.size(), 0, 0, cv::INTER_AREA);
    }
    frames_.push_back(std::move(kept));
  }
  if (frames_.empty()) {
    MARKERLESS_THROW(IoError, "video '{}': no frame could be decoded", video.string());
  }

  // Region edges in video pixel coordinates (pixel centres at integers).
  const double ex0 = region.x0 * video_width_ - 0.5, ex1 = region.x1 * video_width_ - 0.5;
  const double ey0 = region.y0 * video_height_ - 0.5, ey1 = region.y1 * video_height_ - 0.5;
  const double max_rotation = options.max_rotation_deg * std::numbers::pi / 180.0;
  for (int k = 0; k < rig.NumCameras(); ++k) {
    const Camera& camera = rig.cameras[k];
    RandomStream random(options.seed, 0x766964656Full + static_cast<std::uint64_t>(k));  // "video"
    VideoCropWindow window;
    // Draw order is fixed (fraction, rotation, flip, offset, centre) for reproducibility.
    const double fraction = random.Uniform(options.min_crop_fraction, options.max_crop_fraction);
    window.rotation_rad = random.Uniform(-max_rotation, max_rotation);
    window.flip = options.allow_flip && random.Uniform() < 0.5;
    window.time_offset_s = random.Uniform(0.0, options.time_offset_max_s);
    const double aspect = static_cast<double>(camera.width) / camera.height;
    const double ac = std::abs(std::cos(window.rotation_rad)), as = std::abs(std::sin(window.rotation_rad));
    // The largest crop of the range, rotated, must fit the region (slightly inside); when it does
    // not, the whole range [min, max] is scaled down by the same factor.
    const double max_h = options.max_crop_fraction * video_height_, max_w = aspect * max_h;
    const double fit = std::min({1.0, (ex1 - ex0) / (max_w * ac + max_h * as),
                                 (ey1 - ey0) / (max_w * as + max_h * ac)}) * (1.0 - 1e-6);
    const double h = fit * fraction * video_height_, w = aspect * h;
    const double bw = w * ac + h * as, bh = w * as + h * ac;
    window.crop_width = w;
    window.crop_height = h;
    window.centre = Eigen::Vector2d(random.Uniform(ex0 + bw / 2, ex1 - bw / 2),
                                    random.Uniform(ey0 + bh / 2, ey1 - bh / 2));
    windows_.push_back(window);

    // Camera pixel (u, v) -> video pixel p = centre + R (fs (u - (W-1)/2) w/W, (v - (H-1)/2) h/H)
    // -> kept pixel q = (p - origin + 0.5) scale - 0.5 (per axis).
    const double c = std::cos(window.rotation_rad), s = std::sin(window.rotation_rad);
    const double fs = window.flip ? -1.0 : 1.0;
    const double sx = fs * w / camera.width, sy = h / camera.height;
    const double u0 = (camera.width - 1) * 0.5, v0 = (camera.height - 1) * 0.5;
    // p = centre + [c -s; s c] diag(sx, sy) ((u, v) - (u0, v0))
    const double a00 = c * sx, a01 = -s * sy, a10 = s * sx, a11 = c * sy;
    const double px0 = window.centre.x() - a00 * u0 - a01 * v0;
    const double py0 = window.centre.y() - a10 * u0 - a11 * v0;
    kept_from_camera_.push_back({a00 * scale_x, a01 * scale_x, (px0 - rx0 + 0.5) * scale_x - 0.5,
                                 a10 * scale_y, a11 * scale_y, (py0 - ry0 + 0.5) * scale_y - 0.5});
    camera_width_.push_back(camera.width);
    camera_height_.push_back(camera.height);
    floor_points_.push_back(InfiniteFloorPoints(camera, frame.up));
  }
}

VideoBackdrop::~VideoBackdrop() = default;

int VideoBackdrop::FrameIndexAt(int camera_index, double time_s) const {
  MARKERLESS_CHECK(camera_index >= 0 && camera_index < NumCameras(),
                   "camera index {} out of range [0, {})", camera_index, NumCameras());
  MARKERLESS_CHECK(std::isfinite(time_s), "time must be finite, got {}", time_s);
  const auto n = static_cast<std::int64_t>(frames_.size());
  if (n == 1) return 0;
  const std::int64_t period = 2 * (n - 1);
  const auto k = static_cast<std::int64_t>(
      std::floor((windows_[camera_index].time_offset_s + time_s) * frame_rate_hz_ + 0.5));
  std::int64_t m = k % period;
  if (m < 0) m += period;
  return static_cast<int>(m <= n - 1 ? m : period - m);
}

void VideoBackdrop::Render(int camera_index, double time_s, RgbImage* image) const {
  const int index = FrameIndexAt(camera_index, time_s);
  const int width = camera_width_[camera_index], height = camera_height_[camera_index];
  image->width = width;
  image->height = height;
  image->data.resize(static_cast<std::size_t>(width) * height * 3);
  const RgbImage& source = frames_[index];
  // cv::Mat headers over our buffers (the source is only read).
  const cv::Mat source_mat(source.height, source.width, CV_8UC3,
                           const_cast<std::uint8_t*>(source.data.data()));
  cv::Mat target(height, width, CV_8UC3, image->data.data());
  const std::array<double, 6>& a = kept_from_camera_[camera_index];
  const cv::Matx23d kept_from_camera(a[0], a[1], a[2], a[3], a[4], a[5]);
  cv::warpAffine(source_mat, target, kept_from_camera, target.size(),
                 cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
}

const Image<float, 3>& VideoBackdrop::FloorPoints(int camera_index) const {
  MARKERLESS_CHECK(camera_index >= 0 && camera_index < NumCameras(),
                   "camera index {} out of range [0, {})", camera_index, NumCameras());
  return floor_points_[camera_index];
}

const VideoCropWindow& VideoBackdrop::crop_window(int camera_index) const {
  MARKERLESS_CHECK(camera_index >= 0 && camera_index < NumCameras(),
                   "camera index {} out of range [0, {})", camera_index, NumCameras());
  return windows_[camera_index];
}

std::unique_ptr<Backdrop> MakeVideoBackdrop(const std::filesystem::path& video, const Rig& rig,
                                            const VideoBackdropOptions& options) {
  return std::make_unique<VideoBackdrop>(video, rig, options);
}

// ---------------------------------------------------------------------------------------------
// Specs

bool IsVideoPath(std::string_view path) {
  static constexpr std::array<std::string_view, 6> kExtensions = {".mp4", ".avi", ".mov",
                                                                  ".mkv", ".webm", ".m4v"};
  for (std::string_view extension : kExtensions) {
    if (path.size() <= extension.size()) continue;
    const std::string_view tail = path.substr(path.size() - extension.size());
    if (std::equal(tail.begin(), tail.end(), extension.begin(), [](char a, char b) {
          return std::tolower(static_cast<unsigned char>(a)) == b;
        })) {
      return true;
    }
  }
  return false;
}

std::unique_ptr<Backdrop> MakeBackdrop(std::string_view spec, const Rig& rig, std::uint64_t seed,
                                       const Eigen::Vector3d& world_up) {
  constexpr std::string_view kForms =
      "expected 'procedural', 'procedural:SEED', 'video:PATH' or a video file path (.mp4 .avi "
      ".mov .mkv .webm .m4v)";
  if (spec == "procedural" || spec.starts_with("procedural:")) {
    ProceduralSceneOptions options;
    options.seed = seed;
    options.world_up = world_up;
    if (spec.starts_with("procedural:")) {
      const std::string_view text = spec.substr(std::string_view("procedural:").size());
      std::uint64_t value = 0;
      const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
      if (text.empty() || error != std::errc() || end != text.data() + text.size()) {
        MARKERLESS_THROW(InvalidInputError,
                         "backdrop '{}': the seed '{}' is not a non-negative integer; {}", spec,
                         text, kForms);
      }
      options.seed = value;
    }
    return MakeProceduralScene(rig, options);
  }
  std::string_view path = spec;
  if (spec.starts_with("video:")) {
    path = spec.substr(std::string_view("video:").size());
    if (path.empty()) {
      MARKERLESS_THROW(InvalidInputError, "backdrop '{}': no video path after 'video:'; {}", spec,
                       kForms);
    }
  } else if (!IsVideoPath(spec)) {
    MARKERLESS_THROW(InvalidInputError, "unknown backdrop '{}'; {}", spec, kForms);
  }
  VideoBackdropOptions options;
  options.seed = seed;
  options.world_up = world_up;
  return MakeVideoBackdrop(std::filesystem::path(std::string(path)), rig, options);
}

}  // namespace markerless
