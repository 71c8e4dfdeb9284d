#include "markerless/body/body_builders.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <string_view>
#include <unordered_map>

#include "markerless/body/dof_layout.h"
#include "markerless/body/joint_map.h"
#include "markerless/body/kinematics.h"
#include "markerless/util/error.h"
#include "markerless/util/strings.h"

namespace markerless {

namespace {

constexpr double kReferenceHeight = 1.75;  // [m] the stature BodyPartRadii are given for
constexpr double kMinBoneLength = 1e-6;    // [m]

bool Contains(const std::string& text, std::initializer_list<const char*> words) {
  for (const char* word : words)
    if (text.find(word) != std::string::npos) return true;
  return false;
}

// Canonical H-Anim names (joint_map.h) to the part whose bones start there.
std::optional<BodyPart> PartFromCanonical(const std::string& name) {
  const std::string n = ToLowerAscii(name);
  if (Contains(n, {"humanoid_root", "sacroiliac"})) return BodyPart::kPelvis;
  if (n.size() >= 3 && n.rfind("vl", 0) == 0 && std::isdigit(n[2])) return BodyPart::kTorso;
  if (n.size() >= 3 && n.rfind("vt", 0) == 0 && std::isdigit(n[2])) return BodyPart::kChest;
  if (n.size() >= 3 && n.rfind("vc", 0) == 0 && std::isdigit(n[2])) return BodyPart::kNeck;
  if (Contains(n, {"skull"})) return BodyPart::kHead;
  if (Contains(n, {"_hip"})) return BodyPart::kThigh;
  if (Contains(n, {"knee"})) return BodyPart::kShank;
  if (Contains(n, {"ankle", "talocrural", "subtalar", "midtarsal"})) return BodyPart::kFoot;
  if (Contains(n, {"tars", "toe"})) return BodyPart::kToes;
  if (Contains(n, {"clavicular"})) return BodyPart::kClavicle;
  if (Contains(n, {"_shoulder"})) return BodyPart::kUpperArm;
  if (Contains(n, {"elbow"})) return BodyPart::kForearm;
  if (Contains(n, {"carpometacarpal", "metacarpophalangeal", "phalangeal"}))
    return BodyPart::kFingers;
  if (Contains(n, {"wrist", "carpal"})) return BodyPart::kHand;
  return std::nullopt;
}

// Keywords of common joint names (CMU ASF/BVH, MakeHuman, Mixamo-like) for skeletons the
// canonical table does not map.
BodyPart PartFromName(const std::string& name) {
  const std::string n = ToLowerAscii(name);
  if (Contains(n, {"finger", "thumb", "index", "middle", "ring", "pinky", "phalan"}))
    return BodyPart::kFingers;
  if (Contains(n, {"hipjoint"})) return BodyPart::kPelvis;
  if (Contains(n, {"toe"})) return BodyPart::kToes;
  if (Contains(n, {"foot", "ankle"})) return BodyPart::kFoot;
  if (Contains(n, {"upleg", "upperleg", "femur", "thigh"})) return BodyPart::kThigh;
  if (Contains(n, {"tibia", "shin", "calf", "knee", "leg"})) return BodyPart::kShank;
  if (Contains(n, {"hand", "wrist", "carpal"})) return BodyPart::kHand;
  if (Contains(n, {"forearm", "radius", "ulna", "lowerarm", "elbow"})) return BodyPart::kForearm;
  if (Contains(n, {"humerus", "upperarm", "arm"})) return BodyPart::kUpperArm;
  if (Contains(n, {"clavicle", "collar", "shoulder"})) return BodyPart::kClavicle;
  if (Contains(n, {"neck"})) return BodyPart::kNeck;
  if (Contains(n, {"head", "skull"})) return BodyPart::kHead;
  if (Contains(n, {"thorax", "chest"})) return BodyPart::kChest;
  if (Contains(n, {"spine", "back", "abdomen", "torso", "lumbar"}))
    return BodyPart::kTorso;
  if (Contains(n, {"root", "hips", "pelvis"})) return BodyPart::kPelvis;
  return BodyPart::kUnknown;
}

const BoneRadius* PartRadius(const BodyPartRadii& radii, BodyPart part) {
  switch (part) {
    case BodyPart::kPelvis: return &radii.pelvis;
    case BodyPart::kTorso: return &radii.torso;
    case BodyPart::kChest: return &radii.chest;
    case BodyPart::kNeck: return &radii.neck;
    case BodyPart::kClavicle: return &radii.clavicle;
    case BodyPart::kUpperArm: return &radii.upper_arm;
    case BodyPart::kForearm: return &radii.forearm;
    case BodyPart::kHand: return &radii.hand;
    case BodyPart::kFingers: return &radii.fingers;
    case BodyPart::kThigh: return &radii.thigh;
    case BodyPart::kShank: return &radii.shank;
    case BodyPart::kFoot: return &radii.foot;
    case BodyPart::kToes: return &radii.toes;
    case BodyPart::kHead:
    case BodyPart::kUnknown: return nullptr;
  }
  return nullptr;
}

bool Positive(double x) { return std::isfinite(x) && x > 0.0; }

// Unit vectors e1, e2 with (e1, e2, axis) right-handed: e1 x e2 = axis.
void PerpendicularBasis(const Eigen::Vector3d& axis, Eigen::Vector3d* e1, Eigen::Vector3d* e2) {
  Eigen::Index smallest;
  axis.cwiseAbs().minCoeff(&smallest);
  *e1 = axis.cross(Eigen::Vector3d::Unit(smallest)).normalized();
  *e2 = axis.cross(*e1);
}

void FinishBody(const Skeleton& skeleton, BodyModel* body) {
  body->skeleton = skeleton;
  body->bind_frame = skeleton.RestFrame();
  body->layout = AllChannelsLayout(skeleton);
  body->skin.weights.Normalize();
  body->Validate();
}

// --- Signed distance of the procedural body ------------------------------------------------

// Signed distance to the round cone = convex hull of the spheres (a, ra) and (b, rb).
// In the plane of the axis, with x along u = (b - a)/L and y the distance from the axis, the side
// line touches both spheres with outward normal n = (s, c), s = (ra - rb)/L, c = sqrt(1 - s^2);
// t = x c - y s is the position along that line (0 at sphere a's tangent point, L c at b's).
double RoundConeDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                         const Eigen::Vector3d& b, double ra, double rb) {
  const Eigen::Vector3d ba = b - a;
  const double length = ba.norm();
  const Eigen::Vector3d pa = p - a;
  if (length < kMinBoneLength) return pa.norm() - std::max(ra, rb);
  const double s = (ra - rb) / length;
  if (std::abs(s) >= 1.0) return std::min(pa.norm() - ra, (p - b).norm() - rb);
  const Eigen::Vector3d u = ba / length;
  const double x = pa.dot(u);
  const double y = std::sqrt(std::max(pa.squaredNorm() - x * x, 0.0));
  const double c = std::sqrt(1.0 - s * s);
  const double t = x * c - y * s;
  if (t < 0.0) return pa.norm() - ra;
  if (t > length * c) return (p - b).norm() - rb;
  return x * s + y * c - ra;
}

// The distance primitive of one bone (heads: a capsule spanning the ellipsoid's extent).
struct BonePrimitive {
  int joint = -1;
  Eigen::Vector3d a, b;
  double ra = 0.0, rb = 0.0;
  Eigen::Vector3d box_min, box_max;  // bound of the region where it can change f
  double Distance(const Eigen::Vector3d& p) const { return RoundConeDistance(p, a, b, ra, rb); }
};

std::vector<BonePrimitive> MakePrimitives(const std::vector<BoneSegment>& segments,
                                          double margin) {
  std::vector<BonePrimitive> primitives;
  for (const BoneSegment& segment : segments) {
    BonePrimitive primitive;
    primitive.joint = segment.joint;
    if (segment.head_half_length > 0.0) {
      const Eigen::Vector3d centre = 0.5 * (segment.start + segment.end);
      const Eigen::Vector3d axis = (segment.end - segment.start).normalized();
      const double half = std::max(segment.head_half_length - segment.start_radius, 0.0);
      primitive.a = centre - half * axis;
      primitive.b = centre + half * axis;
    } else {
      primitive.a = segment.start;
      primitive.b = segment.end;
    }
    primitive.ra = segment.start_radius;
    primitive.rb = segment.end_radius;
    const double reach = std::max(primitive.ra, primitive.rb) + margin;
    primitive.box_min = primitive.a.cwiseMin(primitive.b).array() - reach;
    primitive.box_max = primitive.a.cwiseMax(primitive.b).array() + reach;
    primitives.push_back(primitive);
  }
  return primitives;
}

// Polynomial smooth minimum (C1): min(a, b) - h^2 k / 4, h = max(k - |a - b|, 0) / k.
double SmoothMin(double a, double b, double k) {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

// --- Marching cubes with a table derived from face rules ----------------------------------
//
// Corner c of a cell is at offset (c & 1, (c >> 1) & 1, (c >> 2) & 1); "inside" means f < 0.
// On each face the surface crosses the edges whose corners differ; seen from outside the cell
// (face normal m), every crossing segment runs from an edge entering the inside region to an
// edge leaving it (going counter-clockwise), so the outside lies to its left (m x d points to
// the outside corners). Faces with four crossings cut off their inside corners. A face's
// segments depend only on its own corners, and the neighbouring cell traverses them in the
// opposite direction, so the cells' surfaces join into a closed, consistently oriented
// 2-manifold. In a cell the segments chain into loops, each triangulated as a fan; a loop
// traversed this way has the outside on the side its right-hand normal points to.

struct CubeEdge {
  int corner_a, corner_b;  // corner_b = corner_a + (1 << axis)
  int axis;
};

struct MarchingCubesTable {
  std::array<CubeEdge, 12> edges;
  std::array<std::vector<std::vector<int>>, 256> loops;  // per case: loops of edge indices
};

const MarchingCubesTable& GetMarchingCubesTable() {
  static const MarchingCubesTable table = [] {
    MarchingCubesTable t;
    int edge_index[8][8];
    int count = 0;
    for (int axis = 0; axis < 3; ++axis)
      for (int c = 0; c < 8; ++c)
        if (!(c & (1 << axis))) {
          t.edges[count] = {c, c | (1 << axis), axis};
          edge_index[c][c | (1 << axis)] = edge_index[c | (1 << axis)][c] = count;
          ++count;
        }
    // Faces: corners counter-clockwise seen from outside.
    std::vector<std::array<int, 4>> faces;
    for (int axis = 0; axis < 3; ++axis) {
      const int b = (axis + 1) % 3, c = (axis + 2) % 3;  // e_b x e_c = e_axis
      for (int side = 0; side < 2; ++side) {
        auto corner = [&](int ub, int uc) { return (side << axis) | (ub << b) | (uc << c); };
        if (side == 1)
          faces.push_back({corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)});
        else
          faces.push_back({corner(0, 0), corner(0, 1), corner(1, 1), corner(1, 0)});
      }
    }
    for (int cube_case = 0; cube_case < 256; ++cube_case) {
      auto inside = [&](int corner) { return (cube_case >> corner) & 1; };
      std::array<int, 12> next;
      next.fill(-1);
      std::array<int, 12> incoming{};
      for (const auto& q : faces) {
        int num_crossings = 0;
        for (int k = 0; k < 4; ++k) num_crossings += inside(q[k]) != inside(q[(k + 1) % 4]);
        for (int k = 0; k < 4; ++k) {
          const int previous = (k + 3) % 4;
          const int enter = edge_index[q[previous]][q[k]];  // edge q_{k-1} -> q_k
          if (!(inside(q[k]) && !inside(q[previous]))) continue;  // q_k inside, entered here
          int leave = -1;
          if (num_crossings == 4) {
            leave = edge_index[q[k]][q[(k + 1) % 4]];  // cut off the inside corner q_k
          } else {
            // Leave at the first in -> out edge counter-clockwise from q_k.
            for (int step = 0; step < 4; ++step) {
              const int from = q[(k + step) % 4], to = q[(k + step + 1) % 4];
              if (inside(from) && !inside(to)) {
                leave = edge_index[from][to];
                break;
              }
            }
          }
          if (next[enter] != -1 || leave < 0) throw std::logic_error("marching cubes table");
          next[enter] = leave;
          ++incoming[leave];
        }
      }
      std::array<bool, 12> visited{};
      for (int e = 0; e < 12; ++e) {
        if (next[e] < 0 || visited[e]) continue;
        std::vector<int> loop;
        for (int at = e; !visited[at]; at = next[at]) {
          if (next[at] < 0 || incoming[at] != 1) throw std::logic_error("marching cubes loop");
          visited[at] = true;
          loop.push_back(at);
        }
        t.loops[cube_case].push_back(std::move(loop));
      }
    }
    return t;
  }();
  return table;
}

struct ImplicitGrid {
  Eigen::Vector3d origin;  // position of grid point (0, 0, 0) [m]
  double spacing = 0.0;    // [m]
  int nx = 0, ny = 0, nz = 0;
  std::vector<float> values;  // f at grid points, x fastest

