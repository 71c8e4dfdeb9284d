#include "markerless/track/tracker.h"

#include <Eigen/Eigenvalues>
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <utility>

#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skinning.h"
#include "markerless/geometry/rotation.h"
#include "markerless/track/annealing.h"
#include "markerless/util/error.h"
#include "markerless/util/random.h"
#include "markerless/util/timer.h"

namespace markerless {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxParticles = (1 << 20) - 2;  // particle slots of a stream id (slot N: resampling)
constexpr int kMaxLayers = 2046;               // layer slots (slot M: the final resampling)
constexpr int kHistory = 15;                   // frames in the lost-tracking running median
constexpr int kMinHistory = 5;
constexpr int kHeadings = 24;                  // InitialiseStanding heading grid
constexpr int kStandingRefinePasses = 1;

using ParticleMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Stream id of draw slot `slot` (a particle, or N for resampling) of layer `layer` in `frame`:
// frame in the high 32 bits (two's complement for negative internal passes), layer in bits
// 20..31, slot in bits 0..19. Unique for the ranges Check allows.
std::uint64_t StreamId(int frame, int layer, int slot) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(frame)) << 32) |
         (static_cast<std::uint64_t>(layer) << 20) | static_cast<std::uint64_t>(slot);
}

enum class DofKind { kLinear, kCircular };  // kLinear: translation or bounded angle

struct DofInfo {
  DofKind kind = DofKind::kLinear;
  double low = -kInf, high = kInf;
  bool rotation = false;
  int group = -1;  // index into rotation groups, -1 for a single DOF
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
};

bool IsCircularRotation(const StateDof& dof, bool rotation) {
  return rotation && (dof.limits.upper - dof.limits.lower >= 2.0 * kPi - 1e-9);
}

double Constrain(const DofInfo& info, double value) {
  return info.kind == DofKind::kCircular ? WrapAngle(value)
                                         : ReflectIntoLimits(value, info.low, info.high);
}

}  // namespace

const char* TemporalModelName(TemporalModel model) {
  switch (model) {
    case TemporalModel::kZeroVelocity:
      return "zero";
    case TemporalModel::kConstantVelocity:
      return "constant";
    case TemporalModel::kRootVelocity:
      return "root";
  }
  return "unknown";
}

