#include "markerless/track/tracker.h"

#include <Eigen/Eigenvalues>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>
#include <utility>

#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skinning.h"
#include "markerless/geometry/rotation.h"
#include "markerless/track/annealing.h"
#include "markerless/track/incremental_energy.h"
#include "markerless/track/start_poses.h"
#include "markerless/util/error.h"
#include "markerless/util/parallel.h"
#include "markerless/util/random.h"
#include "markerless/util/require.h"
#include "markerless/util/timer.h"

namespace markerless {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kInfinite = std::numeric_limits<double>::infinity();
constexpr int kMaxParticles = (1 << 20) - 2;  // particle slots of a stream id (slot N: resampling)
constexpr int kMaxLayers = 2046;               // layer slots (slot M: the final resampling)
constexpr int kHistory = 15;                   // frames in the lost-tracking running median
constexpr int kMinHistory = 5;
constexpr int kHeadings = 24;                  // InitialiseStanding heading grid
constexpr int kStandingRefinePasses = 1;
// Recovery searches draw from layer slots 2048 + 16 attempt + layer (above kMaxLayers); the
// resampling offset of a search layer from particle slot kSearchResampleSlot.
constexpr int kRecoveryLayerBase = 2048;
constexpr int kRecoveryLayersPerAttempt = 16;
constexpr int kHeadingAttempt = kNumTrackedParts;  // attempts 1..4: limbs (TrackedPart), 5: heading
constexpr int kPairAttempt = kHeadingAttempt + 1;  // 6, 7: the first-pose search's leg / arm pairs
constexpr int kSearchResampleSlot = (1 << 20) - 1;
constexpr int kMaxSearchCandidates = (1 << 20) - 2;

using ParticleMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Stream id of draw slot `slot` (a particle, or N for resampling) of layer `layer` in `frame`:
// frame in the high 32 bits (two's complement for negative internal passes), layer in bits
// 20..31, slot in bits 0..19. Unique for the ranges Check allows.
std::uint64_t StreamId(int frame, int layer, int slot) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(frame)) << 32) |
         (static_cast<std::uint64_t>(layer) << 20) | static_cast<std::uint64_t>(slot);
}

}  // namespace

// The types AnnealedParticleFilter::Impl holds (a named namespace: a class with external linkage
// should not have members of types with internal linkage).
namespace tracker_internal {

enum class DofKind { kLinear, kCircular };  // kLinear: translation or bounded angle

struct DofInfo {
  DofKind kind = DofKind::kLinear;
  double low = -std::numeric_limits<double>::infinity(),
         high = std::numeric_limits<double>::infinity();
  bool rotation = false;
  int group = -1;  // index into rotation groups, -1 for a single DOF
  // Root turns (AnnealingOptions::turn_root): the axis (0 x, 1 y, 2 z of the root's rotation
  // frame) whose component of the turn vector this DOF's step is; -1: the step adds to the value.
  int turn_axis = -1;
};

// A joint whose three rotation channels are all in the state: dof[k] is the state index of the
// channel about order.axes[k] (so the angles (x[dof[0]], x[dof[1]], x[dof[2]]) feed
// RotationFromEuler(., order) = R(q) of skeleton.h).
struct RotationGroup {
  int joint = -1;
  EulerOrder order;
  std::array<int, 3> dof{};
};

struct ThreadScratch {
  EnergyScratch energy;
  Eigen::VectorXd frame;
  SilhouetteRenderer part_renderer;  // one body part's triangles (no culling)
  BitMask part_mask;
  IncrementalScratch incremental;  // the incremental layers' (AnnealingOptions::incremental)
};

}  // namespace tracker_internal

namespace {

using tracker_internal::DofInfo;
using tracker_internal::DofKind;
using tracker_internal::RotationGroup;
using tracker_internal::ThreadScratch;

bool IsCircularRotation(const StateDof& dof, bool rotation) {
  return rotation && (dof.limits.upper - dof.limits.lower >= 2.0 * kPi - 1e-9);
}

// world_up normalised; InvalidInputError for a zero or non-finite vector.
Eigen::Vector3d UpDirection(const Eigen::Vector3d& world_up) {
  MARKERLESS_REQUIRE(world_up.allFinite() && world_up.norm() > 1e-12,
                     "world_up ({}, {}, {}) is not a direction", world_up.x(), world_up.y(),
                     world_up.z());
  return world_up.normalized();
}

double Constrain(const DofInfo& info, double value) {
  return info.kind == DofKind::kCircular ? WrapAngle(value)
                                         : ReflectIntoLimits(value, info.low, info.high);
}

// The two Euler solutions of one rotation, given one of them: a and (a0 + pi, pi - a1, a2 + pi).
std::array<Eigen::Vector3d, 2> EulerSolutions(const Eigen::Vector3d& a) {
  return {a, Eigen::Vector3d(a[0] + kPi, kPi - a[1], a[2] + kPi)};
}

}  // namespace

const char* LegSearchName(LegSearch legs) {
  switch (legs) {
    case LegSearch::kNever:
      return "never";
    case LegSearch::kWhenSuspect:
      return "suspect";
    case LegSearch::kAlways:
      return "always";
  }
  return "?";
}

LegSearch LegSearchFromName(const std::string& name) {
  for (const LegSearch legs : {LegSearch::kNever, LegSearch::kWhenSuspect, LegSearch::kAlways})
    if (name == LegSearchName(legs)) return legs;
  MARKERLESS_THROW(InvalidInputError, "leg searches '{}': expected never, suspect or always", name);
}

const char* TemporalModelName(TemporalModel model) {
  switch (model) {
    case TemporalModel::kZeroVelocity:
      return "zero";
    case TemporalModel::kConstantVelocity:
      return "constant";
    case TemporalModel::kRootVelocity:
      return "root";
    case TemporalModel::kRootPoseVelocity:
      return "root_pose";
  }
  return "unknown";
}

TemporalModel TemporalModelFromName(const std::string& name) {
  for (const TemporalModel model : {TemporalModel::kZeroVelocity, TemporalModel::kConstantVelocity,
                                    TemporalModel::kRootVelocity,
                                    TemporalModel::kRootPoseVelocity}) {
    if (name == TemporalModelName(model)) return model;
  }
  MARKERLESS_THROW(InvalidInputError, "unknown temporal model '{}' (zero, constant, root or root_pose)", name);
}

bool AnnealingOptions::Check(std::string* why) const {
  auto fail = [&](std::string message) {
    if (why) *why = std::move(message);
    return false;
  };
  if (particles < 1 || particles > kMaxParticles)
    return fail(fmt::format("particles {} outside [1, {}]", particles, kMaxParticles));
  if (layers < 1 || layers > kMaxLayers)
    return fail(fmt::format("layers {} outside [1, {}]", layers, kMaxLayers));
  if (hierarchical && layers < 2)
    return fail(fmt::format(
        "hierarchical annealing needs >= 2 layers, got {} (use the flat schedule)", layers));
  if (!(survival_rate > 0.0 && survival_rate <= 1.0))
    return fail(fmt::format("survival rate {} outside (0, 1]", survival_rate));
  for (Eigen::Index i = 0; i < initial_stddev.size(); ++i)
    if (!std::isfinite(initial_stddev[i]) || initial_stddev[i] < 0.0)
      return fail(fmt::format("initial stddev {} of DOF {} must be finite and >= 0",
                              initial_stddev[i], i));
  if (threads < 0) return fail(fmt::format("threads {} must be >= 0", threads));
  if (!std::isfinite(velocity_noise_gain) || velocity_noise_gain < 0)
    return fail(fmt::format("velocity noise gain {} must be finite and >= 0", velocity_noise_gain));
  if (!std::isfinite(limb_stddev_scale) || limb_stddev_scale <= 0)
    return fail(fmt::format("limb stddev scale {} must be finite and > 0", limb_stddev_scale));
  if (torso_layers < 0 || (torso_layers > 0 && torso_layers >= layers))
    return fail(fmt::format("torso layers {} outside [1, {}] (0: half the layers)", torso_layers,
                            layers - 1));
  if (!refine.Check(why)) return false;
  if (!recovery.Check(why)) return false;
  return true;
}

std::string RobustnessSettings(const AnnealingOptions& options) {
  const RecoveryOptions& r = options.recovery;
  std::string schedule;
  if (options.turn_root) schedule += "; root_turns";
  if (options.refine.rounds > 0)
    schedule += fmt::format("; refine={}x{}", options.refine.rounds, options.refine.rotation_step);
  if (options.hierarchical && (options.limb_layers || options.torso_layers > 0))
    schedule += fmt::format("; torso_layers={}; limb_layers={}", options.torso_layers,
                           options.limb_layers ? fmt::format("on scale={}", options.limb_stddev_scale)
                                               : std::string("off"));
  if (!r.enabled)
    return fmt::format("velocity_noise={}{}; recovery=off", options.velocity_noise_gain, schedule);
  // (the diagnosis alone changes no estimate)
  return fmt::format(
      "velocity_noise={}{}; recovery=on attempts={} candidates={} refine_layers={} spread={} "
      "min_gain={} heading={} retry_frames={} part_threshold={} unexplained_threshold={} "
      "min_part_pixels={}{}",
      options.velocity_noise_gain, schedule, r.max_attempts, r.candidates, r.refine_layers,
      r.spread, r.min_gain, r.heading ? 1 : 0, r.retry_frames, r.diagnostics.off_threshold,
      r.diagnostics.unexplained_threshold, r.diagnostics.min_part_pixels,
      r.max_attempts == 0                 ? ""
      : r.legs == LegSearch::kNever       ? " arms_only"
      : r.legs == LegSearch::kWhenSuspect ? " legs_when_suspect"
                                          : "");
}

bool RefineOptions::Check(std::string* why) const {
  const auto fail = [&](std::string text) {
    if (why) *why = std::move(text);
    return false;
  };
  if (rounds < 0 || rounds > 8) return fail(fmt::format("refine rounds {} outside [0, 8]", rounds));
  if (!std::isfinite(rotation_step) || rotation_step <= 0)
    return fail(fmt::format("refine rotation step {} must be finite and > 0", rotation_step));
  return true;
}

bool RecoveryOptions::Check(std::string* why) const {
  const auto fail = [&](std::string text) {
    if (why) *why = std::move(text);
    return false;
  };
  if (!diagnostics.Check(why)) return false;
  if (enabled && !diagnose) return fail("recovery needs the per-part diagnosis (diagnose)");
  if (candidates < 0 || candidates > kMaxSearchCandidates)
    return fail(fmt::format("recovery candidates {} outside [0, {}]", candidates,
                            kMaxSearchCandidates));
  if (refine_layers < 1 || refine_layers >= kRecoveryLayersPerAttempt)
    return fail(fmt::format("recovery refine layers {} outside [1, {}]", refine_layers,
                            kRecoveryLayersPerAttempt - 1));
  if (!std::isfinite(spread) || spread <= 0)
    return fail(fmt::format("recovery spread {} must be finite and > 0", spread));
  if (!std::isfinite(min_gain) || min_gain < 0)
    return fail(fmt::format("recovery min_gain {} must be finite and >= 0", min_gain));
  if (max_attempts < 0 || max_attempts > 4)
    return fail(fmt::format("recovery max_attempts {} outside [0, 4]", max_attempts));
  if (retry_frames < 0) return fail(fmt::format("recovery retry_frames {} must be >= 0", retry_frames));
  return true;
}