  std::int64_t Index(int x, int y, int z) const {
    return (static_cast<std::int64_t>(z) * ny + y) * nx + x;
  }
  Eigen::Vector3d Point(int x, int y, int z) const {
    return origin + spacing * Eigen::Vector3d(x, y, z);
  }
};

// Triangulates {f < 0}; the grid's boundary points must be outside (f >= 0).
void MarchingCubes(const ImplicitGrid& grid, std::vector<Eigen::Vector3f>* vertices,
                   std::vector<Eigen::Vector3i>* triangles) {
  const MarchingCubesTable& table = GetMarchingCubesTable();
  std::unordered_map<std::int64_t, int> vertex_of_edge;
  auto edge_vertex = [&](int x, int y, int z, int axis) {
    const std::int64_t key = grid.Index(x, y, z) * 3 + axis;
    const auto [it, inserted] = vertex_of_edge.emplace(key, static_cast<int>(vertices->size()));
    if (inserted) {
      const int x1 = x + (axis == 0), y1 = y + (axis == 1), z1 = z + (axis == 2);
      const double f0 = grid.values[grid.Index(x, y, z)];
      const double f1 = grid.values[grid.Index(x1, y1, z1)];
      // Linear interpolation of the crossing, kept off the end points (no coincident vertices).
      const double t = std::clamp(f0 / (f0 - f1), 0.02, 0.98);
      vertices->push_back(
          ((1.0 - t) * grid.Point(x, y, z) + t * grid.Point(x1, y1, z1)).cast<float>());
    }
    return it->second;
  };
  for (int z = 0; z + 1 < grid.nz; ++z)
    for (int y = 0; y + 1 < grid.ny; ++y)
      for (int x = 0; x + 1 < grid.nx; ++x) {
        int cube_case = 0;
        for (int c = 0; c < 8; ++c)
          if (grid.values[grid.Index(x + (c & 1), y + ((c >> 1) & 1), z + ((c >> 2) & 1))] < 0.0f)
            cube_case |= 1 << c;
        if (cube_case == 0 || cube_case == 255) continue;
        for (const std::vector<int>& loop : table.loops[cube_case]) {
          int ids[12];
          for (std::size_t k = 0; k < loop.size(); ++k) {
            const CubeEdge& edge = table.edges[loop[k]];
            const int c = edge.corner_a;
            ids[k] = edge_vertex(x + (c & 1), y + ((c >> 1) & 1), z + ((c >> 2) & 1), edge.axis);
          }
          for (std::size_t k = 1; k + 1 < loop.size(); ++k)
            triangles->emplace_back(ids[0], ids[k], ids[k + 1]);
        }
      }
}

}  // namespace

