#include "markerless/body/skin_binding.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "markerless/body/dof_layout.h"
#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/body/mesh_normals.h"
#include "markerless/geometry/rotation.h"
#include "markerless/util/error.h"
#include "markerless/util/require.h"

namespace markerless {

std::string SkinBindingOptions::Check() const {
  if (!(girth_scale >= 0.0) || !std::isfinite(girth_scale))
    return fmt::format("girth_scale {} must be >= 0 (0 = automatic)", girth_scale);
  if (!(min_bone_length_m > 0.0) || !std::isfinite(min_bone_length_m))
    return fmt::format("min_bone_length_m {} must be > 0", min_bone_length_m);
  if (max_influences < 0) return fmt::format("max_influences {} must be >= 0", max_influences);
  if (!(smoothing_radius_m >= 0.0) || !std::isfinite(smoothing_radius_m))
    return fmt::format("smoothing_radius_m {} must be >= 0 (0 = off)", smoothing_radius_m);
  return {};
}

std::string DistanceWeightOptions::Check() const {
  if (!(falloff_m > 0.0) || !std::isfinite(falloff_m))
    return fmt::format("falloff_m {} must be > 0", falloff_m);
  if (!(cutoff_m >= 0.0) || !std::isfinite(cutoff_m))
    return fmt::format("cutoff_m {} must be >= 0", cutoff_m);
  if (max_influences < 1) return fmt::format("max_influences {} must be >= 1", max_influences);
  if (!(min_facing_cosine >= -1.0 && min_facing_cosine <= 1.0))
    return fmt::format("min_facing_cosine {} must be in [-1, 1]", min_facing_cosine);
  return {};
}

namespace {

bool IsAncestor(const Skeleton& skeleton, int ancestor, int joint) {
  for (int j = skeleton.joint(joint).parent; j >= 0; j = skeleton.joint(j).parent)
    if (j == ancestor) return true;
  return false;
}

// The nearest descendants of `joint` (not itself) with match[d] >= 0, searching through
// unmatched joints.
void MatchedDescendants(const Skeleton& skeleton, const std::vector<int>& match, int joint,
                        std::vector<int>* out) {
  for (int child : skeleton.Children(joint)) {
    if (match[child] >= 0)
      out->push_back(child);
    else
      MatchedDescendants(skeleton, match, child, out);
  }
}

// Joint origins and end sites (world, metres) at a frame.
struct SkeletonPose {
  JointTransforms world_from_joint;
  std::vector<Eigen::Vector3d> origin;

  SkeletonPose(const Skeleton& skeleton, const Eigen::Ref<const Eigen::VectorXd>& frame) {
    ComputeJointTransforms(skeleton, frame, &world_from_joint);
    for (const Eigen::Isometry3d& t : world_from_joint) origin.push_back(t.translation());
  }
};

// Jacobi iterations of B_i <- (1 - a) B_i + a mean_{j ~ i} B_j (a = 1/2) on the rows of B (one per
// vertex) over the mesh edges; N = (radius / h)^2 / a iterations with h the median edge length
// spread a weight jump over about `radius` (diffusion length ~ h sqrt(a N)). Rows stay convex
// combinations; a region with constant weights is unchanged.
void SmoothRows(const SkinMesh& skin, double radius, Eigen::MatrixXf* rows, int* iterations_used) {
  *iterations_used = 0;
  const int nv = skin.NumVertices();
  if (radius <= 0.0 || skin.triangles.empty()) return;
  std::vector<std::vector<int>> neighbours(nv);
  std::vector<double> lengths;
  for (const Eigen::Vector3i& t : skin.triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      neighbours[a].push_back(b);
      neighbours[b].push_back(a);
      lengths.push_back((skin.vertices[a] - skin.vertices[b]).cast<double>().norm());
    }
  for (auto& n : neighbours) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }
  std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
  const double h = lengths[lengths.size() / 2];
  if (!(h > 0.0)) return;
  constexpr double kAlpha = 0.5;
  constexpr int kMaxIterations = 2000;
  // Capped in double: (radius / h)^2 overflows long (lround) for a large radius or tiny edges.
  const int iterations = static_cast<int>(
      std::lround(std::min<double>(kMaxIterations, std::pow(radius / h, 2) / kAlpha)));
  // Row-major copies so that a vertex's row is contiguous.
  using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  RowMatrix current = *rows, next(current.rows(), current.cols());
  for (int it = 0; it < iterations; ++it) {
    for (int v = 0; v < nv; ++v) {
      if (neighbours[v].empty()) {
        next.row(v) = current.row(v);
        continue;
      }
      next.row(v).setZero();
      for (int u : neighbours[v]) next.row(v) += current.row(u);
      next.row(v) = (1.0f - static_cast<float>(kAlpha)) * current.row(v) +
                    static_cast<float>(kAlpha / neighbours[v].size()) * next.row(v);
    }
    current.swap(next);
  }
  *rows = current;
  *iterations_used = iterations;
}

struct JointMap {
  Eigen::Matrix3d linear = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // prior for descendants
};

}  // namespace