bool InitialStddevOptions::Check(std::string* why) const {
  const auto fail = [&](const std::string& text) {
    if (why) *why = text;
    return false;
  };
  for (const auto& [name, value] : {std::pair{"translation", translation},
                                    std::pair{"root rotation", root_rotation},
                                    std::pair{"joint rotation", joint_rotation}}) {
    if (!std::isfinite(value) || value < 0)
      return fail(fmt::format("initial {} stddev {} is not finite and >= 0", name, value));
  }
  return true;
}

Eigen::VectorXd DefaultInitialStddev(const DofLayout& layout, const InitialStddevOptions& sigma_0) {
  Eigen::VectorXd stddev(layout.Size());
  for (int d = 0; d < layout.Size(); ++d) {
    const StateDof& dof = layout.dofs[d];
    const std::string_view channel =
        dof.name.size() >= 2 ? std::string_view(dof.name).substr(dof.name.size() - 2) : "";
    const bool translation = !channel.empty() && channel[0] == 'T';
    double sigma = translation ? sigma_0.translation
                               : (dof.joint == 0 ? sigma_0.root_rotation : sigma_0.joint_rotation);
    const double range = dof.limits.upper - dof.limits.lower;
    if (std::isfinite(range)) sigma = std::min(sigma, 0.25 * range);
    stddev[d] = sigma;
  }
  return stddev;
}

struct AnnealedParticleFilter::Impl {
  Impl(const BodyModel& body, const AnnealingOptions& annealing,
       const EnergyOptions& energy_options)
      : layout(body.layout),
        options(annealing),
        model(body),
        energy(model, energy_options),
        pool(annealing.threads),
        scratch(pool,
                [this] {
                  ThreadScratch s{EnergyScratch(model),
                                  Eigen::VectorXd(model.skeleton().NumChannels()),
                                  SilhouetteRenderer(), BitMask(), IncrementalScratch()};
                  return s;
                }),
        serial_scratch(model) {}

  // Perturbs particle i of a layer from parent row `parent` (in `source`); see Track.
  // `moves`: the layer's DOF mask (layer_moves).
  void SampleParticle(const ParticleMatrix& source, int parent, int i, int frame, int layer,
                      double scale, const std::vector<char>& moves, const Eigen::VectorXd* velocity) {
    RandomStream random(options.seed, StreamId(frame, layer, i));
    current.row(i) = source.row(parent);
    MoveRow(current.row(i), [&](int d) {
      double step = velocity ? (*velocity)[d] : 0.0;
      if (moves[d]) step += scale * frame_stddev[d] * random.Normal();
      return step;
    });
  }

