#include "markerless/track/incremental_energy.h"

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/camera/rig.h"
#include "markerless/track/energy_test_scene.h"
#include "markerless/util/error.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

// Flags of joint `name` and every joint below it.
std::vector<char> Subtree(const Skeleton& skeleton, const char* name) {
  std::vector<char> flags(skeleton.NumJoints(), 0);
  const int top = skeleton.JointIndex(name);
  for (int j = 0; j < skeleton.NumJoints(); ++j)
    for (int a = j; a >= 0; a = skeleton.joint(a).parent)
      if (a == top) flags[j] = 1;
  return flags;
}

// The procedural skin's scene (energy_test_scene.h).
struct Scene : testing::EnergyTestScene {
  Scene() : testing::EnergyTestScene(/*cylinders=*/false) {}
};

void ExpectSameTerms(const EnergyTerms& a, const EnergyTerms& b, const std::string& what) {
  EXPECT_EQ(a.total, b.total) << what;
  EXPECT_EQ(a.silhouette, b.silhouette) << what;
  EXPECT_EQ(a.contour, b.contour) << what;
  EXPECT_EQ(a.unexplained, b.unexplained) << what;
  EXPECT_EQ(a.views, b.views) << what;
}

// The stored class masks of `particle` OR-ed per view equal the full render of `frame`.
void ExpectStoredUnionIsTheRender(const SilhouetteEnergy& energy, const Scene& scene,
                                  const LayerMasks& store, int particle,
                                  const Eigen::VectorXd& frame, const std::string& what) {
  EnergyScratch scratch;
  for (int v = 0; v < store.views(); ++v) {
    BitMask expected, stored;
    energy.RenderView(scene.observations.views[v], frame, &scratch, &expected);
    stored.Resize(expected.width(), expected.height());
    for (int k = 0; k < store.classes(); ++k) OrInto(store.mask(particle, v, k), &stored);
    EXPECT_TRUE(stored == expected) << what << " view " << v;
  }
}

TEST(IncrementalEnergy, ClassesPartitionTheTrianglesAndLimbsAreSmall) {
  const Scene scene;
  const SilhouetteEnergy energy(*scene.model, {});
  const IncrementalEnergy incremental(
      energy, {Subtree(scene.skeleton, "lhumerus"), Subtree(scene.skeleton, "rfemur"),
               Subtree(scene.skeleton, "root")});
  EXPECT_EQ(incremental.NumMoveSets(), 3);
  // Torso only, left arm, right leg (the root reaches every triangle): at least three classes.
  EXPECT_GE(incremental.NumClasses(), 3);
  for (int s : {0, 1}) {
    EXPECT_GT(incremental.MovedTriangleShare(s), 0.02) << s;
    EXPECT_LT(incremental.MovedTriangleShare(s), 0.4) << s;
    EXPECT_GT(incremental.MovedVertexShare(s), 0.02) << s;
    EXPECT_LT(incremental.MovedVertexShare(s), 0.4) << s;
  }
  EXPECT_EQ(incremental.MovedTriangleShare(2), 1.0);
  EXPECT_EQ(incremental.MovedVertexShare(2), 1.0);
  EXPECT_THROW(IncrementalEnergy(energy, {std::vector<char>(3, 1)}), InvalidInputError);
}