const char* BodyPartName(BodyPart part) {
  switch (part) {
    case BodyPart::kPelvis: return "pelvis";
    case BodyPart::kTorso: return "torso";
    case BodyPart::kChest: return "chest";
    case BodyPart::kNeck: return "neck";
    case BodyPart::kHead: return "head";
    case BodyPart::kClavicle: return "clavicle";
    case BodyPart::kUpperArm: return "upper_arm";
    case BodyPart::kForearm: return "forearm";
    case BodyPart::kHand: return "hand";
    case BodyPart::kFingers: return "fingers";
    case BodyPart::kThigh: return "thigh";
    case BodyPart::kShank: return "shank";
    case BodyPart::kFoot: return "foot";
    case BodyPart::kToes: return "toes";
    case BodyPart::kUnknown: return "unknown";
  }
  return "unknown";
}

BodyPart BodyPartOfJoint(const Skeleton& skeleton, int joint) {
  if (const std::optional<std::string> canonical = CanonicalJointName(skeleton, joint))
    if (const std::optional<BodyPart> part = PartFromCanonical(*canonical)) return *part;
  return PartFromName(skeleton.joint(joint).name);
}

bool BodyPartRadii::Check() const {
  for (const BoneRadius* r : {&pelvis, &torso, &chest, &neck, &clavicle, &upper_arm, &forearm, &hand,
                              &fingers, &thigh, &shank, &foot, &toes})
    if (!Positive(r->start) || !Positive(r->end)) return false;
  return Positive(head) && Positive(unknown_per_length) && Positive(unknown_min) &&
         Positive(unknown_max) && unknown_min <= unknown_max;
}

