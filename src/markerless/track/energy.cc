#include "markerless/track/energy.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <unordered_set>

#include "markerless/util/cpu_dispatch.h"
#include "markerless/util/error.h"

namespace markerless {
namespace {

using U64 = std::uint64_t;

// Throws unless the view's buffers match its tracking camera.
void CheckView(const ViewObservation& view) {
  const int width = view.camera.width, height = view.camera.height;
  if (view.mask.width() != width || view.mask.height() != height)
    MARKERLESS_THROW(InvalidInputError,
                     "camera '{}': observed mask is {}x{} but the tracking camera is {}x{} pixels",
                     view.camera_name, view.mask.width(), view.mask.height(), width, height);
  if (view.edge_distance.size() != static_cast<std::size_t>(width) * height)
    MARKERLESS_THROW(InvalidInputError,
                     "camera '{}': edge distance has {} values but the tracking camera has {} pixels",
                     view.camera_name, view.edge_distance.size(),
                     static_cast<std::size_t>(width) * height);
  if (view.area <= 0 || !(view.truncation_px > 0))
    MARKERLESS_THROW(InvalidInputError,
                     "camera '{}': usable view with area {} and contour truncation {} px",
                     view.camera_name, view.area, view.truncation_px);
}

}  // namespace

bool EnergyOptions::Check(std::string* why) const {
  if (!std::isfinite(contour_weight) || contour_weight < 0) {
    if (why) *why = fmt::format("contour_weight {} must be finite and >= 0", contour_weight);
    return false;
  }
  if (fill_holes_max_edges < 0) {
    if (why) *why = fmt::format("fill_holes_max_edges {} must be >= 0", fill_holes_max_edges);
    return false;
  }
  return true;
}

SilhouetteEnergy::SilhouetteEnergy(const SkinningModel& model, EnergyOptions options)
    : model_(&model), options_(options) {
  std::string why;
  if (!options_.Check(&why)) MARKERLESS_THROW(InvalidInputError, "EnergyOptions: {}", why);
  if (!options_.closed_mesh) return;
  if (IsClosedOrientedMesh(model.triangles())) {
    render_options_.closed_mesh = true;
    return;
  }
  if (options_.fill_holes_max_edges <= 0) return;
  const std::optional<std::vector<Eigen::Vector3i>> fans =
      HoleFillingFans(model.triangles(), options_.fill_holes_max_edges);
  if (!fans || fans->empty()) return;
  std::vector<Eigen::Vector3i> filled = model.triangles();
  filled.insert(filled.end(), fans->begin(), fans->end());
  if (!IsClosedOrientedMesh(filled)) return;
  num_fill_triangles_ = static_cast<int>(fans->size());
  filled_triangles_ = std::move(filled);
  render_options_.closed_mesh = true;
}

std::optional<std::vector<Eigen::Vector3i>> HoleFillingFans(
    std::span<const Eigen::Vector3i> triangles, int max_edges) {
  auto key = [](int a, int b) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
           static_cast<std::uint32_t>(b);
  };
  std::unordered_set<std::uint64_t> edges;
  edges.reserve(3 * triangles.size());
  for (const Eigen::Vector3i& t : triangles)
    for (int k = 0; k < 3; ++k) edges.insert(key(t[k], t[(k + 1) % 3]));
  // Boundary edges a -> b (no b -> a), as next[a] = b.
  std::unordered_map<int, int> next;
  for (const Eigen::Vector3i& t : triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      if (edges.count(key(b, a))) continue;
      if (!next.emplace(a, b).second) return std::nullopt;  // two boundary edges leave a
    }
  std::vector<Eigen::Vector3i> fans;
  std::unordered_set<int> visited;
  std::vector<int> loop;
  // Deterministic order: start loops at boundary vertices in triangle order.
  for (const Eigen::Vector3i& t : triangles)
    for (int k = 0; k < 3; ++k) {
      const int start = t[k];
      if (!next.count(start) || visited.count(start)) continue;
      loop.clear();
      int v = start;
      do {
        if (!visited.insert(v).second || static_cast<int>(loop.size()) >= max_edges)
          return std::nullopt;
        loop.push_back(v);
        const auto it = next.find(v);
        if (it == next.end()) return std::nullopt;
        v = it->second;
      } while (v != start);
      for (std::size_t i = 1; i + 1 < loop.size(); ++i)
        fans.emplace_back(loop[0], loop[i + 1], loop[i]);
    }
  return fans;
}

