// Backdrops: what the cameras of a synthetic capture see behind the actor.
//
// Conventions: camera/camera.h (metres, radians, pixel centres at integer coordinates) and
// image/image.h (RGB order). The floor is the plane world_up . x = 0 of the rig's world frame;
// `world_up` is any unit vector (normalised internally).
//
// Two kinds:
//  - ProceduralScene: a square textured room (tiled floor, plaster walls with doors, posters,
//    cabinets, windows and stripes, a panelled ceiling) ray-cast once per camera at construction.
//    Static: Render returns the same image at every time (the frame renderer adds noise and gain).
//  - VideoBackdrop: per-camera crops/warps of a real video (e.g. ../shared/data/sports2d/demo.mp4),
//    each camera at its own time offset, the video playing ping-pong. The video has no geometry:
//    its floor points are those of an imaginary infinite floor plane (see VideoBackdrop).
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string_view>
#include <vector>

#include "markerless/camera/rig.h"
#include "markerless/image/image.h"

namespace markerless {

// What the cameras see behind the actor. Implementations are immutable after construction and
// Render is thread-safe. time_s: capture time [s] (background-only frames use their own times).
class Backdrop {
 public:
  virtual ~Backdrop() = default;
  // Writes the backdrop seen by camera camera_index at time time_s into *image (resized to the
  // camera size; no allocation when it already has that size).
  virtual void Render(int camera_index, double time_s, RgbImage* image) const = 0;
  // Per pixel of camera camera_index: the world point [m] where the pixel ray meets the floor
  // plane (world_up . x = 0) when the floor is what the pixel shows, else NaN (all 3 values).
  // Used for floor shadows.
  virtual const Image<float, 3>& FloorPoints(int camera_index) const = 0;
  virtual int NumCameras() const = 0;
};

struct ProceduralSceneOptions {
  std::uint64_t seed = 1;                // textures, colours and the wall decorations
  Eigen::Vector3d world_up = {0, 1, 0};  // unit (normalised internally)
  // Square room around the origin (|e1 . x|, |e2 . x| <= half size on the floor plane); walls up
  // to wall_height_m, a ceiling above. Both grow when needed so that every camera centre lies
  // at least 0.5 m inside the room (cameras outside would see the back of the walls).
  double room_half_size_m = 6.0;
  double wall_height_m = 4.0;
  double floor_tile_m = 0.5;       // floor tile size [m]; tiles have grout and value-noise grain
  double texture_contrast = 1.0;   // scales every texture deviation from the base colours (0 = flat)
  double vignetting = 0.25;        // brightness loss at the image corners (fraction), radial^2
};

// The procedural room. Each pixel's ray (the full lens model: Camera::PixelToNormalized) is
// intersected with the floor, the four walls and the ceiling; the nearest hit is coloured by
// seeded hash-based value noise and shapes (util/random.h MixSeed; no global random state),
// filtered by the pixel's footprint on the surface so distant grout and stripes fade instead of
// aliasing, darkened near room corners (ambient occlusion) and with distance, and vignetted.
// Everything is a pure function of the options and the rig: the same seed gives bit-identical
// images. Throws InvalidInputError for a bad rig or options, or a camera below the floor.
class ProceduralScene final : public Backdrop {
 public:
  ProceduralScene(const Rig& rig, const ProceduralSceneOptions& options);

  void Render(int camera_index, double time_s, RgbImage* image) const override;
  const Image<float, 3>& FloorPoints(int camera_index) const override;
  int NumCameras() const override { return static_cast<int>(images_.size()); }

  double room_half_size_m() const { return room_half_size_m_; }  // after growing (see options)
  double wall_height_m() const { return wall_height_m_; }

