#include "markerless/track/energy.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include "markerless/body/body_builders.h"
#include "markerless/body/humanoid.h"
#include "markerless/camera/rig.h"
#include "markerless/track/energy_test_scene.h"
#include "markerless/util/allocation_counter.h"
#include "markerless/util/error.h"
#include "markerless/util/random.h"

namespace markerless {
namespace {

using ::testing::HasSubstr;

BitMask RectangleMask(int width, int height, int x0, int y0, int x1, int y1) {
  BitMask mask(width, height);
  for (int y = std::max(0, y0); y < std::min(height, y1); ++y)
    for (int x = std::max(0, x0); x < std::min(width, x1); ++x) mask.Set(x, y);
  return mask;
}

BitMask RandomBlobMask(int width, int height, RandomStream* random) {
  BitMask mask(width, height);
  for (int blob = 0; blob < 4; ++blob) {
    const double cx = random->Uniform(0, width), cy = random->Uniform(0, height);
    const double rx = random->Uniform(2, width / 3.0), ry = random->Uniform(2, height / 3.0);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) {
        const double u = (x - cx) / rx, v = (y - cy) / ry;
        if (u * u + v * v <= 1 || random->Uniform() < 0.01) mask.Set(x, y);
      }
  }
  return mask;
}

// Model contour by definition: set pixels with a clear (or outside) 4-neighbour.
bool IsContourPixel(const BitMask& mask, int x, int y) {
  if (!mask.Get(x, y)) return false;
  const int dx[] = {1, -1, 0, 0}, dy[] = {0, 0, 1, -1};
  for (int k = 0; k < 4; ++k) {
    const int nx = x + dx[k], ny = y + dy[k];
    if (nx < 0 || ny < 0 || nx >= mask.width() || ny >= mask.height() || !mask.Get(nx, ny))
      return true;
  }
  return false;
}

// D_s and D_c from their definitions (energy.h), pixel by pixel.
void ReferenceTerms(const ViewObservation& view, const BitMask& model, double* silhouette,
                    double* contour) {
  std::int64_t xor_count = 0, model_count = 0, contour_count = 0;
  double sum = 0;
  for (int y = 0; y < model.height(); ++y)
    for (int x = 0; x < model.width(); ++x) {
      xor_count += model.Get(x, y) != view.mask.Get(x, y);
      model_count += model.Get(x, y);
      if (IsContourPixel(model, x, y)) {
        ++contour_count;
        sum += std::min(view.edge_distance[y * model.width() + x], view.truncation_px) /
               view.truncation_px;
      }
    }
  *silhouette = static_cast<double>(xor_count) / (view.area + model_count);
  *contour = contour_count ? sum / contour_count : 1.0;
}

Camera Camera160() { return MakePresetRig("ring:4", 160, 120).cameras[0]; }

// A small body model for the pure mask tests (the masks are set by hand).
const SkinningModel& SmallModel() {
  static const SkinningModel model(MakeCylinderBody(MakeSampleHumanoid()));
  return model;
}

TEST(ModelContourTest, MatchesDefinitionOnRandomMasks) {
  RandomStream random(11);
  for (int width : {1, 2, 63, 64, 65, 128, 130, 200}) {
    for (int height : {1, 3, 40}) {
      for (double density : {0.3, 0.7, 0.95, 1.0}) {
        BitMask mask(width, height);
        for (int y = 0; y < height; ++y)
          for (int x = 0; x < width; ++x)
            if (random.Uniform() < density) mask.Set(x, y);
        BitMask contour;
        ModelContour(mask, &contour);
        for (int y = 0; y < height; ++y)
          for (int x = 0; x < width; ++x)
            ASSERT_EQ(contour.Get(x, y), IsContourPixel(mask, x, y))
                << width << "x" << height << " at " << x << "," << y;
        // Padding bits stay clear.
        for (int y = 0; y < height; ++y)
          ASSERT_EQ(contour.Row(y)[contour.words_per_row() - 1] & ~contour.LastWordMask(), 0u);
      }
    }
  }
  BitMask mask(10, 10);
  EXPECT_THROW(ModelContour(mask, &mask), InvalidInputError);
}

TEST(EnergyTermsTest, HandMadeMasks) {
  const Camera camera = Camera160();
  const SilhouetteEnergy energy(SmallModel(), {});
  EnergyScratch scratch;
  ViewObservation view;
  const BitMask observed = RectangleMask(160, 120, 60, 20, 80, 100);  // 20 x 80 px
  PrepareViewObservation(camera, observed, {}, &view);
  ASSERT_EQ(view.factor, 1);
  ASSERT_EQ(view.area, 1600);
  EXPECT_FLOAT_EQ(view.truncation_px, 10.0f);  // 0.25 sqrt(1600)

  double silhouette = -1, contour = -1;
  // Identical masks with coinciding contours: E = 0.
  scratch.rendered = observed;
  energy.CompareView(view, &scratch, &silhouette, &contour);
  EXPECT_EQ(silhouette, 0.0);
  EXPECT_EQ(contour, 0.0);

  // Shifted by k px: |O xor M| = 2 * 80 k, so D_s = 160 k / 3200; D_c grows with k while the
  // shifted left edge is nearer the observed left edge than the right one (k < 10).
  double previous_contour = 0;
  for (int k = 1; k <= 9; ++k) {
    scratch.rendered = RectangleMask(160, 120, 60 + k, 20, 80 + k, 100);
    energy.CompareView(view, &scratch, &silhouette, &contour);
    EXPECT_DOUBLE_EQ(silhouette, 160.0 * k / 3200.0) << k;
    EXPECT_GT(contour, previous_contour) << k;
    double ref_silhouette = 0, ref_contour = 0;
    ReferenceTerms(view, scratch.rendered, &ref_silhouette, &ref_contour);
    EXPECT_DOUBLE_EQ(silhouette, ref_silhouette);
    EXPECT_NEAR(contour, ref_contour, 1e-6);
    previous_contour = contour;
  }
  // Far away: disjoint, D_s = 1, every contour distance truncated: D_c = 1.
  scratch.rendered = RectangleMask(160, 120, 120, 20, 140, 100);
  energy.CompareView(view, &scratch, &silhouette, &contour);
  EXPECT_EQ(silhouette, 1.0);
  EXPECT_DOUBLE_EQ(contour, 1.0);
  // Empty model: D_s = 1, D_c = 1.
  scratch.rendered = BitMask(160, 120);
  energy.CompareView(view, &scratch, &silhouette, &contour);
  EXPECT_EQ(silhouette, 1.0);
  EXPECT_EQ(contour, 1.0);
  // A model with a hole: the hole's boundary counts in the model contour (d_O > 0 there).
  BitMask holed = observed;
  for (int y = 50; y < 60; ++y)
    for (int x = 66; x < 74; ++x) holed.Set(x, y, false);
  scratch.rendered = holed;
  energy.CompareView(view, &scratch, &silhouette, &contour);
  EXPECT_DOUBLE_EQ(silhouette, 80.0 / (1600 + 1520));
  EXPECT_GT(contour, 0.0);
}

TEST(EnergyTermsTest, FusedPassMatchesDefinitionOnRandomMasks) {
  RandomStream random(12);
  const SilhouetteEnergy energy(SmallModel(), {});
  EnergyScratch scratch;
  for (int size : {40, 64, 65, 150}) {
    Camera camera = Camera160();
    camera.width = size;
    camera.height = size * 3 / 4 + 1;
    for (int trial = 0; trial < 5; ++trial) {
      ViewObservation view;
      PrepareViewObservation(camera, RandomBlobMask(camera.width, camera.height, &random), {},
                             &view);
      ASSERT_TRUE(view.usable);
      scratch.rendered = RandomBlobMask(camera.width, camera.height, &random);
      double silhouette = 0, contour = 0, ref_silhouette = 0, ref_contour = 0;
      energy.CompareView(view, &scratch, &silhouette, &contour);
      ReferenceTerms(view, scratch.rendered, &ref_silhouette, &ref_contour);
      EXPECT_DOUBLE_EQ(silhouette, ref_silhouette);
      EXPECT_NEAR(contour, ref_contour, 1e-6);
      EXPECT_GE(silhouette, 0);
      EXPECT_LE(silhouette, 1);
      EXPECT_GE(contour, 0);
      EXPECT_LE(contour, 1);
    }
  }
}

// --- Rendered bodies through a 4-camera ring ------------------------------------------------

using Scene = testing::EnergyTestScene;

class EnergySceneTest : public ::testing::TestWithParam<bool> {};

TEST_P(EnergySceneTest, TruePoseBeatsPerturbedPoses) {
  const Scene scene(GetParam());
  ASSERT_EQ(scene.observations.NumUsable(), 4);
  const SilhouetteEnergy energy(*scene.model, {});
  EXPECT_TRUE(energy.render_options().closed_mesh);
  EnergyScratch scratch;
  EnergyTerms terms;
  const double at_truth = energy.Evaluate(scene.observations, scene.truth, &scratch, &terms);
  EXPECT_EQ(terms.views, 4);
  EXPECT_LT(at_truth, 0.12);  // only downsampling differences along the edges
  EXPECT_DOUBLE_EQ(terms.total, terms.silhouette + 0.5 * terms.contour);

  // Sideways shift of the whole body: E grows monotonically with the shift.
  double previous = at_truth;
  for (double shift_m : {0.02, 0.04, 0.08, 0.16, 0.32}) {
    Eigen::VectorXd frame = scene.truth;
    frame[0] += shift_m;
    const double e = energy.Evaluate(scene.observations, frame, &scratch);
    EXPECT_GT(e, previous) << "shift " << shift_m;
    previous = e;
  }
  // Random joint-angle perturbations all score worse than the truth.
  RandomStream random(21);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd frame = scene.truth;
    for (int c = 3; c < frame.size(); ++c) frame[c] += random.Normal(0, 0.25);
    EXPECT_GT(energy.Evaluate(scene.observations, frame, &scratch), at_truth) << trial;
  }
}

