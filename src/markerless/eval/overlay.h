// Visual overlays of a tracking result on the camera images (`markerless overlay`).
//
// Per camera and drawn frame the overlay shows, on the camera image:
//   - the tracked body's silhouette OUTLINE: the result's body posed by the frame's state
//     (DofLayout::FrameFromState, PoseSkin), rendered at the camera's full resolution
//     (SilhouetteRenderer), its outer contour (ExtractOuterContour) thickened to the style's line
//     width w: contour pixels plus (w - 1) / 2 px inward and w / 2 px outward (Chebyshev);
//   - the tracked 15-joint stick figure (the result's joints projected through the camera; bones
//     pelvis-thorax-head, thorax-shoulder-elbow-wrist, pelvis-hip-knee-ankle): bones as lines,
//     joints as dots, FILLED on the body's left side and the midline, rings around a dark centre
//     on its right side (so a left/right swap is visible);
//   - the ground truth, when the capture has it, in a second colour: the ground-truth joints'
//     stick figure and the outline of the ground-truth mask. Truth is drawn first, tracked on top;
//   - a legend (top left) and a label "camera  frame N  err X mm" (bottom left; the error is the
//     mean distance over the 15 joints, when ground-truth joints exist).
// Colours are from the Okabe-Ito palette, distinguishable by colour-blind readers: tracked orange,
// ground truth blue.
//
// Pixel convention (camera.h / image.h): pixel (x, y) is column x, row y with its centre at pixel
// coordinates (x, y); a joint projecting to (u, v) is drawn centred at (u, v) (sub-pixel).
// Line widths and radii are given for a 640 x 480 image and scaled by max(width, height) / 640.
//
// Output folder (WriteOverlays):
//   <camera>/NNNNNN.png   the overlay of capture frame NNNNNN (6 digits), full camera resolution
//   <camera>.mp4          the drawn frames in order at the capture's frame rate (unless !video)
//   contact_sheet.png     all chosen cameras (columns) x sheet frames (rows), tiles downscaled by
//                         sheet_scale (layout: MakeContactSheet)
// Every item depends only on its inputs, so the output is identical for any thread count.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "markerless/body/body_model.h"
#include "markerless/body/joint_map.h"
#include "markerless/body/skinning.h"
#include "markerless/camera/camera.h"
#include "markerless/image/image.h"
#include "markerless/io/capture.h"
#include "markerless/render/silhouette.h"
#include "markerless/io/tracking_result.h"

namespace markerless {

struct OverlayColour {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const OverlayColour&) const = default;
};
inline constexpr OverlayColour kTrackedColour{230, 159, 0};  // Okabe-Ito orange
inline constexpr OverlayColour kTruthColour{0, 114, 178};    // Okabe-Ito blue

// The 14 bones of the stick figure, as pairs of evaluation joints (body/joint_map.h).
std::span<const std::pair<EvalJoint, EvalJoint>> StickFigureBones();

// Joint positions in EvalJoint order [m, world frame].
using EvalJointArray = std::array<Eigen::Vector3d, kNumEvalJoints>;

struct OverlayStyle {
  double line_width_px = 2.0;    // outline and bone width at 640 x 480 [px]
  double joint_radius_px = 4.0;  // joint dot radius at 640 x 480 [px]
  bool outline = true;           // draw silhouette outlines (tracked and truth)
  bool skeleton = true;          // draw stick figures (tracked and truth)
  bool truth = true;             // draw the ground truth when given
  bool text = true;              // legend and label
  bool Check(std::string* why = nullptr) const;  // widths finite and > 0
  // The widths for an image of this size: max(1, round(w * max(width, height) / 640)).
  int LineWidth(int width, int height) const;
  int JointRadius(int width, int height) const;
};

// What one view shows at one frame. Null members are not drawn.
struct ViewOverlay {
  const BitMask* tracked_mask = nullptr;       // tracked silhouette at the image size
  const EvalJointArray* tracked_joints = nullptr;
  const BitMask* truth_mask = nullptr;         // ground-truth silhouette at the image size
  const EvalJointArray* truth_joints = nullptr;
  std::string label;                           // bottom-left text ("" none)
};

// Projects any named points (a joints file of another tool: Pose2Sim's TRC, a C3D) through
// `camera` and draws each as a filled dot with a dark rim; points that are NaN, behind the camera
// or outside the image are skipped. Returns the number drawn.
int DrawPoints(const Camera& camera, const std::vector<Eigen::Vector3d>& points,
               OverlayColour colour, int radius_px, RgbImage* image);

// Paints the (dilated) outer contour of `mask` in `colour`; the mask must have the image's size
// (InvalidInputError otherwise). Returns the number of pixels painted.
std::int64_t DrawMaskOutline(const BitMask& mask, int line_width_px, OverlayColour colour,
                             RgbImage* image);
// Projects the joints through `camera` (image size = camera size) and draws the stick figure.
// Joints behind the camera are skipped with their bones.
void DrawStickFigure(const Camera& camera, const EvalJointArray& joints, OverlayColour colour,
                     int line_width_px, int joint_radius_px, RgbImage* image);