double SkeletonHeight(const Skeleton& skeleton) {
  JointTransforms world_from_joint;
  ComputeJointTransforms(skeleton, skeleton.RestFrame(), &world_from_joint);
  Eigen::Vector3d low = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d high = -low;
  for (int j = 0; j < skeleton.NumJoints(); ++j) {
    const Eigen::Vector3d origin = world_from_joint[j].translation();
    for (const Eigen::Vector3d& p : {origin, EndSitePosition(skeleton, world_from_joint, j)}) {
      low = low.cwiseMin(p);
      high = high.cwiseMax(p);
    }
  }
  return skeleton.NumJoints() == 0 ? 0.0 : (high - low).maxCoeff();
}

std::vector<BoneSegment> MakeBoneSegments(const Skeleton& skeleton, const BodyPartRadii& radii,
                                          double height_m) {
  MARKERLESS_CHECK(radii.Check(), "body part radii must be finite and positive");
  const double height = height_m > 0.0 ? height_m : SkeletonHeight(skeleton);
  MARKERLESS_CHECK(std::isfinite(height) && height > 0.0, "skeleton height {} m is not positive",
                   height);
  const double scale = height / kReferenceHeight;
  JointTransforms world_from_joint;
  ComputeJointTransforms(skeleton, skeleton.RestFrame(), &world_from_joint);
  std::vector<BoneSegment> segments;
  for (int j = 0; j < skeleton.NumJoints(); ++j) {
    const BodyPart part = BodyPartOfJoint(skeleton, j);
    std::vector<Eigen::Vector3d> tips;
    for (const Eigen::Vector3d& tip : skeleton.BoneTips(j)) {
      if (tip.norm() < kMinBoneLength) continue;
      const bool duplicate = std::any_of(tips.begin(), tips.end(), [&](const Eigen::Vector3d& t) {
        return (t - tip).norm() < kMinBoneLength;
      });
      if (!duplicate) tips.push_back(tip);
    }
    for (const Eigen::Vector3d& tip : tips) {
      BoneSegment segment;
      segment.joint = j;
      segment.part = part;
      segment.start = world_from_joint[j].translation();
      segment.end = world_from_joint[j] * tip;
      const double length = tip.norm();
      if (part == BodyPart::kHead) {
        segment.start_radius = segment.end_radius = radii.head * scale;
        segment.head_half_length = std::max(0.55 * length, segment.start_radius);
      } else if (const BoneRadius* r = PartRadius(radii, part)) {
        segment.start_radius = r->start * scale;
        segment.end_radius = r->end * scale;
      } else {
        segment.start_radius = segment.end_radius =
            std::clamp(radii.unknown_per_length * length, radii.unknown_min * scale,
                       radii.unknown_max * scale);
      }
      segments.push_back(segment);
    }
  }
  return segments;
}

