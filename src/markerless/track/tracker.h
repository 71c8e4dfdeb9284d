// The annealed particle filter (Deutscher & Reid) over a body's tracking state.
//
// State: the body's DofLayout (body_model.h): rotations [rad], translations [m]. Each frame runs
// M annealing layers of N particles:
//   layer 1   particles = the previous frame's resampled set moved by the temporal model
//             (zero velocity: unchanged; constant velocity: + the last estimate's velocity,
//             v = x_{t-1} - x_{t-2}, angles wrapped; root velocity, the default: + v of the root
//             translation only), then perturbed with P_0;
//   each layer m = 1..M: energies E_i (energy.h), lambda_m = SolveAnnealingExponent(E, alpha),
//             w_i = exp(-lambda_m E_i) normalised; for m < M systematic resampling
//             (annealing.h) and a Gaussian step with diagonal covariance P_m = alpha^m P_0
//             (stddev sqrt(alpha^m) sigma_0) for the next layer.
//   estimate  the weighted mean of layer M (see FrameEstimate::state); layer M is then resampled
//             systematically to form the set the next frame starts from.
// Perturbation: bounded DOFs are reflected into their limits (ReflectIntoLimits, never clamped);
// "circular" rotation DOFs (unbounded, or limits spanning the whole circle, like the root's
// [-pi, pi]) are wrapped to (-pi, pi] instead.
//
// Randomness: particle i of layer m in frame t draws only from RandomStream(seed, id(t, m, i))
// (a fresh stream per particle and layer: setting one up costs nothing, util/random.h),
// and each resampling offset from its own stream id(t, m, N) — so particles are independent of
// thread scheduling and the results are byte-identical for any thread count. Energies are
// computed in parallel (oneTBB, `threads` workers, one EnergyScratch per thread); sums over
// particles run serially in index order.
//
// Hierarchical (partitioned) annealing: the DOFs are split into stage 1 = root + spine/neck/head
// (joints outside the limbs) and stage 2 = limbs (descendants of the hips and clavicles/
// shoulders). The first ceil(M/2) layers perturb only stage 1 (stage-2 DOFs keep each particle's
// values), the remaining layers only stage 2, each stage starting at sigma_0 and shrinking by
// alpha per layer; so a frame costs the same N M energy evaluations as the flat schedule. The
// temporal velocity is applied to all DOFs in the first layer. Hierarchical is the default: on
// the paper experiment's CMU walks it beats the flat schedule at equal evaluations. By default
// the limb stage's layers go to one limb each (limb layers, below) and every estimate is refined
// (refinement, below): on CMU boxing 13_17 and dance 05_02 (3 seeds) and the fast walk 16_24
// (2 seeds; actor = MakeHuman base mesh, tracker = proxy741) they lowered the mean joint error
// from 86 to 61, 195 to 139 and 29 to 26 mm; on the kick 10_05 (2 seeds) it rose from 46 to
// 52 mm (README).
//
// Lost tracking: a frame is `lost` when its estimate's energy E > 2 median and E > median + 0.1,
// median = the running median of the last (up to) 15 energies of frames not flagged lost; at
// least 5 such frames are needed before anything is flagged. Lost frames do not enter the
// history, so the flag persists until the energy returns to its running level, or for at most 15
// frames in a row: then the history restarts and the new level becomes the running level.
//
// Root turns (AnnealingOptions::turn_root, an option). The root's orientation is three Euler
// channels (CMU ASF: XYZ), and a step per channel is not a step of the body: with the middle angle
// near +-90 degrees (gimbal lock; in CMU's Y-up ASF, a subject facing along +-X) the first and
// third channels turn about nearly the same axis, so no proposal turns the body about the missing
// one, while the channels' own values jump by tens of degrees for a small turn (the truth of CMU
// boxing 13_17 is within 10 degrees of the lock in 75 % of its frames, and moves rx or rz by more
// than 0.1 rad in a quarter of its 60 Hz frames). So the root's three rotation DOFs (when
// unbounded) step together as a rotation: R(q') = Exp(v) R(q), v the rotation vector whose
// component about axis a (x, y, z of the frame the Euler angles turn in) is the step drawn for the
// channel about a (stddev sigma_0 of that channel), and q' the Euler solution nearest q. The
// velocity, the adaptive stddev, the refinement's moves and the shifts of particles after a
// refinement or recovery use the same turn vectors (the velocity's is the turn from x_{t-2} to
// x_{t-1}; the first layer's step is the velocity plus the noise, summed as rotation vectors).
// Measured (actor = MakeHuman base mesh, tracker = proxy741, 4-camera ring at 640x480, centred,
// segmented masks, --init truth, the other defaults): CMU boxing 13_17, seeds 1-4, 83.8 mm mean
// with turns against 71.6 mm with Euler steps (worse on 3 of 4 seeds; 69.9 against 61.2 mm over
// seeds 1-3 with sigma_0 0.05 rad for the turns); golf 64_01, seeds 1-3, 104 against 111 mm. The
// mean energies of the turns' estimates were lower on every golf seed, but the joint errors come
// from lost arms either way. So Euler steps stay the default (`--root-turns` for turns).
//
// Adaptive proposals (AnnealingOptions::velocity_noise_gain = g > 0): the first layer of each
// stage perturbs DOF d with stddev max(sigma_0,d, g |v_d|), v = x_{t-1} - x_{t-2} of DOF d (angle
// differences wrapped), capped at a quarter of the DOF's limit range (0.5 rad / 0.1 m where
// unbounded), for every DOF whose motion the temporal model does not predict (all but the root
// translation by default); later layers shrink it by alpha as before. A limb that moved fast in the
// last frame gets proposals wide enough to follow it; one at rest keeps the narrow sigma_0.
//
// Limb layers (AnnealingOptions::limb_layers): with the hierarchical schedule the stage-2 layers
// perturb one limb each, in the order left arm, right arm, left leg, right leg, repeating; the
// k-th visit of a limb uses stddev limb_stddev_scale sqrt(alpha)^k times the adaptive first-layer
// stddev. Every particle keeps its other DOFs, so the weights of such a layer compare candidates
// of that limb alone (a 4-6 DOF search with N particles) instead of all limbs at once, where one
// limb's gain is masked by the other limbs' noise. Needs the four limbs in the body partition
// (part_diagnostics.h); otherwise the stage-2 layers move every limb as before (a warning).
//
// Refinement (RefineOptions, rounds R > 0): the weighted mean of the last layer averages the
// particles' noise away, yet it is not a minimum of E. Each round r = 0..R-1 with steps
// s_d = step_d 2^-r evaluates the 2D single-DOF moves x +- s_d e_d (in parallel; constrained as
// perturbations are), keeps for every DOF the better direction if it lowers E below E(x), and
// moves to the best of: all kept moves together (delta), half of them (delta / 2), the single best
// move. Deterministic (no draws); R (2D + 2) evaluations per frame. The particles the next frame
// starts from are shifted by the refinement's change, so the cloud keeps its spread around the
// refined estimate.
//
// Failure detection and recovery (RecoveryOptions, part_diagnostics.h): after the annealing the
// estimate is diagnosed part by part (always, unless diagnose is false: 6 renders per view, well
// under 1 % of a frame). With recovery enabled (the default) the heading is searched whenever a
// part is suspect, foreground is left unexplained or the frame is lost: the body turned by 180
// degrees (and +-90, +-45) about its spine axis through the root, each hypothesis refined by
// refine_layers flat layers over every DOF. With max_attempts > 0 (2 by default, arms only) each
// suspect limb (or, when foreground is left unexplained or the frame is lost, every limb, worst
// first), up to max_attempts per frame, gets a wide search too; the legs only as
// RecoveryOptions::legs says (by default never: only the arms are searched). Measured on issue 12's
// accuracy set (actor = MakeHuman base mesh, tracker = proxy741, 3 seeds, segmented masks, --init
// truth; README): arm searches took the dance 05_02 from 138.7 to 42.1 mm, the kick 10_05 from 53.2
// to 38.3, bending down 02_06 from 89.3 to 71.2, golf 64_01 from 111.1 to 99.9, the jumping jacks
// 13_29 from 33.6 to 28.5, left the three walks unchanged (no search was accepted), and made boxing
// 13_17 worse (61.2 to 77.4 mm: arms held in front of the torso, which a wrong lower-energy pose
// explains as well). Leg searches as well repaired bending down on some seeds but put a walker's
// right leg wrong (07_05, seeds 1-2: 35 and 51 mm against 28 and 24) by accepting lower-energy
// wrong legs. A search: K candidates = the estimate with that limb's DOFs redrawn (half uniformly
// within the limits, half N(estimate, spread^2) reflected into them), then refine_layers annealing
// layers of N particles over the limb's DOFs alone (survival rate alpha, stddev spread/2 shrinking
// by sqrt(alpha)). A search's best particle replaces the estimate when its energy is lower by more
// than min_gain. A recovered estimate replaces every particle (and the velocity history is shifted
// by the same change, so the root velocity is kept). A part whose search found nothing better is
// not searched again for retry_frames frames. Recovery draws come from their own stream ids (layers
// 2048 + 16 attempt + layer), so results stay identical for any thread count; each search costs (K
// + refine_layers N) evaluations, counted in FrameEstimate::evaluations (the heading searches took
// 2-5 % of the evaluations on CMU boxing and dance). On 07_05 with the heading turned by 180
// degrees at frame 60 the heading search brought 7 of 10 seeds back under 50 mm within 30 frames
// (none without it; 5 of 10 with the limb searches as well; README).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "markerless/body/body_model.h"
#include "markerless/body/dof_layout.h"
#include "markerless/track/energy.h"
#include "markerless/track/observation.h"
#include "markerless/track/part_diagnostics.h"