TEST_P(EnergySceneTest, ClosedMeshCullingDoesNotChangeTheEnergy) {
  const Scene scene(GetParam());
  EnergyOptions open_options;
  open_options.closed_mesh = false;
  const SilhouetteEnergy culled(*scene.model, {});
  const SilhouetteEnergy unculled(*scene.model, open_options);
  ASSERT_TRUE(culled.render_options().closed_mesh);
  ASSERT_FALSE(unculled.render_options().closed_mesh);
  EnergyScratch scratch;  // shared on purpose: the renderer is reconfigured when options differ
  RandomStream random(4);
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::VectorXd frame = scene.truth;
    for (int c = 3; c < frame.size(); ++c) frame[c] += random.Normal(0, 0.3);
    EnergyTerms a, b;
    culled.Evaluate(scene.observations, frame, &scratch, &a);
    unculled.Evaluate(scene.observations, frame, &scratch, &b);
    EXPECT_EQ(a.silhouette, b.silhouette);
    EXPECT_EQ(a.contour, b.contour);
  }
}

TEST_P(EnergySceneTest, UnusableViewIsSkipped) {
  const Scene scene(GetParam());
  const SilhouetteEnergy energy(*scene.model, {});
  EnergyScratch scratch;
  Eigen::VectorXd frame = scene.truth;
  frame[0] += 0.05;
  FrameObservations with_empty = scene.observations;
  PrepareViewObservation(scene.rig.cameras[2], BitMask(640, 480), {}, &with_empty.views[2]);
  ASSERT_FALSE(with_empty.views[2].usable);
  FrameObservations three = scene.observations;
  three.views.erase(three.views.begin() + 2);
  EnergyTerms terms;
  const double e_empty = energy.Evaluate(with_empty, frame, &scratch, &terms);
  EXPECT_EQ(terms.views, 3);
  EXPECT_EQ(e_empty, energy.Evaluate(three, frame, &scratch));
  EXPECT_NE(e_empty, energy.Evaluate(scene.observations, frame, &scratch));

  FrameObservations none = with_empty;
  for (ViewObservation& view : none.views) view.usable = false;
  EXPECT_THROW(energy.Evaluate(none, frame, &scratch), InvalidInputError);
  EXPECT_THROW(energy.Evaluate(FrameObservations{}, frame, &scratch), InvalidInputError);
}