bool CylinderBodyOptions::Check() const {
  return radii.Check() && std::isfinite(height_m) && sides >= 3 && head_rings >= 2;
}

BodyModel MakeCylinderBody(const Skeleton& skeleton, const CylinderBodyOptions& options) {
  MARKERLESS_CHECK(options.Check(),
                   "bad cylinder body options (sides {} >= 3, head_rings {} >= 2, height {}, "
                   "positive radii)",
                   options.sides, options.head_rings, options.height_m);
  const std::vector<BoneSegment> segments =
      MakeBoneSegments(skeleton, options.radii, options.height_m);
  MARKERLESS_CHECK(!segments.empty(), "skeleton of {} joints has no bone of non-zero length",
                   skeleton.NumJoints());
  BodyModel body;
  body.name = "cylinder";
  SkinMesh& mesh = body.skin;
  const int n = options.sides;
  auto add_vertex = [&](const Eigen::Vector3d& p, int joint) {
    mesh.vertices.push_back(p.cast<float>());
    mesh.weights.AddVertex({{joint, 1.0f}});
    return mesh.NumVertices() - 1;
  };
  // A ring of n vertices around `centre`, counter-clockwise about the bone axis.
  auto add_ring = [&](const Eigen::Vector3d& centre, const Eigen::Vector3d& e1,
                      const Eigen::Vector3d& e2, double radius, int joint) {
    const int first = mesh.NumVertices();
    for (int i = 0; i < n; ++i) {
      const double angle = 2.0 * std::numbers::pi * i / n;
      add_vertex(centre + radius * (std::cos(angle) * e1 + std::sin(angle) * e2), joint);
    }
    return first;
  };
  // Side quads (lower[i], lower[i+1], upper[i+1], upper[i]): outward for rings counter-clockwise
  // about an axis pointing from lower to upper.
  auto connect_rings = [&](int lower, int upper) {
    for (int i = 0; i < n; ++i) {
      const int k = (i + 1) % n;
      mesh.triangles.emplace_back(lower + i, lower + k, upper + k);
      mesh.triangles.emplace_back(lower + i, upper + k, upper + i);
    }
  };
  // A fan closing a ring; `facing_axis` when its outward normal is +axis.
  auto fan = [&](int pole, int ring, bool facing_axis) {
    for (int i = 0; i < n; ++i) {
      const int k = (i + 1) % n;
      if (facing_axis)
        mesh.triangles.emplace_back(pole, ring + i, ring + k);
      else
        mesh.triangles.emplace_back(pole, ring + k, ring + i);
    }
  };
  for (const BoneSegment& segment : segments) {
    const Eigen::Vector3d axis = (segment.end - segment.start).normalized();
    Eigen::Vector3d e1, e2;
    PerpendicularBasis(axis, &e1, &e2);
    if (segment.head_half_length > 0.0) {
      // Ellipsoid: latitude rings from the start-side pole to the end-side pole.
      const Eigen::Vector3d centre = 0.5 * (segment.start + segment.end);
      const double along = segment.head_half_length, across = segment.start_radius;
      const int rings = options.head_rings;
      const int bottom = add_vertex(centre - along * axis, segment.joint);
      std::vector<int> ring_start;
      for (int k = 1; k < rings; ++k) {
        const double polar = std::numbers::pi * k / rings;
        ring_start.push_back(add_ring(centre - along * std::cos(polar) * axis, e1, e2,
                                      across * std::sin(polar), segment.joint));
      }
      const int top = add_vertex(centre + along * axis, segment.joint);
      fan(bottom, ring_start.front(), false);
      for (std::size_t k = 0; k + 1 < ring_start.size(); ++k)
        connect_rings(ring_start[k], ring_start[k + 1]);
      fan(top, ring_start.back(), true);
      continue;
    }
    const int lower = add_ring(segment.start, e1, e2, segment.start_radius, segment.joint);
    const int upper = add_ring(segment.end, e1, e2, segment.end_radius, segment.joint);
    connect_rings(lower, upper);
    if (options.caps) {
      fan(add_vertex(segment.start, segment.joint), lower, false);
      fan(add_vertex(segment.end, segment.joint), upper, true);
    }
  }
  FinishBody(skeleton, &body);
  return body;
}

