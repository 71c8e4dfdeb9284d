#include "markerless/track/tracker.h"

#include <array>
#include <cmath>
#include <algorithm>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "markerless/body/body_builders.h"
#include "markerless/body/builtin_motion.h"
#include "markerless/body/humanoid.h"
#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/skinning.h"
#include "markerless/body/tracking_layout.h"
#include "markerless/camera/rig.h"
#include "markerless/geometry/rotation.h"
#include "markerless/render/silhouette.h"
#include "markerless/util/error.h"

namespace markerless {
namespace {

constexpr double kPi = std::numbers::pi;

// A synthetic capture: the cylinder body on the sample humanoid, a 4-camera ring at 160x120,
// observations rendered at the true poses (the tracker's body is the actor's).
struct Scene {
  Scene() : body(MakeBody()), model(body), eval(MakeEvalJointSet(body.skeleton)) {
    rig = MakePresetRig("ring:4", 160, 120);
    renderer = SilhouetteRenderer(SilhouetteRenderOptions{});
  }
  static BodyModel MakeBody() {
    BodyModel body = MakeCylinderBody(MakeSampleHumanoid());
    body.layout = MakeTrackingLayout(body.skeleton);
    return body;
  }
  // Observations of the body posed at a full skeleton frame.
  FrameObservations Observe(const Eigen::VectorXd& frame) {
    FrameObservations obs;
    obs.views.resize(rig.NumCameras());
    PoseSkin(model, frame, &skin);
    for (int c = 0; c < rig.NumCameras(); ++c) {
      renderer.Render(rig.cameras[c], skin.vertices, model.triangles(), &mask);
      PrepareViewObservation(rig.cameras[c], mask, ObservationOptions{}, &obs.views[c]);
    }
    return obs;
  }
  std::array<Eigen::Vector3d, kNumEvalJoints> Joints(const Eigen::VectorXd& frame) const {
    JointTransforms transforms;
    ComputeJointTransforms(body.skeleton, frame, &transforms);
    return EvalJointPositions(eval, transforms);
  }
  // Mean 15-joint error [m] of a state against a true full frame.
  double Error(const Eigen::VectorXd& state, const Eigen::VectorXd& true_frame) const {
    return MeanEvalJointError(Joints(body.layout.FrameFromState(state)), Joints(true_frame));
  }
  Eigen::VectorXd TrueState(const Eigen::VectorXd& frame) const {
    return FitStateToFrame(body.skeleton, body.layout, eval, frame);
  }