// Draws the layers of `view` enabled in `style` onto `image` (the camera's image, same size;
// InvalidInputError otherwise): truth outline, truth skeleton, tracked outline, tracked skeleton,
// then the legend and label when style.text.
void DrawViewOverlay(const Camera& camera, const ViewOverlay& view, const OverlayStyle& style,
                     RgbImage* image);

// Renders the full-resolution silhouette of a body posed by tracking states (no back-face culling,
// so any mesh renders exactly). Holds the skinning model; Render is const and thread-safe with one
// scratch per thread.
class BodySilhouetteRenderer {
 public:
  struct Scratch {
    SkinningScratch skin;
    SilhouetteRenderer renderer;
    Eigen::VectorXd frame;
  };
  explicit BodySilhouetteRenderer(const BodyModel& body);
  const DofLayout& layout() const { return layout_; }
  // Poses the body by `state` (layout().Size() values; InvalidInputError otherwise) and renders
  // it through `camera` into *mask (camera size).
  void Render(const Camera& camera, const Eigen::Ref<const Eigen::VectorXd>& state,
              Scratch* scratch, BitMask* mask) const;

 private:
  SkinningModel model_;
  DofLayout layout_;
};

// A legend entry: a name and its colour.
using LegendEntry = std::pair<std::string, OverlayColour>;
// "tracked" (kTrackedColour), and "ground truth" (kTruthColour) when show_truth.
std::vector<LegendEntry> TrackedLegend(bool show_truth);

// The contact sheet: tiles[row][column] (rows = frames, columns = cameras; an empty image leaves
// its cell blank) on a dark background; a header with a legend line (`legend`, e.g.
// TrackedLegend) and the column_names above the columns; row_labels drawn on the first tile of
// each row.
// Size: width = gap + sum_c (W_c + gap), height = header + sum_r (H_r + gap), with W_c the widest
// tile of column c, H_r the tallest of row r, gap = kContactSheetGapPx, header =
// kContactSheetHeaderPx. InvalidInputError for ragged rows or names of the wrong count.
inline constexpr int kContactSheetGapPx = 6;
inline constexpr int kContactSheetHeaderPx = 40;
RgbImage MakeContactSheet(const std::vector<std::vector<RgbImage>>& tiles,
                          const std::vector<std::string>& column_names,
                          const std::vector<std::string>& row_labels,
                          const std::vector<LegendEntry>& legend);

// Box-filtered downscale (OpenCV INTER_AREA) to round(scale * size) (at least 1 x 1 pixel).
RgbImage DownscaleImage(const RgbImage& image, double scale);

struct OverlayOptions {
  std::vector<int> frames;            // capture frames to draw, each tracked; empty: every tracked
  std::vector<std::string> cameras;   // camera names to draw; empty: all, in capture order
  bool video = true;                  // also write <camera>.mp4
  std::vector<int> sheet_frames;      // contact-sheet rows (tracked frames, need not be drawn);
                                      // empty: sheet_rows evenly spaced drawn frames
  int sheet_rows = 4;                 // default number of contact-sheet rows (>= 1)
  double sheet_scale = 0.5;           // contact-sheet tile size / camera image size, (0, 1]
  OverlayStyle style;
  int threads = 0;                    // 0: all cores; output identical for any count
  bool Check(std::string* why = nullptr) const;
};

struct OverlaySummary {
  std::vector<std::string> cameras;   // drawn cameras, in capture order
  std::vector<int> frames;            // drawn capture frames, increasing
  std::vector<int> sheet_frames;      // contact-sheet rows, increasing
  int images = 0;                     // PNG overlays written
  bool videos = false;                // <camera>.mp4 written
  bool truth_joints = false;          // ground-truth joints were drawn
  bool truth_masks = false;           // ground-truth mask outlines were drawn
  // Mean over drawn frames and cameras' frames of the 15-joint error [mm] (NaN: no truth joints).
  double mean_joint_error_mm = 0;
  int sheet_width = 0, sheet_height = 0;  // contact_sheet.png size [px]
  double seconds = 0;                 // wall time
  std::string ToString() const;       // one line
};

// The 15 joints of frame k of `joints`, reordered into EvalJoint order by name. InvalidInputError
// naming `what` and the missing joint when a HumanEva joint name is absent.
std::vector<EvalJointArray> JointsInEvalOrder(const GroundTruthJoints& joints, const std::string& what);

// The frames WriteOverlays draws and puts on the sheet, checked against the result (see there).
// default sheet: sheet_rows frames at drawn indices round(k (n - 1) / (rows - 1)), deduplicated.
std::vector<int> DefaultSheetFrames(const std::vector<int>& drawn_frames, int rows);

// Draws and writes every overlay (layout in the file comment) into out_dir, an existing folder
// (the caller stages it: util/staged_directory.h). InvalidInputError before anything is drawn for
// bad options, result frames outside the capture, states of the wrong size, result joints of the
// wrong count, a camera name the capture does not have (listing those it has), a frame or sheet
// frame that was not tracked. progress(done, total) counts drawn (camera, frame) images; it is
// called under a lock, possibly from worker threads.
OverlaySummary WriteOverlays(const Capture& capture, const TrackingResult& result,
                             const OverlayOptions& options, const std::filesystem::path& out_dir,
                             const std::function<void(int done, int total)>& progress = {});

}  // namespace markerless