  // Moves `row` by one step per DOF, step_of(d) (called once per DOF, in DOF order, so that the
  // random draws keep their order): a single DOF becomes Constrain(x_d + step); the root's
  // rotation DOFs, with root turns (turn_axis >= 0), together turn the root by the rotation
  // vector v (v[turn_axis] = step): R(q') = Exp(v) R(q) (TurnRootBy). A zero step leaves a DOF's
  // value as it is, bit for bit.
  template <typename StepOf>
  void MoveRow(Eigen::Ref<Eigen::RowVectorXd> row, StepOf&& step_of) const {
    Eigen::Vector3d turn = Eigen::Vector3d::Zero();
    bool turning = false;
    for (int d = 0; d < row.size(); ++d) {
      const double step = step_of(d);
      if (info[d].turn_axis >= 0) {
        turn[info[d].turn_axis] = step;
        turning = turning || step != 0.0;
      } else if (step != 0.0) {  // (x + 0 would turn a -0 into +0)
        row[d] = Constrain(info[d], row[d] + step);
      }
    }
    if (turning) TurnRootBy(row, turn);
  }
  // R(q') = Exp(v) R(q) for the root's rotation group, q' the Euler solution nearest q (each angle
  // wrapped to (-pi, pi]).
  void TurnRootBy(Eigen::Ref<Eigen::RowVectorXd> row, const Eigen::Vector3d& v) const;
  // Per DOF, the step that takes a to b in MoveRow's terms: Difference(d, b_d, a_d) for single
  // DOFs; for the root turn the rotation vector v with R(b) = Exp(v) R(a).
  Eigen::VectorXd StepBetween(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const;

  // The annealing of one frame (M layers); fills `estimate` and leaves the resampled last layer
  // in `particles`. `frame` keys the random streams.
  void Anneal(const FrameObservations& obs, int frame, const Eigen::VectorXd* velocity,
              FrameEstimate* estimate);
  void ComputeEstimate(const FrameObservations& obs, FrameEstimate* estimate);
  // Refinement (tracker.h file comment); updates *estimate and shifts `particles`.
  void Refine(const FrameObservations& obs, FrameEstimate* estimate);
  // Energies of the first `rows` rows of `set` (parallel, per-thread scratch).
  void EvaluateRows(const FrameObservations& obs, const ParticleMatrix& set, int rows,
                    std::vector<double>* out);
  // Energies of annealing layer m's particles (`current`, resampled from `parent` by `indices`),
  // the same values as EvaluateRows: incremental (IncrementalEnergy) when the layer is, storing
  // the class masks into layer_masks[1] when the next layer is; then the stores swap.
  // Returns how many particles were evaluated incrementally.
  int EvaluateLayer(const FrameObservations& obs, int m, std::vector<double>* out);
  struct SearchResult {
    Eigen::VectorXd state;
    double energy = kInfinite;
    int evaluations = 0;
  };
  // A recovery search (tracker.h file comment): K candidates from draw(i, random, row), then
  // refine_layers annealing layers perturbing the DOFs with stddev refine_stddev[d] > 0.
  SearchResult Search(const FrameObservations& obs, int frame, int attempt, int candidates,
                      int layers, const Eigen::VectorXd& refine_stddev,
                      const std::function<void(int, RandomStream&, Eigen::Ref<Eigen::RowVectorXd>)>&
                          draw);
  // The refinement's pattern search (tracker.h file comment) from `start` (energy start_energy).
  SearchResult PatternSearch(const FrameObservations& obs, const Eigen::VectorXd& start,
                             double start_energy);
  // b - a for DOF d (wrapped for circular DOFs).
  double Difference(int d, double b, double a) const {
    return info[d].kind == DofKind::kCircular ? WrapAngle(b - a) : b - a;
  }
  // A search over the DOFs of the parts in part_mask (bit p: TrackedPart p), from `base`.
  // candidates / layers: K and refine_layers (0: RecoveryOptions'). Without a library, half the
  // candidates draw those DOFs uniformly within the limits, half N(base, spread^2); with
  // `library` (states), candidates 1..L copy them from each state exactly, then alternately a
  // state + N(0, 0.1 rad) and a draw around `base` (one state per candidate for every part of
  // the mask: a pair of limbs moves together). Random streams: attempt slot `attempt`.
  SearchResult SearchParts(const FrameObservations& obs, int frame, int attempt,
                           unsigned part_mask, const Eigen::VectorXd& base, int candidates,
                           int layers, const std::vector<Eigen::VectorXd>* library);
  SearchResult SearchLimb(const FrameObservations& obs, int frame, int part,
                          const Eigen::VectorXd& base, int candidates = 0, int layers = 0,
                          const std::vector<Eigen::VectorXd>* library = nullptr) {
    return SearchParts(obs, frame, part, 1u << part, base, candidates, layers, library);
  }
  // The standing pose over the silhouettes' centroid point (InitialiseStanding, before the
  // heading), and the state indices of the root's translations (world x, y, z).
  Eigen::VectorXd PlacedStandingState(const FrameObservations& obs, const Eigen::Vector3d& up,
                                      std::array<int, 3>* translation);
  const RotationGroup* RootRotation() const {
    for (const RotationGroup& group : groups)
      if (group.joint == 0) return &group;
    return nullptr;
  }
  // The state with the root rotated by `turn` (a world rotation about the root's origin):
  // R(q') = rest^T turn rest R(q).
  Eigen::VectorXd TurnRoot(const Eigen::VectorXd& state, const Eigen::Matrix3d& turn) const;
  SearchResult SearchHeading(const FrameObservations& obs, int frame, const Eigen::VectorXd& base);
  // Diagnoses `state`, and (recovery enabled) searches suspect parts; updates *estimate.
  void Recover(const FrameObservations& obs, int frame, bool lost, FrameEstimate* estimate);
  double EnergyOfState(const FrameObservations& obs, const Eigen::VectorXd& state,
                       EnergyTerms* terms) {
    layout.FrameFromState(state, &serial_frame);
    EnergyTerms local_terms;
    EnergyTerms* t = terms ? terms : &local_terms;
    const double e = energy.Evaluate(obs, serial_frame, &serial_scratch, t);
    return e + unexplained_weight * t->unexplained + Prior(state.transpose());
  }

  DofLayout layout;
  AnnealingOptions options;
  SkinningModel model;
  SilhouetteEnergy energy;
  WorkerPool pool;
  PerWorker<ThreadScratch> scratch;
  EnergyScratch serial_scratch;
  Eigen::VectorXd serial_frame;

  std::vector<DofInfo> info;
  std::vector<RotationGroup> groups;
  int turn_group = -1;         // the root's group when its steps are turns (root turns), else -1
  std::vector<int> dof_stage;  // 1 or 2 per DOF
  // The schedule, per layer m: which DOFs it perturbs, and the stddev factor of its step.
  std::vector<std::vector<char>> layer_moves;
  std::vector<double> layer_scale;
  // Incremental layers (AnnealingOptions::incremental): per layer, its move set in `incremental`
  // (-1: every triangle is rendered); the class masks of the previous layer ([0]) and of the
  // layer being evaluated ([1]).
  std::unique_ptr<IncrementalEnergy> incremental;
  std::vector<int> layer_set;
  std::array<LayerMasks, 2> layer_masks;
  std::int64_t layer_serial = 0;        // EvaluateLayer calls so far
  std::vector<char> incremental_flags;  // per particle of the layer: evaluated incrementally
  Eigen::VectorXd frame_stddev;  // first-layer stddev of the frame being tracked (adaptive)
  Eigen::VectorXd stddev_cap;    // its per-DOF cap
  BodyPartition partition;
  std::unique_ptr<PartDiagnoser> diagnoser;
  int root_joint_child = -1;     // a spine/neck joint defining the spine axis with the root
  std::array<int, kNumTrackedParts + 1> retry_after{};  // tracked-frame count before the next try
  int tracked_frames = 0;
  ParticleMatrix search, search_parent;
  ParticleMatrix refine_set;
  std::vector<double> refine_energies;
  std::vector<double> search_energies, search_weights;
  std::vector<int> search_indices;

  // The first-pose search's twist prior (AutoStartOptions::twist_weight), added to every energy
  // while `prior_active`: sum_d prior_weight[d] (x_d - prior_centre[d])^2.
  bool prior_active = false;
  // The search's weight on EnergyTerms::unexplained (0 outside InitialiseAuto): a limb folded
  // away or hidden behind the body explains nothing, so leaving foreground unexplained costs more
  // than the energy alone says.
  double unexplained_weight = 0.0;
  Eigen::VectorXd prior_weight, prior_centre;
  // Plus, over the knee hinges: fold_weight max(0, |x_d - prior_centre[d]| - kFoldStart)^2.
  static constexpr double kFoldStart = 2.2;  // [rad] (126 degrees of knee flexion)
  Eigen::VectorXd fold_weight;
  double Prior(const Eigen::Ref<const Eigen::RowVectorXd>& x) const {
    if (!prior_active) return 0.0;
    double sum = 0.0;
    for (int d = 0; d < x.size(); ++d) {
      if (prior_weight[d] == 0 && fold_weight[d] == 0) continue;
      const double delta = Difference(d, x[d], prior_centre[d]);
      sum += prior_weight[d] * delta * delta;
      const double fold = std::max(0.0, std::abs(delta) - kFoldStart);
      sum += fold_weight[d] * fold * fold;
    }
    return sum;
  }
  // Per state DOF: 1 for the rotation DOFs of the knees (l_knee, r_knee), else 0.
  Eigen::VectorXd KneeDofs() const {
    Eigen::VectorXd knee = Eigen::VectorXd::Zero(layout.Size());
    for (const char* name : {"l_knee", "r_knee"}) {
      const std::optional<int> joint = FindJointByCanonicalName(model.skeleton(), name);
      if (!joint) continue;
      for (int d = 0; d < layout.Size(); ++d)
        if (layout.dofs[d].joint == *joint && info[d].rotation) knee[d] = 1.0;
    }
    return knee;
  }
  // The first-pose search's torso stage scores E' = full_weight E + torso_weight T with
  // T = mean over usable views of |M_torso and not O| / |M_torso| (the torso's pixels on
  // background; views where it covers < 6 pixels are skipped, T = 1 when none remains): limbs
  // still far from their place do not mask the torso's fit. torso_weight 0: E alone.
  double torso_weight = 0.0, full_weight = 1.0;
  // T of the pose whose skin EvaluateRows just posed in local->energy.skin.
  double TorsoOff(const FrameObservations& obs, ThreadScratch* local) const {
    const std::vector<Eigen::Vector3i>& triangles =
        partition.triangles[static_cast<int>(TrackedPart::kTorso)];
    double sum = 0.0;
    int views = 0;
    for (const ViewObservation& view : obs.views) {
      if (!view.usable) continue;
      local->part_renderer.Render(view.camera, local->energy.skin.vertices, triangles,
                                  &local->part_mask);
      const std::int64_t covered = local->part_mask.Count();
      if (covered < 6) continue;
      sum += static_cast<double>(CountAndNot(local->part_mask, view.mask)) /
             static_cast<double>(covered);
      ++views;
    }
    return views > 0 ? sum / views : 1.0;
  }
  // Per state DOF: 1 for the rotation DOF of the hips and spine joints (l_hip, r_hip, vl5, vl1,
  // vt6) whose axis lies along the bone (|cos| > 0.7: the twist about the bone), else 0.
  Eigen::VectorXd TwistDofs() const;

  bool initialised = false;
  ParticleMatrix particles;  // the resampled set the next frame starts from
  ParticleMatrix current;    // the layer being built
  ParticleMatrix parent;     // the previous layer
  std::vector<double> energies, weights, column;
  std::vector<int> indices;
  std::vector<Eigen::Quaterniond> quaternions;
  std::vector<Eigen::VectorXd> estimates;  // last two frame estimates, oldest first
  std::vector<double> history;             // energies of recent non-lost frames, oldest first
  int consecutive_lost = 0;                // lost frames in a row (history restarts at kHistory)
};

void AnnealedParticleFilter::Impl::Anneal(const FrameObservations& obs, int frame,
                                          const Eigen::VectorXd* velocity,
                                          FrameEstimate* estimate) {
  const int n = options.particles, m_total = options.layers;
  const double alpha = options.survival_rate;
  estimate->layers.assign(m_total, LayerStats{});
  Timer timer;
  for (int m = 0; m < m_total; ++m) {
    const std::vector<char>& moves = layer_moves[m];
    const double scale = layer_scale[m];

    timer.Restart();
    if (m == 0) {
      pool.ForRange(n, 4, [&](int begin, int end) {
        for (int i = begin; i < end; ++i)
          SampleParticle(particles, i, i, frame, m, scale, moves, velocity);
      });
    } else {
      current.swap(parent);
      pool.ForRange(n, 4, [&](int begin, int end) {
        for (int i = begin; i < end; ++i)
          SampleParticle(parent, indices[i], i, frame, m, scale, moves, nullptr);
      });
    }
    estimate->sample_seconds += timer.ElapsedSeconds();

    timer.Restart();
    estimate->incremental_evaluations += EvaluateLayer(obs, m, &energies);
    estimate->energy_seconds += timer.ElapsedSeconds();

    timer.Restart();
    LayerStats& stats = estimate->layers[m];
    stats.lambda = SolveAnnealingExponent(energies, alpha);
    AnnealingWeights(energies, stats.lambda, weights);
    stats.ess = EffectiveSampleSize(weights);
    stats.min_energy = kInfinite;
    double sum = 0.0;
    for (const double e : energies) {
      stats.min_energy = std::min(stats.min_energy, e);
      sum += e;
    }
    stats.mean_energy = sum / n;
    // Resample for the next layer, or (after the last layer) for the next frame.
    RandomStream random(options.seed, StreamId(frame, m, n));
    SystematicResample(weights, random.Uniform(), indices);
    estimate->weight_seconds += timer.ElapsedSeconds();
  }
  estimate->evaluations = n * m_total;

  timer.Restart();
  ComputeEstimate(obs, estimate);
  ++estimate->evaluations;
  estimate->estimate_seconds += timer.ElapsedSeconds();

  // The next frame starts from the resampled last layer (indices from the last resampling).
  for (int i = 0; i < n; ++i) particles.row(i) = current.row(indices[i]);
}

AnnealedParticleFilter::Impl::SearchResult AnnealedParticleFilter::Impl::PatternSearch(
    const FrameObservations& obs, const Eigen::VectorXd& start, double start_energy) {
  const RefineOptions& r = options.refine;
  const int dofs = layout.Size();
  SearchResult result;
  result.state = start;
  result.energy = start_energy;
  Eigen::VectorXd& x = result.state;
  double& e = result.energy;
  refine_set.resize(2 * dofs + 2, dofs);
  refine_energies.resize(2 * dofs + 2);
  for (int round = 0; round < r.rounds; ++round) {
    const double factor = std::ldexp(1.0, -round);
    const auto step_of = [&](int d) {
      return factor * r.rotation_step * (info[d].rotation ? 1.0 : 0.25);
    };
    for (int d = 0; d < dofs; ++d) {
      const double step = step_of(d);
      for (int sign = 0; sign < 2; ++sign) {
        Eigen::Ref<Eigen::RowVectorXd> row = refine_set.row(2 * d + sign);
        row = x.transpose();
        MoveRow(row, [&](int k) { return k == d ? (sign == 0 ? step : -step) : 0.0; });
      }
    }
    EvaluateRows(obs, refine_set, 2 * dofs, &refine_energies);
    result.evaluations += 2 * dofs;
    Eigen::VectorXd delta = Eigen::VectorXd::Zero(dofs);
    int best_row = -1;
    double best_single = e;
    for (int d = 0; d < dofs; ++d) {
      const int row = refine_energies[2 * d] <= refine_energies[2 * d + 1] ? 2 * d : 2 * d + 1;
      if (!(refine_energies[row] < e)) continue;
      // The move made: the value's change (a reflection at a limit included), or the turn.
      delta[d] = info[d].turn_axis >= 0 ? (row == 2 * d ? step_of(d) : -step_of(d))
                                        : Difference(d, refine_set(row, d), x[d]);
      if (refine_energies[row] < best_single) {
        best_single = refine_energies[row];
        best_row = row;
      }
    }
    if (best_row < 0) continue;  // no move lowers E at this step: try smaller steps
    for (int k = 0; k < 2; ++k) {
      Eigen::Ref<Eigen::RowVectorXd> row = refine_set.row(k);
      row = x.transpose();
      MoveRow(row, [&](int d) { return (k == 0 ? 1.0 : 0.5) * delta[d]; });
    }
    EvaluateRows(obs, refine_set, 2, &refine_energies);
    result.evaluations += 2;
    if (refine_energies[0] <= refine_energies[1] && refine_energies[0] < best_single) {
      x = refine_set.row(0).transpose();
      e = refine_energies[0];
    } else if (refine_energies[1] < best_single) {
      x = refine_set.row(1).transpose();
      e = refine_energies[1];
    } else {
      const int best_dof = best_row / 2;
      Eigen::RowVectorXd moved = x.transpose();
      MoveRow(moved, [&](int d) { return d == best_dof ? delta[d] : 0.0; });
      x = moved.transpose();
      e = best_single;
    }
  }
  return result;
}

void AnnealedParticleFilter::Impl::Refine(const FrameObservations& obs, FrameEstimate* estimate) {
  if (options.refine.rounds <= 0) return;
  const int evaluations_before = estimate->evaluations;
  const Eigen::VectorXd start = estimate->state;
  const SearchResult found = PatternSearch(obs, start, estimate->energy);
  estimate->evaluations += found.evaluations;
  if (found.energy < estimate->energy) {
    estimate->state = found.state;
    estimate->energy = EnergyOfState(obs, found.state, &estimate->terms);
    ++estimate->evaluations;
    const Eigen::VectorXd shift = StepBetween(start, found.state);
    for (int i = 0; i < particles.rows(); ++i)
      MoveRow(particles.row(i), [&](int d) { return shift[d]; });
  }
  estimate->refine_evaluations = estimate->evaluations - evaluations_before;
}

void AnnealedParticleFilter::Impl::ComputeEstimate(const FrameObservations& obs,
                                                   FrameEstimate* estimate) {
  const int n = options.particles, dofs = layout.Size();
  const int best = static_cast<int>(std::min_element(energies.begin(), energies.end()) -
                                    energies.begin());
  estimate->best_state = current.row(best).transpose();
  estimate->best_energy = energies[best];
  Eigen::VectorXd& state = estimate->state;
  state.resize(dofs);

  // Single DOFs: arithmetic mean (translations, bounded angles: particles never cross a wrap
  // inside a limit interval) or circular mean (full-circle angles).
  for (int d = 0; d < dofs; ++d) {
    if (info[d].group >= 0) continue;
    if (info[d].kind == DofKind::kCircular) {
      for (int i = 0; i < n; ++i) column[i] = current(i, d);
      state[d] = CircularMean(column, weights);
    } else {
      double mean = 0.0;
      for (int i = 0; i < n; ++i) mean += weights[i] * current(i, d);
      state[d] = std::clamp(mean, info[d].low, info[d].high);  // only guards rounding
    }
  }
  // Three-channel joints: quaternion mean, back to Euler angles. The two solutions
  // (a0, a1, a2) and (a0 + pi, pi - a1, a2 + pi), each angle taken nearest (mod 2 pi) to the best
  // particle's; the one violating the limits least, then nearest the best particle, wins.
  for (const RotationGroup& group : groups) {
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d angles(current(i, group.dof[0]), current(i, group.dof[1]),
                                   current(i, group.dof[2]));
      quaternions[i] = Eigen::Quaterniond(RotationFromEuler(angles, group.order));
    }
    const Eigen::Matrix3d mean = QuaternionMean(quaternions, weights).toRotationMatrix();
    const Eigen::Vector3d a = EulerFromRotation(mean, group.order);
    const std::array<Eigen::Vector3d, 2> solutions = EulerSolutions(a);
    double best_cost = kInfinite;
    Eigen::Vector3d chosen = a;
    for (const Eigen::Vector3d& solution : solutions) {
      Eigen::Vector3d candidate;
      double violation = 0.0, distance = 0.0;
      for (int k = 0; k < 3; ++k) {
        const int d = group.dof[k];
        const double reference = estimate->best_state[d];
        const double delta = WrapAngle(solution[k] - reference);
        candidate[k] = info[d].kind == DofKind::kCircular ? WrapAngle(solution[k])
                                                          : reference + delta;
        violation += std::max(0.0, info[d].low - candidate[k]) +
                     std::max(0.0, candidate[k] - info[d].high);
        distance += std::abs(delta);
      }
      const double cost = 1e3 * violation + distance;
      if (cost < best_cost) {
        best_cost = cost;
        chosen = candidate;
      }
    }
    for (int k = 0; k < 3; ++k) {
      const int d = group.dof[k];
      state[d] = std::clamp(chosen[k], info[d].low, info[d].high);
    }
  }
  estimate->energy = EnergyOfState(obs, state, &estimate->terms);
}