INSTANTIATE_TEST_SUITE_P(Bodies, EnergySceneTest, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "Cylinders" : "Procedural"; });

TEST(EnergyTest, ContourWeightAndOptions) {
  const Scene scene(true);
  EnergyScratch scratch;
  Eigen::VectorXd frame = scene.truth;
  frame[2] += 0.1;
  EnergyTerms base;
  EnergyOptions options;
  options.contour_weight = 0;
  const double e0 = SilhouetteEnergy(*scene.model, options).Evaluate(scene.observations, frame,
                                                                     &scratch, &base);
  EXPECT_EQ(e0, base.silhouette);
  EXPECT_GT(base.contour, 0);
  options.contour_weight = 2.0;
  EnergyTerms terms;
  const double e2 = SilhouetteEnergy(*scene.model, options).Evaluate(scene.observations, frame,
                                                                     &scratch, &terms);
  EXPECT_EQ(terms.silhouette, base.silhouette);
  EXPECT_EQ(terms.contour, base.contour);
  EXPECT_DOUBLE_EQ(e2, base.silhouette + 2.0 * base.contour);

  EnergyOptions bad;
  bad.contour_weight = -1;
  std::string why;
  EXPECT_FALSE(bad.Check(&why));
  EXPECT_THAT(why, HasSubstr("contour_weight"));
  EXPECT_THROW(SilhouetteEnergy(*scene.model, bad), InvalidInputError);
  bad.contour_weight = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(SilhouetteEnergy(*scene.model, bad), InvalidInputError);
}

