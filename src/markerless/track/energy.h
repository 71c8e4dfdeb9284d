// The tracker's likelihood energy E(y, x) of a body pose x against the observed silhouettes y
// (lower is better; the annealed particle filter weights particles by exp(-lambda E)).
//
// Per usable view v (ViewObservation::usable), with O_v the observed mask and M_v the body
// rendered through the view's tracking-resolution camera:
//   D_s(v) = |O_v xor M_v| / (|O_v| + |M_v|)                              in [0, 1]
//     (area-normalised: independent of the view's resolution and of the person's size in it;
//      0 for identical masks, 1 for disjoint ones)
//   D_c(v) = mean over model contour pixels p of min(d_O(p), tau_v) / tau_v   in [0, 1]
//     (model contour = set pixels of M_v with a clear 4-neighbour or on the image border;
//      d_O = ViewObservation::edge_distance, the distance [px] to the observed outer contour;
//      tau_v = ViewObservation::truncation_px; D_c = 1 when M_v is empty)
//   E = (1/N_v) sum_v D_s(v) + alpha (1/N_v) sum_v D_c(v),  N_v = number of usable views,
// alpha = EnergyOptions::contour_weight. No usable view: InvalidInputError.
#pragma once

#include <Eigen/Core>

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "markerless/body/skinning.h"
#include "markerless/render/silhouette.h"
#include "markerless/track/observation.h"

namespace markerless {

struct EnergyOptions {
  double contour_weight = 0.5;  // alpha (finite, >= 0)
  // Passed to SilhouetteRenderOptions::closed_mesh, ANDed with IsClosedOrientedMesh of the
  // rendered triangles (checked once in the constructor): back faces are culled (exact).
  bool closed_mesh = true;
  // With closed_mesh: an open mesh whose boundary edges form simple loops of at most this many
  // edges is rendered with each loop closed by a triangle fan (e.g. MakeHuman proxy741: 24 open
  // edges), so that it becomes closed and can be culled; the fans cover the small holes in the
  // silhouette too. 0: never fill (render the mesh as it is).
  int fill_holes_max_edges = 64;
  bool Check(std::string* why = nullptr) const;
};

struct EnergyTerms {
  double total = 0;       // E
  double silhouette = 0;  // (1/N_v) sum_v D_s(v)
  double contour = 0;     // (1/N_v) sum_v D_c(v) (before alpha)
  int views = 0;          // N_v
  // (1/N_v) sum_v |O_v and not M_v| / |O_v|: observed foreground the model leaves unexplained
  // (not part of E; free from the same counts).
  double unexplained = 0;
};

// Per-thread scratch of SilhouetteEnergy (one per thread; no allocation after warm-up, i.e. the
// first Evaluate at the largest view size).
struct EnergyScratch {
  EnergyScratch() = default;
  explicit EnergyScratch(const SkinningModel& model) : skin(model) {}

  SkinningScratch skin;
  SilhouetteRenderer renderer;  // options are set by SilhouetteEnergy on use
  BitMask rendered;             // M_v of the last view
  BitMask contour;              // free for ModelContour (Evaluate computes the contour on the fly)
};

class SilhouetteEnergy {
 public:
  // Keeps a pointer to `model` (must outlive this). InvalidInputError for bad options.
  SilhouetteEnergy(const SkinningModel& model, EnergyOptions options);

  const SkinningModel& model() const { return *model_; }
  const EnergyOptions& options() const { return options_; }
  // The render options actually used (closed_mesh only when the mesh is closed and oriented).
  const SilhouetteRenderOptions& render_options() const { return render_options_; }
  // The triangles rendered: the model's, plus the hole-filling fans (fill_holes_max_edges).
  // (Computed on use, so that copies of a SilhouetteEnergy stay valid.)
  std::span<const Eigen::Vector3i> render_triangles() const {
    return filled_triangles_.empty() ? std::span<const Eigen::Vector3i>(model_->triangles())
                                     : std::span<const Eigen::Vector3i>(filled_triangles_);
  }
  int NumFillTriangles() const { return num_fill_triangles_; }

  // E for a FULL skeleton frame (skeleton.NumChannels() values). Thread-safe with distinct
  // scratch. InvalidInputError for a frame of the wrong size or with a non-finite value, or when
  // no view is usable.
  double Evaluate(const FrameObservations& observations,
                  const Eigen::Ref<const Eigen::VectorXd>& frame, EnergyScratch* scratch,
                  EnergyTerms* terms = nullptr) const;