void AnnealedParticleFilter::Impl::EvaluateRows(const FrameObservations& obs,
                                                const ParticleMatrix& set, int rows,
                                                std::vector<double>* out) {
  pool.ForRange(rows, 2, [&](int begin, int end) {
    ThreadScratch& local = scratch.Local();
    for (int i = begin; i < end; ++i) {
      layout.FrameFromState(set.row(i).transpose(), &local.frame);
      EnergyTerms terms;  // unexplained stays 0 unless asked for
      (*out)[i] = energy.Evaluate(obs, local.frame, &local.energy,
                                  unexplained_weight > 0 ? &terms : nullptr) +
                  unexplained_weight * terms.unexplained + Prior(set.row(i));
      if (torso_weight > 0) (*out)[i] = full_weight * (*out)[i] + torso_weight * TorsoOff(obs, &local);
    }
  });
}

int AnnealedParticleFilter::Impl::EvaluateLayer(const FrameObservations& obs, int m,
                                                std::vector<double>* out) {
  ++layer_serial;  // the masks stored by the layer just before carry layer_serial - 1
  // Incremental evaluation needs E alone (the search's torso term renders the full skin), and
  // its two layers of class masks (2 N x classes x the views' masks) must stay within
  // kMaxIncrementalBytes; either way the energies are the same.
  constexpr double kMaxIncrementalBytes = 1024.0 * 1024.0 * 1024.0;
  double mask_bytes = 0;
  for (const ViewObservation& view : obs.views)
    mask_bytes += 8.0 * ((view.camera.width + 63) / 64) * view.camera.height;
  const bool usable =
      incremental && torso_weight == 0 &&
      2.0 * options.particles * incremental->NumClasses() * mask_bytes <= kMaxIncrementalBytes;
  const int set = usable && m > 0 ? layer_set[m] : -1;
  const bool store = usable && m + 1 < options.layers && layer_set[m + 1] >= 0;
  if (set < 0 && !store) {
    EvaluateRows(obs, current, options.particles, out);
    return 0;
  }
  const int n = options.particles;
  const std::vector<char>& moves = layer_moves[m];
  const LayerMasks& parents = layer_masks[0];
  LayerMasks* stored = store ? &layer_masks[1] : nullptr;
  if (store) {
    stored->Reset(n, static_cast<int>(obs.views.size()), incremental->NumClasses());
    stored->tag = layer_serial;
  }
  std::vector<char>& moved = incremental_flags;
  moved.assign(n, 0);
  pool.ForRange(n, 2, [&](int begin, int end) {
    ThreadScratch& local = scratch.Local();
    for (int i = begin; i < end; ++i) {
      layout.FrameFromState(current.row(i).transpose(), &local.frame);
      EnergyTerms terms;  // unexplained stays 0 unless asked for
      EnergyTerms* wanted = unexplained_weight > 0 ? &terms : nullptr;
      // The parent's masks hold for every DOF the layer does not move only if those are the
      // parent's exactly (SampleParticle copies them; checked, not assumed).
      bool from_parent = set >= 0 && parents.tag == layer_serial - 1;
      for (int d = 0; from_parent && d < layout.Size(); ++d)
        from_parent = moves[d] || current(i, d) == parent(indices[i], d);
      double e;
      moved[i] = from_parent;
      if (from_parent) {
        e = incremental->EvaluateMoved(obs, local.frame, set, parents, indices[i],
                                       &local.incremental, stored, i, wanted);
      } else if (store) {
        e = incremental->EvaluateStoring(obs, local.frame, &local.incremental, stored, i, wanted);
      } else {
        e = energy.Evaluate(obs, local.frame, &local.energy, wanted);
      }
      (*out)[i] = e + unexplained_weight * terms.unexplained + Prior(current.row(i));
    }
  });
  if (store) std::swap(layer_masks[0], layer_masks[1]);
  return static_cast<int>(std::count(moved.begin(), moved.end(), 1));
}

AnnealedParticleFilter::Impl::SearchResult AnnealedParticleFilter::Impl::Search(
    const FrameObservations& obs, int frame, int attempt, int candidates, int layers,
    const Eigen::VectorXd& refine_stddev,
    const std::function<void(int, RandomStream&, Eigen::Ref<Eigen::RowVectorXd>)>& draw) {
  const int n = options.particles, dofs = layout.Size();
  const int k = candidates;
  const int layer_base = kRecoveryLayerBase + kRecoveryLayersPerAttempt * attempt;
  SearchResult result;
  search.resize(std::max(k, n), dofs);
  search_parent.resize(std::max(k, n), dofs);
  search_energies.resize(std::max(k, n));
  search_weights.resize(std::max(k, n));
  search_indices.resize(n);
  pool.ForRange(k, 8, [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      RandomStream random(options.seed, StreamId(frame, layer_base, i));
      Eigen::RowVectorXd row = search.row(i);
      draw(i, random, row);
      search.row(i) = row;
    }
  });
  int rows = k;
  const auto keep_best = [&] {
    EvaluateRows(obs, search, rows, &search_energies);
    result.evaluations += rows;
    for (int i = 0; i < rows; ++i)
      if (search_energies[i] < result.energy) {
        result.energy = search_energies[i];
        result.state = search.row(i).transpose();
      }
  };
  keep_best();
  for (int layer = 1; layer <= layers; ++layer) {
    const std::span<const double> energies(search_energies.data(), rows);
    const std::span<double> weights(search_weights.data(), rows);
    AnnealingWeights(energies, SolveAnnealingExponent(energies, options.survival_rate), weights);
    RandomStream resample(options.seed, StreamId(frame, layer_base + layer, kSearchResampleSlot));
    SystematicResample(weights, resample.Uniform(), search_indices);
    search_parent.topRows(rows) = search.topRows(rows);
    const double scale = std::pow(options.survival_rate, 0.5 * (layer - 1));
    pool.ForRange(n, 8, [&](int begin, int end) {
      for (int i = begin; i < end; ++i) {
        RandomStream random(options.seed, StreamId(frame, layer_base + layer, i));
        search.row(i) = search_parent.row(search_indices[i]);
        MoveRow(search.row(i), [&](int d) {
          return refine_stddev[d] > 0 ? scale * refine_stddev[d] * random.Normal() : 0.0;
        });
      }
    });
    rows = n;
    keep_best();
  }
  return result;
}

AnnealedParticleFilter::Impl::SearchResult AnnealedParticleFilter::Impl::SearchParts(
    const FrameObservations& obs, int frame, int attempt, unsigned part_mask,
    const Eigen::VectorXd& base, int candidates, int layers,
    const std::vector<Eigen::VectorXd>* library) {
  const int dofs = layout.Size();
  const double spread = options.recovery.spread;
  const auto in_mask = [&](int d) { return ((part_mask >> partition.dof_part[d]) & 1u) != 0; };
  Eigen::VectorXd refine = Eigen::VectorXd::Zero(dofs);
  for (int d = 0; d < dofs; ++d)
    if (in_mask(d)) refine[d] = 0.5 * std::min(spread, stddev_cap[d] * 2.0);
  const int k = candidates > 0                    ? candidates
                : options.recovery.candidates > 0 ? options.recovery.candidates
                                                  : 2 * options.particles;
  return Search(obs, frame, attempt, k, layers > 0 ? layers : options.recovery.refine_layers, refine,
                [&](int i, RandomStream& random, Eigen::Ref<Eigen::RowVectorXd> row) {
                  row = base.transpose();
                  if (i == 0) return;  // the estimate itself
                  const int entries = library ? static_cast<int>(library->size()) : 0;
                  // Library: entries 1..L exactly, then alternately an entry + N(0, 0.1 rad)
                  // and a draw around base; otherwise half uniform, half around base.
                  const bool exact = i <= entries;
                  const bool from_library = library && (exact || i % 2 == 0);
                  const bool uniform = !library && i < k / 2;
                  for (int d = 0; d < dofs; ++d) {
                    if (!in_mask(d)) continue;
                    const DofInfo& dof = info[d];
                    if (from_library) {
                      const Eigen::VectorXd& pose = (*library)[(i - 1) % entries];
                      row[d] = Constrain(dof, pose[d] + (exact ? 0.0 : 0.1 * random.Normal()));
                    } else if (uniform && dof.kind == DofKind::kCircular) {
                      row[d] = random.Uniform(-kPi, kPi);
                    } else if (uniform && std::isfinite(dof.low) && std::isfinite(dof.high)) {
                      row[d] = random.Uniform(dof.low, dof.high);
                    } else {
                      row[d] = Constrain(dof, base[d] + spread * random.Normal());
                    }
                  }
                });
}

