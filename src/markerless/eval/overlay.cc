#include "markerless/eval/overlay.h"

#include <fmt/format.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <set>

#include "markerless/body/kinematics.h"
#include "markerless/image/image_io.h"
#include "markerless/image/video_io.h"
#include "markerless/util/error.h"
#include "markerless/util/parallel.h"
#include "markerless/util/timer.h"

namespace markerless {

namespace fs = std::filesystem;

namespace {

using J = EvalJoint;
constexpr std::pair<EvalJoint, EvalJoint> kBones[] = {
    {J::kPelvis, J::kThorax},          {J::kThorax, J::kHead},
    {J::kThorax, J::kLeftShoulder},    {J::kLeftShoulder, J::kLeftElbow},
    {J::kLeftElbow, J::kLeftWrist},    {J::kThorax, J::kRightShoulder},
    {J::kRightShoulder, J::kRightElbow}, {J::kRightElbow, J::kRightWrist},
    {J::kPelvis, J::kLeftHip},         {J::kLeftHip, J::kLeftKnee},
    {J::kLeftKnee, J::kLeftAnkle},     {J::kPelvis, J::kRightHip},
    {J::kRightHip, J::kRightKnee},     {J::kRightKnee, J::kRightAnkle},
};

bool IsRightSide(EvalJoint joint) {
  switch (joint) {
    case J::kRightShoulder: case J::kRightElbow: case J::kRightWrist:
    case J::kRightHip: case J::kRightKnee: case J::kRightAnkle:
      return true;
    default:
      return false;
  }
}

// OpenCV view of an RgbImage's buffer (no copy). The channels stay R, G, B, so colours are given
// to OpenCV as Scalar(r, g, b).
cv::Mat AsMat(RgbImage* image) {
  return cv::Mat(image->height, image->width, CV_8UC3, image->data.data());
}
cv::Mat AsMat(const RgbImage& image) {
  return cv::Mat(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.data.data()));
}
cv::Scalar ToScalar(OverlayColour colour) { return cv::Scalar(colour.r, colour.g, colour.b); }

void CheckImageSize(const RgbImage& image, int width, int height, const std::string& what) {
  if (image.width != width || image.height != height || !image.IsConsistent())
    MARKERLESS_THROW(InvalidInputError, "{}: image is {}x{}, expected {}x{}", what, image.width,
                     image.height, width, height);
}

// Fixed-point sub-pixel drawing: OpenCV's `shift` bits.
constexpr int kShift = 4;
constexpr double kShiftScale = 1 << kShift;
cv::Point FixedPoint(const Eigen::Vector2d& p) {
  return cv::Point(static_cast<int>(std::lround(p.x() * kShiftScale)),
                   static_cast<int>(std::lround(p.y() * kShiftScale)));
}

// Liang-Barsky: clips segment a-b to the box [lo, hi]^2 per axis; false when nothing is left.
// Keeps coordinates small enough for OpenCV's fixed-point drawing.
bool ClipSegment(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, Eigen::Vector2d* a,
                 Eigen::Vector2d* b) {
  const Eigen::Vector2d d = *b - *a;
  double t0 = 0, t1 = 1;
  for (int axis = 0; axis < 2; ++axis) {
    const double p[2] = {-d[axis], d[axis]};
    const double q[2] = {(*a)[axis] - lo[axis], hi[axis] - (*a)[axis]};
    for (int k = 0; k < 2; ++k) {
      if (p[k] == 0) {
        if (q[k] < 0) return false;
        continue;
      }
      const double t = q[k] / p[k];
      if (p[k] < 0) {
        t0 = std::max(t0, t);
      } else {
        t1 = std::min(t1, t);
      }
    }
  }
  if (t0 > t1) return false;
  const Eigen::Vector2d start = *a;
  *a = start + t0 * d;
  *b = start + t1 * d;
  return true;
}

double FontScale(int width, int height) {
  return std::max(0.35, 0.5 * std::max(width, height) / 640.0);
}

// White text with a dark outline (readable on any background); `origin` is the baseline start.
void PutOutlinedText(cv::Mat& mat, const std::string& text, cv::Point origin, double scale,
                     cv::Scalar colour = cv::Scalar(255, 255, 255)) {
  const int thickness = std::max(1, static_cast<int>(std::lround(scale * 2)));
  cv::putText(mat, text, origin, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0),
              thickness + 2, cv::LINE_AA);
  cv::putText(mat, text, origin, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
}

// Darkens a rectangle (clipped to the image) by half, as a backing for text.
void DarkenRect(cv::Mat& mat, cv::Rect rect) {
  rect &= cv::Rect(0, 0, mat.cols, mat.rows);
  if (rect.empty()) return;
  cv::Mat roi = mat(rect);
  roi.convertTo(roi, -1, 0.45, 0);
}

// Legend at the top-left corner: a colour swatch and a name per entry.
void DrawLegend(cv::Mat& mat, double scale, bool show_truth, cv::Point corner) {
  const std::vector<LegendEntry> entries = TrackedLegend(show_truth);
  int baseline = 0;
  const int thickness = std::max(1, static_cast<int>(std::lround(scale * 2)));
  const cv::Size text_size =
      cv::getTextSize("ground truth", cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &baseline);
  const int row_h = text_size.height + baseline + 4;
  const int swatch = std::max(8, text_size.height * 2);
  const int pad = 3;
  DarkenRect(mat, cv::Rect(corner.x, corner.y, pad * 3 + swatch + text_size.width,
                           pad * 2 + row_h * static_cast<int>(entries.size())));
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const int y = corner.y + pad + static_cast<int>(i) * row_h;
    const int mid = y + row_h / 2;
    cv::line(mat, cv::Point(corner.x + pad, mid), cv::Point(corner.x + pad + swatch, mid),
             ToScalar(entries[i].second), std::max(2, thickness + 1), cv::LINE_AA);
    PutOutlinedText(mat, entries[i].first,
                    cv::Point(corner.x + 2 * pad + swatch, y + text_size.height + 2), scale);
  }
}