TemporalModel TemporalModelFromName(const std::string& name) {
  for (const TemporalModel model : {TemporalModel::kZeroVelocity, TemporalModel::kConstantVelocity,
                                    TemporalModel::kRootVelocity}) {
    if (name == TemporalModelName(model)) return model;
  }
  MARKERLESS_THROW(InvalidInputError, "unknown temporal model '{}' (zero, constant or root)", name);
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
  Impl(const BodyModel& body, const AnnealingOptions& annealing, const EnergyOptions& energy_options)
      : layout(body.layout),
        options(annealing),
        model(body),
        energy(model, energy_options),
        arena(annealing.threads == 0 ? tbb::task_arena::automatic : annealing.threads),
        scratch([this] {
          ThreadScratch s{EnergyScratch(model), Eigen::VectorXd(model.skeleton().NumChannels())};
          return s;
        }),
        serial_scratch(model) {}

  // Perturbs particle i of a layer from parent row `parent` (in `source`); see Track.
  void SampleParticle(const ParticleMatrix& source, int parent, int i, int frame, int layer,
                      double scale, int stage, const Eigen::VectorXd* velocity) {
    RandomStream random(options.seed, StreamId(frame, layer, i));
    const int dofs = layout.Size();
    for (int d = 0; d < dofs; ++d) {
      double value = source(parent, d);
      if (velocity) value += (*velocity)[d];
      if (stage == 0 || dof_stage[d] == stage)
        value += scale * options.initial_stddev[d] * random.Normal();
      current(i, d) = Constrain(info[d], value);
    }
  }

  // The annealing of one frame (M layers); fills `estimate` and leaves the resampled last layer
  // in `particles`. `frame` keys the random streams.
  void Anneal(const FrameObservations& obs, int frame, const Eigen::VectorXd* velocity,
              FrameEstimate* estimate);
  void ComputeEstimate(const FrameObservations& obs, FrameEstimate* estimate);
  double EnergyOfState(const FrameObservations& obs, const Eigen::VectorXd& state,
                       EnergyTerms* terms) {
    layout.FrameFromState(state, &serial_frame);
    return energy.Evaluate(obs, serial_frame, &serial_scratch, terms);
  }

  DofLayout layout;
  AnnealingOptions options;
  SkinningModel model;
  SilhouetteEnergy energy;
  tbb::task_arena arena;
  tbb::enumerable_thread_specific<ThreadScratch> scratch;
  EnergyScratch serial_scratch;
  Eigen::VectorXd serial_frame;

  std::vector<DofInfo> info;
  std::vector<RotationGroup> groups;
  std::vector<int> dof_stage;  // 1 or 2 per DOF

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
  const int stage1_layers = options.hierarchical ? (m_total + 1) / 2 : m_total;
  estimate->layers.assign(m_total, LayerStats{});
  Timer timer;
  for (int m = 0; m < m_total; ++m) {
    // Schedule: flat -> every DOF, sigma_0 alpha^(m/2); hierarchical -> stage 1 for the first
    // ceil(M/2) layers, then stage 2, each restarting at sigma_0.
    const int stage = options.hierarchical ? (m < stage1_layers ? 1 : 2) : 0;
    const int step = (options.hierarchical && m >= stage1_layers) ? m - stage1_layers : m;
    const double scale = std::pow(alpha, 0.5 * step);

    timer.Restart();
    if (m == 0) {
      arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, n, 4), [&](const tbb::blocked_range<int>& r) {
          for (int i = r.begin(); i < r.end(); ++i)
            SampleParticle(particles, i, i, frame, m, scale, stage, velocity);
        });
      });
    } else {
      current.swap(parent);
      arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, n, 4), [&](const tbb::blocked_range<int>& r) {
          for (int i = r.begin(); i < r.end(); ++i)
            SampleParticle(parent, indices[i], i, frame, m, scale, stage, nullptr);
        });
      });
    }
    estimate->sample_seconds += timer.ElapsedSeconds();

    timer.Restart();
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<int>(0, n, 2), [&](const tbb::blocked_range<int>& r) {
        ThreadScratch& local = scratch.local();
        for (int i = r.begin(); i < r.end(); ++i) {
          layout.FrameFromState(current.row(i).transpose(), &local.frame);
          energies[i] = energy.Evaluate(obs, local.frame, &local.energy);
        }
      });
    });
    estimate->energy_seconds += timer.ElapsedSeconds();

    timer.Restart();
    LayerStats& stats = estimate->layers[m];
    stats.lambda = SolveAnnealingExponent(energies, alpha);
    AnnealingWeights(energies, stats.lambda, weights);
    stats.ess = EffectiveSampleSize(weights);
    stats.min_energy = kInf;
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
    const std::array<Eigen::Vector3d, 2> solutions = {
        a, Eigen::Vector3d(a[0] + kPi, kPi - a[1], a[2] + kPi)};
    double best_cost = kInf;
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
  if (s.options.temporal != TemporalModel::kZeroVelocity && s.estimates.size() == 2) {
    velocity = s.estimates[1] - s.estimates[0];
    for (int d = 0; d < s.layout.Size(); ++d) {
      if (s.info[d].kind == DofKind::kCircular) (*velocity)[d] = WrapAngle((*velocity)[d]);
      const bool root_translation = s.layout.dofs[d].joint == 0 && !s.info[d].rotation;
      if (s.options.temporal == TemporalModel::kRootVelocity && !root_translation)
        (*velocity)[d] = 0.0;
    }
  }

  FrameEstimate estimate;
  estimate.frame = frame_index;
  s.Anneal(observations, frame_index, velocity ? &*velocity : nullptr, &estimate);

  if (s.estimates.size() == 2) s.estimates.erase(s.estimates.begin());
  s.estimates.push_back(estimate.state);

  // Lost tracking: E > 2 median and E > median + 0.1 over the recent non-lost frames.
  if (static_cast<int>(s.history.size()) >= kMinHistory) {
    std::vector<double> sorted = s.history;
    std::sort(sorted.begin(), sorted.end());
    const std::size_t h = sorted.size();
    const double median = h % 2 ? sorted[h / 2] : 0.5 * (sorted[h / 2 - 1] + sorted[h / 2]);
    estimate.lost = estimate.energy > 2.0 * median && estimate.energy > median + 0.1;
  }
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

double AnnealedParticleFilter::Evaluate(const FrameObservations& observations,
                                        const Eigen::VectorXd& state, EnergyTerms* terms) const {
  const Impl& s = *impl_;
  MARKERLESS_CHECK(state.size() == s.layout.Size(), "state has {} values, the layout {}",
                   state.size(), s.layout.Size());
  EnergyScratch scratch(s.model);
  return s.energy.Evaluate(observations, s.layout.FrameFromState(state), &scratch, terms);
}