namespace markerless {

// kZeroVelocity: the paper's (x_t = x_{t-1} + noise); kConstantVelocity: every DOF moves on by
// its last velocity; kRootVelocity: only the root translation does (walking bodies move smoothly,
// while limb velocities of noisy estimates add noise), every other DOF has zero velocity.
// kRootPoseVelocity: the root translation and the root rotations (turns and spins) do.
enum class TemporalModel { kZeroVelocity, kConstantVelocity, kRootVelocity, kRootPoseVelocity };

// sigma_0 of each kind of state DOF, from which DefaultInitialStddev builds P_0.
struct InitialStddevOptions {
  double translation = 0.01;     // root translation [m]
  double root_rotation = 0.02;   // rotations of the root joint [rad]
  double joint_rotation = 0.05;  // rotations of every other joint [rad]
  bool Check(std::string* why = nullptr) const;  // all finite and >= 0
};

// The adaptive-proposal and recovery settings in one line (recorded with results so that runs
// made with other settings are told apart), e.g. "velocity_noise=1; recovery=on ...".
struct AnnealingOptions;
std::string RobustnessSettings(const AnnealingOptions& options);

// "zero" / "constant" / "root" / "root_pose", and back (InvalidInputError naming any other name).
const char* TemporalModelName(TemporalModel model);
TemporalModel TemporalModelFromName(const std::string& name);

// Which legs the recovery's limb searches consider (file comment, "Failure detection and
// recovery"): none (arms only), a leg only when it is itself suspect (not merely because
// foreground is left unexplained), or like the arms.
enum class LegSearch { kNever, kWhenSuspect, kAlways };
// "never" / "suspect" / "always", and back (InvalidInputError naming any other name).
const char* LegSearchName(LegSearch legs);
LegSearch LegSearchFromName(const std::string& name);

// Failure detection and recovery (file comment).
struct RecoveryOptions {
  bool diagnose = true;                 // diagnose every estimate (FrameEstimate::diagnostics)
  bool enabled = true;                  // search suspect parts (needs diagnose)
  PartDiagnosticsOptions diagnostics;   // when a part is suspect
  int candidates = 0;                   // K candidates per search (0: 2 N)
  int refine_layers = 3;                // annealing layers after the draw (>= 1)
  double spread = 0.6;                  // stddev of the Gaussian half of the draw [rad or m]
  double min_gain = 0.004;              // accept when E drops by more than this (>= 0)
  int max_attempts = 2;                 // limb searches per frame (0..4; 0: the heading only)
  LegSearch legs = LegSearch::kNever;   // which legs the limb searches may search
  bool heading = true;                  // also search the heading (torso suspect or lost)
  int retry_frames = 8;                 // frames before a part whose search failed is tried again
  bool Check(std::string* why = nullptr) const;
};

// Local refinement of each estimate after the annealing (file comment, "Refinement").
struct RefineOptions {
  int rounds = 3;                 // pattern-search rounds (0: off), <= 8
  double rotation_step = 0.04;    // first round's step of rotation DOFs [rad], > 0; translation
                                  // DOFs step a quarter of its value in metres (0.04 -> 1 cm)
  bool Check(std::string* why = nullptr) const;
};

struct AnnealingOptions {
  int particles = 200;             // N (>= 1)
  int layers = 10;                 // M (>= 1; >= 2 when hierarchical)
  double survival_rate = 0.5;      // alpha_m, all layers, in (0, 1]
  Eigen::VectorXd initial_stddev;  // sqrt of diag P_0 per state DOF [rad or m], finite, >= 0;
                                   // empty: DefaultInitialStddev(layout)
  TemporalModel temporal = TemporalModel::kRootVelocity;
  bool hierarchical = true;        // partitioned annealing (file comment), same total evaluations;
                                   // false: the flat schedule (every DOF in every layer)
  double velocity_noise_gain = 1.0;  // g of the adaptive first-layer stddev (>= 0; 0: sigma_0 only)
  // Root turns (file comment): the root's rotation steps as one rotation, R' = Exp(v) R, instead
  // of one step per Euler channel (false, the default and the paper's: near gimbal lock it loses
  // an axis, yet it tracked CMU boxing better; file comment).
  bool turn_root = false;
  // Hierarchical only (file comment, "Limb layers"): the stage-2 layers move one limb each, in
  // turn, starting at limb_stddev_scale x the adaptive sigma_0; torso_layers layers of stage 1
  // (0: ceil(M/2)).
  bool limb_layers = true;
  double limb_stddev_scale = 1.0;  // > 0, finite
  int torso_layers = 0;            // 0, or 1..M-1
  // Layers that move no root joint (the limb layers) re-render only the triangles their joints
  // can move and keep the parent particle's masks for the rest (track/incremental_energy.h):
  // the same energies bit for bit, so the same result, for less rendering. false: every layer
  // renders the whole body (for comparison).
  bool incremental = true;
  RefineOptions refine;              // local refinement of the estimate
  RecoveryOptions recovery;          // failure detection and recovery
  std::uint64_t seed = 1;          // every random draw derives from it
  int threads = 0;                 // worker threads (>= 0); 0: all cores; results identical for any
  bool Check(std::string* why = nullptr) const;
};

// The default sigma_0 per state DOF (InitialStddevOptions), sized for frame-to-frame motion of a
// 60 Hz walk once the root velocity is predicted (TemporalModel::kRootVelocity; the root moves up
// to 2.7 cm per frame at 1.6 m/s, hips and shoulders turn up to ~0.04 rad, knees ~0.08 rad):
//   translation (any)                              0.01 m
//   rotation of the root joint                     0.02 rad (1.1 deg)
//   rotation of any other joint                    0.05 rad (2.9 deg)
// each capped at a quarter of the DOF's limit range. On the synthetic CMU walks of the paper
// experiment (makehuman:proxy741, 4 views at 160 px, N 200, M 10, hierarchical, 5 seeds) these
// with the root velocity gave 29.5 / 27.7 / 27.4 mm on 07_05 / 16_24 / 16_25, no frame over
// 75 mm; with zero velocity they lag behind the fast walk 16_24 (44 mm, frames over 100 mm), and
// zero velocity needs 0.02 m / 0.04 rad to follow it (31 mm; 0.03 m lost one seed).
Eigen::VectorXd DefaultInitialStddev(const DofLayout& layout, const InitialStddevOptions& sigma = {});

struct LayerStats {
  double lambda = 0;       // annealing exponent of the layer
  double ess = 0;          // effective sample size of its weights (= survival_rate N when solvable)
  double min_energy = 0;   // over its particles
  double mean_energy = 0;  // unweighted mean over its particles
};

struct FrameEstimate {
  int frame = 0;
  // Weighted mean of the last layer: translations and bounded single angles arithmetically;
  // circular single angles by CircularMean; joints whose three rotation channels are all in the
  // state by QuaternionMean, converted back to the joint's Euler order (of the two Euler
  // solutions, the one inside the limits and nearest the best particle).
  Eigen::VectorXd state;
  Eigen::VectorXd best_state;   // lowest-energy particle of the last layer
  double energy = 0;            // E(state)
  double best_energy = 0;
  EnergyTerms terms;            // of state
  std::vector<LayerStats> layers;
  int evaluations = 0;          // likelihood evaluations spent on this frame (N M + 1, plus
                                // refine_evaluations and recovery_evaluations)
  int refine_evaluations = 0;   // of `evaluations`, those spent by the refinement
  int incremental_evaluations = 0;  // of `evaluations`, those that re-rendered only a limb
                                    // (AnnealingOptions::incremental)
  double seconds = 0;           // wall time of the frame
  // Wall-time split of the frame [s] (sums to about `seconds`).
  double sample_seconds = 0;     // temporal model + perturbation (parallel)
  double energy_seconds = 0;     // particle energies (parallel)
  double weight_seconds = 0;     // lambda solve, weights, statistics, resampling (serial)
  double estimate_seconds = 0;   // weighted mean + its energy (serial), and the refinement
  bool lost = false;            // energy jumped far above its running level (file comment)
  // Per-part diagnosis of the (final) estimate; empty (NaN) when RecoveryOptions::diagnose is off.
  PartDiagnostics diagnostics;
  // What recovery re-found this frame: body part names and/or "heading", joined by '+'; "".
  std::string recovered;
  int recovery_evaluations = 0;  // of `evaluations`, those spent by recovery searches
};

// Automatic first pose from the silhouettes alone (AnnealedParticleFilter::InitialiseAuto): any
// pose, any heading, nothing from a ground truth. The person's position comes from the
// silhouette centroids (as InitialiseStanding). A pose library (start_poses.h: standing, strides,
// arms out / up / in a guard, reaching, crouching, kicking, a wide stance, written as limb
// directions in the body frame and fitted to the skeleton) and, per limb, ~650 configurations
// covering its reach (26 upper x ~25 lower segment directions) are built once. Then, for each of
// `headings` heading sectors (360/H degrees wide), a coarse-to-fine search:
//   torso     K candidates: a library pose turned to a heading uniform in the sector; half of
//             them upright (tilt N(0, 0.1 rad)), half leaning by U(0, max_lean) about a random
//             horizontal axis (a bend, a crouch); pelvis lowered by U(0, max_drop) for half;
//             horizontal position N(0, 5 cm); the other torso joints (spine, neck) uniform within
//             their limits for a third, N(pose, 0.2 rad) otherwise. Then refine_layers annealing
//             layers over the torso DOFs. Scored by torso_full_weight E + torso_weight T, T = the
//             share of the torso's own pixels on background (mean over views): with the limbs
//             still wrong, E alone hardly tells the torso's heading;
//   limbs     limb_rounds rounds: (from the second on) the torso again, N(estimate, 0.3 rad /
//             8 cm); both legs, then both arms, together: the pair swapped left for right
//             (start_poses.h SwapLimbPair) and the library poses, K candidates in all; then each
//             limb in turn: its configurations and the library poses exactly, then K draws
//             around them (+ N(0, 0.1 rad)) and around the estimate (spread); each search ends
//             with refine_layers layers over its DOFs and is kept when the score drops;
//   anneal    anneal_passes annealing passes of the tracker's schedule over every DOF with
//             anneal_scale x P_0, then the refinement's pattern search.
// Every score of the search is E plus unexplained_weight x EnergyTerms::unexplained (a limb folded
// or hidden behind the body explains nothing) plus two weak priors: twist_weight x the squared
// twists about the bone of the hips and spine joints (the silhouettes barely tell a pelvis
// turned by 40 degrees with the thighs and spine twisted back from an untwisted one), and
// fold_weight x max(0, |knee| - 2.2 rad)^2 per knee (a shin folded onto the thigh hides it).
// The sector with the lowest score wins; opposite sectors explain the silhouettes almost equally
// (mirrored outlines), what tells them apart is what bends one way only (knees, elbows, feet), so
// every sector is searched to the end. Deterministic for any thread count (streams of internal
// frames below -1000). About 210,000 evaluations at the defaults (N 200): ~10 s on 2 cores
// at the default tracking resolution.
struct AutoStartOptions {
  int headings = 8;            // heading sectors (1..72)
  int candidates = 0;          // K per search (0: 2 N)
  int refine_layers = 4;       // annealing layers after each draw (>= 1, <= 12)
  int limb_rounds = 2;         // rounds of the four limb searches (>= 0, <= 8)
  int anneal_passes = 2;       // full-state annealing passes (>= 0, <= 8)
  double anneal_scale = 3.0;   // P_0 factor of those passes (> 0)
  double max_lean = 1.6;       // largest torso lean drawn [rad], in [0, pi]
  double max_drop = 0.5;       // largest pelvis drop below standing height drawn [m], >= 0
  // Twist prior of the search (not of tracking): w sum (twist_d - rest_d)^2 [energy per rad^2]
  // added to E over the twists about the bone of the hips and the spine joints.
  double twist_weight = 0.02;
  // Knee-fold prior of the search: fold_weight max(0, |knee - rest| - 2.2 rad)^2 per knee hinge
  // (a shin folded onto the thigh hides it, which the silhouettes can prefer to a shin in a
  // slightly wrong place: without it, 4 of the 9 CMU walk start frames folded a knee).
  double fold_weight = 0.5;
  // The torso stage's score: torso_full_weight E + torso_weight T, T = the share of the torso's
  // pixels on background, mean over views (limbs not yet placed do not mask the torso's fit).
  double torso_weight = 1.0;
  double torso_full_weight = 0.2;
  // Weight of the unexplained foreground share (EnergyTerms::unexplained) added to E during the
  // search (a limb folded or hidden behind the body leaves its foreground unexplained).
  double unexplained_weight = 0.5;
  bool Check(std::string* why = nullptr) const;
};

// What RefinePose found.
struct PoseRefinement {
  Eigen::VectorXd state;
  double energy = 0;      // E(state)
  int evaluations = 0;
};

// What InitialiseAuto found.
struct AutoStartReport {
  Eigen::VectorXd state;
  double energy = 0;                  // E(state)
  int sector = 0;                     // winning heading sector
  std::vector<double> sector_energy;  // best search score per sector (E + the search's terms)
  int evaluations = 0;
  double seconds = 0;
};

class AnnealedParticleFilter {
 public:
  // body.layout is the state; keeps a copy of what it needs from `body`. InvalidInputError for bad
  // options, a stddev of the wrong size or an empty layout.
  AnnealedParticleFilter(const BodyModel& body, const AnnealingOptions& options,
                         const EnergyOptions& energy = {});
  ~AnnealedParticleFilter();
  AnnealedParticleFilter(const AnnealedParticleFilter&) = delete;
  AnnealedParticleFilter& operator=(const AnnealedParticleFilter&) = delete;