  BodyModel body;
  SkinningModel model;
  EvalJointSet eval;
  Rig rig;
  SilhouetteRenderer renderer;
  SkinningScratch skin;
  BitMask mask;
};

Scene& SharedScene() {
  static Scene* scene = new Scene();
  return *scene;
}

Motion Walk(double duration_s, double path_radius_m = 0.0) {
  WalkMotionOptions options;
  options.duration_s = duration_s;
  options.frame_rate_hz = 60.0;
  options.path_radius_m = path_radius_m;
  return MakeWalkMotion(SharedScene().body.skeleton, options);
}

struct SequenceResult {
  std::vector<FrameEstimate> estimates;
  std::vector<double> errors;  // [m] per frame
  double mean_error = 0, max_error = 0;
};

SequenceResult TrackSequence(const Motion& motion, const AnnealingOptions& options, int frames) {
  Scene& scene = SharedScene();
  AnnealedParticleFilter filter(scene.body, options);
  filter.Initialise(scene.TrueState(motion.Frame(0)));
  SequenceResult result;
  for (int f = 1; f <= frames; ++f) {
    const FrameObservations obs = scene.Observe(motion.Frame(f));
    result.estimates.push_back(filter.Track(obs, f));
    const double error = scene.Error(result.estimates.back().state, motion.Frame(f));
    result.errors.push_back(error);
    result.mean_error += error / frames;
    result.max_error = std::max(result.max_error, error);
  }
  return result;
}

AnnealingOptions SmallOptions() {
  AnnealingOptions options;
  options.particles = 100;
  options.layers = 6;
  options.threads = 2;
  options.seed = 7;
  options.hierarchical = true;  // tracks far better than flat at this small N (see the benchmark)
  return options;
}

TEST(AnnealedParticleFilter, TracksAWalkFromTheTruth) {
  const Motion motion = Walk(0.5);
  const SequenceResult result = TrackSequence(motion, SmallOptions(), 20);
  std::printf("hierarchical, root velocity: mean %.1f mm, max %.1f mm\n", 1e3 * result.mean_error,
              1e3 * result.max_error);
  EXPECT_LT(result.mean_error, 0.040);
  EXPECT_LT(result.max_error, 0.080);
  for (const FrameEstimate& e : result.estimates) {
    EXPECT_FALSE(e.lost) << "frame " << e.frame;
    EXPECT_EQ(e.evaluations - e.recovery_evaluations - e.refine_evaluations, 100 * 6 + 1);
    ASSERT_EQ(e.layers.size(), 6u);
    for (const LayerStats& layer : e.layers) {
      EXPECT_NEAR(layer.ess, 50.0, 1e-3);  // survival rate 0.5 of 100
      EXPECT_GE(layer.mean_energy, layer.min_energy);
    }
    // The best particle of the last layer, unless a recovery search found a better state.
    if (e.recovered.empty())
      EXPECT_EQ(e.best_energy, e.layers.back().min_energy);
    else
      EXPECT_LE(e.best_energy, e.layers.back().min_energy);
    EXPECT_GT(e.energy, 0.0);
    EXPECT_LT(e.energy, 0.5);
    EXPECT_NEAR(e.terms.total, e.energy, 1e-12);
    EXPECT_EQ(e.terms.views, 4);
    EXPECT_GT(e.seconds, 0.0);
  }
}

TEST(AnnealedParticleFilter, ZeroVelocityTracksTheWalk) {
  AnnealingOptions options = SmallOptions();
  options.temporal = TemporalModel::kZeroVelocity;  // the paper's
  const SequenceResult result = TrackSequence(Walk(0.5), options, 20);
  std::printf("hierarchical, zero velocity: mean %.1f mm, max %.1f mm\n", 1e3 * result.mean_error,
              1e3 * result.max_error);
  EXPECT_LT(result.mean_error, 0.040);
  EXPECT_LT(result.max_error, 0.080);
}

// With one particle and one layer the estimate is the particle, so the temporal models can be
// checked exactly: the root velocity model moves the root translation on by its last step plus
// the same noise the zero-velocity model draws (the same random streams), and leaves every other
// DOF on the zero-velocity path.
TEST(AnnealedParticleFilter, RootVelocityModelsMoveOnlyTheRootOn) {
  Scene& scene = SharedScene();
  const Motion motion = Walk(0.1);
  const Eigen::VectorXd start = scene.TrueState(motion.Frame(0));
  const FrameObservations obs = scene.Observe(motion.Frame(0));
  std::map<TemporalModel, std::vector<Eigen::VectorXd>> paths;
  for (const TemporalModel model : {TemporalModel::kZeroVelocity, TemporalModel::kRootVelocity,
                                    TemporalModel::kRootPoseVelocity}) {
    AnnealingOptions options;
    options.particles = 1;
    options.layers = 1;
    options.hierarchical = false;
    options.temporal = model;
    options.threads = 1;
    options.velocity_noise_gain = 0;   // the same noise on both paths
    options.recovery.enabled = false;  // no search moves the single particle
    options.refine.rounds = 0;         // nor a refinement
    AnnealedParticleFilter filter(scene.body, options);
    filter.Initialise(start);
    for (int f = 1; f <= 4; ++f) paths[model].push_back(filter.Track(obs, f).state);
  }
  const std::vector<Eigen::VectorXd>& zero = paths[TemporalModel::kZeroVelocity];
  const DofLayout& layout = scene.body.layout;
  // root: the root translation moves on by its velocity; root_pose: the root rotations too.
  for (const TemporalModel model : {TemporalModel::kRootVelocity, TemporalModel::kRootPoseVelocity}) {
    const std::vector<Eigen::VectorXd>& path = paths[model];
    int predicted_dofs = 0;
    for (int d = 0; d < layout.Size(); ++d) {
      const bool predicted = layout.dofs[d].name.rfind(
                                 model == TemporalModel::kRootVelocity ? "root.T" : "root.", 0) == 0;
      predicted_dofs += predicted;
      for (int t = 0; t < 4; ++t) {
        // Frames 1 and 2 have no velocity yet (it needs two estimates).
        const double expected = predicted && t >= 2
                                    ? path[t - 1][d] + (path[t - 1][d] - path[t - 2][d]) +
                                          (zero[t][d] - zero[t - 1][d])
                                    : zero[t][d];
        EXPECT_NEAR(WrapAngle(path[t][d] - expected), 0.0, 1e-12)
            << TemporalModelName(model) << " " << layout.dofs[d].name << " frame " << t + 1;
      }
    }
    EXPECT_EQ(predicted_dofs, model == TemporalModel::kRootVelocity ? 3 : 6);
    EXPECT_NE(path[3][0], zero[3][0]);
  }
}

TEST(AnnealedParticleFilter, ConstantVelocityTracksTheWalk) {
  AnnealingOptions options = SmallOptions();
  options.temporal = TemporalModel::kConstantVelocity;
  const SequenceResult result = TrackSequence(Walk(0.5), options, 20);
  std::printf("hierarchical, constant velocity: mean %.1f mm, max %.1f mm\n",
              1e3 * result.mean_error, 1e3 * result.max_error);
  // The velocity of noisy estimates (~1-2 cm per frame at 160x120) adds noise: a looser bound
  // (42-65 mm over random streams).
  EXPECT_LT(result.mean_error, 0.080);
}

TEST(AnnealedParticleFilter, FlatScheduleTracksWithTheSameEvaluations) {
  AnnealingOptions options = SmallOptions();
  options.hierarchical = false;
  options.particles = 150;
  options.layers = 8;
  const SequenceResult result = TrackSequence(Walk(0.5), options, 20);
  std::printf("flat: mean %.1f mm, max %.1f mm\n", 1e3 * result.mean_error,
              1e3 * result.max_error);
  EXPECT_LT(result.mean_error, 0.060);
  for (const FrameEstimate& e : result.estimates)
    EXPECT_EQ(e.evaluations - e.recovery_evaluations - e.refine_evaluations, 150 * 8 + 1);
  // Root and spine/neck DOFs are stage 1, limbs stage 2.
  Scene& scene = SharedScene();
  AnnealedParticleFilter filter(scene.body, options);
  for (int d = 0; d < filter.layout().Size(); ++d) {
    const std::string& name = filter.layout().dofs[d].name;
    const bool torso = name.rfind("root.", 0) == 0 || name.rfind("lowerneck.", 0) == 0;
    EXPECT_EQ(filter.dof_stage()[d], torso ? 1 : 2) << name;
  }
}

// Walking a circle starting with heading pi: the root heading straddles +-pi.
TEST(AnnealedParticleFilter, AveragesTheRootRotationAcrossPi) {
  const Motion motion = Walk(0.3, 1.5);
  Scene& scene = SharedScene();
  AnnealingOptions options = SmallOptions();
  AnnealedParticleFilter filter(scene.body, options);
  filter.Initialise(scene.TrueState(motion.Frame(0)));
  const Skeleton& skeleton = scene.body.skeleton;
  int straddling = 0;
  for (int f = 1; f <= 8; ++f) {
    const FrameEstimate e = filter.Track(scene.Observe(motion.Frame(f)), f);
    const Eigen::VectorXd frame = scene.body.layout.FrameFromState(e.state);
    const Eigen::Matrix3d estimated = JointMotionRotation(skeleton.joint(0), &frame[0]);
    const Eigen::Matrix3d truth = JointMotionRotation(skeleton.joint(0), &motion.frames(f, 0));
    const Eigen::VectorXd best = scene.body.layout.FrameFromState(e.best_state);
    const Eigen::Matrix3d best_rotation = JointMotionRotation(skeleton.joint(0), &best[0]);
    // The mean lies within the (tight) last layer, not flipped by a wrap (which would put it
    // tens of degrees off); the cylinder torso is round, so the heading itself is only loosely
    // observed.
    EXPECT_LT(RotationAngleBetween(estimated, best_rotation), 6.0 * kPi / 180.0) << "frame " << f;
    EXPECT_LT(RotationAngleBetween(estimated, truth), 15.0 * kPi / 180.0) << "frame " << f;
    EXPECT_LT(scene.Error(e.state, motion.Frame(f)), 0.045) << "frame " << f;
    // The particles' headings (root rotation about Y) lie on both sides of +-pi.
    bool positive = false, negative = false;
    for (int i = 0; i < filter.particles().rows(); ++i) {
      Eigen::VectorXd particle_frame =
          scene.body.layout.FrameFromState(filter.particles().row(i).transpose());
      const Eigen::Matrix3d r = JointMotionRotation(skeleton.joint(0), &particle_frame[0]);
      const double heading = std::atan2(r(0, 2), r(2, 2));
      positive |= heading > 0;
      negative |= heading < 0;
    }
    straddling += positive && negative;
    for (int d = 0; d < e.state.size(); ++d) {
      EXPECT_GE(e.state[d], scene.body.layout.dofs[d].limits.lower);
      EXPECT_LE(e.state[d], scene.body.layout.dofs[d].limits.upper);
    }
  }
  EXPECT_GT(straddling, 0);
}

// Near gimbal lock (the root's middle Euler angle at 90 degrees) a step per Euler channel turns
// the body about two axes only: the first and third channels turn about the same one. Root turns
// step about all three. Checked on the particle cloud after one layer from a state at the lock:
// the covariance of the particles' turns from that state (rotation vectors) has a third
// eigenvalue near zero with Euler steps, and about sigma_0^2 with turns.
TEST(AnnealedParticleFilter, RootTurnsStepAboutEveryAxisAtGimbalLock) {
  Scene& scene = SharedScene();
  const Motion motion = Walk(0.1);
  const Skeleton& skeleton = scene.body.skeleton;
  const DofLayout& layout = scene.body.layout;
  const EulerOrder order = skeleton.joint(0).rotation_order;
  std::array<int, 3> root_dof{-1, -1, -1};  // the state DOF turning about order.axes[k]
  for (int d = 0; d < layout.Size(); ++d) {
    if (layout.dofs[d].joint != 0) continue;
    const int channel = layout.dofs[d].frame_index - skeleton.ChannelOffset(0);
    const DofType type = skeleton.joint(0).channels[channel];
    for (int k = 0; k < 3; ++k)
      if (static_cast<int>(type) ==
          static_cast<int>(DofType::kRx) + static_cast<int>(order.axes[k]))
        root_dof[k] = d;
  }
  ASSERT_TRUE(root_dof[0] >= 0 && root_dof[1] >= 0 && root_dof[2] >= 0);
  Eigen::VectorXd start = scene.TrueState(motion.Frame(0));
  start[root_dof[0]] = 0.3;
  start[root_dof[1]] = 0.5 * kPi;  // the lock
  start[root_dof[2]] = -0.2;
  const Eigen::Matrix3d start_rotation = RotationFromEuler(
      Eigen::Vector3d(start[root_dof[0]], start[root_dof[1]], start[root_dof[2]]), order);
  const double sigma = DefaultInitialStddev(layout)[root_dof[0]];
  for (const bool turns : {false, true}) {
    AnnealingOptions options = SmallOptions();
    options.particles = 200;
    options.layers = 1;
    options.hierarchical = false;
    options.refine.rounds = 0;
    options.recovery.enabled = false;
    options.turn_root = turns;
    AnnealedParticleFilter filter(scene.body, options);
    filter.Initialise(start);
    filter.Track(scene.Observe(motion.Frame(0)), 0);
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    const auto& particles = filter.particles();
    for (int i = 0; i < particles.rows(); ++i) {
      const Eigen::Matrix3d r =
          RotationFromEuler(Eigen::Vector3d(particles(i, root_dof[0]), particles(i, root_dof[1]),
                                            particles(i, root_dof[2])),
                            order);
      const Eigen::AngleAxisd turn(r * start_rotation.transpose());
      const Eigen::Vector3d v = turn.angle() * turn.axis();
      covariance += v * v.transpose() / static_cast<double>(particles.rows());
    }
    const Eigen::Vector3d eigenvalues =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(covariance).eigenvalues();
    std::printf("%s steps at gimbal lock: turn variances %.2g %.2g %.2g (sigma_0^2 %.2g)\n",
                turns ? "turn" : "Euler", eigenvalues[0], eigenvalues[1], eigenvalues[2],
                sigma * sigma);
    if (turns)
      EXPECT_GT(eigenvalues[0], 0.2 * sigma * sigma);
    else
      EXPECT_LT(eigenvalues[0], 0.02 * sigma * sigma);
    EXPECT_LT(eigenvalues[2], 4.0 * sigma * sigma);
  }
}

TEST(AnnealedParticleFilter, SameResultsForOneAndTwoThreads) {
  const Motion motion = Walk(0.2);
  // flat; hierarchical with root turns; hierarchical with limb layers and refinement
  for (const int variant : {0, 1, 2}) {
    AnnealingOptions options = SmallOptions();
    options.particles = 40;
    options.layers = 6;
    options.temporal = TemporalModel::kConstantVelocity;
    options.hierarchical = variant > 0;
    options.limb_layers = variant == 2;
    options.refine.rounds = variant == 2 ? 2 : 0;
    options.torso_layers = variant == 2 ? 2 : 0;
    options.turn_root = variant == 1;
    // 1 and 2 threads; and 1 thread rendering every layer's whole body (the incremental limb
    // layers are exact, so the results are the same bytes).
    std::vector<SequenceResult> results;
    for (const int run : {0, 1, 2}) {
      options.threads = run == 1 ? 2 : 1;
      options.incremental = run != 2;
      results.push_back(TrackSequence(motion, options, 4));
    }
    options.incremental = true;
    options.threads = 1;
    int incremental_evaluations = 0;
    for (const FrameEstimate& e : results[0].estimates)
      incremental_evaluations += e.incremental_evaluations;
    if (variant == 2) EXPECT_GT(incremental_evaluations, 0);  // the limb layers were incremental
    if (variant == 0) EXPECT_EQ(incremental_evaluations, 0);  // every flat layer moves the root
    for (const FrameEstimate& e : results[2].estimates) EXPECT_EQ(e.incremental_evaluations, 0);
    for (std::size_t f = 0; f < results[0].estimates.size(); ++f)
      for (const int other : {1, 2}) {
        const FrameEstimate& a = results[0].estimates[f];
        const FrameEstimate& b = results[other].estimates[f];
        ASSERT_EQ(a.state.size(), b.state.size());
        EXPECT_EQ(std::memcmp(a.state.data(), b.state.data(), a.state.size() * sizeof(double)), 0);
        EXPECT_EQ(std::memcmp(a.best_state.data(), b.best_state.data(),
                              a.best_state.size() * sizeof(double)),
                  0);
        EXPECT_EQ(a.energy, b.energy);
        for (std::size_t m = 0; m < a.layers.size(); ++m) {
          EXPECT_EQ(a.layers[m].lambda, b.layers[m].lambda);
          EXPECT_EQ(a.layers[m].mean_energy, b.layers[m].mean_energy);
        }
      }
    // A different seed gives a different (but still valid) result.
    options.seed = 8;
    const SequenceResult other = TrackSequence(motion, options, 4);
    EXPECT_NE(other.estimates.back().state, results[0].estimates.back().state);
  }
}

// Refinement starts from the annealed estimate (the same draws: it runs after the annealing and
// draws nothing), so the first frame's refined energy is at most the unrefined one, and its cost
// is at most R (2D + 2) + 1 evaluations.
TEST(AnnealedParticleFilter, RefinementLowersTheEstimatesEnergy) {
  Scene& scene = SharedScene();
  const Motion motion = Walk(0.2);
  const FrameObservations obs = scene.Observe(motion.Frame(2));
  std::vector<FrameEstimate> estimates;
  for (const int rounds : {0, 3}) {
    AnnealingOptions options = SmallOptions();
    options.refine.rounds = rounds;
    options.recovery.enabled = false;  // a heading search would add evaluations to one run
    AnnealedParticleFilter filter(scene.body, options);
    filter.Initialise(scene.TrueState(motion.Frame(0)));
    estimates.push_back(filter.Track(obs, 2));
  }
  const int dofs = scene.body.layout.Size();
  EXPECT_LT(estimates[1].energy, estimates[0].energy);  // two frames' motion: room to improve
  EXPECT_GT(estimates[1].evaluations, estimates[0].evaluations);
  EXPECT_LE(estimates[1].evaluations, estimates[0].evaluations + 3 * (2 * dofs + 2) + 1);
  EXPECT_NEAR(estimates[1].terms.total, estimates[1].energy, 1e-12);
  std::printf("refinement: energy %.4f -> %.4f, error %.1f -> %.1f mm\n", estimates[0].energy,
              estimates[1].energy, 1e3 * scene.Error(estimates[0].state, motion.Frame(2)),
              1e3 * scene.Error(estimates[1].state, motion.Frame(2)));
}

// Limb layers (one limb per stage-2 layer) and the refinement track the walk as well as the
// plain hierarchical schedule.
TEST(AnnealedParticleFilter, LimbLayersAndRefinementTrackTheWalk) {
  AnnealingOptions options = SmallOptions();
  options.layers = 8;
  options.torso_layers = 3;
  options.limb_layers = true;
  options.refine.rounds = 2;
  const SequenceResult result = TrackSequence(Walk(0.5), options, 20);
  std::printf("limb layers + refinement: mean %.1f mm, max %.1f mm\n", 1e3 * result.mean_error,
              1e3 * result.max_error);
  EXPECT_LT(result.mean_error, 0.040);
  EXPECT_LT(result.max_error, 0.080);
}

// Recovery: the state is put wrong at frame 10 (the heading turned by 180 degrees, or one limb
// moved to another plausible pose); the diagnosis names the part and the search brings the error
// back under 50 mm (the last 5 of the 30 frames tracked from the wrong state).
struct Corruption {
  const char* name;
  const char* joint;  // canonical root joint of the limb moved ("" = the heading)
  const char* end;    // the limb's end joint
  double delta;       // [rad] about the root channel that moves the end the most
};

struct CorruptionResult {
  double first_error = 0;  // [m] at the first frame tracked from the wrong state
  double final_error = 0;  // [m] mean over the last 5 of 30 frames
  std::string recovered;   // what recovery reported, frame by frame
};

CorruptionResult TrackWithCorruption(const Corruption& corruption, std::uint64_t seed,
                                     LegSearch legs = LegSearch::kAlways) {
  Scene& scene = SharedScene();
  const Motion motion = Walk(0.7);
  AnnealingOptions options = SmallOptions();
  options.recovery.enabled = true;
  options.recovery.max_attempts = 2;  // the limb searches too
  options.recovery.legs = legs;
  options.seed = seed;
  AnnealedParticleFilter filter(scene.body, options);
  filter.Initialise(scene.TrueState(motion.Frame(0)));
  Eigen::VectorXd state;
  for (int f = 1; f <= 10; ++f) state = filter.Track(scene.Observe(motion.Frame(f)), f).state;
  Eigen::VectorXd frame = scene.body.layout.FrameFromState(state);
  const Skeleton& skeleton = scene.body.skeleton;
  if (std::string(corruption.joint).empty()) {
    // Heading + pi: the root turns about the vertical (the humanoid's Y up) through the root.
    const Eigen::Matrix3d r = JointMotionRotation(skeleton.joint(0), &frame[0]);
    const Eigen::Matrix3d rest = skeleton.joint(0).parent_from_joint_rest;
    const Eigen::Matrix3d turned = rest.transpose() *
                                   Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                                   rest * r;
    const Eigen::Vector3d q = EulerFromRotation(turned, skeleton.joint(0).rotation_order);
    for (int k = 0; k < 3; ++k) {
      const Axis axis = skeleton.joint(0).rotation_order.axes[k];
      frame[*skeleton.FindChannel(0, static_cast<DofType>(3 + static_cast<int>(axis)))] = q[k];
    }
  } else {
    // The limb root's channel and sign that move the limb's end the most.
    const int j = *FindJointByCanonicalName(skeleton, corruption.joint);
    const int end = *FindJointByCanonicalName(skeleton, corruption.end);
    JointTransforms transforms;
    ComputeJointTransforms(skeleton, frame, &transforms);
    const Eigen::Vector3d end_before = transforms[end].translation();
    Eigen::VectorXd best = frame;
    double moved = 0;
    for (int channel = 0; channel < static_cast<int>(skeleton.joint(j).channels.size()); ++channel)
      for (const double sign : {-1.0, 1.0}) {
        Eigen::VectorXd candidate = frame;
        candidate[skeleton.ChannelOffset(j) + channel] += sign * corruption.delta;
        ComputeJointTransforms(skeleton, candidate, &transforms);
        const double distance = (transforms[end].translation() - end_before).norm();
        if (distance > moved) {
          moved = distance;
          best = candidate;
        }
      }
    frame = best;
  }
  Eigen::VectorXd wrong = scene.body.layout.SelectState(frame);
  for (int d = 0; d < wrong.size(); ++d)
    wrong[d] = std::clamp(wrong[d], scene.body.layout.dofs[d].limits.lower,
                          scene.body.layout.dofs[d].limits.upper);
  filter.Initialise(wrong);
  CorruptionResult result;
  result.first_error = scene.Error(wrong, motion.Frame(11));
  for (int f = 11; f <= 40; ++f) {
    const FrameEstimate e = filter.Track(scene.Observe(motion.Frame(f)), f);
    if (!e.recovered.empty())
      result.recovered += fmt::format("{}{}:{}", result.recovered.empty() ? "" : ",", f, e.recovered);
    if (f > 35) result.final_error += scene.Error(e.state, motion.Frame(f)) / 5;
  }
  return result;
}

// The heading on 3 seeds, of which at least 2 must come back (a front/back flip of this
// symmetric cylinder body is the hardest case; issue 12 asks 9 of 10 on the CMU captures, which is
// measured by the experiment, not here); each limb on one seed.
TEST(AnnealedParticleFilter, RecoversAWrongLimbOrHeading) {
  for (const Corruption& c : {Corruption{"heading", "", "", 0},
                              Corruption{"left arm", "l_shoulder", "l_wrist", 1.2},
                              Corruption{"right leg", "r_hip", "r_ankle", 1.2}}) {
    int back = 0;
    const bool heading = std::string(c.joint).empty();
    const std::vector<std::uint64_t> seeds =
        heading ? std::vector<std::uint64_t>{1, 2, 7} : std::vector<std::uint64_t>{7};
    for (const std::uint64_t seed : seeds) {
      const CorruptionResult r = TrackWithCorruption(c, seed);
      std::printf("%s, seed %d: error %.1f mm when put wrong, %.1f mm 25-30 frames later; "
                  "recovered %s\n",
                  c.name, static_cast<int>(seed), 1e3 * r.first_error, 1e3 * r.final_error,
                  r.recovered.c_str());
      EXPECT_GT(r.first_error, 0.060) << c.name;  // the corruption is real
      back += r.final_error < 0.050 && !r.recovered.empty();
    }
    EXPECT_GE(back, heading ? 2 : 1) << c.name;
  }
}

// Arms-only limb searches (RecoveryOptions::legs never) leave a wrong leg to the
// annealing: nothing recovered names a leg; the arms are still searched.
TEST(AnnealedParticleFilter, ArmsOnlyLimbSearchesNeverSearchALeg) {
  const CorruptionResult legs =
      TrackWithCorruption(Corruption{"right leg", "r_hip", "r_ankle", 1.2}, 7, LegSearch::kNever);
  std::printf("right leg put wrong, arms-only searches: recovered '%s'\n", legs.recovered.c_str());
  EXPECT_EQ(legs.recovered.find("leg"), std::string::npos) << legs.recovered;
  const CorruptionResult arm = TrackWithCorruption(
      Corruption{"left arm", "l_shoulder", "l_wrist", 1.2}, 7, LegSearch::kNever);
  EXPECT_NE(arm.recovered.find("left_arm"), std::string::npos) << arm.recovered;
}

TEST(AnnealedParticleFilter, DiagnosesEveryEstimate) {
  const SequenceResult result = TrackSequence(Walk(0.2), SmallOptions(), 6);
  for (const FrameEstimate& e : result.estimates) {
    EXPECT_FALSE(std::isnan(e.diagnostics.unexplained)) << e.frame;
    EXPECT_LT(e.diagnostics.unexplained, 0.15) << e.frame;
    for (int p = 0; p < kNumTrackedParts; ++p) EXPECT_LT(e.diagnostics.off_silhouette[p], 0.35);
  }
  AnnealingOptions off = SmallOptions();
  off.recovery.diagnose = false;
  off.recovery.enabled = false;  // (recovery needs the diagnosis)
  const SequenceResult plain = TrackSequence(Walk(0.2), off, 2);
  EXPECT_TRUE(std::isnan(plain.estimates[0].diagnostics.unexplained));
  EXPECT_EQ(plain.estimates[0].recovery_evaluations, 0);
}

TEST(AnnealedParticleFilter, FlagsLostTrackingWhenTheEnergyJumps) {
  const Motion motion = Walk(0.3);
  Scene& scene = SharedScene();
  AnnealingOptions options = SmallOptions();
  options.particles = 50;
  options.layers = 4;
  AnnealedParticleFilter filter(scene.body, options);
  filter.Initialise(scene.TrueState(motion.Frame(0)));
  for (int f = 1; f <= 8; ++f) EXPECT_FALSE(filter.Track(scene.Observe(motion.Frame(f)), f).lost);
  // The person jumps 1 m sideways: far outside the particles' reach.
  Eigen::VectorXd jumped = motion.Frame(9);
  jumped[0] += 1.0;
  const FrameEstimate e = filter.Track(scene.Observe(jumped), 9);
  EXPECT_TRUE(e.lost) << "energy " << e.energy;
}

TEST(AnnealedParticleFilter, EmptyViewIsSkippedAndNoViewThrows) {
  const Motion motion = Walk(0.1);
  Scene& scene = SharedScene();
  AnnealingOptions options = SmallOptions();
  options.particles = 30;
  options.layers = 3;
  AnnealedParticleFilter filter(scene.body, options);
  filter.Initialise(scene.TrueState(motion.Frame(0)));
  FrameObservations obs = scene.Observe(motion.Frame(1));
  BitMask empty(160, 120);
  PrepareViewObservation(scene.rig.cameras[2], empty, ObservationOptions{}, &obs.views[2]);
  ASSERT_FALSE(obs.views[2].usable);
  const FrameEstimate e = filter.Track(obs, 1);
  EXPECT_EQ(e.terms.views, 3);
  EXPECT_LT(scene.Error(e.state, motion.Frame(1)), 0.05);
  for (ViewObservation& view : obs.views)
    PrepareViewObservation(scene.rig.cameras[0], empty, ObservationOptions{}, &view);
  EXPECT_THROW(filter.Track(obs, 2), InvalidInputError);
}

TEST(AnnealedParticleFilter, InitialiseStandingFindsPositionAndHeading) {
  Scene& scene = SharedScene();
  const Skeleton& skeleton = scene.body.skeleton;
  // The rest (T) pose lifted onto the floor, moved off-centre and turned by 100 degrees.
  AnnealingOptions options = SmallOptions();
  options.layers = 8;
  AnnealedParticleFilter filter(scene.body, options);
  Eigen::VectorXd truth = skeleton.RestFrame();
  {
    const Eigen::VectorXd rest = skeleton.RestFrame();
    double lowest = 1e9;
    for (const Eigen::Vector3d& p : ComputeJointPositions(skeleton, rest)) lowest = std::min(lowest, p.y());
    truth[0] = 0.3;
    truth[1] = -lowest + 0.04;  // the feet's skin reaches a few cm below the joints
    truth[2] = -0.2;
  }
  const Eigen::Vector3d q = EulerFromRotation(AxisRotation(Axis::kY, 100.0 * kPi / 180.0),
                                              skeleton.joint(0).rotation_order);
  // Root channels are Tx Ty Tz Rx Ry Rz; rotation_order ZYX -> (Rz, Ry, Rx) = q.
  truth[3] = q[2];
  truth[4] = q[1];
  truth[5] = q[0];
  const FrameObservations obs = scene.Observe(truth);
  const Eigen::VectorXd state = filter.InitialiseStanding(obs, Eigen::Vector3d::UnitY());
  const double error = scene.Error(state, truth);
  std::printf("standing initialisation error %.1f mm\n", 1e3 * error);
  EXPECT_LT(error, 0.06);
  // The filter is initialised there: tracking the same observation stays close.
  EXPECT_LT(scene.Error(filter.Track(obs, 0).state, truth), 0.06);
  // Bad input: one usable view, zero up.
  FrameObservations one = obs;
  BitMask empty(160, 120);
  for (int c = 1; c < 4; ++c)
    PrepareViewObservation(scene.rig.cameras[c], empty, ObservationOptions{}, &one.views[c]);
  EXPECT_THROW(filter.InitialiseStanding(one, Eigen::Vector3d::UnitY()), InvalidInputError);
  EXPECT_THROW(filter.InitialiseStanding(obs, Eigen::Vector3d::Zero()), InvalidInputError);
}

// The automatic first pose: a walking frame (mid-stride, arms swinging) turned to a heading of
// 200 degrees, found from the 4 silhouettes alone. The same search is deterministic for 1 and 2
// threads. Heading: the angle between the true and found pelvis frames' forward directions.
TEST(AnnealedParticleFilter, InitialiseAutoFindsAWalkingPoseAtAnyHeading) {
  Scene& scene = SharedScene();
  const Skeleton& skeleton = scene.body.skeleton;
  const Motion motion = Walk(0.6);
  Eigen::VectorXd truth = motion.Frame(20);
  const Eigen::Matrix3d r0 = RotationFromEuler(
      Eigen::Vector3d(truth[5], truth[4], truth[3]), skeleton.joint(0).rotation_order);
  const Eigen::Vector3d q = EulerFromRotation(AxisRotation(Axis::kY, 200.0 * kPi / 180.0) * r0,
                                              skeleton.joint(0).rotation_order);
  truth[3] = q[2];
  truth[4] = q[1];
  truth[5] = q[0];
  const FrameObservations obs = scene.Observe(truth);
  AutoStartOptions start;  // smaller than the defaults, to keep the test short
  start.headings = 6;
  start.limb_rounds = 1;
  start.anneal_passes = 1;
  AnnealingOptions options = SmallOptions();
  options.particles = 60;
  AnnealedParticleFilter filter(scene.body, options);
  const AutoStartReport report = filter.InitialiseAuto(obs, Eigen::Vector3d::UnitY(), start);
  const double error = scene.Error(report.state, truth);
  const auto forward = [&](const std::array<Eigen::Vector3d, kNumEvalJoints>& p) {
    const Eigen::Vector3d left = p[static_cast<int>(EvalJoint::kLeftHip)] -
                                 p[static_cast<int>(EvalJoint::kRightHip)];
    return Eigen::Vector3d(left.z(), 0.0, -left.x()).normalized();  // left x up, horizontal
  };
  const double heading_deg =
      std::acos(std::clamp(forward(scene.Joints(truth)).dot(forward(scene.Joints(
                               scene.body.layout.FrameFromState(report.state)))),
                           -1.0, 1.0)) * 180.0 / kPi;
  std::printf("automatic first pose: %.1f mm, heading %.1f deg off, energy %.4f, %d evaluations\n",
              1e3 * error, heading_deg, report.energy, report.evaluations);
  EXPECT_LT(error, 0.060);
  EXPECT_LT(heading_deg, 20.0);
  EXPECT_EQ(static_cast<int>(report.sector_energy.size()), start.headings);
  EXPECT_NEAR(report.energy, filter.Evaluate(obs, report.state), 1e-12);
  // The filter starts there: the particles all sit at the found state.
  for (int i = 0; i < options.particles; ++i)
    EXPECT_EQ(Eigen::VectorXd(filter.particles().row(i).transpose()), report.state);
  // Same bytes with one thread.
  options.threads = 1;
  AnnealedParticleFilter serial(scene.body, options);
  EXPECT_EQ(serial.InitialiseAuto(obs, Eigen::Vector3d::UnitY(), start).state, report.state);
  // Bad input: one usable view, zero up, bad options.
  FrameObservations one = obs;
  BitMask empty(160, 120);
  for (int c = 1; c < 4; ++c)
    PrepareViewObservation(scene.rig.cameras[c], empty, ObservationOptions{}, &one.views[c]);
  EXPECT_THROW(filter.InitialiseAuto(one, Eigen::Vector3d::UnitY()), InvalidInputError);
  EXPECT_THROW(filter.InitialiseAuto(obs, Eigen::Vector3d::Zero()), InvalidInputError);
  AutoStartOptions bad;
  bad.headings = 0;
  EXPECT_THROW(filter.InitialiseAuto(obs, Eigen::Vector3d::UnitY(), bad), InvalidInputError);
}

TEST(AnnealedParticleFilter, RejectsBadOptionsAndStates) {
  Scene& scene = SharedScene();
  auto make = [&](auto change) {
    AnnealingOptions options = SmallOptions();
    change(&options);
    return std::make_unique<AnnealedParticleFilter>(scene.body, options);
  };
  EXPECT_THROW(make([](AnnealingOptions* o) { o->particles = 0; }), InvalidInputError);
  EXPECT_THROW(make([](AnnealingOptions* o) { o->layers = 0; }), InvalidInputError);
  EXPECT_THROW(make([](AnnealingOptions* o) { o->survival_rate = 0.0; }), InvalidInputError);
  EXPECT_THROW(make([](AnnealingOptions* o) { o->survival_rate = 1.5; }), InvalidInputError);
  EXPECT_THROW(make([](AnnealingOptions* o) { o->threads = -1; }), InvalidInputError);
  EXPECT_THROW(make([](AnnealingOptions* o) { o->initial_stddev = Eigen::VectorXd::Ones(3); }),
               InvalidInputError);
  EXPECT_THROW(make([](AnnealingOptions* o) {
                 o->initial_stddev = Eigen::VectorXd::Constant(25, -0.1);
               }),
               InvalidInputError);
  EXPECT_THROW(make([](AnnealingOptions* o) {
                 o->hierarchical = true;
                 o->layers = 1;
               }),
               InvalidInputError);
  EXPECT_THROW(make([](AnnealingOptions* o) { o->limb_stddev_scale = 0.0; }), InvalidInputError);
  EXPECT_THROW(make([](AnnealingOptions* o) { o->torso_layers = 6; }), InvalidInputError);
  EXPECT_THROW(make([](AnnealingOptions* o) { o->torso_layers = -1; }), InvalidInputError);
  EXPECT_THROW(make([](AnnealingOptions* o) { o->refine.rounds = 9; }), InvalidInputError);
  EXPECT_THROW(make([](AnnealingOptions* o) { o->refine.rotation_step = std::nan(""); }),
               InvalidInputError);
  std::string why;
  AnnealingOptions bad;
  bad.particles = -3;
  EXPECT_FALSE(bad.Check(&why));
  EXPECT_THAT(why, ::testing::HasSubstr("particles -3"));
  EXPECT_TRUE(AnnealingOptions{}.Check());

  auto filter = make([](AnnealingOptions*) {});
  EXPECT_EQ(filter->options().initial_stddev.size(), filter->layout().Size());
  const Motion motion = Walk(0.1);
  EXPECT_THROW(filter->Track(scene.Observe(motion.Frame(0)), 0), InvalidInputError);
  Eigen::VectorXd state = scene.TrueState(motion.Frame(0));
  EXPECT_THROW(filter->Initialise(state.head(5)), InvalidInputError);
  // A knee beyond its limit: the message names the DOF and the value.
  int knee = -1;
  for (int d = 0; d < filter->layout().Size(); ++d)
    if (filter->layout().dofs[d].name == "ltibia.Rx") knee = d;
  ASSERT_GE(knee, 0);
  state[knee] = 3.5;
  try {
    filter->Initialise(state);
    ADD_FAILURE() << "no exception";
  } catch (const InvalidInputError& error) {
    EXPECT_THAT(error.what(), ::testing::HasSubstr("ltibia.Rx"));
    EXPECT_THAT(error.what(), ::testing::HasSubstr("3.5"));
  }
  state[knee] = std::nan("");
  EXPECT_THROW(filter->Initialise(state), InvalidInputError);
  // A root heading outside [-pi, pi] is wrapped, not rejected.
  state = scene.TrueState(motion.Frame(0));
  state[4] += 2.0 * kPi;
  EXPECT_NO_THROW(filter->Initialise(state));
  EXPECT_NEAR(filter->particles()(0, 4), state[4] - 2.0 * kPi, 1e-12);
}

TEST(DefaultInitialStddev, MatchesTheDocumentedAndTheGivenValues) {
  const DofLayout& layout = SharedScene().body.layout;
  InitialStddevOptions given;
  given.translation = 0.003;
  given.root_rotation = 0.007;
  given.joint_rotation = 0.2;
  for (const auto& [options, values] :
       {std::pair{InitialStddevOptions{}, std::array<double, 3>{0.01, 0.02, 0.05}},
        std::pair{given, std::array<double, 3>{0.003, 0.007, 0.2}}}) {
    const Eigen::VectorXd sigma = DefaultInitialStddev(layout, options);
    ASSERT_EQ(sigma.size(), layout.Size());
    for (int d = 0; d < layout.Size(); ++d) {
      const std::string& name = layout.dofs[d].name;
      double expected = name.rfind("root.T", 0) == 0   ? values[0]
                        : name.rfind("root.R", 0) == 0 ? values[1]
                                                       : values[2];
      expected =
          std::min(expected, 0.25 * (layout.dofs[d].limits.upper - layout.dofs[d].limits.lower));
      EXPECT_DOUBLE_EQ(sigma[d], expected) << name;
    }
  }
}

TEST(DefaultInitialStddev, RejectsNegativeAndNonFiniteValues) {
  InitialStddevOptions options;
  std::string why;
  EXPECT_TRUE(options.Check(&why));
  options.root_rotation = -0.01;
  EXPECT_FALSE(options.Check(&why));
  EXPECT_NE(why.find("root rotation stddev -0.01"), std::string::npos) << why;
  options = {};
  options.translation = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(options.Check(&why));
  EXPECT_NE(why.find("translation stddev nan"), std::string::npos) << why;
}

TEST(TemporalModel, NamesRoundTripAndUnknownNamesAreErrors) {
  for (const TemporalModel model : {TemporalModel::kZeroVelocity, TemporalModel::kConstantVelocity,
                                    TemporalModel::kRootVelocity, TemporalModel::kRootPoseVelocity})
    EXPECT_EQ(TemporalModelFromName(TemporalModelName(model)), model);
  EXPECT_STREQ(TemporalModelName(AnnealingOptions{}.temporal), "root");
  try {
    TemporalModelFromName("brownian");
    ADD_FAILURE() << "no error";
  } catch (const InvalidInputError& error) {
    EXPECT_NE(std::string(error.what()).find("'brownian'"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace markerless