Eigen::VectorXd AnnealedParticleFilter::InitialiseStanding(const FrameObservations& first_frame,
                                                           const Eigen::Vector3d& world_up) {
  Impl& s = *impl_;
  MARKERLESS_CHECK(world_up.allFinite() && world_up.norm() > 1e-12, "world_up ({}, {}, {}) is not a direction",
                   world_up.x(), world_up.y(), world_up.z());
  const Eigen::Vector3d up = world_up.normalized();
  const Skeleton& skeleton = s.model.skeleton();
  const int dofs = s.layout.Size();

  // Standing pose: base-frame values, the mean of the limits (or the bound) where outside.
  Eigen::VectorXd state = s.layout.SelectState(s.layout.base_frame);
  for (int d = 0; d < dofs; ++d) {
    const double low = s.info[d].low, high = s.info[d].high;
    if (state[d] >= low && state[d] <= high) continue;
    state[d] = std::isfinite(low) && std::isfinite(high) ? 0.5 * (low + high)
               : std::isfinite(low)                      ? low
                                                         : high;
  }

  // Root translation and rotation DOFs (root translations are in the world frame).
  std::array<int, 3> translation{-1, -1, -1};
  for (int d = 0; d < dofs; ++d) {
    const StateDof& dof = s.layout.dofs[d];
    if (dof.joint != 0) continue;
    for (int a = 0; a < 3; ++a)
      if (skeleton.FindChannel(0, static_cast<DofType>(a)) == dof.frame_index) translation[a] = d;
  }
  MARKERLESS_CHECK(translation[0] >= 0 && translation[1] >= 0 && translation[2] >= 0,
                   "InitialiseStanding needs the root's three translations in the tracking state");
  const RotationGroup* root_rotation = nullptr;
  for (const RotationGroup& group : s.groups)
    if (group.joint == 0) root_rotation = &group;
  MARKERLESS_CHECK(root_rotation != nullptr,
                   "InitialiseStanding needs the root's three rotations in the tracking state");

  // Position: least-squares point nearest the rays through the silhouette centroids.
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  int rays = 0;
  for (const ViewObservation& view : first_frame.views) {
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
  MARKERLESS_CHECK(rays >= 2, "InitialiseStanding needs >= 2 usable views, got {}", rays);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(a);
  MARKERLESS_CHECK(solver.eigenvalues()[0] > 1e-6 * solver.eigenvalues()[2],
                   "InitialiseStanding: the silhouette rays are (nearly) parallel");
  const Eigen::Vector3d centre_point = a.ldlt().solve(b);

  // Move the root over the point, lowest skin vertex onto the floor up . x = 0.
  Eigen::VectorXd frame = s.layout.FrameFromState(state);
  PoseSkin(s.model, frame, &s.serial_scratch.skin);
  double lowest = kInf;
  for (const Eigen::Vector3f& v : s.serial_scratch.skin.vertices)
    lowest = std::min(lowest, up.dot(v.cast<double>()));
  const Eigen::Vector3d root = s.serial_scratch.skin.world_from_joint[0].translation();
  const Eigen::Vector3d horizontal_shift =
      (centre_point - up.dot(centre_point) * up) - (root - up.dot(root) * up);
  const Eigen::Vector3d shift = horizontal_shift - lowest * up;
  for (int k = 0; k < 3; ++k) state[translation[k]] += shift[k];

  // Heading: world_from_root' = H(theta) world_from_root about the root's origin, i.e.
  // R(q') = rest^T H(theta) rest R(q).
  const Eigen::Matrix3d rest = skeleton.joint(0).parent_from_joint_rest;
  const Eigen::Vector3d q0(state[root_rotation->dof[0]], state[root_rotation->dof[1]],
                           state[root_rotation->dof[2]]);
  const Eigen::Matrix3d r0 = RotationFromEuler(q0, root_rotation->order);
  double best_energy = kInf;
  Eigen::VectorXd best = state;
  for (int h = 0; h < kHeadings; ++h) {
    const double theta = 2.0 * kPi * h / kHeadings;
    const Eigen::Matrix3d heading = Eigen::AngleAxisd(theta, up).toRotationMatrix();
    const Eigen::Vector3d q = EulerFromRotation(rest.transpose() * heading * rest * r0,
                                                root_rotation->order);
    Eigen::VectorXd candidate = state;
    for (int k = 0; k < 3; ++k)
      candidate[root_rotation->dof[k]] = Constrain(s.info[root_rotation->dof[k]], q[k]);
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

}  // namespace markerless