TEST(EnergyTest, SmallHolesAreFilledSoTheMeshCanBeCulled) {
  const Skeleton skeleton = MakeSampleHumanoid();
  const BodyModel closed_body = MakeCylinderBody(skeleton);
  BodyModel open_body = closed_body;
  open_body.skin.triangles.erase(open_body.skin.triangles.begin() + 100);
  const SkinningModel closed_model(closed_body), open_model(open_body);
  const SilhouetteEnergy closed_energy(closed_model, {});
  EXPECT_EQ(closed_energy.NumFillTriangles(), 0);
  EXPECT_EQ(closed_energy.render_triangles().size(), closed_model.triangles().size());

  const SilhouetteEnergy filled(open_model, {});
  EXPECT_TRUE(filled.render_options().closed_mesh);
  EXPECT_EQ(filled.NumFillTriangles(), 1);  // the removed triangle's 3-edge hole
  EXPECT_TRUE(IsClosedOrientedMesh(filled.render_triangles()));
  EnergyOptions no_fill;
  no_fill.fill_holes_max_edges = 0;
  EXPECT_FALSE(SilhouetteEnergy(open_model, no_fill).render_options().closed_mesh);
  no_fill.fill_holes_max_edges = 2;  // the hole has 3 edges
  EXPECT_FALSE(SilhouetteEnergy(open_model, no_fill).render_options().closed_mesh);
  no_fill.fill_holes_max_edges = -1;
  EXPECT_FALSE(no_fill.Check());

  // The filled mesh renders like the original closed one.
  const Rig rig = MakePresetRig("ring:4", 160, 120);
  Eigen::VectorXd frame = skeleton.RestFrame();
  frame[1] = 0.95;
  EnergyScratch a, b;
  for (const Camera& camera : rig.cameras) {
    ViewObservation view;
    view.camera = camera;
    BitMask mask_a, mask_b;
    closed_energy.RenderView(view, frame, &a, &mask_a);
    filled.RenderView(view, frame, &b, &mask_b);
    EXPECT_EQ(mask_a, mask_b) << camera.name;
    EXPECT_GT(mask_a.Count(), 100);
  }
  // A copy outliving the original renders the same (no reference into the original).
  std::optional<SilhouetteEnergy> copy;
  {
    const SilhouetteEnergy original(open_model, {});
    copy.emplace(original);
  }
  EXPECT_EQ(copy->NumFillTriangles(), 1);
  ViewObservation view;
  view.camera = rig.cameras[0];
  BitMask mask_a, mask_b;
  closed_energy.RenderView(view, frame, &a, &mask_a);
  copy->RenderView(view, frame, &b, &mask_b);
  EXPECT_EQ(mask_a, mask_b);

  // Fans: none for a closed mesh; none possible for a bow tie (a vertex starting two boundary
  // edges) or a loop longer than the limit.
  EXPECT_TRUE(HoleFillingFans(closed_model.triangles(), 64)->empty());
  const std::vector<Eigen::Vector3i> bow_tie = {{0, 1, 2}, {0, 3, 4}};
  EXPECT_FALSE(HoleFillingFans(bow_tie, 64).has_value());
  const std::vector<Eigen::Vector3i> triangle = {{0, 1, 2}};  // closed by its back face
  const auto back = HoleFillingFans(triangle, 64);
  ASSERT_TRUE(back.has_value());
  ASSERT_EQ(back->size(), 1u);
  std::vector<Eigen::Vector3i> two_sided = triangle;
  two_sided.push_back((*back)[0]);
  EXPECT_TRUE(IsClosedOrientedMesh(two_sided));
  // A quad's fan diagonal repeats its inner edge: not closed (the constructor then keeps the
  // mesh as it is, unculled).
  const std::vector<Eigen::Vector3i> quad = {{0, 1, 2}, {0, 2, 3}};
  const auto quad_fans = HoleFillingFans(quad, 64);
  ASSERT_TRUE(quad_fans.has_value());
  EXPECT_EQ(quad_fans->size(), 2u);
  std::vector<Eigen::Vector3i> closed_quad = quad;
  closed_quad.insert(closed_quad.end(), quad_fans->begin(), quad_fans->end());
  EXPECT_FALSE(IsClosedOrientedMesh(closed_quad));
  EXPECT_FALSE(HoleFillingFans(quad, 3).has_value());
}

