// Fitting the person's proportions to the silhouettes (`markerless fit-body`, `track --body auto`).
//
// Unknowns: the template body's proportions p (body/body_proportions.h: an overall scale and the
// eight segment factors, left and right shared) and a girth factor g (cross-sections), plus the
// pose x_k of each fit frame k = 1..K. Arms and legs are searched as a length and a split
// (upper_arm = arm * arm_split, forearm = arm / arm_split; thigh and shin alike): a limb held
// nearly straight, as in walking, shows its length but hardly where its middle joint sits. The
// ten factors f_i are overall, torso, neck_head, shoulder_width, hip_width, arm, arm_split, leg,
// leg_split and girth. The fit minimises the mean silhouette energy over the fit frames plus a
// prior that keeps the proportions near the template's where the silhouettes do not tell:
//
//   F(f) = (1/K) sum_k min_{x near x_k} E_k(x; body(f))  +  w sum_i (ln f_i / sigma_i)^2,
//
// sigma = 6 % torso, 8 % neck_head, 7 % shoulder width, 8 % hip width, 5 % arm and leg length,
// 4 % arm and leg split, 15 % girth, none for the overall scale (roughly the spread of adult
// proportions at a given stature; the widths and the girth also absorb skin differences),
// w = prior_weight.
// where body(f) = ScaleBody(template, the proportions of f, girth) and the inner minimum is the tracker's pattern
// search started from the current pose x_k (AnnealedParticleFilter::RefinePose), so that a longer
// thigh may lift the pelvis instead of pushing the feet through the floor.
//
//   1. The first pose: InitialiseAuto on the first fit frame with the template body.
//   2. Every factor on that frame alone (step sizes as in 4), then the first pose searched again
//      with those proportions (a search with the template's misplaces limbs that are too short
//      or too long), kept when F is lower, and the factors searched once more if so.
//   3. The other fit frames' poses: the filter tracks from the first fit frame to the last with the
//      body so far (fit frames = `frames` frames spread over `span_frames` frames; a later one
//      seen by fewer than 2 cameras is left out with a warning).
//   Each pose is carried to a new body keeping its joint angles, the root moved so that the lower
//   ankle stays put (a longer leg lifts the pelvis), before the pattern search.
//   4. A coordinate pattern search over all ten factors on every fit frame: for each step size in
//      `steps` (relative: a factor f becomes f exp(+-step)), sweep the directions -- each factor
//      alone, the legs against the torso at constant stature, the shoulder width against the arms
//      at constant span (one factor at a time cannot slide along those valleys) --, keep a change when
//      F drops by more than min_gain, repeat up to `sweeps` times while something changed; then
//      re-anneal every pose (pose_passes passes) for the body found before the next step size.
// Factors stay within [min_factor, max_factor] (overall: [min_overall, max_overall]) of the
// template. Deterministic for a seed (AnnealingOptions::seed) and any thread count.
#pragma once

#include <Eigen/Core>

#include <functional>
#include <string>
#include <vector>

#include "markerless/body/body_model.h"
#include "markerless/body/body_proportions.h"
#include "markerless/track/energy.h"
#include "markerless/track/observation.h"
#include "markerless/track/tracker.h"

namespace markerless {

struct BodyFitOptions {
  int frames = 5;                  // K fit frames (1..32)
  int span_frames = 60;            // spread over this many frames after the first (>= 0)
  std::vector<double> steps = {0.08, 0.04, 0.02};  // relative factor steps, each in (0, 0.5)
  int sweeps = 3;                  // sweeps per step size (1..8)
  double min_gain = 1e-4;          // accept a change when F drops by more than this (>= 0)
  double min_factor = 0.75, max_factor = 1.35;    // segment and girth factors
  double min_overall = 0.7, max_overall = 1.4;    // overall scale
  int pose_passes = 1;             // annealing passes re-fitting each pose after a step size
  double prior_weight = 0.001;     // w of the proportions prior (>= 0)
  AutoStartOptions start;          // the first pose search

  // False (with the reason in *why) for values outside the ranges above.
  bool Check(std::string* why = nullptr) const;
};

struct BodyFitReport {
  BodyProportions proportions;     // relative to the template
  double girth = 1.0;
  BodyModel body;                  // ScaleBody(template, proportions, girth)
  std::vector<int> frames;         // the fit frames
  std::vector<Eigen::VectorXd> poses;  // their poses for `body`
  double template_energy = 0;      // F at the template's proportions, with step 3's poses
  double energy = 0;               // F at the end
  AutoStartReport start;           // step 1
  int bodies_tried = 0;            // F evaluations (bodies built)
  int evaluations = 0;             // energy evaluations, all steps
  double seconds = 0;
};

// Observations of a capture frame into *observations (e.g. its masks at the tracking resolution).
using FrameObserver = std::function<void(int frame, FrameObservations* observations)>;

// Fits `template_body` (its skeleton must name the evaluation joints, body/joint_map.h) to frames
// first_frame .. last_frame as seen by `observe` (see the file comment). `annealing` sets the
// filter used for the poses (particles, layers, seed, threads; initial_stddev filled in by the
// caller or defaulted). InvalidInputError for bad options, a range of fewer than 1 frame, a first
// frame seen by fewer than 2 cameras (naming the frame and the empty ones), and as
// InitialiseAuto (parallel rays, a zero world_up).
BodyFitReport FitBody(const BodyModel& template_body, const FrameObserver& observe, int first_frame,
                      int last_frame, const Eigen::Vector3d& world_up,
                      const AnnealingOptions& annealing, const EnergyOptions& energy = {},
                      const BodyFitOptions& options = {});

}  // namespace markerless
