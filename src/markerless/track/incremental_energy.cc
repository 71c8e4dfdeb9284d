#include "markerless/track/incremental_energy.h"

#include <algorithm>
#include <cstdint>
#include <map>

#include "markerless/body/kinematics.h"
#include "markerless/util/error.h"

namespace markerless {

void LayerMasks::Reset(int particles, int views, int classes) {
  MARKERLESS_CHECK(particles >= 0 && views >= 0 && classes >= 0, "LayerMasks {} x {} x {}",
                   particles, views, classes);
  particles_ = particles;
  views_ = views;
  classes_ = classes;
  const std::size_t slots = static_cast<std::size_t>(particles) * views;
  if (masks_.size() < slots * classes) masks_.resize(slots * classes);
  clean_.assign(slots, 0);
}

IncrementalEnergy::IncrementalEnergy(const SilhouetteEnergy& energy,
                                     const std::vector<std::vector<char>>& moving_joints)
    : energy_(&energy) {
  const SkinningModel& model = energy.model();
  const Skeleton& skeleton = model.skeleton();
  const int num_joints = skeleton.NumJoints();
  const int num_sets = static_cast<int>(moving_joints.size());
  if (num_sets > 32)
    MARKERLESS_THROW(InvalidInputError, "incremental energy: {} move sets (at most 32)", num_sets);
  // reached[j]: bit s when joint j or one of its ancestors moves with set s.
  std::vector<std::uint32_t> reached(num_joints, 0);
  for (int s = 0; s < num_sets; ++s) {
    if (static_cast<int>(moving_joints[s].size()) != num_joints)
      MARKERLESS_THROW(InvalidInputError,
                       "incremental energy: move set {} has {} joint flags, the skeleton {} joints",
                       s, moving_joints[s].size(), num_joints);
    for (int j = 0; j < num_joints; ++j)
      for (int a = j; a >= 0; a = skeleton.joint(a).parent)
        if (moving_joints[s][a]) {
          reached[j] |= std::uint32_t{1} << s;
          break;
        }
  }
  // A vertex moves with the sets that reach one of its influences (whatever its weight).
  std::vector<std::uint32_t> vertex_sets(model.NumVertices(), 0);
  for (const SkinningGroup& group : model.groups())
    for (int i = 0; i < group.NumVertices(); ++i)
      for (int k = 0; k < group.num_influences; ++k)
        vertex_sets[group.vertex[i]] |= reached[group.joints[i * group.num_influences + k]];

  // Classes by key (ascending), triangles in mesh order within each.
  const std::span<const Eigen::Vector3i> triangles = energy.render_triangles();
  num_triangles_ = static_cast<int>(triangles.size());
  std::map<std::uint32_t, int> class_of_key;
  std::vector<std::uint32_t> keys(triangles.size());
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const Eigen::Vector3i& tri = triangles[t];
    keys[t] = vertex_sets[tri[0]] | vertex_sets[tri[1]] | vertex_sets[tri[2]];
    class_of_key.emplace(keys[t], 0);
  }
  std::vector<std::uint32_t> class_key;
  for (auto& [key, index] : class_of_key) {
    index = static_cast<int>(class_key.size());
    class_key.push_back(key);
  }
  classes_.resize(class_key.size());
  for (std::size_t t = 0; t < triangles.size(); ++t)
    classes_[class_of_key[keys[t]]].push_back(triangles[t]);

  sets_.resize(num_sets);
  std::vector<int> subset_index(model.NumVertices(), -1);
  for (int s = 0; s < num_sets; ++s) {
    MoveSet& set = sets_[s];
    std::vector<int> vertices;
    for (int k = 0; k < NumClasses(); ++k) {
      if (!((class_key[k] >> s) & 1u)) {
        set.still.push_back(k);
        continue;
      }
      set.classes.push_back(k);
      for (const Eigen::Vector3i& tri : classes_[k])
        for (int c = 0; c < 3; ++c) vertices.push_back(tri[c]);
    }
    std::sort(vertices.begin(), vertices.end());
    vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
    for (int i = 0; i < static_cast<int>(vertices.size()); ++i) subset_index[vertices[i]] = i;
    for (const int k : set.classes) {
      std::vector<Eigen::Vector3i>& local = set.triangles.emplace_back();
      for (const Eigen::Vector3i& tri : classes_[k])
        local.emplace_back(subset_index[tri[0]], subset_index[tri[1]], subset_index[tri[2]]);
      set.num_triangles += static_cast<int>(local.size());
    }
    set.skin = SkinningSubset(model, vertices);
  }
}