 private:
  std::vector<RgbImage> images_;
  std::vector<Image<float, 3>> floor_points_;
  double room_half_size_m_ = 0;
  double wall_height_m_ = 0;
};

std::unique_ptr<Backdrop> MakeProceduralScene(const Rig& rig, const ProceduralSceneOptions& options);

// A rectangle of an image as fractions of its width (x) and height (y): [x0, x1] x [y0, y1].
struct FractionRect {
  double x0 = 0, y0 = 0, x1 = 1, y1 = 1;
};

struct VideoBackdropOptions {
  std::uint64_t seed = 1;                // crop windows, flips, rotations and time offsets
  Eigen::Vector3d world_up = {0, 1, 0};  // unit; for FloorPoints
  // Crop height / video height, drawn per camera in [min, max]; the crop has the camera's aspect
  // ratio. When the largest crop (max, rotated) does not fit inside allowed_region, the whole
  // range is scaled down by the factor that makes it fit, so crops still vary in size (with the
  // defaults and demo.mp4 at 4:3: crop heights about 255-398 video pixels).
  double min_crop_fraction = 0.45, max_crop_fraction = 0.7;
  bool allow_flip = true;          // mirror the crop horizontally with probability 1/2
  double max_rotation_deg = 4.0;   // small per-camera rotation of the crop, uniform in [-max, max]
  double time_offset_max_s = 3.0;  // each camera starts at its own video time in [0, max]
  // The part of the video frame crops may come from. Default: the right part above the lawn of
  // sports2d/demo.mp4 (tree crowns with leaves moving in the wind, an apartment block, the big
  // tree trunk, exposure changes). Found by looking at every 5th frame: the man on the box
  // (x 0.28-0.55, top at y 0.04) jumps through the tree at x up to 0.67, y 0.15-0.45 (frames
  // 164-188) and the walker crosses x 0-0.9 below y 0.55 (her head at y ~0.56), so no person
  // enters [0.70, 1] x [0, 0.52] in any of the 230 frames. (The left part [0, 0.25] x [0, 0.5],
  // buildings, mountain and sky, is also person-free but almost static.)
  FractionRect allowed_region = {0.70, 0.0, 1.0, 0.52};
  // Decoded frames are kept in memory (only allowed_region of them) downscaled so that the kept
  // region is at most this wide [pixels] (never upscaled).
  int max_working_width = 960;
};

// One camera's view into the video: the crop rectangle of size crop_width x crop_height [video
// pixels], centred at `centre` (video pixel coordinates of the full frame), rotated by
// rotation_rad (image x towards image y), mirrored when `flip`; video time offset [s].
struct VideoCropWindow {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double crop_width = 0, crop_height = 0;
  double rotation_rad = 0;
  bool flip = false;
  double time_offset_s = 0;
  // The four corners of the crop (of the pixel span, i.e. edges not centres) in full-frame video
  // pixel coordinates: camera top-left, top-right, bottom-right, bottom-left.
  std::array<Eigen::Vector2d, 4> Corners() const;
};

// A real video as a backdrop. The whole video is decoded once at construction (VideoReader) and
// kept in memory (allowed_region only, downscaled to max_working_width). Render(camera, t) shows
// video frame FrameIndexAt(camera, t), the crop window of that camera warped bilinearly to the
// camera size: camera pixel (u, v) samples the video at
//   centre + R(rotation) * (s (u - (W - 1) / 2) w / W, (v - (H - 1) / 2) h / H),  s = -1 if flip,
// with W x H the camera size and w x h the crop size.
// Floor points: the video has no geometry, so the actor is taken to stand on an imaginary
// infinite floor (world_up . x = 0); every pixel whose ray goes down towards it (camera above the
// floor) gets the ray-floor intersection, so shadows fall wherever the ray meets the floor below
// the horizon (whatever the video shows there). Pixels at or above the horizon are NaN.
class VideoBackdrop final : public Backdrop {
 public:
  // IoError when the video cannot be opened or has no frame; InvalidInputError for bad options.
  VideoBackdrop(const std::filesystem::path& video, const Rig& rig,
                const VideoBackdropOptions& options);
  ~VideoBackdrop() override;

  void Render(int camera_index, double time_s, RgbImage* image) const override;
  const Image<float, 3>& FloorPoints(int camera_index) const override;
  int NumCameras() const override { return static_cast<int>(windows_.size()); }

  const VideoCropWindow& crop_window(int camera_index) const;
  int video_width() const { return video_width_; }  // full frame [pixels]
  int video_height() const { return video_height_; }
  double video_frame_rate_hz() const { return frame_rate_hz_; }
  int num_video_frames() const { return static_cast<int>(frames_.size()); }
  // The video frame shown at time_s: round((time_offset_s + time_s) * fps) folded ping-pong
  // into [0, N - 1] (period 2 (N - 1): 0, 1, ..., N - 1, N - 2, ..., 1, 0, 1, ...).
  int FrameIndexAt(int camera_index, double time_s) const;

 private:
  std::vector<RgbImage> frames_;  // allowed region of each frame, downscaled by working_scale_
  Eigen::Vector2d region_origin_ = Eigen::Vector2d::Zero();  // kept region's left/top edge [video px]
  double working_scale_ = 1;      // kept pixels per video pixel
  int video_width_ = 0, video_height_ = 0;
  double frame_rate_hz_ = 0;
  std::vector<VideoCropWindow> windows_;
  std::vector<std::array<double, 6>> kept_from_camera_;  // affine, row-major 2x3, pixel centres
  std::vector<int> camera_width_, camera_height_;
  std::vector<Image<float, 3>> floor_points_;
};

std::unique_ptr<Backdrop> MakeVideoBackdrop(const std::filesystem::path& video, const Rig& rig,
                                            const VideoBackdropOptions& options);

// True for paths ending in a video extension (.mp4 .avi .mov .mkv .webm .m4v, any case).
bool IsVideoPath(std::string_view path);

// Spec: "procedural" (seeded by `seed`), "procedural:SEED" (its own seed), "video:PATH", or a
// bare PATH ending in a video extension (both seeded by `seed`). InvalidInputError for anything
// else (naming the spec and the accepted forms); IoError for a video that cannot be read.
std::unique_ptr<Backdrop> MakeBackdrop(std::string_view spec, const Rig& rig, std::uint64_t seed,
                                       const Eigen::Vector3d& world_up);

}  // namespace markerless