void SilhouetteEnergy::CheckFrame(const Eigen::Ref<const Eigen::VectorXd>& frame) const {
  const int channels = model_->skeleton().NumChannels();
  if (frame.size() != channels)
    MARKERLESS_THROW(InvalidInputError, "energy: frame has {} values, the skeleton {} channels",
                     frame.size(), channels);
  if (!frame.allFinite()) {
    int bad = 0;
    while (bad < channels && std::isfinite(frame[bad])) ++bad;
    MARKERLESS_THROW(InvalidInputError, "energy: frame value {} is {} (not finite)", bad,
                     frame[bad]);
  }
}

void SilhouetteEnergy::PoseBody(const Eigen::Ref<const Eigen::VectorXd>& frame,
                                EnergyScratch* scratch) const {
  CheckFrame(frame);
  PoseSkin(*model_, frame, &scratch->skin);
}

SilhouetteRenderer& SilhouetteEnergy::Renderer(EnergyScratch* scratch) const {
  const SilhouetteRenderOptions& current = scratch->renderer.options();
  if (current.closed_mesh != render_options_.closed_mesh || current.near_m != render_options_.near_m)
    scratch->renderer = SilhouetteRenderer(render_options_);  // once per scratch
  return scratch->renderer;
}

void SilhouetteEnergy::RenderPosed(const ViewObservation& view, EnergyScratch* scratch) const {
  Renderer(scratch).Render(view.camera, scratch->skin.vertices, render_triangles(),
                           &scratch->rendered);
}

namespace {

// The sums of one model / observation comparison (CompareView).
struct MaskComparison {
  std::int64_t xor_count = 0;      // |O xor M|
  std::int64_t model_count = 0;    // |M|
  std::int64_t contour_count = 0;  // |C|, the model's contour pixels
  double contour_sum = 0;          // sum over C of min(d_O(p), tau) [px]
};

// One pass over the words (same size masks; edge: d_O row-major, width x height floats):
// |O xor M|, |M|, and the model contour
//   C = M and not (M_left and M_right and M_up and M_down)
// (out-of-image neighbours are clear; padding bits are 0), whose set bits (ctz) sum the
// truncated edge distances min(d_O(p), tau). Compiled with and without POPCNT.
MARKERLESS_POPCNT_CLONES MaskComparison CompareMaskWords(const BitMask& model_mask,
                                                         const BitMask& observed,
                                                         const float* edge, float tau) {
  const int width = model_mask.width(), height = model_mask.height();
  const int words = model_mask.words_per_row();
  MaskComparison c;
  for (int y = 0; y < height; ++y) {
    const U64* m = model_mask.Row(y);
    const U64* o = observed.Row(y);
    const U64* up = y > 0 ? model_mask.Row(y - 1) : nullptr;
    const U64* down = y + 1 < height ? model_mask.Row(y + 1) : nullptr;
    const float* edge_row = edge + static_cast<std::size_t>(y) * width;
    for (int i = 0; i < words; ++i) {
      const U64 w = m[i];
      c.xor_count += std::popcount(w ^ o[i]);
      if (w == 0) continue;
      c.model_count += std::popcount(w);
      // Bit x of `left` is pixel x - 1, of `right` pixel x + 1.
      const U64 left = (w << 1) | (i > 0 ? m[i - 1] >> 63 : 0);
      const U64 right = (w >> 1) | (i + 1 < words ? m[i + 1] << 63 : 0);
      const U64 vertical = (up ? up[i] : 0) & (down ? down[i] : 0);
      U64 boundary = w & ~(left & right & vertical);
      const float* edge_word = edge_row + i * 64;
      float word_sum = 0;
      c.contour_count += std::popcount(boundary);
      while (boundary) {
        const int bit = std::countr_zero(boundary);
        word_sum += std::min(edge_word[bit], tau);
        boundary &= boundary - 1;
      }
      c.contour_sum += word_sum;
    }
  }
  return c;
}

}  // namespace