  // E from masks the caller renders: once the views are checked (CheckUsableViews), prepare()
  // runs once (e.g. checks the frame and poses the body), then render(v, scratch) fills
  // scratch->rendered with the model mask of observations.views[v], for each usable view v in
  // order; the terms are summed exactly as Evaluate sums them (Evaluate = this with PoseBody and
  // RenderPosed), so that a caller that renders the same masks another way
  // (track/incremental_energy.h) gets the same bits.
  template <typename PrepareFn, typename RenderFn>
  double EvaluateRendered(const FrameObservations& observations, EnergyScratch* scratch,
                          EnergyTerms* terms, PrepareFn&& prepare, RenderFn&& render) const {
    const int usable = CheckUsableViews(observations);
    prepare();
    double silhouette_sum = 0, contour_sum = 0, unexplained_sum = 0;
    for (int v = 0; v < static_cast<int>(observations.views.size()); ++v) {
      const ViewObservation& view = observations.views[v];
      if (!view.usable) continue;
      render(v, scratch);
      double silhouette = 0, contour = 0, unexplained = 0;
      CompareView(view, scratch, &silhouette, &contour, terms ? &unexplained : nullptr);
      silhouette_sum += silhouette;
      contour_sum += contour;
      unexplained_sum += unexplained;
    }
    return CombineTerms(usable, silhouette_sum, contour_sum, unexplained_sum, terms);
  }
  // The number of usable views; InvalidInputError when there is none or a usable view's buffers
  // do not match its camera.
  int CheckUsableViews(const FrameObservations& observations) const;
  // InvalidInputError unless frame has the skeleton's channels, all finite.
  void CheckFrame(const Eigen::Ref<const Eigen::VectorXd>& frame) const;
  // scratch->renderer with render_options() (replaced when it was made with others).
  SilhouetteRenderer& Renderer(EnergyScratch* scratch) const;

  // Renders the posed body into one view's tracking-resolution mask (for overlays/debug).
  void RenderView(const ViewObservation& view, const Eigen::Ref<const Eigen::VectorXd>& frame,
                  EnergyScratch* scratch, BitMask* out) const;

  // The stages of Evaluate, exposed for benchmarks and tests.
  // Poses the skin into scratch->skin (checks the frame).
  void PoseBody(const Eigen::Ref<const Eigen::VectorXd>& frame, EnergyScratch* scratch) const;
  // Renders scratch->skin.vertices through the view into scratch->rendered.
  void RenderPosed(const ViewObservation& view, EnergyScratch* scratch) const;
  // D_s and D_c of scratch->rendered against the view (one fused pass over the mask words:
  // xor/popcount and the model contour by word shifts, its set bits visited by ctz).
  // unexplained (optional): |O_v and not M_v| / |O_v| = (xor + |O_v| - |M_v|) / (2 |O_v|).
  void CompareView(const ViewObservation& view, EnergyScratch* scratch, double* silhouette,
                   double* contour, double* unexplained = nullptr) const;

 private:
  // E and the terms from the per-view sums over `usable` views.
  double CombineTerms(int usable, double silhouette_sum, double contour_sum, double unexplained_sum,
                      EnergyTerms* terms) const;

  const SkinningModel* model_;
  EnergyOptions options_;
  SilhouetteRenderOptions render_options_;
  std::vector<Eigen::Vector3i> filled_triangles_;    // model triangles + fans (empty: none)
  int num_fill_triangles_ = 0;
};

// The triangles closing every boundary loop of an open mesh by a fan, oriented against the
// loop's edges (so the result is closed and consistently oriented when the loops are simple):
// for a loop v0 -> v1 -> ... -> v(k-1) of directed edges without a reverse, triangles
// (v0, v(i+1), v(i)) for i = 1 .. k-2. std::nullopt when a boundary vertex starts two boundary
// edges, a loop does not close or has more than max_edges edges. Empty when already closed.
std::optional<std::vector<Eigen::Vector3i>> HoleFillingFans(
    std::span<const Eigen::Vector3i> triangles, int max_edges);

// Model contour of a mask: set pixels with a clear 4-neighbour or on the image border (word-wide
// bit operations). `contour` must not be `&mask`; its storage is reused.
void ModelContour(const BitMask& mask, BitMask* contour);

}  // namespace markerless