  const DofLayout& layout() const;
  const AnnealingOptions& options() const;  // with initial_stddev filled in
  const SilhouetteEnergy& energy() const;
  // For each state DOF: 1 when hierarchical annealing puts it in stage 1 (root/torso), 2 (limbs).
  const std::vector<int>& dof_stage() const;

  // All particles at `state`; velocity and the lost-tracking history are reset. Circular rotation
  // DOFs are wrapped first; then InvalidInputError naming the DOF and value when the state has
  // the wrong size, is NaN or lies outside the limits.
  void Initialise(const Eigen::VectorXd& state);
  // Default standing pose (the layout's base-frame values, the mean of the limits where that is
  // outside them) placed by the silhouettes and Initialise'd:
  //   position  p = argmin sum_v |(I - d_v d_v^T)(p - c_v)|^2 over usable views (c_v camera centre,
  //             d_v the unit ray through the view's mask centroid), moved along world_up so the
  //             body's lowest vertex touches the floor world_up . x = 0, the root over p;
  //   heading   24 rotations about world_up through the root (15 deg apart) scored by energy;
  //   refined   by one annealing pass (M layers) on this frame from the best heading.
  // Returns the state. InvalidInputError for fewer than 2 usable views, parallel rays, a layout
  // without the 3 root translations, or a zero world_up.
  Eigen::VectorXd InitialiseStanding(const FrameObservations& first_frame,
                                     const Eigen::Vector3d& world_up);
  // Automatic first pose (AutoStartOptions): searched from the silhouettes of first_frame and
  // Initialise'd. InvalidInputError as InitialiseStanding (fewer than 2 usable views, parallel
  // rays, a zero world_up) and for bad options.
  AutoStartReport InitialiseAuto(const FrameObservations& first_frame,
                                 const Eigen::Vector3d& world_up,
                                 const AutoStartOptions& options = {});
  // Local refinement of a pose on one frame, e.g. of the same person's pose for a body of other
  // proportions (track/body_fit.h): `anneal_passes` annealing passes (M layers each) from
  // `state` with first-layer stddev anneal_scale P_0, keeping the lowest-energy state seen, then
  // the pattern search (AnnealingOptions::refine). Random draws come from stream frame
  // `stream_frame` (use values no tracked frame has, e.g. negative ones below -100000), so the
  // same call gives the same result. Leaves the filter Initialise'd at the result.
  PoseRefinement RefinePose(const FrameObservations& observations, const Eigen::VectorXd& state,
                            int anneal_passes, double anneal_scale, int stream_frame);
  // One frame: temporal model, M annealing layers, estimate. Deterministic for any thread count
  // (given the same sequence of calls). Unusable views are skipped with a logged warning;
  // InvalidInputError when none is usable or before Initialise.
  FrameEstimate Track(const FrameObservations& observations, int frame_index);
  // E of a state (allocates its own scratch; not for hot loops).
  double Evaluate(const FrameObservations& observations, const Eigen::VectorXd& state,
                  EnergyTerms* terms = nullptr) const;

  // The current particle set (N x D, after the last resampling), for diagnostics and tests.
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& particles() const;

 private:
  // From `start` (state, energy): `passes` annealing passes (P_0 x scale, stream frame
  // stream_of_pass(pass)) keeping the lowest energy seen, then the pattern search.
  // RefinePose and InitialiseAuto share it. Leaves the particles at the last pass.
  PoseRefinement AnnealAndSearch(const FrameObservations& observations, PoseRefinement start,
                                 int passes, double scale,
                                 const std::function<int(int)>& stream_of_pass);

  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace markerless