void DrawLayers(const Camera& camera, const ViewOverlay& view, const OverlayStyle& style,
                RgbImage* image) {
  const int line = style.LineWidth(image->width, image->height);
  const int radius = style.JointRadius(image->width, image->height);
  if (style.truth) {
    if (style.outline && view.truth_mask) DrawMaskOutline(*view.truth_mask, line, kTruthColour, image);
    if (style.skeleton && view.truth_joints)
      DrawStickFigure(camera, *view.truth_joints, kTruthColour, line, radius, image);
  }
  if (style.outline && view.tracked_mask)
    DrawMaskOutline(*view.tracked_mask, line, kTrackedColour, image);
  if (style.skeleton && view.tracked_joints)
    DrawStickFigure(camera, *view.tracked_joints, kTrackedColour, line, radius, image);
}

void DrawText(const ViewOverlay& view, const OverlayStyle& style, RgbImage* image) {
  cv::Mat mat = AsMat(image);
  const double scale = FontScale(image->width, image->height);
  const bool show_truth = style.truth && (view.truth_mask || view.truth_joints);
  DrawLegend(mat, scale, show_truth, cv::Point(2, 2));
  if (!view.label.empty()) {
    int baseline = 0;
    const int thickness = std::max(1, static_cast<int>(std::lround(scale * 2)));
    const cv::Size size =
        cv::getTextSize(view.label, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &baseline);
    DarkenRect(mat, cv::Rect(2, image->height - size.height - baseline - 8,
                             size.width + 6, size.height + baseline + 6));
    PutOutlinedText(mat, view.label, cv::Point(5, image->height - baseline - 5), scale);
  }
}

// Mean distance over the 15 joints [m].
double MeanJointDistance(const EvalJointArray& a, const EvalJointArray& b) {
  double sum = 0;
  for (int i = 0; i < kNumEvalJoints; ++i) sum += (a[i] - b[i]).norm();
  return sum / kNumEvalJoints;
}

// Joints of every state by forward kinematics (when a result carries no joints).
std::vector<EvalJointArray> JointsFromStates(const BodyModel& body,
                                             const std::vector<Eigen::VectorXd>& states) {
  const EvalJointSet set = MakeEvalJointSet(body.skeleton);
  std::vector<EvalJointArray> joints;
  joints.reserve(states.size());
  JointTransforms world_from_joint;
  for (const Eigen::VectorXd& state : states) {
    ComputeJointTransforms(body.skeleton, body.layout.FrameFromState(state), &world_from_joint);
    joints.push_back(EvalJointPositions(set, world_from_joint));
  }
  return joints;
}