TEST(EnergyTest, BadFramesAndViews) {
  Scene scene(true);
  const SilhouetteEnergy energy(*scene.model, {});
  EnergyScratch scratch;
  Eigen::VectorXd frame = scene.truth;
  frame[7] = std::numeric_limits<double>::quiet_NaN();
  try {
    energy.Evaluate(scene.observations, frame, &scratch);
    FAIL() << "no throw";
  } catch (const InvalidInputError& error) {
    EXPECT_THAT(error.what(), HasSubstr("value 7"));
  }
  frame[7] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(energy.Evaluate(scene.observations, frame, &scratch), InvalidInputError);
  EXPECT_THROW(energy.Evaluate(scene.observations, scene.truth.head(10), &scratch),
               InvalidInputError);
  // A view whose mask does not match its camera, named in the message.
  FrameObservations broken = scene.observations;
  broken.views[1].camera.width += 1;
  try {
    energy.Evaluate(broken, scene.truth, &scratch);
    FAIL() << "no throw";
  } catch (const InvalidInputError& error) {
    EXPECT_THAT(error.what(), HasSubstr(scene.rig.cameras[1].name));
  }
  broken = scene.observations;
  broken.views[3].edge_distance.pop_back();
  EXPECT_THROW(energy.Evaluate(broken, scene.truth, &scratch), InvalidInputError);
}

TEST(EnergyTest, RenderViewIsTheRenderedModelMask) {
  const Scene scene(false);
  const SilhouetteEnergy energy(*scene.model, {});
  EnergyScratch scratch;
  BitMask out;
  energy.RenderView(scene.observations.views[0], scene.truth, &scratch, &out);
  SkinningScratch skin;
  PoseSkin(*scene.model, scene.truth, &skin);
  SilhouetteRenderer renderer;
  BitMask expected;
  renderer.Render(scene.observations.views[0].camera, skin.vertices, scene.model->triangles(),
                  &expected);
  EXPECT_EQ(out, expected);
  EXPECT_GT(out.Count(), 100);
}

TEST(EnergyTest, ThreadsWithSeparateScratchGiveIdenticalValues) {
  const Scene scene(false);
  const SilhouetteEnergy energy(*scene.model, {});
  RandomStream random(9);
  std::vector<Eigen::VectorXd> frames;
  for (int i = 0; i < 40; ++i) {
    Eigen::VectorXd frame = scene.truth;
    for (int c = 0; c < frame.size(); ++c) frame[c] += random.Normal(0, c < 3 ? 0.05 : 0.2);
    frames.push_back(frame);
  }
  std::vector<double> serial(frames.size());
  EnergyScratch scratch;
  for (std::size_t i = 0; i < frames.size(); ++i)
    serial[i] = energy.Evaluate(scene.observations, frames[i], &scratch);
  std::vector<double> parallel(frames.size(), -1);
  auto work = [&](int start) {
    EnergyScratch own;
    for (int round = 0; round < 3; ++round)
      for (std::size_t i = start; i < frames.size(); i += 2)
        parallel[i] = energy.Evaluate(scene.observations, frames[i], &own);
  };
  std::thread a(work, 0), b(work, 1);
  a.join();
  b.join();
  EXPECT_EQ(parallel, serial);
}

TEST(EnergyTest, NoAllocationAfterWarmUp) {
  const Scene scene(false);
  const SilhouetteEnergy energy(*scene.model, {});
  EnergyScratch scratch;
  RandomStream random(10);
  std::vector<Eigen::VectorXd> frames;
  for (int i = 0; i < 20; ++i) {
    Eigen::VectorXd frame = scene.truth;
    for (int c = 0; c < frame.size(); ++c) frame[c] += random.Normal(0, c < 3 ? 0.1 : 0.3);
    frames.push_back(frame);
  }
  EnergyTerms terms;
  energy.Evaluate(scene.observations, scene.truth, &scratch, &terms);
  double sum = 0;
  const testing::AllocationCountScope scope;
  for (const Eigen::VectorXd& frame : frames)
    sum += energy.Evaluate(scene.observations, frame, &scratch, &terms);
  EXPECT_EQ(scope.count(), 0);
  EXPECT_GT(sum, 0);
}

}  // namespace
}  // namespace markerless
