// Incremental likelihood evaluation for annealing layers that move only some joints (the
// hierarchical schedule's limb layers, tracker.h): the same energy E as SilhouetteEnergy, bit for
// bit, for a fraction of the rendering.
//
// A body's silhouette is the union of its triangles' coverage, so it can be rendered in parts and
// OR-ed (SilhouetteRenderer::RenderEach). In a layer that moves only the joints of a "move set"
// (e.g. the DOFs of one arm), a particle differs from the parent it was resampled from only where
// those joints reach: a triangle none of whose vertices has an influence on a joint at or below a
// moving joint keeps its parent's pixels. The triangles are split into classes by the move sets
// that can move them (class key: bit s set when move set s moves one of its vertices); a layer
// of set s re-skins the vertices of the classes with bit s and re-renders those classes, and takes
// the other classes' masks from the parent (LayerMasks keeps them per particle, view and class).
// These classes are not part_diagnostics.h's BodyPartition parts: those give each triangle to the
// part of most of its vertices (right for saying which limb is wrong), while exactness needs every
// triangle that a moving joint can move at all, shoulder and hip triangles included.
//
// Exactness. A vertex that no moving joint reaches gets the same bits (forward kinematics runs
// from the root; its influences' transforms do not change), so its triangles' masks do too. The
// renderer culls back faces only when no vertex of what it renders needs clipping
// (SilhouetteRenderOptions::closed_mesh); a class mask passed on is used only when the parent's
// whole mesh needed no clipping in that view and neither do the re-skinned vertices, so the
// whole mesh of the particle needs none and every class is culled as the full render would. In
// any other case that view renders every class again from the fully skinned body. So E, the terms
// and the stored masks equal what SilhouetteEnergy::Evaluate renders (tested).
//
// Memory: a LayerMasks holds particles x views x classes masks (200 x 4 x 6 masks of 160 x 120
// px: 14 MB); the tracker keeps two and renders whole where they would pass 1 GiB.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <span>
#include <vector>

#include "markerless/body/skinning.h"
#include "markerless/image/bit_mask.h"
#include "markerless/track/energy.h"

namespace markerless {

// The class masks of one annealing layer's particles: particles x views x classes masks, and
// per particle and view whether its whole mesh needed no clipping there ("clean"). Reused from
// frame to frame (sized on first use, no allocation afterwards).
class LayerMasks {
 public:
  void Reset(int particles, int views, int classes);
  int particles() const { return particles_; }
  int views() const { return views_; }
  int classes() const { return classes_; }
  BitMask& mask(int particle, int view, int klass) {
    return masks_[Index(particle, view) * classes_ + klass];
  }
  const BitMask& mask(int particle, int view, int klass) const {
    return masks_[Index(particle, view) * classes_ + klass];
  }
  bool clean(int particle, int view) const { return clean_[Index(particle, view)] != 0; }
  // A caller's label of what the masks belong to (e.g. which layer), kept by Reset.
  std::int64_t tag = -1;
  void set_clean(int particle, int view, bool clean) { clean_[Index(particle, view)] = clean; }

 private:
  std::size_t Index(int particle, int view) const {
    return static_cast<std::size_t>(particle) * views_ + view;
  }
  int particles_ = 0, views_ = 0, classes_ = 0;
  std::vector<BitMask> masks_;
  std::vector<char> clean_;
};

// Per-thread scratch of IncrementalEnergy (no allocation after warm-up).
struct IncrementalScratch {
  EnergyScratch energy;                          // the full skin, the renderer, the union mask
  std::vector<Eigen::Vector3f> subset_vertices;  // the re-skinned vertices of a move set
  std::vector<BitMask> fresh;                    // class masks rendered when they are not stored
  std::vector<BitMask*> targets;
  std::vector<std::span<const Eigen::Vector3i>> sets;
};

class IncrementalEnergy {
 public:
  // moving_joints[s][j] != 0: move set s moves joint j's channels (one flag per skeleton joint).
  // Keeps a pointer to `energy` (must outlive this). InvalidInputError for a flag vector of the
  // wrong size.
  IncrementalEnergy(const SilhouetteEnergy& energy,
                    const std::vector<std::vector<char>>& moving_joints);

  const SilhouetteEnergy& energy() const { return *energy_; }
  int NumClasses() const { return static_cast<int>(classes_.size()); }
  int NumMoveSets() const { return static_cast<int>(sets_.size()); }
  // Triangles that move set s re-renders, as a share of all (fill fans included).
  double MovedTriangleShare(int set) const;
  // Vertices that move set s re-skins, as a share of all.
  double MovedVertexShare(int set) const;

  // E of `frame` (a full skeleton frame), exactly SilhouetteEnergy::Evaluate's, storing the
  // particle's class masks into store (sized by LayerMasks::Reset for the observations' views
  // and NumClasses()). Same errors as Evaluate.
  double EvaluateStoring(const FrameObservations& observations,
                         const Eigen::Ref<const Eigen::VectorXd>& frame,
                         IncrementalScratch* scratch, LayerMasks* store, int particle,
                         EnergyTerms* terms = nullptr) const;

  // E of `frame`, which must differ from the frame that `parents` holds parent's masks of only in
  // channels of the joints move set `set` moves (the caller guarantees it); exactly Evaluate's.
  // Stores the particle's class masks into store unless it is null.
  double EvaluateMoved(const FrameObservations& observations,
                       const Eigen::Ref<const Eigen::VectorXd>& frame, int set,
                       const LayerMasks& parents, int parent, IncrementalScratch* scratch,
                       LayerMasks* store, int particle, EnergyTerms* terms = nullptr) const;

 private:
  struct MoveSet {
    std::vector<int> classes;                             // the classes it moves
    std::vector<int> still;                               // the others
    SkinningSubset skin;                                  // the vertices of its classes
    std::vector<std::vector<Eigen::Vector3i>> triangles;  // per moved class, subset indices
    int num_triangles = 0;
  };

  // Renders every class of the fully posed scratch->energy.skin into the targets; the union into
  // scratch->energy.rendered. Returns the clean flag.
  bool RenderAllClasses(const ViewObservation& view, IncrementalScratch* scratch,
                        std::span<BitMask* const> targets) const;

  const SilhouetteEnergy* energy_;
  std::vector<std::vector<Eigen::Vector3i>> classes_;  // per class, mesh vertex indices
  std::vector<MoveSet> sets_;
  int num_triangles_ = 0;
};

}  // namespace markerless