double IncrementalEnergy::MovedTriangleShare(int set) const {
  return num_triangles_ > 0 ? static_cast<double>(sets_.at(set).num_triangles) / num_triangles_
                            : 0.0;
}

double IncrementalEnergy::MovedVertexShare(int set) const {
  const int n = energy_->model().NumVertices();
  return n > 0 ? static_cast<double>(sets_.at(set).skin.NumVertices()) / n : 0.0;
}

bool IncrementalEnergy::RenderAllClasses(const ViewObservation& view, IncrementalScratch* scratch,
                                         std::span<BitMask* const> targets) const {
  scratch->sets.assign(classes_.begin(), classes_.end());
  const bool clean =
      energy_->Renderer(&scratch->energy)
          .RenderEach(view.camera, scratch->energy.skin.vertices, scratch->sets, targets);
  BitMask& rendered = scratch->energy.rendered;
  rendered.Resize(view.camera.width, view.camera.height);
  for (const BitMask* mask : targets) OrInto(*mask, &rendered);
  return clean;
}

double IncrementalEnergy::EvaluateStoring(const FrameObservations& observations,
                                          const Eigen::Ref<const Eigen::VectorXd>& frame,
                                          IncrementalScratch* scratch, LayerMasks* store,
                                          int particle, EnergyTerms* terms) const {
  return energy_->EvaluateRendered(
      observations, &scratch->energy, terms, [&] { energy_->PoseBody(frame, &scratch->energy); },
      [&](int v, EnergyScratch*) {
        scratch->targets.clear();
        for (int k = 0; k < NumClasses(); ++k)
          scratch->targets.push_back(&store->mask(particle, v, k));
        store->set_clean(particle, v,
                         RenderAllClasses(observations.views[v], scratch, scratch->targets));
      });
}

double IncrementalEnergy::EvaluateMoved(const FrameObservations& observations,
                                        const Eigen::Ref<const Eigen::VectorXd>& frame,
                                        int set_index, const LayerMasks& parents, int parent,
                                        IncrementalScratch* scratch, LayerMasks* store,
                                        int particle, EnergyTerms* terms) const {
  const MoveSet& set = sets_.at(set_index);
  const SkinningModel& model = energy_->model();
  SkinningScratch& skin = scratch->energy.skin;
  // PoseSkin's steps (the same bits), the vertices only for the move set's classes.
  const auto pose_moved_classes = [&] {
    energy_->CheckFrame(frame);
    ComputeJointTransforms(model.skeleton(), frame, &skin.world_from_joint);
    ComputeSkinningMatrices(model, skin.world_from_joint, &skin.world_from_bind);
    SkinSubset(set.skin, skin.world_from_bind, &scratch->subset_vertices);
  };
  if (static_cast<int>(scratch->fresh.size()) < NumClasses()) scratch->fresh.resize(NumClasses());
  bool fully_skinned = false;
  return energy_->EvaluateRendered(
      observations, &scratch->energy, terms, pose_moved_classes, [&](int v, EnergyScratch*) {
        const ViewObservation& view = observations.views[v];
        BitMask& rendered = scratch->energy.rendered;
        if (parents.clean(parent, v)) {
          scratch->targets.clear();
          for (std::size_t j = 0; j < set.classes.size(); ++j)
            scratch->targets.push_back(store ? &store->mask(particle, v, set.classes[j])
                                             : &scratch->fresh[j]);
          scratch->sets.assign(set.triangles.begin(), set.triangles.end());
          if (energy_->Renderer(&scratch->energy)
                  .RenderEach(view.camera, scratch->subset_vertices, scratch->sets,
                              scratch->targets)) {
            rendered.Resize(view.camera.width, view.camera.height);
            for (const BitMask* mask : scratch->targets) OrInto(*mask, &rendered);
            for (const int k : set.still) {
              const BitMask& kept = parents.mask(parent, v, k);
              OrInto(kept, &rendered);
              if (store) store->mask(particle, v, k) = kept;
            }
            if (store) store->set_clean(particle, v, true);
            return;
          }
        }
        // Something needs clipping (or the parent's mesh did): every class from the whole body.
        if (!fully_skinned) {
          SkinFromJointTransforms(model, skin.world_from_joint, &skin);
          fully_skinned = true;
        }
        scratch->targets.clear();
        for (int k = 0; k < NumClasses(); ++k)
          scratch->targets.push_back(store ? &store->mask(particle, v, k) : &scratch->fresh[k]);
        const bool clean = RenderAllClasses(view, scratch, scratch->targets);
        if (store) store->set_clean(particle, v, clean);
      });
}

}  // namespace markerless