BodyModel BindSkinToSkeleton(const BodyModel& source, const Skeleton& target,
                             const SkinBindingOptions& options, SkinBindingSummary* summary) {
  const std::string problem = options.Check();
  MARKERLESS_CHECK(problem.empty(), "SkinBindingOptions: {}", problem);
  source.Validate();
  const Skeleton& ss = source.skeleton;
  // What a person brought (a rigged character, a skeleton file): their names decide, so say
  // what is missing and how to map it.
  MARKERLESS_REQUIRE(DetectJointNaming(ss).has_value(), "the rig of skin '{}' cannot be placed on "
                     "the skeleton: {}", source.name, JointNamingProblem(ss));
  MARKERLESS_REQUIRE(DetectJointNaming(target).has_value(),
                     "the skeleton to bind skin '{}' to cannot be used: {}", source.name,
                     JointNamingProblem(target));
  const int ns = ss.NumJoints();

  // Source joint -> target joint by canonical name.
  std::vector<int> match(ns, -1);
  std::vector<bool> target_taken(target.NumJoints(), false);
  SkinBindingSummary local_summary;
  SkinBindingSummary& report = summary ? *summary : local_summary;
  report = {};
  for (int j = 0; j < ns; ++j) {
    const std::optional<std::string> canonical = CanonicalJointName(ss, j);
    if (!canonical) continue;
    const std::optional<int> k = FindJointByCanonicalName(target, *canonical);
    if (!k || target_taken[*k]) continue;
    match[j] = *k;
    target_taken[*k] = true;
    report.matched.emplace_back(ss.joint(j).name, target.joint(*k).name);
  }
  MARKERLESS_CHECK(report.matched.size() >= 2,
                   "BindSkinToSkeleton: only {} joints of '{}' match the target by canonical name",
                   report.matched.size(), source.name);

  const SkeletonPose sp(ss, source.bind_frame);
  const SkeletonPose tp(target, target.RestFrame());

  // Point pairs (source, target) per matched joint; the joint itself first.
  struct Pairs {
    std::vector<Eigen::Vector3d> a, b;
    bool one_bone = false;
    bool leaf = false;  // the second pair is the end sites
  };
  std::vector<Pairs> pairs(ns);
  double length_source = 0.0, length_target = 0.0;
  for (int j = 0; j < ns; ++j) {
    if (match[j] < 0) continue;
    const int k = match[j];
    Pairs& p = pairs[j];
    p.a.push_back(sp.origin[j]);
    p.b.push_back(tp.origin[k]);
    std::vector<int> descendants;
    MatchedDescendants(ss, match, j, &descendants);
    for (int d : descendants) {
      if (!IsAncestor(target, k, match[d])) continue;
      p.a.push_back(sp.origin[d]);
      p.b.push_back(tp.origin[match[d]]);
    }
    if (descendants.empty() && ss.joint(j).end_site && target.joint(k).end_site &&
        target.Children(k).empty()) {
      p.a.push_back(EndSitePosition(ss, sp.world_from_joint, j));
      p.b.push_back(EndSitePosition(target, tp.world_from_joint, k));
      p.leaf = true;
    }
    if (p.a.size() == 2) {
      const double la = (p.a[1] - p.a[0]).norm(), lb = (p.b[1] - p.b[0]).norm();
      p.one_bone = la >= options.min_bone_length_m && lb >= options.min_bone_length_m;
      if (p.one_bone && !p.leaf) {
        length_source += la;
        length_target += lb;
      }
    }
  }
  double g = options.girth_scale;
  if (g == 0.0) g = length_source > 0.0 ? length_target / length_source : 1.0;
  report.girth_scale = g;

  // Affine maps, parents first so that the rotation prior is ready.
  std::vector<JointMap> maps(ns);
  std::vector<int> owner(ns, -1);  // the matched joint whose map a joint's weights follow
  for (int j = 0; j < ns; ++j) {
    const int parent = ss.joint(j).parent;
    if (match[j] < 0) {
      owner[j] = parent >= 0 ? owner[parent] : -1;
      continue;
    }
    owner[j] = j;
    const Eigen::Matrix3d prior =
        parent >= 0 && owner[parent] >= 0 ? maps[owner[parent]].rotation : Eigen::Matrix3d::Identity();
    const Pairs& p = pairs[j];
    JointMap& map = maps[j];
    if (p.one_bone) {
      const Eigen::Vector3d va = p.a[1] - p.a[0], vb = p.b[1] - p.b[0];
      const Eigen::Vector3d d = va.normalized();
      // A leaf's end site is no measured joint (MakeHuman's toe bone is 2 cm, CMU's 6 cm): only
      // its direction is used there, with s = g.
      const double s = p.leaf && !options.stretch_leaves ? g : vb.norm() / va.norm();
      map.rotation = RotationBetweenDirections(va, vb);
      map.linear = map.rotation * (s * d * d.transpose() + g * (Eigen::Matrix3d::Identity() - d * d.transpose()));
      map.translation = p.b[0] - map.linear * p.a[0];
    } else {
      // min_t sum |g R a_i + t - b_i|^2  ->  t = mean(b) - g R mean(a).
      Eigen::Vector3d mean_a = Eigen::Vector3d::Zero(), mean_b = Eigen::Vector3d::Zero();
      for (std::size_t i = 0; i < p.a.size(); ++i) {
        mean_a += p.a[i];
        mean_b += p.b[i];
      }
      mean_a /= static_cast<double>(p.a.size());
      mean_b /= static_cast<double>(p.b.size());
      map.rotation = prior;
      map.linear = g * prior;
      map.translation = mean_b - map.linear * mean_a;
      for (std::size_t i = 0; i < p.a.size(); ++i) {
        const double residual = (map.linear * p.a[i] + map.translation - p.b[i]).norm();
        if (residual > report.max_branch_residual_m) {
          report.max_branch_residual_m = residual;
          report.max_branch_residual_joint = ss.joint(j).name;
        }
      }
    }
  }

  // Move the vertices and re-index the weights.
  BodyModel result;
  result.name = source.name + "_on_target";
  result.skeleton = target;
  result.bind_frame = target.RestFrame();
  result.layout = AllChannelsLayout(target);
  result.skin.triangles = source.skin.triangles;
  const SkinWeights& w = source.skin.weights;
  std::vector<bool> merged_reported(ns, false);
  std::vector<bool> target_weighted(target.NumJoints(), false);
  const int nv = source.skin.NumVertices();
  Eigen::MatrixXf blend = Eigen::MatrixXf::Zero(nv, ns);  // vertex x owner joint
  for (int v = 0; v < nv; ++v) {
    for (int e = w.offsets[v]; e < w.offsets[v + 1]; ++e) {
      const int j = w.joints[e];
      const int o = owner[j];
      if (o < 0)
        MARKERLESS_THROW(InvalidInputError,
                         "BindSkinToSkeleton: source joint '{}' has skin weight but neither it nor "
                         "an ancestor matches a target joint", ss.joint(j).name);
      if (o != j && !merged_reported[j]) {
        merged_reported[j] = true;
        report.merged_source_joints.push_back(ss.joint(j).name);
      }
      blend(v, o) += w.weights[e];
    }
  }
  // The skin weights of the result, re-indexed to target joints (owner j -> match[j]).
  auto add_weights = [&](const Eigen::MatrixXf& b, float min_weight) {
    std::vector<std::pair<int, float>> row;
    for (int v = 0; v < nv; ++v) {
      row.clear();
      const float total = b.row(v).sum();
      for (int j = 0; j < ns; ++j)
        if (b(v, j) > min_weight * total) row.emplace_back(match[j], b(v, j));
      std::sort(row.begin(), row.end());
      result.skin.weights.AddVertex(row);
    }
  };
  if (!options.smooth_skin_weights) add_weights(blend, 0.0f);
  SmoothRows(source.skin, options.smoothing_radius_m, &blend, &report.smoothing_iterations);
  // Smoothing leaves tiny weights everywhere near a transition: drop those under 1%.
  if (options.smooth_skin_weights) add_weights(blend, 0.01f);
  // x' = sum_j B_vj A_j(x) / sum_j B_vj.
  for (int v = 0; v < nv; ++v) {
    const Eigen::Vector3d x = source.skin.vertices[v].cast<double>();
    Eigen::Vector3d moved = Eigen::Vector3d::Zero();
    double total = 0.0;
    for (int j = 0; j < ns; ++j) {
      const double b = blend(v, j);
      if (b <= 0.0) continue;
      moved += b * (maps[j].linear * x + maps[j].translation);
      total += b;
    }
    result.skin.vertices.push_back((moved / total).cast<float>());
  }
  result.skin.weights.Normalize();
  if (options.max_influences > 0) {
    result.skin.weights.Prune(options.max_influences);
    result.skin.weights.Normalize();
  }
  // From the final weights: pruning may have removed a joint's last influence.
  for (const int k : result.skin.weights.joints) target_weighted[k] = true;
  for (int k = 0; k < target.NumJoints(); ++k)
    if (!target_weighted[k]) report.unweighted_target_joints.push_back(target.joint(k).name);
  result.Validate();
  return result;
}