AnnealedParticleFilter::Impl::SearchResult AnnealedParticleFilter::Impl::SearchHeading(
    const FrameObservations& obs, int frame, const Eigen::VectorXd& base) {
  SearchResult none;
  if (!RootRotation() || root_joint_child < 0) return none;
  const Skeleton& skeleton = model.skeleton();
  const int dofs = layout.Size();
  // Spine axis in the world at the estimate: root -> the spine/neck joint.
  layout.FrameFromState(base, &serial_frame);
  JointTransforms world_from_joint;
  ComputeJointTransforms(skeleton, serial_frame, &world_from_joint);
  const Eigen::Vector3d axis_vector =
      world_from_joint[root_joint_child].translation() - world_from_joint[0].translation();
  if (axis_vector.norm() < 1e-6) return none;
  const Eigen::Vector3d axis = axis_vector.normalized();
  // world_from_root' = H world_from_root about the root's origin (TurnRoot).
  constexpr int kHypotheses = 6;
  std::array<Eigen::VectorXd, kHypotheses> hypotheses;
  const std::array<double, kHypotheses> angles = {kPi,         0.5 * kPi,   -0.5 * kPi,
                                                  0.25 * kPi, -0.25 * kPi, 0.0};
  for (int h = 0; h < kHypotheses; ++h)
    hypotheses[h] = TurnRoot(base, Eigen::AngleAxisd(angles[h], axis).toRotationMatrix());
  Eigen::VectorXd refine(dofs);
  for (int d = 0; d < dofs; ++d) refine[d] = 2.0 * options.initial_stddev[d];
  const int k = options.recovery.candidates > 0 ? options.recovery.candidates
                                                : 2 * options.particles;
  return Search(obs, frame, kHeadingAttempt, k, options.recovery.refine_layers, refine,
                [&](int i, RandomStream& random, Eigen::Ref<Eigen::RowVectorXd> row) {
                  const Eigen::VectorXd& hypothesis = hypotheses[i % kHypotheses];
                  row = hypothesis.transpose();
                  if (i < kHypotheses) return;
                  MoveRow(row, [&](int d) { return refine[d] * random.Normal(); });
                });
}

void AnnealedParticleFilter::Impl::Recover(const FrameObservations& obs, int frame, bool lost,
                                           FrameEstimate* estimate) {
  const RecoveryOptions& recovery = options.recovery;
  const auto diagnose = [&] {
    layout.FrameFromState(estimate->state, &serial_frame);
    estimate->diagnostics = diagnoser->Diagnose(obs, serial_frame);
  };
  diagnose();
  if (!recovery.enabled) return;
  const PartDiagnostics& diagnosis = estimate->diagnostics;
  const Eigen::VectorXd before = estimate->state;
  std::string recovered;
  const auto accept = [&](const SearchResult& found, const char* what) {
    estimate->state = found.state;
    estimate->energy = EnergyOfState(obs, found.state, &estimate->terms);
    ++estimate->evaluations;
    ++estimate->recovery_evaluations;
    if (found.energy < estimate->best_energy) {
      estimate->best_energy = found.energy;
      estimate->best_state = found.state;
    }
    if (!recovered.empty()) recovered += '+';
    recovered += what;
  };
  const auto attempt = [&](int slot, const SearchResult& found, const char* what) {
    estimate->evaluations += found.evaluations;
    estimate->recovery_evaluations += found.evaluations;

    if (found.state.size() > 0 && found.energy < estimate->energy - recovery.min_gain) {
      accept(found, what);
      return true;
    }
    retry_after[slot] = tracked_frames + recovery.retry_frames;
    return false;
  };
  // Heading first: a body turned by 180 degrees matches the silhouettes nearly as well (opposite
  // views see mirrored outlines) until a knee or elbow has to bend against its limit, so any
  // suspect part is a reason to look.
  if (recovery.heading && (diagnosis.AnySuspect() || lost) &&
      tracked_frames >= retry_after[kHeadingAttempt])
    attempt(kHeadingAttempt, SearchHeading(obs, frame, estimate->state), "heading");
  // Limbs: the suspect ones, then (foreground unexplained or lost) the others, worst first.
  std::vector<std::pair<double, int>> order;
  for (int p = 1; p < kNumTrackedParts; ++p) {
    if (!partition.found[p] || tracked_frames < retry_after[p]) continue;
    const bool leg = p == static_cast<int>(TrackedPart::kLeftLeg) ||
                     p == static_cast<int>(TrackedPart::kRightLeg);
    if (leg && recovery.legs == LegSearch::kNever) continue;
    const double off = std::isnan(diagnosis.off_silhouette[p]) ? 1.0 : diagnosis.off_silhouette[p];
    if (diagnosis.suspect[p])
      order.emplace_back(2.0 + off, p);  // suspects before the rest
    else if ((diagnosis.missing_part || lost) && !(leg && recovery.legs == LegSearch::kWhenSuspect))
      order.emplace_back(off, p);
  }
  std::sort(order.begin(), order.end(), std::greater<>());
  const int attempts = std::min<int>(recovery.max_attempts, static_cast<int>(order.size()));
  for (int a = 0; a < attempts; ++a) {
    const int part = order[a].second;
    attempt(part, SearchLimb(obs, frame, part, estimate->state),
            TrackedPartName(static_cast<TrackedPart>(part)));
  }
  if (recovered.empty()) return;
  estimate->recovered = recovered;
  diagnose();
  // Every particle moves to the recovered estimate; the older estimate is shifted by the same
  // change so the velocity (root translation) is kept.
  const Eigen::VectorXd change = StepBetween(before, estimate->state);
  for (int i = 0; i < options.particles; ++i) particles.row(i) = estimate->state.transpose();
  if (!estimates.empty()) estimates.back() = estimate->state;
  if (estimates.size() == 2) {
    Eigen::RowVectorXd front = estimates.front().transpose();
    MoveRow(front, [&](int d) { return change[d]; });
    estimates.front() = front.transpose();
  }
}

AnnealedParticleFilter::AnnealedParticleFilter(const BodyModel& body,
                                               const AnnealingOptions& options,
                                               const EnergyOptions& energy) {
  std::string why;
  if (!options.Check(&why)) MARKERLESS_THROW(InvalidInputError, "AnnealingOptions: {}", why);
  const int dofs = body.layout.Size();
  MARKERLESS_CHECK(dofs > 0, "body '{}' has an empty tracking layout", body.name);
  if (options.initial_stddev.size() != 0 && options.initial_stddev.size() != dofs)
    MARKERLESS_THROW(InvalidInputError,
                     "AnnealingOptions: initial_stddev has {} values but the layout {} DOFs",
                     options.initial_stddev.size(), dofs);
  body.layout.Validate(body.skeleton);
  impl_ = std::make_unique<Impl>(body, options, energy);
  Impl& s = *impl_;
  if (s.options.initial_stddev.size() == 0) s.options.initial_stddev = DefaultInitialStddev(s.layout);

  const Skeleton& skeleton = s.model.skeleton();
  s.info.resize(dofs);
  for (int d = 0; d < dofs; ++d) {
    const StateDof& dof = s.layout.dofs[d];
    const Joint& joint = skeleton.joint(dof.joint);
    const int channel = dof.frame_index - skeleton.ChannelOffset(dof.joint);
    MARKERLESS_CHECK(channel >= 0 && channel < static_cast<int>(joint.channels.size()),
                     "DOF {} does not map to a channel of joint {}", dof.name, joint.name);
    DofInfo& info = s.info[d];
    info.rotation = IsRotation(joint.channels[channel]);
    info.kind = IsCircularRotation(dof, info.rotation) ? DofKind::kCircular : DofKind::kLinear;
    info.low = dof.limits.lower;
    info.high = dof.limits.upper;
  }
  // Rotation groups: joints with three rotation channels, all free.
  for (int j = 0; j < skeleton.NumJoints(); ++j) {
    const Joint& joint = skeleton.joint(j);
    RotationGroup group;
    group.joint = j;
    group.order = joint.rotation_order;
    int found = 0;
    for (int k = 0; k < 3; ++k) {
      const DofType type = static_cast<DofType>(static_cast<int>(DofType::kRx) +
                                                static_cast<int>(joint.rotation_order.axes[k]));
      const std::optional<int> frame_index = skeleton.FindChannel(j, type);
      if (!frame_index) break;
      for (int d = 0; d < dofs; ++d)
        if (s.layout.dofs[d].frame_index == *frame_index) {
          group.dof[k] = d;
          ++found;
        }
    }
    if (found != 3) continue;
    for (int k = 0; k < 3; ++k) s.info[group.dof[k]].group = static_cast<int>(s.groups.size());
    s.groups.push_back(group);
  }
  // Root turns: the root's three rotation channels, when unbounded, step as one rotation.
  if (const RotationGroup* root = s.options.turn_root ? s.RootRotation() : nullptr) {
    bool unbounded = true;
    for (int k = 0; k < 3; ++k)
      unbounded = unbounded && s.info[root->dof[k]].kind == DofKind::kCircular;
    if (unbounded) {
      s.turn_group = static_cast<int>(root - s.groups.data());
      for (int k = 0; k < 3; ++k)
        s.info[root->dof[k]].turn_axis = static_cast<int>(root->order.axes[k]);
    }
  }
  // Hierarchical partition: limbs = joints at or below the hips, clavicles and shoulders.
  std::vector<bool> limb(skeleton.NumJoints(), false);
  for (const char* name : {"l_hip", "r_hip", "l_sternoclavicular", "r_sternoclavicular",
                           "l_shoulder", "r_shoulder"})
    if (const std::optional<int> j = FindJointByCanonicalName(skeleton, name)) limb[*j] = true;
  for (int j = 0; j < skeleton.NumJoints(); ++j)
    if (skeleton.joint(j).parent >= 0 && limb[skeleton.joint(j).parent]) limb[j] = true;
  s.dof_stage.resize(dofs);
  int stage2 = 0;
  for (int d = 0; d < dofs; ++d) {
    s.dof_stage[d] = limb[s.layout.dofs[d].joint] ? 2 : 1;
    stage2 += s.dof_stage[d] == 2;
  }
  if (options.hierarchical && (stage2 == 0 || stage2 == dofs))
    MARKERLESS_THROW(InvalidInputError,
                     "hierarchical annealing: cannot split the {} DOFs of body '{}' into torso and "
                     "limbs (limb DOFs found: {})",
                     dofs, body.name, stage2);

  // Adaptive-noise caps: a quarter of the limit range, else 0.5 rad / 0.1 m.
  s.stddev_cap.resize(dofs);
  for (int d = 0; d < dofs; ++d) {
    const double range = s.info[d].high - s.info[d].low;
    s.stddev_cap[d] = std::isfinite(range) ? 0.25 * range : (s.info[d].rotation ? 0.5 : 0.1);
    s.stddev_cap[d] = std::max(s.stddev_cap[d], s.options.initial_stddev[d]);
  }
  s.frame_stddev = s.options.initial_stddev;
  s.partition = MakeBodyPartition(s.model, s.layout, s.energy.render_triangles());

  // The schedule. Flat: every DOF, stddev sigma_0 sqrt(alpha)^m. Hierarchical: stage 1 for the
  // first T layers (T = torso_layers, or ceil(M/2)), then stage 2, each stage restarting at
  // sigma_0; with limb layers each stage-2 layer moves one limb (file comment).
  const int m_total = s.options.layers;
  const double root_alpha = std::sqrt(s.options.survival_rate);
  const int torso_layers = !s.options.hierarchical ? m_total
                           : s.options.torso_layers > 0 ? s.options.torso_layers
                                                        : (m_total + 1) / 2;
  bool limb_layers = s.options.hierarchical && s.options.limb_layers;
  if (limb_layers) {
    for (int d = 0; d < dofs; ++d)
      if (s.dof_stage[d] == 2 && s.partition.dof_part[d] == static_cast<int>(TrackedPart::kTorso))
        limb_layers = false;
    if (!limb_layers)
      spdlog::warn("tracker: body '{}' has limb DOFs outside the four limbs of its partition; the "
                   "limb layers move every limb together",
                   body.name);
  }
  std::array<int, kNumTrackedParts> visits{};
  for (int m = 0; m < m_total; ++m) {
    std::vector<char> moves(dofs, 0);
    double scale = 1.0;
    if (!s.options.hierarchical) {
      std::fill(moves.begin(), moves.end(), 1);
      scale = std::pow(root_alpha, m);
    } else if (m < torso_layers) {
      for (int d = 0; d < dofs; ++d) moves[d] = s.dof_stage[d] == 1;
      scale = std::pow(root_alpha, m);
    } else if (!limb_layers) {
      for (int d = 0; d < dofs; ++d) moves[d] = s.dof_stage[d] == 2;
      scale = std::pow(root_alpha, m - torso_layers);
    } else {
      const int part = 1 + (m - torso_layers) % (kNumTrackedParts - 1);  // arms, then legs
      for (int d = 0; d < dofs; ++d) moves[d] = s.dof_stage[d] == 2 && s.partition.dof_part[d] == part;
      scale = s.options.limb_stddev_scale * std::pow(root_alpha, visits[part]++);
    }
    s.layer_moves.push_back(std::move(moves));
    s.layer_scale.push_back(scale);
  }
  // Incremental layers: the layers after the first that move no root joint, each by its set of
  // moving joints; worth it while a set re-renders at most kMaxIncrementalShare of the triangles.
  constexpr double kMaxIncrementalShare = 0.7;
  s.layer_set.assign(m_total, -1);
  if (s.options.incremental) {
    std::vector<std::vector<char>> sets;
    std::vector<int> set_of_layer(m_total, -1);
    for (int m = 1; m < m_total; ++m) {
      std::vector<char> joints(skeleton.NumJoints(), 0);
      bool root = false;
      for (int d = 0; d < dofs; ++d) {
        if (!s.layer_moves[m][d]) continue;
        const int j = s.layout.dofs[d].joint;
        joints[j] = 1;
        root = root || skeleton.joint(j).parent < 0;
      }
      if (root) continue;
      const auto found = std::find(sets.begin(), sets.end(), joints);
      set_of_layer[m] = static_cast<int>(found - sets.begin());
      if (found == sets.end()) sets.push_back(std::move(joints));
    }
    if (!sets.empty() && sets.size() <= 32) {
      s.incremental = std::make_unique<IncrementalEnergy>(s.energy, sets);
      for (int m = 0; m < m_total; ++m)
        if (set_of_layer[m] >= 0 &&
            s.incremental->MovedTriangleShare(set_of_layer[m]) <= kMaxIncrementalShare)
          s.layer_set[m] = set_of_layer[m];
    }
  }
  s.diagnoser = std::make_unique<PartDiagnoser>(s.model, s.partition, s.energy.render_triangles(),
                                                s.options.recovery.diagnostics);
  for (const char* name : {"skullbase", "vc4", "vc7", "vt6", "vl1"})
    if (const std::optional<int> j = FindJointByCanonicalName(skeleton, name)) {
      s.root_joint_child = *j;
      break;
    }

  const int n = s.options.particles;
  s.particles.resize(n, dofs);
  s.current.resize(n, dofs);
  s.parent.resize(n, dofs);
  s.energies.resize(n);
  s.weights.resize(n);
  s.column.resize(n);
  s.indices.resize(n);
  s.quaternions.resize(n);
  s.serial_frame.resize(skeleton.NumChannels());
}