std::string FrameRangeText(const std::vector<int>& frames) {
  if (frames.empty()) return "none";
  return fmt::format("{}..{}", frames.front(), frames.back());
}

}  // namespace

std::span<const std::pair<EvalJoint, EvalJoint>> StickFigureBones() { return kBones; }

bool OverlayStyle::Check(std::string* why) const {
  auto fail = [why](std::string message) {
    if (why) *why = std::move(message);
    return false;
  };
  if (!std::isfinite(line_width_px) || line_width_px <= 0)
    return fail(fmt::format("overlay line width must be > 0 px, not {}", line_width_px));
  if (!std::isfinite(joint_radius_px) || joint_radius_px <= 0)
    return fail(fmt::format("overlay joint radius must be > 0 px, not {}", joint_radius_px));
  return true;
}

int OverlayStyle::LineWidth(int width, int height) const {
  return std::max(1, static_cast<int>(std::lround(line_width_px * std::max(width, height) / 640.0)));
}

int OverlayStyle::JointRadius(int width, int height) const {
  return std::max(1,
                  static_cast<int>(std::lround(joint_radius_px * std::max(width, height) / 640.0)));
}

std::int64_t DrawMaskOutline(const BitMask& mask, int line_width_px, OverlayColour colour,
                             RgbImage* image) {
  if (mask.width() != image->width || mask.height() != image->height)
    MARKERLESS_THROW(InvalidInputError, "overlay outline: mask is {}x{}, image {}x{}", mask.width(),
                     mask.height(), image->width, image->height);
  if (mask.empty()) return 0;
  BitMask filled, contour;
  FillHoles(mask, &filled);
  ExtractOuterContour(mask, &contour);
  auto to_mat = [](const BitMask& bits) {
    cv::Mat mat(bits.height(), bits.width(), CV_8U);
    for (int y = 0; y < bits.height(); ++y) {
      std::uint8_t* row = mat.ptr<std::uint8_t>(y);
      for (int x = 0; x < bits.width(); ++x) row[x] = bits.Get(x, y) ? 255 : 0;
    }
    return mat;
  };
  // Band = contour pixels thickened by (w - 1) / 2 px inward (within the filled mask) and w / 2
  // px outward (Chebyshev distance), so an outline of width w straddles the boundary.
  const int inward = (line_width_px - 1) / 2, outward = line_width_px / 2;
  const cv::Mat filled_mat = to_mat(filled);
  cv::Mat band = to_mat(contour);
  if (inward > 0) {
    cv::dilate(band, band,
               cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * inward + 1, 2 * inward + 1)));
    cv::bitwise_and(band, filled_mat, band);
  }
  if (outward > 0) {
    cv::Mat outer;
    cv::dilate(filled_mat, outer,
               cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * outward + 1, 2 * outward + 1)));
    cv::subtract(outer, filled_mat, outer);
    cv::bitwise_or(band, outer, band);
  }
  std::int64_t painted = 0;
  for (int y = 0; y < mask.height(); ++y) {
    const std::uint8_t* row = band.ptr<std::uint8_t>(y);
    for (int x = 0; x < mask.width(); ++x) {
      if (!row[x]) continue;
      std::uint8_t* p = image->pixel(x, y);
      p[0] = colour.r;
      p[1] = colour.g;
      p[2] = colour.b;
      ++painted;
    }
  }
  return painted;
}