// ---------------------------------------------------------------------------------------------

void AssignWeightsByDistance(const Skeleton& skeleton, const Eigen::Ref<const Eigen::VectorXd>& bind_frame,
                             SkinMesh* skin, const DistanceWeightOptions& options) {
  const std::string problem = options.Check();
  MARKERLESS_CHECK(problem.empty(), "DistanceWeightOptions: {}", problem);
  MARKERLESS_CHECK(skin != nullptr, "AssignWeightsByDistance: skin is null");
  MARKERLESS_CHECK(bind_frame.size() == skeleton.NumChannels(),
                   "AssignWeightsByDistance: frame has {} values, skeleton {} channels",
                   bind_frame.size(), skeleton.NumChannels());
  const int nj = skeleton.NumJoints();
  MARKERLESS_CHECK(nj > 0, "AssignWeightsByDistance: empty skeleton");
  const int nv = skin->NumVertices();
  for (int v = 0; v < nv; ++v)
    MARKERLESS_CHECK(skin->vertices[v].allFinite(), "skin vertex {} is not finite", v);
  for (int t = 0; t < skin->NumTriangles(); ++t)
    for (int k = 0; k < 3; ++k)
      MARKERLESS_CHECK(skin->triangles[t][k] >= 0 && skin->triangles[t][k] < nv,
                       "triangle {} names vertex {} of a {}-vertex mesh", t, skin->triangles[t][k], nv);

  // Bone segments (world): joint origin -> each tip.
  JointTransforms world_from_joint;
  ComputeJointTransforms(skeleton, bind_frame, &world_from_joint);
  struct Segment {
    int joint;
    Eigen::Vector3d start, end;
  };
  std::vector<Segment> segments;
  for (int j = 0; j < nj; ++j) {
    const Eigen::Vector3d origin = world_from_joint[j].translation();
    const std::vector<Eigen::Vector3d> tips = skeleton.BoneTips(j);
    if (tips.empty()) segments.push_back({j, origin, origin});
    for (const Eigen::Vector3d& tip : tips) segments.push_back({j, origin, world_from_joint[j] * tip});
  }

  // Area-weighted vertex normals.
  std::vector<Eigen::Vector3d> normals(nv, Eigen::Vector3d::Zero());
  if (options.use_normals) {
    normals = AreaWeightedVertexNormalSums(skin->vertices, skin->triangles);
    for (Eigen::Vector3d& n : normals)
      if (n.norm() > 0.0) n.normalize();
  }

  SkinWeights weights;
  weights.offsets.reserve(nv + 1);
  std::vector<double> distance(nj);
  std::vector<bool> facing(nj);
  std::vector<std::pair<int, float>> row;
  std::vector<std::pair<double, int>> candidates;
  for (int v = 0; v < nv; ++v) {
    const Eigen::Vector3d x = skin->vertices[v].cast<double>();
    std::fill(distance.begin(), distance.end(), std::numeric_limits<double>::infinity());
    std::fill(facing.begin(), facing.end(), false);
    for (const Segment& s : segments) {
      // Closest point q = start + u (end - start), u in [0, 1].
      const Eigen::Vector3d e = s.end - s.start;
      const double len2 = e.squaredNorm();
      const double u = len2 > 0.0 ? std::clamp((x - s.start).dot(e) / len2, 0.0, 1.0) : 0.0;
      const Eigen::Vector3d q = s.start + u * e;
      const double d = (x - q).norm();
      if (d < distance[s.joint]) {
        distance[s.joint] = d;
        facing[s.joint] = normals[v].dot(x - q) >= options.min_facing_cosine * d;
      }
    }
    bool any_facing = false;
    for (int j = 0; j < nj; ++j) any_facing = any_facing || facing[j];
    double d_min = std::numeric_limits<double>::infinity();
    for (int j = 0; j < nj; ++j)
      if (facing[j] || !any_facing) d_min = std::min(d_min, distance[j]);
    candidates.clear();
    for (int j = 0; j < nj; ++j) {
      if (any_facing && !facing[j]) continue;
      if (distance[j] > d_min + options.cutoff_m) continue;
      const double r = (distance[j] - d_min) / options.falloff_m;
      candidates.emplace_back(std::exp(-r * r), j);
    }
    std::sort(candidates.begin(), candidates.end(), [](const auto& a, const auto& b) {
      return a.first > b.first || (a.first == b.first && a.second < b.second);
    });
    if (static_cast<int>(candidates.size()) > options.max_influences)
      candidates.resize(options.max_influences);
    row.clear();
    for (const auto& [weight, joint] : candidates) row.emplace_back(joint, static_cast<float>(weight));
    std::sort(row.begin(), row.end());
    weights.AddVertex(row);
  }
  weights.Normalize();
  skin->weights = std::move(weights);
}

}  // namespace markerless