AnnealedParticleFilter::~AnnealedParticleFilter() = default;

const DofLayout& AnnealedParticleFilter::layout() const { return impl_->layout; }
const AnnealingOptions& AnnealedParticleFilter::options() const { return impl_->options; }
const SilhouetteEnergy& AnnealedParticleFilter::energy() const { return impl_->energy; }
const std::vector<int>& AnnealedParticleFilter::dof_stage() const { return impl_->dof_stage; }
const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>&
AnnealedParticleFilter::particles() const {
  return impl_->particles;
}

void AnnealedParticleFilter::Initialise(const Eigen::VectorXd& state) {
  Impl& s = *impl_;
  MARKERLESS_CHECK(state.size() == s.layout.Size(), "initial state has {} values, the layout {}",
                   state.size(), s.layout.Size());
  Eigen::VectorXd wrapped = state;
  for (int d = 0; d < s.layout.Size(); ++d)
    if (s.info[d].kind == DofKind::kCircular && std::isfinite(wrapped[d]))
      wrapped[d] = WrapAngle(wrapped[d]);
  s.layout.CheckState(wrapped);
  for (int i = 0; i < s.options.particles; ++i) s.particles.row(i) = wrapped.transpose();
  s.estimates.clear();
  s.history.clear();
  s.consecutive_lost = 0;
  s.retry_after.fill(0);
  s.tracked_frames = 0;
  s.frame_stddev = s.options.initial_stddev;
  s.initialised = true;
}

FrameEstimate AnnealedParticleFilter::Track(const FrameObservations& observations,
                                            int frame_index) {
  Impl& s = *impl_;
  const Timer frame_timer;
  MARKERLESS_CHECK(s.initialised, "Track(frame {}) before Initialise", frame_index);
  const int usable = observations.NumUsable();
  MARKERLESS_CHECK(usable > 0, "frame {}: no view has a usable (non-empty) silhouette",
                   frame_index);
  for (const ViewObservation& view : observations.views)
    if (!view.usable)
      spdlog::warn("frame {}: view '{}' has an empty silhouette; tracking from the other {} views",
                   frame_index, view.camera_name, usable);

  // Velocity v = x_{t-1} - x_{t-2} (angle differences wrapped for circular DOFs); root velocity:
  // only the root translation's entries, the others 0.
  std::optional<Eigen::VectorXd> velocity;
  s.frame_stddev = s.options.initial_stddev;
  if (s.estimates.size() == 2) {
    // (Root turns: the root rotation's entries are the turn vector from x_{t-2} to x_{t-1}.)
    const Eigen::VectorXd step = s.StepBetween(s.estimates[0], s.estimates[1]);
    // Adaptive first-layer stddev: max(sigma_0, g |v|), capped, for the DOFs whose motion the
    // temporal model does not predict.
    const auto predicted = [&](int d) {
      const bool root = s.layout.dofs[d].joint == 0;
      const bool root_translation = root && !s.info[d].rotation;
      return s.options.temporal == TemporalModel::kConstantVelocity ||
             (s.options.temporal == TemporalModel::kRootVelocity && root_translation) ||
             (s.options.temporal == TemporalModel::kRootPoseVelocity && root);
    };
    if (s.options.velocity_noise_gain > 0)
      for (int d = 0; d < s.layout.Size(); ++d)
        if (!predicted(d)) s.frame_stddev[d] = std::min(
            s.stddev_cap[d],
            std::max(s.options.initial_stddev[d], s.options.velocity_noise_gain * std::abs(step[d])));
    if (s.options.temporal != TemporalModel::kZeroVelocity) {
      velocity = step;
      for (int d = 0; d < s.layout.Size(); ++d)
        if (!predicted(d)) (*velocity)[d] = 0.0;
    }
  }

  FrameEstimate estimate;
  estimate.frame = frame_index;
  s.Anneal(observations, frame_index, velocity ? &*velocity : nullptr, &estimate);
  const Timer refine_timer;
  s.Refine(observations, &estimate);
  estimate.estimate_seconds += refine_timer.ElapsedSeconds();

  if (s.estimates.size() == 2) s.estimates.erase(s.estimates.begin());
  s.estimates.push_back(estimate.state);

  // Lost tracking: E > 2 median and E > median + 0.1 over the recent non-lost frames.
  const auto is_lost = [&](double energy) {
    if (static_cast<int>(s.history.size()) < kMinHistory) return false;
    std::vector<double> sorted = s.history;
    std::sort(sorted.begin(), sorted.end());
    const std::size_t h = sorted.size();
    const double median = h % 2 ? sorted[h / 2] : 0.5 * (sorted[h / 2 - 1] + sorted[h / 2]);
    return energy > 2.0 * median && energy > median + 0.1;
  };
  estimate.lost = is_lost(estimate.energy);
  if (s.options.recovery.diagnose) {
    s.Recover(observations, frame_index, estimate.lost, &estimate);
    if (!estimate.recovered.empty()) estimate.lost = is_lost(estimate.energy);
  }
  ++s.tracked_frames;
  if (estimate.lost) {
    spdlog::warn("frame {}: tracking lost? energy {:.4f} far above its running level", frame_index,
                 estimate.energy);
    // A level that persists is the new normal (e.g. the person turned to a view where the
    // silhouettes match less well): after kHistory lost frames in a row the history restarts.
    if (++s.consecutive_lost >= kHistory) {
      s.history.clear();
      s.consecutive_lost = 0;
    }
  } else {
    s.consecutive_lost = 0;
    if (static_cast<int>(s.history.size()) == kHistory) s.history.erase(s.history.begin());
    s.history.push_back(estimate.energy);
  }
  estimate.seconds = frame_timer.ElapsedSeconds();
  return estimate;
}

PoseRefinement AnnealedParticleFilter::AnnealAndSearch(
    const FrameObservations& observations, PoseRefinement start, int passes, double scale,
    const std::function<int(int)>& stream_of_pass) {
  Impl& s = *impl_;
  PoseRefinement best = std::move(start);
  for (int pass = 0; pass < passes; ++pass) {
    Initialise(best.state);
    s.frame_stddev = scale * s.options.initial_stddev;
    FrameEstimate annealed;
    s.Anneal(observations, stream_of_pass(pass), nullptr, &annealed);
    best.evaluations += annealed.evaluations;
    if (annealed.energy < best.energy) {
      best.state = annealed.state;
      best.energy = annealed.energy;
    }
    if (annealed.best_energy < best.energy) {
      best.state = annealed.best_state;
      best.energy = annealed.best_energy;
    }
  }
  const Impl::SearchResult refined = s.PatternSearch(observations, best.state, best.energy);
  best.evaluations += refined.evaluations;
  if (refined.energy < best.energy) {
    best.state = refined.state;
    best.energy = refined.energy;
  }
  return best;
}

PoseRefinement AnnealedParticleFilter::RefinePose(const FrameObservations& observations,
                                                  const Eigen::VectorXd& state, int anneal_passes,
                                                  double anneal_scale, int stream_frame) {
  Impl& s = *impl_;
  MARKERLESS_CHECK(anneal_passes >= 0 && anneal_scale > 0, "RefinePose: bad passes {} or scale {}",
                   anneal_passes, anneal_scale);
  PoseRefinement start;
  start.state = state;
  start.energy = s.EnergyOfState(observations, state, nullptr);
  start.evaluations = 1;
  const PoseRefinement best = AnnealAndSearch(observations, start, anneal_passes, anneal_scale,
                                              [&](int pass) { return stream_frame - pass; });
  Initialise(best.state);
  return best;
}

double AnnealedParticleFilter::Evaluate(const FrameObservations& observations,
                                        const Eigen::VectorXd& state, EnergyTerms* terms) const {
  const Impl& s = *impl_;
  MARKERLESS_CHECK(state.size() == s.layout.Size(), "state has {} values, the layout {}",
                   state.size(), s.layout.Size());
  EnergyScratch scratch(s.model);
  return s.energy.Evaluate(observations, s.layout.FrameFromState(state), &scratch, terms);
}