// Parents anywhere from inside the images to far outside the guard band (so that both the
// incremental path and the full fallback run), children moving one limb, grandchildren another:
// E, the terms and the stored masks are those of the full evaluation, bit for bit.
TEST(IncrementalEnergy, EqualsTheFullEvaluationBitForBit) {
  const Scene scene;
  const SilhouetteEnergy energy(*scene.model, {});
  const std::vector<std::vector<char>> sets = {Subtree(scene.skeleton, "lhumerus"),
                                               Subtree(scene.skeleton, "rfemur"),
                                               Subtree(scene.skeleton, "rhumerus")};
  const IncrementalEnergy incremental(energy, sets);
  const int views = static_cast<int>(scene.observations.views.size());
  LayerMasks parents, children, grandchildren;
  const int particles = 12;
  parents.Reset(particles, views, incremental.NumClasses());
  children.Reset(particles, views, incremental.NumClasses());
  grandchildren.Reset(particles, views, incremental.NumClasses());
  IncrementalScratch scratch;
  EnergyScratch full_scratch;
  RandomStream random(5);
  const auto moved = [&](const Eigen::VectorXd& from, int set) {
    Eigen::VectorXd frame = from;
    for (int j = 0; j < scene.skeleton.NumJoints(); ++j) {
      if (!sets[set][j]) continue;
      const int first = scene.skeleton.ChannelOffset(j);
      for (std::size_t c = 0; c < scene.skeleton.joint(j).channels.size(); ++c)
        frame[first + c] += random.Normal(0, 0.6);
    }
    return frame;
  };
  int clean_views = 0, clipped_views = 0;
  for (int p = 0; p < particles; ++p) {
    Eigen::VectorXd parent = scene.truth;
    // Root x, z up to 12 m away: the ring's cameras then see the body beyond the guard band.
    parent[0] += (p % 4 == 3) ? random.Uniform(4, 12) : random.Normal(0, 0.1);
    parent[2] += random.Normal(0, 0.1);
    for (int c = 3; c < parent.size(); ++c) parent[c] += random.Normal(0, 0.15);
    EnergyTerms expected, got;
    const double e_parent = energy.Evaluate(scene.observations, parent, &full_scratch, &expected);
    EXPECT_EQ(incremental.EvaluateStoring(scene.observations, parent, &scratch, &parents, p, &got),
              e_parent);
    ExpectSameTerms(got, expected, "parent " + std::to_string(p));
    for (int v = 0; v < views; ++v) (parents.clean(p, v) ? clean_views : clipped_views)++;
    ExpectStoredUnionIsTheRender(energy, scene, parents, p, parent, "parent");

    const int set = p % 3;
    const Eigen::VectorXd child = moved(parent, set);
    const double e_child = energy.Evaluate(scene.observations, child, &full_scratch, &expected);
    EXPECT_EQ(incremental.EvaluateMoved(scene.observations, child, set, parents, p, &scratch,
                                        &children, p, &got),
              e_child);
    ExpectSameTerms(got, expected, "child " + std::to_string(p));
    ExpectStoredUnionIsTheRender(energy, scene, children, p, child, "child");
    // Without storing, and from a parent slot the children do not share.
    EXPECT_EQ(incremental.EvaluateMoved(scene.observations, child, set, parents, p, &scratch,
                                        nullptr, 0, &got),
              e_child);

    const int other = (set + 1) % 3;
    const Eigen::VectorXd grandchild = moved(child, other);
    const double e_grandchild =
        energy.Evaluate(scene.observations, grandchild, &full_scratch, &expected);
    EXPECT_EQ(incremental.EvaluateMoved(scene.observations, grandchild, other, children, p,
                                        &scratch, &grandchildren, p, &got),
              e_grandchild);
    ExpectSameTerms(got, expected, "grandchild " + std::to_string(p));
    ExpectStoredUnionIsTheRender(energy, scene, grandchildren, p, grandchild, "grandchild");
  }
  EXPECT_GT(clean_views, 0);
  EXPECT_GT(clipped_views, 0);  // the fallback ran too
}

TEST(IncrementalEnergy, BadFramesAreRefusedAsEvaluateRefusesThem) {
  const Scene scene;
  const SilhouetteEnergy energy(*scene.model, {});
  const IncrementalEnergy incremental(energy, {Subtree(scene.skeleton, "lhumerus")});
  LayerMasks masks;
  masks.Reset(1, static_cast<int>(scene.observations.views.size()), incremental.NumClasses());
  IncrementalScratch scratch;
  Eigen::VectorXd frame = scene.truth;
  frame[5] = std::nan("");
  EXPECT_THROW(incremental.EvaluateStoring(scene.observations, frame, &scratch, &masks, 0),
               InvalidInputError);
  EXPECT_THROW(
      incremental.EvaluateMoved(scene.observations, frame, 0, masks, 0, &scratch, nullptr, 0),
      InvalidInputError);
  EXPECT_THROW(incremental.EvaluateStoring(FrameObservations{}, scene.truth, &scratch, &masks, 0),
               InvalidInputError);
}

}  // namespace
}  // namespace markerless