void DrawStickFigure(const Camera& camera, const EvalJointArray& joints, OverlayColour colour,
                     int line_width_px, int joint_radius_px, RgbImage* image) {
  CheckImageSize(*image, camera.width, camera.height, "overlay of camera " + camera.name);
  cv::Mat mat = AsMat(image);
  std::array<std::optional<Eigen::Vector2d>, kNumEvalJoints> pixel;
  for (int i = 0; i < kNumEvalJoints; ++i) {
    if (joints[i].allFinite()) pixel[i] = camera.Project(joints[i]);
  }
  // Drawing box: the image plus a margin (segments are clipped to it before fixed-point drawing).
  const double margin = 4.0 * (line_width_px + joint_radius_px) + 2;
  const Eigen::Vector2d lo(-margin, -margin);
  const Eigen::Vector2d hi(camera.width + margin, camera.height + margin);
  const cv::Scalar scalar = ToScalar(colour);
  const cv::Scalar dark(0, 0, 0);
  for (const auto& [a, b] : kBones) {
    const auto& pa = pixel[static_cast<int>(a)];
    const auto& pb = pixel[static_cast<int>(b)];
    if (!pa || !pb) continue;
    Eigen::Vector2d start = *pa, end = *pb;
    if (!ClipSegment(lo, hi, &start, &end)) continue;
    cv::line(mat, FixedPoint(start), FixedPoint(end), scalar, line_width_px, cv::LINE_AA, kShift);
  }
  for (int i = 0; i < kNumEvalJoints; ++i) {
    if (!pixel[i]) continue;
    const Eigen::Vector2d& p = *pixel[i];
    if (p.x() < lo.x() || p.y() < lo.y() || p.x() > hi.x() || p.y() > hi.y()) continue;
    const cv::Point centre = FixedPoint(p);
    // Left side and midline: filled dots; right side: rings. A dark rim keeps them visible.
    cv::circle(mat, centre, (joint_radius_px + 1) << kShift, dark, 1, cv::LINE_AA, kShift);
    if (IsRightSide(static_cast<EvalJoint>(i))) {
      // A coloured disc with a dark centre of 0.35 its radius (a ring).
      cv::circle(mat, centre, joint_radius_px << kShift, scalar, cv::FILLED, cv::LINE_AA, kShift);
      cv::circle(mat, centre, static_cast<int>(std::lround(0.35 * joint_radius_px * kShiftScale)),
                 dark, cv::FILLED, cv::LINE_AA, kShift);
    } else {
      cv::circle(mat, centre, joint_radius_px << kShift, scalar, cv::FILLED, cv::LINE_AA, kShift);
    }
  }
}

std::vector<LegendEntry> TrackedLegend(bool show_truth) {
  std::vector<LegendEntry> entries = {{"tracked", kTrackedColour}};
  if (show_truth) entries.push_back({"ground truth", kTruthColour});
  return entries;
}

int DrawPoints(const Camera& camera, const std::vector<Eigen::Vector3d>& points,
               OverlayColour colour, int radius_px, RgbImage* image) {
  CheckImageSize(*image, camera.width, camera.height, "overlay of camera " + camera.name);
  cv::Mat mat = AsMat(image);
  const cv::Scalar scalar = ToScalar(colour);
  const cv::Scalar dark(0, 0, 0);
  int drawn = 0;
  for (const Eigen::Vector3d& point : points) {
    if (!point.allFinite()) continue;
    const std::optional<Eigen::Vector2d> pixel = camera.Project(point);
    if (!pixel || pixel->x() < 0 || pixel->y() < 0 || pixel->x() > camera.width ||
        pixel->y() > camera.height)
      continue;
    const cv::Point centre = FixedPoint(*pixel);
    cv::circle(mat, centre, (radius_px + 1) << kShift, dark, 1, cv::LINE_AA, kShift);
    cv::circle(mat, centre, radius_px << kShift, scalar, cv::FILLED, cv::LINE_AA, kShift);
    ++drawn;
  }
  return drawn;
}

void DrawViewOverlay(const Camera& camera, const ViewOverlay& view, const OverlayStyle& style,
                     RgbImage* image) {
  CheckImageSize(*image, camera.width, camera.height, "overlay of camera " + camera.name);
  DrawLayers(camera, view, style, image);
  if (style.text) DrawText(view, style, image);
}

BodySilhouetteRenderer::BodySilhouetteRenderer(const BodyModel& body)
    : model_(body), layout_(body.layout) {
  layout_.Validate(body.skeleton);
}

void BodySilhouetteRenderer::Render(const Camera& camera,
                                    const Eigen::Ref<const Eigen::VectorXd>& state,
                                    Scratch* scratch, BitMask* mask) const {
  if (state.size() != layout_.Size())
    MARKERLESS_THROW(InvalidInputError, "overlay: a state has {} values, the body layout {}",
                     state.size(), layout_.Size());
  layout_.FrameFromState(state, &scratch->frame);
  PoseSkin(model_, scratch->frame, &scratch->skin);
  scratch->renderer.Render(camera, scratch->skin.vertices, model_.triangles(), mask);
}