Eigen::VectorXd AnnealedParticleFilter::Impl::TwistDofs() const {
  const Skeleton& skeleton = model.skeleton();
  Eigen::VectorXd twist = Eigen::VectorXd::Zero(layout.Size());
  for (const char* name : {"l_hip", "r_hip", "vl5", "vl1", "vt6"}) {
    const std::optional<int> joint = FindJointByCanonicalName(skeleton, name);
    if (!joint) continue;
    // Bone direction in the joint's frame: the mean of its children's offsets (or its end site).
    Eigen::Vector3d bone = Eigen::Vector3d::Zero();
    for (int c = 0; c < skeleton.NumJoints(); ++c)
      if (skeleton.joint(c).parent == *joint) bone += skeleton.joint(c).offset_in_parent;
    if (bone.norm() < 1e-6 && skeleton.joint(*joint).end_site) bone = *skeleton.joint(*joint).end_site;
    if (bone.norm() < 1e-6) continue;
    bone.normalize();
    for (int d = 0; d < layout.Size(); ++d) {
      const StateDof& dof = layout.dofs[d];
      if (dof.joint != *joint || !info[d].rotation) continue;
      const Joint& j = skeleton.joint(*joint);
      const DofType type = j.channels[dof.frame_index - skeleton.ChannelOffset(*joint)];
      const int axis = static_cast<int>(type) - static_cast<int>(DofType::kRx);
      if (std::abs(bone[axis]) > 0.7) twist[d] = 1.0;
    }
  }
  return twist;
}

Eigen::VectorXd AnnealedParticleFilter::Impl::PlacedStandingState(
    const FrameObservations& obs, const Eigen::Vector3d& up, std::array<int, 3>* translation) {
  const Skeleton& skeleton = model.skeleton();
  const int dofs = layout.Size();

  // Standing pose: base-frame values, the mean of the limits (or the bound) where outside.
  Eigen::VectorXd state = layout.SelectState(layout.base_frame);
  for (int d = 0; d < dofs; ++d) {
    const double low = info[d].low, high = info[d].high;
    if (state[d] >= low && state[d] <= high) continue;
    state[d] = std::isfinite(low) && std::isfinite(high) ? 0.5 * (low + high)
               : std::isfinite(low)                      ? low
                                                         : high;
  }

  // Root translation DOFs (root translations are in the world frame).
  *translation = {-1, -1, -1};
  for (int d = 0; d < dofs; ++d) {
    const StateDof& dof = layout.dofs[d];
    if (dof.joint != 0) continue;
    for (int a = 0; a < 3; ++a)
      if (skeleton.FindChannel(0, static_cast<DofType>(a)) == dof.frame_index) (*translation)[a] = d;
  }
  MARKERLESS_REQUIRE((*translation)[0] >= 0 && (*translation)[1] >= 0 && (*translation)[2] >= 0,
                     "a pose search from the silhouettes needs the root's three translations in "
                     "the tracking state");
  MARKERLESS_REQUIRE(RootRotation() != nullptr,
                     "a pose search from the silhouettes needs the root's three rotations in the "
                     "tracking state");

  // Position: least-squares point nearest the rays through the silhouette centroids.
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  int rays = 0;
  for (const ViewObservation& view : obs.views) {
    if (!view.usable) continue;
    double sx = 0.0, sy = 0.0, count = 0.0;
    for (int y = 0; y < view.mask.height(); ++y)
      for (int x = 0; x < view.mask.width(); ++x)
        if (view.mask.Get(x, y)) {
          sx += x;
          sy += y;
          count += 1.0;
        }
    if (count == 0.0) continue;
    const Eigen::Vector3d centre = view.camera.CentreInWorld();
    const Eigen::Vector3d direction =
        (view.camera.Unproject(Eigen::Vector2d(sx / count, sy / count), 1.0) - centre).normalized();
    const Eigen::Matrix3d projector = Eigen::Matrix3d::Identity() - direction * direction.transpose();
    a += projector;
    b += projector * centre;
    ++rays;
  }
  MARKERLESS_REQUIRE(rays >= 2,
                     "the first frame has {} view(s) with a silhouette; placing the person needs "
                     "at least 2 (check the masks of that frame)",
                     rays);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(a);
  MARKERLESS_REQUIRE(solver.eigenvalues()[0] > 1e-6 * solver.eigenvalues()[2],
                     "the cameras' rays through the silhouettes are (nearly) parallel: the "
                     "person's position cannot be triangulated");
  const Eigen::Vector3d centre_point = a.ldlt().solve(b);

  // Move the root over the point, lowest skin vertex onto the floor up . x = 0.
  Eigen::VectorXd frame = layout.FrameFromState(state);
  PoseSkin(model, frame, &serial_scratch.skin);
  double lowest = kInfinite;
  for (const Eigen::Vector3f& v : serial_scratch.skin.vertices)
    lowest = std::min(lowest, up.dot(v.cast<double>()));
  const Eigen::Vector3d root = serial_scratch.skin.world_from_joint[0].translation();
  const Eigen::Vector3d horizontal_shift =
      (centre_point - up.dot(centre_point) * up) - (root - up.dot(root) * up);
  const Eigen::Vector3d shift = horizontal_shift - lowest * up;
  for (int k = 0; k < 3; ++k) state[(*translation)[k]] += shift[k];
  return state;
}

Eigen::VectorXd AnnealedParticleFilter::Impl::TurnRoot(const Eigen::VectorXd& state,
                                                       const Eigen::Matrix3d& turn) const {
  const RotationGroup* root_rotation = RootRotation();
  const Eigen::Matrix3d& rest = model.skeleton().joint(0).parent_from_joint_rest;
  const Eigen::Vector3d q0(state[root_rotation->dof[0]], state[root_rotation->dof[1]],
                           state[root_rotation->dof[2]]);
  const Eigen::Vector3d q = EulerFromRotation(
      rest.transpose() * turn * rest * RotationFromEuler(q0, root_rotation->order),
      root_rotation->order);
  Eigen::VectorXd turned = state;
  for (int k = 0; k < 3; ++k)
    turned[root_rotation->dof[k]] = Constrain(info[root_rotation->dof[k]], q[k]);
  return turned;
}

void AnnealedParticleFilter::Impl::TurnRootBy(Eigen::Ref<Eigen::RowVectorXd> row,
                                              const Eigen::Vector3d& v) const {
  const RotationGroup& group = groups[turn_group];
  const Eigen::Vector3d q(row[group.dof[0]], row[group.dof[1]], row[group.dof[2]]);
  const double angle = v.norm();
  const Eigen::Matrix3d turn = angle > 0 ? Eigen::AngleAxisd(angle, v / angle).toRotationMatrix()
                                         : Eigen::Matrix3d::Identity();
  const Eigen::Vector3d a =
      EulerFromRotation(turn * RotationFromEuler(q, group.order), group.order);
  // Of the two Euler solutions, the nearer to q.
  double best_distance = kInfinite;
  for (const Eigen::Vector3d& solution : EulerSolutions(a)) {
    double distance = 0.0;
    for (int k = 0; k < 3; ++k) distance += std::abs(WrapAngle(solution[k] - q[k]));
    if (distance < best_distance) {
      best_distance = distance;
      for (int k = 0; k < 3; ++k) row[group.dof[k]] = WrapAngle(solution[k]);
    }
  }
}

Eigen::VectorXd AnnealedParticleFilter::Impl::StepBetween(const Eigen::VectorXd& a,
                                                          const Eigen::VectorXd& b) const {
  Eigen::Vector3d turn = Eigen::Vector3d::Zero();
  if (turn_group >= 0) {
    const RotationGroup& group = groups[turn_group];
    const auto rotation = [&](const Eigen::VectorXd& x) {
      return RotationFromEuler(Eigen::Vector3d(x[group.dof[0]], x[group.dof[1]], x[group.dof[2]]),
                               group.order);
    };
    const Eigen::AngleAxisd turn_ab(rotation(b) * rotation(a).transpose());
    turn = turn_ab.angle() * turn_ab.axis();
  }
  Eigen::VectorXd step(a.size());
  for (int d = 0; d < a.size(); ++d)
    step[d] = info[d].turn_axis >= 0 ? turn[info[d].turn_axis] : Difference(d, b[d], a[d]);
  return step;
}

Eigen::VectorXd AnnealedParticleFilter::InitialiseStanding(const FrameObservations& first_frame,
                                                           const Eigen::Vector3d& world_up) {
  Impl& s = *impl_;
  const Eigen::Vector3d up = UpDirection(world_up);
  std::array<int, 3> translation;
  const Eigen::VectorXd state = s.PlacedStandingState(first_frame, up, &translation);

  // Heading: world_from_root' = H(theta) world_from_root about the root's origin.
  double best_energy = kInfinite;
  Eigen::VectorXd best = state;
  for (int h = 0; h < kHeadings; ++h) {
    const double theta = 2.0 * kPi * h / kHeadings;
    const Eigen::VectorXd candidate =
        s.TurnRoot(state, Eigen::AngleAxisd(theta, up).toRotationMatrix());
    const double e = s.EnergyOfState(first_frame, candidate, nullptr);
    if (e < best_energy) {
      best_energy = e;
      best = candidate;
    }
  }
  // Refinement: annealing passes on this frame (random streams of internal frames -1, -2, ...).
  Initialise(best);
  for (int pass = 0; pass < kStandingRefinePasses; ++pass) {
    FrameEstimate refined;
    s.Anneal(first_frame, -1 - pass, nullptr, &refined);
    if (refined.energy < best_energy) {
      best_energy = refined.energy;
      best = refined.state;
    }
  }
  Initialise(best);
  return best;
}

bool AutoStartOptions::Check(std::string* why) const {
  const auto fail = [&](const std::string& reason) {
    if (why) *why = reason;
    return false;
  };
  if (headings < 1 || headings > 72) return fail(fmt::format("headings {} outside [1, 72]", headings));
  if (candidates < 0 || candidates > kMaxSearchCandidates)
    return fail(fmt::format("candidates {} outside [0, {}]", candidates, kMaxSearchCandidates));
  if (refine_layers < 1 || refine_layers > 12)
    return fail(fmt::format("refine layers {} outside [1, 12]", refine_layers));
  if (limb_rounds < 0 || limb_rounds > 8)
    return fail(fmt::format("limb rounds {} outside [0, 8]", limb_rounds));
  if (anneal_passes < 0 || anneal_passes > 8)
    return fail(fmt::format("anneal passes {} outside [0, 8]", anneal_passes));
  if (!(std::isfinite(anneal_scale) && anneal_scale > 0))
    return fail(fmt::format("anneal scale {} is not positive", anneal_scale));
  if (!(max_lean >= 0 && max_lean <= kPi)) return fail(fmt::format("max lean {} outside [0, pi]", max_lean));
  if (!(std::isfinite(max_drop) && max_drop >= 0))
    return fail(fmt::format("max drop {} is negative", max_drop));
  if (!(std::isfinite(twist_weight) && twist_weight >= 0))
    return fail(fmt::format("twist weight {} is negative", twist_weight));
  if (!(std::isfinite(fold_weight) && fold_weight >= 0))
    return fail(fmt::format("fold weight {} is negative", fold_weight));
  if (!(std::isfinite(torso_weight) && torso_weight >= 0) ||
      !(std::isfinite(torso_full_weight) && torso_full_weight >= 0) ||
      torso_weight + torso_full_weight <= 0)
    return fail(fmt::format("torso weights {} and {}: non-negative, not both 0", torso_weight,
                            torso_full_weight));
  if (!(std::isfinite(unexplained_weight) && unexplained_weight >= 0))
    return fail(fmt::format("unexplained weight {} is negative", unexplained_weight));
  return true;
}