void SilhouetteEnergy::CompareView(const ViewObservation& view, EnergyScratch* scratch,
                                   double* silhouette, double* contour,
                                   double* unexplained) const {
  const BitMask& model_mask = scratch->rendered;
  const BitMask& observed = view.mask;
  if (model_mask.width() != observed.width() || model_mask.height() != observed.height())
    MARKERLESS_THROW(InvalidInputError, "camera '{}': rendered mask {}x{} vs observed {}x{}",
                     view.camera_name, model_mask.width(), model_mask.height(), observed.width(),
                     observed.height());
  const float tau = view.truncation_px;
  const MaskComparison c = CompareMaskWords(model_mask, observed, view.edge_distance.data(), tau);
  const std::int64_t union_area = view.area + c.model_count;
  *silhouette = union_area > 0 ? static_cast<double>(c.xor_count) / union_area : 0.0;
  *contour =
      c.contour_count > 0 ? c.contour_sum / (static_cast<double>(tau) * c.contour_count) : 1.0;
  if (unexplained)
    *unexplained = view.area > 0 ? static_cast<double>(c.xor_count + view.area - c.model_count) /
                                       (2.0 * static_cast<double>(view.area))
                                 : 0.0;
}

int SilhouetteEnergy::CheckUsableViews(const FrameObservations& observations) const {
  int usable = 0;
  for (const ViewObservation& view : observations.views) {
    if (!view.usable) continue;
    CheckView(view);
    ++usable;
  }
  if (usable == 0)
    MARKERLESS_THROW(InvalidInputError, "energy: none of the {} views has an observed silhouette",
                     observations.views.size());
  return usable;
}

double SilhouetteEnergy::CombineTerms(int usable, double silhouette_sum, double contour_sum,
                                      double unexplained_sum, EnergyTerms* terms) const {
  const double silhouette = silhouette_sum / usable;
  const double contour = contour_sum / usable;
  const double total = silhouette + options_.contour_weight * contour;
  if (terms) {
    terms->total = total;
    terms->silhouette = silhouette;
    terms->contour = contour;
    terms->views = usable;
    terms->unexplained = unexplained_sum / usable;
  }
  return total;
}

double SilhouetteEnergy::Evaluate(const FrameObservations& observations,
                                  const Eigen::Ref<const Eigen::VectorXd>& frame,
                                  EnergyScratch* scratch, EnergyTerms* terms) const {
  return EvaluateRendered(
      observations, scratch, terms, [&] { PoseBody(frame, scratch); },
      [&](int v, EnergyScratch* s) { RenderPosed(observations.views[v], s); });
}

void SilhouetteEnergy::RenderView(const ViewObservation& view,
                                  const Eigen::Ref<const Eigen::VectorXd>& frame,
                                  EnergyScratch* scratch, BitMask* out) const {
  PoseBody(frame, scratch);
  RenderPosed(view, scratch);
  *out = scratch->rendered;
}

void ModelContour(const BitMask& mask, BitMask* contour) {
  if (contour == &mask) MARKERLESS_THROW(InvalidInputError, "ModelContour: output aliases input");
  const int height = mask.height(), words = mask.words_per_row();
  contour->Resize(mask.width(), height);
  for (int y = 0; y < height; ++y) {
    const U64* m = mask.Row(y);
    const U64* up = y > 0 ? mask.Row(y - 1) : nullptr;
    const U64* down = y + 1 < height ? mask.Row(y + 1) : nullptr;
    U64* out = contour->Row(y);
    for (int i = 0; i < words; ++i) {
      const U64 w = m[i];
      const U64 left = (w << 1) | (i > 0 ? m[i - 1] >> 63 : 0);
      const U64 right = (w >> 1) | (i + 1 < words ? m[i + 1] << 63 : 0);
      const U64 vertical = (up ? up[i] : 0) & (down ? down[i] : 0);
      out[i] = w & ~(left & right & vertical);
    }
  }
}

}  // namespace markerless