RgbImage DownscaleImage(const RgbImage& image, double scale) {
  MARKERLESS_CHECK(std::isfinite(scale) && scale > 0, "bad downscale factor {}", scale);
  const int width = std::max(1, static_cast<int>(std::lround(image.width * scale)));
  const int height = std::max(1, static_cast<int>(std::lround(image.height * scale)));
  RgbImage out(width, height);
  if (image.empty()) return out;
  cv::Mat dst = AsMat(&out);
  cv::resize(AsMat(image), dst, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  return out;
}

RgbImage MakeContactSheet(const std::vector<std::vector<RgbImage>>& tiles,
                          const std::vector<std::string>& column_names,
                          const std::vector<std::string>& row_labels,
                          const std::vector<LegendEntry>& legend) {
  const int rows = static_cast<int>(tiles.size());
  const int columns = static_cast<int>(column_names.size());
  if (static_cast<int>(row_labels.size()) != rows)
    MARKERLESS_THROW(InvalidInputError, "contact sheet: {} row labels for {} rows",
                     row_labels.size(), rows);
  std::vector<int> column_width(columns, 0), row_height(rows, 0);
  for (int r = 0; r < rows; ++r) {
    if (static_cast<int>(tiles[r].size()) != columns)
      MARKERLESS_THROW(InvalidInputError, "contact sheet: row {} has {} tiles, expected {}", r,
                       tiles[r].size(), columns);
    for (int c = 0; c < columns; ++c) {
      column_width[c] = std::max(column_width[c], tiles[r][c].width);
      row_height[r] = std::max(row_height[r], tiles[r][c].height);
    }
  }
  int width = kContactSheetGapPx, height = kContactSheetHeaderPx;
  for (int w : column_width) width += w + kContactSheetGapPx;
  for (int h : row_height) height += h + kContactSheetGapPx;
  RgbImage sheet(width, height, 32);
  cv::Mat mat = AsMat(&sheet);
  const double scale = 0.4;
  // Header line 1: the legend in one row (swatch + name per entry); line 2: column names.
  {
    int lx = kContactSheetGapPx;
    const int mid = 9;
    for (const auto& [name, colour] : legend) {
      cv::line(mat, cv::Point(lx, mid), cv::Point(lx + 16, mid), ToScalar(colour), 3, cv::LINE_AA);
      lx += 20;
      int baseline = 0;
      const cv::Size size = cv::getTextSize(name, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline);
      PutOutlinedText(mat, name, cv::Point(lx, mid + size.height / 2), scale);
      lx += size.width + 14;
    }
  }
  int x = kContactSheetGapPx;
  for (int c = 0; c < columns; ++c) {
    int baseline = 0;
    const cv::Size size =
        cv::getTextSize(column_names[c], cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline);
    const int text_x = x + std::max(0, (column_width[c] - size.width) / 2);
    PutOutlinedText(mat, column_names[c], cv::Point(text_x, kContactSheetHeaderPx - 6), scale);
    x += column_width[c] + kContactSheetGapPx;
  }
  int y = kContactSheetHeaderPx;
  for (int r = 0; r < rows; ++r) {
    x = kContactSheetGapPx;
    for (int c = 0; c < columns; ++c) {
      const RgbImage& tile = tiles[r][c];
      if (!tile.empty()) {
        CheckImageSize(tile, tile.width, tile.height, "contact sheet tile");
        AsMat(tile).copyTo(mat(cv::Rect(x, y, tile.width, tile.height)));
      }
      if (c == 0 && !row_labels[r].empty()) {
        int baseline = 0;
        const cv::Size size =
            cv::getTextSize(row_labels[r], cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline);
        DarkenRect(mat, cv::Rect(x, y, size.width + 6, size.height + baseline + 6));
        PutOutlinedText(mat, row_labels[r], cv::Point(x + 3, y + size.height + 3), scale);
      }
      x += column_width[c] + kContactSheetGapPx;
    }
    y += row_height[r] + kContactSheetGapPx;
  }
  return sheet;
}

bool OverlayOptions::Check(std::string* why) const {
  auto fail = [why](std::string message) {
    if (why) *why = std::move(message);
    return false;
  };
  if (sheet_rows < 1) return fail(fmt::format("contact sheet rows must be >= 1, not {}", sheet_rows));
  if (!std::isfinite(sheet_scale) || sheet_scale <= 0 || sheet_scale > 1)
    return fail(fmt::format("contact sheet scale must be in (0, 1], not {}", sheet_scale));
  if (threads < 0) return fail(fmt::format("threads must be >= 0, not {}", threads));
  return style.Check(why);
}

std::string OverlaySummary::ToString() const {
  std::string text = fmt::format("{} overlays ({} cameras x {} frames{}), contact sheet {}x{} ({} rows)",
                                 images, cameras.size(), frames.size(), videos ? ", videos" : "",
                                 sheet_width, sheet_height, sheet_frames.size());
  if (truth_joints) text += fmt::format(", mean joint error {:.1f} mm", mean_joint_error_mm);
  text += fmt::format(" in {:.1f} s", seconds);
  return text;
}

std::vector<EvalJointArray> JointsInEvalOrder(const GroundTruthJoints& joints,
                                              const std::string& what) {
  std::array<int, kNumEvalJoints> column{};
  for (int i = 0; i < kNumEvalJoints; ++i) {
    const std::string name = EvalJointName(static_cast<EvalJoint>(i));
    const auto it = std::find(joints.joint_names.begin(), joints.joint_names.end(), name);
    if (it == joints.joint_names.end())
      MARKERLESS_THROW(InvalidInputError, "{}: no joint '{}' (joints: {})", what, name,
                       fmt::join(joints.joint_names, ", "));
    column[i] = static_cast<int>(it - joints.joint_names.begin());
  }
  std::vector<EvalJointArray> out(joints.positions.size());
  for (std::size_t k = 0; k < joints.positions.size(); ++k) {
    const std::vector<Eigen::Vector3d>& frame = joints.positions[k];
    if (frame.size() != joints.joint_names.size())
      MARKERLESS_THROW(InvalidInputError, "{}: frame {} has {} joints, expected {}", what, k,
                       frame.size(), joints.joint_names.size());
    for (int i = 0; i < kNumEvalJoints; ++i) out[k][i] = frame[column[i]];
  }
  return out;
}

std::vector<int> DefaultSheetFrames(const std::vector<int>& drawn_frames, int rows) {
  const int n = static_cast<int>(drawn_frames.size());
  if (n == 0 || rows < 1) return {};
  if (rows == 1 || n == 1) return {drawn_frames[0]};
  std::vector<int> out;
  for (int k = 0; k < rows; ++k) {
    const int index = static_cast<int>(std::lround(static_cast<double>(k) * (n - 1) / (rows - 1)));
    const int frame = drawn_frames[std::min(index, n - 1)];
    if (out.empty() || out.back() != frame) out.push_back(frame);
  }
  return out;
}

OverlaySummary WriteOverlays(const Capture& capture, const TrackingResult& result,
                             const OverlayOptions& options, const fs::path& out_dir,
                             const std::function<void(int done, int total)>& progress) {
  const Timer timer;
  if (std::string why; !options.Check(&why)) MARKERLESS_THROW(InvalidInputError, "{}", why);
  const std::string result_name =
      result.info.dir.empty() ? std::string("tracking result") : result.info.dir.string();

  // --- Validate everything before drawing. -----------------------------------------------------
  const int num_tracked = static_cast<int>(result.frames.size());
  if (num_tracked == 0) MARKERLESS_THROW(InvalidInputError, "{}: has no tracked frames", result_name);
  if (static_cast<int>(result.states.size()) != num_tracked)
    MARKERLESS_THROW(InvalidInputError, "{}: {} states for {} frames", result_name,
                     result.states.size(), num_tracked);
  std::map<int, int> index_of_frame;  // capture frame -> result index
  for (int k = 0; k < num_tracked; ++k) {
    const int frame = result.frames[k];
    if (frame < 0 || frame >= capture.NumFrames())
      MARKERLESS_THROW(InvalidInputError,
                       "{}: tracked frame {} is outside capture {} (frames 0..{})", result_name,
                       frame, capture.dir().string(), capture.NumFrames() - 1);
    if (!index_of_frame.emplace(frame, k).second)
      MARKERLESS_THROW(InvalidInputError, "{}: frame {} is tracked twice", result_name, frame);
    if (result.states[k].size() != result.body.layout.Size())
      MARKERLESS_THROW(InvalidInputError, "{}: the state of frame {} has {} values, the body layout {}",
                       result_name, frame, result.states[k].size(), result.body.layout.Size());
    if (!result.states[k].allFinite())
      MARKERLESS_THROW(InvalidInputError, "{}: the state of frame {} is not finite", result_name,
                       frame);
  }
  std::vector<EvalJointArray> tracked_joints;
  if (result.joints.NumFrames() == 0) {
    tracked_joints = JointsFromStates(result.body, result.states);
  } else {
    if (result.joints.NumFrames() != num_tracked)
      MARKERLESS_THROW(InvalidInputError, "{}: {} joint frames for {} tracked frames", result_name,
                       result.joints.NumFrames(), num_tracked);
    tracked_joints = JointsInEvalOrder(result.joints, result_name + " joints");
  }

  std::vector<int> cameras;  // capture camera indices, in capture order
  const std::vector<std::string> names = capture.rig().Names();
  if (options.cameras.empty()) {
    for (int c = 0; c < capture.NumCameras(); ++c) cameras.push_back(c);
  } else {
    std::set<int> chosen;
    for (const std::string& name : options.cameras) {
      const auto it = std::find(names.begin(), names.end(), name);
      if (it == names.end())
        MARKERLESS_THROW(InvalidInputError, "capture {} has no camera '{}' (cameras: {})",
                         capture.dir().string(), name, fmt::join(names, ", "));
      chosen.insert(static_cast<int>(it - names.begin()));
    }
    cameras.assign(chosen.begin(), chosen.end());
  }

  auto check_tracked = [&](int frame, const char* what) {
    if (!index_of_frame.contains(frame))
      MARKERLESS_THROW(InvalidInputError, "{} {} was not tracked ({} has frames {})", what, frame,
                       result_name, FrameRangeText(result.frames));
  };
  std::vector<int> frames;
  if (options.frames.empty()) {
    for (const auto& [frame, k] : index_of_frame) frames.push_back(frame);
  } else {
    for (int frame : options.frames) check_tracked(frame, "frame");
    std::set<int> unique(options.frames.begin(), options.frames.end());
    frames.assign(unique.begin(), unique.end());
  }
  std::vector<int> sheet_frames;
  if (options.sheet_frames.empty()) {
    sheet_frames = DefaultSheetFrames(frames, options.sheet_rows);
  } else {
    for (int frame : options.sheet_frames) check_tracked(frame, "contact-sheet frame");
    std::set<int> unique(options.sheet_frames.begin(), options.sheet_frames.end());
    sheet_frames.assign(unique.begin(), unique.end());
  }

  std::vector<EvalJointArray> truth_joints;  // per capture frame, empty when absent
  if (options.style.truth) {
    if (const std::optional<GroundTruthJoints> truth = capture.ReadGroundTruthJoints())
      truth_joints = JointsInEvalOrder(*truth, capture.dir().string() + " ground-truth joints");
  }
  const bool truth_masks = options.style.truth && capture.HasGroundTruthMasks();

  OverlaySummary summary;
  for (int c : cameras) summary.cameras.push_back(names[c]);
  summary.frames = frames;
  summary.sheet_frames = sheet_frames;
  summary.videos = options.video;
  summary.truth_joints = !truth_joints.empty();
  summary.truth_masks = truth_masks;
  summary.mean_joint_error_mm = std::numeric_limits<double>::quiet_NaN();
  if (!truth_joints.empty()) {
    double sum = 0;
    for (int frame : frames)
      sum += MeanJointDistance(tracked_joints[index_of_frame.at(frame)], truth_joints[frame]);
    summary.mean_joint_error_mm = 1000.0 * sum / static_cast<double>(frames.size());
  }

  // Every frame a camera task visits: drawn frames and sheet frames, increasing.
  std::vector<int> visit;
  std::set_union(frames.begin(), frames.end(), sheet_frames.begin(), sheet_frames.end(),
                 std::back_inserter(visit));
  const std::set<int> drawn(frames.begin(), frames.end());
  std::map<int, int> sheet_row;
  for (std::size_t r = 0; r < sheet_frames.size(); ++r) sheet_row[sheet_frames[r]] = static_cast<int>(r);

  const BodySilhouetteRenderer body_renderer(result.body);
  const int num_cameras = static_cast<int>(cameras.size());
  std::vector<std::vector<RgbImage>> tiles(sheet_frames.size(), std::vector<RgbImage>(num_cameras));
  for (int c : cameras) fs::create_directories(out_dir / names[c]);

  const int total = num_cameras * static_cast<int>(frames.size());
  int done = 0;
  std::mutex progress_mutex;
  OverlayStyle layer_style = options.style;
  layer_style.text = false;

  // One task per camera: frames of a camera are read and encoded in order (video), cameras are
  // independent. Each task opens its own Capture (a Capture is not thread-safe).
  auto draw_camera = [&](int task) {
    const int c = cameras[task];
    const Capture local = Capture::Open(capture.dir());
    const Camera& camera = local.rig().cameras[c];
    BodySilhouetteRenderer::Scratch scratch;
    BitMask tracked_mask, truth_mask;
    std::unique_ptr<VideoWriter> video;
    if (options.video)
      video = std::make_unique<VideoWriter>(out_dir / (names[c] + ".mp4"),
                                            local.manifest().frame_rate_hz, camera.width,
                                            camera.height);
    for (int frame : visit) {
      const int k = index_of_frame.at(frame);
      RgbImage image = local.ReadFrame(c, frame);
      body_renderer.Render(camera, result.states[k], &scratch, &tracked_mask);
      ViewOverlay view;
      view.tracked_mask = &tracked_mask;
      view.tracked_joints = &tracked_joints[k];
      if (truth_masks) {
        truth_mask = MaskFromGray(local.ReadGroundTruthMask(c, frame));
        view.truth_mask = &truth_mask;
      }
      view.label = fmt::format("{}  frame {}", camera.name, frame);
      if (!truth_joints.empty()) {
        view.truth_joints = &truth_joints[frame];
        view.label += fmt::format("  err {:.0f} mm",
                                  1000.0 * MeanJointDistance(tracked_joints[k], truth_joints[frame]));
      }
      DrawViewOverlay(camera, view, layer_style, &image);
      if (const auto row = sheet_row.find(frame); row != sheet_row.end())
        tiles[row->second][task] = DownscaleImage(image, options.sheet_scale);
      if (!drawn.contains(frame)) continue;
      if (options.style.text) {
        OverlayStyle text_only = options.style;
        text_only.outline = text_only.skeleton = false;
        DrawViewOverlay(camera, view, text_only, &image);
      }
      WritePng(out_dir / names[c] / fmt::format("{:06}.png", frame), image);
      if (video) video->Write(image);
      const std::lock_guard<std::mutex> lock(progress_mutex);
      ++done;
      if (progress) progress(done, total);
    }
    if (video) video->Close();
  };
  const int threads = options.threads > 0 ? options.threads : HardwareThreads();
  WorkerPool pool(std::max(1, std::min(threads, num_cameras)));
  pool.ForEach(num_cameras, [&](int task) { draw_camera(task); });

  // Contact sheet: row labels carry the frame and its error.
  std::vector<std::string> row_labels;
  for (int frame : sheet_frames) {
    std::string label = fmt::format("frame {}", frame);
    if (!truth_joints.empty())
      label += fmt::format("  err {:.0f} mm",
                           1000.0 * MeanJointDistance(tracked_joints[index_of_frame.at(frame)],
                                                      truth_joints[frame]));
    row_labels.push_back(std::move(label));
  }
  const RgbImage sheet = MakeContactSheet(tiles, summary.cameras, row_labels,
                                          TrackedLegend(!truth_joints.empty() || truth_masks));
  WritePng(out_dir / "contact_sheet.png", sheet);
  summary.sheet_width = sheet.width;
  summary.sheet_height = sheet.height;
  summary.images = total;
  summary.seconds = timer.ElapsedSeconds();
  return summary;
}

}  // namespace markerless