AutoStartReport AnnealedParticleFilter::InitialiseAuto(const FrameObservations& first_frame,
                                                      const Eigen::Vector3d& world_up,
                                                      const AutoStartOptions& auto_options) {
  Impl& s = *impl_;
  const Timer timer;
  std::string why;
  if (!auto_options.Check(&why)) MARKERLESS_THROW(InvalidInputError, "AutoStartOptions: {}", why);
  const Eigen::Vector3d up = UpDirection(world_up);
  std::array<int, 3> translation;
  const Eigen::VectorXd placed = s.PlacedStandingState(first_frame, up, &translation);
  // The pose library (start_poses.h) fitted from the placed base pose; just that pose on a
  // skeleton without the evaluation joints.
  std::vector<Eigen::VectorXd> poses;
  try {
    for (const StartPose& pose : MakeStartPoses(s.model.skeleton(), s.layout, placed)) {
      poses.push_back(pose.state);
      spdlog::debug("first pose search: pose '{}' fitted {:.1f} mm from its targets", pose.name,
                    pose.fit_error_m * 1e3);
    }
  } catch (const InvalidInputError& error) {
    spdlog::warn("first pose search without its pose library: {}", error.what());
    poses = {placed};
  }
  // Per limb (TrackedPart 1..4): configurations covering its reach, and the library's poses.
  std::array<std::vector<Eigen::VectorXd>, kNumTrackedParts> limb_library;
  if (poses.size() > 1) {
    s.pool.ForRange(4, 1, [&](int begin, int end) {
      for (int limb = begin; limb < end; ++limb)
        limb_library[limb + 1] = MakeLimbConfigurations(s.model.skeleton(), s.layout, placed, limb);
    });
    for (int part = 1; part < kNumTrackedParts; ++part)
      limb_library[part].insert(limb_library[part].end(), poses.begin(), poses.end());
    spdlog::debug("first pose search: pose library of {} + 4 x {} limb configurations in {:.2f} s",
                  poses.size(), limb_library[1].size() - poses.size(), timer.ElapsedSeconds());
  }
  const int n = s.options.particles, dofs = s.layout.Size();
  const int k = auto_options.candidates > 0 ? auto_options.candidates
                                            : std::min(2 * n, kMaxSearchCandidates);
  // Two horizontal directions (any orthonormal pair perpendicular to up).
  const Eigen::Vector3d east = up.unitOrthogonal(), north = up.cross(east);
  const auto torso_joint = [&](int d) {
    return s.partition.dof_part[d] == static_cast<int>(TrackedPart::kTorso) &&
           s.layout.dofs[d].joint != 0;
  };
  Eigen::VectorXd torso_stddev = Eigen::VectorXd::Zero(dofs);
  for (int d = 0; d < dofs; ++d) {
    if (s.layout.dofs[d].joint == 0)
      torso_stddev[d] = s.info[d].rotation ? 0.15 : 0.04;
    else if (torso_joint(d))
      torso_stddev[d] = 0.15;
  }

  // Twist prior: the silhouettes barely tell a pelvis turned by 40 degrees with the thighs and
  // spine twisted back from a pelvis facing the right way, so among such explanations the search
  // prefers the untwisted one.
  s.prior_centre = placed;
  s.prior_weight = auto_options.twist_weight * s.TwistDofs();
  s.fold_weight = auto_options.fold_weight * s.KneeDofs();
  s.prior_active = auto_options.twist_weight > 0 || auto_options.fold_weight > 0;
  for (int d = 0; d < dofs; ++d)
    if (s.prior_weight[d] > 0) spdlog::debug("first pose search: twist prior on {}", s.layout.dofs[d].name);
  s.unexplained_weight = auto_options.unexplained_weight;
  // The search's terms off again: before the final energy, and on any exception.
  struct SearchTermsOff {
    Impl& s;
    void operator()() const {
      s.prior_active = false;
      s.unexplained_weight = 0.0;
      s.torso_weight = 0.0;
      s.full_weight = 1.0;
    }
    ~SearchTermsOff() { (*this)(); }
  } search_terms_off{s};

  AutoStartReport report;
  report.energy = kInfinite;
  report.sector_energy.assign(auto_options.headings, kInfinite);
  // Internal frame ids of the search's random streams: -1000 - 64 sector - step.
  const auto stream_frame = [](int sector, int step) { return -1000 - 64 * sector - step; };
  const double width = 2.0 * kPi / auto_options.headings;
  for (int sector = 0; sector < auto_options.headings; ++sector) {
    // Torso: heading, lean, pelvis height, spine (see AutoStartOptions).
    s.torso_weight = auto_options.torso_weight;
    s.full_weight = auto_options.torso_full_weight;
    Impl::SearchResult best = s.Search(
        first_frame, stream_frame(sector, 0), 0, k, auto_options.refine_layers, torso_stddev,
        [&](int i, RandomStream& random, Eigen::Ref<Eigen::RowVectorXd> row) {
          const Eigen::VectorXd& pose = poses[i % poses.size()];
          const double theta = width * (sector + (i == 0 ? 0.5 : random.Uniform()));
          const bool leaning = random.Uniform() < 0.5;
          const double phi = random.Uniform(0.0, 2.0 * kPi);
          const double lean = leaning ? random.Uniform(0.0, auto_options.max_lean)
                                      : 0.1 * random.Normal();
          const Eigen::Vector3d lean_axis = std::cos(phi) * east + std::sin(phi) * north;
          const Eigen::Matrix3d turn = Eigen::AngleAxisd(i == 0 ? 0.0 : lean, lean_axis) *
                                       Eigen::AngleAxisd(theta, up).toRotationMatrix();
          Eigen::VectorXd x = s.TurnRoot(pose, turn);
          if (i != 0) {
            Eigen::Vector3d move = 0.05 * random.Normal() * east + 0.05 * random.Normal() * north;
            if (random.Uniform() < 0.5) move -= random.Uniform(0.0, auto_options.max_drop) * up;
            for (int a = 0; a < 3; ++a)
              x[translation[a]] = Constrain(s.info[translation[a]], x[translation[a]] + move[a]);
            const bool uniform = random.Uniform() < 1.0 / 3.0;
            for (int d = 0; d < dofs; ++d) {
              if (!torso_joint(d)) continue;
              const DofInfo& dof = s.info[d];
              if (uniform && std::isfinite(dof.low) && std::isfinite(dof.high))
                x[d] = random.Uniform(dof.low, dof.high);
              else
                x[d] = Constrain(dof, x[d] + 0.2 * random.Normal());
            }
          }
          row = x.transpose();
        });
    s.torso_weight = 0.0;
    s.full_weight = 1.0;
    best.energy = s.EnergyOfState(first_frame, best.state, nullptr);
    report.evaluations += best.evaluations + 1;
    const double torso_energy = best.energy;
    // Limbs, in turn, limb_rounds times.
    for (int round = 0; round < auto_options.limb_rounds; ++round) {
      if (round > 0) {  // the torso again, around its estimate, with the limbs now placed
        const Eigen::VectorXd centre = best.state;
        const Impl::SearchResult torso = s.Search(
            first_frame, stream_frame(sector, 8 + round), 0, k, auto_options.refine_layers,
            torso_stddev, [&](int i, RandomStream& random, Eigen::Ref<Eigen::RowVectorXd> row) {
              row = centre.transpose();
              if (i == 0) return;
              s.MoveRow(row, [&](int d) {
                return torso_stddev[d] > 0 ? 2.0 * torso_stddev[d] * random.Normal() : 0.0;
              });
            });
        report.evaluations += torso.evaluations;
        if (torso.energy < best.energy) best = torso;
      }
      // Both legs, then both arms, from the whole-body library poses: a left/right swap of a
      // pair (legs crossed in a stride) is out of reach of one limb's search at a time.
      constexpr std::array<std::pair<TrackedPart, TrackedPart>, 2> kPairs = {
          std::pair{TrackedPart::kLeftLeg, TrackedPart::kRightLeg},
          std::pair{TrackedPart::kLeftArm, TrackedPart::kRightArm}};
      for (int pair = 0; pair < 2; ++pair) {
        const int a = static_cast<int>(kPairs[pair].first), b = static_cast<int>(kPairs[pair].second);
        if (poses.size() < 2 || !s.partition.found[a] || !s.partition.found[b]) continue;
        std::vector<Eigen::VectorXd> pair_library = {
            SwapLimbPair(s.model.skeleton(), s.layout, best.state, pair == 0 ? 0 : 1)};
        pair_library.insert(pair_library.end(), poses.begin(), poses.end());
        const Impl::SearchResult both =
            s.SearchParts(first_frame, stream_frame(sector, 1 + round), kPairAttempt + pair,
                          (1u << a) | (1u << b), best.state, k, auto_options.refine_layers,
                          &pair_library);
        report.evaluations += both.evaluations;
        if (both.energy < best.energy) best = both;
      }
      for (int part = 1; part < kNumTrackedParts; ++part) {
        if (!s.partition.found[part]) continue;
        const Impl::SearchResult limb =
            s.SearchLimb(first_frame, stream_frame(sector, 1 + round), part, best.state,
                         static_cast<int>(limb_library[part].size()) + k,
                         auto_options.refine_layers,
                         limb_library[part].empty() ? nullptr : &limb_library[part]);
        report.evaluations += limb.evaluations;
        if (limb.energy < best.energy) best = limb;
      }
    }
    const double limb_energy = best.energy;
    // Every DOF: annealing passes with a wider P_0, then the pattern search.
    const PoseRefinement refined = AnnealAndSearch(
        first_frame, PoseRefinement{best.state, best.energy, 0}, auto_options.anneal_passes,
        auto_options.anneal_scale, [&](int pass) { return stream_frame(sector, 32 + pass); });
    report.evaluations += refined.evaluations;
    best = Impl::SearchResult{refined.state, refined.energy, 0};
    spdlog::debug("first pose search, heading sector {}: energy {:.4f} after the torso, {:.4f} "
                  "after the limbs, {:.4f} at the end",
                  sector, torso_energy, limb_energy, best.energy);
    report.sector_energy[sector] = best.energy;
    if (best.energy < report.energy) {
      report.energy = best.energy;
      report.state = best.state;
      report.sector = sector;
    }
  }
  search_terms_off();
  Initialise(report.state);
  report.energy = s.EnergyOfState(first_frame, report.state, nullptr);
  ++report.evaluations;
  report.seconds = timer.ElapsedSeconds();
  return report;
}

}  // namespace markerless