bool ProceduralBodyOptions::Check() const {
  return Positive(voxel_size_m) && radii.Check() && std::isfinite(height_m) &&
         Positive(blend_radius_m) && Positive(weight_falloff_m) && max_influences >= 1 &&
         weight_joint_hops >= 0 && std::isfinite(weight_blur_radius_m) &&
         weight_blur_radius_m >= 0.0 && std::isfinite(weight_falloff_per_radius) &&
         weight_falloff_per_radius >= 0.0;
}

BodyModel MakeProceduralBody(const Skeleton& skeleton, const ProceduralBodyOptions& options) {
  MARKERLESS_CHECK(options.Check(),
                   "bad procedural body options (voxel {} m, blend {} m, falloff {} m, "
                   "max_influences {}, joint hops {})",
                   options.voxel_size_m, options.blend_radius_m, options.weight_falloff_m,
                   options.max_influences, options.weight_joint_hops);
  const double height = options.height_m > 0.0 ? options.height_m : SkeletonHeight(skeleton);
  const std::vector<BoneSegment> segments = MakeBoneSegments(skeleton, options.radii, height);
  MARKERLESS_CHECK(!segments.empty(), "skeleton of {} joints has no bone of non-zero length",
                   skeleton.NumJoints());
  const double scale = height / kReferenceHeight;
  const double k = options.blend_radius_m * scale;
  const double h = options.voxel_size_m;
  const std::vector<BonePrimitive> primitives = MakePrimitives(segments, k + 2.0 * h);

  // Sample f on a grid two cells larger than every primitive's reach (boundary outside).
  ImplicitGrid grid;
  grid.spacing = h;
  Eigen::Vector3d low = primitives[0].box_min, high = primitives[0].box_max;
  for (const BonePrimitive& p : primitives) {
    low = low.cwiseMin(p.box_min);
    high = high.cwiseMax(p.box_max);
  }
  grid.origin = low.array() - h;
  const Eigen::Vector3d extent = high - low;
  grid.nx = static_cast<int>(std::ceil(extent.x() / h)) + 3;
  grid.ny = static_cast<int>(std::ceil(extent.y() / h)) + 3;
  grid.nz = static_cast<int>(std::ceil(extent.z() / h)) + 3;
  const double num_points = static_cast<double>(grid.nx) * grid.ny * grid.nz;
  MARKERLESS_CHECK(num_points < 4e8, "a {} m voxel grid of {}x{}x{} points is too large", h,
                   grid.nx, grid.ny, grid.nz);
  grid.values.assign(static_cast<std::size_t>(num_points), 0.0f);
  const float far_outside = static_cast<float>(k + 2.0 * h);
  std::vector<int> near;
  for (int z = 0; z < grid.nz; ++z)
    for (int y = 0; y < grid.ny; ++y) {
      // Primitives whose box meets this row of points.
      const Eigen::Vector3d row = grid.Point(0, y, z);
      near.clear();
      for (int b = 0; b < static_cast<int>(primitives.size()); ++b) {
        const BonePrimitive& p = primitives[b];
        if (row.y() >= p.box_min.y() && row.y() <= p.box_max.y() && row.z() >= p.box_min.z() &&
            row.z() <= p.box_max.z())
          near.push_back(b);
      }
      for (int x = 0; x < grid.nx; ++x) {
        const Eigen::Vector3d point = grid.Point(x, y, z);
        double f = far_outside;
        bool any = false;
        for (int b : near) {
          const BonePrimitive& p = primitives[b];
          if (point.x() < p.box_min.x() || point.x() > p.box_max.x()) continue;
          const double d = p.Distance(point);
          f = any ? SmoothMin(f, d, k) : d;
          any = true;
        }
        grid.values[grid.Index(x, y, z)] = static_cast<float>(std::min(f, double{far_outside}));
      }
    }

  BodyModel body;
  body.name = "procedural";
  SkinMesh& mesh = body.skin;
  MarchingCubes(grid, &mesh.vertices, &mesh.triangles);
  MARKERLESS_CHECK(!mesh.triangles.empty(), "the procedural surface is empty (voxel {} m)", h);

  // Skin weights (dense, per vertex): with x_b = (d_b - d_min) / falloff and phi(x) =
  // (1 - x)^2 on [0, 1), 0 beyond, bone b gives its joint
  //   w_b = phi(x_b) * max(phi(x_b), max over bones a whose joint is within weight_joint_hops
  //                                   tree edges of b's joint of phi(x_a)),
  // i.e. full weight near a bone of a nearby joint (the nearest bone has phi = 1), but a
  // joint far along the tree (the other thigh across the crotch, the head seen from the
  // thorax) only its squared, quickly vanishing weight. Every term is continuous in the
  // vertex position, so posing tears nothing. A joint takes the largest w_b of its bones.
  const int num_vertices = mesh.NumVertices();
  const int num_joints = skeleton.NumJoints();
  const double falloff = options.weight_falloff_m * scale;
  const int num_bones = static_cast<int>(primitives.size());
  std::vector<int> depth(num_joints, 0);
  for (int j = 1; j < num_joints; ++j) depth[j] = depth[skeleton.joint(j).parent] + 1;
  auto hops = [&](int a, int b) {
    int n = 0;
    while (a != b) {
      if (depth[a] >= depth[b]) a = skeleton.joint(a).parent; else b = skeleton.joint(b).parent;
      ++n;
    }
    return n;
  };
  std::vector<char> near_bones(static_cast<std::size_t>(num_bones) * num_bones);
  for (int a = 0; a < num_bones; ++a)
    for (int b = 0; b < num_bones; ++b)
      near_bones[a * num_bones + b] =
          hops(primitives[a].joint, primitives[b].joint) <= options.weight_joint_hops;
  // A joint without channels moves exactly like its parent (same skinning matrix), so its bones
  // weight the nearest ancestor that has channels (or the root): fewer influences to prune.
  std::vector<int> moving_joint(num_joints);
  for (int j = 0; j < num_joints; ++j)
    moving_joint[j] = skeleton.joint(j).channels.empty() && j > 0
                          ? moving_joint[skeleton.joint(j).parent]
                          : j;
  std::vector<double> bone_falloff(num_bones);
  for (int b = 0; b < num_bones; ++b)
    bone_falloff[b] = std::max(falloff, options.weight_falloff_per_radius * 0.5 *
                                            (primitives[b].ra + primitives[b].rb));
  std::vector<float> dense(static_cast<std::size_t>(num_vertices) * num_joints, 0.0f);
  std::vector<double> phi(num_bones);
  for (int v = 0; v < num_vertices; ++v) {
    const Eigen::Vector3d p = mesh.vertices[v].cast<double>();
    double nearest = std::numeric_limits<double>::infinity();
    for (int b = 0; b < num_bones; ++b) {
      phi[b] = primitives[b].Distance(p);
      nearest = std::min(nearest, phi[b]);
    }
    for (int b = 0; b < num_bones; ++b) {
      const double x = (phi[b] - nearest) / bone_falloff[b];
      phi[b] = x < 1.0 ? (1.0 - x) * (1.0 - x) : 0.0;
    }
    float* row = &dense[static_cast<std::size_t>(v) * num_joints];
    for (int b = 0; b < num_bones; ++b) {
      if (phi[b] == 0.0) continue;
      double anchor = phi[b];
      for (int a = 0; a < num_bones; ++a)
        if (near_bones[a * num_bones + b]) anchor = std::max(anchor, phi[a]);
      const int joint = moving_joint[primitives[b].joint];
      row[joint] = std::max(row[joint], static_cast<float>(phi[b] * anchor));
    }
  }
  // Spatial blur of the weight field over the surface points (not the mesh graph, whose edges
  // vary in length): w(v) <- sum_u K(|u - v|) w(u) / sum_u K, K(r) = (1 - r^2 / rho^2)^2 for
  // r < rho. Bounds the weights' gradient where several bones' bands overlap.
  const double rho = options.weight_blur_radius_m * scale;
  if (rho > 0.0) {
    std::unordered_map<std::int64_t, std::vector<int>> cells;
    auto cell_of = [&](const Eigen::Vector3f& p) {
      return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / rho)),
                             static_cast<int>(std::floor(p.y() / rho)),
                             static_cast<int>(std::floor(p.z() / rho)));
    };
    auto key = [](const Eigen::Vector3i& c) {
      return (static_cast<std::int64_t>(c.x() + (1 << 20)) << 42) |
             (static_cast<std::int64_t>(c.y() + (1 << 20)) << 21) |
             static_cast<std::int64_t>(c.z() + (1 << 20));
    };
    for (int v = 0; v < num_vertices; ++v) cells[key(cell_of(mesh.vertices[v]))].push_back(v);
    std::vector<float> blurred(dense.size(), 0.0f);
    for (int v = 0; v < num_vertices; ++v) {
      const Eigen::Vector3i c = cell_of(mesh.vertices[v]);
      float* out = &blurred[static_cast<std::size_t>(v) * num_joints];
      double total = 0.0;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const auto it = cells.find(key(c + Eigen::Vector3i(dx, dy, dz)));
            if (it == cells.end()) continue;
            for (int u : it->second) {
              const double r2 = (mesh.vertices[u] - mesh.vertices[v]).squaredNorm() / (rho * rho);
              if (r2 >= 1.0) continue;
              const float kernel = static_cast<float>((1.0 - r2) * (1.0 - r2));
              total += kernel;
              const float* in = &dense[static_cast<std::size_t>(u) * num_joints];
              for (int j = 0; j < num_joints; ++j) out[j] += kernel * in[j];
            }
          }
      for (int j = 0; j < num_joints; ++j) out[j] = static_cast<float>(out[j] / total);
    }
    dense.swap(blurred);
  }
  // Keep the max_influences largest weights minus the next one (w_k - w_(K+1)): unlike plain
  // truncation this is continuous where two weights swap ranks, so posing does not tear.
  std::vector<std::pair<int, float>> influences;
  for (int v = 0; v < num_vertices; ++v) {
    influences.clear();
    const float* row = &dense[static_cast<std::size_t>(v) * num_joints];
    for (int j = 0; j < num_joints; ++j)
      if (row[j] > 0.0f) influences.emplace_back(j, row[j]);
    std::sort(influences.begin(), influences.end(),
              [](const auto& a, const auto& b) { return a.second > b.second; });
    if (static_cast<int>(influences.size()) > options.max_influences) {
      const float next = influences[options.max_influences].second;
      influences.resize(options.max_influences);
      for (auto& influence : influences) influence.second -= next;
      if (influences[0].second <= 0.0f) influences.resize(1), influences[0].second = 1.0f;
    }
    mesh.weights.AddVertex(influences);
  }
  FinishBody(skeleton, &body);
  return body;
}

}  // namespace markerless
